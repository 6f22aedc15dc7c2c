"""The outputs of one passage (``diffwear passage``), each written atomically:

- ``passage.csv``: one row per recorded step and wheel (leading wheel first, then by step), :data:`PASSAGE_COLUMNS`;
- ``passage_summary.csv``: one row per wheel, its static load and its dipped-weld forces P1 and P2
  (:func:`diffwear_ti.runs.passage_run.weld_forces`), :data:`SUMMARY_COLUMNS`;
- ``passage.png`` and ``.pdf``: each wheel's contact force against its position from the weld centre, P1 and P2
  marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.atomic import csv_writer
from ..runs.passage_run import P1_WINDOW_S, P2_WINDOW_S, weld_forces
from .figure_base import save_figure, subplots

PASSAGE_COLUMNS = (
    "wheel",
    "x_from_weld_mm",
    "normal_force_kn",
    "creepage",
    "contact_x_from_weld_mm",
    "loss_of_contact",
)
"""passage.csv's columns: the wheel (its axle, 1 the leading), the wheel-centre and the contact-point positions
from the weld centre (mm), the contact force (kN), the creepage (-), 1 where the wheel is off the rail."""
SUMMARY_COLUMNS = (
    "wheel",
    "static_load_kn",
    "p1_kn",
    "p1_x_from_weld_mm",
    "p2_kn",
    "p2_x_from_weld_mm",
    "p2_searched_to_ms",
)
"""passage_summary.csv's columns (an empty P1 where the force has no peak of its own in P1's window)."""


def number(value, scale=1.0) -> str:
    """A cell: ``value * scale`` to 9 figures, empty for NaN."""
    return "" if not np.isfinite(value) else f"{scale * value:.9g}"


def write_passage_csv(wheels, path) -> Path:
    with csv_writer(path) as w:
        w.writerow(PASSAGE_COLUMNS)
        for wheel in wheels:
            for x, force, creepage, contact, off in zip(
                wheel.x_from_weld_m,
                wheel.normal_force_n,
                wheel.creepage,
                wheel.contact_x_from_weld_m,
                wheel.loss_of_contact,
            ):
                w.writerow(
                    [wheel.axle, number(x, 1e3), number(force, 1e-3), number(creepage), number(contact, 1e3), int(off)]
                )
    return Path(path)


def summary_rows(wheels) -> list:
    """passage_summary.csv's rows, as text cells."""
    rows = []
    for wheel in wheels:
        forces = weld_forces(wheel)
        rows.append(
            [
                str(wheel.axle),
                number(wheel.static_load_n, 1e-3),
                number(forces.p1_n, 1e-3),
                number(forces.p1_x_from_weld_m, 1e3),
                number(forces.p2_n, 1e-3),
                number(forces.p2_x_from_weld_m, 1e3),
                number(forces.p2_searched_to_s, 1e3),
            ]
        )
    return rows


def write_passage_summary_csv(wheels, path) -> Path:
    with csv_writer(path) as w:
        w.writerow(SUMMARY_COLUMNS)
        w.writerows(summary_rows(wheels))
    return Path(path)


def summary_lines(wheels) -> list:
    """The summary as lines for the terminal: per wheel P1 and P2 and where."""
    lines = [
        (
            f"P1: the first peak within {1e3 * P1_WINDOW_S[1]:g} ms after the weld; P2: the largest force "
            f"{1e3 * P2_WINDOW_S[0]:g}-{1e3 * P2_WINDOW_S[1]:g} ms after it"
        )
    ]
    for wheel in wheels:
        f = weld_forces(wheel)
        p1 = (
            "none of its own"
            if not np.isfinite(f.p1_n)
            else (f"{f.p1_n / 1e3:.1f} kN at {1e3 * f.p1_x_from_weld_m:.0f} mm")
        )
        p2 = (
            "not reached"
            if not np.isfinite(f.p2_n)
            else (f"{f.p2_n / 1e3:.1f} kN at {1e3 * f.p2_x_from_weld_m:.0f} mm")
        )
        lines.append(f"  wheel {wheel.axle}: static {wheel.static_load_n / 1e3:.1f} kN, P1 {p1}, P2 {p2}")
    return lines


def plot_passage(wheels, out_dir, title="") -> list:
    """passage.png and .pdf: each wheel's force against its position from the weld centre, over the whole passage
    (left) and around the weld, to half P2's window again past it (right), P1 and P2 marked."""
    fig, axes = subplots(1, 2, figsize=(11, 4), width_ratios=(1, 1.4))
    for wheel in wheels:
        forces = weld_forces(wheel)
        for ax in axes:
            (line,) = ax.plot(
                1e3 * wheel.x_from_weld_m, 1e-3 * wheel.normal_force_n, lw=0.8, label=f"wheel {wheel.axle}"
            )
        for value, x, mark, name in (
            (forces.p1_n, forces.p1_x_from_weld_m, "v", "P1"),
            (forces.p2_n, forces.p2_x_from_weld_m, "^", "P2"),
        ):
            if np.isfinite(value):
                axes[1].plot(1e3 * x, 1e-3 * value, mark, color=line.get_color(), ms=5)
                axes[1].annotate(name, (1e3 * x, 1e-3 * value), textcoords="offset points", xytext=(4, 4), fontsize=7)
    axes[1].set_xlim(-100.0, 1.5e3 * P2_WINDOW_S[1] * max(w.speed_m_s for w in wheels))
    for ax, what in zip(axes, ("the whole passage", "around the weld")):
        ax.axvline(0.0, color="0.5", lw=0.6, ls="--")
        ax.set_xlabel("wheel-centre position from the weld centre (mm)")
        ax.set_ylabel("contact force (kN)")
        ax.set_title(f"{title}: {what}" if title else what, fontsize=9)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    return save_figure(fig, out_dir, "passage")
