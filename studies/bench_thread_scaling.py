"""Benchmark of the engine's thread scaling: one wear step of the paper's 20-case weld study (40 members:
20 variants x 2 locos, wear on, shared run-in), its dynamics kernel timed alone, on 1 and on N threads.

    python studies/bench_thread_scaling.py [--threads N] [--launches K] [--rounds R]

Each thread count runs in its own process (Taichi's thread count is fixed at start-up), the two
alternating for R rounds; a round times K launches of the same step and keeps the best (this machine's
other tenants slow single launches by tens of per cent). The last line reads
``threads=<N> one_thread_s=<x> n_threads_s=<y> scaling=<x/y>`` with the best times over all rounds.
"""

import argparse
import os
import subprocess
import sys
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def best_step_kernel_s(threads, launches):
    from bench_weld_study import weld_variants
    from diffwear_ti import Study, preset
    from diffwear_ti.backend import init_taichi
    from diffwear_ti.study import WearStudy

    init_taichi("cpu", threads=threads)
    study = WearStudy(preset().replace(variants=weld_variants(), study=Study(total_mgt=1.0)))
    members, rows, _ = study.step_members(study.initial_profile_m)
    run = dict(record=False, hardness_hv=study.hardness_hv, wear_scale=study.wear_scale)
    study.engine.run(members, rows, **run)  # compile and the shared run-in
    best = float("inf")
    for _ in range(launches):
        best = min(best, study.engine.run(members, rows, **run).kernel_s)
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--launches", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        print(f"{best_step_kernel_s(args.worker, args.launches):.6f}")
        return
    best = {1: float("inf"), args.threads: float("inf")}
    start = time.perf_counter()
    for r in range(args.rounds):
        for threads in best:
            out = subprocess.run([sys.executable, __file__, "--worker", str(threads), "--launches",
                                  str(args.launches)], check=True, capture_output=True, text=True).stdout
            seconds = float(out.strip().splitlines()[-1])
            best[threads] = min(best[threads], seconds)
            print(f"round {r + 1}: {threads} thread(s) {seconds:.4f} s")
    print(f"backend=cpu members=40 launches={args.launches} rounds={args.rounds} "
          f"({time.perf_counter() - start:.0f} s)")
    print(f"threads={args.threads} one_thread_s={best[1]:.4f} n_threads_s={best[args.threads]:.4f} "
          f"scaling={best[1] / best[args.threads]:.2f}")


if __name__ == "__main__":
    main()
