"""Benchmark of the figures and tables: the time ``plot_all`` takes on the default study (``diffwear run`` with no
config: one variant, 50 MGT), and the time of each figure and table function.

    python studies/bench_figures.py [RESULT.npz] [--repeat 3]
    python studies/bench_figures.py --run [--figure-workers 0 1 2] [--repeat 5]

Without RESULT.npz it runs the default study once (on the CPU, 2 threads; a few seconds) and draws its result.
Prints the import of matplotlib on its own (paid once per process), then the first ``plot_all`` (what a
``diffwear run`` pays after the import), then per function the best of ``--repeat`` calls, each into a fresh
folder, in wall and CPU seconds (on a shared machine the CPU time is the steadier). The last line reads
``plot_all_s=<x> plot_all_cpu_s=<y> import_s=<z>``.

With ``--run`` it times the whole ``diffwear run`` of the default study instead, as a user starts it (a new
process, into a fresh folder), once per ``--figure-workers`` value in turn, ``--repeat`` rounds (the values
alternate, so a machine's drift falls on each alike). Per value it prints the median wall time, the median study
time (the run's own, its result's ``timings['wall_s']``), their ratio, and what the run spends after its study
(wall less study: the start, Taichi's import and the figures). The last line per value reads ``figure_workers=<n>
run_s=<x> study_s=<y> ratio=<x/y>``.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def default_result():
    from diffwear_ti.commands.configs import default_study_data
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.runs.runner import run_configs

    init_taichi("cpu", threads=2)
    return run_configs(default_study_data(), source="built-in default study")


def timed(fn, *args):
    """(wall, CPU) seconds of one call: on a shared machine the CPU time is the steadier of the two."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn(*args)
    return time.perf_counter() - wall, time.process_time() - cpu


def run_once(figure_workers, out):
    """(wall s, study s) of one ``diffwear run`` of the default study into ``out``, in a new process."""
    shutil.rmtree(out, ignore_errors=True)
    command = [
        sys.executable,
        "-m",
        "diffwear_ti.cli",
        "run",
        "--out",
        str(out),
        "--figure-workers",
        str(figure_workers),
    ]
    wall = time.perf_counter()
    subprocess.run(command, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - wall
    from diffwear_ti.results.result import StudyResult

    return wall, StudyResult.load(out / "result.npz").timings["wall_s"]


def bench_runs(worker_counts, repeat):
    work = Path(tempfile.mkdtemp(prefix="bench_run_"))
    times = {n: [] for n in worker_counts}
    for _ in range(repeat):
        for n in worker_counts:
            times[n].append(run_once(n, work / f"w{n}"))
    for n, runs in times.items():
        walls, studies = zip(*runs)
        wall, study = statistics.median(walls), statistics.median(studies)
        print(
            f"--figure-workers {n}: wall {', '.join(f'{w:.2f}' for w in walls)} s; study "
            f"{', '.join(f'{s:.1f}' for s in studies)} s; median after the study {wall - study:.2f} s"
        )
        print(f"figure_workers={n} run_s={wall:.2f} study_s={study:.2f} ratio={wall / study:.2f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", nargs="?", help="a saved result.npz (default: run the default study)")
    parser.add_argument("--repeat", type=int, default=None, help="rounds (default 3; with --run 5)")
    parser.add_argument("--run", action="store_true", help="time whole runs of 'diffwear run' instead")
    parser.add_argument(
        "--figure-workers",
        type=int,
        nargs="+",
        default=[0, 1, 2],
        help="with --run: the --figure-workers values to compare (default 0 1 2)",
    )
    args = parser.parse_args()
    if args.run:
        return bench_runs(args.figure_workers, args.repeat or 5)
    args.repeat = args.repeat or 3
    from diffwear_ti.report import figure_base, figures
    from diffwear_ti.results.result import StudyResult

    result = StudyResult.load(args.result) if args.result else default_result()
    print(f"variants={len(result.variant_names)} steps={result.mgt.size} x_points={result.x_m.size}")
    import_s, import_cpu_s = timed(figure_base.pyplot)
    work = Path(tempfile.mkdtemp(prefix="bench_figures_"))
    plot_all_s, plot_all_cpu_s = timed(figures.plot_all, result, work / "first")
    print(
        f"import matplotlib {import_s:.3f} s (CPU {import_cpu_s:.3f} s); first plot_all {plot_all_s:.3f} s "
        f"(CPU {plot_all_cpu_s:.3f} s), into {work / 'first'}"
    )
    steps = [
        ("metrics.csv", figures.write_metrics_csv, lambda d: d / "metrics.csv"),
        ("exceedance.csv", figures.write_exceedance_csv, lambda d: d / "exceedance.csv"),
        ("profiles", figures.plot_profiles, lambda d: d),
        ("metrics", figures.plot_metrics, lambda d: d),
        ("contours", figures.plot_contours, lambda d: d),
        ("life", figures.plot_life, lambda d: d),
        ("plot_all", figures.plot_all, lambda d: d),
    ]
    for label, fn, where in steps:
        times = []
        for k in range(args.repeat):
            folder = work / f"{label}_{k}"
            folder.mkdir()
            times.append(timed(fn, result, where(folder)))
        wall, cpu = (min(t) for t in zip(*times))
        print(f"  {label:15s} {wall:.3f} s, CPU {cpu:.3f} s (best of {args.repeat})")
    print(f"plot_all_s={plot_all_s:.3f} plot_all_cpu_s={plot_all_cpu_s:.3f} import_s={import_s:.3f}")


if __name__ == "__main__":
    main()
