"""The figures of a sweep over two numeric keys (the paper's lambda x Delta): ``contours`` (the final deviation and
gradient, the flatness limits and QI = 1 drawn as lines, the percentiles over the realisations where there are
some) and ``life`` (the MGT to the first limit broken, what lasts the whole study in a colour of its own), every
label inside its axes."""

from __future__ import annotations

import numpy as np

from ..physics.metrics import EN14730_FLATNESS_LIMITS_MM
from ..results.limits import life_mgt, result_limits
from .figure_base import LABEL_FONT_PT, QI_CAPTION, QI_CAPTION_GID, save_figure, subplots
from .grids import grid_of, has_realisations, key_axis, label_all_inside, numeric_sweep_axes

BEYOND_COLOUR = "0.8"
"""life.png's colour for what stays within every limit for the whole study: a grey, in no band of viridis."""
LIFE_BANDS = 10
"""life.png's colour bands between the shortest life and the study's end."""
METRIC_LABELS = {"vertical_deviation_mm": "max vertical deviation (mm)", "max_gradient_mrad": "max gradient (mrad)"}


STATISTIC_TITLES = {
    "mean": "mean over the realisations after",
    "p95": "95th percentile over the realisations after",
    "p05": "5th percentile over the realisations after",
}
"""A statistic's title over Monte Carlo realisations (a deterministic run shows its values plainly)."""


def plot_contours(result, out_dir, name="contours"):
    """For a sweep over two numeric keys: the final deviation and gradient over them, the flatness limits and
    the quality index QI = 1 (gradient at each variant's limit) drawn as lines; the Monte Carlo percentiles
    beside the mean when traffic.seed is swept."""
    axes_keys = numeric_sweep_axes(result)
    if axes_keys is None:
        return []
    xkey, ykey = axes_keys
    limits = result_limits(result)
    qi = result.metrics["max_gradient_mrad"][-1] / np.array([lim.gradient_mrad for lim in limits])
    flatness = sorted(set(EN14730_FLATNESS_LIMITS_MM) | {lim.flatness_mm for lim in limits})
    monte_carlo = has_realisations(result)
    stats = [("mean", np.mean)] + (
        [("p95", lambda a: np.percentile(a, 95)), ("p05", lambda a: np.percentile(a, 5))] if monte_carlo else []
    )
    fig, axes = subplots(len(stats), 2, figsize=(12.5, 4.4 * len(stats)), squeeze=False)
    qi_shown, pending = False, []
    for r, (stat, fn) in enumerate(stats):
        for c, (metric, unit) in enumerate((("vertical_deviation_mm", "mm"), ("max_gradient_mrad", "mrad"))):
            xs, ys, grid = grid_of(result, result.metrics[metric][-1], xkey, ykey, fn)
            ax = axes[r][c]
            (xlabel, xfactor), (ylabel, yfactor) = key_axis(xkey), key_axis(ykey)
            X, Y = np.meshgrid(xs * xfactor, ys * yfactor)
            if grid.shape[0] > 1 and grid.shape[1] > 1:
                filled = ax.contourf(X, Y, grid, levels=12, cmap="magma_r")
                fig.colorbar(filled, ax=ax, label=METRIC_LABELS[metric])
                lines = ax.contour(X, Y, grid, levels=6, colors="k", linewidths=0.5)
                pending.append((ax, lines, "%.3g", 7))
                if c == 0:
                    inside = [lim for lim in flatness if np.nanmin(grid) < lim < np.nanmax(grid)]
                    if inside:
                        lim_lines = ax.contour(
                            X, Y, grid, levels=inside, colors="tab:blue", linewidths=1.5, linestyles="--"
                        )
                        pending.append((ax, lim_lines, "%.3g mm", 7))
                else:
                    _, _, qi_grid = grid_of(result, qi, xkey, ykey, fn)
                    if np.nanmin(qi_grid) < 1.0 < np.nanmax(qi_grid):
                        qi_line = ax.contour(
                            X, Y, qi_grid, levels=[1.0], colors="tab:blue", linewidths=1.5, linestyles="--"
                        )
                        pending.append((ax, qi_line, {1.0: "QI = 1"}, 7))
                        qi_shown = True
            ax.scatter(X, Y, s=6, color="k")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.set_title(f"{STATISTIC_TITLES[stat] if monte_carlo else 'after'} {result.mgt[-1]:g} MGT", fontsize=9)
    if qi_shown:
        fig.supxlabel(QI_CAPTION, fontsize=LABEL_FONT_PT + 1, gid=QI_CAPTION_GID)
    label_all_inside(fig, pending)
    return save_figure(fig, out_dir, name)


LIFE_STATISTICS = (
    ("median", 0.5, "median over the realisations of the"),
    ("p05", 0.05, "5th percentile over the realisations of the"),
)
"""life.png's statistics over Monte Carlo realisations: name, quantile, title (a deterministic run: the first)."""


def life_grids(result, xkey, ykey, quantile):
    """(xs, ys, life, lasts) over the two swept keys: life the quantile over the realisations of the MGT to the first
    limit broken (the study's end where none is), lasts where that quantile is beyond the study (fewer than that
    share of the realisations broke a limit; deterministic: none did)."""
    first, _ = life_mgt(result)
    xs, ys, life = grid_of(result, np.minimum(first, result.mgt[-1]), xkey, ykey, lambda a: np.quantile(a, quantile))
    _, _, share_broken = grid_of(result, np.isfinite(first).astype(float), xkey, ykey)
    return xs, ys, life, share_broken < quantile


def draw_life(fig, ax, X, Y, life, lasts, end):
    """Filled contours of the life in LIFE_BANDS viridis bands up to the study's end, what lasts it in
    BEYOND_COLOUR: a band of its own above the end (the lasting points take a value in it, so its edge lies
    between them and their neighbours). Returns the contours to label once the figure is laid out
    (grids.label_all_inside)."""
    from matplotlib import cm

    broken = life[~lasts & np.isfinite(life)]
    lo = float(broken.min()) if broken.size and broken.min() < end else 0.0
    edges = np.linspace(lo, end, LIFE_BANDS + 1)
    band = edges[1] - edges[0]
    colours = [cm.viridis(c) for c in np.linspace(0.0, 1.0, LIFE_BANDS)]
    levels = list(edges) + ([end + band] if lasts.any() else [])
    values = np.where(lasts, end + 0.5 * band, life)
    filled = ax.contourf(X, Y, values, levels=levels, colors=colours + [BEYOND_COLOUR] * bool(lasts.any()))
    if broken.size:
        bar = fig.colorbar(filled, ax=ax, label="MGT to the first limit", ticks=edges[::2])
        bar.ax.tick_params(labelsize=8)
    inside = [e for e in edges[1:-1] if np.nanmin(values) < e < np.nanmax(values)]
    if inside:
        return [(ax, ax.contour(X, Y, values, levels=inside, colors="k", linewidths=0.5), "%.3g", 7)]
    return []


def plot_life(result, out_dir):
    """life.png/.pdf, for a sweep over two numeric keys: contours of the MGT to the first limit broken (any of
    the study's limits), what stays within every limit for the whole study in a colour of its own (and named in
    the legend under the axes); with Monte Carlo traffic the median life over the realisations and its 5th
    percentile (95 % of realisations last longer)."""
    axes_keys = numeric_sweep_axes(result)
    if axes_keys is None:
        return []
    from matplotlib.transforms import offset_copy

    xkey, ykey = axes_keys
    end = float(result.mgt[-1])
    monte_carlo = has_realisations(result)
    stats = LIFE_STATISTICS if monte_carlo else LIFE_STATISTICS[:1]
    fig, axes = subplots(1, len(stats), figsize=(6.4 * len(stats), 4.8), squeeze=False)
    pending = []
    for ax, (_, share, what) in zip(axes[0], stats):
        xs, ys, life, lasts = life_grids(result, xkey, ykey, share)
        (xlabel, xfactor), (ylabel, yfactor) = key_axis(xkey), key_axis(ykey)
        X, Y = np.meshgrid(xs * xfactor, ys * yfactor)
        if life.shape[0] > 1 and life.shape[1] > 1 and np.isfinite(life).any() and end > 0:
            pending += draw_life(fig, ax, X, Y, life, lasts, end)
        ax.scatter(X[~lasts], Y[~lasts], s=6, color="k", clip_on=False)
        if lasts.any():
            ax.scatter(
                X[lasts],
                Y[lasts],
                s=28,
                marker="o",
                facecolor=BEYOND_COLOUR,
                edgecolor="k",
                linewidths=0.8,
                clip_on=False,
                label=f"within every limit for the whole {end:g} MGT",
            )
            # under the x label: 36 pt clears its tick labels and the label at the default sizes
            ax.legend(
                loc="upper center",
                bbox_to_anchor=(0.5, 0.0),
                fontsize=LABEL_FONT_PT,
                frameon=False,
                bbox_transform=offset_copy(ax.transAxes, fig=fig, y=-36.0, units="points"),
            )
        ax.set(xlabel=xlabel, ylabel=ylabel)
        ax.set_title(f"life: {what + ' ' if monte_carlo else ''}MGT to the first limit broken", fontsize=9)
    label_all_inside(fig, pending)
    return save_figure(fig, out_dir, "life")
