"""Hertz contact ellipse and Kalker's creepage coefficient C11 (float64 references).

Curvatures (MODEL.md section 3): along the rail A = (1/R_wheel - Z''(X+S)) / 2,
across it B = (1/R_rail,t + 1/R_wheel,t) / 2, Z'' the rail's longitudinal
curvature (a crest has Z'' < 0 and stiffens the contact). Both bodies are
steel with the same E and nu: 1/E* = 2 (1 - nu^2) / E.

For semi-axes a >= b and eccentricity e^2 = 1 - b^2/a^2 (Johnson, Contact
Mechanics, section 4.2), with K, E the complete elliptic integrals of modulus e:

    B / A = ((a/b)^2 E - K) / (K - E)
    a^3   = 3 N (K - E) / (2 pi A E* e^2)
    p0    = 3 N / (2 pi a b)
    delta = 3 N K / (2 pi a E*)           (approach of the two bodies)

so N = C_H delta^(3/2) with C_H = N / delta^(3/2), independent of N.
"""

from __future__ import annotations

import functools

import numpy as np

from ..constants import contact_modulus_pa

_AGM_ITERATIONS = 8  # quadratic convergence: 8 steps reach float64 for m up to 1 - 1e-12


def elliptic_ke(m):
    """Complete elliptic integrals K(m) and E(m), parameter m = k^2 in [0, 1), by the AGM."""
    m = np.asarray(m, dtype=np.float64)
    a = np.ones_like(m)
    g = np.sqrt(1.0 - m)
    c2_sum = 0.5 * m  # sum over n of 2^(n-1) c_n^2, starting with c_0^2 = m
    power = 0.5
    for _ in range(_AGM_ITERATIONS):
        c = 0.5 * (a - g)
        a, g = 0.5 * (a + g), np.sqrt(a * g)
        power *= 2.0
        c2_sum = c2_sum + power * c * c
    k = np.pi / (2.0 * a)
    return k, k * (1.0 - c2_sum)


def _k_minus_e_over_m(m, k, e):
    """(K - E) / m, with its series near m = 0 where the difference cancels."""
    small = m < 1e-6
    safe_m = np.where(small, 1.0, m)
    series = np.pi / 4.0 * (1.0 + 0.375 * m)
    return np.where(small, series, (k - e) / safe_m)


def _ratio_b_over_a(m):
    """Curvature ratio B/A (>= 1) of an ellipse with a >= b and m = e^2."""
    k, e = elliptic_ke(m)
    k_minus_e = _k_minus_e_over_m(m, k, e) * m
    small = m < 1e-6
    # (E/(1-m) - K) / (K - E): both go like pi m / 4 near m = 0, where the ratio is 1 + 3m/4
    num = e / (1.0 - m) - k
    return np.where(small, 1.0 + 0.75 * m, num / np.where(small, 1.0, k_minus_e))


def _solve_eccentricity(ratio):
    """m = e^2 such that B/A = ratio (>= 1), by bisection on log(1 - m) (monotone, robust)."""
    ratio = np.asarray(ratio, dtype=np.float64)
    lo = np.full(ratio.shape, -60.0)  # log(1 - m): m = 1 - e^-60 (b/a ~ 1e-13)
    hi = np.zeros(ratio.shape)  # m = 0
    for _ in range(56):  # 60 / 2^56 < 1e-15 in log(1 - m)
        mid = 0.5 * (lo + hi)
        m = -np.expm1(mid)
        too_round = _ratio_b_over_a(m) < ratio
        hi = np.where(too_round, mid, hi)
        lo = np.where(too_round, lo, mid)
    return -np.expm1(0.5 * (lo + hi))


def hertz_ellipse(normal_force_n, curvature_a_1_m, curvature_b_1_m, youngs_modulus_pa, poisson_ratio):
    """Hertz solution for an elliptical contact.

    normal_force_n: N (>= 0; zero gives a zero patch);
    curvature_a_1_m: A, half the relative curvature along the rail, 1/m (> 0);
    curvature_b_1_m: B, half the relative curvature across the rail, 1/m (> 0).
    Returns a dict of arrays: ``a_m`` (semi-axis along the rail), ``b_m`` (across),
    ``p0_pa`` (peak pressure), ``approach_m`` (delta) and ``hertz_constant_n_m15``
    (C_H in N = C_H delta^1.5).
    """
    n = np.asarray(normal_force_n, dtype=np.float64)
    A = np.asarray(curvature_a_1_m, dtype=np.float64)
    B = np.asarray(curvature_b_1_m, dtype=np.float64)
    if np.any(~np.isfinite(A)) or np.any(A <= 0):
        raise ValueError("curvature_a_1_m: must be finite and > 0 (a concave rail at least as curved as the wheel "
                         "gives no single Hertz contact)")
    if np.any(~np.isfinite(B)) or np.any(B <= 0):
        raise ValueError("curvature_b_1_m: must be finite and > 0")
    if np.any(n < 0) or np.any(~np.isfinite(n)):
        raise ValueError("normal_force_n: must be finite and >= 0")
    n, A, B = np.broadcast_arrays(n, A, B)
    e_star = contact_modulus_pa(youngs_modulus_pa, poisson_ratio)
    along_is_long = A <= B  # the smaller curvature gives the longer semi-axis
    small_c = np.where(along_is_long, A, B)
    large_c = np.where(along_is_long, B, A)
    m = _solve_eccentricity(large_c / small_c)
    k, e = elliptic_ke(m)
    k_minus_e_over_m = _k_minus_e_over_m(m, k, e)
    long_axis = np.cbrt(3.0 * n * k_minus_e_over_m / (2.0 * np.pi * small_c * e_star))
    short_axis = long_axis * np.sqrt(1.0 - m)
    a = np.where(along_is_long, long_axis, short_axis)
    b = np.where(along_is_long, short_axis, long_axis)
    positive = long_axis > 0
    area_term = np.where(positive, np.pi * a * b, 1.0)
    p0 = np.where(positive, 3.0 * n / (2.0 * area_term), 0.0)
    approach = np.where(positive, 3.0 * n * k / (2.0 * np.pi * np.where(positive, long_axis, 1.0) * e_star), 0.0)
    # C_H from a unit load: a ~ N^(1/3), delta ~ N^(2/3)
    unit_long = np.cbrt(3.0 * k_minus_e_over_m / (2.0 * np.pi * small_c * e_star))
    unit_approach = 3.0 * k / (2.0 * np.pi * unit_long * e_star)
    hertz_constant = 1.0 / unit_approach**1.5
    return dict(a_m=a, b_m=b, p0_pa=p0, approach_m=approach, hertz_constant_n_m15=hertz_constant)


def wheel_rail_curvatures(wheel_radius_m, rail_curvature_1_m, rail_crown_radius_m, wheel_transverse_radius_m=np.inf):
    """Hertz curvatures (A along the rail, B across it), 1/m, from the radii and the rail's Z''.

    rail_curvature_1_m is Z''(X+S) (positive where the rail is concave, a dip).
    """
    A = 0.5 * (1.0 / np.asarray(wheel_radius_m, dtype=np.float64) - np.asarray(rail_curvature_1_m, dtype=np.float64))
    B = 0.5 * (1.0 / rail_crown_radius_m + 1.0 / np.asarray(wheel_transverse_radius_m, dtype=np.float64))
    return A, B


# ---------------------------------------------------------------- Kalker's C11

# Kalker's table of creepage coefficients (J.J. Kalker, "On the rolling contact of
# two elastic bodies in the presence of dry friction", 1967; as tabulated in
# Kalker 1990 and Johnson's Contact Mechanics), C11 for nu = 0, 0.25, 0.5.
# One block by g = a/b <= 1 (g = 0 is the exact limit pi^2/(4(1 - nu))), one by g = b/a <= 1.
_KALKER_NU = np.array([0.0, 0.25, 0.5])
_KALKER_A_OVER_B = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
_KALKER_C11_A_OVER_B = np.array([
    [np.pi**2 / 4, 2.51, 2.59, 2.68, 2.78, 2.88, 2.98, 3.09, 3.19, 3.29, 3.40],
    [np.pi**2 / 3, 3.31, 3.37, 3.44, 3.53, 3.62, 3.72, 3.81, 3.91, 4.01, 4.12],
    [np.pi**2 / 2, 4.85, 4.81, 4.80, 4.82, 4.83, 4.91, 4.97, 5.05, 5.12, 5.20],
])
_KALKER_B_OVER_A = np.array([1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1])
_KALKER_C11_B_OVER_A = np.array([
    [3.40, 3.51, 3.65, 3.82, 4.06, 4.37, 4.84, 5.57, 6.96, 10.7],
    [4.12, 4.22, 4.36, 4.54, 4.78, 5.10, 5.57, 6.34, 7.78, 11.7],
    [5.20, 5.30, 5.42, 5.58, 5.82, 6.12, 6.57, 7.34, 8.82, 12.9],
])


def _kalker_table_at(a_over_b):
    """C11 at the three tabulated nu for each a/b: piecewise linear in a/b (a/b <= 1) or in b/a (a/b > 1).

    Beyond the table (a/b > 10) the last segment is extended linearly in b/a towards b/a = 0.
    """
    g = np.asarray(a_over_b, dtype=np.float64)
    out = np.empty(g.shape + (3,))
    short = g <= 1.0
    inv = 1.0 / np.where(short, 1.0, g)
    for j in range(3):
        low = np.interp(np.minimum(g, 1.0), _KALKER_A_OVER_B, _KALKER_C11_A_OVER_B[j])
        # b/a table is decreasing: interpolate on the reversed arrays
        x, y = _KALKER_B_OVER_A[::-1], _KALKER_C11_B_OVER_A[j][::-1]
        high = np.interp(inv, x, y)
        beyond = inv < x[0]
        slope = (y[1] - y[0]) / (x[1] - x[0])
        high = np.where(beyond, y[0] + slope * (inv - x[0]), high)
        out[..., j] = np.where(short, low, high)
    return out


def kalker_c11(a_over_b, poisson_ratio):
    """Kalker's longitudinal creepage coefficient C11(a/b, nu), a along the rolling direction.

    Interpolation: linear in a/b (or b/a) along the table; across nu, linear in
    1/(1 - nu), the variable in which the a/b -> 0 limit pi^2/(4(1 - nu)) is exact.
    """
    nu = np.asarray(poisson_ratio, dtype=np.float64)
    if np.any((nu < 0) | (nu > 0.5)):
        raise ValueError("poisson_ratio: Kalker's table covers 0 <= nu <= 0.5")
    g = np.asarray(a_over_b, dtype=np.float64)
    if np.any(~np.isfinite(g)) or np.any(g < 0):
        raise ValueError("a_over_b: must be finite and >= 0")
    table = _kalker_table_at(g)
    x_nodes = 1.0 / (1.0 - _KALKER_NU)
    x = 1.0 / (1.0 - nu)
    upper = x > x_nodes[1]
    w = np.where(upper, (x - x_nodes[1]) / (x_nodes[2] - x_nodes[1]), (x - x_nodes[0]) / (x_nodes[1] - x_nodes[0]))
    lo = np.where(upper, table[..., 1], table[..., 0])
    hi = np.where(upper, table[..., 2], table[..., 1])
    return lo + w * (hi - lo)


def strip_slip_coefficient(a_over_b, poisson_ratio, cx_mode="kalker"):
    """The slip-zone coefficient c_x of MODEL.md section 5.

    ``kalker``: c_x = C11 * 4 (1 - nu) / pi^2, which makes the strip's small-creepage
    stiffness equal Kalker's and tends to 1 as a/b -> 0; ``carter``: c_x = 1.
    """
    if cx_mode == "carter":
        return np.ones_like(np.asarray(a_over_b, dtype=np.float64))
    if cx_mode != "kalker":
        raise ValueError(f"cx_mode: must be 'kalker' or 'carter', got {cx_mode!r}")
    return kalker_c11(a_over_b, poisson_ratio) * 4.0 * (1.0 - np.asarray(poisson_ratio)) / np.pi**2


_TABLE_LOG_RATIO_MAX = np.log(1.0e4)
_TABLE_POINTS = 20001


@functools.lru_cache(maxsize=1)
def _unit_table():
    """Exact Hertz shape factors on a fine grid of log(curvature ratio): ((K - E)/m)^(1/3), sqrt(1 - m), K."""
    log_ratio = np.linspace(0.0, _TABLE_LOG_RATIO_MAX, _TABLE_POINTS)
    m = _solve_eccentricity(np.exp(log_ratio))
    k, e = elliptic_ke(m)
    return log_ratio, np.cbrt(_k_minus_e_over_m(m, k, e)), np.sqrt(1.0 - m), k


def hertz_ellipse_tabulated(normal_force_n, curvature_a_1_m, curvature_b_1_m, youngs_modulus_pa, poisson_ratio):
    """:func:`hertz_ellipse` with the eccentricity taken from a table (linear in log of the curvature
    ratio, 20001 points up to 1e4): within 1e-7 of the exact solution, a hundred times faster.
    Used for the contact rows that are rebuilt every wear step."""
    n = np.asarray(normal_force_n, dtype=np.float64)
    A = np.asarray(curvature_a_1_m, dtype=np.float64)
    B = np.asarray(curvature_b_1_m, dtype=np.float64)
    if np.any(~np.isfinite(A)) or np.any(A <= 0):
        raise ValueError("curvature_a_1_m: must be finite and > 0")
    n, A, B = np.broadcast_arrays(n, A, B)
    along_is_long = A <= B
    small_c = np.where(along_is_long, A, B)
    large_c = np.where(along_is_long, B, A)
    log_ratio = np.log(large_c / small_c)
    if np.any(log_ratio > _TABLE_LOG_RATIO_MAX):
        raise ValueError("curvature ratio beyond 1e4: use hertz_ellipse")
    grid, f_long, f_short, f_k = _unit_table()
    fl, fs, fk = (np.interp(log_ratio, grid, f) for f in (f_long, f_short, f_k))
    e_star = contact_modulus_pa(youngs_modulus_pa, poisson_ratio)
    scale = np.cbrt(3.0 / (2.0 * np.pi * small_c * e_star))
    unit_long = scale * fl
    long_axis = unit_long * np.cbrt(n)
    short_axis = long_axis * fs
    a = np.where(along_is_long, long_axis, short_axis)
    b = np.where(along_is_long, short_axis, long_axis)
    positive = long_axis > 0
    p0 = np.where(positive, 3.0 * n / (2.0 * np.pi * np.where(positive, a * b, 1.0)), 0.0)
    unit_approach = 3.0 * fk / (2.0 * np.pi * unit_long * e_star)
    approach = unit_approach * np.cbrt(n) ** 2
    return dict(a_m=a, b_m=b, p0_pa=p0, approach_m=approach, hertz_constant_n_m15=1.0 / unit_approach**1.5)
