"""Rolling contact fatigue beside wear (docs/model.md, "Rolling contact fatigue"): the float64 references of three
laws, each a function of floats with no branch a ``ti.func`` could not take line by line (NumPy arrays broadcast
through them). Longitudinal traction only, the patch's mean traction.

1. Ekberg, Kabo & Andersson's surface fatigue index, FI_surf = |T|/N - 2 pi a b k / (3 N): above zero the surface
   is beyond its shakedown limit and surface-initiated RCF is predicted.
2. The rail's T-gamma damage per axle passage (Burstow 2004, of the Whole Life Rail Model kind): a tent over the
   wear number T gamma, zero below a threshold and from the upper breakpoint on, its peak 1 / (the axle passages
   to crack initiation there).
3. Wear removes damage: the crack-initiation index D sums the damage, and wear of depth dw takes it to
   D exp(-dw / d_init), d_init the depth at which a crack counts as initiated (initiated at D = 1).

The parameters of 2 and 3 are the ``[fatigue]`` group's (their sources: parameter_sets/rcf_damage_burstow_2004.toml);
the shear yield k of 1 is :func:`~.plasticity.shear_yield_pa` of the ``[plasticity]`` yield law. The kernel's
twins of 1 and 2 (``*_ti``) stand beside their references.
"""

import numpy as np
import taichi as ti

from . import plasticity

SERIES_BELOW = 1.0e-4
"""Below this wear depth over the initiation depth, (1 - exp(-r))/r is taken from its series (the difference loses
digits there; the series' first term left out, r^4/120, is below 1e-18)."""


# ---------------------------------------------------------------- 1. the surface fatigue index


def traction_coefficient_used(traction_n, normal_n):
    """mu_used = |T| / N, the traction coefficient the contact uses (tangential force over normal force), -."""
    normal = np.asarray(normal_n, dtype=np.float64)
    if np.any(~(normal > 0)):
        raise ValueError("normal_n: the normal force must be > 0 (a contact carrying load)")
    return np.abs(np.asarray(traction_n, dtype=np.float64)) / normal


def fi_surface(traction_n, normal_n, a_m, b_m, shear_yield_pa):
    """Ekberg's surface fatigue index FI_surf = mu_used - 2 pi a b k / (3 N), -.

    traction_n: the tangential (here longitudinal) force T, N, either sign; normal_n: N, N (> 0); a_m, b_m: the Hertz
    semi-axes, m; shear_yield_pa: k, the shear yield stress, Pa. Since N = 2 pi a b p0 / 3 the second term is k / p0,
    so FI_surf = 0 is the surface branch of the shakedown map, p0 / k = 1 / mu_used. FI_surf > 0: surface-initiated
    RCF predicted.
    """
    normal = np.asarray(normal_n, dtype=np.float64)
    mu_used = traction_coefficient_used(traction_n, normal)
    return mu_used - 2.0 * np.pi * np.asarray(a_m) * np.asarray(b_m) * np.asarray(shear_yield_pa) / (3.0 * normal)


@ti.func
def fi_surface_ti(traction_n: ti.f64, normal_n: ti.f64, a_m: ti.f64, b_m: ti.f64, shear_yield_pa: ti.f64) -> ti.f64:
    """Twin of :func:`fi_surface` for a contact carrying load (normal_n > 0, the caller's to ensure)."""
    return ti.abs(traction_n) / normal_n - 2.0 * np.pi * a_m * b_m * shear_yield_pa / (3.0 * normal_n)


def fi_surface_at_yield_laws(
    traction_n,
    normal_n,
    a_m,
    b_m,
    hardness_hv,
    intercept_pa=plasticity.YIELD_INTERCEPT_PA,
    slope_pa_per_hv=plasticity.YIELD_SLOPE_PA_PER_HV,
    standard_error_pa=0.0,
):
    """FI_surf at each of ``plasticity.YIELD_LAWS``: k = Y(H) / sqrt(3) of the mean yield law, then of the law one
    standard error below it (the plasticity margins' two laws; ``[plasticity]`` in MPa, here Pa)."""
    mean = plasticity.shear_yield_pa(hardness_hv, intercept_pa, slope_pa_per_hv)
    low = plasticity.shear_yield_pa(hardness_hv, intercept_pa - standard_error_pa, slope_pa_per_hv)
    by_law = {"mean": mean, "low": low}
    return tuple(fi_surface(traction_n, normal_n, a_m, b_m, by_law[law]) for law in plasticity.YIELD_LAWS)


# ---------------------------------------------------------------- 2. the T-gamma damage function


def wear_number_n(traction_n, creepage):
    """T gamma = |T_x gamma_x|, N (= J/m): the longitudinal creep force times the longitudinal creepage (the lateral
    and spin terms of the full wear number are left out: this model has no lateral dynamics)."""
    return np.abs(np.asarray(traction_n, dtype=np.float64) * np.asarray(creepage, dtype=np.float64))


def tgamma_damage_per_axle(tgamma_n, threshold_n, peak_n, zero_n, peak_damage):
    """Damage per axle passage of the wear number T gamma (N), -: zero up to ``threshold_n``, linear up to
    ``peak_damage`` at ``peak_n``, linear down to zero at ``zero_n``, zero from it on (threshold < peak < zero).

    As one expression, a tent: peak_damage max(0, min((T gamma - threshold) / (peak - threshold),
    (zero - T gamma) / (zero - peak))).
    """
    t = np.asarray(tgamma_n, dtype=np.float64)
    rising = (t - threshold_n) / (peak_n - threshold_n)
    falling = (zero_n - t) / (zero_n - peak_n)
    return peak_damage * np.maximum(0.0, np.minimum(rising, falling))


@ti.func
def tgamma_damage_per_axle_ti(
    tgamma_n: ti.f64, threshold_n: ti.f64, peak_n: ti.f64, zero_n: ti.f64, peak_damage: ti.f64
) -> ti.f64:
    """Twin of :func:`tgamma_damage_per_axle`."""
    rising = (tgamma_n - threshold_n) / (peak_n - threshold_n)
    falling = (zero_n - tgamma_n) / (zero_n - peak_n)
    return peak_damage * ti.max(0.0, ti.min(rising, falling))


def tgamma_damage(tgamma_n, params):
    """:func:`tgamma_damage_per_axle` with the breakpoints and peak of ``params``, a ``[fatigue]`` group
    (:class:`diffwear_ti.config.groups.Fatigue`)."""
    return tgamma_damage_per_axle(
        tgamma_n, params.tgamma_threshold_n, params.tgamma_peak_n, params.tgamma_zero_n, params.peak_damage_per_axle
    )


# ---------------------------------------------------------------- 3. wear removes damage


def accrued_fraction(wear_ratio):
    """(1 - exp(-r)) / r of r = dw / d_init >= 0: the share of a step's damage that its own wear leaves (1 at r = 0;
    its series below ``SERIES_BELOW``)."""
    r = np.asarray(wear_ratio, dtype=np.float64)
    series = 1.0 - r * (0.5 - r * (1.0 / 6.0 - r / 24.0))
    exact = (1.0 - np.exp(-r)) / np.where(r < SERIES_BELOW, 1.0, r)
    return np.where(r < SERIES_BELOW, series, exact)


def damage_index_after_step(index, damage_increment, wear_depth_m, initiation_depth_m):
    """The crack-initiation index D after a step that adds the damage ``damage_increment`` and wears ``wear_depth_m``
    off the surface: D' = D exp(-r) + dD (1 - exp(-r)) / r, r = dw / d_init, -.

    That is dD/dw = dD_step / dw_step - D / d_init integrated exactly over the step, damage and wear accruing at steady
    rates together: wear truncates what lies above it as D -> D exp(-dw / d_init), and the step's result does not
    depend on how the step is cut. dw = 0 is pure accumulation, D' = D + dD. A negative wear depth (the ringing of a
    filtered wear increment) removes nothing.
    """
    r = np.maximum(np.asarray(wear_depth_m, dtype=np.float64), 0.0) / initiation_depth_m
    return np.asarray(index, dtype=np.float64) * np.exp(-r) + np.asarray(damage_increment) * accrued_fraction(r)


def steady_damage_index(damage_increment, wear_depth_m, initiation_depth_m):
    """The index D* = dD d_init / dw that steps of steady damage dD and wear dw approach (inf without wear), -.
    D* <= 1: wear removes the initiating damage before a crack starts."""
    wear = np.asarray(wear_depth_m, dtype=np.float64)
    increment = np.asarray(damage_increment, dtype=np.float64)
    return np.where(wear > 0, increment * initiation_depth_m / np.where(wear > 0, wear, 1.0), np.inf)


def steps_to_initiation(damage_increment, wear_depth_m, initiation_depth_m):
    """Steps of steady damage dD and wear dw from D = 0 to crack initiation, D = 1: n = -ln(1 - 1/D*) / r from
    D_n = D* (1 - exp(-n r)), 1 / dD without wear, inf where D* <= 1 (wear comes first), -."""
    increment = np.asarray(damage_increment, dtype=np.float64)
    r = np.maximum(np.asarray(wear_depth_m, dtype=np.float64), 0.0) / initiation_depth_m
    steady = steady_damage_index(increment, r * initiation_depth_m, initiation_depth_m)
    worn = -np.log1p(-1.0 / np.where(steady > 1.0, steady, 2.0)) / np.where(r > 0, r, 1.0)
    unworn = 1.0 / np.where(increment > 0, increment, 1.0)
    return np.where(r > 0, np.where(steady > 1.0, worn, np.inf), np.where(increment > 0, unworn, np.inf))
