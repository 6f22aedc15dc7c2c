"""Hertz contact ellipse and Kalker's creepage coefficient C11 (float64 references).

Curvatures (docs/model.md section 3): along the rail A = (1/R_wheel - Z''(X+S)) / 2,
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

import functools

import numpy as np
import taichi as ti

from ..core.array_cache import cache_folder, cached_arrays, code_key, content_key, linear_algebra_key
from ..core.constants import PI, contact_modulus_pa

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


def eccentricity(ratio):
    """:func:`_solve_eccentricity`, kept for each single ratio it has solved: the ellipse's shape depends on the
    curvatures alone, so a Monte Carlo's passages of one wheel, each at its own drawn load, share one solve (56
    bisection steps of the elliptic integrals, some 2 ms), with the same bits."""
    ratio = np.asarray(ratio, dtype=np.float64)
    if ratio.ndim == 0:
        return np.float64(_eccentricity_of(float(ratio)))
    return _solve_eccentricity(ratio)


@functools.lru_cache(maxsize=4096)
def _eccentricity_of(ratio: float) -> float:
    return float(_solve_eccentricity(ratio))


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
        raise ValueError(
            "curvature_a_1_m: must be finite and > 0 (a concave rail at least as curved as the wheel "
            "gives no single Hertz contact)"
        )
    if np.any(~np.isfinite(B)) or np.any(B <= 0):
        raise ValueError("curvature_b_1_m: must be finite and > 0")
    if np.any(n < 0) or np.any(~np.isfinite(n)):
        raise ValueError("normal_force_n: must be finite and >= 0")
    n, A, B = np.broadcast_arrays(n, A, B)
    e_star = contact_modulus_pa(youngs_modulus_pa, poisson_ratio)
    along_is_long = A <= B  # the smaller curvature gives the longer semi-axis
    small_c = np.where(along_is_long, A, B)
    large_c = np.where(along_is_long, B, A)
    m = eccentricity(large_c / small_c)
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
    return {"a_m": a, "b_m": b, "p0_pa": p0, "approach_m": approach, "hertz_constant_n_m15": hertz_constant}


def wheel_rail_curvatures(wheel_radius_m, rail_curvature_1_m, rail_crown_radius_m, wheel_transverse_radius_m=np.inf):
    """Hertz curvatures (A along the rail, B across it), 1/m, from the radii and the rail's Z''.

    rail_curvature_1_m is Z''(X+S) (positive where the rail is concave, a dip). A negative
    wheel_transverse_radius_m is a hollow (concave) tread: a conformal pair, B = (1/R_rail - 1/|R_wheel|) / 2,
    which needs |R_wheel| > R_rail.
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
_KALKER_C11_A_OVER_B = np.array(
    [
        [np.pi**2 / 4, 2.51, 2.59, 2.68, 2.78, 2.88, 2.98, 3.09, 3.19, 3.29, 3.40],
        [np.pi**2 / 3, 3.31, 3.37, 3.44, 3.53, 3.62, 3.72, 3.81, 3.91, 4.01, 4.12],
        [np.pi**2 / 2, 4.85, 4.81, 4.80, 4.82, 4.83, 4.91, 4.97, 5.05, 5.12, 5.20],
    ]
)
_KALKER_B_OVER_A = np.array([1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1])
_KALKER_C11_B_OVER_A = np.array(
    [
        [3.40, 3.51, 3.65, 3.82, 4.06, 4.37, 4.84, 5.57, 6.96, 10.7],
        [4.12, 4.22, 4.36, 4.54, 4.78, 5.10, 5.57, 6.34, 7.78, 11.7],
        [5.20, 5.30, 5.42, 5.58, 5.82, 6.12, 6.57, 7.34, 8.82, 12.9],
    ]
)


def kalker_tables(poisson_ratio):
    """Kalker's table at one nu: (a/b nodes and C11 for a/b <= 1; b/a nodes, increasing, and C11 for a/b > 1),
    each as a (2, nodes) array. Across nu the table is interpolated linearly in 1/(1 - nu), the variable in
    which the a/b -> 0 limit pi^2/(4(1 - nu)) is exact."""
    nu = float(poisson_ratio)
    if not 0.0 <= nu <= 0.5:
        raise ValueError("poisson_ratio: Kalker's table covers 0 <= nu <= 0.5")
    x_nodes = 1.0 / (1.0 - _KALKER_NU)
    x = 1.0 / (1.0 - nu)
    j = 1 if x > x_nodes[1] else 0
    w = (x - x_nodes[j]) / (x_nodes[j + 1] - x_nodes[j])

    def at_nu(table):
        return table[j] + w * (table[j + 1] - table[j])

    short = np.vstack([_KALKER_A_OVER_B, at_nu(_KALKER_C11_A_OVER_B)])
    long_ = np.vstack([_KALKER_B_OVER_A[::-1], at_nu(_KALKER_C11_B_OVER_A)[::-1]])
    return short, long_


def kalker_c11(a_over_b, poisson_ratio):
    """Kalker's longitudinal creepage coefficient C11(a/b, nu), a along the rolling direction.

    Linear in a/b along the table for a/b <= 1, linear in b/a for a/b > 1 (beyond a/b = 10 the last
    segment is extended linearly in b/a towards b/a = 0); across nu see :func:`kalker_tables`.
    """
    g = np.asarray(a_over_b, dtype=np.float64)
    if np.any(~np.isfinite(g)) or np.any(g < 0):
        raise ValueError("a_over_b: must be finite and >= 0")
    short, long_ = kalker_tables(poisson_ratio)
    low = np.interp(np.minimum(g, 1.0), short[0], short[1])
    inv = 1.0 / np.where(g <= 1.0, 1.0, g)
    high = np.interp(inv, long_[0], long_[1])
    slope = (long_[1, 1] - long_[1, 0]) / (long_[0, 1] - long_[0, 0])
    high = np.where(inv < long_[0, 0], long_[1, 0] + slope * (inv - long_[0, 0]), high)
    return np.where(g <= 1.0, low, high)


def strip_slip_coefficient(a_over_b, poisson_ratio, cx_mode="kalker"):
    """The slip-zone coefficient c_x of docs/model.md section 5.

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


UNIT_TABLE_ROWS = ("log_ratio", "long_factor", "short_factor", "k")


@functools.lru_cache(maxsize=1)
def _unit_table():
    return kept_unit_table()


def kept_unit_table():
    """The Hertz shape factors of :func:`solve_unit_table` as a tuple of its ``UNIT_TABLE_ROWS``, solved once and
    kept between processes (core.array_cache: the file named by this module's code and NumPy's on this CPU)."""
    key = content_key(code_key(__file__), linear_algebra_key())
    table = cached_arrays(cache_folder() / f"hertz_unit_table_{key}.npz", solve_unit_table, UNIT_TABLE_ROWS)
    return tuple(table[name] for name in UNIT_TABLE_ROWS)


def solve_unit_table():
    """Exact Hertz shape factors on a fine grid of log(curvature ratio): ((K - E)/m)^(1/3), sqrt(1 - m), K, by the
    names ``UNIT_TABLE_ROWS``."""
    log_ratio = np.linspace(0.0, _TABLE_LOG_RATIO_MAX, _TABLE_POINTS)
    m = _solve_eccentricity(np.exp(log_ratio))
    k, e = elliptic_ke(m)
    rows = log_ratio, np.cbrt(_k_minus_e_over_m(m, k, e)), np.sqrt(1.0 - m), k
    return dict(zip(UNIT_TABLE_ROWS, rows))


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
    return {
        "a_m": a,
        "b_m": b,
        "p0_pa": p0,
        "approach_m": approach,
        "hertz_constant_n_m15": 1.0 / (unit_approach * np.sqrt(unit_approach)),
    }


# ---------------------------------------------------------------- Taichi twins (the contact-row kernel)


@ti.func
def interp_at_ti(table: ti.template(), x_row: ti.i32, y_row: ti.i32, n: ti.i32, x: ti.f64, lo: ti.i32) -> ti.f64:
    """np.interp's value at x in interval lo of the nodes ``table[x_row, :n]`` (lo from a search, -1 below the
    first node, n - 1 at or beyond the last): end values held outside, the node value on a node."""
    result = table[y_row, 0]
    if lo >= n - 1:
        result = table[y_row, n - 1]
    elif lo >= 0:
        if x == table[x_row, lo]:
            result = table[y_row, lo]
        else:
            slope = (table[y_row, lo + 1] - table[y_row, lo]) / (table[x_row, lo + 1] - table[x_row, lo])
            result = slope * (x - table[x_row, lo]) + table[y_row, lo]
    return result


@ti.func
def search_ti(table: ti.template(), x_row: ti.i32, n: ti.i32, x: ti.f64) -> ti.i32:
    """The interval of x among the increasing nodes ``table[x_row, :n]``: the last node <= x (-1 below the
    first, n - 1 at or beyond the last), by bisection."""
    lo = -1
    if x >= table[x_row, n - 1]:
        lo = n - 1
    elif x >= table[x_row, 0]:
        lo = 0
        hi = n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if table[x_row, mid] <= x:
                lo = mid
            else:
                hi = mid
    return lo


@ti.func
def search_uniform_ti(table: ti.template(), x_row: ti.i32, n: ti.i32, x: ti.f64) -> ti.i32:
    """:func:`search_ti` for nearly uniform nodes (a linspace): the guess from the spacing, then corrected
    against the nodes themselves, so the interval is exactly the bisection's."""
    lo = -1
    if x >= table[x_row, n - 1]:
        lo = n - 1
    elif x >= table[x_row, 0]:
        step = (table[x_row, n - 1] - table[x_row, 0]) / (n - 1)
        lo = ti.min(ti.max(ti.cast((x - table[x_row, 0]) / step, ti.i32), 0), n - 2)
        while lo > 0 and table[x_row, lo] > x:
            lo -= 1
        while lo < n - 2 and table[x_row, lo + 1] <= x:
            lo += 1
    return lo


@ti.func
def interp_ti(table: ti.template(), x_row: ti.i32, y_row: ti.i32, n: ti.i32, x: ti.f64) -> ti.f64:
    """Twin of ``np.interp(x, table[x_row, :n], table[y_row, :n])`` (the same interval search and arithmetic)."""
    return interp_at_ti(table, x_row, y_row, n, x, search_ti(table, x_row, n, x))


def unit_hertz_table():
    """The table behind :func:`hertz_ellipse_tabulated` as rows (log ratio, ((K - E)/m)^(1/3), sqrt(1 - m), K),
    for :func:`unit_hertz_ti`."""
    return np.stack(_unit_table())


@ti.func
def unit_hertz_ti(curvature_a: ti.f64, curvature_b: ti.f64, table: ti.template(), contact_modulus: ti.f64):
    """Twin of :func:`hertz_ellipse_tabulated` at N = 1: (a, b, C_H) per N^(1/3), N^(1/3) and N/m^1.5."""
    along_is_long = curvature_a <= curvature_b
    small = curvature_b
    large = curvature_a
    if along_is_long:
        small = curvature_a
        large = curvature_b
    log_ratio = ti.log(large / small)
    n = table.shape[1]
    lo = search_uniform_ti(table, 0, n, log_ratio)
    fl = interp_at_ti(table, 0, 1, n, log_ratio, lo)
    fs = interp_at_ti(table, 0, 2, n, log_ratio, lo)
    fk = interp_at_ti(table, 0, 3, n, log_ratio, lo)
    unit_long = (3.0 / (2.0 * PI * small * contact_modulus)) ** (1.0 / 3.0) * fl
    short = unit_long * fs
    a, b = short, unit_long
    if along_is_long:
        a, b = unit_long, short
    approach = 3.0 * fk / (2.0 * PI * unit_long * contact_modulus)
    return a, b, 1.0 / (approach * ti.sqrt(approach))  # approach^-1.5 without a pow


@ti.func
def kalker_c11_ti(a_over_b: ti.f64, short: ti.template(), long_: ti.template()) -> ti.f64:
    """Twin of :func:`kalker_c11` (the tables of :func:`kalker_tables` at the rail's nu)."""
    result = 0.0
    if a_over_b <= 1.0:
        result = interp_ti(short, 0, 1, short.shape[1], a_over_b)
    else:
        inv = 1.0 / a_over_b
        result = interp_ti(long_, 0, 1, long_.shape[1], inv)
        if inv < long_[0, 0]:
            slope = (long_[1, 1] - long_[1, 0]) / (long_[0, 1] - long_[0, 0])
            result = long_[1, 0] + slope * (inv - long_[0, 0])
    return result
