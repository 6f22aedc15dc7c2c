"""Onset of plasticity in 2D tractive rolling (docs/model.md section 8).

Yield from hardness: Y = -90.7 + 2.876 H (MPa, H in HV), shear yield kappa = Y / sqrt(3).
The elastic limit p0/kappa (von Mises) follows from the closed-form subsurface
stresses of a Hertz line contact (McEwen 1949; Johnson, Contact Mechanics,
sections 4.4 and 7.?) under Carter's traction
    q(x) = mu p0 sqrt(1 - x^2/a^2) - mu p0 (c/a) sqrt(1 - (x - d)^2/c^2),
c/a = sqrt(1 - Q/(mu N)), d = a - c (the stick zone at the leading edge).
Plane strain: sigma_y = nu (sigma_x + sigma_z). The limit is computed by
maximising sqrt(J2) over the half plane, once, and cached as a table in
(mu, Q/(mu N)) that is interpolated.
"""

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import taichi as ti

from ..config.bounds import FRICTION_COEFFICIENT_MAX
from ..core.array_cache import cache_folder, cached_arrays, read_arrays
from ..core.constants import YIELD_INTERCEPT_MPA, YIELD_SLOPE_MPA_PER_HV
from ..core.layout import PLASTIC_MARGINS, PLASTIC_VERDICTS, YIELD_LAWS  # noqa: F401  # re-exported: names of this module too
from . import ellipse_stress as es
from .ellipse_stress import deviatoric_coordinates, smallest_ball_radius

YIELD_INTERCEPT_PA = 1e6 * YIELD_INTERCEPT_MPA
"""Intercept of the rail steels' yield law Y(HV) used by the paper (Pa; core.constants)."""
YIELD_SLOPE_PA_PER_HV = 1e6 * YIELD_SLOPE_MPA_PER_HV
"""Slope of that yield law (Pa per HV)."""
SQRT3 = 1.7320508075688772


def yield_stress_pa(hardness_hv, intercept_pa=YIELD_INTERCEPT_PA, slope_pa_per_hv=YIELD_SLOPE_PA_PER_HV):
    """Tensile yield stress Y = intercept + slope H (default -90.7 MPa + 2.876 MPa/HV H), Pa."""
    return intercept_pa + slope_pa_per_hv * np.asarray(hardness_hv, dtype=np.float64)


def shear_yield_pa(hardness_hv, intercept_pa=YIELD_INTERCEPT_PA, slope_pa_per_hv=YIELD_SLOPE_PA_PER_HV):
    """Shear yield kappa = Y / sqrt(3), Pa."""
    return yield_stress_pa(hardness_hv, intercept_pa, slope_pa_per_hv) / SQRT3


@ti.func
def shear_yield_ti(hardness_hv: ti.f64, intercept_pa: ti.f64, slope_pa_per_hv: ti.f64) -> ti.f64:
    """Twin of :func:`shear_yield_pa`."""
    return (intercept_pa + slope_pa_per_hv * hardness_hv) / SQRT3


def hertz_line_stresses(x, z, a=1.0, p0=1.0, q0=0.0):
    """Stresses (sigma_x, sigma_z, tau_xz) in a half plane under p0 sqrt(1 - x^2/a^2) and a
    tangential traction q0 sqrt(1 - x^2/a^2) (in +x), at depth z >= 0. Compressive negative.

    McEwen's closed form in m, n:
      m^2 = ((a^2 - x^2 + z^2)^2 + 4 x^2 z^2)^(1/2) + (a^2 - x^2 + z^2)) / 2,
      n^2 = ((a^2 - x^2 + z^2)^2 + 4 x^2 z^2)^(1/2) - (a^2 - x^2 + z^2)) / 2,
    m >= 0, n with the sign of x.
    """
    x = np.asarray(x, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    base = a * a - x * x + z * z
    root = np.sqrt(base * base + 4.0 * x * x * z * z)
    m = np.sqrt(np.clip(0.5 * (root + base), 0.0, None))
    n = np.sign(x) * np.sqrt(np.clip(0.5 * (root - base), 0.0, None))
    mn = m * m + n * n
    mn_safe = np.where(mn > 0, mn, 1.0)
    zn = (z * z + n * n) / mn_safe
    mz = (m * m - z * z) / mn_safe
    sx = -(p0 / a) * (m * (1.0 + zn) - 2.0 * z)
    sz = -(p0 / a) * m * (1.0 - zn)
    txz = -(p0 / a) * n * mz
    # tangential traction; signs checked against the integrated Flamant solution (tests)
    zm = (z * z - m * m) / mn_safe
    sx += (q0 / a) * (n * (2.0 - zm) - 2.0 * x)
    sz += -(q0 / a) * n * mz
    txz += -(q0 / a) * (m * (1.0 + zn) - 2.0 * z)
    return sx, sz, txz


def carter_traction_stresses(x, z, friction_coefficient, traction_ratio, poisson_ratio, driving=True):
    """Stresses over p0 (a = 1) under Hertz pressure and Carter's traction with Q/(mu N) = traction_ratio.

    Rolling in +x, stick zone at the leading edge. On the rail under a driving wheel
    the traction points backwards (-x); under a braking wheel forwards.
    Returns (sigma_x, sigma_y, sigma_z, tau_xz) / p0 in plane strain.
    """
    mu = -friction_coefficient if driving else friction_coefficient
    c = np.sqrt(max(0.0, 1.0 - traction_ratio))
    sx, sz, txz = hertz_line_stresses(x, z, 1.0, 1.0, mu)
    if c > 0:
        d = 1.0 - c
        cx, cz, ctxz = hertz_line_stresses(x - d, z, c, 0.0, mu * c)
        sx, sz, txz = sx - cx, sz - cz, txz - ctxz
    sy = poisson_ratio * (sx + sz)
    return sx, sy, sz, txz


def von_mises_shear(sx, sy, sz, txz):
    """sqrt(J2), the von Mises equivalent shear stress (same unit as the stresses)."""
    j2 = ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) / 6.0 + txz * txz
    return np.sqrt(j2)


def _max_on_grid(fn, x, z):
    xx, zz = np.meshgrid(x, z, indexing="ij")
    val = fn(xx, zz)
    i, j = np.unravel_index(np.argmax(val), val.shape)
    return val[i, j], x[i], z[j]


def max_von_mises(friction_coefficient, traction_ratio=1.0, poisson_ratio=0.3, driving=True):
    """Largest sqrt(J2)/p0 in the half plane and where it is: (value, x/a, z/a).

    Coarse grid over |x| <= 2a, 0 <= z <= 2a, then four zooms of 8x each (cell a/1e4 at the end).
    """

    def fn(x, z):
        return von_mises_shear(
            *carter_traction_stresses(x, z, friction_coefficient, traction_ratio, poisson_ratio, driving)
        )

    x = np.linspace(-2.0, 2.0, 161)
    z = np.linspace(0.0, 2.0, 81)
    best, bx, bz = _max_on_grid(fn, x, z)
    step = 0.025
    for _ in range(4):
        x = np.linspace(bx - 2 * step, bx + 2 * step, 33)
        z = np.clip(np.linspace(bz - 2 * step, bz + 2 * step, 33), 0.0, None)
        best, bx, bz = _max_on_grid(fn, x, np.unique(z))
        step /= 8.0
    return best, bx, bz


def max_surface_von_mises(friction_coefficient, traction_ratio=1.0, poisson_ratio=0.3, driving=True):
    """Largest sqrt(J2)/p0 on the surface (z = 0) under Carter's traction, and where: (value, x/a)."""

    def at(x):
        return von_mises_shear(
            *carter_traction_stresses(x, np.zeros_like(x), friction_coefficient, traction_ratio, poisson_ratio, driving)
        )

    x = np.linspace(-1.5, 1.5, 3001)
    k = int(np.argmax(at(x)))
    fine = np.linspace(x[max(k - 1, 0)], x[min(k + 1, x.size - 1)], 401)
    values = at(fine)
    return float(values.max()), float(fine[np.argmax(values)])


# ---------------------------------------------------------------- shakedown of 2D rolling (Johnson's map)


def plane_strain_shear(sx, sz, txz):
    """The plane-strain yield function's two parts, ((sx - sz)/2, txz): yield at (.)^2 + (.)^2 = k^2."""
    return 0.5 * (np.asarray(sx) - np.asarray(sz)), np.asarray(txz)


def _smallest_circle_radius(px, py):

    return smallest_ball_radius(np.column_stack([px, py]))


def shakedown_line_contact(traction_coefficient, poisson_ratio=0.3, depths=61, path_points=201):
    """(perfectly plastic, kinematic hardening) shakedown limits p0/k of a sliding line contact with
    traction coefficient Q/P (Johnson's shakedown map), k the shear yield stress.

    Plane strain, yield when ((sx - sz)/2)^2 + txz^2 = k^2. Perfectly plastic (Melan): at each depth a residual
    rho_x(z) may shift (sx - sz)/2 by rho/2 but not txz, so the largest p0 at that depth is where the intervals
    of admissible rho over the passage stop overlapping (bisection); the limit is the smallest over the depths,
    the surface included. Kinematic hardening: the cycle of ((sx - sz)/2, txz) a depth sees (the unloaded state
    included) must fit in a circle of radius k that may translate: p0/k = 1 / the largest smallest-circle radius.
    """
    mu = float(traction_coefficient)
    z = np.linspace(0.0, 1.5, depths)
    x = np.linspace(-4.0, 4.0, path_points)
    X, Z = np.meshgrid(x, z, indexing="ij")
    sx, _, sz, txz = carter_traction_stresses(X, Z, mu, 1.0, poisson_ratio)
    a, t = plane_strain_shear(sx, sz, txz)
    lo = np.zeros(depths)
    hi = np.full(depths, 1.0 / max(np.max(np.abs(t)), 1e-12))  # beyond it |txz| alone exceeds k
    for _ in range(60):
        p = 0.5 * (lo + hi)
        room = np.sqrt(np.clip(1.0 - (p * t) ** 2, 0.0, None))
        ok = (np.max(-p * a - room, axis=0) <= np.min(-p * a + room, axis=0)) & (p * np.max(np.abs(t), axis=0) < 1)
        lo, hi = np.where(ok, p, lo), np.where(ok, hi, p)
    perfectly_plastic = float(np.min(lo))
    radii = [_smallest_circle_radius(np.append(a[:, k], 0.0), np.append(t[:, k], 0.0)) for k in range(depths)]
    return perfectly_plastic, 1.0 / max(radii)


# ---------------------------------------------------------------- the limit tables the engine reads

TABLE_FORMAT = 3


@dataclass(frozen=True)
class LimitTables:
    """The plasticity limits over their axes, in units of the shear yield kappa (p0/kappa).

    mu, ratio: the axes of the 2D tables (ratio = Q/(mu N), signed: negative is braking; even in the stick
    variable :func:`stick_variable`);
    first_yield, first_yield_depth (z/a), surface: von Mises first yield anywhere, and on the surface;
    traction: the traction coefficient |Q|/N axis of the shakedown map, perfectly_plastic and kinematic;
    aspect: the patch's a/b (a along the rolling direction); first_yield_3d, shakedown_3d and surface_3d: the
    factors that take the line contact's first-yield, shakedown and surface limits to that elliptical patch
    (frictionless ratios; the traction's effect is taken from the line contact).
    """

    mu: np.ndarray
    ratio: np.ndarray
    first_yield: np.ndarray
    first_yield_depth: np.ndarray
    surface: np.ndarray
    traction: np.ndarray
    perfectly_plastic: np.ndarray
    kinematic: np.ndarray
    aspect: np.ndarray
    first_yield_3d: np.ndarray
    shakedown_3d: np.ndarray
    surface_3d: np.ndarray


TABLE_MU_POINTS, TABLE_RATIO_POINTS, TABLE_MU_MAX = 25, 41, FRICTION_COEFFICIENT_MAX
SHAKEDOWN_TRACTION = np.linspace(0.0, FRICTION_COEFFICIENT_MAX, 13)
ASPECT_POINTS = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0])


PACKAGED_TABLES = Path(__file__).parent / "limit_tables"
"""The tables of the paper's rail (Poisson's ratio ``PACKAGED_POISSON_RATIO``) as this module computes them
(``_line_contact_tables``, ``_ellipse_corrections``; the files a cache folder would hold), shipped with the package
so that a fresh install does not spend its first run's 20 s of CPU on them. tests/test_plasticity.py recomputes
their axes and a sample of their entries to the bit; a change of the computation changes ``TABLE_FORMAT`` (the
files' names), and another ratio is computed and cached."""
PACKAGED_POISSON_RATIO = 0.3


def _cache_file(name, poisson_ratio):
    return cache_folder() / f"{name}_v{TABLE_FORMAT}_nu{poisson_ratio:.6f}.npz"


def _packaged(name, poisson_ratio):
    """The shipped table ``name`` of ``PACKAGED_POISSON_RATIO`` (PACKAGED_TABLES), or None."""
    path = PACKAGED_TABLES / _cache_file(name, poisson_ratio).name
    if float(poisson_ratio) != PACKAGED_POISSON_RATIO or not path.is_file():
        return None
    return read_arrays(path)


def _cached(name, poisson_ratio, compute):
    """A dict of arrays: the package's own (PACKAGED_TABLES), else computed once and cached on disk
    (core.array_cache)."""
    table = _packaged(name, poisson_ratio)
    return table if table is not None else cached_arrays(_cache_file(name, poisson_ratio), compute)


@functools.lru_cache(maxsize=4)
def limit_tables(poisson_ratio=0.3) -> LimitTables:
    """Every limit table for one Poisson's ratio: the package's own for the paper's 0.3 (PACKAGED_TABLES), else
    computed once (tens of seconds) and cached on disk (``$DIFFWEAR_CACHE_DIR`` or ~/.cache/diffwear_ti)."""
    nu = float(poisson_ratio)
    two_d = _cached("rolling_limits", nu, lambda: _line_contact_tables(nu))
    three_d = _cached("ellipse_corrections", nu, lambda: _ellipse_corrections(nu, float(two_d["first_yield"][0, 0])))
    return LimitTables(**two_d, **three_d)


def stick_variable(fraction):
    """u = sign(f) (1 - sqrt(1 - |f|)) of the traction fraction f = Q/(mu N): 1 - c/a, c/a the stick zone's
    half-length. The limits are smooth in u (in f they turn like a square root at full slip), so the tables are
    spaced evenly in it."""
    f = np.asarray(fraction, dtype=np.float64)
    return np.sign(f) * (1.0 - np.sqrt(np.clip(1.0 - np.abs(f), 0.0, None)))


def _line_contact_tables(nu):
    mu = np.linspace(0.0, TABLE_MU_MAX, TABLE_MU_POINTS)
    u = np.linspace(-1.0, 1.0, TABLE_RATIO_POINTS)
    ratio = np.sign(u) * (1.0 - (1.0 - np.abs(u)) ** 2)  # the fractions Q/(mu N) at the even u
    first, depth, surface = (np.empty((mu.size, ratio.size)) for _ in range(3))
    for i, m in enumerate(mu):
        for j, r in enumerate(ratio):
            value, _, z = max_von_mises(m, abs(r), nu, driving=r >= 0)
            first[i, j], depth[i, j] = 1.0 / value, z
            surface[i, j] = 1.0 / max_surface_von_mises(m, abs(r), nu, driving=r >= 0)[0]
    limits = np.array([shakedown_line_contact(t, nu) for t in SHAKEDOWN_TRACTION])
    return {
        "mu": mu,
        "ratio": ratio,
        "first_yield": first,
        "first_yield_depth": depth,
        "surface": surface,
        "traction": SHAKEDOWN_TRACTION,
        "perfectly_plastic": limits[:, 0],
        "kinematic": limits[:, 1],
    }


def _ellipse_corrections(nu, line_first_yield):

    line_kinematic = _line_kinematic_von_mises(nu)
    first = np.array([es.first_yield_on_axis(g, nu)[0] for g in ASPECT_POINTS]) / line_first_yield
    kinematic = np.array([es.kinematic_shakedown(g, nu) for g in ASPECT_POINTS]) / line_kinematic
    line_surface = SQRT3 / (1.0 - 2.0 * nu)  # frictionless plane strain: sx = sz = -p0, sy = -2 nu p0
    surface = np.array([es.surface_yield(g, nu) for g in ASPECT_POINTS]) / line_surface
    return {"aspect": ASPECT_POINTS.copy(), "first_yield_3d": first, "shakedown_3d": kinematic, "surface_3d": surface}


def _line_kinematic_von_mises(nu, depths=16, path_points=61):
    """The line contact's kinematic shakedown limit by the same von Mises ball as the ellipses' (so the 3D
    factor compares like with like)."""
    z = np.linspace(0.2, 1.2, depths)
    x = np.linspace(-3.0, 3.0, path_points)
    X, Z = np.meshgrid(x, z, indexing="ij")
    sx, sy, sz, txz = carter_traction_stresses(X, Z, 0.0, 1.0, nu)
    zero = np.zeros_like(sx)
    dev = deviatoric_coordinates(sx, sy, sz, zero, txz, zero)
    return 1.0 / max(smallest_ball_radius(np.vstack([dev[:, k], np.zeros((1, 5))])) for k in range(depths))


def elastic_limit_table(poisson_ratio=0.3):
    """(mu, Q/(mu N), first-yield p0/kappa, depth z/a): the first-yield table of :func:`limit_tables`."""
    t = limit_tables(poisson_ratio)
    return t.mu, t.ratio, t.first_yield, t.first_yield_depth


def _bilinear(table, mu_axis, ratio_axis, mu, frac):
    fi = np.clip(mu / (mu_axis[-1] / (mu_axis.size - 1)), 0, mu_axis.size - 1 - 1e-12)
    fj = np.clip((stick_variable(frac) + 1.0) * 0.5 * (ratio_axis.size - 1), 0, ratio_axis.size - 1 - 1e-12)
    i, j = fi.astype(int), fj.astype(int)
    wi, wj = fi - i, fj - j
    return (
        (1 - wi) * (1 - wj) * table[i, j]
        + wi * (1 - wj) * table[i + 1, j]
        + (1 - wi) * wj * table[i, j + 1]
        + wi * wj * table[i + 1, j + 1]
    )


def _check_traction(mu, q_over_n, mu_max):
    if np.any(mu < 0) or np.any(mu > mu_max):
        raise ValueError(f"friction_coefficient: the limit tables cover 0 <= mu <= {mu_max}")
    if np.any(np.abs(q_over_n) > mu * (1 + 1e-12)):
        raise ValueError("traction_ratio: |Q|/N cannot exceed the friction coefficient")
    return np.clip(np.where(mu > 0, q_over_n / np.where(mu > 0, mu, 1.0), 0.0), -1.0, 1.0)


def elastic_limit(friction_coefficient, traction_ratio, poisson_ratio=0.3, surface=False):
    """p0/kappa at first yield (von Mises; on the surface with ``surface``) for friction mu and
    Q/N = traction_ratio (signed: positive under a driving wheel, negative braking; |Q|/N <= mu).

    Bilinear interpolation in the cached table. Refuses mu beyond the table (the engine checks every member's
    mu against it before a kernel runs, so its twin :func:`rolling_limit_ti` only ever sees mu inside it).
    """
    t = limit_tables(float(poisson_ratio))
    mu = np.asarray(friction_coefficient, dtype=np.float64)
    frac = _check_traction(mu, np.asarray(traction_ratio, dtype=np.float64), t.mu[-1])
    return _bilinear(t.surface if surface else t.first_yield, t.mu, t.ratio, mu, frac)


@ti.func
def rolling_cell_ti(n_mu: ti.i32, n_ratio: ti.i32, mu: ti.f64, q_over_n: ti.f64, mu_max: ti.f64):
    """The cell (i, j) and weights (wi, wj) of mu and signed Q/N in the 2D tables (twin of :func:`_bilinear`'s)."""
    frac = 0.0
    if mu > 0.0:
        frac = ti.min(ti.max(q_over_n / mu, -1.0), 1.0)
    u = ti.math.sign(frac) * (1.0 - ti.sqrt(ti.max(1.0 - ti.abs(frac), 0.0)))  # stick_variable
    fi = ti.min(ti.max(mu / (mu_max / (n_mu - 1)), 0.0), n_mu - 1 - 1e-12)
    fj = ti.min(ti.max((u + 1.0) * 0.5 * (n_ratio - 1), 0.0), n_ratio - 1 - 1e-12)
    i = ti.cast(fi, ti.i32)
    j = ti.cast(fj, ti.i32)
    return i, j, fi - i, fj - j


@ti.func
def bilinear_ti(table: ti.template(), i: ti.i32, j: ti.i32, wi: ti.f64, wj: ti.f64) -> ti.f64:
    return (
        (1 - wi) * (1 - wj) * table[i, j]
        + wi * (1 - wj) * table[i + 1, j]
        + (1 - wi) * wj * table[i, j + 1]
        + wi * wj * table[i + 1, j + 1]
    )


@ti.func
def rolling_limit_ti(table: ti.template(), mu: ti.f64, q_over_n: ti.f64, mu_max: ti.f64) -> ti.f64:
    """Twin of :func:`elastic_limit` (``table`` over mu in [0, mu_max] x signed Q/(mu N) in [-1, 1])."""
    i, j, wi, wj = rolling_cell_ti(table.shape[0], table.shape[1], mu, q_over_n, mu_max)
    return bilinear_ti(table, i, j, wi, wj)


def shakedown_limit(traction_coefficient, poisson_ratio=0.3, kinematic=True):
    """p0/kappa at the line contact's shakedown limit for the traction coefficient |Q|/N (linear in the
    table; beyond it the last value): kinematic hardening, or perfectly plastic."""
    t = limit_tables(float(poisson_ratio))
    return np.interp(np.abs(traction_coefficient), t.traction, t.kinematic if kinematic else t.perfectly_plastic)


def ellipse_factor(a_over_b, poisson_ratio=0.3, limit="first_yield"):
    """The 3D factor on a line-contact limit ("first_yield", "shakedown" or "surface") for a patch with this
    a/b (linear in the table, held beyond it)."""
    t = limit_tables(float(poisson_ratio))
    return np.interp(a_over_b, t.aspect, getattr(t, f"{limit}_3d"))


def plastic_margins(
    p0_pa,
    q_over_n,
    a_over_b,
    hardness_hv,
    friction_coefficient,
    poisson_ratio=0.3,
    intercept_pa=YIELD_INTERCEPT_PA,
    slope_pa_per_hv=YIELD_SLOPE_PA_PER_HV,
    standard_error_pa=0.0,
):
    """p0 over each limit (``PLASTIC_MARGINS`` order: surface, subsurface first yield, shakedown, each at the
    mean law and at mean - 1 standard error), for one contact: Q/N signed (braking negative), the patch's a/b.

    Each line-contact limit carries the 3D factor of the patch's a/b. The twin of the kernel's plasticity
    stage.
    """
    t = limit_tables(float(poisson_ratio))
    surface = elastic_limit(friction_coefficient, q_over_n, poisson_ratio, surface=True) * np.interp(
        a_over_b, t.aspect, t.surface_3d
    )
    first = elastic_limit(friction_coefficient, q_over_n, poisson_ratio) * np.interp(
        a_over_b, t.aspect, t.first_yield_3d
    )
    traction = abs(q_over_n)
    shakedown = min(np.interp(traction, t.traction, t.perfectly_plastic), np.interp(traction, t.traction, t.kinematic))
    shakedown = shakedown * np.interp(a_over_b, t.aspect, t.shakedown_3d)
    y = intercept_pa + slope_pa_per_hv * hardness_hv
    kappas = (y / SQRT3, (y - standard_error_pa) / SQRT3)
    return np.array([p0_pa / (limit * kappa) for limit in (surface, first, shakedown) for kappa in kappas])


def limit_table_arrays(poisson_ratio=0.3):
    """The tables as the kernel takes them: (first yield, surface, shakedown rows (traction, perfectly plastic,
    kinematic), aspect rows (a/b, first-yield factor, shakedown factor, surface factor))."""
    t = limit_tables(float(poisson_ratio))
    return (
        t.first_yield,
        t.surface,
        np.vstack([t.traction, t.perfectly_plastic, t.kinematic]),
        np.vstack([t.aspect, t.first_yield_3d, t.shakedown_3d, t.surface_3d]),
    )


def plastic_onset(p0_pa, hardness_hv, friction_coefficient, traction_ratio, poisson_ratio=0.3):
    """True where the peak pressure exceeds the first-yield limit for the local hardness (line contact)."""
    kappa = shear_yield_pa(hardness_hv)
    return np.asarray(p0_pa) > elastic_limit(friction_coefficient, traction_ratio, poisson_ratio) * kappa
