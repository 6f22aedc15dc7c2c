"""A vehicle's wheel at rest on the flat rail: its Hertz patch under the static load, and the steady creepage its
torque needs (cached per rail and vehicle)."""

import functools

from ..config.groups import Vehicle
from ..config.study_config import Config
from ..physics import creep, hertz

MAX_CONCAVITY_OF_WHEEL = 0.999
"""Where the rail is concave beyond the wheel (Z'' >= 1/R, two-point contact), the Hertz data are
those of a rail with Z'' = 0.999/R (the contact is flagged)."""


def static_patch(config: Config, vehicle: Vehicle):
    """Hertz patch of the static wheel load on a flat rail (dict of floats; cached, do not modify)."""
    return _static_patch(config.rail, vehicle)


@functools.lru_cache(maxsize=4096)
def _static_patch(rail, vehicle: Vehicle):
    A, B = hertz.wheel_rail_curvatures(vehicle.wheel_radius_m, 0.0, rail.crown_radius_m,
                                       vehicle.wheel_transverse_radius_m)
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
    xs = creep.saturation_creepage(vehicle.static_wheel_load_n, patch["a_m"], patch["b_m"], mu,
                                   rail.shear_modulus_pa, rail.poisson_ratio)
    try:
        return float(creep.carter_creepage(vehicle.tractive_force_n, vehicle.static_wheel_load_n, xs, mu))
    except ValueError:
        raise ValueError(f"vehicle.tractive_torque_n_m: {vehicle.name}'s torque {vehicle.tractive_torque_n_m} N m "
                         f"exceeds the adhesion mu N R at the static load") from None
