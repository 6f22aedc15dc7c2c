"""The Taichi ensemble engine of the vertical and traction dynamics (MODEL.md sections 2 and 4).

One ensemble member per wheel passage, each with its own speed, load, wheel,
torque, traction mode, friction and contact row; the outermost (parallel) loop
runs over members and each member's whole time loop runs inside one kernel
launch. The track is the finite-element model of :mod:`diffwear_ti.track`
reduced to its complex modes below the cut-off, each advanced exactly over a
step for a contact force that is linear over the step, plus the static
compliance of the dropped modes (residual flexibility). The wheel-rail force
is found implicitly at the end of every step (a scalar Newton solve of the
Hertz spring in series with the linear response), so the contact spring sets
no stability limit. The rotational equation is explicit (the paper's scheme),
with its bound checked before any kernel runs.

Modal recursion (force at the moving contact point, F linear over the step):
    eta_{n+1} = zeta_n + c1 phi(x_{n+1}) F_{n+1},
    zeta_{n+1} = e zeta_n + c2 phi(x_{n+1}) F_{n+1},
with e = exp(lam h), c1 = gamma1/norm, c2 = (e gamma1 + gamma0 - gamma1)/norm
(``track.ModalBasis.step_coefficients``). Members never share memory, so the
results do not depend on the thread count or on the other members.
"""


import time
from dataclasses import dataclass

import numpy as np
import taichi as ti

from . import passage as ps
from .backend import taichi_settings
from .parameters import Config
from .physics.wear import WEAR_SUBINTERVALS
from .track import CoRunningTrack, TrackModel

# coefficient columns per mode
C_E_RE, C_E_IM, C_C1_RE, C_C1_IM, C_C2_RE, C_C2_IM, C_S_RE, C_S_IM, C_WEIGHT = range(9)
COEF_COLUMNS = 9
# summary columns per member (over the wear section)
(S_MAX_N, S_MIN_N, S_LOSS_STEPS, S_TWO_POINT_STEPS, S_MAX_XI, S_MIN_XI, S_MAX_P0, S_STEPS, S_MAX_PLASTIC,
 S_PLASTIC_X, S_PLASTIC_STEPS) = range(11)
SUMMARY_COLUMNS = 11
SUMMARY_NAMES = ("max_normal_force_n", "min_normal_force_n", "loss_of_contact_steps", "two_point_steps",
                 "max_creepage", "min_creepage", "max_p0_pa", "steps", "max_p0_over_elastic_limit",
                 "x_max_p0_over_elastic_limit_m", "plastic_steps")


@dataclass
class EnsembleResult:
    """Histories (members x records) per channel when recorded, and per-member summaries over the section."""

    records: dict
    summary: dict
    kernel_s: float
    wear: np.ndarray = None
    wear_buffer: object = None


@ti.func
def _hermite(x: ti.f64, element_length: ti.f64, n_elements: ti.i32):
    e = ti.cast(ti.floor(x / element_length), ti.i32)
    e = ti.min(ti.max(e, 0), n_elements - 1)
    s = x / element_length - e
    s2 = s * s
    s3 = s2 * s
    return (e, 1.0 - 3.0 * s2 + 2.0 * s3, element_length * (s - 2.0 * s2 + s3), 3.0 * s2 - 2.0 * s3,
            element_length * (s3 - s2))


@ti.func
def _mode_shape(phi: ti.template(), e: ti.i32, j: ti.i32, n0: ti.f64, n1: ti.f64, n2: ti.f64, n3: ti.f64):
    """Mode j's complex deflection (re, im) in element e from its nodal deflections and rotations
    (twin of track.ModalBasis.shape_at)."""
    re = n0 * phi[e, j, 0] + n1 * phi[e, j, 2] + n2 * phi[e + 1, j, 0] + n3 * phi[e + 1, j, 2]
    im = n0 * phi[e, j, 1] + n1 * phi[e, j, 3] + n2 * phi[e + 1, j, 1] + n3 * phi[e + 1, j, 3]
    return re, im


@ti.func
def _residual_compliance(residual: ti.template(), e: ti.i32, n0: ti.f64, n1: ti.f64, n2: ti.f64,
                         n3: ti.f64) -> ti.f64:
    """N^T B_e N: the static compliance the truncated modes miss (track.residual_compliance_at)."""
    nvec = ti.Vector([n0, n1, n2, n3])
    res = 0.0
    for k in ti.static(range(4)):
        for l in ti.static(range(4)):
            res += nvec[k] * residual[e, 4 * k + l] * nvec[l]
    return res


@ti.func
def _write_record(records: ti.template(), m: ti.i32, k: ti.i32, x_wheel: ti.f64, x_contact: ti.f64,
                  normal: ti.f64, creepage: ti.f64, creep_force: ti.f64, a: ti.f64, b: ti.f64, p0: ti.f64,
                  rail: ti.f64, wheel: ti.f64, omega: ti.f64, flags: ti.f64):
    """One record of member m, in the channel order of passage.RECORD_NAMES."""
    records[m, k, ps.R_X_WHEEL] = x_wheel
    records[m, k, ps.R_X_CONTACT] = x_contact
    records[m, k, ps.R_NORMAL] = normal
    records[m, k, ps.R_CREEPAGE] = creepage
    records[m, k, ps.R_CREEP_FORCE] = creep_force
    records[m, k, ps.R_A] = a
    records[m, k, ps.R_B] = b
    records[m, k, ps.R_P0] = p0
    records[m, k, ps.R_RAIL] = rail
    records[m, k, ps.R_WHEEL] = wheel
    records[m, k, ps.R_OMEGA] = omega
    records[m, k, ps.R_FLAGS] = flags


@ti.func
def _carter_force(creepage: ti.f64, normal: ti.f64, saturation: ti.f64, mu: ti.f64) -> ti.f64:
    """Twin of physics.creep.carter_force."""
    result = 0.0
    if normal > 0.0 and saturation > 0.0:
        u = ti.abs(creepage) / saturation
        ratio = 1.0
        if u < 1.0:
            ratio = 2.0 * u - u * u
        sign = 0.0
        if creepage > 0.0:
            sign = 1.0
        elif creepage < 0.0:
            sign = -1.0
        result = mu * normal * ratio * sign
    return result


@ti.func
def _solve_contact(delta_free: ti.f64, compliance: ti.f64, hertz_constant: ti.f64, guess: ti.f64) -> ti.f64:
    """Twin of passage.solve_contact_force (same safeguarded Newton, same tolerance)."""
    result = 0.0
    if delta_free > 0.0:
        lo = 0.0
        hi = delta_free / compliance
        f = ti.min(ti.max(guess, lo), hi)
        result = f
        for _ in range(ps.CONTACT_NEWTON_ITERATIONS):
            d = ti.max(delta_free - compliance * f, 0.0)
            r = f - hertz_constant * d * ti.sqrt(d)
            if r > 0.0:
                hi = f
            else:
                lo = f
            slope = 1.0 + 1.5 * hertz_constant * compliance * ti.sqrt(d)
            f_new = f - r / slope
            if f_new <= lo or f_new >= hi:
                f_new = 0.5 * (lo + hi)
            if ti.abs(f_new - f) <= ps.CONTACT_TOLERANCE * (ti.abs(f) + 1.0):
                result = f_new
                break
            f = f_new
            result = f
    return result


# shared wear/plasticity parameters (one row)
(W_K1, W_K2, W_K3, W_K4, W_V1, W_V2, W_PRATIO, W_KFW, W_NU, W_G, W_LIMIT_MU_MAX, W_SEC_X0, W_SEC_DX) = range(13)
WEAR_PARAM_COLUMNS = 13
HV_TO_PA = 9.80665e6


@ti.func
def _pressure_slip_g(x: ti.f64, p0: ti.f64, a0: ti.f64, d0: ti.f64, xi: ti.f64, k: ti.f64) -> ti.f64:
    """Twin of physics.slip.pressure_slip_antiderivative."""
    result = 0.0
    half_pi = 1.5707963267948966
    if d0 < a0:
        sin_t = ti.min(ti.max((x + a0 - d0) / d0, -1.0), 1.0)
        theta = ti.asin(sin_t)
        cos_t = ti.sqrt(1.0 - sin_t * sin_t)
        f = (2 * a0 - d0) * d0 * d0 * (theta / 2 + ti.sin(2 * theta) / 4) + d0 * d0 * d0 * cos_t * cos_t * cos_t / 3.0
        f_lo = (2 * a0 - d0) * d0 * d0 * (-half_pi / 2 + ti.sin(-2 * half_pi) / 4)
        result = p0 * k / a0 * (f - f_lo)
    else:
        sin_t = ti.min(ti.max(x / a0, -1.0), 1.0)
        theta = ti.asin(sin_t)
        cos_t = ti.sqrt(1.0 - sin_t * sin_t)
        g = xi * (theta / 2 + ti.sin(2 * theta) / 4) + k * a0 * cos_t * cos_t * cos_t / 3.0
        g_lo = xi * (-half_pi / 2 + ti.sin(-2 * half_pi) / 4)
        result = p0 * a0 * (g - g_lo)
    return result


@ti.func
def _row_at(rows: ti.template(), row: ti.i32, row_x0: ti.f64, row_dx: ti.f64, n_grid: ti.i32, x: ti.f64):
    """The contact row's channels at wheel position x: linear between grid points, end values held
    outside (twin of passage.row_values), and the nearest point's two-point flag (passage.row_two_point)."""
    t = ti.min(ti.max((x - row_x0) / row_dx, 0.0), n_grid - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n_grid - 2)
    w = t - i
    zc = rows[row, ps.ROW_ZC, i] * (1.0 - w) + rows[row, ps.ROW_ZC, i + 1] * w
    shift = rows[row, ps.ROW_SHIFT, i] * (1.0 - w) + rows[row, ps.ROW_SHIFT, i + 1] * w
    ch = rows[row, ps.ROW_CH, i] * (1.0 - w) + rows[row, ps.ROW_CH, i + 1] * w
    xs1 = rows[row, ps.ROW_XS1, i] * (1.0 - w) + rows[row, ps.ROW_XS1, i + 1] * w
    a1 = rows[row, ps.ROW_A1, i] * (1.0 - w) + rows[row, ps.ROW_A1, i + 1] * w
    b1 = rows[row, ps.ROW_B1, i] * (1.0 - w) + rows[row, ps.ROW_B1, i + 1] * w
    cx = rows[row, ps.ROW_CX, i] * (1.0 - w) + rows[row, ps.ROW_CX, i + 1] * w
    nearest = ti.cast(ti.round(t), ti.i32)
    two_point = rows[row, ps.ROW_TWO_POINT, nearest] > 0.5
    return zc, shift, ch, xs1, a1, b1, cx, two_point


@ti.func
def _hat_antiderivative(u: ti.f64) -> ti.f64:
    """Twin of physics.wear.hat_antiderivative."""
    result = 1.0
    if u <= -1.0:
        result = 0.0
    elif u <= 0.0:
        result = 0.5 * (u + 1.0) * (u + 1.0)
    elif u <= 1.0:
        result = 1.0 - 0.5 * (1.0 - u) * (1.0 - u)
    return result


@ti.func
def _grid_value(values: ti.template(), r: ti.i32, x0: ti.f64, dx: ti.f64, n: ti.i32, x: ti.f64) -> ti.f64:
    t = ti.min(ti.max((x - x0) / dx, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
    w = t - i
    return values[r, i] * (1.0 - w) + values[r, i + 1] * w


@ti.func
def _elastic_limit(table: ti.template(), mu: ti.f64, q_over_n: ti.f64, mu_max: ti.f64) -> ti.f64:
    """Twin of physics.plasticity.elastic_limit (bilinear in mu and Q/(mu N))."""
    n_mu = table.shape[0]
    n_ratio = table.shape[1]
    frac = 0.0
    if mu > 0.0:
        frac = ti.min(ti.abs(q_over_n) / mu, 1.0)
    fi = ti.min(ti.max(mu / (mu_max / (n_mu - 1)), 0.0), n_mu - 1 - 1e-12)
    fj = ti.min(ti.max(frac * (n_ratio - 1), 0.0), n_ratio - 1 - 1e-12)
    i = ti.cast(fi, ti.i32)
    j = ti.cast(fj, ti.i32)
    wi = fi - i
    wj = fj - j
    return ((1 - wi) * (1 - wj) * table[i, j] + wi * (1 - wj) * table[i + 1, j]
            + (1 - wi) * wj * table[i, j + 1] + wi * wj * table[i + 1, j + 1])


@ti.kernel
def _integrate(members: ti.types.ndarray(dtype=ti.f64, ndim=2), rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
               phi: ti.types.ndarray(dtype=ti.f64, ndim=3), coef: ti.types.ndarray(dtype=ti.f64, ndim=2),
               residual: ti.types.ndarray(dtype=ti.f64, ndim=2), zeta: ti.types.ndarray(dtype=ti.f64, ndim=3),
               records: ti.types.ndarray(dtype=ti.f64, ndim=3), summary: ti.types.ndarray(dtype=ti.f64, ndim=2),
               hardness: ti.types.ndarray(dtype=ti.f64, ndim=2), wear: ti.types.ndarray(dtype=ti.f64, ndim=2),
               wear_params: ti.types.ndarray(dtype=ti.f64, ndim=1),
               limit_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
               dt: ti.f64, row_x0: ti.f64, row_dx: ti.f64, element_length: ti.f64, section_start: ti.f64,
               record_every: ti.i32, n_record: ti.i32, wear_on: ti.template(), frictional_work: ti.template(),
               at_contact_point: ti.template(), shift_on: ti.template()):
    n_members = members.shape[0]
    n_modes = coef.shape[0]
    n_elements = residual.shape[0]
    n_grid = rows.shape[2]
    n_sec = wear.shape[1]
    ti.loop_config(block_dim=1)  # one member per task: members are long, even a few should spread over threads
    for m in range(n_members):
        v_speed = members[m, ps.P_SPEED]
        m_w = members[m, ps.P_WHEEL_MASS]
        p0 = members[m, ps.P_LOAD]
        radius = members[m, ps.P_RADIUS]
        inertia = members[m, ps.P_INERTIA]
        mu = members[m, ps.P_MU]
        mode = ti.cast(members[m, ps.P_MODE], ti.i32)
        n_steps = ti.cast(members[m, ps.P_N_STEPS], ti.i32)
        x_start = members[m, ps.P_X_START]
        row = ti.cast(members[m, ps.P_ROW], ti.i32)
        variant = ti.cast(members[m, ps.P_VARIANT], ti.i32)
        h = dt
        nu = wear_params[W_NU]
        shear = wear_params[W_G]
        sec_x0 = wear_params[W_SEC_X0]
        sec_dx = wear_params[W_SEC_DX]
        if ti.static(wear_on):
            for j in range(n_sec):
                wear[m, j] = 0.0

        # --- contact row at the start
        zc, shift, ch, xs1, a1, b1, cx, two_point = _row_at(rows, row, row_x0, row_dx, n_grid, x_start)
        x_c = x_start + shift

        # --- static equilibrium of the truncated model (plus residual) under P0
        e, n0, n1, n2, n3 = _hermite(x_c, element_length, n_elements)
        w_rail = 0.0
        for j in range(n_modes):
            pr, pi_ = _mode_shape(phi, e, j, n0, n1, n2, n3)
            eta_r = (pr * coef[j, C_S_RE] - pi_ * coef[j, C_S_IM]) * p0
            eta_i = (pr * coef[j, C_S_IM] + pi_ * coef[j, C_S_RE]) * p0
            w_rail += coef[j, C_WEIGHT] * (pr * eta_r - pi_ * eta_i)
            # zeta_0 = e eta_0 + (c2 - e c1) phi P0
            er, ei = coef[j, C_E_RE], coef[j, C_E_IM]
            dr = coef[j, C_C2_RE] - (er * coef[j, C_C1_RE] - ei * coef[j, C_C1_IM])
            di = coef[j, C_C2_IM] - (er * coef[j, C_C1_IM] + ei * coef[j, C_C1_RE])
            zeta[m, j, 0] = er * eta_r - ei * eta_i + (dr * pr - di * pi_) * p0
            zeta[m, j, 1] = er * eta_i + ei * eta_r + (dr * pi_ + di * pr) * p0
        w_rail += _residual_compliance(residual, e, n0, n1, n2, n3) * p0
        z = w_rail - zc + (p0 / ch) ** (2.0 / 3.0)
        vz = 0.0
        force = p0
        omega = members[m, ps.P_OMEGA0]
        xi = members[m, ps.P_CREEPAGE]
        saturation = mu * xs1 * force ** (1.0 / 3.0)

        max_n = -1.0e300
        min_n = 1.0e300
        loss_steps = 0.0
        two_steps = 0.0
        max_xi = -1.0e300
        min_xi = 1.0e300
        max_p0 = 0.0
        steps_in = 0.0
        max_plastic = 0.0
        plastic_x = 0.0
        plastic_steps = 0.0
        if n_record > 0:
            cube = force ** (1.0 / 3.0)
            aa = a1 * cube
            bb = b1 * cube
            _write_record(records, m, 0, x_start, x_c, force, xi, _carter_force(xi, force, saturation, mu), aa, bb,
                          1.5 * force / (3.141592653589793 * aa * bb), w_rail, z, omega, 0.0)

        for n in range(n_steps):
            if mode <= 1:
                fx = _carter_force(xi, force, saturation, mu)
                torque = members[m, ps.P_TORQUE]
                if mode == 1:
                    torque = members[m, ps.P_POWER] / omega
                omega = omega + h * (torque - radius * fx) / inertia
            x_wheel = x_start + (n + 1) * h * v_speed
            zc, shift, ch, xs1, a1, b1, cx, two_point = _row_at(rows, row, row_x0, row_dx, n_grid, x_wheel)
            x_c = x_wheel + shift

            e, n0, n1, n2, n3 = _hermite(x_c, element_length, n_elements)
            w_free = 0.0
            g = 0.0
            for j in range(n_modes):
                pr, pi_ = _mode_shape(phi, e, j, n0, n1, n2, n3)
                wt = coef[j, C_WEIGHT]
                w_free += wt * (pr * zeta[m, j, 0] - pi_ * zeta[m, j, 1])
                sq_r = pr * pr - pi_ * pi_
                sq_i = 2.0 * pr * pi_
                g += wt * (sq_r * coef[j, C_C1_RE] - sq_i * coef[j, C_C1_IM])
            g += _residual_compliance(residual, e, n0, n1, n2, n3)

            a_w = (p0 - force) / m_w
            z_free = z + h * vz + (h * h / 3.0) * a_w + (h * h / 6.0) * p0 / m_w
            compliance = h * h / (6.0 * m_w) + g
            force = _solve_contact(z_free - w_free + zc, compliance, ch, force)

            for j in range(n_modes):
                pr, pi_ = _mode_shape(phi, e, j, n0, n1, n2, n3)
                zr = zeta[m, j, 0]
                zi = zeta[m, j, 1]
                er, ei = coef[j, C_E_RE], coef[j, C_E_IM]
                cr, cim = coef[j, C_C2_RE], coef[j, C_C2_IM]
                zeta[m, j, 0] = er * zr - ei * zi + (cr * pr - cim * pi_) * force
                zeta[m, j, 1] = er * zi + ei * zr + (cr * pi_ + cim * pr) * force

            a_new = (p0 - force) / m_w
            z = z_free - h * h * force / (6.0 * m_w)
            vz = vz + 0.5 * h * (a_w + a_new)
            w_rail = w_free + g * force
            cube = force ** (1.0 / 3.0)
            saturation = mu * xs1 * cube
            if mode <= 1:
                xi = (radius * omega - v_speed) / v_speed
            aa = a1 * cube
            bb = b1 * cube
            p_peak = 0.0
            if force > 0.0:
                p_peak = 1.5 * force / (3.141592653589793 * aa * bb)
            flags = 0.0
            if force <= 0.0:
                flags += ps.FLAG_LOSS_OF_CONTACT
            if two_point:
                flags += ps.FLAG_TWO_POINT
            x_place = x_c
            if ti.static(not shift_on):
                x_place = x_wheel
            if x_wheel >= section_start:
                max_n = ti.max(max_n, force)
                min_n = ti.min(min_n, force)
                max_xi = ti.max(max_xi, xi)
                min_xi = ti.min(min_xi, xi)
                max_p0 = ti.max(max_p0, p_peak)
                steps_in += 1.0
                if force <= 0.0:
                    loss_steps += 1.0
                if two_point:
                    two_steps += 1.0
                if ti.static(wear_on):
                    # onset of plasticity: p0 against the elastic limit for the local hardness (MODEL.md 8)
                    if force > 0.0:
                        h_here = _grid_value(hardness, variant, sec_x0, sec_dx, n_sec, x_c)
                        kappa = (-90.7 + 2.876 * h_here) * 1.0e6 / ti.sqrt(3.0)
                        q_over_n = _carter_force(xi, force, saturation, mu) / force
                        ratio = p_peak / (_elastic_limit(limit_table, mu, q_over_n, wear_params[W_LIMIT_MU_MAX])
                                          * kappa)
                        if ratio > max_plastic:
                            max_plastic = ratio
                            plastic_x = x_c
                        if ratio > 1.0:
                            plastic_steps += 1.0
            if ti.static(wear_on):
                # the wheel starts wearing before the section so that its first points see the whole patch
                if x_wheel >= section_start - ps.RUN_OUT_M:
                    # local Archard wear over the slip zone (MODEL.md 6), twin of physics.wear.step_wear_volumes
                    axi = ti.abs(xi)
                    if force > 0.0 and axi > 0.0:
                        k_slip = 2.0 * (1.0 - nu) * mu * p_peak / (cx * shear * aa)
                        d0 = axi / k_slip
                        lo = -aa
                        hi = ti.min(2.0 * d0 - aa, aa)
                        g_prev = _pressure_slip_g(lo, p_peak, aa, d0, axi, k_slip)
                        for q in ti.static(range(WEAR_SUBINTERVALS)):
                            x_hi = lo + (hi - lo) * (q + 1) / WEAR_SUBINTERVALS
                            x_lo = lo + (hi - lo) * q / WEAR_SUBINTERVALS
                            g_next = _pressure_slip_g(x_hi, p_peak, aa, d0, axi, k_slip)
                            mass = g_next - g_prev
                            g_prev = g_next
                            mid = 0.5 * (x_hi + x_lo)
                            pos = x_place + mid
                            if ti.static(at_contact_point):
                                pos = x_place
                            vol = 0.0
                            if ti.static(frictional_work):
                                vol = wear_params[W_KFW] * mu * mass * v_speed * h
                            else:
                                h_q = _grid_value(hardness, variant, sec_x0, sec_dx, n_sec, pos)
                                s_mid = 0.0
                                if d0 < aa:
                                    arg = (mid - d0) * (mid - d0) - (aa - d0) * (aa - d0)
                                    if arg > 0.0 and mid <= 2.0 * d0 - aa:
                                        s_mid = k_slip * ti.sqrt(arg)
                                else:
                                    s_mid = ti.max(axi - k_slip * mid, 0.0)
                                p_mid = p_peak * ti.sqrt(ti.max(1.0 - (mid / aa) * (mid / aa), 0.0))
                                v_mid = s_mid * v_speed
                                kw = wear_params[W_K3]
                                if v_mid < wear_params[W_V1]:
                                    kw = wear_params[W_K1]
                                elif v_mid <= wear_params[W_V2]:
                                    kw = wear_params[W_K2]
                                if p_mid >= wear_params[W_PRATIO] * h_q * HV_TO_PA:
                                    kw = wear_params[W_K4]
                                vol = kw * mass * v_speed * h / (h_q * HV_TO_PA)
                            # spread over the stretch swept in the step, on the grid's hat functions
                            travel = v_speed * h
                            seg_lo = pos - travel
                            j_lo = ti.max(ti.cast(ti.floor((seg_lo - sec_x0) / sec_dx), ti.i32), 0)
                            j_hi = ti.min(ti.cast(ti.floor((pos - sec_x0) / sec_dx), ti.i32) + 1, n_sec - 1)
                            for jj in range(j_lo, j_hi + 1):
                                xj = sec_x0 + jj * sec_dx
                                share = (_hat_antiderivative((pos - xj) / sec_dx)
                                         - _hat_antiderivative((seg_lo - xj) / sec_dx))
                                wear[m, jj] += vol * share / travel
            if n_record > 0 and (n + 1) % record_every == 0:
                k = (n + 1) // record_every
                if k < n_record:
                    _write_record(records, m, k, x_wheel, x_c, force, xi, _carter_force(xi, force, saturation, mu),
                                  aa, bb, p_peak, w_rail, z, omega, flags)
        summary[m, S_MAX_N] = max_n
        summary[m, S_MIN_N] = min_n
        summary[m, S_LOSS_STEPS] = loss_steps
        summary[m, S_TWO_POINT_STEPS] = two_steps
        summary[m, S_MAX_XI] = max_xi
        summary[m, S_MIN_XI] = min_xi
        summary[m, S_MAX_P0] = max_p0
        summary[m, S_STEPS] = steps_in
        summary[m, S_MAX_PLASTIC] = max_plastic
        summary[m, S_PLASTIC_X] = plastic_x
        summary[m, S_PLASTIC_STEPS] = plastic_steps


@ti.kernel
def _sum_wear(wear: ti.types.ndarray(dtype=ti.f64, ndim=2), member_index: ti.types.ndarray(dtype=ti.i32, ndim=2),
              weight: ti.types.ndarray(dtype=ti.f64, ndim=2), total: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """total[v, i] = sum over k of weight[v, k] wear[member_index[v, k], i], k in order (owner computes:
    no atomics, so the sum is bit-identical on any thread count)."""
    n_variants = total.shape[0]
    n_sec = total.shape[1]
    n_k = member_index.shape[1]
    for v, i in ti.ndrange(n_variants, n_sec):
        acc = 0.0
        for k in range(n_k):
            mi = member_index[v, k]
            if mi >= 0:
                acc += weight[v, k] * wear[mi, i]
        total[v, i] = acc


class DynamicsEngine:
    """Builds the track once and integrates ensembles of passages on it.

    Taichi must be initialised first (:func:`diffwear_ti.backend.init_taichi`). The mode
    data live in Taichi ndarrays made once; the kernel takes ndarrays, so it compiles once
    whatever the ensemble size, and changing only values never recompiles.
    """

    def __init__(self, config: Config, track=None, cutoff_hz=None):
        if taichi_settings() is None:
            raise RuntimeError("Taichi is not initialised: call diffwear_ti.backend.init_taichi() first")
        self.config = config
        self.dt_s = config.numerics.time_step_s
        if track is None:
            track = TrackModel(config.rail, config.track, config.numerics)
            if config.numerics.track_model == "co_running":
                track = CoRunningTrack(track)
        self.track = track
        self.section = ps.SectionGeometry.from_config(config, self.track.length_m)
        self.basis = self.track.modes(cutoff_hz)
        e, c1, c2 = self.basis.step_coefficients(self.dt_s)
        s = -1.0 / (self.basis.norm * self.basis.lam)
        coef = np.stack([e.real, e.imag, c1.real, c1.imag, c2.real, c2.imag, s.real, s.imag, self.basis.weight], axis=1)
        phi = np.stack([self.basis.phi_w.real, self.basis.phi_w.imag, self.basis.phi_theta.real,
                        self.basis.phi_theta.imag], axis=2)
        residual = self.track.residual_compliance_blocks(self.basis).reshape(self.track.n_elements, 16)
        self._coef = self._to_device(coef)
        self._phi = self._to_device(phi)
        self._residual = self._to_device(residual)
        self._limit_table, self._wear_params = self._wear_tables()
        self._buffers = {}
        self.compile_s = None

    def _wear_tables(self):
        from .physics.plasticity import elastic_limit_table

        rail, law = self.config.rail, self.config.wear
        mu_axis, _, limit, _ = elastic_limit_table(float(rail.poisson_ratio))
        params = np.zeros(WEAR_PARAM_COLUMNS)
        params[[W_K1, W_K2, W_K3, W_K4]] = law.k_mild, law.k_severe, law.k_fast, law.k_catastrophic
        params[W_V1], params[W_V2] = law.slip_velocity_mild_limit_m_s, law.slip_velocity_severe_limit_m_s
        params[W_PRATIO], params[W_KFW] = law.pressure_hardness_limit, law.frictional_work_rate_m2_n
        params[W_NU], params[W_G] = rail.poisson_ratio, rail.shear_modulus_pa
        params[W_LIMIT_MU_MAX] = mu_axis[-1]
        params[W_SEC_X0], params[W_SEC_DX] = self.section.start_m, self.section.grid_spacing_m
        return self._to_device(limit), self._to_device(params)

    @staticmethod
    def _to_device(array):
        arr = ti.ndarray(dtype=ti.f64, shape=array.shape)
        arr.from_numpy(np.ascontiguousarray(array, dtype=np.float64))
        return arr

    def _buffer(self, name, shape):
        buf = self._buffers.get(name)
        if buf is None or tuple(buf.shape) != tuple(shape):
            buf = ti.ndarray(dtype=ti.f64, shape=shape)
            self._buffers[name] = buf
        return buf

    # ---- checks before any kernel runs
    def check_members(self, members, rows):
        members = np.asarray(members, dtype=np.float64)
        rows = np.asarray(rows, dtype=np.float64)
        if members.ndim != 2 or members.shape[1] != ps.MEMBER_COLUMNS:
            raise ValueError(f"members: needs shape (n, {ps.MEMBER_COLUMNS}), got {members.shape}")
        if rows.ndim != 3 or rows.shape[1] != ps.ROW_CHANNELS or rows.shape[2] != self.section.row_points:
            raise ValueError(f"rows: needs shape (n_rows, {ps.ROW_CHANNELS}, {self.section.row_points}) "
                             f"(the section grid plus its margins), got {rows.shape}")
        if not np.all(np.isfinite(members)):
            raise ValueError("members: every parameter must be finite")
        if not np.all(np.isfinite(rows)):
            raise ValueError("rows: every value must be finite")
        idx = members[:, ps.P_ROW]
        if np.any(idx < 0) or np.any(idx >= rows.shape[0]) or np.any(idx != np.round(idx)):
            raise ValueError(f"members: row index must be an integer in [0, {rows.shape[0]})")
        speed = members[:, ps.P_SPEED]
        load = members[:, ps.P_LOAD]
        if np.any(speed <= 0):
            raise ValueError("members: speed_m_s must be > 0")
        if np.any(load <= 0) or np.any(load > self.track.max_wheel_load_n):
            raise ValueError(f"members: static wheel load must lie in (0, {self.track.max_wheel_load_n}] N, "
                             f"the range the linear track model was built for")
        passing_hz = speed / self.track.spacing_m
        if np.any(20.0 * passing_hz > self.basis.cutoff_hz):
            raise ValueError(f"members: speed_m_s up to {speed.max():.1f} m/s puts the sleeper-passing frequency "
                             f"above 1/20 of the {self.basis.cutoff_hz} Hz modal cut-off the track was built for")
        if np.any(rows[:, ps.ROW_CH] <= 0):
            raise ValueError("rows: the Hertz constant must be > 0")
        return members, rows

    def check_time_step(self, vehicles):
        for v in vehicles:
            if v.traction_mode in ("constant_torque", "constant_power"):
                bound = ps.rotation_stable_step_s(self.config, v)
                if self.dt_s > bound:
                    raise ValueError(f"numerics.time_step_s: {self.dt_s} s exceeds the stable bound {bound:.3g} s of "
                                     f"the explicit rotational equation for {v.name}")

    # ---- the run
    def run(self, members, rows, record_every: int = 1, record: bool = True, hardness_hv=None) -> EnsembleResult:
        """Integrate every member; returns histories (if ``record``) and per-member summaries.

        hardness_hv: (n_variants, section points) hardness rows, HV. When given, every member also
        wears its own row of the section grid (``result.wear``, m per passage), with the hardness of
        its variant (``passage.P_VARIANT``) and the options of ``config.wear``.
        """
        members, rows = self.check_members(members, rows)
        if not isinstance(record_every, int) or record_every < 1:
            raise ValueError(f"record_every: must be a positive integer, got {record_every!r}")
        wear_on = hardness_hv is not None
        n_sec = self.section.n_points
        if wear_on:
            hardness_hv = np.asarray(hardness_hv, dtype=np.float64)
            if hardness_hv.ndim != 2 or hardness_hv.shape[1] != n_sec:
                raise ValueError(f"hardness_hv: needs shape (n_variants, {n_sec}) on the section grid, "
                                 f"got {hardness_hv.shape}")
            if not np.all(np.isfinite(hardness_hv)) or np.any(hardness_hv <= 0):
                raise ValueError("hardness_hv: must be finite and > 0 everywhere")
            variant = members[:, ps.P_VARIANT]
            if np.any(variant < 0) or np.any(variant >= hardness_hv.shape[0]):
                raise ValueError(f"members: variant index must lie in [0, {hardness_hv.shape[0]})")
        else:
            hardness_hv = np.full((1, 2), 1.0)
        n = members.shape[0]
        max_steps = int(members[:, ps.P_N_STEPS].max())
        n_record = max_steps // record_every + 1 if record else 0
        d_members = self._buffer("members", members.shape)
        d_members.from_numpy(members)
        d_rows = self._buffer("rows", rows.shape)
        d_rows.from_numpy(rows)
        d_hard = self._buffer("hardness", hardness_hv.shape)
        d_hard.from_numpy(hardness_hv)
        zeta = self._buffer("zeta", (n, self.basis.n_modes, 2))
        records = self._buffer("records", (n, max(n_record, 1), ps.RECORD_CHANNELS))
        summary = self._buffer("summary", (n, SUMMARY_COLUMNS))
        wear = self._buffer("wear", (n, n_sec) if wear_on else (1, 2))
        law = self.config.wear
        start = time.perf_counter()
        _integrate(d_members, d_rows, self._phi, self._coef, self._residual, zeta, records, summary, d_hard, wear,
                   self._wear_params, self._limit_table, self.dt_s, self.section.row_x0_m,
                   self.section.grid_spacing_m, self.track.element_length_m, self.section.start_m, record_every,
                   n_record, wear_on, law.law == "frictional_work", law.placement == "contact_point",
                   law.geometric_shift)
        ti.sync()
        elapsed = time.perf_counter() - start
        if self.compile_s is None:
            self.compile_s = elapsed
        summ = summary.to_numpy()
        result_records = {}
        if record:
            rec = records.to_numpy()
            for k, name in enumerate(ps.RECORD_NAMES):
                result_records[name] = rec[:, :, k]
            # steps beyond a member's own end stay unset: mark them
            steps = members[:, ps.P_N_STEPS].astype(int) // record_every + 1
            valid = np.arange(n_record)[None, :] < steps[:, None]
            for name in result_records:
                result_records[name] = np.where(valid, result_records[name], np.nan)
        return EnsembleResult(records=result_records,
                              summary={name: summ[:, k] for k, name in enumerate(SUMMARY_NAMES)}, kernel_s=elapsed,
                              wear=wear.to_numpy() if wear_on else None, wear_buffer=wear if wear_on else None)

    def sum_wear(self, result: "EnsembleResult", member_index, weight):
        """Per variant, the weighted sum of its members' wear rows (fixed order, bit-reproducible).

        member_index: (n_variants, k) int, -1 for none; weight: (n_variants, k) passages each member stands for.
        """
        member_index = np.ascontiguousarray(member_index, dtype=np.int32)
        weight = np.ascontiguousarray(weight, dtype=np.float64)
        if member_index.shape != weight.shape or member_index.ndim != 2:
            raise ValueError("member_index, weight: need the same 2D shape")
        d_index = ti.ndarray(dtype=ti.i32, shape=member_index.shape)
        d_index.from_numpy(member_index)
        d_weight = self._buffer("sum_weight", weight.shape)
        d_weight.from_numpy(weight)
        total = self._buffer("sum_total", (member_index.shape[0], self.section.n_points))
        _sum_wear(result.wear_buffer, d_index, d_weight, total)
        return total.to_numpy()

    # ---- convenience: members and rows from vehicles and profiles
    def flat_profile(self):
        return np.zeros(self.section.n_points)

    def build(self, cases):
        """members, rows for a list of (vehicle, profile_m or None, friction or None[, variant]) cases, one row each."""
        members, rows = [], []
        for k, case in enumerate(cases):
            vehicle, profile, mu = case[:3]
            variant = case[3] if len(case) > 3 else 0
            prof = self.flat_profile() if profile is None else profile
            rows.append(ps.contact_row(prof, self.config, vehicle, self.section))
            members.append(ps.member_parameters(self.config, vehicle, self.section, self.dt_s, k, mu, variant))
        self.check_time_step([c[0] for c in cases])
        return np.array(members), np.array(rows)
