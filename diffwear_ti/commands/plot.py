"""``diffwear plot RESULT``: the figures and tables of a saved result drawn again, in its own folder or another."""

from pathlib import Path

from ..core.errors import ParameterError
from ..core.log import say
from ..report.figures import plot_all
from ..runs.outputs import check_writable_folder
from ..runs.workflow import Workflow
from .inputs import read_result


def cmd_plot(result, out=None, overwrite=False) -> int:
    """``diffwear plot``: the figures and tables of ``result`` (a result.npz) drawn in ``out`` (None: the result's
    folder, redrawn in place; another folder is checked as a run's would be, ``overwrite`` as --overwrite)."""
    saved = read_result(result)
    own = Path(result).resolve().parent
    folder = Path(out) if out else own
    flow = Workflow("plot", folder, inputs=[result], overwrite=overwrite)
    if folder.resolve() != own:
        flow.check_folder()
        flow.open()
    else:
        try:
            check_writable_folder(own)
        except ParameterError as err:
            raise ParameterError(
                "--out",
                f"{err.reason}, and the figures are drawn beside the result unless --out names another folder",
                result,
            ) from None
    paths = flow.record(plot_all(saved, folder))
    say("wrote " + ", ".join(str(p) for p in paths))
    return 0
