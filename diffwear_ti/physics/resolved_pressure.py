"""The pressure under the patch resolved on the rail's profile: the equivalent ellipse's pressure plus the elastic
half-space's response to the profile's deviation from its patch-scale fit (docs/model.md section 3b).

The equivalent ellipse (physics.equivalent_ellipse) gets the patch's extent, centre and load from the actual
profile, but keeps Hertz's shape p0 sqrt(1 - xi^2). A relief of wavelength comparable to the patch (a weld worn
for a while carries a few um at 10 mm) also changes the pressure *inside* the patch: a crest carries more. To
first order that is the half-space pressure that makes the surfaces conform to the relief left after the
patch-scale fit (Westergaard's wave: amplitude pi E* eps / L). Along the centre line, with the pressure change
q(x) spread across the patch as the ellipse's own profile, sqrt(1 - y^2 / b(x)^2) over the local half-width
b(x) = b sqrt(1 - xi^2):

    sum_j K_ij q_j + c = r_i   (every point of the patch),   sum_j w_j q_j = 0,

r the rail's heights less the wheel's, less their least-squares fit by a constant and a parabola about the patch's
centre (patch_residual; on a smooth rail r = 0: Hertz exactly). The fit keeps the gap's odd part: the ellipse's
centre is not the vertex of the gap's own parabola, and the tilt between them moves the pressure toward the half-
space's centroid (a fit with a linear term removed it, and the pressure's centroid moved the other way, 0.1-0.3 mm
off on waves of 10-40 mm: in the wear loop that made waves of 20-40 mm grow). K_ij the centre-line displacement at
x_i of a unit q on cell j (Boussinesq, 1 / (pi E* rho), integrated over the cell and across its width), c the
change of approach, w_j = pi b_j dx / 2 the cell's load per unit q: the load stays the ellipse's (its force is
right: within 0.25 % of the half-space's), the correction moves pressure from troughs to crests. Where the sum
falls below zero the pressure is zero (a first-order correction: the patch's extent is the ellipse's).

In the wear kernel the same solve runs on SAMPLES points of the patch, xi = (x - centre) / a their cell centres.
There the map from the relief's heights to the modes' coefficients depends on b / a alone (lengths in a, pressures
in E* / a): :func:`operator_table` tabulates it once over b / a, and each time step samples the rail's heights in
the relief cells (their mean heights: the patch's SAMPLES, and RELIEF_PAD beyond each end for the wear), takes the
coefficients from the two neighbouring tables (linear in log b / a) and evaluates the pressure change where it is
needed (:func:`tabulated_modes`, :func:`pressure_change`; the twins :func:`relief_modes_ti`,
:func:`pressure_change_ti`). The wear's fit (:func:`wear_operator_table`) also carries the two edge modes, which
move the ends of the patch the wear's slip zone lies on (:func:`edge_shifts`, physics.wear.edge_corrected_patch).
"""

import functools
import math

import numpy as np
import taichi as ti

from .equivalent_ellipse import ProfileRow, cumulative_integral, height_at, height_at_ti, integral_at, integral_at_ti

MODES = 16
"""Modes of the pressure change along the patch (bounded_basis): enough for a wave of a third of its length."""
WEAR_MODES = 8
"""Modes of the pressure change the wear sees (the kernel's second operator table): the wear deposits a step's
slip zone in 16 sub-intervals of up to 0.75 mm, and the patch moves 0.4-0.7 mm a time step, so waves shorter than
about 3 mm land with the wrong phase; a fit by 8 modes (a wave of about 3 mm at the patch's centre) keeps them out.
With 16 the 1.5-2 mm waves grew in the wear loop; with 8 they decay (docs/model.md section 3b)."""
EDGE_MODES = 2
"""The wear's fit also carries the two modes a bounded pressure cannot: 1 / sqrt(1 - xi^2) and
xi / sqrt(1 - xi^2), the first-order pressure of the patch's ends moving (its stretch and shift). The slip zone
lies at the trailing end, so where that end really is decides the wear: without them, under 1 um at 15 mm the
resolved pressure's crests wore 0.5x the ellipse's, the half-space's 2.9x (docs/model.md section 3b)."""
WEAR_ROWS = WEAR_MODES + EDGE_MODES
"""Rows of the wear's operator table: its WEAR_MODES bounded modes, then the stretch and the shift."""
EDGE_SHIFT_LIMIT = 0.25
"""The largest stretch or shift of the patch's ends the wear takes, in units of a: the correction is first order
(1 um of relief at 10-20 mm moves them by 0.004-0.018 a)."""
TRANSVERSE_POINTS = 48
"""Gauss-Legendre points across a cell's half-width (the log singularity of the cell's own displacement is at
the end of the interval, where Gauss-Legendre converges)."""


def strip_influence(x_m, half_widths_m, contact_modulus_pa):
    """K (n x n): the centre-line displacement at x_i (m) per unit pressure q_j (Pa) on cell j (|x - x_j| <= dx/2,
    spread as sqrt(1 - y^2 / b_j^2) across |y| <= b_j), of both bodies together (E* their contact modulus)."""
    x = np.asarray(x_m, dtype=np.float64)
    dx = float(x[1] - x[0]) if x.size > 1 else 1.0
    nodes, weights = np.polynomial.legendre.leggauss(TRANSVERSE_POINTS)
    theta = 0.25 * np.pi * (nodes + 1.0)  # (0, pi / 2)
    w_theta = 0.25 * np.pi * weights
    s = x[:, None] - x[None, :]
    k = np.zeros((x.size, x.size))
    for t, wt in zip(theta, w_theta):
        y = half_widths_m[None, :] * np.sin(t)
        along = np.arcsinh((s + 0.5 * dx) / y) - np.arcsinh((s - 0.5 * dx) / y)
        k += wt * np.cos(t) ** 2 * along
    return 2.0 * half_widths_m[None, :] * k / (np.pi * contact_modulus_pa)


def wheel_drop_m(x_m, x_wheel_m, wheel_radius_m):
    """The wheel's surface above its lowest point at x (m): the parabola (x - X)^2 / (2 R) of the equivalent
    ellipse's gap (physics.equivalent_ellipse)."""
    return (np.asarray(x_m, dtype=np.float64) - x_wheel_m) ** 2 / (2.0 * wheel_radius_m)


def patch_residual(x_m, relief_m, centre_m, a_m):
    """The relief less its least-squares fit by a constant and a parabola about the patch's centre: what the
    ellipse does not already carry (its approach and its curvature). The odd part stays: a tilt of the gap
    about the ellipse's centre (its centre is not the vertex of the gap's fit) moves the pressure toward the
    true centroid, which the half-space's response to it does."""
    t = (np.asarray(x_m, dtype=np.float64) - centre_m) / a_m
    design = np.stack([np.ones_like(t), t * t], axis=1)
    coefficients, *_ = np.linalg.lstsq(design, relief_m, rcond=None)
    return relief_m - design @ coefficients


def resolved_pressure(x_m, height_m, a_m, b_m, centre_m, p0_pa, contact_modulus_pa, x_wheel_m, wheel_radius_m):
    """The centre-line pressure on the grid x_m (Pa) of an elliptical patch (a, b, centre, peak p0) on a rail of
    heights height_m (m) under the wheel of radius R whose lowest point is above x_wheel_m: the ellipse's plus the
    half-space response to the relief inside the patch (the rail's heights less the wheel's, patch_residual), the
    load kept; and the change of approach (m) that goes with it."""
    x = np.asarray(x_m, dtype=np.float64)
    xi = (x - centre_m) / a_m
    ellipse = p0_pa * np.sqrt(np.maximum(1.0 - xi * xi, 0.0))
    inside = np.flatnonzero(np.abs(xi) < 1.0)
    if inside.size < 4:
        return ellipse, 0.0
    xs = x[inside]
    gap = np.asarray(height_m, dtype=np.float64)[inside] - wheel_drop_m(xs, x_wheel_m, wheel_radius_m)
    relief = patch_residual(xs, gap, centre_m, a_m)
    half_widths = b_m * np.sqrt(1.0 - xi[inside] ** 2)
    dx = float(x[1] - x[0])
    basis = bounded_basis(xi[inside], min(MODES, inside.size // 3))
    response = strip_influence(xs, half_widths, contact_modulus_pa) @ basis
    load = (0.5 * np.pi * half_widths * dx) @ basis
    coefficients, approach = constrained_fit(response, relief, load)
    pressure = ellipse.copy()
    pressure[inside] = np.maximum(ellipse[inside] + basis @ coefficients, 0.0)
    return pressure, float(approach)


def chebyshev_u(xi, modes):
    """U_k(xi), k < modes (columns): the Chebyshev polynomials of the second kind, by their recurrence."""
    xi = np.atleast_1d(np.asarray(xi, dtype=np.float64))
    u = np.zeros((xi.size, modes))
    u[:, 0] = 1.0
    if modes > 1:
        u[:, 1] = 2.0 * xi
    for k in range(2, modes):
        u[:, k] = 2.0 * xi * u[:, k - 1] - u[:, k - 2]
    return u


def bounded_basis(xi, modes):
    """sqrt(1 - xi^2) U_k(xi), k < modes: pressures that vanish at the patch's ends as the ellipse's does (a
    free edge carries no singularity)."""
    xi = np.atleast_1d(np.asarray(xi, dtype=np.float64))
    return np.sqrt(np.maximum(1.0 - xi * xi, 0.0))[:, None] * chebyshev_u(xi, modes)


def edge_basis(xi_low, xi_high):
    """The cell means over [xi_low, xi_high] (within [-1, 1]) of 1 / sqrt(1 - xi^2) and xi / sqrt(1 - xi^2)
    (columns): the pressure of the patch's ends moving out by (stretch + shift) p0 at the leading end and
    (stretch - shift) p0 at the trailing one, in units of a, to first order (edge_shifts). Their integrable
    singularity at the ends is averaged exactly over each cell."""
    low, high = np.asarray(xi_low, dtype=np.float64), np.asarray(xi_high, dtype=np.float64)
    width = high - low
    return np.stack(
        [(np.arcsin(high) - np.arcsin(low)) / width, (np.sqrt(1.0 - low * low) - np.sqrt(1.0 - high * high)) / width],
        axis=1,
    )


def constrained_fit(response, relief, load):
    """The least-squares c and d of response c + d = relief with load . c = 0: c = N z over the null space N of
    the load, response scaled to the relief's unit so that the approach's column and the modes' weigh alike.
    ``relief`` one vector (c a vector, d a number) or one per column (a matrix: c a column and d an entry each,
    the linear map of :func:`mode_operator`)."""
    scale = float(np.max(np.abs(response))) or 1.0
    q, _ = np.linalg.qr(load[:, None], mode="complete")
    null = q[:, 1:]
    design = np.concatenate([response @ null / scale, np.ones((response.shape[0], 1))], axis=1)
    solution = np.linalg.lstsq(design, relief, rcond=None)[0]
    return null @ solution[:-1] / scale, solution[-1]


# ---------------------------------------------------------------- tabulated for the kernel

SAMPLES = 32
"""Points of the patch where the kernel samples the rail's relief: the cell centres of (-1, 1) in xi."""
BETA_MIN, BETA_MAX, BETA_COUNT = 0.2, 5.0, 33
"""The tabulated b / a, log-spaced (a patch outside is read at the nearest end)."""


RELIEF_PAD = 8
"""Relief cells beyond each end of the patch. The wear's fit reads the relief as the binomial mean of the
2 RELIEF_PAD + 1 cells (of 2 a / SAMPLES) about each sample point, which passes cos^(2 RELIEF_PAD)(pi cell /
wavelength) of a wave; under the passenger wheel (a = 7.1 mm, cells of 0.445 mm) 3e-4 of one of 1.5 mm, 0.014 of
2 mm, 0.17 of 3 mm, 0.53 of 5 mm, 0.86 of 10 mm, 0.96 of 20 mm. Read raw (or through a binomial of 9 cells), waves
of 1.5-3 mm grew in the wear loop through the edge modes, whose gain rises with the wavenumber: the ends of a real
contact do not follow such waves to first order (the gap there grows as the distance^(3/2)), and the slip zone's
deposit cannot place them."""
RELIEF_CELLS = SAMPLES + 2 * RELIEF_PAD
"""Cells of 2 a / SAMPLES the kernel samples the relief in: the patch's SAMPLES and RELIEF_PAD beyond each end."""


def sample_points():
    """xi of the SAMPLES points."""
    return -1.0 + (np.arange(SAMPLES) + 0.5) * 2.0 / SAMPLES


def mode_operator(beta, modes=MODES, edges=False):
    """The modes' coefficients per unit relief, of a patch a = 1, b = beta, E* = 1: :func:`resolved_pressure`'s
    solve on the sample points (the patch's SAMPLES cells), every step of it linear in the relief. The peak's fit
    (``edges`` False, rows x SAMPLES) reads the patch's cells as they are; the wear's (``edges`` True,
    rows x RELIEF_CELLS) also carries the two edge modes (edge_basis: the last two rows) and reads the relief
    smoothed, over the cells beyond the ends too (wear_smoothing)."""
    xi = sample_points()
    half_widths = beta * np.sqrt(1.0 - xi * xi)
    basis = bounded_basis(xi, modes)
    if edges:
        basis = np.concatenate([basis, edge_basis(xi - 1.0 / SAMPLES, xi + 1.0 / SAMPLES)], axis=1)
    response = strip_influence(xi, half_widths, 1.0) @ basis
    load = (0.5 * np.pi * half_widths * (2.0 / SAMPLES)) @ basis
    even = np.stack([np.ones_like(xi), xi * xi], axis=1)
    residual = np.eye(SAMPLES) - even @ np.linalg.pinv(even)  # patch_residual as a matrix
    operator, _ = constrained_fit(response, residual, load)
    return operator @ wear_smoothing() if edges else operator


def wear_smoothing():
    """(SAMPLES x RELIEF_CELLS) the relief the wear's fit reads at each sample point: the binomial mean of the
    2 RELIEF_PAD + 1 relief cells about it (RELIEF_PAD)."""
    weights = np.array([math.comb(2 * RELIEF_PAD, i) for i in range(2 * RELIEF_PAD + 1)]) / 4.0**RELIEF_PAD
    smoothing = np.zeros((SAMPLES, RELIEF_CELLS))
    for j in range(SAMPLES):
        smoothing[j, j : j + 2 * RELIEF_PAD + 1] = weights
    return smoothing


@functools.lru_cache(maxsize=4)
def operator_table(modes=MODES, edges=False):
    """(BETA_COUNT x rows x cells) :func:`mode_operator` at log-spaced b / a from BETA_MIN to BETA_MAX (about
    0.1 s; built once per process and fit: MODES for the peak, wear_operator_table for the wear)."""
    table = np.stack([mode_operator(beta, modes, edges) for beta in np.geomspace(BETA_MIN, BETA_MAX, BETA_COUNT)])
    table.flags.writeable = False
    return table


def wear_operator_table():
    """The wear's table (BETA_COUNT x WEAR_ROWS x RELIEF_CELLS): WEAR_MODES bounded modes and the two edge modes,
    from the smoothed relief."""
    return operator_table(WEAR_MODES, edges=True)


def edge_shifts(modes, p0_pa):
    """(stretch, shift) of the patch's ends, in units of a, from a wear fit's coefficients (WEAR_ROWS, Pa): its
    edge modes' over p0, each held within +-EDGE_SHIFT_LIMIT. The leading end moves out by stretch + shift, the
    trailing one by stretch - shift: near an end p0 sqrt(1 - xi^2) with the end moved out by e is, to first order,
    that plus p0 e / sqrt(2 (1 - |xi|)), which is what the edge modes' coefficients carry there."""
    limit = EDGE_SHIFT_LIMIT
    return (
        min(max(float(modes[WEAR_MODES]) / p0_pa, -limit), limit),
        min(max(float(modes[WEAR_MODES + 1]) / p0_pa, -limit), limit),
    )


def beta_position(beta):
    """(k, w): b / a lies between tables k and k + 1, a fraction w of the way in log b / a (held at the ends)."""
    t = (np.log(beta) - np.log(BETA_MIN)) / (np.log(BETA_MAX) - np.log(BETA_MIN)) * (BETA_COUNT - 1)
    t = min(max(t, 0.0), BETA_COUNT - 1.0)
    k = min(int(np.floor(t)), BETA_COUNT - 2)
    return k, t - k


def tabulated_modes(table, height, x0_m, dx_m, a_m, b_m, centre_m, contact_modulus_pa, x_wheel_m, wheel_radius_m):
    """The modes' coefficients (Pa) of the pressure change of a patch (a, b, centre) on the rail of heights
    ``height`` on the grid (x0, dx) under the wheel (lowest above x_wheel_m, radius R), from the operator table:
    the twin of :func:`relief_modes_ti`. The relief of each of the table's cells (the patch's SAMPLES, and for the
    wear's table RELIEF_PAD more beyond each end) is the rail's mean height over
    the cell (from the exact integral of the piecewise-linear heights: what the grid carries shorter than a cell
    averages out instead of aliasing onto the modes) less the height at the centre (the fit removes any constant;
    less of the rail's level cancels in the sums) and less the wheel's at the cell's centre (its mean over the
    cell differs by the same constant in every cell)."""
    integral = cumulative_integral(height, dx_m)
    level = height_at(height, x0_m, dx_m, centre_m)
    width = 2.0 * a_m / SAMPLES
    cells = table.shape[2]
    xi_edges = -1.0 + (np.arange(cells + 1) - (cells - SAMPLES) // 2) * 2.0 / SAMPLES
    edges = [integral_at(height, integral, x0_m, dx_m, centre_m + a_m * xi) for xi in xi_edges]
    wheel = wheel_drop_m(centre_m + a_m * 0.5 * (xi_edges[1:] + xi_edges[:-1]), x_wheel_m, wheel_radius_m)
    relief = np.array([(edges[j + 1] - edges[j]) / width - level - wheel[j] for j in range(cells)])
    k, w = beta_position(b_m / a_m)
    operator = (1.0 - w) * table[k] + w * table[k + 1]
    modes = np.zeros(table.shape[1])
    for j in range(cells):  # the kernel's order
        modes += operator[:, j] * relief[j]
    return contact_modulus_pa / a_m * modes


def mode_sum(modes, xi):
    """sum c_k U_k(xi) (Pa): the pressure change over the ellipse's shape sqrt(1 - xi^2), smooth to the patch's
    edge (the resolved pressure is the ellipse's p0 sqrt(1 - xi^2) times 1 + mode_sum / p0)."""
    return chebyshev_u(xi, modes.size) @ modes


def pressure_change(modes, xi):
    """The pressure change (Pa) at xi of the modes' coefficients: sqrt(1 - xi^2) sum c_k U_k(xi)."""
    return bounded_basis(xi, modes.size) @ modes


def resolved_peak(modes, p0_pa):
    """The peak of the resolved centre-line pressure, over xi = 0 and the sample points: the twin of
    :func:`resolved_peak_ti` (on a smooth rail the modes vanish and the peak is p0)."""
    xi = np.concatenate([[0.0], sample_points()])
    return float(np.max(p0_pa * np.sqrt(1.0 - xi * xi) + pressure_change(modes, xi)))


@ti.func
def mode_sum_ti(modes: ti.template(), xi: ti.f64, count: ti.template()) -> ti.f64:
    """Twin of :func:`mode_sum` at one xi, of ``count`` modes (the U_k by their recurrence)."""
    u_prev, u = 0.0, 1.0
    total = 0.0
    for k in ti.static(range(count)):
        total += modes[k] * u
        u_prev, u = u, 2.0 * xi * u - u_prev
    return total


@ti.func
def pressure_change_ti(modes: ti.template(), xi: ti.f64) -> ti.f64:
    """Twin of :func:`pressure_change` at one xi in [-1, 1], of MODES modes."""
    return ti.sqrt(ti.max(1.0 - xi * xi, 0.0)) * mode_sum_ti(modes, xi, MODES)


@ti.func
def beta_position_ti(beta: ti.f64):
    """Twin of :func:`beta_position`."""
    t = (ti.log(beta) - ti.log(BETA_MIN)) / (ti.log(BETA_MAX) - ti.log(BETA_MIN)) * (BETA_COUNT - 1)
    t = ti.min(ti.max(t, 0.0), BETA_COUNT - 1.0)
    k = ti.min(ti.cast(ti.floor(t), ti.i32), BETA_COUNT - 2)
    return k, t - k


@ti.func
def relief_modes_ti(
    table: ti.template(),
    wear_table: ti.template(),
    rows: ti.template(),
    profile: ProfileRow,
    a: ti.f64,
    b: ti.f64,
    centre: ti.f64,
    contact_modulus: ti.f64,
    x_wheel: ti.f64,
    wheel_radius: ti.f64,
):
    """Twin of :func:`tabulated_modes` on a member's profile in the contact rows, by both tables at once (one
    sampling of the relief): (MODES modes of ``table``, WEAR_ROWS of ``wear_table``)."""
    k, w = beta_position_ti(b / a)
    level = height_at_ti(rows, profile.r, profile.height, profile.x0, profile.dx, centre)
    width = 2.0 * a / SAMPLES
    modes = ti.Vector([0.0] * MODES)
    wear_modes = ti.Vector([0.0] * WEAR_ROWS)
    lower = integral_at_ti(
        rows,
        profile.r,
        profile.height,
        profile.integral,
        profile.x0,
        profile.dx,
        centre + a * (-1.0 - RELIEF_PAD * 2.0 / SAMPLES),
    )
    for j in range(RELIEF_CELLS):
        upper = integral_at_ti(
            rows,
            profile.r,
            profile.height,
            profile.integral,
            profile.x0,
            profile.dx,
            centre + a * (-1.0 + (j + 1 - RELIEF_PAD) * 2.0 / SAMPLES),
        )
        x = centre + a * (-1.0 + (j + 0.5 - RELIEF_PAD) * 2.0 / SAMPLES) - x_wheel
        relief = (upper - lower) / width - level - x * x / (2.0 * wheel_radius)
        lower = upper
        if j >= RELIEF_PAD and j < RELIEF_PAD + SAMPLES:  # the peak's fit reads the patch's cells
            for i in ti.static(range(MODES)):
                modes[i] += ((1.0 - w) * table[k, i, j - RELIEF_PAD] + w * table[k + 1, i, j - RELIEF_PAD]) * relief
        for i in ti.static(range(WEAR_ROWS)):
            wear_modes[i] += ((1.0 - w) * wear_table[k, i, j] + w * wear_table[k + 1, i, j]) * relief
    return contact_modulus / a * modes, contact_modulus / a * wear_modes


@ti.func
def resolved_peak_ti(modes: ti.template(), p0: ti.f64) -> ti.f64:
    """Twin of :func:`resolved_peak`."""
    peak = p0 + pressure_change_ti(modes, 0.0)
    for j in range(SAMPLES):
        xi = -1.0 + (j + 0.5) * 2.0 / SAMPLES
        peak = ti.max(peak, p0 * ti.sqrt(1.0 - xi * xi) + pressure_change_ti(modes, xi))
    return peak


@ti.func
def edge_shifts_ti(modes: ti.template(), p0: ti.f64):
    """Twin of :func:`edge_shifts`."""
    limit = EDGE_SHIFT_LIMIT
    return (
        ti.min(ti.max(modes[WEAR_MODES] / p0, -limit), limit),
        ti.min(ti.max(modes[WEAR_MODES + 1] / p0, -limit), limit),
    )
