"""Per-step checkpoints that an interrupt, a kill or a damaged file cannot turn into a wrong result.

Layout of a checkpoint folder:

- ``config.json``: the run's configs (one per variant), written when the run starts;
- ``inputs.json``: the SHA-256 of every file the configs read (the variants' hardness and geometry CSVs), so that a
  resume refuses a file edited in place since the steps were computed;
- ``step_00001.npz`` ...: one file per completed wear step, each holding its step number and a SHA-256 of its
  arrays. A step is written under a temporary name that never matches ``step_*.npz`` (``.step_00001.partial``),
  then renamed, so a kill while writing leaves no file that looks like a step.

Resuming reads the chain from step 1, verifies each file (readable, its own step number, its checksum) and
stops at the first missing or damaged one: the run goes on from the last good step (with a message), and the
steps after a gap are set aside, never spliced. A resumed run must have the same configs, except that
``study.total_mgt`` may grow (extending a run); any other difference is refused with the keys named.
"""

import hashlib
import json
import os
import signal
from pathlib import Path

import numpy as np

from ..config.compare import config_differences
from ..core.atomic import atomic_path, atomic_write_text
from ..core.errors import ParameterError

STEP_PREFIX = "step_"
INPUT_FILE_KEYS = ("hardness_csv", "geometry_csv")
"""The variant keys that name a file a run reads."""
FAULT_KILL_ENV = "DIFFWEAR_FAULT_KILL_DURING_CHECKPOINT"
"""Fault injection for the tests: the process kills itself (SIGKILL) while writing this step number."""


def step_name(step: int) -> str:
    return f"{STEP_PREFIX}{step:05d}.npz"


def checksum(arrays: dict) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def input_digests(configs) -> dict:
    """{path: SHA-256 of its bytes} of every file the configs' variants name (a file that cannot be read: none; the
    checks before a run refuse it)."""
    paths = {
        variant[key]
        for config in configs
        for variant in (config.get("variant") or [])
        for key in INPUT_FILE_KEYS
        if isinstance(variant, dict) and variant.get(key)
    }
    digests = {}
    for path in sorted(paths):
        try:
            digests[path] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            continue
    return digests


class Checkpoint:
    """The checkpoint folder of one run (or one group of a sweep)."""

    def __init__(self, folder, configs: list, source=None):
        self.folder = Path(folder)
        self.configs = configs  # plain dicts, one per variant
        self.source = source
        self.messages = []

    # ---- resume
    def check_configs(self):
        """Refuse (ParameterError naming the keys) a checkpoint made with other configs; a larger total_mgt is
        accepted as an extension. Returns whether there is a checkpoint to resume. Changes nothing."""
        if not (self.folder / "config.json").is_file():
            return False
        saved = self._read_json("config.json")
        refused, extended = config_differences(saved, self.configs)
        if refused:
            raise ParameterError(
                "--resume",
                "the checkpoint was made with another config; these keys differ: "
                + "; ".join(refused[:12])
                + (" ..." if len(refused) > 12 else ""),
                str(self.folder),
            )
        self._check_inputs()
        if extended and not self.messages:
            self.messages.append("resume: study.total_mgt is larger than the checkpoint's: the run is extended")
        return True

    def _read_json(self, name):
        """One of the checkpoint's JSON files, refused naming it where it cannot be read."""
        try:
            return json.loads((self.folder / name).read_text(encoding="utf-8"))
        except (OSError, ValueError, UnicodeDecodeError) as err:
            raise ParameterError(
                "--resume", f"the checkpoint's {name} cannot be read ({err})", str(self.folder)
            ) from None

    def _check_inputs(self):
        """Refuses a resume where a file the checkpoint's steps were computed from has changed since (a checkpoint
        without inputs.json, written before the files were recorded, is not checked)."""
        if not (self.folder / "inputs.json").is_file():
            return
        saved = self._read_json("inputs.json")
        if not isinstance(saved, dict):
            raise ParameterError("--resume", "the checkpoint's inputs.json is not a table of files", str(self.folder))
        current = input_digests(self.configs)
        changed = [path for path, digest in saved.items() if current.get(path) != digest]
        if changed:
            raise ParameterError(
                "--resume",
                f"{changed[0]} has changed since the checkpoint's steps were computed from it (its SHA-256 differs"
                f"{f'; and {len(changed) - 1} more file(s)' if len(changed) > 1 else ''}): restore it, or run "
                f"again without --resume",
                str(self.folder),
            )

    def load(self):
        """The verified chain of completed steps (a list of dicts of arrays, step 1 first); [] if none (see
        :meth:`check_configs` for what is refused)."""
        if not self.check_configs():
            return []
        steps = []
        for index in range(1, 10**7):
            path = self.folder / step_name(index)
            if not path.exists():
                break
            data, problem = self._read_step(path, index)
            if problem:
                self.messages.append(f"resume: {path.name} {problem}; continuing from step {index - 1}")
                break
            steps.append(data)
        self._set_aside(len(steps))
        return steps

    @staticmethod
    def _read_step(path, index):
        try:
            with np.load(path, allow_pickle=False) as d:
                data = {k: d[k] for k in d.files}
        except Exception as err:  # noqa: BLE001  # a truncated or foreign file: any reader error means "damaged"
            return None, f"is damaged ({type(err).__name__})"
        stored, step = data.pop("checksum", None), data.pop("step", None)
        if stored is None or step is None:
            return None, "is not a checkpoint step (no checksum)"
        if int(step) != index:
            return None, f"holds step {int(step)}, not {index}"
        if str(stored) != checksum(data):
            return None, "fails its checksum"
        return data, None

    def _set_aside(self, good):
        """Steps after the last good one (after a gap or a damaged file) are renamed out of the pattern."""
        for path in sorted(self.folder.glob(f"{STEP_PREFIX}*.npz")):
            try:
                index = int(path.stem[len(STEP_PREFIX) :])
            except ValueError:
                continue
            if index > good:
                path.replace(path.with_name(f".discarded_{path.name}"))

    # ---- a run that starts
    def start(self, resume: bool):
        """Make the folder, record this run's configs; without ``resume`` drop any earlier steps."""
        self.folder.mkdir(parents=True, exist_ok=True)
        if not resume:
            for old in self.folder.glob(f"{STEP_PREFIX}*.npz"):
                old.unlink()
        atomic_write_text(self.folder / "config.json", json.dumps(self.configs, sort_keys=True))
        atomic_write_text(self.folder / "inputs.json", json.dumps(input_digests(self.configs), sort_keys=True))

    def write_step(self, index: int, arrays: dict):
        data = dict(arrays)
        data["checksum"] = np.array(checksum(arrays))
        data["step"] = np.array(index)
        final = self.folder / step_name(index)
        with atomic_path(final, durable=True) as partial, open(partial, "wb") as fh:
            np.savez(fh, **data)
            fh.flush()
            if os.environ.get(FAULT_KILL_ENV) == str(index):
                os.kill(os.getpid(), signal.SIGKILL)
