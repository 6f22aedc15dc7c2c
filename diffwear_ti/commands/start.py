"""How the command line starts a command: its figure workers forked first (before Taichi), then Taichi and the
commands (with the engine's kernel modules) imported with Ctrl-C held back."""

from ..engine.backend import held_interrupts
from ..report.figure_workers import FigureWorkers, worker_count

RUN_COMMANDS = ("run", "assess")
"""The commands that run a study, then draw its figures (--figure-workers)."""


def figure_workers(command, workers=None) -> FigureWorkers:
    """The figure workers of ``command`` (``workers``: --figure-workers), to be entered before Taichi starts: they
    warm up during the study; none for a command that draws no study's figures."""
    return FigureWorkers(worker_count(workers) if command in RUN_COMMANDS else 0)


def start_up() -> dict:
    """{name: function} of the commands, imported with Ctrl-C held back (backend.held_interrupts): an interrupt
    inside Taichi's extension module's initialisation turns into an ImportError ("initialization failed"), and one
    while a ``ti.func`` is being defined is swallowed by Taichi; held back, it arrives just after, as a
    KeyboardInterrupt. ``taichi.lang.matrix_ops`` is a module of Taichi's own functions that Taichi would otherwise
    import in the middle of the first compile. The one place the package defers an import of its own: the command
    line's start-up."""
    with held_interrupts():
        import taichi  # its extension's initialisation, held back
        import taichi.lang.matrix_ops  # noqa: F401  # else imported in the middle of the first compile

        from . import assess, calibrate, envelope, export, info, passage, plot, run
    return {
        "run": run.cmd_run,
        "assess": assess.cmd_assess,
        "envelope": envelope.cmd_envelope,
        "calibrate": calibrate.cmd_calibrate,
        "plot": plot.cmd_plot,
        "export": export.cmd_export,
        "info": info.cmd_info,
        "passage": passage.cmd_passage,
    }
