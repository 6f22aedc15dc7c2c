"""The paper's Figure 14: profile evolution behind a weld repair with Delta = 140 HV for lambda = 10 and
70 mm (mixed traffic, 50 MGT), and the 70 mm case run on to 150 MGT to see whether a periodic
pattern grows from the weld onward.

    python studies/fig14_weld.py [--mgt 50] [--long-mgt 150] [--out DIR]
"""

import argparse
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def pattern(result, step):
    """Max deviation, and the local extrema of the detrended profile beyond the repair's far HAZ."""
    x = result.x_m
    z = result.profiles_m[step, 0]
    z = z - np.polyval(np.polyfit(x, z, 1), x)
    weld = result.config.section.weld_position_m
    v = result.config.variants[0]
    beyond = x > weld + 0.5 * v.repair_length_m + v.variation_length_m
    zb = z[beyond]
    peaks = [i for i in range(1, zb.size - 1) if zb[i] > zb[i - 1] and zb[i] >= zb[i + 1]]
    return dict(mgt=result.mgt[step], max_deviation_mm=result.metrics["vertical_deviation_mm"][step, 0],
                max_gradient_mrad=result.metrics["max_gradient_mrad"][step, 0],
                beyond_haz_ptp_um=1e6 * np.ptp(zb), beyond_haz_peaks=len(peaks),
                two_point=bool(result.diagnostics["two_point_contact"][:step, 0].max()) if step else False,
                loss_of_contact=bool(result.diagnostics["loss_of_contact"][:step, 0].max()) if step else False,
                plastic_onset=bool(result.diagnostics["plastic_onset"][:step, 0].max()) if step else False)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mgt", type=float, default=50.0)
    parser.add_argument("--long-mgt", type=float, default=150.0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    from diffwear_ti import Study, Variant, preset
    from diffwear_ti.backend import init_taichi
    from diffwear_ti.study import run_study

    init_taichi("cpu")
    for lam, total in ((0.010, args.mgt), (0.070, args.long_mgt)):
        config = preset().replace(
            variants=(Variant(name=f"lambda{lam * 1e3:.0f}_delta140", hardness_model="weld_repair",
                              variation_length_m=lam, magnitude_hv=140.0),),
            study=Study(total_mgt=total))
        result = run_study(config)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            result.save(args.out / f"fig14_lambda{lam * 1e3:.0f}.npz")
        for mgt in sorted({min(args.mgt, total), total, 25.0, 100.0} & set(result.mgt.round(9))):
            step = int(np.argmin(np.abs(result.mgt - mgt)))
            p = pattern(result, step)
            print(f"lambda={lam * 1e3:.0f}mm " + " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                                        for k, v in p.items()))


if __name__ == "__main__":
    main()
