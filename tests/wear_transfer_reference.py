"""The quasi-static wear transfer of a wave on the rail, by each pressure model and by the elastic half-space
(halfspace_bem): the reference behind studies/wear_transfer.py and tests/test_contact_patch.py.

The wheel at its static load stands at ``positions`` points over one wavelength of a cosine rail. At each, the local
Archard deposit p(x) s(x) along the centre line (Carter's slip at a fixed creepage) is laid on the rail, and the
deposit of all positions is one period of the wear that traffic lays on that wave. Its part in phase with the rail
(a crest wearing more: the wave decays) and in quadrature (the wave travels), over the mean wear and per um of
wave, is the transfer, for:

- ``ellipse``: the equivalent ellipse's pressure and slip zone (contact.pressure 'ellipse');
- ``resolved, ellipse's ends``: its pressure scaled by 8 bounded modes fitted to the raw relief, on the ellipse's
  patch (the resolved pressure's wear before its ends moved);
- ``resolved``: the wear of contact.pressure 'resolved' (physics.wear.step_wear_volumes): the wear fit's 8 bounded
  modes and two edge modes from the smoothed relief, the slip zone on the patch whose ends they move;
- ``BEM, ellipse's slip``: the half-space's centre-line pressure on the ellipse's slip zone: the pressure's shape
  alone;
- ``BEM``: the half-space's pressure on the slip zone of its own patch (its ends and centre).
"""

import halfspace_bem
import numpy as np

from diffwear_ti import contact_patch
from diffwear_ti.core.constants import contact_modulus_pa
from diffwear_ti.physics import resolved_pressure as rp
from diffwear_ti.physics import slip as sl
from diffwear_ti.physics import wear

GRID_HALF_LENGTH_M = 0.1
GRID_SPACING_M = 2e-5
BEM_CELLS = (161, 97)
"""Cells along and across: a/50 along (241 cells change the BEM's columns by 1 %)."""
SLIP_FRACTION = 0.18
"""d0 / a of the flat rail's patch: Carter's T / (mu N) = 1 - (1 - d0 / a)^2 = 0.33, the Figure 13 locos'."""
MODELS = ("ellipse", "resolved, ellipse's ends", "resolved", "BEM, ellipse's slip", "BEM")


def deposits(config, vehicle, x, z, x_wheel, creepage, constants):
    """{model: p s on x} of the wheel at x_wheel."""
    e_star, shear_modulus, nu, mu = constants
    load = vehicle.static_wheel_load_n

    def carter(p0, a, centre):
        k = sl.slip_gradient(p0, a, mu, shear_modulus, nu, 1.0)
        return sl.pressure(x - centre, p0, a), sl.slip(x - centre, creepage, a, k), k

    ellipse = contact_patch(config, vehicle, x, z, x_wheel, normal_load_n=load, model="non_hertzian")
    a, b, centre, p0 = ellipse.a_m, ellipse.b_m, ellipse.centre_m, ellipse.peak_pressure_pa
    pressure, slip, k_slip = carter(p0, a, centre)
    xi = np.clip((x - centre) / a, -1.0, 1.0)
    inside = np.abs(x - centre) < a

    def ratio(modes):
        return np.where(inside, np.maximum(1.0 + rp.mode_sum(modes[:rp.WEAR_MODES], xi) / p0, 0.0), 1.0)

    def wear_modes(table):
        return rp.tabulated_modes(table, z, x[0], x[1] - x[0], a, b, centre, e_star, x_wheel, vehicle.wheel_radius_m)

    out = {"ellipse": pressure * slip,
           "resolved, ellipse's ends": pressure * ratio(wear_modes(rp.operator_table(rp.WEAR_MODES))) * slip}
    modes = wear_modes(rp.wear_operator_table())
    place, moved_p0, moved_a, moved_k, _ = wear.edge_corrected_patch(centre, p0, a, k_slip, modes)
    out["resolved"] = (sl.pressure(x - place, moved_p0, moved_a) * ratio(modes)
                       * sl.slip(x - place, creepage, moved_a, moved_k))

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
        for model, deposit in deposits(config, vehicle, x, z, j * wavelength_m / positions, creepage,
                                       constants).items():
            np.add.at(period[model], where, deposit)
    phase = 2 * np.pi * np.arange(bins) / bins
    per_um = 1e-6 / amplitude_m
    return {model: (2 * np.mean(w * np.cos(phase)) / w.mean() * per_um,
                    2 * np.mean(w * np.sin(phase)) / w.mean() * per_um) for model, w in period.items()}


def driven_setup(config, vehicle):
    """(constants, creepage) for :func:`wear_transfer`: E*, G, nu and mu of ``config``, and the creepage whose
    slip zone on the flat rail's patch is SLIP_FRACTION of it."""
    rail = config.rail
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    shear_modulus = rail.youngs_modulus_pa / (2.0 * (1.0 + rail.poisson_ratio))
    mu = config.contact.friction_coefficient
    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * GRID_SPACING_M, GRID_SPACING_M)
    flat = contact_patch(config, vehicle, x, 0.0 * x, 0.0, normal_load_n=vehicle.static_wheel_load_n,
                         model="non_hertzian")
    k_slip = float(sl.slip_gradient(flat.peak_pressure_pa, flat.a_m, mu, shear_modulus, rail.poisson_ratio, 1.0))
    return (e_star, shear_modulus, rail.poisson_ratio, mu), SLIP_FRACTION * flat.a_m * k_slip
