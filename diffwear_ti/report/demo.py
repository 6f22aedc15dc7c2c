"""A runnable tour of the physics references on the paper's parameter set.

For each vehicle of the traffic: the static Hertz patch, Carter's saturation and
steady creepage for the tractive torque, the slip zone, the Archard wear of one
passage on a flat homogeneous rail, and the margin to the elastic limit.
Then the quality metrics of the paper's 200 mm / 0.1 mm irregularity.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..config.study_config import load_config, preset
from ..physics import creep, geometry, metrics, plasticity, profiles
from ..physics.static_contact import static_patch, steady_wear


def steady_contact(config, vehicle):
    """The static contact of one vehicle's wheel on a flat rail, as a dict of scalars (SI units)."""
    rail, mu = config.rail, config.contact.friction_coefficient
    n = vehicle.static_wheel_load_n
    patch = static_patch(config, vehicle)
    a, b, p0 = patch["a_m"], patch["b_m"], patch["p0_pa"]
    xs = float(creep.saturation_creepage(n, a, b, mu, rail.shear_modulus_pa, rail.poisson_ratio))
    wear = steady_wear(config, vehicle)
    q_over_n = abs(vehicle.tractive_force_n) / n
    limit = float(plasticity.elastic_limit(mu, q_over_n, rail.poisson_ratio))
    kappa = float(plasticity.shear_yield_pa(rail.hardness_hv))
    return dict(
        normal_force_n=n,
        a_m=a,
        b_m=b,
        p0_pa=p0,
        hertz_constant_n_m15=patch["hertz_constant_n_m15"],
        saturation_creepage=xs,
        **wear,
        elastic_limit_p0_over_kappa=limit,
        p0_over_kappa=p0 / kappa,
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", help="TOML config (default: the paper's Table 1)")
    args = parser.parse_args(argv)
    config = load_config(args.config) if args.config else preset()
    print("diffwear_ti physics tour on", args.config or "the Sichani & Bezin Table 1 parameter set")
    for v in config.vehicles:
        c = steady_contact(config, v)
        print(
            f"\n{v.name}: {v.speed_km_h:g} km/h, wheel load {c['normal_force_n'] / 1e3:.1f} kN, "
            f"torque {v.tractive_torque_n_m:g} N m"
        )
        print(
            f"  Hertz patch        a = {c['a_m'] * 1e3:.2f} mm, b = {c['b_m'] * 1e3:.2f} mm, "
            f"p0 = {c['p0_pa'] / 1e9:.3f} GPa, C_H = {c['hertz_constant_n_m15']:.4g} N/m^1.5"
        )
        print(
            f"  creepage           steady {c['creepage']:.3e} (saturation {c['saturation_creepage']:.3e}), "
            f"c_x = {c['cx']:.3f}, slip zone {c['slip_zone_m'] * 1e3:.2f} mm of {2 * c['a_m'] * 1e3:.2f} mm"
        )
        print(
            f"  Archard wear       {c['wear_per_passage_m'] * 1e9:.4f} nm per passage, "
            f"{c['wear_per_mgt_m'] * 1e6:.2f} um per MGT of its share"
        )
        verdict = "exceeded" if c["p0_over_kappa"] > c["elastic_limit_p0_over_kappa"] else "elastic"
        print(
            f"  plasticity         p0/kappa = {c['p0_over_kappa']:.3f}, elastic limit "
            f"{c['elastic_limit_p0_over_kappa']:.3f} ({verdict})"
        )
    dx = config.numerics.grid_spacing_m
    x = np.arange(0.0, config.section.length_m + dx / 2, dx)
    z = profiles.cosine_irregularity(x, config.section.weld_position_m, 0.2, 1e-4)
    q = metrics.surface_quality(z, dx, speed_km_h=config.vehicles[0].speed_km_h)
    r = config.vehicles[0].wheel_radius_m
    geo = geometry.contact_geometry(z, dx, r, 0.007)
    print("\n200 mm / 0.1 mm cosine irregularity on the 1 m section:")
    print(
        f"  vertical deviation {q['vertical_deviation_mm']:.3f} mm, versine {q['versine_mm']:.3f} mm, "
        f"max gradient {q['max_gradient_mrad']:.3f} mrad (QI {q['quality_index']:.2f}), "
        f"ramp-angle change {q['ramp_angle_change_mrad']:.3f} mrad"
    )
    print(
        f"  contact shift S within [{geo['shift_m'].min() * 1e3:.3f}, {geo['shift_m'].max() * 1e3:.3f}] mm "
        f"for R = {r} m; two-point contact: {'yes' if geo['two_point'].any() else 'no'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
