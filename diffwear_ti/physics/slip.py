"""Slip and traction along the contact centre line (docs/model.md section 5; the paper's Eqs. 2-4).

Local x in (-a0, a0), leading edge +a0. p(x) = p0 sqrt(1 - x^2/a0^2).
K = 2 (1 - nu) mu p0 / (c_x G a0), d0 = |xi| / K (half-length of the slip zone):
- partial slip, d0 < a0: s = K sqrt((x - d0)^2 - (a0 - d0)^2) on [-a0, 2 d0 - a0], 0 elsewhere;
- full slip, d0 >= a0: s = |xi| - K x.
s is the slip velocity over V, dimensionless and >= 0 (its direction is sign(xi)).
With c_x = 1 this is Carter's exact 2D solution.
"""

import numpy as np
import taichi as ti


def slip_gradient(p0_pa, a0_m, friction_coefficient, shear_modulus_pa, poisson_ratio, cx):
    """K = 2 (1 - nu) mu p0 / (c_x G a0), 1/m."""
    return (
        2.0
        * (1.0 - poisson_ratio)
        * friction_coefficient
        * np.asarray(p0_pa, dtype=np.float64)
        / (np.asarray(cx, dtype=np.float64) * shear_modulus_pa * np.asarray(a0_m, dtype=np.float64))
    )


def slip_half_length(creepage, slip_gradient_1_m):
    """d0 = |xi| / K, m."""
    return np.abs(np.asarray(creepage, dtype=np.float64)) / np.asarray(slip_gradient_1_m, dtype=np.float64)


def pressure(x_m, p0_pa, a0_m):
    """Hertz pressure on the centre line, Pa (zero outside the patch)."""
    x = np.asarray(x_m, dtype=np.float64)
    r = 1.0 - (x / a0_m) ** 2
    return np.asarray(p0_pa) * np.sqrt(np.clip(r, 0.0, None))


def slip(x_m, creepage, a0_m, slip_gradient_1_m):
    """Dimensionless slip s(x) >= 0 along the centre line; zero in stick and outside the patch."""
    x = np.asarray(x_m, dtype=np.float64)
    k = np.asarray(slip_gradient_1_m, dtype=np.float64)
    xi = np.abs(np.asarray(creepage, dtype=np.float64))
    d0 = xi / k
    inside = np.abs(x) <= a0_m
    partial = d0 < a0_m
    arg = (x - d0) ** 2 - (a0_m - d0) ** 2
    s_partial = np.where((x <= 2.0 * d0 - a0_m) & (arg > 0), k * np.sqrt(np.clip(arg, 0.0, None)), 0.0)
    s_full = np.clip(xi - k * x, 0.0, None)
    return np.where(inside, np.where(partial, s_partial, s_full), 0.0)


def traction(x_m, p0_pa, a0_m, d0_m, friction_coefficient):
    """Tangential traction q(x), Pa, implied by the slip solution (Carter's distribution).

    mu p in the slip zone; in the stick zone [2 d0 - a0, a0] (centre d0, half-length
    c = a0 - d0) the Hertz-shaped correction mu p0 (c/a0) sqrt(1 - ((x - d0)/c)^2) is
    taken off. Integrates to mu N (1 - (1 - d0/a0)^2) per unit width.
    """
    x = np.asarray(x_m, dtype=np.float64)
    d0 = np.minimum(np.asarray(d0_m, dtype=np.float64), a0_m)
    c = a0_m - d0
    full = friction_coefficient * pressure(x, p0_pa, a0_m)
    safe_c = np.where(c > 0, c, 1.0)
    corr = friction_coefficient * p0_pa * (c / a0_m) * np.sqrt(np.clip(1.0 - ((x - d0) / safe_c) ** 2, 0.0, None))
    return full - np.where(c > 0, corr, 0.0)


def pressure_slip_antiderivative(x_m, p0_pa, a0_m, d0_m, creepage, slip_gradient_1_m):
    """G(x) with dG/dx = p(x) s(x) (Pa), zero at the trailing edge -a0.

    Closed form (elementary), so the wear of any stretch of the patch is exact:
    - partial slip (d0 < a0), with u = x + a0 = d0 (1 + sin theta) on the slip zone:
      p s = (p0 K / a0) (a0 - x) sqrt((x + a0)(2 d0 - a0 - x)),
      G = (p0 K / a0) [(2 a0 - d0) d0^2 (theta + sin theta cos theta) / 2 + d0^3 cos^3 theta / 3] - G(-a0);
    - full slip, with x = a0 sin theta:
      G = p0 a0 [|xi| (theta + sin theta cos theta) / 2 + K a0 cos^3 theta / 3] - G(-a0).
    x is clipped to the slip zone (G is constant beyond it). The wear takes its differences over the
    slip zone's sub-intervals term by term (:func:`slip_zone_masses`).
    """
    x = np.asarray(x_m, dtype=np.float64)
    k = slip_gradient_1_m
    xi = np.abs(creepage)
    if d0_m < a0_m:
        d = d0_m
        sin_t = np.clip((x + a0_m - d) / d, -1.0, 1.0)
        cos_t = np.sqrt(1.0 - sin_t * sin_t)
        arc = 0.5 * (np.arcsin(sin_t) + sin_t * cos_t) + QUARTER_PI
        return p0_pa * k / a0_m * ((2 * a0_m - d) * d * d * arc + d * d * d * cos_t * cos_t * cos_t / 3.0)
    sin_t = np.clip(x / a0_m, -1.0, 1.0)
    cos_t = np.sqrt(1.0 - sin_t * sin_t)
    arc = 0.5 * (np.arcsin(sin_t) + sin_t * cos_t) + QUARTER_PI
    return p0_pa * a0_m * (xi * arc + k * a0_m * cos_t * cos_t * cos_t / 3.0)


QUARTER_PI = 0.7853981633974483
"""pi/4: minus the value of (theta + sin theta cos theta)/2 at the trailing edge, theta = -pi/2."""


def slip_zone_angle_steps(n):
    """(d_arc, d_cube): the increments of (theta + sin theta cos theta)/2 and of cos^3 theta / 3, the two terms
    of G (:func:`pressure_slip_antiderivative`), over each of n equal sub-intervals of the slip zone.

    In both regimes the slip zone is theta in [-pi/2, pi/2] with x linear in sin theta (x + a0 = d0 (1 + sin)
    in partial slip, x = a0 sin in full slip), so equal sub-intervals in x have the same edge angles,
    sin theta = -1 + 2 q / n, whatever the patch: the arcsines are the same for every step and every patch."""
    sin_t = -1.0 + 2.0 * np.arange(n + 1, dtype=np.float64) / n
    cos_t = np.sqrt(1.0 - sin_t * sin_t)
    arc = 0.5 * (np.arcsin(sin_t) + sin_t * cos_t)
    return np.diff(arc), np.diff(cos_t * cos_t * cos_t / 3.0)


def slip_zone_masses(p0_pa, a0_m, d0_m, creepage, slip_gradient_1_m, d_arc, d_cube):
    """The integral of p s (Pa m) over each equal sub-interval of the slip zone, from its angle steps
    (:func:`slip_zone_angle_steps`): the differences of :func:`pressure_slip_antiderivative` at the
    sub-intervals' edges, taken term by term, so without their cancellation. The kernel's twin is
    :func:`slip_zone_mass_ti` (same arithmetic)."""
    k, xi = slip_gradient_1_m, abs(creepage)
    d_arc, d_cube = np.asarray(d_arc, dtype=np.float64), np.asarray(d_cube, dtype=np.float64)
    if d0_m < a0_m:
        d = d0_m
        return p0_pa * k / a0_m * ((2 * a0_m - d) * d * d * d_arc + d * d * d * d_cube)
    return p0_pa * a0_m * (xi * d_arc + k * a0_m * d_cube)


@ti.func
def slip_zone_mass_ti(
    p0: ti.f64, a0: ti.f64, d0: ti.f64, xi: ti.f64, k: ti.f64, d_arc: ti.f64, d_cube: ti.f64
) -> ti.f64:
    """Twin of one entry of :func:`slip_zone_masses` (xi >= 0)."""
    result = 0.0
    if d0 < a0:
        result = p0 * k / a0 * ((2 * a0 - d0) * d0 * d0 * d_arc + d0 * d0 * d0 * d_cube)
    else:
        result = p0 * a0 * (xi * d_arc + k * a0 * d_cube)
    return result


@ti.func
def slip_ti(x: ti.f64, xi: ti.f64, a0: ti.f64, k: ti.f64) -> ti.f64:
    """Twin of :func:`slip` for one position (xi = |creepage|)."""
    d0 = xi / k
    result = 0.0
    if ti.abs(x) <= a0:
        if d0 < a0:
            arg = (x - d0) * (x - d0) - (a0 - d0) * (a0 - d0)
            if x <= 2.0 * d0 - a0 and arg > 0.0:
                result = k * ti.sqrt(arg)
        else:
            result = ti.max(xi - k * x, 0.0)
    return result


@ti.func
def pressure_ti(x: ti.f64, p0: ti.f64, a0: ti.f64) -> ti.f64:
    """Twin of :func:`pressure` for one position."""
    return p0 * ti.sqrt(ti.max(1.0 - (x / a0) * (x / a0), 0.0))


@ti.func
def slip_gradient_ti(p0: ti.f64, a0: ti.f64, mu: ti.f64, shear_modulus: ti.f64, nu: ti.f64, cx: ti.f64) -> ti.f64:
    """Twin of :func:`slip_gradient`."""
    return 2.0 * (1.0 - nu) * mu * p0 / (cx * shear_modulus * a0)


def slip_zone(a0_m, d0_m):
    """(start, end) of the slip zone in local x: [-a0, 2 d0 - a0] in partial slip, the patch in full slip."""
    return -a0_m, min(2.0 * d0_m - a0_m, a0_m)
