"""rcf_damage.png's drawing (the damage along the rail per variant) and rcf.png's: with ``fatigue.enabled`` and a
sweep over two numeric keys (the paper's lambda x Delta), which comes first at each point of the sweep: the wear
limit (the first of the study's limits broken, results.limits.life_mgt) or crack initiation (the
crack-initiation index reaching 1, results.rcf)."""

from __future__ import annotations

import numpy as np

from ..results.limits import life_mgt
from ..results.rcf import CRACK_INITIATED, first_mgt_initiated
from .grids import grid_of, key_axis

OUTCOMES = (
    ("crack initiation first", "^", "tab:red"),
    ("wear limit first", "o", "tab:blue"),
    ("both in the same step", "s", "tab:purple"),
    ("neither within the study", "x", "0.35"),
)
"""Per outcome: its legend label, marker and colour, in the order of first_to_come's codes."""


def first_to_come(result):
    """Per variant (margin, outcome): margin the MGT of its wear limit less the MGT of its crack initiation, each
    at most the study's end (> 0: the crack comes first by that much), MGT; outcome the index in OUTCOMES."""
    end = float(result.mgt[-1])
    wear, _ = life_mgt(result, crack=False)
    crack = first_mgt_initiated(result)
    margin = np.minimum(wear, end) - np.minimum(crack, end)
    outcome = np.select([crack < wear, wear < crack, np.isfinite(crack)], [0, 1, 2], 3)
    return margin, outcome


def draw_first_to_come(fig, ax, result, xkey, ykey):
    """Filled contours of the margin (its sign: which comes first; the zero line where both come at once) and
    every point of the sweep marked with its outcome; returns the contours to label once the figure is laid out
    (grids.label_all_inside)."""
    margin, outcome = first_to_come(result)
    xs, ys, grid = grid_of(result, margin, xkey, ykey)
    (xlabel, xfactor), (ylabel, yfactor) = key_axis(xkey), key_axis(ykey)
    X, Y = np.meshgrid(xs * xfactor, ys * yfactor)
    pending = []
    if grid.shape[0] > 1 and grid.shape[1] > 1 and np.isfinite(grid).any():
        bound = 6.0 * max(np.ceil(float(np.nanmax(np.abs(grid))) / 6.0), 1.0)  # 12 bands of whole MGT
        filled = ax.contourf(X, Y, grid, levels=np.linspace(-bound, bound, 13), cmap="coolwarm")
        fig.colorbar(filled, ax=ax, label="MGT to the wear limit less MGT to crack initiation")
        if np.nanmin(grid) < 0.0 < np.nanmax(grid):
            zero = ax.contour(X, Y, grid, levels=[0.0], colors="k", linewidths=1.2)
            pending.append((ax, zero, {0.0: "both at once"}, 7))
    x_of = np.asarray(result.swept[xkey], dtype=float) * xfactor
    y_of = np.asarray(result.swept[ykey], dtype=float) * yfactor
    for code, (label, marker, colour) in enumerate(OUTCOMES):
        chosen = outcome == code
        if chosen.any():
            ax.scatter(x_of[chosen], y_of[chosen], marker=marker, color=colour, s=30, label=label, clip_on=False)
    ax.legend(fontsize=7, loc="best")
    ax.set(xlabel=xlabel, ylabel=ylabel)
    ax.set_title(f"which comes first within {result.mgt[-1]:g} MGT: the wear limit or crack initiation", fontsize=9)
    return pending


DAMAGE_LINES = 12
"""rcf_damage.png draws at most this many variants (the first), each in its own colour."""


def draw_damage_along(axes, result):
    """Per variant, along the rail (mm from the weld centre) after the last step: the crack-initiation index
    (upper, the line at 1 where a crack counts as initiated) and the largest surface fatigue index of the last
    wear step (lower, 0 the surface's shakedown limit)."""
    damage_ax, fi_ax = axes
    x_mm = 1e3 * (result.x_m - result.config.section.weld_position_m)
    for v, name in list(enumerate(result.variant_names))[:DAMAGE_LINES]:
        colour = f"C{v % 10}"
        damage_ax.plot(x_mm, result.rcf_damage_index[-1, v], color=colour, lw=1, label=name)
        fi_ax.plot(x_mm, result.rcf_fi_surface_max[-1, v], color=colour, lw=1)
    damage_ax.axhline(CRACK_INITIATED, color="k", ls="--", lw=1, label="crack initiated")
    fi_ax.axhline(0.0, color="k", ls="--", lw=1, label="surface shakedown limit")
    damage_ax.set(
        ylabel="crack-initiation index (-)",
        title=f"after {result.mgt[-1]:g} MGT"
        + (f" (the first {DAMAGE_LINES} variants)" if len(result.variant_names) > DAMAGE_LINES else ""),
    )
    fi_ax.set(
        xlabel="position from the weld centre (mm)",
        ylabel="surface fatigue index FI_surf (-)",
        title="its largest in the last wear step",
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
