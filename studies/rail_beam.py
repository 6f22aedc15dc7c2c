"""Euler-Bernoulli against Timoshenko rail, side by side: static deflection, the point receptance (mid-span and
above a sleeper) and the P1/P2 forces of a dipped weld (10 mrad, 120 km/h, the passenger loco).

    python studies/rail_beam.py [--out docs]

Prints the figures quoted in docs/model.md and draws rail_beam.png/.pdf in --out.
"""

import argparse
import dataclasses
import os
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs")
    args = parser.parse_args()
    import numpy as np

    from diffwear_ti import preset
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.engine.host import DynamicsEngine
    from diffwear_ti.engine.track import TrackModel, pinned_pinned_frequency_hz
    from diffwear_ti.physics import profiles
    from diffwear_ti.report.figure_base import pyplot, save_figure
    from diffwear_ti.runs.passage_run import WheelPassage, weld_forces

    init_taichi("cpu")
    paper = preset()
    rail = paper.rail
    freq = np.geomspace(20.0, 3000.0, 1200)
    plt = pyplot()
    fig, (ax_r, ax_f) = plt.subplots(1, 2, figsize=(12, 4.2), layout="constrained")
    for theory, style in (("euler_bernoulli", "-"), ("timoshenko", "--")):
        cfg = paper.replace(track=dataclasses.replace(paper.track, rail_beam=theory))
        track = TrackModel(cfg.rail, cfg.track, cfg.numerics)
        mid, above = track.mid_span_m(), track.above_sleeper_m()
        w_mid = track.rail_deflection(track.static_deflection(mid, 98.1e3), mid)
        w_above = track.rail_deflection(track.static_deflection(above, 98.1e3), above)
        shear = rail.shear_stiffness_n if theory == "timoshenko" else float("inf")
        rho_i = rail.rotary_inertia_kg_m if theory == "timoshenko" else 0.0
        pp = pinned_pinned_frequency_hz(
            rail.bending_stiffness_n_m2, rail.mass_per_length_kg_m, paper.track.sleeper_spacing_m, shear, rho_i
        )
        r_mid, r_above = np.abs(track.receptance(mid, freq)), np.abs(track.receptance(above, freq))
        band = np.flatnonzero((freq > 600) & (freq < 2000))
        local = [i for i in band if r_mid[i] > r_mid[i - 1] and r_mid[i] > r_mid[i + 1]]
        peak = freq[max(local, key=lambda i: r_mid[i])]  # the pinned-pinned resonance at mid-span
        engine = DynamicsEngine(cfg, track=track)
        veh = paper.vehicle("passenger_loco")
        x = engine.section.section_x()
        dip = profiles.dipped_weld(x, engine.section.weld_m, 0.01, 0.5)
        members, rows = engine.build([(veh, dip, None)])
        rec = engine.run(members, rows, record_every=1).records
        xw, force = rec["x_wheel_m"][0], rec["normal_force_n"][0]
        after = xw - engine.section.weld_m
        wheel = WheelPassage(
            axle=1,
            speed_m_s=veh.speed_m_s,
            static_load_n=veh.static_wheel_load_n,
            x_from_weld_m=after,
            normal_force_n=force,
            creepage=rec["creepage"][0],
            contact_x_from_weld_m=rec["x_contact_m"][0] - engine.section.weld_m,
            loss_of_contact=np.zeros(after.size, bool),
        )
        forces = weld_forces(wheel)  # the definitions of diffwear passage
        p1, p2 = forces.p1_n, forces.p2_n
        print(
            f"{theory:16s} static deflection under 98.1 kN: {1e3 * w_mid:.3f} mm mid-span, {1e3 * w_above:.3f} mm "
            f"above a sleeper; pinned-pinned: span closed form {pp:.0f} Hz, track peak {peak:.0f} Hz; dipped weld "
            f"10 mrad at 120 km/h: P1 {p1 / 1e3:.1f} kN, P2 {p2 / 1e3:.1f} kN"
        )
        label = theory.replace("_", "-")
        ax_r.loglog(freq, r_mid, style, color="k", lw=1, label=f"{label}, mid-span")
        ax_r.loglog(freq, r_above, style, color="tab:blue", lw=1, label=f"{label}, above a sleeper")
        ax_f.plot(1e3 * after, force / 1e3, style, color="k", lw=1, label=label)
    ax_r.set_xlabel("frequency (Hz)")
    ax_r.set_ylabel("point receptance (m/N)")
    ax_r.legend(fontsize=7)
    ax_r.grid(alpha=0.3, which="both")
    ax_f.set_xlim(-100, 400)
    ax_f.set_xlabel("wheel position after the weld (mm)")
    ax_f.set_ylabel("contact force (kN)")
    ax_f.set_title("dipped weld 10 mrad, 120 km/h, passenger loco", fontsize=9)
    ax_f.legend(fontsize=7)
    ax_f.grid(alpha=0.3)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    print("wrote", ", ".join(str(p) for p in save_figure(fig, args.out, "rail_beam")))


if __name__ == "__main__":
    main()
