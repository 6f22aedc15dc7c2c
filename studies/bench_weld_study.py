"""Benchmark of the wear engine: the paper's 20-case weld study (lambda 10-70 mm x Delta 60-140 HV,
mixed passenger and freight loco traffic, 50 MGT) at the default resolution.

    python studies/bench_weld_study.py [--arch cpu|cuda|auto] [--threads N] [--mgt 50] [--no-contact-models]

Prints the backend and thread count, the wall time split into compile (the first launch of each kernel),
kernels (dynamics and wear, contact rows) and the Python part (imports, track modes, members, filter,
metrics, bookkeeping), and passages per second; then the same study with ``contact.model =
"non_hertzian"`` and its cost relative to the paper's Hertz contact (kernels, and wall time less compile), and
with the pressure resolved on the profile too (``contact.pressure = "resolved"``) and its cost relative to the
non-Hertzian contact's.
The last line reads ``wall_s=<x> compile_s=<y> kernel_s=<z> python_s=<w> passages_per_s=<v>`` (Hertz).
"""

import argparse
import os
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

LAMBDAS_M = (0.010, 0.030, 0.050, 0.070)
DELTAS_HV = (60.0, 80.0, 100.0, 120.0, 140.0)


def weld_variants():
    from diffwear_ti import Variant

    return tuple(
        Variant(
            name=f"lambda{lam * 1e3:.0f}_delta{d:.0f}",
            hardness_model="weld_repair",
            variation_length_m=lam,
            magnitude_hv=d,
        )
        for lam in LAMBDAS_M
        for d in DELTAS_HV
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--mgt", type=float, default=50.0)
    parser.add_argument("--no-contact-models", action="store_true", help="skip the non-Hertzian run")
    args = parser.parse_args()
    start = time.perf_counter()
    from diffwear_ti import Study, preset
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.study.run import run_study

    backend = init_taichi(args.arch, threads=args.threads)
    config = preset().replace(variants=weld_variants(), study=Study(total_mgt=args.mgt))
    result = run_study(config)
    wall = time.perf_counter() - start
    t = result.timings
    passages = result.wear_m.shape[0] * len(config.variants) * len(config.vehicles)
    python_s = wall - t["compile_s"] - t["kernel_s"]
    dev = result.metrics["vertical_deviation_mm"][-1]
    grad = result.metrics["max_gradient_mrad"][-1]
    threads = args.threads or os.cpu_count()
    print(
        f"backend={backend} threads={threads} variants={len(config.variants)} steps={result.wear_m.shape[0]} "
        f"passages={passages}"
    )
    print(
        f"kernels {t['kernel_s']:.2f} s (of which contact rows {t.get('rows_kernel_s', 0.0):.2f} s, shared run-ins "
        f"{t.get('run_in_s', 0.0):.2f} s); members and rows outside the kernels "
        f"{t['rows_s'] - t.get('rows_kernel_s', 0.0):.2f} s of the Python part's {python_s:.2f} s"
    )
    for name, d, g in zip(result.variant_names, dev, grad):
        print(f"  {name:22s} max vertical deviation {d:.4f} mm  max gradient {g:.3f} mrad")
    if not args.no_contact_models:
        import dataclasses

        base = (t, wall - t["compile_s"], "Hertz")
        for label, pressure in (("non_hertzian", "ellipse"), ("non_hertzian resolved", "resolved")):
            begin = time.perf_counter()
            contact = dataclasses.replace(config.contact, model="non_hertzian", pressure=pressure)
            other = run_study(config.replace(contact=contact))
            other_wall = time.perf_counter() - begin - other.timings["compile_s"]
            o = other.timings
            print(
                f"{label}: kernel_s={o['kernel_s']:.2f} wall_s={other_wall:.2f} (less its compile "
                f"{o['compile_s']:.2f} s): {o['kernel_s'] / base[0]['kernel_s']:.2f} x the {base[2]} kernels, "
                f"{other_wall / base[1]:.2f} x its wall time"
            )
            base = (o, other_wall, label)
    print(
        f"wall_s={wall:.2f} compile_s={t['compile_s']:.2f} kernel_s={t['kernel_s']:.2f} "
        f"python_s={python_s:.2f} passages_per_s={passages / wall:.1f}"
    )


if __name__ == "__main__":
    main()
