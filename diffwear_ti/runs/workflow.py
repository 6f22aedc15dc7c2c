"""A command's way from its checked plan to its output folder, in the one order of every command that runs the
engine and writes files (run, assess, envelope, calibrate, and any new one, such as one passage's dynamics):

1. the command checks its inputs and its plan (``runner.check``, which returns the run's estimate: memory, disk,
   passages, and warnings);
2. :meth:`Workflow.check`: the estimate's warnings said, the output folder checked (``outputs.check_out_folder``:
   writable, holding no other run's outputs unless --resume or --overwrite, no input replaced) and the free disk
   against the estimate (``preflight.check_free_disk``), and a --resume against its checkpoint
   (:func:`check_resumable`, :func:`check_resumable_rounds`). Nothing is written before this step has passed;
   each refusal is a ParameterError (the command line's exit 2);
3. :meth:`Workflow.start_taichi`: Taichi started on --arch with --threads (a backend it cannot start on is refused
   as a ParameterError of --arch);
4. :meth:`Workflow.open`: the folder made ready (on --overwrite, not on --resume, the names the earlier commands
   recorded removed, an input never), the command recorded (``written_by.txt``), and ``config.toml`` written
   (:func:`config_text` of the config data), unless the command's config is that very file;
5. every output recorded in the folder's manifest (``written_files.txt``, what --overwrite removes) before it is
   written: :meth:`Workflow.write` (record, then write) or :meth:`Workflow.record` (of paths already named).

A new command writes, with its own inputs::

    flow = Workflow("passage", out, config=config_path, inputs=csv_files, overwrite=overwrite, arch=arch,
                    threads=threads)
    estimate = runner.check(passage_plan, source)                # 1
    flow.check(estimate, text=config_text(data))                 # 2
    backend = flow.start_taichi()                                # 3
    flow.open(config_text(data))                                 # 4
    csv_path = flow.write("passage.csv", lambda path: write_passage_csv(path, dynamics))       # 5
    png_paths = flow.record(plot_passage(out, dynamics))         # 5, figures named as drawn

and :data:`outputs.COMMAND_FILES` names what it writes whatever its result (``"passage": ("passage.csv",
"config.toml")``), so that a folder holding them is refused, or cleared on --overwrite.
"""

from __future__ import annotations

import copy
import errno
from dataclasses import dataclass
from pathlib import Path

from ..config.calibration import DRAWS_TABLE
from ..config.study_config import Config, toml_text
from ..core.atomic import atomic_write_text
from ..core.errors import ParameterError
from ..core.files import os_reason
from ..core.log import say
from ..engine.backend import init_taichi
from ..study.checkpoint import Checkpoint
from . import runner
from .distributed import check_resumable_on_cluster, recorded_unit_sizes
from .outputs import check_out_folder, folder_text, open_out_folder, record_outputs, writes_config
from .preflight import check_free_disk

DISK_ERRORS = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO)
"""The errors of a file that could not be written for want of room or permission."""
CONFIG_TABLES = ("case", "sweep", "envelope", DRAWS_TABLE)
"""The tables of a config.toml written as given, after the base config's keys."""


def config_text(data) -> str:
    """The config.toml of a run: every key of the base config with its defaults filled in, then the sweep (or the
    cases, the envelope's table, a calibration's parameter draws)."""
    base = {k: v for k, v in copy.deepcopy(data).items() if k not in CONFIG_TABLES}
    text = Config.from_dict(base).to_dict()
    for table in CONFIG_TABLES:
        if data.get(table):
            text[table] = data[table]
    return toml_text(text)


def check_resumable(run_plan, checkpoint, on_cluster=False):
    """Refuse a --resume whose checkpoint was made with other configs or by the other kind of run (in one
    process, on a cluster), before anything is written."""
    if on_cluster:
        return check_resumable_on_cluster(run_plan, checkpoint)
    if recorded_unit_sizes(checkpoint) is not None:
        raise ParameterError(
            "--resume",
            "the checkpoint was written by a run on a cluster: resume it with --workers or --scheduler",
            str(checkpoint),
        )
    for g, group in enumerate(run_plan.groups):
        configs = [c.to_dict() for c in group.variant_configs]
        Checkpoint(runner.group_folder(checkpoint, run_plan, g), configs).check_configs()


def check_resumable_rounds(checkpoint, variant_configs):
    """Refuse a --resume of an envelope whose scan was run with other configs, before anything is written."""
    Checkpoint(checkpoint / "round_000", [c.to_dict() for c in variant_configs]).check_configs()


def start_taichi(arch, threads):
    """Taichi started on ``arch`` (--arch) with ``threads`` (--threads); its backend's name."""
    try:
        return init_taichi(arch, threads=threads)
    except (RuntimeError, ValueError) as err:
        raise ParameterError("--arch", f"{arch}: Taichi could not start on it ({str(err).splitlines()[0]})") from None


@dataclass(frozen=True)
class Workflow:
    """One command's output folder and backend, in the order of the module's steps.

    ``command``: the command's name (recorded in the folder, and what outputs.COMMAND_FILES knows it writes);
    ``out``: the output folder; ``config``: the command's config file (None: the built-in study, or a config the
    command copies itself); ``inputs``: its other input files (the variants' CSVs, measurements, a calibration),
    which the folder's outputs never replace or remove; ``resume`` and ``overwrite``: --resume and --overwrite;
    ``arch`` and ``threads``: --arch and --threads."""

    command: str
    out: Path
    config: str | None = None
    inputs: tuple = ()
    resume: bool = False
    overwrite: bool = False
    arch: str = "cpu"
    threads: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "out", Path(self.out))
        object.__setattr__(self, "inputs", tuple(self.inputs))

    @property
    def checkpoint(self) -> Path:
        """The folder of the run's completed wear steps (``--resume`` goes on from them)."""
        return self.out / "checkpoint"

    def check_folder(self, text=None):
        """Refuse the output folder (outputs.check_out_folder) before anything is written; ``text``: the
        config.toml the command writes (a folder whose config.toml is that text holds this same run)."""
        check_out_folder(
            self.out,
            resume=self.resume,
            overwrite=self.overwrite,
            command=self.command,
            inputs=self.inputs,
            config=self.config,
            same_run=text is not None and folder_text(self.out / "config.toml") == text,
        )

    def check(self, estimate, text=None):
        """Step 2: the estimate's warnings said, the folder checked (:meth:`check_folder`) and the free disk
        against the estimate."""
        for warning in estimate.warnings:
            say(f"warning: {warning}")
        self.check_folder(text)
        check_free_disk(estimate, self.out)

    def start_taichi(self) -> str:
        """Step 3: Taichi started (:func:`start_taichi`); the backend's name."""
        return start_taichi(self.arch, self.threads)

    def open(self, text=None, planned=()):
        """Step 4: the folder opened for the command (cleared on --overwrite, not on --resume), ``planned`` (the
        outputs written during the run, such as its checkpoint) recorded, and config.toml recorded and written
        (``text``; none where None, or where the command's config is that file, kept as it is)."""
        own = text is not None and writes_config(self.out, self.config)
        open_out_folder(
            self.out,
            self.command,
            clear=self.overwrite and not self.resume,
            inputs=[self.config, *self.inputs],
            planned=["config.toml", *planned] if own else planned,
        )
        if own:
            atomic_write_text(self.out / "config.toml", text)

    def record(self, paths) -> list:
        """Step 5: ``paths`` (directly in the folder) recorded in its manifest; the paths."""
        paths = list(paths)
        record_outputs(self.out, paths)
        return paths

    def write(self, name, write) -> Path:
        """Step 5: the file ``name`` of the folder recorded, then written by ``write(path)``; its path."""
        path = self.out / name
        record_outputs(self.out, [path])
        write(path)
        return path

    def write_error(self, err: OSError):
        """A file of the command that could not be written (a full disk, the file-size limit): one message that
        says what is kept; the error itself where it is no such failure."""
        if err.errno not in DISK_ERRORS:
            return err
        return ParameterError(
            "--out",
            f"{os_reason(err)}: {err.filename or 'a file of the run'} could not be "
            f"written; the completed wear steps are kept in {self.checkpoint}: make room (or raise "
            f"the limit) and run again with --resume",
            str(self.out),
        )
