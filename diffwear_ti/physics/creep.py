"""Carter's creep force law with its saturation creepage matched to Kalker (docs/model.md section 4).

F_x = mu N [2 u - u^2] sign(xi), u = |xi| / xi_s, for |xi| < xi_s; mu N sign(xi) beyond.
In 3D, xi_s is chosen so that the slope at xi = 0 equals Kalker's linear theory,
2 mu N / xi_s = G a b C11(a/b, nu). For a 2D line contact (Carter's own case)
xi_s = K a0 = 2 (1 - nu) mu p0 / G, K the slip gradient of :mod:`.slip` with c_x = 1.
"""

import numpy as np
import taichi as ti

from .hertz import kalker_c11


def saturation_creepage(normal_force_n, a_m, b_m, friction_coefficient, shear_modulus_pa, poisson_ratio):
    """xi_s = 2 mu N / (G a b C11(a/b, nu)), dimensionless (3D, Kalker-matched)."""
    a = np.asarray(a_m, dtype=np.float64)
    b = np.asarray(b_m, dtype=np.float64)
    n = np.asarray(normal_force_n, dtype=np.float64)
    c11 = kalker_c11(np.where(b > 0, a / np.where(b > 0, b, 1.0), 1.0), poisson_ratio)
    stiffness = shear_modulus_pa * a * b * c11
    return np.where(stiffness > 0, 2.0 * friction_coefficient * n / np.where(stiffness > 0, stiffness, 1.0), 0.0)


def saturation_creepage_2d(p0_pa, friction_coefficient, shear_modulus_pa, poisson_ratio):
    """Carter's 2D saturation creepage xi_s = 2 (1 - nu) mu p0 / G (line contact, c_x = 1)."""
    return 2.0 * (1.0 - poisson_ratio) * friction_coefficient * np.asarray(p0_pa, dtype=np.float64) / shear_modulus_pa


def carter_force_ratio(creepage, saturation):
    """F_x / (mu N) of Carter's law for creepage xi and saturation creepage xi_s (signed, saturating at +-1)."""
    xi = np.asarray(creepage, dtype=np.float64)
    xs = np.asarray(saturation, dtype=np.float64)
    u = np.abs(xi) / np.where(xs > 0, xs, 1.0)
    ratio = np.where((u < 1.0) & (xs > 0), 2.0 * u - u * u, 1.0)
    return np.sign(xi) * ratio


def carter_force(creepage, normal_force_n, saturation, friction_coefficient):
    """Creep force F_x, N (same sign as the creepage)."""
    return (
        friction_coefficient * np.asarray(normal_force_n, dtype=np.float64) * carter_force_ratio(creepage, saturation)
    )


@ti.func
def carter_force_ti(creepage: ti.f64, normal_force: ti.f64, saturation: ti.f64, mu: ti.f64) -> ti.f64:
    """Twin of :func:`carter_force` (zero without contact)."""
    result = 0.0
    if normal_force > 0.0 and saturation > 0.0:
        u = ti.abs(creepage) / saturation
        ratio = 1.0
        if u < 1.0:
            ratio = 2.0 * u - u * u
        result = mu * normal_force * ratio * ti.math.sign(creepage)
    return result


def carter_creepage(force_n, normal_force_n, saturation, friction_coefficient, on_saturation="raise"):
    """The steady creepage that transmits ``force_n``: the inverse of :func:`carter_force`.

    u = 1 - sqrt(1 - |F| / (mu N)). Where |F| >= mu N no steady creepage exists:
    ``on_saturation='raise'`` refuses (naming the force), ``'nan'`` returns NaN there.
    """
    f = np.asarray(force_n, dtype=np.float64)
    n = np.asarray(normal_force_n, dtype=np.float64)
    limit = friction_coefficient * n
    use = np.abs(f) / np.where(limit > 0, limit, 1.0)
    saturated = (use >= 1.0) | (limit <= 0)
    if np.any(saturated & (f != 0)):
        if on_saturation == "raise":
            raise ValueError(
                f"force_n: {np.max(np.abs(f))!r} N reaches the adhesion limit mu N "
                f"({np.min(limit)!r} N): the wheel would spin or slide, no steady creepage exists"
            )
        if on_saturation != "nan":
            raise ValueError(f"on_saturation: must be 'raise' or 'nan', got {on_saturation!r}")
    u = 1.0 - np.sqrt(np.clip(1.0 - use, 0.0, None))
    xi = np.sign(f) * u * np.asarray(saturation, dtype=np.float64)
    return np.where(saturated & (f != 0), np.nan, xi)
