"""Where the weld study's wall time goes: the benchmark's study (studies/bench_weld_study.py, Hertz contact) with
every Taichi kernel's compile and launches timed apart, and the rest split by phase.

    python studies/profile_weld_study.py [--threads N] [--mgt 50] [--cprofile FILE]

Prints, in seconds: the imports (the package and Taichi), ``ti.init``, the engine's set-up (the track's modes,
the tables), per kernel its front end (Python AST to Taichi IR, at every process start: Taichi 1.7's offline
cache keys the IR, so only the LLVM back end is skipped when the cache holds the kernel), its first launch
(the cache's load, or the back end's compile, and one run) and its later launches; then the host's Python per
wear step (members and rows, the wear sums, the filter, metrics, bookkeeping). The last line reads
``wall_s=<x> frontend_s=<y> kernel_s=<z> python_s=<w> frontend_cpu_s=<c> cpu_s=<t>`` (CPU
seconds of this process: on a busy machine they vary less than the wall's). ``--cprofile FILE`` also writes a
cProfile of the run (read it with ``python -m pstats FILE``).
"""

import argparse
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
sys.path.insert(0, str(Path(__file__).resolve().parent))


class KernelTimes:
    """Seconds in each kernel's front end (materialize) and launches (launch_kernel), by the kernel's name."""

    def __init__(self):
        self.frontend_s = defaultdict(float)
        self.frontend_cpu_s = defaultdict(float)
        self.first_launch_s = {}
        self.launch_s = defaultdict(float)
        self.launches = defaultdict(int)

    def install(self):
        from taichi.lang import kernel_impl

        times = self
        materialize, launch = kernel_impl.Kernel.materialize, kernel_impl.Kernel.launch_kernel

        def timed_materialize(kernel, *args, **kwargs):
            start, cpu = time.perf_counter(), time.process_time()
            try:
                return materialize(kernel, *args, **kwargs)
            finally:
                times.frontend_s[kernel.func.__name__] += time.perf_counter() - start
                times.frontend_cpu_s[kernel.func.__name__] += time.process_time() - cpu

        def timed_launch(kernel, *args, **kwargs):
            start = time.perf_counter()
            try:
                return launch(kernel, *args, **kwargs)
            finally:
                name, elapsed = kernel.func.__name__, time.perf_counter() - start
                if name not in times.first_launch_s:
                    times.first_launch_s[name] = elapsed
                else:
                    times.launch_s[name] += elapsed
                    times.launches[name] += 1

        kernel_impl.Kernel.materialize, kernel_impl.Kernel.launch_kernel = timed_materialize, timed_launch

    def total(self, table):
        return sum(table.values())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--mgt", type=float, default=50.0)
    parser.add_argument("--cprofile", default=None, help="also write a cProfile of the run to this file")
    args = parser.parse_args()
    profile = None
    if args.cprofile:
        import cProfile

        profile = cProfile.Profile()
        profile.enable()
    start = time.perf_counter()
    import taichi  # noqa: F401  # its import time is what is measured here
    from bench_weld_study import weld_variants

    from diffwear_ti import Study, preset
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.study.history import History
    from diffwear_ti.study.run import finished, wear_step
    from diffwear_ti.study.wear_study import WearStudy

    imported, imported_cpu = time.perf_counter(), time.process_time()
    init_taichi("cpu", threads=args.threads)
    initialised = time.perf_counter()
    times = KernelTimes()
    times.install()
    config = preset().replace(variants=weld_variants(), study=Study(total_mgt=args.mgt))
    study = WearStudy(config)
    history = History.initial(study)
    built = time.perf_counter()
    step_wall = []
    while not finished(history, config, len(step_wall), None):
        begin = time.perf_counter()
        wear_step(study, history, None)
        step_wall.append(time.perf_counter() - begin)
    result = history.result(study, config)
    end = time.perf_counter()
    if profile is not None:
        profile.disable()
        profile.dump_stats(args.cprofile)
    frontend, first = times.total(times.frontend_s), times.total(times.first_launch_s)
    later = times.total(times.launch_s)
    steps_s = end - built
    print(f"steps={len(step_wall)} variants={len(config.variants)} members a step={2 * len(config.variants)}")
    print(
        f"imports {imported - start:.2f} (cpu {imported_cpu:.2f})  ti.init {initialised - imported:.2f}  "
        f"engine set-up (track modes, tables) {built - initialised:.2f}"
    )
    for name in sorted(times.frontend_s, key=times.frontend_s.get, reverse=True):
        print(
            f"  kernel {name:16s} front end {times.frontend_s[name]:.3f} (cpu {times.frontend_cpu_s[name]:.3f})"
            f"  first launch {times.first_launch_s[name]:.3f}"
            f"  {times.launches[name]} later launches {times.launch_s[name]:.3f}"
        )
    host = steps_s - frontend - first - later
    print(
        f"wear steps {steps_s:.2f}: kernels' front end {frontend:.2f}, first launches {first:.2f}, later launches "
        f"{later:.2f}, host Python {host:.2f} ({1e3 * host / len(step_wall):.1f} ms a step)"
    )
    wall = end - start
    python_s = wall - frontend - first - later
    print(
        f"wall_s={wall:.2f} frontend_s={frontend:.2f} kernel_s={first + later:.2f} python_s={python_s:.2f} "
        f"frontend_cpu_s={times.total(times.frontend_cpu_s):.2f} cpu_s={time.process_time():.2f} "
        f"(first variant's deviation {result.metrics['vertical_deviation_mm'][-1][0]:.6f} mm)"
    )


if __name__ == "__main__":
    main()
