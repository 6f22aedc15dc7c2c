"""How a wave on the rail wears, by each pressure model against the elastic half-space: the quasi-static wear
transfer (diffwear_ti/contact/wear_transfer_reference.py says how it is made and what each column is).

The passenger loco's wheel at its static load, 16 points over one wavelength of a 1 um cosine rail, the slip zone
of the driven locos' d0 / a = 0.18 of the patch. Prints, per wavelength and model, the wear's part in phase with the
rail (a crest wearing more: the wave decays) and in quadrature, over the mean wear and per um:

    python studies/wear_transfer.py [--waves-mm 2 3 5 10 15 20 30 40] [--positions 16]

About a minute per wavelength on one core. The table in docs/model.md section 3b came from the defaults.
"""

import argparse
import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--waves-mm", type=float, nargs="+", default=[2, 3, 5, 10, 15, 20, 30, 40])
    parser.add_argument("--amplitude-um", type=float, default=1.0)
    parser.add_argument("--positions", type=int, default=16)
    args = parser.parse_args()

    from diffwear_ti import preset
    from diffwear_ti.contact import wear_transfer_reference as reference

    config = preset()
    vehicle = config.vehicle("passenger_loco")
    constants, creepage = reference.driven_setup(config, vehicle)
    print(
        f"{vehicle.name}, {vehicle.static_wheel_load_n / 1e3:.1f} kN, {args.amplitude_um:g} um waves, d0/a = "
        f"{reference.SLIP_FRACTION} on the flat rail; wear in phase with the rail / in quadrature, over its mean, "
        "per um"
    )
    print(f"{'wave':>7} " + " ".join(f"{m:>24}" for m in reference.MODELS))
    for wave_mm in args.waves_mm:
        row = reference.wear_transfer(
            config, vehicle, 1e-3 * wave_mm, 1e-6 * args.amplitude_um, args.positions, constants, creepage
        )
        cells = " ".join(f"{row[m][0]:+12.4f} / {row[m][1]:+8.4f}" for m in reference.MODELS)
        print(f"{wave_mm:4.3g} mm {cells}", flush=True)


if __name__ == "__main__":
    main()
