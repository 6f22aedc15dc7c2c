"""The CUDA checks in one run, for a machine with an NVIDIA GPU: the CUDA-against-CPU test, then the weld-study
and Monte Carlo benchmarks on CUDA and, as the baseline, on the same machine's CPU.

    python studies/cuda_check.py [--timeout-s 200] [--budget-s 500] [--seeds 2 16]

Prints the card (``nvidia-smi``) and the CPU, each command's last lines and its wall time; a command that
runs past ``--timeout-s``, or past what is left of ``--budget-s`` for the whole run, is stopped and reported,
and the next one runs (one that would get under 10 s is not started). The Monte Carlo benchmark runs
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
        out = subprocess.run(
            ["nvidia-smi", "--query-gpu=name,memory.total,driver_version", "--format=csv,noheader"],
            capture_output=True,
            text=True,
            timeout=30,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0 or not out.stdout.strip():
        return None
    return out.stdout.strip()


def project_env():
    """This environment with the project root on the Python path: the checks run from a plain checkout too."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return dict(os.environ, PYTHONPATH=path, TI_SKIP_VERSION_CHECK="ON")


def cuda_usable_here():
    """Whether Taichi's CUDA backend starts here (engine.backend.cuda_usable), asked of the package of this
    checkout in a process of its own, as every check is run."""
    probe = "import sys; from diffwear_ti.engine.backend import cuda_usable; sys.exit(0 if cuda_usable() else 1)"
    try:
        return (
            subprocess.run(
                [sys.executable, "-c", probe],
                cwd=ROOT,
                capture_output=True,
                timeout=120,
                check=False,
                env=project_env(),
            ).returncode
            == 0
        )
    except subprocess.TimeoutExpired:
        return False


def as_text(output):
    """A subprocess's captured output as text (a stopped one's comes as bytes on some Pythons)."""
    if isinstance(output, bytes):
        return output.decode(errors="replace")
    return output or ""


def run(label, args, timeout_s, tail_lines=3, expect=None):
    """Runs one command from the project root; prints the last lines of its output (and of its errors, where it
    failed); returns True when it exited 0 (and, with ``expect``, printed that text: a skipped test exits 0)."""
    start = time.perf_counter()
    try:
        out = subprocess.run(
            [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout_s, env=project_env()
        )
        ok, status = out.returncode == 0, f"exit {out.returncode}"
    except subprocess.TimeoutExpired as stopped:
        out, ok, status = stopped, False, f"stopped after {timeout_s} s"
    text = as_text(out.stdout)
    if ok and expect is not None and expect not in text:
        ok, status = False, f"exit 0 but without {expect!r}"
    if not ok:
        text += as_text(out.stderr)
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("[Taichi]")]
    print(f"== {label}: {status}, {time.perf_counter() - start:.1f} s")
    for line in lines[-tail_lines:]:
        print(f"   {line}")
    sys.stdout.flush()
    return ok


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout-s", type=float, default=200.0, help="the most one command may run, s")
    parser.add_argument("--budget-s", type=float, default=500.0, help="the most all commands together may run, s")
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=[2, 16],
        help="Monte Carlo realisations per CUDA run (the CPU baseline runs the first)",
    )
    args = parser.parse_args()
    card = card_name()
    if card is None or not cuda_usable_here():
        print("no CUDA device here (nvidia-smi or Taichi's CUDA backend not found): nothing run")
        return 2
    print(f"card: {card}")
    print(f"cpu: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    deadline = time.perf_counter() + args.budget_s
    checks = [
        (
            "CUDA against the CPU (tests/test_cuda.py)",
            ["-m", "pytest", "-q", "tests/test_cuda.py"],
            {"tail_lines": 5, "expect": "1 passed"},
        )
    ]
    for arch in ("cuda", "cpu"):
        checks.append(
            (f"weld study, {arch}", ["studies/bench_weld_study.py", "--arch", arch, "--no-contact-models"], {})
        )
    for arch, seeds in [("cuda", n) for n in args.seeds] + [("cpu", args.seeds[0])]:
        checks.append(
            (
                f"Monte Carlo, {seeds} seeds, {arch}",
                ["studies/bench_monte_carlo.py", "--arch", arch, "--seeds", str(seeds)],
                {},
            )
        )
    passed = True
    for label, command, options in checks:
        left_s = deadline - time.perf_counter()
        if left_s < 10.0:
            print(f"== {label}: not run, the budget of {args.budget_s:g} s is spent")
            passed = False
            continue
        passed &= run(label, command, min(args.timeout_s, left_s), **options)
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
