"""Files written whole or not at all: each is written to a partial file beside it, then renamed over it, so an
interrupt or a crash leaves the old file or the new one, never a part of one. Every file the project writes goes
through :func:`atomic_path`."""

from __future__ import annotations

import csv
import os
from contextlib import ExitStack, contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no advisory locks
    fcntl = None


@contextmanager
def atomic_path(path, durable: bool = False):
    """Yields the partial file to write; renames it over ``path`` only if the block succeeds (the partial file is
    removed either way). durable: the partial file is flushed to the disk (fsync) before the rename, for a
    checkpoint that must survive a power cut. The partial file's name carries the process id, so that processes
    writing the same file (workers filling one cache) never write into one partial file."""
    path = Path(path)
    partial = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        yield partial
        if durable:
            with open(partial, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(partial, path)
    finally:
        if partial.exists():
            partial.unlink()


def atomic_write_text(path, text: str):
    with atomic_path(path) as partial:
        partial.write_text(text, encoding="utf-8")


@contextmanager
def csv_writer(path):
    """An atomic CSV file: ``with csv_writer(path) as w: w.writerow(...)``."""
    with atomic_path(path) as partial, open(partial, "w", newline="") as fh:
        yield csv.writer(fh)


@contextmanager
def exclusive(path):
    """Holds an exclusive lock on ``path`` + ".lock" for the block, so that processes filling one cache file
    (test or Dask workers sharing a cache folder) take turns: the second reads what the first wrote instead of
    computing it again. Without advisory locks (Windows) or where the lock file cannot be made, the block runs
    unlocked: each process computes its own, as before."""
    with ExitStack() as stack:
        if fcntl is not None:
            try:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                lock = stack.enter_context(open(f"{path}.lock", "a"))
            except OSError:
                lock = None
            if lock is not None:
                fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        yield
