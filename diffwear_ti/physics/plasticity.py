"""Onset of plasticity in 2D tractive rolling (MODEL.md section 8).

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
import os
from pathlib import Path

import numpy as np
import taichi as ti


YIELD_INTERCEPT_PA = -90.7e6
"""Intercept of the rail steels' yield law Y(HV) used by the paper (Pa)."""
YIELD_SLOPE_PA_PER_HV = 2.876e6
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


def max_von_mises(friction_coefficient, traction_ratio=1.0, poisson_ratio=0.3):
    """Largest sqrt(J2)/p0 in the half plane and where it is: (value, x/a, z/a).

    Coarse grid over |x| <= 2a, 0 <= z <= 2a, then three zooms of 8x each (cell a/1e4 at the end).
    """
    def fn(x, z):
        return von_mises_shear(*carter_traction_stresses(x, z, friction_coefficient, traction_ratio, poisson_ratio))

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


TABLE_FORMAT = 1


def _cache_file(poisson_ratio, n_mu, n_ratio, mu_max):
    root = Path(os.environ.get("DIFFWEAR_CACHE_DIR", Path.home() / ".cache" / "diffwear_ti"))
    return root / f"elastic_limit_v{TABLE_FORMAT}_nu{poisson_ratio:.6f}_{n_mu}x{n_ratio}_mu{mu_max:.3f}.npz"


@functools.lru_cache(maxsize=4)
def elastic_limit_table(poisson_ratio=0.3, n_mu=31, n_ratio=41, mu_max=0.6):
    """Table of p0/kappa (von Mises) over mu in [0, mu_max] and Q/(mu N) in [0, 1], with the depth z/a of first yield.

    Returns (mu, ratio, limit[mu, ratio], depth[mu, ratio]). Computed once and cached, in the process
    and on disk (``$DIFFWEAR_CACHE_DIR`` or ~/.cache/diffwear_ti; a cache that cannot be written is skipped).
    """
    path = _cache_file(poisson_ratio, n_mu, n_ratio, mu_max)
    try:
        with np.load(path) as data:
            return data["mu"], data["ratio"], data["limit"], data["depth"]
    except (OSError, KeyError, ValueError):
        pass
    table = _compute_elastic_limit_table(poisson_ratio, n_mu, n_ratio, mu_max)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp.npz")
        np.savez(tmp, mu=table[0], ratio=table[1], limit=table[2], depth=table[3])
        os.replace(tmp, path)
    except OSError:
        pass
    return table


def _compute_elastic_limit_table(poisson_ratio, n_mu, n_ratio, mu_max):
    mu = np.linspace(0.0, mu_max, n_mu)
    ratio = np.linspace(0.0, 1.0, n_ratio)
    limit = np.empty((n_mu, n_ratio))
    depth = np.empty((n_mu, n_ratio))
    for i, m in enumerate(mu):
        for j, r in enumerate(ratio):
            value, _, z = max_von_mises(m, r, poisson_ratio)
            limit[i, j] = 1.0 / value
            depth[i, j] = z
    return mu, ratio, limit, depth


def elastic_limit(friction_coefficient, traction_ratio, poisson_ratio=0.3):
    """p0/kappa at first yield (von Mises) for friction mu and Q/N = traction_ratio (|Q|/N <= mu).

    Bilinear interpolation in the cached table; Q/N is taken as a fraction of mu. Refuses mu beyond
    the table (the engine checks every member's mu against it before a kernel runs, so its twin
    :func:`elastic_limit_ti` only ever sees mu inside it).
    """
    mu_t, ratio_t, limit_t, _ = elastic_limit_table(float(poisson_ratio))
    mu = np.asarray(friction_coefficient, dtype=np.float64)
    q_over_n = np.abs(np.asarray(traction_ratio, dtype=np.float64))
    if np.any(mu < 0) or np.any(mu > mu_t[-1]):
        raise ValueError(f"friction_coefficient: the elastic-limit table covers 0 <= mu <= {mu_t[-1]}")
    if np.any(q_over_n > mu * (1 + 1e-12)):
        raise ValueError("traction_ratio: |Q|/N cannot exceed the friction coefficient")
    frac = np.minimum(np.where(mu > 0, q_over_n / np.where(mu > 0, mu, 1.0), 0.0), 1.0)
    fi = np.clip(mu / (mu_t[-1] / (mu_t.size - 1)), 0, mu_t.size - 1 - 1e-12)
    fj = np.clip(frac * (ratio_t.size - 1), 0, ratio_t.size - 1 - 1e-12)
    i, j = fi.astype(int), fj.astype(int)
    wi, wj = fi - i, fj - j
    return ((1 - wi) * (1 - wj) * limit_t[i, j] + wi * (1 - wj) * limit_t[i + 1, j]
            + (1 - wi) * wj * limit_t[i, j + 1] + wi * wj * limit_t[i + 1, j + 1])


@ti.func
def elastic_limit_ti(table: ti.template(), mu: ti.f64, q_over_n: ti.f64, mu_max: ti.f64) -> ti.f64:
    """Twin of :func:`elastic_limit` (``table`` the limit table over mu in [0, mu_max] x Q/(mu N) in [0, 1])."""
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


def plastic_onset(p0_pa, hardness_hv, friction_coefficient, traction_ratio, poisson_ratio=0.3):
    """True where the peak pressure exceeds the elastic limit for the local hardness."""
    kappa = shear_yield_pa(hardness_hv)
    return np.asarray(p0_pa) > elastic_limit(friction_coefficient, traction_ratio, poisson_ratio) * kappa

