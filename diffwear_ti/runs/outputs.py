"""The output folder of a command: refused before anything is written when it holds another run (or files the
command would replace) or an input the command would replace; every file written atomically (a partial file, then
a rename); on --overwrite the names the earlier commands recorded as written there are removed, and nothing else.

Two files in the folder say what wrote it: ``written_by.txt`` names the command (a resume by another command is
refused), ``written_files.txt`` lists, one a line, the name of every file and folder the commands wrote there (each
recorded before it is written). An input of the command is never removed or replaced."""

import os
import shutil
import stat
import tempfile
from pathlib import Path

from ..core.atomic import atomic_write_text
from ..core.errors import ParameterError
from ..core.files import os_reason

COMMAND_RECORD = "written_by.txt"
"""The file that names the command that wrote a folder (run, assess, envelope, plot, calibrate)."""
MANIFEST = "written_files.txt"
"""The file that lists the names the commands wrote in the folder: what --overwrite removes."""
TABLES = ("metrics.csv", "exceedance.csv", "monte_carlo.csv", "life_intervals.csv", "runaways.csv")
"""The tables of every result (report.figures.write_tables), written beside its figures."""
RUN_FILES = ("result.npz", "config.toml", "checkpoint", *TABLES)
COMMAND_FILES = {
    "run": RUN_FILES,
    "assess": (*RUN_FILES, "assessment.csv"),
    "envelope": ("envelope.csv", "scan_result.npz", "config.toml", "checkpoint"),
    "plot": TABLES,
    "calibrate": (*RUN_FILES, "calibration.csv", "calibration_profiles.csv", "calibration.toml"),
    "passage": ("passage.csv", "passage_summary.csv", "passage.png", "passage.pdf"),
}
"""The names each command writes whatever its result (its figures' names depend on the result: recorded as drawn)."""
RESUMABLE = ("run", "assess", "envelope")
"""The commands with --resume."""


def folder_text(path):
    """The text of a record in an output folder, None where it is missing, unreadable or no regular file (a pipe
    there would hang the read)."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def recorded_outputs(out) -> list:
    """The names recorded in ``out``'s manifest (none where it has none): plain names of entries of the folder."""
    lines = (folder_text(Path(out) / MANIFEST) or "").splitlines()
    return [n for n in dict.fromkeys(line.strip() for line in lines) if n and n not in (".", "..") and "/" not in n]


def record_outputs(out, paths):
    """Add the names of ``paths`` (files or folders directly in ``out``) to its manifest, before they are written
    or after: the names --overwrite will remove."""
    out = Path(out)
    names = recorded_outputs(out) + [Path(p).name for p in paths if Path(p).name and Path(p).name not in (".", "..")]
    atomic_write_text(out / MANIFEST, "".join(f"{n}\n" for n in dict.fromkeys(names)))


def recorded_command(out):
    """The command that wrote the folder (None where none is recorded)."""
    return (folder_text(Path(out) / COMMAND_RECORD) or "").strip() or None


def record_command(out, command: str):
    atomic_write_text(Path(out) / COMMAND_RECORD, command + "\n")


def same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` are one file (a link to it too), or one path where none is there yet."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        try:
            return os.path.realpath(a) == os.path.realpath(b)
        except (OSError, ValueError):
            return False


def inputs_in(out, inputs) -> dict:
    """{name: path} of the inputs that lie directly in the folder ``out``."""
    out = Path(out)
    return {Path(p).name: Path(p) for p in inputs if p is not None and same_file(out / Path(p).name, p)}


def run_outputs(out, command=None, inputs=()) -> list:
    """The entries of ``out`` a command would remove or replace (sorted): those its manifest records, and those named
    as ``command`` writes them (or any command, where None); never an input."""
    out = Path(out)
    if not out.is_dir():
        return []
    written = COMMAND_FILES.get(command) or {n for names in COMMAND_FILES.values() for n in names}
    kept = inputs_in(out, inputs)
    names = [n for n in dict.fromkeys([*recorded_outputs(out), *written]) if n not in kept]
    return sorted(out / n for n in names if os.path.lexists(out / n))


def check_writable_folder(out, flag="--out"):
    """Refuse a folder that is a file, lies under a file, or cannot be written. Creates nothing."""
    out = Path(out)
    try:
        if out.exists() and not out.is_dir():
            raise ParameterError(flag, "is a file, not a folder", str(out))
        probe = out
        while not probe.exists():
            probe = probe.parent
    except OSError as err:  # a name longer than the file system allows, a loop of links
        raise ParameterError(flag, os_reason(err), str(out)) from None
    if not probe.is_dir():
        raise ParameterError(flag, f"lies under {probe}, which is a file", str(out))
    if not os.access(probe, os.W_OK | os.X_OK) or not can_create_in(probe):
        raise ParameterError(flag, f"{probe} is not writable", str(out))


def writes_config(out, config) -> bool:
    """Whether a command writes its config.toml into ``out``: not where its config is that very file (the user's own,
    or the one an earlier run wrote there), which is kept as it is."""
    return config is None or not same_file(config, Path(out) / "config.toml")


def check_out_folder(out, resume=False, overwrite=False, command=None, inputs=(), same_run=False, config=None):
    """Refuse, before anything runs, an output folder that cannot be written, that would have an input of the command
    replaced, or that holds another run's outputs (or files the command writes) unless resuming or overwriting it, or
    a resume of a folder another command wrote. ``config``: the command's config file, an input; ``same_run``: the
    folder's config is the one the command runs. Creates nothing."""
    out = Path(out)
    inputs = [config, *inputs]
    same_run = same_run or not writes_config(out, config)
    check_writable_folder(out)
    recorded = recorded_command(out)
    if resume and command and recorded and recorded != command:
        raise ParameterError(
            "--resume",
            f"holds the outputs of 'diffwear {recorded}', not of 'diffwear {command}': "
            f"resume it with that command, or choose another folder",
            str(out),
        )
    written = {*recorded_outputs(out), *COMMAND_FILES.get(command, ())} - ({"config.toml"} if same_run else set())
    replaced = [n for n in inputs_in(out, inputs) if n in written]
    if replaced:
        raise ParameterError(
            "--out",
            f"holds {', '.join(replaced)}, an input of this command, which its outputs "
            f"of that name would replace: choose another folder for --out",
            str(out),
        )
    found = run_outputs(out, command, inputs)
    if found and not (resume or overwrite):
        raise ParameterError("--out", holds_message(found, command, recorded, same_run), str(out))


def holds_message(found, command, recorded, same_run) -> str:
    """What the folder holds and the flags that go on (--resume only for a command that has it)."""
    names = ", ".join(p.name for p in found[:6]) + (" ..." if len(found) > 6 else "")
    again = "--overwrite to replace them"
    if command in RESUMABLE:
        again = "--overwrite to run it again from the start, or --resume to continue it from its checkpoint"
    if same_run and recorded == command:
        return f"holds the outputs of this same command, 'diffwear {command}' of this config ({names}): give {again}"
    if recorded:
        return (
            f"holds another run's outputs, of 'diffwear {recorded}' ({names}): give {again}, or choose another folder"
        )
    return (
        f"holds files of the names this command writes ({names}), not written by it: give --overwrite to replace "
        f"them, or choose another folder"
    )


def can_create_in(folder: Path) -> bool:
    """Whether a file can be made in ``folder`` (tried, then removed: root passes every access check, and /proc or
    /sys refuse a new file whatever the permission bits say)."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".diffwear-probe-"):
            return True
    except OSError:
        return False


def check_output_file(path, flag: str, overwrite=True, inputs=()):
    """Refuse, before anything runs, a file to write that is a folder, whose folder is missing or not writable, that
    is an input, or that is there already (without ``overwrite``; a pipe, a device or a symbolic link never)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        if path.is_symlink():
            raise ParameterError(
                flag,
                "is a symbolic link: the file it points to is not replaced; give the file itself, or a new name",
                str(path),
            )
        if path.is_dir():
            raise ParameterError(flag, "is a folder, not a file to write", str(path))
        if path.exists() and not path.is_file():
            raise ParameterError(flag, "is not a regular file (a pipe or a device?): it is not replaced", str(path))
        if not folder.is_dir():
            raise ParameterError(flag, f"its folder {folder} does not exist", str(path))
    except OSError as err:
        raise ParameterError(flag, os_reason(err), str(path)) from None
    if any(same_file(path, p) for p in inputs):
        raise ParameterError(flag, "is an input of this command: writing it would replace it", str(path))
    if path.exists() and not overwrite:
        raise ParameterError(flag, "already exists (--overwrite replaces it)", str(path))
    if not os.access(folder, os.W_OK | os.X_OK) or not can_create_in(folder):
        raise ParameterError(flag, f"its folder {folder} is not writable", str(path))


def open_out_folder(out, command: str, clear=False, inputs=(), planned=()):
    """The output folder (checked before by check_out_folder) made ready for ``command``'s outputs: on ``clear``
    (--overwrite, not on a resume) the names recorded by the commands before removed (an input never), the folder
    made, the command recorded, and the ``planned`` outputs (those written as the command starts, and those written
    during its run: the checkpoint) recorded before they are written."""
    out = Path(out)
    if clear:
        clear_run_outputs(out, command, inputs)
    out.mkdir(parents=True, exist_ok=True)
    record_command(out, command)
    record_outputs(out, [COMMAND_RECORD, MANIFEST, *planned])


def clear_run_outputs(out, command=None, inputs=()):
    """Remove what the earlier commands recorded as written in ``out`` (on --overwrite), so that no stale figure or
    table survives; in a folder written before the manifest, the files of the names the commands write. The manifest
    is emptied of what was removed."""
    for entry in run_outputs(Path(out), command, inputs):
        if entry.name in (COMMAND_RECORD, MANIFEST):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()
    kept = [n for n in recorded_outputs(out) if os.path.lexists(Path(out) / n)]
    if (Path(out) / MANIFEST).exists():
        atomic_write_text(Path(out) / MANIFEST, "".join(f"{n}\n" for n in kept))
