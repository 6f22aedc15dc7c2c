"""Same bits: a refactor must leave every study's result.npz (and its CSV tables) identical.

Every study config of this folder (``*.toml``) is run at a reduced size through the command line (2 MGT, the
first two values of each swept list, every ``[[case]]``, an ``[envelope]`` cut the way the studies' test cuts
it), and ``welds/traffic.toml`` through ``diffwear assess`` on the welds of ``welds/``. Run it once on the code
before the change and once after, then compare the two output folders:

    python studies/same_bits.py run OUT_DIR [--threads N] [--studies DIR]
    python studies/same_bits.py compare DIR_A DIR_B

``run`` writes each case to OUT_DIR/<name> (its reduced config to OUT_DIR/_inputs, its log to OUT_DIR/_logs),
prints per case its name, exit status and wall time, and exits 1 if any case failed. ``diffwear_ti`` is
imported as the environment gives it (set PYTHONPATH to measure another copy; the command runs in OUT_DIR, so
the current folder does not shadow it); the copy used is printed first. Keep ``--threads 1`` for results that
repeat bit for bit.

``compare`` checks every ``.npz`` (outside ``checkpoint`` folders) array by array: the same names, dtype,
shape and values (``meta_json`` as JSON, without its ``timings``), and every ``.csv`` as text; it prints one
line per file and exits 0 only when everything is the same on both sides.

The weld CSVs' absolute paths are part of the results (assessment.csv, the variant configs in meta_json):
give both runs the same ``--studies`` folder.
"""

import argparse
import copy
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import tomli_w

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

TOTAL_MGT = 2.0
SWEEP_VALUES = 2
TIMEOUT_S = 600
CLI = "import sys; from diffwear_ti.cli import main; sys.exit(main(sys.argv[1:]))"
WHICH = "import diffwear_ti; print(diffwear_ti.__file__)"


# --- run -------------------------------------------------------------------------------------------------------


def absolute_csv_paths(value, folder, key=""):
    """Every string under a key ending in ``_csv`` (also in lists, and dotted keys like "variant.hardness_csv")
    made absolute relative to ``folder``."""
    if isinstance(value, dict):
        return {k: absolute_csv_paths(v, folder, k) for k, v in value.items()}
    if isinstance(value, list):
        return [absolute_csv_paths(v, folder, key) for v in value]
    if key.endswith("_csv") and isinstance(value, str) and value and not Path(value).is_absolute():
        return str((folder / value).resolve())
    return value


def reduce_envelope(env):
    """The envelope as the studies' test runs it: its first two Delta, a 3-point scan, 2 MGT."""
    env = dict(env)
    env.update(
        magnitudes_hv=env["magnitudes_hv"][:2],
        scan_points=3,
        service_life_mgt=TOTAL_MGT,
        length_tolerance_m=0.4 * (env["max_variation_length_m"] - env["min_variation_length_m"]),
    )
    return env


def reduced(path):
    """A study config at reduced size, its CSV paths absolute."""
    data = copy.deepcopy(tomllib.loads(path.read_text()))
    data.setdefault("study", {})["total_mgt"] = TOTAL_MGT
    if "sweep" in data:
        data["sweep"] = {k: v[:SWEEP_VALUES] if isinstance(v, list) else v for k, v in data["sweep"].items()}
    if "envelope" in data:
        data["envelope"] = reduce_envelope(data["envelope"])
    return absolute_csv_paths(data, path.resolve().parent)


def cases(studies):
    """(name, command, config, extra arguments) of every case: each ``*.toml`` of the folder, then the welds."""
    found = []
    for path in sorted(studies.glob("*.toml")):
        command = "envelope" if "envelope" in tomllib.loads(path.read_text()) else "run"
        found.append((path.stem, command, path, []))
    welds = studies / "welds"
    if (welds / "traffic.toml").is_file():
        found.append(("welds", "assess", welds / "traffic.toml", [str(welds.resolve())]))
    return found


def which_package(cwd):
    """The diffwear_ti file a subprocess in ``cwd`` imports."""
    done = subprocess.run([sys.executable, "-c", WHICH], cwd=cwd, capture_output=True, text=True, timeout=120)
    return done.stdout.strip() or done.stderr.strip().splitlines()[-1]


def run_case(name, command, config, extra, out_dir, threads):
    """One case through the command line in a subprocess; (exit status or "timeout", wall s, stderr)."""
    inputs, logs, out = out_dir / "_inputs", out_dir / "_logs", out_dir / name
    inputs.mkdir(parents=True, exist_ok=True)
    logs.mkdir(parents=True, exist_ok=True)
    small = inputs / f"{name}.toml"
    small.write_text(tomli_w.dumps(reduced(config)))
    args = [sys.executable, "-c", CLI, command, str(small), *extra, "--out", str(out), "--threads", str(threads)]
    if out.exists():
        args.append("--overwrite")
    start = time.perf_counter()
    try:
        done = subprocess.run(args, cwd=out_dir, capture_output=True, text=True, timeout=TIMEOUT_S)
        status, stdout, stderr = done.returncode, done.stdout, done.stderr
    except subprocess.TimeoutExpired as err:
        status, stdout, stderr = "timeout", as_text(err.stdout), as_text(err.stderr)
    wall = time.perf_counter() - start
    (logs / f"{name}.log").write_text(" ".join(args) + "\n\n" + stdout + stderr)
    return status, wall, stderr


def as_text(output):
    return output.decode(errors="replace") if isinstance(output, bytes) else (output or "")


def cmd_run(args):
    out_dir = Path(args.out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    studies = Path(args.studies).resolve()
    env_python = os.environ.get("PYTHONPATH", "")
    print(
        f"studies {studies}; diffwear_ti from {which_package(out_dir)} (PYTHONPATH={env_python!r}); "
        f"{args.threads} thread(s)"
    )
    failed, start = [], time.perf_counter()
    for name, command, config, extra in cases(studies):
        status, wall, stderr = run_case(name, command, config, extra, out_dir, args.threads)
        print(f"{name:<18} {command:<9} exit {status!s:<8} {wall:7.1f} s", flush=True)
        if status != 0:
            failed.append((name, stderr))
    print(f"total {time.perf_counter() - start:.1f} s")
    for name, stderr in failed:
        tail = "\n    ".join(stderr.strip().splitlines()[-15:])
        print(f"FAILED {name}:\n    {tail}")
    return 1 if failed else 0


# --- compare ---------------------------------------------------------------------------------------------------


def result_files(folder):
    """The .npz and .csv files under ``folder`` (relative paths), none under a ``checkpoint`` folder."""
    found = set()
    for path in folder.rglob("*"):
        rel = path.relative_to(folder)
        if path.is_file() and path.suffix in (".npz", ".csv") and "checkpoint" not in rel.parts[:-1]:
            found.add(rel)
    return found


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k != "timings"}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def json_differences(a, b, where="meta_json"):
    """Where two parsed JSON values differ (NaN equal to NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        keys = sorted(set(a) | set(b))
        return [
            d
            for k in keys
            for d in (
                json_differences(a[k], b[k], f"{where}.{k}") if k in a and k in b else [f"{where}.{k} only on one side"]
            )
        ]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in json_differences(x, y, f"{where}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if type(a) is type(b) and a == b else [f"{where}: {a!r} vs {b!r}"]


def array_difference(name, a, b):
    """How two arrays differ (None when they hold the same bits)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return f"{name}: {a.dtype}{list(a.shape)} vs {b.dtype}{list(b.shape)}"
    numeric = a.dtype.kind in "biufc"
    if not np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"):
        if not numeric:
            return f"{name}: values differ"
        with np.errstate(invalid="ignore", over="ignore"):
            gap = np.abs(a.astype(np.complex128 if a.dtype.kind == "c" else np.float64) - b)
        return f"{name}: max abs difference {np.nanmax(gap) if np.any(~np.isnan(gap)) else float('nan'):.3g}"
    if a.tobytes() != b.tobytes():
        return f"{name}: equal values, other bits (signed zeros or NaN payloads)"
    return None


def npz_differences(path_a, path_b):
    with np.load(path_a, allow_pickle=False) as za, np.load(path_b, allow_pickle=False) as zb:
        names_a, names_b = set(za.files), set(zb.files)
        found = [f"array {n} only in A" for n in sorted(names_a - names_b)]
        found += [f"array {n} only in B" for n in sorted(names_b - names_a)]
        for name in sorted(names_a & names_b):
            a, b = za[name], zb[name]
            if name == "meta_json":
                found += json_differences(without_timings(json.loads(str(a))), without_timings(json.loads(str(b))))
            else:
                found.append(array_difference(name, a, b))
    return [d for d in found if d]


def csv_differences(path_a, path_b):
    lines_a, lines_b = path_a.read_text().splitlines(True), path_b.read_text().splitlines(True)
    for i, (x, y) in enumerate(zip(lines_a, lines_b)):
        if x != y:
            return [f"line {i + 1} differs"]
    return [f"{len(lines_a)} vs {len(lines_b)} lines"] if len(lines_a) != len(lines_b) else []


def file_differences(path_a, path_b):
    try:
        return npz_differences(path_a, path_b) if path_a.suffix == ".npz" else csv_differences(path_a, path_b)
    except Exception as err:  # noqa: BLE001  # an unreadable file is a difference, reported, not a crash
        return [f"could not be read: {type(err).__name__}: {err}"]


def cmd_compare(args):
    dir_a, dir_b = Path(args.dir_a), Path(args.dir_b)
    for folder in (dir_a, dir_b):
        if not folder.is_dir():
            print(f"{folder}: no such folder")
            return 1
    files_a, files_b = result_files(dir_a), result_files(dir_b)
    same = differ = 0
    for rel in sorted(files_a | files_b):
        if rel not in files_b or rel not in files_a:
            print(f"{rel}: only in {dir_a if rel in files_a else dir_b}")
            differ += 1
            continue
        found = file_differences(dir_a / rel, dir_b / rel)
        print(f"{rel}: " + ("same" if not found else "; ".join(found[:8]) + (" ..." if len(found) > 8 else "")))
        same, differ = (same + 1, differ) if not found else (same, differ + 1)
    print(f"{same} files same, {differ} differ")
    return 0 if differ == 0 and same > 0 else 1


def main(argv=None):
    top = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="every study at reduced size into OUT_DIR/<name>")
    run.add_argument("out_dir")
    run.add_argument("--threads", type=int, default=1)
    run.add_argument(
        "--studies",
        default=str(Path(__file__).resolve().parent),
        help="the folder of study configs (default: this script's folder)",
    )
    compare = sub.add_parser("compare", help="the results of two runs, file by file")
    compare.add_argument("dir_a")
    compare.add_argument("dir_b")
    args = top.parse_args(argv)
    return cmd_run(args) if args.command == "run" else cmd_compare(args)


if __name__ == "__main__":
    sys.exit(main())
