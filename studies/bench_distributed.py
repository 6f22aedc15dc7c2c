"""Scaling of a Monte Carlo study over Dask workers: the Monte Carlo of studies/bench_monte_carlo.py (the 20
weld-repair variants of Figure 13, traffic drawn per wear step, several traffic seeds) on a local cluster
of 1 and then 2 worker processes, each pinned to one thread, the same work units in both.

    python studies/bench_distributed.py [--mgt 5] [--seeds 2] [--workers 2] [--unit-variants K]

Checks that both runs give the same result, bit for bit, and prints the wall time of each (from the
submission of the units to the merged result; each cluster is started, and its workers have started
Taichi and compiled the kernels on a warm-up unit, before the clock starts). The last line reads
``workers=<n> speedup=<t1 / tn>``.
"""

import argparse
import os
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def timed_run(data, workers, unit_variants, mgt):
    import copy

    from diffwear_ti.runs.distributed import close, local_cluster
    from diffwear_ti.runs.runner import run_configs

    client = local_cluster(workers, threads_per_worker=1)
    try:
        warm = copy.deepcopy(data)
        warm["study"]["total_mgt"] = min(1.0, mgt)
        run_configs(warm, client=client, unit_variants=unit_variants)  # every worker compiles the kernels
        start = time.perf_counter()
        result = run_configs(data, client=client, unit_variants=unit_variants)
        return result, time.perf_counter() - start
    finally:
        close(client)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mgt", type=float, default=5.0)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--unit-variants", type=int, default=None, help="default: each cluster's own split")
    args = parser.parse_args()
    import numpy as np
    from bench_monte_carlo import monte_carlo_data, passages_of

    data = monte_carlo_data(args.mgt, args.seeds)
    one, t_one = timed_run(data, 1, args.unit_variants, args.mgt)
    many, t_many = timed_run(data, args.workers, args.unit_variants, args.mgt)
    same = np.array_equal(one.profiles_m, many.profiles_m) and np.array_equal(one.wear_m, many.wear_m)
    passages = passages_of(one)
    print(f"cores={os.cpu_count()} variants={len(one.variant_names)} passages={passages} bit_identical={same}")
    print(
        f"workers=1 threads=1 units={int(one.timings['units'])} wall_s={t_one:.2f} "
        f"passages_per_s={passages / t_one:.1f}"
    )
    print(
        f"workers={args.workers} threads=1 units={int(many.timings['units'])} wall_s={t_many:.2f} "
        f"passages_per_s={passages / t_many:.1f}"
    )
    print(f"workers={args.workers} speedup={t_one / t_many:.2f}")
    if not same:
        raise SystemExit("the results differ between the two clusters")


if __name__ == "__main__":
    main()
