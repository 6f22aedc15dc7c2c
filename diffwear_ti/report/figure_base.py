"""What every figure of a result shares: matplotlib without a screen, a new figure at the PNG's resolution, the
atomic PNG and PDF of a figure, the positions from the weld centre, and the labels' sizes and the QI caption."""

from __future__ import annotations

from pathlib import Path

from ..core.atomic import atomic_path
from .grids import lay_out_once

QI_CAPTION = (
    "QI, the quality index: the max absolute gradient (Dutch method) over the gradient limit at the line "
    "speed (3.2 mrad at 40 km/h to 1.0 mrad at 300 km/h, ProRail); QI <= 1 is within it."
)
"""The one line that says what QI is, under a figure that names it."""
QI_CAPTION_GID = "QI caption"
LIMIT_LABEL = "limit label"
"""The gid of the texts that name the limit lines."""
LABEL_FONT_PT = 7.0
LABEL_LINE_PT = 10.0
"""The height a label of LABEL_FONT_PT needs (its leading included), in points."""
PNG_DPI = 150
"""The PNGs' resolution (dots per inch), and the figures' from the start."""


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def subplots(rows, cols, **kwargs):
    """(figure, axes) of a new figure with a constrained layout, at the PNG's resolution from the start (text
    measured while it is built stays valid for the PNG)."""
    return pyplot().subplots(rows, cols, dpi=PNG_DPI, layout="constrained", **kwargs)


def save_figure(fig, out_dir, name):
    """name.png and name.pdf of a figure. Its constrained layout is computed once, at the PNG's resolution (the
    PNG's draw then reuses the text measured for it), and kept for both files: savefig would lay it out again
    for each, and a tight bounding box would cost two more draws a file (the layout already fits everything in
    the figure)."""
    fig.set_dpi(PNG_DPI)
    lay_out_once(fig)  # what a draw does first, without the draw (nothing where the figure is laid out already)
    paths = []
    for ext in ("png", "pdf"):
        path = Path(out_dir) / f"{name}.{ext}"
        with atomic_path(path) as partial:
            fig.savefig(partial, dpi=PNG_DPI, format=ext)
        paths.append(path)
    pyplot().close(fig)
    return paths


def x_from_weld_mm(result):
    """The result's grid positions in mm from the weld centre (``section.weld_position_m``; negative before it)."""
    return 1e3 * (result.x_m - result.config.section.weld_position_m)
