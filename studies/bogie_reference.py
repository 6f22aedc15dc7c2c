"""Does the second wheel matter? Two wheels 2.5 m apart against one, by the float64 finite-element reference.

The passenger loco's 900 kg wheels at 120 km/h over a 1 um harmonic rail (the section's metre), independent
suspension: per wavelength and pad stiffness, the contact force's component at the rail's own wavelength (the
part that drives the wear of the wave), for each wheel of the pair against the single wheel, as the amplitude's
change and the phase's shift. A bogie frame on primary springs is run beside the independent wheels.

    python studies/bogie_reference.py [--spacing 2.5] [--run-in 2.0]

Takes about a minute (NumPy: every degree of freedom of a 40-bay track, Newmark).
"""

import argparse
import dataclasses

import numpy as np

from diffwear_ti import preset
from diffwear_ti.contact import bogie_reference as br
from diffwear_ti.contact.reference import run_reference_passage
from diffwear_ti.engine.bogie_vehicle import BogieFrame
from diffwear_ti.engine.layouts import MEMBER
from diffwear_ti.engine.member_rows import member_parameters
from diffwear_ti.engine.section_grid import SectionGeometry, contact_row
from diffwear_ti.engine.track import TrackModel

FRAME = BogieFrame(
    frame_mass_kg=2600.0, pitch_inertia_kg_m2=1400.0, primary_stiffness_n_m=1.2e6, primary_damping_n_s_m=1.0e4
)


def harmonic_component(x_m, force_n, wavelength_m, start_m, end_m):
    """The complex amplitude of the force at the wavelength over [start, end) cut to whole wavelengths."""
    periods = np.floor((end_m - start_m) / wavelength_m)
    inside = (x_m >= start_m) & (x_m < start_m + periods * wavelength_m)
    x, f = x_m[inside], force_n[inside]
    return 2.0 * np.mean((f - f.mean()) * np.exp(-2j * np.pi * x / wavelength_m))


def one_case(pad_stiffness_n_m, wavelength_m, spacing_m, run_in_m):
    config = preset("sichani_bezin_2019")
    config = dataclasses.replace(config, track=dataclasses.replace(config.track, pad_stiffness_n_m=pad_stiffness_n_m))
    vehicle = config.vehicle("passenger_loco")
    track = TrackModel(config.rail, config.track, config.numerics)
    section = SectionGeometry.from_config(config, track.length_m)
    x = section.section_x()
    profile = 1e-6 * np.cos(2.0 * np.pi * (x - section.start_m) / wavelength_m)
    row = contact_row(profile, config, vehicle, section)
    dt = config.numerics.time_step_s
    member = member_parameters(config, vehicle, section, dt, 0, run_in_m=run_in_m)
    args = (track, member, row, section.row_x0_m, section.grid_spacing_m, dt)
    single = run_reference_passage(*args)
    # the leading wheel over the section with the trailing one behind, and the trailing one over it with the
    # leading one ahead: the second run starts the pair one spacing further on
    ahead = member.copy()
    ahead[MEMBER.start_x_m] += spacing_m
    steps = int(member[MEMBER.n_steps])
    window = (section.start_m + 0.1, section.start_m + section.length_m)
    base = harmonic_component(single["x_contact_m"], single["normal_force_n"], wavelength_m, *window)
    out = {}
    for suspension, frame in (("independent", None), ("bogie", FRAME)):
        lead = br.run_reference_bogie(*args[:1], member, *args[2:], [0.0, spacing_m], frame, n_steps=steps)[0]
        trail = br.run_reference_bogie(*args[:1], ahead, *args[2:], [0.0, spacing_m], frame, n_steps=steps)[1]
        for wheel, rec in (("leading", lead), ("trailing", trail)):
            c = harmonic_component(rec["x_contact_m"], rec["normal_force_n"], wavelength_m, *window)
            out[suspension, wheel] = (abs(c) / abs(base) - 1.0, np.degrees(np.angle(c / base)))
    return abs(base), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacing", type=float, default=2.5, help="axle spacing, m")
    parser.add_argument("--run-in", type=float, default=2.0, help="run-in before the section, m")
    args = parser.parse_args()
    print(f"two wheels {args.spacing} m apart against one: the force at the rail's wavelength (1 um harmonic rail)")
    print(
        f"{'pads MN/m':>10} {'lambda mm':>10} {'single N':>9}  "
        + "  ".join(f"{s[:5]} {w:<8}" for s in ("independent", "bogie") for w in ("leading", "trailing"))
    )
    for pads in (195e6, 60e6):
        for wavelength in (0.03, 0.07):
            base, out = one_case(pads, wavelength, args.spacing, args.run_in)
            cells = "  ".join(
                f"{100 * out[key][0]:+5.1f}% {out[key][1]:+4.0f}°"
                for key in (
                    ("independent", "leading"),
                    ("independent", "trailing"),
                    ("bogie", "leading"),
                    ("bogie", "trailing"),
                )
            )
            print(f"{pads / 1e6:>10.0f} {1e3 * wavelength:>10.0f} {base:>9.1f}  {cells}")


if __name__ == "__main__":
    main()
