"""A run's figures drawn in worker processes that start with the command.

In one process a run's figures cost matplotlib's import (about 0.4 s), a first figure that loads the fonts and
the PDF backend (0.2-0.4 s), then 0.3-0.4 s a figure, one after the other. :class:`FigureWorkers` forks its
processes as the command starts, before Taichi is imported: they import matplotlib and draw a throwaway figure
(:func:`warm_up`) while the study runs, and after it draw the figures (``figures.figure_tasks``) at once,
each into its own files, the same files :func:`~.figures.plot_all` writes in one process.
``python studies/bench_figures.py --run`` measures a run both ways.

They are forked, not spawned: a fork inherits the command's imports and needs no ``__main__`` to import again.
So they are forked only from a process without Taichi running (its threads, a GPU context): where it runs
already (a second command in one process), or where the system cannot fork safely (not Linux), the figures
are drawn in the process. They ignore SIGINT (set as each starts), which a terminal's Ctrl-C sends to the whole
process group: the command answers it (one that comes while they fork is held back until they are up, not
lost), and leaving the context ends them.
"""

from __future__ import annotations

import io
import multiprocessing
import os
import signal
import sys
from pathlib import Path

from ..core.errors import ParameterError
from ..engine.backend import held_interrupts, taichi_settings
from . import figure_base, figures

WORKERS_ENV = "DIFFWEAR_FIGURE_WORKERS"
"""The environment variable that sets the default of ``--figure-workers`` (0: draw in the command's process)."""
MAX_WORKERS = 2
"""Processes by default, where the machine has the cores: the default study has two figures."""
WORKER_NICENESS = 10
"""How much lower the workers' scheduling priority is than the command's: they warm up on the cycles the study
leaves idle (its single-threaded compiles and host work) and never slow it down; after it the machine is theirs."""


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def worker_count(flag: int | None) -> int:
    """The processes to draw with: ``flag`` (``--figure-workers``) where given, else ``DIFFWEAR_FIGURE_WORKERS``
    where set and not empty, else MAX_WORKERS on a machine of two cores or more and none on one core (a worker could
    only take the study's core); at most MAX_WORKERS a core."""
    name, workers = "--figure-workers", flag
    if workers is None:
        name, text = WORKERS_ENV, os.environ.get(WORKERS_ENV)
        if text is None or not text.strip():  # set but empty (VAR= in a script): the default, as unset
            return MAX_WORKERS if usable_cores() >= 2 else 0
        workers = int(text) if text.strip().isdigit() else -1
        if workers < 0:
            raise ParameterError(WORKERS_ENV, f"must be a count of processes, 0 or more, got {text!r}")
    most = MAX_WORKERS * usable_cores()
    if workers > most:
        raise ParameterError(name, f"{workers} processes on a machine of {usable_cores()} cores: at most {most}")
    return workers


def can_fork() -> bool:
    """Whether workers may be forked from this process: on Linux, before Taichi runs in it."""
    return sys.platform.startswith("linux") and taichi_settings() is None


def warm_up():
    """Draw a throwaway figure of the kinds of artist the figures use into memory, as PNG and PDF: what a
    process pays on its first figure (matplotlib's import, its fonts and the PDF backend), paid in advance."""
    from matplotlib import cm

    fig, ax = figure_base.subplots(1, 1, figsize=(2.0, 1.5))
    ax.plot([0.0, 1.0], [0.0, 1.0], label="a")
    ax.text(0.5, 0.5, "b", fontsize=figure_base.LABEL_FONT_PT, bbox={"facecolor": "white", "edgecolor": "none"})
    ax.set(xlabel="x (mm)", ylabel="y (mm)", title="c")
    ax.legend(fontsize=figure_base.LABEL_FONT_PT)
    fig.colorbar(cm.ScalarMappable(cmap=cm.viridis), ax=ax, label="d")
    for ext in ("png", "pdf"):
        fig.savefig(io.BytesIO(), dpi=figure_base.PNG_DPI, format=ext)
    figure_base.pyplot().close(fig)


def _start_worker():
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command answers a terminal's Ctrl-C, not its workers
    os.nice(WORKER_NICENESS)
    warm_up()


def _draw(draw, args):
    return draw(*args)


class FigureWorkers:
    """``workers`` forked processes that warm up now and draw a result's figures on :meth:`plot_all`; with none,
    or where :func:`can_fork` says no, :meth:`plot_all` draws in this process. A context manager: leaving it ends
    the workers."""

    def __init__(self, workers: int):
        self.pool = None
        if workers > 0 and can_fork():
            try:  # a Ctrl-C while the workers fork is held back, not lost, then ends them as it comes
                with held_interrupts():
                    self.pool = multiprocessing.get_context("fork").Pool(workers, initializer=_start_worker)
            except KeyboardInterrupt:
                self.close()
                raise

    def plot_all(self, result, out_dir):
        """What :func:`figures.plot_all` writes, the tables in this process while the workers draw the figures;
        returns the paths written, in plot_all's order."""
        if self.pool is None:
            return figures.plot_all(result, out_dir)
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        drawn = [self.pool.apply_async(_draw, task) for task in figures.figure_tasks(result, out_dir)]
        paths = figures.write_tables(result, out_dir)
        return paths + [path for job in drawn for path in job.get()]

    def close(self):
        """End the workers where they are: after :meth:`plot_all` they are idle; before it (an error, an
        interrupt, a refused input) there is nothing to wait for."""
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
