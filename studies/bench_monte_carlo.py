"""Benchmark of the Monte Carlo path: the paper's traffic drawn per wear step as in studies/monte_carlo.toml
(3 passages per loco type and step; speed, axle load, torque and friction drawn) over the 20 weld-repair
variants of Figure 13, for several realisations (traffic seeds), each one launch per wear step.

    python studies/bench_monte_carlo.py [--arch cpu|cuda|auto] [--threads N] [--mgt 10] [--seeds 2]

The variants of one realisation draw the same passages (common random numbers), so each drawn passage's
run-in is integrated once and shared by the 20 variants. Prints the timings; the last line reads
``passages=<n> wall_s=<x> passages_per_s=<v>``.
"""

import argparse
import os
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def monte_carlo_data(mgt, seeds):
    """The benchmark's config: every (weld variant, traffic seed) one combination, all in one engine group."""
    from bench_weld_study import weld_variants

    from diffwear_ti import Study, Traffic, preset

    data = (
        preset()
        .replace(
            variants=weld_variants(),
            study=Study(total_mgt=mgt),
            traffic=Traffic(samples_per_vehicle=3, speed_cv=0.1, axle_load_cv=0.05, torque_cv=0.2, friction_cv=0.1),
        )
        .to_dict()
    )
    data["sweep"] = {"traffic.seed": list(range(1, seeds + 1))}
    # one config per (variant, seed): the sweep runs them together in one launch per wear step
    variants = data.pop("variant")
    data["case"] = [dict(name=v["name"], **{f"variant.{k}": x for k, x in v.items() if k != "name"}) for v in variants]
    data["variant"] = [{"name": "weld_repair"}]
    return data


def passages_of(result):
    return result.wear_m.shape[0] * len(result.variant_names) * 3 * len(result.config.traffic_vehicles)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--mgt", type=float, default=10.0)
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()
    start = time.perf_counter()
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.runs.runner import run_configs

    backend = init_taichi(args.arch, threads=args.threads)
    result = run_configs(monte_carlo_data(args.mgt, args.seeds), "Monte Carlo benchmark")
    wall = time.perf_counter() - start
    t = result.timings
    steps = result.wear_m.shape[0]
    passages = passages_of(result)
    print(
        f"backend={backend} threads={args.threads or os.cpu_count()} variants={len(result.variant_names)} "
        f"steps={steps} samples_per_vehicle=3"
    )
    print(
        f"compile {t['compile_s']:.2f} s, kernels {t['kernel_s']:.2f} s, contact rows and members "
        f"{t['rows_s']:.2f} s, run-ins {t.get('run_in_s', 0.0):.2f} s"
    )
    print(f"passages={passages} wall_s={wall:.2f} passages_per_s={passages / wall:.1f}")


if __name__ == "__main__":
    main()
