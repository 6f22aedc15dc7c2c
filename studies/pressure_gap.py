"""The pressure the rail really feels: the quasi-static contact of the passenger loco's wheel under its static load
on a rail with sinusoidal roughness (uniform across the width), by the elastic half-space (the boundary-element
reference of physics.halfspace_bem) beside the two contact models (diffwear_ti.contact_patch). Prints, per
roughness and wheel position, the peak pressure of each and, at the half-space's approach, each model's force:

    python studies/pressure_gap.py

The columns: the BEM's peak pressure (MPa); each model's peak at the same load and its gap to the BEM's (%);
each model's force at the BEM's approach, against the load (%). This is the table the resolved pressure is to
close (the equivalent ellipse's force is right, its peak is not).
"""

import os

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

ROUGHNESS = [(1e-6 * amplitude, 0.01) for amplitude in (1, 2, 3, 4, 5)] + [
    (1e-6 * amplitude, 0.07) for amplitude in (5, 10, 15, 20)
]
"""(amplitude m, wavelength m) of the rails."""
PHASES = {"crest": 0.0, "falling": 0.25, "trough": 0.5}
"""Wheel positions as the fraction of a wavelength past a crest."""
GRID_HALF_LENGTH_M = 0.1
GRID_SPACING_M = 2e-5
MODELS = ("hertz", "non_hertzian")


def comparison(config, vehicle, amplitude_m, wavelength_m, phase):
    """{name: value} of one rail and wheel position: the BEM's approach (m) and peak (Pa), each model's peak at the
    load (Pa) and force at the BEM's approach (N)."""
    from diffwear_ti import contact_patch
    from diffwear_ti.physics import halfspace_bem

    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * GRID_SPACING_M, GRID_SPACING_M)
    x_wheel = phase * wavelength_m
    z = amplitude_m * np.cos(2 * np.pi * x / wavelength_m)
    load = vehicle.static_wheel_load_n
    bem = halfspace_bem.wheel_on_rail(config, vehicle, x, z, x_wheel, normal_load_n=load)
    out = {"bem_approach_m": bem.approach_m, "bem_peak_pa": bem.peak_pressure_pa}
    for model in MODELS:
        at_load = contact_patch(config, vehicle, x, z, x_wheel, normal_load_n=load, model=model)
        at_approach = contact_patch(config, vehicle, x, z, x_wheel, approach_m=bem.approach_m, model=model)
        out[f"{model}_peak_pa"] = at_load.peak_pressure_pa
        out[f"{model}_force_n"] = at_approach.normal_force_n
    out["resolved_peak_pa"] = contact_patch(
        config, vehicle, x, z, x_wheel, normal_load_n=load, model="non_hertzian", pressure="resolved"
    ).peak_pressure_pa
    return out


def main():
    from diffwear_ti import preset

    config = preset()
    vehicle = config.vehicle("passenger_loco")
    load = vehicle.static_wheel_load_n
    print(
        f"{vehicle.name}, {load / 1e3:.1f} kN; peak pressure gap = model / BEM - 1, force = model's at the BEM's "
        "approach / load - 1"
    )
    print(
        f"{'rail':>14} {'wheel':>8} {'BEM peak':>9} | {'Hertz peak':>10} {'gap':>7} {'force':>7} | "
        f"{'ellipse peak':>12} {'gap':>7} {'force':>7} | {'resolved peak':>13} {'gap':>7}"
    )
    for amplitude, wavelength in ROUGHNESS:
        for name, phase in PHASES.items():
            row = comparison(config, vehicle, amplitude, wavelength, phase)
            cells = [
                f"{amplitude * 1e6:4.0f} um/{wavelength * 1e3:3.0f} mm",
                f"{name:>8}",
                f"{row['bem_peak_pa'] / 1e6:5.0f} MPa",
            ]
            for model in MODELS:
                peak = row[f"{model}_peak_pa"]
                width = 10 if model == "hertz" else 12
                cells.append(
                    f"| {peak / 1e6:{width - 4}.0f} MPa {100 * (peak / row['bem_peak_pa'] - 1):+6.1f}% "
                    f"{100 * (row[f'{model}_force_n'] / load - 1):+6.2f}%"
                )
            resolved = row["resolved_peak_pa"]
            cells.append(f"| {resolved / 1e6:9.0f} MPa {100 * (resolved / row['bem_peak_pa'] - 1):+6.1f}%")
            print(" ".join(cells))


if __name__ == "__main__":
    main()
