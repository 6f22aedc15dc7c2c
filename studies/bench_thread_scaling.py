"""Benchmark of the engine's thread scaling: one wear step of the paper's 20-case weld study (40 members:
20 variants x 2 locos, wear on, shared run-in), its kernel part (the contact rows, the dynamics and wear, the
wear sums) timed launch by launch, on 1 and on N threads, on the rail after 25 MGT of the study's traffic.

    python studies/bench_thread_scaling.py [--threads N] [--launches K] [--rounds R] [--worn-mgt 25]

Each thread count runs in its own process (Taichi's thread count is fixed at start-up), the two
alternating for R rounds; a round runs the same step K times and keeps the best of each figure (this
machine's other tenants slow single launches by tens of per cent). Prints the scaling of each kernel;
the last line reads ``threads=<N> one_thread_s=<x> n_threads_s=<y> scaling=<x/y>``, the step's whole
kernel part with the best times over all rounds.
"""

import argparse
import os
import subprocess
import sys
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


KINDS = ("rows", "dynamics", "sum_wear")


def best_step_kernels_s(threads, launches, worn_mgt):
    """Best seconds of one step's kernel part and of each of its kernels (backend.LaunchClock kinds), on the
    profiles after ``worn_mgt`` MGT."""
    from bench_weld_study import weld_variants

    from diffwear_ti import Study, preset
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.study.wear_study import WearStudy

    init_taichi("cpu", threads=threads)
    study = WearStudy(preset().replace(variants=weld_variants(), study=Study(total_mgt=worn_mgt + 1.0)))
    profile, mgt = study.initial_profile_m, 0.0
    while mgt < worn_mgt - 1e-9:  # wear the rail first: the envelope search widens as the welds wear
        per_mgt = study.wear_per_mgt(profile)[0]
        step_mgt = study.next_step_mgt(per_mgt, mgt)
        profile, mgt = profile - per_mgt * step_mgt, mgt + step_mgt
    study.wear_per_mgt(profile)  # compiled and the shared run-in done, when worn_mgt is 0
    clocks = (study.rows.clock, study.engine.clock)
    best = dict.fromkeys(("total",) + KINDS, float("inf"))
    for _ in range(launches):
        before = {k: sum(c.kernel_s.get(k, 0.0) for c in clocks) for k in KINDS}
        study.wear_per_mgt(profile)
        spent = {k: sum(c.kernel_s.get(k, 0.0) for c in clocks) - before[k] for k in KINDS}
        spent["total"] = sum(spent.values())
        best = {k: min(best[k], spent[k]) for k in best}
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--launches", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--worn-mgt", type=float, default=25.0, help="the step runs on the rail worn this far")
    parser.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        print(" ".join(f"{v:.6f}" for v in best_step_kernels_s(args.worker, args.launches, args.worn_mgt).values()))
        return
    names = ("total",) + KINDS
    best = {threads: dict.fromkeys(names, float("inf")) for threads in (1, args.threads)}
    start = time.perf_counter()
    for r in range(args.rounds):
        for threads in best:
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--worker",
                    str(threads),
                    "--launches",
                    str(args.launches),
                    "--worn-mgt",
                    str(args.worn_mgt),
                ],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            seconds = dict(zip(names, map(float, out.strip().splitlines()[-1].split())))
            best[threads] = {k: min(best[threads][k], seconds[k]) for k in names}
            print(f"round {r + 1}: {threads} thread(s) " + " ".join(f"{k} {seconds[k]:.4f} s" for k in names))
    one, many = best[1], best[args.threads]
    print(
        f"backend=cpu members=40 worn_mgt={args.worn_mgt:g} launches={args.launches} rounds={args.rounds} "
        f"({time.perf_counter() - start:.0f} s)"
    )
    for k in KINDS:
        print(f"  {k:9s} 1 thread {one[k]:.4f} s, {args.threads} threads {many[k]:.4f} s: {one[k] / many[k]:.2f}x")
    print(
        f"threads={args.threads} one_thread_s={one['total']:.4f} n_threads_s={many['total']:.4f} "
        f"scaling={one['total'] / many['total']:.2f}"
    )


if __name__ == "__main__":
    main()
