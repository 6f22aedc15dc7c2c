"""The quasi-static wear transfer of a wave on the rail, by each pressure model and by the elastic half-space
(physics.halfspace_bem): the reference behind studies/wear_transfer.py and tests/test_contact_patch.py.

The wheel at its static load stands at ``positions`` points over one wavelength of a cosine rail. At each, the local
Archard deposit p(x) s(x) along the centre line (Carter's slip at a fixed creepage) is laid on the rail, and the
deposit of all positions is one period of the wear that traffic lays on that wave. Its part in phase with the rail
(a crest wearing more: the wave decays) and in quadrature (the wave travels), over the mean wear and per um of
wave, is the transfer, for:

- ``ellipse``: the engine's wear of a step (physics.wear.step_wear_volumes) on the equivalent ellipse's patch
  under its pressure (contact.pressure 'ellipse');
- ``resolved``: the same with the wear fit of contact.pressure 'resolved': its 8 bounded modes and its two edge
  modes from the smoothed relief, the slip zone on the patch whose ends they move;
- ``BEM, ellipse's slip``: the half-space's centre-line pressure on the ellipse's slip zone: the pressure's shape
  alone;
- ``BEM``: the half-space's pressure on the slip zone of its own patch (its ends and centre).
"""

import numpy as np

from ..core.constants import contact_modulus_pa
from ..physics import halfspace_bem, wear
from ..physics import resolved_pressure as rp
from ..physics import slip as sl
from .quasi_static_contact import contact_patch

GRID_HALF_LENGTH_M = 0.1
GRID_SPACING_M = 2e-5
BEM_CELLS = (161, 97)
"""Cells along and across: a/50 along (241 cells change the BEM's columns by 1 %)."""
SLIP_FRACTION = 0.18
"""d0 / a of the flat rail's patch: Carter's T / (mu N) = 1 - (1 - d0 / a)^2 = 0.33, the Figure 13 locos'."""
MODELS = ("ellipse", "resolved", "BEM, ellipse's slip", "BEM")


def engine_deposit(x, place_x_m, p0_pa, a_m, creepage, k_slip, wear_law, pressure_modes=None):
    """The wear of one step of the engine's own slip zone (physics.wear.step_wear_volumes: its 16 sub-intervals,
    at a slip velocity in the mild regime and a uniform hardness, so the volume is the sub-interval's p s), each
    laid on the grid x over one grid spacing (physics.wear.deposit), per unit of the wear coefficient."""
    positions, volumes = wear.step_wear_volumes(
        place_x_m,
        p0_pa,
        a_m,
        creepage,
        k_slip,
        1.0,
        1.0,
        0.3,
        lambda _x: 274.0,
        wear_law,
        pressure_modes=pressure_modes,
    )
    row = np.zeros(x.size)
    wear.deposit(row, x[0], x[1] - x[0], positions, volumes, x[1] - x[0])
    return row


def deposits(config, vehicle, x, z, x_wheel, creepage, constants):
    """{model: the deposit on x} of the wheel at x_wheel: the engine's (step_wear_volumes) for the ellipse and the
    resolved pressure, p s on the grid for the half-space's pressure."""
    e_star, shear_modulus, nu, mu = constants
    load = vehicle.static_wheel_load_n

    def carter(p0, a, centre):
        k = float(sl.slip_gradient(p0, a, mu, shear_modulus, nu, 1.0))
        return sl.pressure(x - centre, p0, a), sl.slip(x - centre, creepage, a, k), k

    ellipse = contact_patch(config, vehicle, x, z, x_wheel, normal_load_n=load, model="non_hertzian")
    a, b, centre, p0 = ellipse.a_m, ellipse.b_m, ellipse.centre_m, ellipse.peak_pressure_pa
    _, slip, k_slip = carter(p0, a, centre)
    modes = rp.tabulated_modes(
        rp.wear_operator_table(), z, x[0], x[1] - x[0], a, b, centre, e_star, x_wheel, vehicle.wheel_radius_m
    )
    out = {
        "ellipse": engine_deposit(x, centre, p0, a, creepage, k_slip, config.wear),
        "resolved": engine_deposit(x, centre, p0, a, creepage, k_slip, config.wear, pressure_modes=modes),
    }
    bem = halfspace_bem.wheel_on_rail(config, vehicle, x, z, x_wheel, normal_load_n=load, cells=BEM_CELLS)
    bem_pressure = np.interp(x, bem.x_m, bem.centre_line_pressure_pa, left=0.0, right=0.0)
    out["BEM, ellipse's slip"] = bem_pressure * slip
    out["BEM"] = bem_pressure * carter(bem.peak_pressure_pa, bem.a_m, bem.centre_m)[1]
    return out


def wear_transfer(config, vehicle, wavelength_m, amplitude_m, positions, constants, creepage):
    """{model: (in phase, quadrature)} of the deposit over its mean, per um of wave."""
    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * GRID_SPACING_M, GRID_SPACING_M)
    z = amplitude_m * np.cos(2 * np.pi * x / wavelength_m)
    bins = round(wavelength_m / GRID_SPACING_M)
    period = {model: np.zeros(bins) for model in MODELS}
    where = np.round((x % wavelength_m) / GRID_SPACING_M).astype(int) % bins
    for j in range(positions):
        for model, deposit in deposits(
            config, vehicle, x, z, j * wavelength_m / positions, creepage, constants
        ).items():
            np.add.at(period[model], where, deposit)
    phase = 2 * np.pi * np.arange(bins) / bins
    per_um = 1e-6 / amplitude_m
    return {
        model: (2 * np.mean(w * np.cos(phase)) / w.mean() * per_um, 2 * np.mean(w * np.sin(phase)) / w.mean() * per_um)
        for model, w in period.items()
    }


def driven_setup(config, vehicle):
    """(constants, creepage) for :func:`wear_transfer`: E*, G, nu and mu of ``config``, and the creepage whose
    slip zone on the flat rail's patch is SLIP_FRACTION of it."""
    rail = config.rail
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    shear_modulus = rail.youngs_modulus_pa / (2.0 * (1.0 + rail.poisson_ratio))
    mu = config.contact.friction_coefficient
    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * GRID_SPACING_M, GRID_SPACING_M)
    flat = contact_patch(
        config, vehicle, x, 0.0 * x, 0.0, normal_load_n=vehicle.static_wheel_load_n, model="non_hertzian"
    )
    k_slip = float(sl.slip_gradient(flat.peak_pressure_pa, flat.a_m, mu, shear_modulus, rail.poisson_ratio, 1.0))
    return (e_star, shear_modulus, rail.poisson_ratio, mu), SLIP_FRACTION * flat.a_m * k_slip
