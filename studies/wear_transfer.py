"""How a wave on the rail wears, by each pressure model against the elastic half-space: the quasi-static wear
transfer.

The passenger loco's wheel at its static load stands at POSITIONS points over one wavelength of a cosine rail of
1 um. At each, the local Archard deposit p(x) s(x) along the centre line (Carter's slip at a fixed creepage,
the slip zone half the driven locos' d0 / a = 0.18 of the patch) is laid on the rail, and the deposit of all
positions is one period of the wear that traffic lays on that wave. Its part in phase with the rail (a crest
wearing more: the wave decays) and in quadrature (the wave travels), over the mean wear and per um of wave,
is printed for:

- ``ellipse``: the equivalent ellipse's pressure and slip zone (contact.pressure 'ellipse');
- ``resolved``: its pressure scaled by the wear's 8 resolved modes (contact.pressure 'resolved', the kernel's
  operator table);
- ``ends moved``: the same with the fit's two edge modes, which move the patch's ends and with them the slip zone
  (a prototype, docs/model.md section 3b: it reproduces the half-space here, but is not yet stable in the wear
  loop);
- ``BEM, ellipse's slip``: the half-space's centre-line pressure (tests/halfspace_bem.py) on the ellipse's slip
  zone: the pressure's shape alone;
- ``BEM``: the half-space's pressure on the slip zone of its own patch (its ends and centre).

    python studies/wear_transfer.py [--waves-mm 5 10 15 20 30 40] [--positions 16]

About a minute per wavelength on one core. The figures in docs/model.md section 3b came from the defaults.
"""

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

GRID_HALF_LENGTH_M = 0.1
GRID_SPACING_M = 2e-5
BEM_CELLS = (161, 97)
"""Cells along and across: a/50 along (241 cells change the BEM's columns by 1 %)."""
SLIP_FRACTION = 0.18
"""d0 / a of the flat rail's patch: Carter's T / (mu N) = 1 - (1 - d0 / a)^2 = 0.33, the Figure 13 locos'."""
MODELS = ("ellipse", "resolved", "ends moved", "BEM, ellipse's slip", "BEM")


def edge_fit(x_m, relief_m, xi, b_m, contact_modulus_pa):
    """The resolved fit on the grid with the two edge modes: (the 8 bounded coefficients, stretch * p0, shift * p0)
    in Pa (the prototype of docs/model.md section 3b)."""
    from diffwear_ti.physics import resolved_pressure as rp

    half_dxi = 0.5 * (xi[1] - xi[0])
    low, high = np.clip(xi - half_dxi, -1.0, 1.0), np.clip(xi + half_dxi, -1.0, 1.0)
    edges = np.stack([(np.arcsin(high) - np.arcsin(low)), (np.sqrt(1 - low**2) - np.sqrt(1 - high**2))],
                     axis=1) / (high - low)[:, None]
    basis = np.concatenate([rp.bounded_basis(xi, rp.WEAR_MODES), edges], axis=1)
    half_widths = b_m * np.sqrt(1.0 - xi**2)
    response = rp.strip_influence(x_m, half_widths, contact_modulus_pa) @ basis
    load = (0.5 * np.pi * half_widths * (x_m[1] - x_m[0])) @ basis
    coefficients, _ = rp.constrained_fit(response, relief_m, load)
    return coefficients[:-2], coefficients[-2], coefficients[-1]


def deposits(config, vehicle, x, z, x_wheel, creepage, constants):
    """{model: p s on x} of the wheel at x_wheel."""
    import halfspace_bem

    from diffwear_ti import contact_patch
    from diffwear_ti.physics import resolved_pressure as rp
    from diffwear_ti.physics import slip as sl

    e_star, shear_modulus, nu, mu, wear_table = constants
    load = vehicle.static_wheel_load_n

    def carter(p0, a, centre):
        k = sl.slip_gradient(p0, a, mu, shear_modulus, nu, 1.0)
        return sl.pressure(x - centre, p0, a), sl.slip(x - centre, creepage, a, k)

    ellipse = contact_patch(config, vehicle, x, z, x_wheel, normal_load_n=load, model="non_hertzian")
    a, b, centre, p0 = ellipse.a_m, ellipse.b_m, ellipse.centre_m, ellipse.peak_pressure_pa
    pressure, slip = carter(p0, a, centre)
    xi = np.clip((x - centre) / a, -1.0, 1.0)
    inside = np.abs(x - centre) < a
    modes = rp.tabulated_modes(wear_table, z, x[0], x[1] - x[0], a, b, centre, e_star, x_wheel, vehicle.wheel_radius_m)
    ratio = np.where(inside, np.maximum(1.0 + rp.mode_sum(modes, xi) / p0, 0.0), 1.0)
    out = {"ellipse": pressure * slip, "resolved": pressure * ratio * slip}

    gap = z[inside] - rp.wheel_drop_m(x[inside], x_wheel, vehicle.wheel_radius_m)
    bounded, stretch, shift = edge_fit(x[inside], rp.patch_residual(x[inside], gap, centre, a), xi[inside], b, e_star)
    moved_a, moved_centre = a * (1.0 + stretch / p0), centre + a * shift / p0
    moved_pressure, moved_slip = carter(p0 * a / moved_a, moved_a, moved_centre)
    moved_ratio = np.where(inside, np.maximum(1.0 + rp.mode_sum(bounded, xi) / p0, 0.0), 1.0)
    out["ends moved"] = moved_pressure * moved_ratio * moved_slip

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--waves-mm", type=float, nargs="+", default=[5, 10, 15, 20, 30, 40])
    parser.add_argument("--amplitude-um", type=float, default=1.0)
    parser.add_argument("--positions", type=int, default=16)
    args = parser.parse_args()

    from diffwear_ti import contact_patch, preset
    from diffwear_ti.core.constants import contact_modulus_pa
    from diffwear_ti.physics import resolved_pressure as rp
    from diffwear_ti.physics import slip as sl

    config = preset()
    vehicle = config.vehicle("passenger_loco")
    rail = config.rail
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    shear_modulus = rail.youngs_modulus_pa / (2.0 * (1.0 + rail.poisson_ratio))
    mu = config.contact.friction_coefficient
    constants = (e_star, shear_modulus, rail.poisson_ratio, mu, rp.operator_table(rp.WEAR_MODES))
    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * GRID_SPACING_M, GRID_SPACING_M)
    flat = contact_patch(config, vehicle, x, 0.0 * x, 0.0, normal_load_n=vehicle.static_wheel_load_n,
                         model="non_hertzian")
    creepage = SLIP_FRACTION * flat.a_m * float(sl.slip_gradient(flat.peak_pressure_pa, flat.a_m, mu, shear_modulus,
                                                                 rail.poisson_ratio, 1.0))
    print(f"{vehicle.name}, {vehicle.static_wheel_load_n / 1e3:.1f} kN, {args.amplitude_um:g} um waves, d0/a = "
          f"{SLIP_FRACTION} on the flat rail; wear in phase with the rail / in quadrature, over its mean, per um")
    print(f"{'wave':>7} " + " ".join(f"{m:>22}" for m in MODELS))
    for wave_mm in args.waves_mm:
        row = wear_transfer(config, vehicle, 1e-3 * wave_mm, 1e-6 * args.amplitude_um, args.positions, constants,
                            creepage)
        print(f"{wave_mm:4.0f} mm " + " ".join(f"{row[m][0]:+10.4f} / {row[m][1]:+8.4f}" for m in MODELS),
              flush=True)


if __name__ == "__main__":
    main()
