"""The output folder of a run: refused before anything is written when it holds another run, every file
written atomically (a partial file, then a rename), stale files removed on overwrite."""

import os
import shutil
from pathlib import Path

from ..core.errors import ParameterError

RUN_FILES = ("result.npz", "metrics.csv", "exceedance.csv", "monte_carlo.csv", "config.toml", "assessment.csv",
             "envelope.csv", "scan_result.npz")
RUN_FIGURES = ("profiles", "metrics", "contours", "life", "envelope", "weld")
RUN_FOLDERS = ("checkpoint",)


def run_outputs(out: Path):
    """The files and folders of a run found in ``out`` (sorted)."""
    if not out.is_dir():
        return []
    found = []
    for entry in out.iterdir():
        name = entry.name
        if entry.is_dir() and name in RUN_FOLDERS:
            found.append(entry)
        elif name in RUN_FILES or (entry.suffix in (".png", ".pdf") and name.split(".")[0].split("_p")[0].split(
                "__")[0] in RUN_FIGURES):
            found.append(entry)
    return sorted(found)


def check_out_folder(out, resume=False, overwrite=False):
    """Refuse, before anything runs, an output folder that cannot be written or that holds another run's
    outputs (unless resuming it or overwriting it). Creates nothing."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError("--out", "is a file, not a folder", str(out))
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ParameterError("--out", f"lies under {probe}, which is a file", str(out))
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ParameterError("--out", f"{probe} is not writable", str(out))
    found = run_outputs(out)
    if found and not (resume or overwrite):
        names = ", ".join(p.name for p in found[:6]) + (" ..." if len(found) > 6 else "")
        raise ParameterError("--out", f"holds another run's outputs ({names}): give --resume to continue it or "
                             f"--overwrite to replace it, or choose another folder", str(out))


def clear_run_outputs(out):
    """Remove a previous run's outputs (on --overwrite), so no stale figure or table survives."""
    for entry in run_outputs(Path(out)):
        if entry.is_dir():
            shutil.rmtree(entry)
        else:
            entry.unlink()


