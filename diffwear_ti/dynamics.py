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
from .track import CoRunningTrack, TrackModel

# coefficient columns per mode
C_E_RE, C_E_IM, C_C1_RE, C_C1_IM, C_C2_RE, C_C2_IM, C_S_RE, C_S_IM, C_WEIGHT = range(9)
COEF_COLUMNS = 9
# summary columns per member (over the wear section)
(S_MAX_N, S_MIN_N, S_LOSS_STEPS, S_TWO_POINT_STEPS, S_MAX_XI, S_MIN_XI, S_MAX_P0, S_STEPS) = range(8)
SUMMARY_COLUMNS = 8
SUMMARY_NAMES = ("max_normal_force_n", "min_normal_force_n", "loss_of_contact_steps", "two_point_steps",
                 "max_creepage", "min_creepage", "max_p0_pa", "steps")


@dataclass
class EnsembleResult:
    """Histories (members x records) per channel when recorded, and per-member summaries over the section."""

    records: dict
    summary: dict
    kernel_s: float

    def channel(self, name):
        return self.records[name]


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
def _carter_force(creepage: ti.f64, normal: ti.f64, saturation: ti.f64, mu: ti.f64) -> ti.f64:
    """Twin of passage.carter_force_scalar."""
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


@ti.kernel
def _integrate(members: ti.types.ndarray(dtype=ti.f64, ndim=2), rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
               phi: ti.types.ndarray(dtype=ti.f64, ndim=3), coef: ti.types.ndarray(dtype=ti.f64, ndim=2),
               residual: ti.types.ndarray(dtype=ti.f64, ndim=2), zeta: ti.types.ndarray(dtype=ti.f64, ndim=3),
               records: ti.types.ndarray(dtype=ti.f64, ndim=3), summary: ti.types.ndarray(dtype=ti.f64, ndim=2),
               dt: ti.f64, row_x0: ti.f64, row_dx: ti.f64, element_length: ti.f64, section_start: ti.f64,
               record_every: ti.i32, n_record: ti.i32):
    n_members = members.shape[0]
    n_modes = coef.shape[0]
    n_elements = residual.shape[0]
    n_grid = rows.shape[2]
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
        h = dt

        # --- contact row at the start
        t = ti.min(ti.max((x_start - row_x0) / row_dx, 0.0), n_grid - 1.0)
        i = ti.min(ti.cast(ti.floor(t), ti.i32), n_grid - 2)
        w = t - i
        zc = rows[row, ps.ROW_ZC, i] * (1.0 - w) + rows[row, ps.ROW_ZC, i + 1] * w
        shift = rows[row, ps.ROW_SHIFT, i] * (1.0 - w) + rows[row, ps.ROW_SHIFT, i + 1] * w
        ch = rows[row, ps.ROW_CH, i] * (1.0 - w) + rows[row, ps.ROW_CH, i + 1] * w
        xs1 = rows[row, ps.ROW_XS1, i] * (1.0 - w) + rows[row, ps.ROW_XS1, i + 1] * w
        a1 = rows[row, ps.ROW_A1, i] * (1.0 - w) + rows[row, ps.ROW_A1, i + 1] * w
        b1 = rows[row, ps.ROW_B1, i] * (1.0 - w) + rows[row, ps.ROW_B1, i + 1] * w
        x_c = x_start + shift

        # --- static equilibrium of the truncated model (plus residual) under P0
        e, n0, n1, n2, n3 = _hermite(x_c, element_length, n_elements)
        w_rail = 0.0
        for j in range(n_modes):
            pr = n0 * phi[e, j, 0] + n1 * phi[e, j, 2] + n2 * phi[e + 1, j, 0] + n3 * phi[e + 1, j, 2]
            pi_ = n0 * phi[e, j, 1] + n1 * phi[e, j, 3] + n2 * phi[e + 1, j, 1] + n3 * phi[e + 1, j, 3]
            eta_r = (pr * coef[j, C_S_RE] - pi_ * coef[j, C_S_IM]) * p0
            eta_i = (pr * coef[j, C_S_IM] + pi_ * coef[j, C_S_RE]) * p0
            w_rail += coef[j, C_WEIGHT] * (pr * eta_r - pi_ * eta_i)
            # zeta_0 = e eta_0 + (c2 - e c1) phi P0
            er, ei = coef[j, C_E_RE], coef[j, C_E_IM]
            dr = coef[j, C_C2_RE] - (er * coef[j, C_C1_RE] - ei * coef[j, C_C1_IM])
            di = coef[j, C_C2_IM] - (er * coef[j, C_C1_IM] + ei * coef[j, C_C1_RE])
            zeta[m, j, 0] = er * eta_r - ei * eta_i + (dr * pr - di * pi_) * p0
            zeta[m, j, 1] = er * eta_i + ei * eta_r + (dr * pi_ + di * pr) * p0
        nvec = ti.Vector([n0, n1, n2, n3])
        res = 0.0
        for k in ti.static(range(4)):
            for l in ti.static(range(4)):
                res += nvec[k] * residual[e, 4 * k + l] * nvec[l]
        w_rail += res * p0
        z = w_rail - zc + (p0 / ch) ** (2.0 / 3.0)
        vz = 0.0
        az = 0.0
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
        if n_record > 0:
            cube = force ** (1.0 / 3.0)
            aa = a1 * cube
            bb = b1 * cube
            records[m, 0, ps.R_X_WHEEL] = x_start
            records[m, 0, ps.R_X_CONTACT] = x_c
            records[m, 0, ps.R_NORMAL] = force
            records[m, 0, ps.R_CREEPAGE] = xi
            records[m, 0, ps.R_CREEP_FORCE] = _carter_force(xi, force, saturation, mu)
            records[m, 0, ps.R_A] = aa
            records[m, 0, ps.R_B] = bb
            records[m, 0, ps.R_P0] = 1.5 * force / (3.141592653589793 * aa * bb)
            records[m, 0, ps.R_RAIL] = w_rail
            records[m, 0, ps.R_WHEEL] = z
            records[m, 0, ps.R_OMEGA] = omega
            records[m, 0, ps.R_FLAGS] = 0.0

        for n in range(n_steps):
            if mode <= 1:
                fx = _carter_force(xi, force, saturation, mu)
                torque = members[m, ps.P_TORQUE]
                if mode == 1:
                    torque = members[m, ps.P_POWER] / omega
                omega = omega + h * (torque - radius * fx) / inertia
            x_wheel = x_start + (n + 1) * h * v_speed
            t = ti.min(ti.max((x_wheel - row_x0) / row_dx, 0.0), n_grid - 1.0)
            i = ti.min(ti.cast(ti.floor(t), ti.i32), n_grid - 2)
            w = t - i
            zc = rows[row, ps.ROW_ZC, i] * (1.0 - w) + rows[row, ps.ROW_ZC, i + 1] * w
            shift = rows[row, ps.ROW_SHIFT, i] * (1.0 - w) + rows[row, ps.ROW_SHIFT, i + 1] * w
            ch = rows[row, ps.ROW_CH, i] * (1.0 - w) + rows[row, ps.ROW_CH, i + 1] * w
            xs1 = rows[row, ps.ROW_XS1, i] * (1.0 - w) + rows[row, ps.ROW_XS1, i + 1] * w
            a1 = rows[row, ps.ROW_A1, i] * (1.0 - w) + rows[row, ps.ROW_A1, i + 1] * w
            b1 = rows[row, ps.ROW_B1, i] * (1.0 - w) + rows[row, ps.ROW_B1, i + 1] * w
            nearest = ti.cast(ti.round(t), ti.i32)  # as passage.row_two_point
            two_point = rows[row, ps.ROW_TWO_POINT, nearest] > 0.5
            x_c = x_wheel + shift

            e, n0, n1, n2, n3 = _hermite(x_c, element_length, n_elements)
            w_free = 0.0
            g = 0.0
            for j in range(n_modes):
                pr = n0 * phi[e, j, 0] + n1 * phi[e, j, 2] + n2 * phi[e + 1, j, 0] + n3 * phi[e + 1, j, 2]
                pi_ = n0 * phi[e, j, 1] + n1 * phi[e, j, 3] + n2 * phi[e + 1, j, 1] + n3 * phi[e + 1, j, 3]
                wt = coef[j, C_WEIGHT]
                w_free += wt * (pr * zeta[m, j, 0] - pi_ * zeta[m, j, 1])
                sq_r = pr * pr - pi_ * pi_
                sq_i = 2.0 * pr * pi_
                g += wt * (sq_r * coef[j, C_C1_RE] - sq_i * coef[j, C_C1_IM])
            nvec = ti.Vector([n0, n1, n2, n3])
            res = 0.0
            for k in ti.static(range(4)):
                for l in ti.static(range(4)):
                    res += nvec[k] * residual[e, 4 * k + l] * nvec[l]
            g += res

            a_w = (p0 - force) / m_w
            z_free = z + h * vz + (h * h / 3.0) * a_w + (h * h / 6.0) * p0 / m_w
            compliance = h * h / (6.0 * m_w) + g
            force = _solve_contact(z_free - w_free + zc, compliance, ch, force)

            for j in range(n_modes):
                pr = n0 * phi[e, j, 0] + n1 * phi[e, j, 2] + n2 * phi[e + 1, j, 0] + n3 * phi[e + 1, j, 2]
                pi_ = n0 * phi[e, j, 1] + n1 * phi[e, j, 3] + n2 * phi[e + 1, j, 1] + n3 * phi[e + 1, j, 3]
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
            if n_record > 0 and (n + 1) % record_every == 0:
                k = (n + 1) // record_every
                if k < n_record:
                    records[m, k, ps.R_X_WHEEL] = x_wheel
                    records[m, k, ps.R_X_CONTACT] = x_c
                    records[m, k, ps.R_NORMAL] = force
                    records[m, k, ps.R_CREEPAGE] = xi
                    records[m, k, ps.R_CREEP_FORCE] = _carter_force(xi, force, saturation, mu)
                    records[m, k, ps.R_A] = aa
                    records[m, k, ps.R_B] = bb
                    records[m, k, ps.R_P0] = p_peak
                    records[m, k, ps.R_RAIL] = w_rail
                    records[m, k, ps.R_WHEEL] = z
                    records[m, k, ps.R_OMEGA] = omega
                    records[m, k, ps.R_FLAGS] = flags
        summary[m, S_MAX_N] = max_n
        summary[m, S_MIN_N] = min_n
        summary[m, S_LOSS_STEPS] = loss_steps
        summary[m, S_TWO_POINT_STEPS] = two_steps
        summary[m, S_MAX_XI] = max_xi
        summary[m, S_MIN_XI] = min_xi
        summary[m, S_MAX_P0] = max_p0
        summary[m, S_STEPS] = steps_in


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
        self._buffers = {}
        self.compile_s = None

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
    def run(self, members, rows, record_every: int = 1, record: bool = True) -> EnsembleResult:
        """Integrate every member; returns histories (if ``record``) and per-member summaries."""
        members, rows = self.check_members(members, rows)
        if not isinstance(record_every, int) or record_every < 1:
            raise ValueError(f"record_every: must be a positive integer, got {record_every!r}")
        n = members.shape[0]
        max_steps = int(members[:, ps.P_N_STEPS].max())
        n_record = max_steps // record_every + 1 if record else 0
        d_members = self._buffer("members", members.shape)
        d_members.from_numpy(members)
        d_rows = self._buffer("rows", rows.shape)
        d_rows.from_numpy(rows)
        zeta = self._buffer("zeta", (n, self.basis.n_modes, 2))
        records = self._buffer("records", (n, max(n_record, 1), ps.RECORD_CHANNELS))
        summary = self._buffer("summary", (n, SUMMARY_COLUMNS))
        start = time.perf_counter()
        _integrate(d_members, d_rows, self._phi, self._coef, self._residual, zeta, records, summary, self.dt_s,
                   self.section.row_x0_m, self.section.grid_spacing_m, self.track.element_length_m,
                   self.section.start_m, record_every, n_record)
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
                              summary={name: summ[:, k] for k, name in enumerate(SUMMARY_NAMES)}, kernel_s=elapsed)

    # ---- convenience: members and rows from vehicles and profiles
    def flat_profile(self):
        return np.zeros(self.section.n_points)

    def build(self, cases):
        """members, rows for a list of (vehicle, profile_m or None, friction or None) cases, one row each."""
        members, rows = [], []
        for k, (vehicle, profile, mu) in enumerate(cases):
            prof = self.flat_profile() if profile is None else profile
            rows.append(ps.contact_row(prof, self.config, vehicle, self.section))
            members.append(ps.member_parameters(self.config, vehicle, self.section, self.dt_s, k, mu))
        self.check_time_step([c[0] for c in cases])
        return np.array(members), np.array(rows)
