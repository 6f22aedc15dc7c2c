"""A vehicle's wheel at rest on the flat rail: its Hertz patch under the static load, and the steady creepage its
torque needs (cached per rail and vehicle)."""

import functools

import numpy as np

from ..config.study_config import Config
from ..config.vehicle import Vehicle
from ..core.constants import HV_TO_PA
from . import creep, hertz, slip
from .wear import archard_coefficient

PATCH_POINTS = 4001
"""Points across the patch of the steady wear integral (its trapezoid error is far below the wear law's)."""

MAX_CONCAVITY_OF_WHEEL = 0.999
"""Where the rail is concave beyond the wheel (Z'' >= 1/R, two-point contact), the Hertz data are
those of a rail with Z'' = 0.999/R (the contact is flagged)."""


def static_patch(config: Config, vehicle: Vehicle):
    """Hertz patch of the static wheel load on a flat rail (dict of floats; cached, do not modify)."""
    return _static_patch(config.rail, vehicle)


@functools.lru_cache(maxsize=4096)
def _static_patch(rail, vehicle: Vehicle):
    A, B = hertz.wheel_rail_curvatures(
        vehicle.wheel_radius_m, 0.0, rail.crown_radius_m, vehicle.wheel_transverse_radius_m
    )
    out = hertz.hertz_ellipse(vehicle.static_wheel_load_n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    return {k: float(v) for k, v in out.items()}


def steady_creepage(config: Config, vehicle: Vehicle, friction_coefficient=None) -> float:
    """Creepage transmitting the tractive torque at the static load on a flat rail (Carter inverse), at the
    config's friction coefficient or the one given (a passage's drawn one)."""
    mu = config.contact.friction_coefficient if friction_coefficient is None else friction_coefficient
    return _steady_creepage(config.rail, mu, vehicle)


@functools.lru_cache(maxsize=4096)
def _steady_creepage(rail, mu: float, vehicle: Vehicle) -> float:
    patch = _static_patch(rail, vehicle)
    xs = creep.saturation_creepage(
        vehicle.static_wheel_load_n, patch["a_m"], patch["b_m"], mu, rail.shear_modulus_pa, rail.poisson_ratio
    )
    try:
        return float(creep.carter_creepage(vehicle.tractive_force_n, vehicle.static_wheel_load_n, xs, mu))
    except ValueError:
        raise ValueError(
            f"vehicle.tractive_torque_n_m: {vehicle.name}'s torque {vehicle.tractive_torque_n_m} N m "
            f"exceeds the adhesion mu N R at the static load"
        ) from None


def steady_wear(config: Config, vehicle: Vehicle, hardness_hv=None) -> dict:
    """One passage of the static wheel at its steady creepage over a flat rail of ``hardness_hv`` (default
    ``rail.hardness_hv``): the slip zone and the worn depth w = integral over the patch of k p s / H
    (docs/model.md section 6; k with the wear law's factors, study.variants.variant_wear_scale, but a weld
    metal's), per passage and per MGT of the traffic (m)."""
    rail = config.rail
    hardness = rail.hardness_hv if hardness_hv is None else hardness_hv
    patch = static_patch(config, vehicle)
    a, p0 = patch["a_m"], patch["p0_pa"]
    xi = steady_creepage(config, vehicle)
    cx = float(hertz.strip_slip_coefficient(a / patch["b_m"], rail.poisson_ratio, config.contact.cx_mode))
    k_slip = float(
        slip.slip_gradient(p0, a, config.contact.friction_coefficient, rail.shear_modulus_pa, rail.poisson_ratio, cx)
    )
    x = np.linspace(-a, a, PATCH_POINTS)
    s = slip.slip(x, xi, a, k_slip)
    p = slip.pressure(x, p0, a)
    k = archard_coefficient(s * vehicle.speed_m_s, p, hardness, config.wear)
    scale = config.wear.coefficient_scale * (hardness / rail.hardness_hv) ** (-config.wear.hardness_exponent)
    per_passage = float(scale * np.trapezoid(k * p * s, x) / (hardness * HV_TO_PA))
    return {
        "creepage": xi,
        "cx": cx,
        "slip_zone_m": 2 * xi / k_slip,
        "wear_per_passage_m": per_passage,
        "wear_per_mgt_m": per_passage * vehicle.axles_per_mgt(),
    }


def flat_rail_wear_per_mgt_m(config: Config, hardness_hv=None) -> float:
    """The depth the config's whole traffic wears off a flat rail of ``hardness_hv`` per MGT, m."""
    return sum(steady_wear(config, v, hardness_hv)["wear_per_mgt_m"] for v in config.traffic_vehicles)
