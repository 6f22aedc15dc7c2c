"""The traffic of a wear step: the passages that run (nominal vehicles or Monte Carlo draws) and the contact filter
of each vehicle type."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from ..config.bounds import MONTE_CARLO_SIGMAS
from ..config.study_config import Config
from ..engine.member_rows import axle_layout
from ..physics import static_contact


def filter_cutoff_m(config: Config, vehicle) -> float:
    """The contact filter's cut-off for one vehicle type's wear: ``wear.filter_cutoff_m`` where given, else
    ``wear.filter_cutoff_scale`` times the nominal contact length 2 a0 of that vehicle's static patch (the
    patch that wore the rail is the one that smooths it, so no other vehicle of the traffic can move it)."""
    if config.wear.filter_cutoff_m > 0:
        return config.wear.filter_cutoff_m
    return config.wear.filter_cutoff_scale * 2.0 * static_contact.static_patch(config, vehicle)["a_m"]


def sampled_traffic(traffic) -> bool:
    """Whether a ``[traffic]`` table draws its passages (Monte Carlo) rather than running the nominal vehicles."""
    return bool(
        traffic.samples_per_vehicle > 1
        or traffic.speed_cv
        or traffic.axle_load_cv
        or traffic.torque_cv
        or traffic.friction_cv
    )


@dataclass(frozen=True)
class Passage:
    """One simulated passage of a wear step: the vehicle as it runs (a Monte Carlo sample or the nominal
    vehicle), its friction, the passages per MGT it stands for (a passage of a bogie of K axles is K axle
    passages), and its vehicle type (the index of its
    nominal vehicle in ``config.vehicles``)."""

    vehicle: object
    friction_coefficient: float
    passages_per_mgt: float
    vehicle_type: int


def step_passages(step: int, config) -> list:
    """The passages of one wear step (:class:`Passage`). Vehicle types of zero tonnage share carry no
    traffic and run nothing (they draw no random numbers either), so they change no result."""
    traffic = config.traffic
    n = traffic.samples_per_vehicle
    sampled = sampled_traffic(traffic)
    rng = np.random.default_rng([traffic.seed, step])
    out = []
    for f, vehicle in enumerate(config.vehicles):
        if vehicle.tonnage_share == 0.0:
            continue
        for _ in range(n):
            draw = np.clip(rng.standard_normal(4), -MONTE_CARLO_SIGMAS, MONTE_CARLO_SIGMAS)
            sample, mu = (
                drawn(vehicle, config.contact.friction_coefficient, traffic, draw)
                if sampled
                else (vehicle, config.contact.friction_coefficient)
            )
            # a member runs all its axles: it stands for axles_per_mgt / axles of its passages per MGT
            out.append(Passage(sample, mu, sample.axles_per_mgt() / (n * axle_layout(sample).axles), f))
    return out


def drawn(vehicle, friction_coefficient, traffic, draw):
    """(vehicle, friction coefficient) of one draw: ``draw`` holds the standard normal deviates of the speed,
    the axle load, the torque and the friction, each scaled by its coefficient of variation."""
    sample = dataclasses.replace(
        vehicle,
        speed_km_h=vehicle.speed_km_h * (1 + traffic.speed_cv * draw[0]),
        axle_load_t=vehicle.axle_load_t * (1 + traffic.axle_load_cv * draw[1]),
        tractive_torque_n_m=vehicle.tractive_torque_n_m * (1 + traffic.torque_cv * draw[2]),
    )
    return sample, friction_coefficient * (1 + traffic.friction_cv * draw[3])


def range_corners(config, vehicle):
    """The vehicle at the corners of its Monte Carlo range, +-MONTE_CARLO_SIGMAS in every drawn quantity
    (itself alone without drawn traffic): (vehicle, friction coefficient) pairs."""
    mu = config.contact.friction_coefficient
    if not sampled_traffic(config.traffic):
        return [(vehicle, mu)]
    corners = itertools.product((-MONTE_CARLO_SIGMAS, MONTE_CARLO_SIGMAS), repeat=4)
    return [drawn(vehicle, mu, config.traffic, draw) for draw in corners]
