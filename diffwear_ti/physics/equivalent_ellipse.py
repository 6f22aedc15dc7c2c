"""The non-Hertzian contact (``contact.model = "non_hertzian"``): the equivalent ellipse that Barber's
maximum-load theorem gives on the actual rail profile under the wheel.

Barber (J.R. Barber, "Determining the contact area in elastic-indentation problems", J. Strain Analysis 9
(1974) 230-232): of all candidate contact areas, the true one gives the *largest* load when the load is
computed, by reciprocity with the flat punch on that area, from the interference over it,

    P(Omega) = integral over Omega of I(x, y) p_Omega(x, y) dA,

p_Omega the flat-punch pressure of unit approach on Omega. Restricted to ellipses (semi-axes a along the rail,
b across, centre xc on the centre line) p_Omega = K / sqrt(1 - rho^2), whose weight along the centre line is
*uniform* over [xc - a, xc + a]. With the interference I = delta + Z(x) - (x - X)^2 / (2 R) - B y^2 (wheel
centre over X, rolling radius R, B half the transverse relative curvature, Z the rail's height) this is

    P(a, b, xc) = k(a, b) (delta - G),
    G = ((xc - X)^2 + a^2 / 3) / (2 R) + B b^2 / 3 - mean of Z over [xc - a, xc + a],
    k(a, b) = pi E* a_major / K(m), m = 1 - (minor / major)^2   (the elliptical punch's stiffness),

and the contact is the (a, b, xc) that maximises P. Three properties follow, which is why this model:

- on a smooth rail (Z quadratic over the patch) the maximum is Hertz's solution exactly (a, b, P, delta);
- dP/d delta = k(a, b) at the maximum (envelope theorem): the implicit contact solve's derivative is the
  punch stiffness of the current patch, and P(delta) is convex (a maximum of lines);
- to first order in a roughness r(x) uniform across the width, the load at fixed approach changes by k times
  the *uniform* mean of r over the patch length (the other first-order terms vanish at the maximum): the
  response to roughness of wavelength L is H = sin(k a) / (k a), k = 2 pi / L, the exact elastic half-space
  answer (the change of approach at fixed load is the roughness averaged with the flat-punch pressure). A
  Hertz spring on the rigid wheel's envelope sees H ~ 1 at every L.

The pressure on the centre line is taken as the equivalent ellipse's, p0 sqrt(1 - (x - xc)^2 / a^2) with
p0 = 3 P / (2 pi a b): its extent, centre and magnitude come from the actual profile, its shape does not.

For each (a, xc) the best b is a function of one number, s = sqrt(3 m / B) / a with m = delta - G(b = 0):
P = E* a m T(s), T(s) = max over t in (0, 1) of kappa(s sqrt t) (1 - t), kappa(beta) = k / (E* a) at
b / a = beta. T, dT/ds, the optimal b / a and kappa there are tabulated once (:func:`transverse_table`).
The search (the same steps in the NumPy reference and the Taichi twin): the patch is started from the
Hertz patch of the contact row; xc by Newton on dG/dxc = 0 (the rail's slope from its grid segments), a by
Newton on dP/da = 0, and the force by Newton on the convex P(delta) against the track and wheel compliance.
"""

import numpy as np
import taichi as ti

from .hertz import elliptic_ke, search_uniform_ti

TABLE_LOG_S = (-8.0, 8.0)
TABLE_POINTS = 4001
TRANSVERSE = ("log_s", "t_value", "t_derivative", "beta", "kappa")
"""The table's rows: ln s, T(s), dT/ds, b/a and kappa(b/a) at the optimum."""

OUTER_ITERATIONS = 8
PATCH_ITERATIONS = 6
RELATIVE_TOLERANCE = 1e-12
NEWTON_STEP = 1e-6


def punch_stiffness_ratio(beta):
    """kappa(b / a) = k / (E* a): the elliptical flat punch's stiffness k = pi E* a_major / K(m)."""
    beta = np.asarray(beta, dtype=np.float64)
    wide = beta > 1.0
    m = np.where(wide, 1.0 - 1.0 / np.where(wide, beta, 1.0) ** 2, 1.0 - beta**2)
    k, _ = elliptic_ke(np.clip(m, 0.0, 1.0 - 1e-16))
    return np.where(wide, np.pi * beta, np.pi) / k


def transverse_table():
    """(len(TRANSVERSE), TABLE_POINTS): T(s), its derivative, the optimal b/a and kappa there, over ln s."""
    log_s = np.linspace(*TABLE_LOG_S, TABLE_POINTS)
    s = np.exp(log_s)
    # golden-section search on u = ln t (the objective is unimodal in t)
    lo, hi = np.full(s.shape, -60.0), np.zeros(s.shape)
    ratio = 0.5 * (np.sqrt(5.0) - 1.0)

    def objective(u):
        t = np.exp(u)
        return punch_stiffness_ratio(s * np.sqrt(t)) * (1.0 - t)

    for _ in range(120):
        u1, u2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        better_low = objective(u1) > objective(u2)
        hi = np.where(better_low, u2, hi)
        lo = np.where(better_low, lo, u1)
    t = np.exp(0.5 * (lo + hi))
    beta = s * np.sqrt(t)
    kappa = punch_stiffness_ratio(beta)
    h = 1e-6 * beta
    kappa_slope = (punch_stiffness_ratio(beta + h) - punch_stiffness_ratio(beta - h)) / (2.0 * h)
    # dT/ds at the optimum t (envelope theorem): kappa'(s sqrt t) sqrt t (1 - t)
    return np.array([log_s, kappa * (1.0 - t), kappa_slope * np.sqrt(t) * (1.0 - t), beta, kappa])


def table_at(table, s):
    """(T, dT/ds, b/a, kappa) at s, linear in ln s between the table's nodes (held beyond them)."""
    x = np.log(s)
    n = table.shape[1]
    step = (table[0, -1] - table[0, 0]) / (n - 1)
    i = int(min(max((x - table[0, 0]) / step, 0.0), n - 2.0))
    w = min(max((x - table[0, i]) / (table[0, i + 1] - table[0, i]), 0.0), 1.0)
    return tuple(table[r, i] * (1.0 - w) + table[r, i + 1] * w for r in range(1, 5))


# ---------------------------------------------------------------- the profile along the row


def height_at(height, x0_m, dx_m, x_m):
    """The rail height Z at x (linear between grid points, end values held)."""
    n = height.shape[0]
    t = min(max((x_m - x0_m) / dx_m, 0.0), n - 1.0)
    i = min(int(np.floor(t)), n - 2)
    w = t - i
    return height[i] * (1.0 - w) + height[i + 1] * w


def slope_at(height, x0_m, dx_m, x_m):
    """dZ/dx at x: the slope of the grid segment holding x (zero beyond the ends, where Z is held)."""
    n = height.shape[0]
    t = (x_m - x0_m) / dx_m
    if t <= 0.0 or t >= n - 1.0:
        return 0.0
    i = min(int(np.floor(t)), n - 2)
    return (height[i + 1] - height[i]) / dx_m


def integral_at(height, integral, x0_m, dx_m, x_m):
    """The integral of Z from the row's first point to x, exact for the piecewise-linear Z (``integral`` holds
    it at the grid points); beyond the ends Z is held."""
    n = height.shape[0]
    t = (x_m - x0_m) / dx_m
    if t <= 0.0:
        return integral[0] + height[0] * (x_m - x0_m)
    if t >= n - 1.0:
        return integral[n - 1] + height[n - 1] * (x_m - x0_m - (n - 1) * dx_m)
    i = min(int(np.floor(t)), n - 2)
    u = (t - i) * dx_m
    return integral[i] + height[i] * u + (height[i + 1] - height[i]) * u * u / (2.0 * dx_m)


def cumulative_integral(height, dx_m):
    """The trapezoid integral of grid heights from the first point (the twin of integral_at at the nodes)."""
    out = np.zeros_like(height)
    out[1:] = np.cumsum(0.5 * dx_m * (height[1:] + height[:-1]))
    return out


# ---------------------------------------------------------------- the patch and the force


def _centre_step(height, x0, dx, x_wheel, radius, a, xc, chord_slope):
    """One Newton step on xc - X - R (Z(xc + a) - Z(xc - a)) / (2 a) = 0 (dG/dxc = 0)."""
    curvature = (slope_at(height, x0, dx, xc + a) - slope_at(height, x0, dx, xc - a)) / (2.0 * a)
    denominator = 1.0 - radius * curvature
    residual = xc - x_wheel - radius * chord_slope
    return xc - residual / denominator if denominator > 0.05 else x_wheel + radius * chord_slope


def _gap_terms(height, integral, x0, dx, delta, x_wheel, radius, a, xc):
    """(m, dm/da, slope term of dG/dxc): m = delta - G at b = 0 for the window [xc - a, xc + a]."""
    z_hi, z_lo = height_at(height, x0, dx, xc + a), height_at(height, x0, dx, xc - a)
    mean_z = (integral_at(height, integral, x0, dx, xc + a) - integral_at(height, integral, x0, dx, xc - a)) / (2 * a)
    m = delta - ((xc - x_wheel) ** 2 + a * a / 3.0) / (2.0 * radius) + mean_z
    dm_da = -a / (3.0 * radius) + 0.5 * (z_hi + z_lo) / a - mean_z / a
    return m, dm_da, 0.5 * (z_hi - z_lo) / a


def _load_slope(table, height, integral, x0, dx, delta, x_wheel, radius, curvature_b, a, xc):
    """d(P / E*)/da at fixed delta and xc (zero at the best a), and m; 0 slope where there is no contact."""
    m, dm_da, _ = _gap_terms(height, integral, x0, dx, delta, x_wheel, radius, a, xc)
    if m <= 0.0:
        return 0.0, m
    s = np.sqrt(3.0 * m / curvature_b) / a
    t_value, t_slope, _, _ = table_at(table, s)
    return m * (t_value - s * t_slope) + a * dm_da * (t_value + 0.5 * s * t_slope), m


def optimal_patch(table, height, integral, x0, dx, delta, x_wheel, radius, curvature_b, contact_modulus, a, xc):
    """The equivalent ellipse at approach delta, from the guess (a, xc): dict of a, b, xc, stiffness (dP/d delta,
    N/m), gap G (m; P = stiffness (delta - G)) and force (N); zero stiffness and force without contact."""
    for _ in range(PATCH_ITERATIONS):
        _, _, chord_slope = _gap_terms(height, integral, x0, dx, delta, x_wheel, radius, a, xc)
        xc = _centre_step(height, x0, dx, x_wheel, radius, a, xc, chord_slope)
        g, m = _load_slope(table, height, integral, x0, dx, delta, x_wheel, radius, curvature_b, a, xc)
        if m <= 0.0:
            break
        g_step, _ = _load_slope(
            table, height, integral, x0, dx, delta, x_wheel, radius, curvature_b, a * (1.0 + NEWTON_STEP), xc
        )
        slope = (g_step - g) / (a * NEWTON_STEP)
        step = -g / slope if slope < 0.0 else np.copysign(0.5 * a, g)  # at a maximum the slope falls through zero
        step = min(max(step, -0.5 * a), 0.5 * a)
        a = a + step
        if abs(step) <= RELATIVE_TOLERANCE * a:
            break
    m, _, _ = _gap_terms(height, integral, x0, dx, delta, x_wheel, radius, a, xc)
    if m <= 0.0:
        return {"a": a, "b": 0.0, "xc": xc, "stiffness": 0.0, "gap": delta, "force": 0.0}
    s = np.sqrt(3.0 * m / curvature_b) / a
    t_value, _, beta, kappa = table_at(table, s)
    b = beta * a
    stiffness = contact_modulus * a * kappa
    gap = delta - m + curvature_b * b * b / 3.0
    return {"a": a, "b": b, "xc": xc, "stiffness": stiffness, "gap": gap, "force": contact_modulus * a * m * t_value}


def contact_force(
    table,
    height,
    integral,
    x0,
    dx,
    free_approach,
    compliance,
    x_wheel,
    radius,
    curvature_b,
    contact_modulus,
    a,
    xc,
    force,
):
    """The step's end force F = P(free_approach - compliance F) by Newton on the convex P (each tangent is the
    line stiffness (delta - gap) of the current patch), from the guess (a, xc, force). Returns the patch dict
    at the solution."""
    patch = {"a": a, "b": 0.0, "xc": xc, "stiffness": 0.0, "gap": free_approach, "force": 0.0}
    for _ in range(OUTER_ITERATIONS):
        delta = free_approach - compliance * force
        patch = optimal_patch(
            table,
            height,
            integral,
            x0,
            dx,
            delta,
            x_wheel,
            radius,
            curvature_b,
            contact_modulus,
            patch["a"],
            patch["xc"],
        )
        k = patch["stiffness"]
        new = max(k * (free_approach - patch["gap"]) / (1.0 + compliance * k), 0.0) if k > 0.0 else 0.0
        done = abs(new - force) <= RELATIVE_TOLERANCE * max(new, 1.0)
        force = new
        if done:
            break
    patch["force"] = force
    return patch


# ---------------------------------------------------------------- the Taichi twins


@ti.func
def table_at_ti(table: ti.template(), s: ti.f64):
    n = table.shape[1]
    x = ti.log(s)
    i = search_uniform_ti(table, 0, n, x)
    i = ti.min(ti.max(i, 0), n - 2)
    w = ti.min(ti.max((x - table[0, i]) / (table[0, i + 1] - table[0, i]), 0.0), 1.0)
    return ti.Vector([table[r, i] * (1.0 - w) + table[r, i + 1] * w for r in ti.static(range(1, 5))])


@ti.func
def height_at_ti(rows: ti.template(), r: ti.i32, channel: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64) -> ti.f64:
    n = rows.shape[2]
    t = ti.min(ti.max((x - x0) / dx, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
    w = t - i
    return rows[r, channel, i] * (1.0 - w) + rows[r, channel, i + 1] * w


@ti.func
def slope_at_ti(rows: ti.template(), r: ti.i32, channel: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64) -> ti.f64:
    n = rows.shape[2]
    t = (x - x0) / dx
    out = 0.0
    if t > 0.0 and t < n - 1.0:
        i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
        out = (rows[r, channel, i + 1] - rows[r, channel, i]) / dx
    return out


@ti.func
def integral_at_ti(
    rows: ti.template(), r: ti.i32, height: ti.i32, integral: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64
) -> ti.f64:
    n = rows.shape[2]
    t = (x - x0) / dx
    out = 0.0
    if t <= 0.0:
        out = rows[r, integral, 0] + rows[r, height, 0] * (x - x0)
    elif t >= n - 1.0:
        out = rows[r, integral, n - 1] + rows[r, height, n - 1] * (x - x0 - (n - 1) * dx)
    else:
        i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
        u = (t - i) * dx
        out = (
            rows[r, integral, i]
            + rows[r, height, i] * u
            + (rows[r, height, i + 1] - rows[r, height, i]) * u * u / (2.0 * dx)
        )
    return out


@ti.dataclass
class Patch:
    """The equivalent ellipse (twin of the dicts of :func:`optimal_patch`)."""

    a: ti.f64
    b: ti.f64
    xc: ti.f64
    stiffness: ti.f64
    gap: ti.f64
    force: ti.f64


@ti.dataclass
class ProfileRow:
    """Where a member's profile lies in the contact rows: row index, the height and integral channels, the
    grid."""

    r: ti.i32
    height: ti.i32
    integral: ti.i32
    x0: ti.f64
    dx: ti.f64


@ti.func
def _centre_step_ti(
    rows: ti.template(), p: ProfileRow, x_wheel: ti.f64, radius: ti.f64, a: ti.f64, xc: ti.f64, chord_slope: ti.f64
) -> ti.f64:
    curvature = (
        slope_at_ti(rows, p.r, p.height, p.x0, p.dx, xc + a) - slope_at_ti(rows, p.r, p.height, p.x0, p.dx, xc - a)
    ) / (2.0 * a)
    denominator = 1.0 - radius * curvature
    out = x_wheel + radius * chord_slope
    if denominator > 0.05:
        out = xc - (xc - x_wheel - radius * chord_slope) / denominator
    return out


@ti.func
def _gap_terms_ti(
    rows: ti.template(), p: ProfileRow, delta: ti.f64, x_wheel: ti.f64, radius: ti.f64, a: ti.f64, xc: ti.f64
):
    z_hi = height_at_ti(rows, p.r, p.height, p.x0, p.dx, xc + a)
    z_lo = height_at_ti(rows, p.r, p.height, p.x0, p.dx, xc - a)
    mean_z = (
        integral_at_ti(rows, p.r, p.height, p.integral, p.x0, p.dx, xc + a)
        - integral_at_ti(rows, p.r, p.height, p.integral, p.x0, p.dx, xc - a)
    ) / (2 * a)
    m = delta - ((xc - x_wheel) ** 2 + a * a / 3.0) / (2.0 * radius) + mean_z
    dm_da = -a / (3.0 * radius) + 0.5 * (z_hi + z_lo) / a - mean_z / a
    return m, dm_da, 0.5 * (z_hi - z_lo) / a


@ti.func
def _load_slope_ti(
    table: ti.template(),
    rows: ti.template(),
    p: ProfileRow,
    delta: ti.f64,
    x_wheel: ti.f64,
    radius: ti.f64,
    curvature_b: ti.f64,
    a: ti.f64,
    xc: ti.f64,
):
    m, dm_da, _chord = _gap_terms_ti(rows, p, delta, x_wheel, radius, a, xc)
    g = 0.0
    if m > 0.0:
        s = ti.sqrt(3.0 * m / curvature_b) / a
        v = table_at_ti(table, s)
        g = m * (v[0] - s * v[1]) + a * dm_da * (v[0] + 0.5 * s * v[1])
    return g, m


@ti.func
def optimal_patch_ti(
    table: ti.template(),
    rows: ti.template(),
    p: ProfileRow,
    delta: ti.f64,
    x_wheel: ti.f64,
    radius: ti.f64,
    curvature_b: ti.f64,
    contact_modulus: ti.f64,
    a_guess: ti.f64,
    xc_guess: ti.f64,
) -> Patch:
    """Twin of :func:`optimal_patch`."""
    a, xc = a_guess, xc_guess
    for iteration in range(PATCH_ITERATIONS):
        _m_here, _dm_here, chord_slope = _gap_terms_ti(rows, p, delta, x_wheel, radius, a, xc)
        xc = _centre_step_ti(rows, p, x_wheel, radius, a, xc, chord_slope)
        g, m = _load_slope_ti(table, rows, p, delta, x_wheel, radius, curvature_b, a, xc)
        if m <= 0.0:
            break
        g_step, _m_step = _load_slope_ti(
            table, rows, p, delta, x_wheel, radius, curvature_b, a * (1.0 + NEWTON_STEP), xc
        )
        slope = (g_step - g) / (a * NEWTON_STEP)
        step = 0.5 * a
        if g < 0.0:
            step = -0.5 * a
        if slope < 0.0:
            step = -g / slope
        step = ti.min(ti.max(step, -0.5 * a), 0.5 * a)
        a = a + step
        if ti.abs(step) <= RELATIVE_TOLERANCE * a:
            break
    m, _dm_end, _chord_end = _gap_terms_ti(rows, p, delta, x_wheel, radius, a, xc)
    out = Patch(a=a, b=0.0, xc=xc, stiffness=0.0, gap=delta, force=0.0)
    if m > 0.0:
        s = ti.sqrt(3.0 * m / curvature_b) / a
        v = table_at_ti(table, s)
        b = v[2] * a
        out = Patch(
            a=a,
            b=b,
            xc=xc,
            stiffness=contact_modulus * a * v[3],
            gap=delta - m + curvature_b * b * b / 3.0,
            force=contact_modulus * a * m * v[0],
        )
    return out


@ti.func
def contact_force_ti(
    table: ti.template(),
    rows: ti.template(),
    p: ProfileRow,
    free_approach: ti.f64,
    compliance: ti.f64,
    x_wheel: ti.f64,
    radius: ti.f64,
    curvature_b: ti.f64,
    contact_modulus: ti.f64,
    a_guess: ti.f64,
    xc_guess: ti.f64,
    force_guess: ti.f64,
) -> Patch:
    """Twin of :func:`contact_force`."""
    force = force_guess
    patch = Patch(a=a_guess, b=0.0, xc=xc_guess, stiffness=0.0, gap=free_approach, force=0.0)
    for iteration in range(OUTER_ITERATIONS):
        delta = free_approach - compliance * force
        patch = optimal_patch_ti(
            table, rows, p, delta, x_wheel, radius, curvature_b, contact_modulus, patch.a, patch.xc
        )
        k = patch.stiffness
        new = 0.0
        if k > 0.0:
            new = ti.max(k * (free_approach - patch.gap) / (1.0 + compliance * k), 0.0)
        done = ti.abs(new - force) <= RELATIVE_TOLERANCE * ti.max(new, 1.0)
        force = new
        if done:
            break
    patch.force = force
    return patch
