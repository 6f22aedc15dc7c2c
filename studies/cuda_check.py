"""The CUDA checks in one run, for a machine with an NVIDIA GPU: the CUDA-against-CPU test, then the weld-study
and Monte Carlo benchmarks on CUDA and, as the baseline, on the same machine's CPU.

    python studies/cuda_check.py [--timeout-s 240] [--seeds 2 16]

Prints the card (``nvidia-smi``) and the CPU, each command's last lines and its wall time; a command that
runs past ``--timeout-s`` is stopped and reported, and the next one runs. The Monte Carlo benchmark runs
once per ``--seeds`` value on CUDA (more seeds, more passages per launch: a GPU needs thousands to be busy)
and with the first value on the CPU. Exits 1 when the CUDA test fails or a command fails, 2 when no CUDA
device is present (nothing is run then).
"""

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def card_name():
    """The GPU's name and memory from nvidia-smi, or None where there is none."""
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name,memory.total,driver_version", "--format=csv,noheader"],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0 or not out.stdout.strip():
        return None
    return out.stdout.strip()


def cuda_present():
    probe = "import taichi as ti; ti.init(arch=ti.cuda, enable_fallback=False, log_level=ti.ERROR)"
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON")
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, env=env).returncode == 0


def run(label, args, timeout_s, tail_lines=3, expect=None):
    """Runs one command from the project root; prints its last lines; returns True when it exited 0 (and,
    with ``expect``, printed that text: a skipped test exits 0 too)."""
    start = time.perf_counter()
    try:
        out = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout_s,
                             env=dict(os.environ, TI_SKIP_VERSION_CHECK="ON"))
        text, ok, status = out.stdout + out.stderr, out.returncode == 0, f"exit {out.returncode}"
    except subprocess.TimeoutExpired as stopped:
        partial = stopped.stdout or ""  # bytes on some Pythons even with text=True
        text = partial.decode(errors="replace") if isinstance(partial, bytes) else partial
        ok, status = False, f"stopped after {timeout_s} s"
    if ok and expect is not None and expect not in text:
        ok, status = False, f"exit 0 but without {expect!r}"
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("[Taichi]")]
    print(f"== {label}: {status}, {time.perf_counter() - start:.1f} s")
    for line in lines[-tail_lines:]:
        print(f"   {line}")
    sys.stdout.flush()
    return ok


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout-s", type=float, default=240.0, help="the most one command may run, s")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2, 16],
                        help="Monte Carlo realisations per CUDA run (the CPU baseline runs the first)")
    args = parser.parse_args()
    card = card_name()
    if card is None or not cuda_present():
        print("no CUDA device here (nvidia-smi or Taichi's CUDA backend not found): nothing run")
        return 2
    print(f"card: {card}")
    print(f"cpu: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    results = [
        run("CUDA against the CPU (tests/test_cuda.py)", ["-m", "pytest", "-q", "tests/test_cuda.py"],
            args.timeout_s, tail_lines=5, expect="1 passed"),
        run("weld study, cuda", ["studies/bench_weld_study.py", "--arch", "cuda", "--no-contact-models"],
            args.timeout_s),
        run("weld study, cpu", ["studies/bench_weld_study.py", "--arch", "cpu", "--no-contact-models"],
            args.timeout_s),
    ]
    for seeds in args.seeds:
        results.append(run(f"Monte Carlo, {seeds} seeds, cuda",
                           ["studies/bench_monte_carlo.py", "--arch", "cuda", "--seeds", str(seeds)], args.timeout_s))
    results.append(run(f"Monte Carlo, {args.seeds[0]} seeds, cpu",
                       ["studies/bench_monte_carlo.py", "--arch", "cpu", "--seeds", str(args.seeds[0])],
                       args.timeout_s))
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
