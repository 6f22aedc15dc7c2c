"""The paper's Figure 11: the effect of the modelling features on a 200 mm / 0.1 mm cosine irregularity
(homogeneous R260, mixed traffic, 50 MGT): (a) all features, driven wheels at constant torque;
(b) constant creepage; (c) no geometric shift; (d) wear at the contact point only.

    python studies/fig11_features.py [--mgt 50] [--out DIR]

Prints, per case, what the profile did: the crest's height and position, the wear before and after
the crest, and the max vertical deviation; with --out, saves each case's result (.npz).
"""

import argparse
import dataclasses
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def cases(config):
    from diffwear_ti import passage as ps

    wear = config.wear
    constant_creepage = tuple(
        dataclasses.replace(v, traction_mode="constant_creepage", creepage=ps.steady_creepage(config, v))
        for v in config.vehicles)
    return {
        "a_all_features": config,
        "b_constant_creepage": config.replace(vehicles=constant_creepage),
        "c_no_shift": config.replace(wear=dataclasses.replace(wear, geometric_shift=False)),
        "d_contact_point": config.replace(wear=dataclasses.replace(wear, placement="contact_point")),
    }


def describe(result):
    x = result.x_m
    z0, z = result.initial_profile_m[0], result.profiles_m[-1, 0]
    w = z0 - z
    crest0, crest = x[np.argmax(z0)], x[np.argmax(z - w.mean())]
    before = (x > crest0 - 0.1) & (x < crest0)
    after = (x > crest0) & (x < crest0 + 0.1)
    return dict(crest_shift_mm=1e3 * (crest - crest0), crest_height_mm=1e3 * (np.max(z) - np.median(z)),
                wear_before_crest_um=1e6 * w[before].mean(), wear_after_crest_um=1e6 * w[after].mean(),
                mean_wear_um=1e6 * w.mean(), max_deviation_mm=result.metrics["vertical_deviation_mm"][-1, 0],
                max_gradient_mrad=result.metrics["max_gradient_mrad"][-1, 0],
                roughness_um=1e6 * np.std(np.diff(z, 2)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mgt", type=float, default=50.0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    from diffwear_ti import Study, Variant, preset
    from diffwear_ti.backend import init_taichi
    from diffwear_ti.study import run_study

    init_taichi("cpu")
    base = preset().replace(
        variants=(Variant(name="cosine_200mm_0.1mm", geometry_model="cosine", irregularity_length_m=0.2,
                          irregularity_height_m=1e-4),),
        study=Study(total_mgt=args.mgt))
    for name, config in cases(base).items():
        result = run_study(config)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            result.save(args.out / f"fig11_{name}.npz")
        d = describe(result)
        print(name, " ".join(f"{k}={v:.4g}" for k, v in d.items()))


if __name__ == "__main__":
    main()
