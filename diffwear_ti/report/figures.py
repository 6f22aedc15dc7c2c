"""Figures of a study result (matplotlib, PNG and PDF).

- ``profiles``: per variant a row: its rail profile at six labelled MGT (the first, the last and evenly spaced ones
  between) over the weld zone (repair/2 + 2 lambda either side of the weld centre), its hardness there on a panel
  of its own, and the profiles over the whole section, the zone shaded, against the position from the weld centre;
- ``metrics``: max vertical deviation and max absolute gradient against MGT, with the EN 14730-2 flatness
  classes, the study's limits (the Dutch gradient limit of the line speed, a QI explained under the axes) and
  each variant's first MGT over its limit, marked and written;
- ``contours``: for a sweep over two numeric keys (the paper's lambda x Delta), contour maps of the final
  deviation and gradient, the flatness limits drawn as lines (and the percentiles over the realisations, when
  ``traffic.seed`` or a calibration's draws are swept too), every label inside its axes;
- ``life``: for such a sweep, the MGT to the first limit broken, what lasts the whole study in a colour of its
  own;
- ``rcf``: with ``fatigue.enabled`` and such a sweep, which comes first at each point, the wear limit or crack
  initiation (:mod:`.rcf_figure`);
- ``weld__NAME``: the figure of ``diffwear assess`` (``envelope``, diffwear envelope's, is drawn by
  :mod:`.envelope`).

The CSV tables are written by :mod:`.tables`; :func:`plot_all` writes both. Every limit comes from
:mod:`diffwear_ti.results.limits` (one rule for the tables and the figures), every variant is drawn (the profiles
on as many pages as needed: profiles.png, profiles_p2.png, ...), but realisations (a Monte Carlo's seeds, a
calibration's draws: grids.has_realisations) are drawn as each point's median with its 5-95 % and 25-75 % bands,
no statistic is named where there is no Monte Carlo (a deterministic run has no mean or median), every contour
label lies inside its axes (grids.label_inside), and every file is written atomically (a partial file, then a
rename).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..physics.metrics import EN14730_FLATNESS_LIMITS_MM
from ..results.intervals import quantile
from ..results.limits import exceedance_mgt, result_limits
from ..results.rcf import has_fatigue
from .figure_base import (
    LABEL_FONT_PT,
    LABEL_LINE_PT,
    LIMIT_LABEL,
    QI_CAPTION,
    QI_CAPTION_GID,
    save_figure,
    subplots,
    x_from_weld_mm,
)
from .grids import has_realisations, label_all_inside, numeric_sweep_axes, point_groups
from .rcf_figure import draw_damage_along, draw_first_to_come
from .sweep_figures import plot_contours, plot_life
from .tables import write_exceedance_csv, write_metrics_csv, write_realisation_tables

X_FROM_WELD_LABEL = "position from the weld centre (mm)"
HEIGHT_LABEL = "height, the uniform wear removed (mm)"
"""The profiles' axis: heights less the wear the section had on average (uniform wear changes nothing)."""
FIRST_OVER = "first over the limit"
"""The legend entry, and the gid, of the markers at a variant's first MGT over a limit."""
FIRST_OVER_MGT = "first over the limit, its MGT"
"""The gid of the texts that write the MGT beside those markers."""


def profile_heights_mm(result, v):
    """Variant v's profile after every step (mm), the wear it has had on average over the section removed."""
    average_wear = result.profiles_m[:, v].mean(axis=1, keepdims=True) - result.initial_profile_m[v].mean()
    return 1e3 * (result.profiles_m[:, v] - average_wear)


def draw_profiles(ax, result, v, norm, cmap, max_lines):
    """Variant v's profiles on ax as one line collection (one artist, not one per step): every k-th step, at most
    ``max_lines`` of them, and the last, coloured by MGT."""
    from matplotlib.collections import LineCollection

    n_steps = result.mgt.size
    steps = sorted(set(range(0, n_steps, max(1, n_steps // max_lines))) | {n_steps - 1})
    heights = profile_heights_mm(result, v)[steps]
    segments = np.stack([np.broadcast_to(x_from_weld_mm(result), heights.shape), heights], axis=-1)
    ax.add_collection(LineCollection(segments, colors=cmap(norm(result.mgt[steps])), linewidths=0.8))
    ax.autoscale_view()


PROFILE_ROWS_PER_PAGE = 4
"""Rows of profiles.png a page, one a variant (or a point of a Monte Carlo): profiles_p2.png, ... hold the rest."""
PROFILE_STEPS = 6
"""The MGT profiles.png shows: the first, the last and evenly spaced steps between, this many in all."""
ZONE_LAMBDAS = 2.0
"""profiles.png's weld zone reaches this many variation lengths lambda beyond each end of the repair."""
BANDS = ((5.0, 95.0, 0.2), (25.0, 75.0, 0.45))
"""The percentile bands over the realisations of a point (low, high, opacity), drawn round their median."""
MGT_COLOUR_TOP = 0.85
"""The part of viridis profiles.png colours MGT with, from 0 to the study's end (its pale yellow end hides a band)."""
PROFILE_LINE = "profile"
"""The gid of the profile lines of profiles.png."""
BAND = "band"
HARDNESS_LINE = "hardness"
METRIC_LINE = "metric"
"""The gids of profiles.png's hardness and metrics.png's curves."""
"""The gid of the percentile bands."""


def shown_steps(n_steps, count=PROFILE_STEPS):
    """The steps profiles.png draws: 0, the last and evenly spaced ones between, at most ``count``."""
    return sorted({round(float(s)) for s in np.linspace(0, n_steps - 1, min(count, n_steps))})


def weld_zone_mm(result, variants):
    """(from, to) of the weld zone, mm from the weld centre: repair/2 + ZONE_LAMBDAS lambda either side (the widest
    of the variants'), within the section."""
    half_mm = max(
        1e3
        * (
            0.5 * result.config.variants[v].repair_length_m
            + ZONE_LAMBDAS * result.config.variants[v].variation_length_m
        )
        for v in variants
    )
    x = x_from_weld_mm(result)
    return max(-half_mm, float(x[0])), min(half_mm, float(x[-1]))


def profile_rows(result):
    """[(title, variants)] of profiles.png's rows: a variant each, or with realisations (has_realisations) a point
    each, drawn as the median and percentile bands over its variants."""
    if has_realisations(result):
        return point_groups(result)
    return [(name, [v]) for v, name in enumerate(result.variant_names)]


def profile_pages(result, rows_per_page=PROFILE_ROWS_PER_PAGE):
    """(rows, file name) of each page of the profiles: ``rows_per_page`` rows of :func:`profile_rows` a page
    (profiles.png, then profiles_p2.png, ...)."""
    rows = profile_rows(result)
    return [
        (rows[first : first + rows_per_page], "profiles" if page == 0 else f"profiles_p{page + 1}")
        for page, first in enumerate(range(0, len(rows), rows_per_page))
    ]


def plot_profiles(result, out_dir, rows_per_page=PROFILE_ROWS_PER_PAGE):
    """The profiles of every variant (or point) at a few labelled MGT, on the pages of :func:`profile_pages`."""
    return [
        path
        for rows, name in profile_pages(result, rows_per_page)
        for path in _profiles_page(result, out_dir, rows, name)
    ]


def draw_spread(ax, x, values, colour, label=None, band_labels=False, gid=PROFILE_LINE):
    """The median over the first axis of ``values`` as a line, with the BANDS round it where there are several;
    returns the line."""
    (line,) = ax.plot(x, np.median(values, axis=0), color=colour, lw=1.0, label=label, gid=gid)
    if len(values) > 1:
        for low, high, alpha in BANDS:  # under the line (a patch's zorder is below a line's)
            ax.fill_between(
                x,
                np.percentile(values, low, axis=0),
                np.percentile(values, high, axis=0),
                color=colour,
                alpha=alpha,
                lw=0,
                gid=BAND,
                label=f"{low:g}-{high:g} % of the realisations" if band_labels else None,
            )
    return line


def visible_limits(x, curves, lo, hi):
    """(bottom, top) of ``curves`` (rows over x) within x in [lo, hi], their values at lo and hi included, 5 %
    margin: autoscale would take the whole curves, beyond the x limits."""
    inside = (x >= lo) & (x <= hi)
    ys = np.concatenate([curves[:, inside].ravel()] + [[np.interp(end, x, c) for c in curves] for end in (lo, hi)])
    bottom, top = float(np.min(ys)), float(np.max(ys))
    margin = 0.05 * (top - bottom) or 1e-3 * max(abs(top), 1.0)
    return bottom - margin, top + margin


def _profiles_page(result, out_dir, rows, name):
    """One page: per row, its profiles at the shown MGT over the weld zone, its hardness there on a panel of its
    own, and its profiles over the whole section, the weld zone shaded; one legend of the MGT for the page."""
    from matplotlib import cm, colors

    steps = shown_steps(result.mgt.size)
    norm = colors.Normalize(vmin=0.0, vmax=max(result.mgt[-1], 1e-9))
    x = x_from_weld_mm(result)
    fig, axes = subplots(len(rows), 3, figsize=(15.0, 3.3 * len(rows) + 0.6), squeeze=False)
    realisations = has_realisations(result)
    for (title, members), (zone_ax, hardness_ax, full_ax) in zip(rows, axes):
        lo, hi = weld_zone_mm(result, members)
        heights = np.stack([profile_heights_mm(result, v) for v in members], axis=1)  # steps x members x x
        for ax in (zone_ax, full_ax):
            for s in steps:  # the bands only at the last: earlier ones would hide each other
                colour, label = cm.viridis(MGT_COLOUR_TOP * norm(result.mgt[s])), f"{result.mgt[s]:g} MGT"
                if s == steps[-1]:
                    draw_spread(ax, x, heights[s], colour, label, band_labels=True)
                else:
                    ax.plot(x, np.median(heights[s], axis=0), color=colour, lw=1.0, label=label, gid=PROFILE_LINE)
            ax.set(xlabel=X_FROM_WELD_LABEL, ylabel=HEIGHT_LABEL)
            ax.grid(alpha=0.3)
        zone_ax.set_xlim(lo, hi)
        zone_ax.set_ylim(*visible_limits(x, heights[steps].reshape(-1, x.size), lo, hi))
        full_ax.axvspan(lo, hi, color="tab:blue", alpha=0.08, lw=0, label="weld zone")
        draw_spread(hardness_ax, x, result.hardness_hv[members], "k", label="hardness (HV)", gid=HARDNESS_LINE)
        hardness_ax.set(xlabel=X_FROM_WELD_LABEL, ylabel="hardness (HV)", xlim=(lo, hi))
        hardness_ax.grid(alpha=0.3)
        what = f" (the median of {len(members)} realisations)" if realisations else ""
        zone_ax.set_title(f"{title}{what}", fontsize=8, loc="left")
        hardness_ax.set_title(
            f"hardness, the weld zone: repair/2 + {ZONE_LAMBDAS:g} lambda either side", fontsize=8, loc="left"
        )
        full_ax.set_title("the whole section, the weld zone shaded", fontsize=8, loc="left")
    handles, labels = axes[0][2].get_legend_handles_labels()
    fig.legend(
        handles, labels, loc="outside lower center", ncols=min(len(labels), 9), fontsize=LABEL_FONT_PT, frameon=False
    )
    return save_figure(fig, out_dir, name)


def label_limits(ax, items):
    """Each (y, text) written inside the axes, right-aligned 1.5 pt above its line at y. A label that would
    overprint one already placed (lines closer than a line of text) moves left of it, by an offset in points (the
    layout cannot undo it); the top of the axes is raised to hold the highest label."""
    from matplotlib.transforms import offset_copy

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    lo, hi = ax.get_ylim()
    # The layout shrinks the axes from their first position: 0.8 of its height keeps the gap on the safe side.
    gap = (hi - lo) * LABEL_LINE_PT / (0.8 * ax.get_position().height * fig.get_figheight() * 72.0)
    placed = []
    for y, text in sorted(items):
        shift_pt = max([right + width + 6.0 for py, right, width in placed if abs(y - py) < gap], default=0.0)
        label = ax.text(
            0.99,
            y,
            text,
            ha="right",
            va="bottom",
            fontsize=LABEL_FONT_PT,
            gid=LIMIT_LABEL,
            transform=offset_copy(ax.get_yaxis_transform(), fig=fig, x=-shift_pt, y=1.5, units="points"),
            bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.5},
        )
        placed.append((y, shift_pt, label.get_window_extent(renderer).width * 72.0 / fig.dpi))
    if items:
        ax.set_ylim(lo, max(hi, max(y for y, _ in items) + 1.2 * gap))


def first_over_handle(what=""):
    """The legend's entry for the markers of :func:`mark_first_over`, ``what`` after its label."""
    from matplotlib.lines import Line2D

    return Line2D([], [], ls="none", marker="o", ms=7, mfc="none", mec="k", mew=1.4, label=FIRST_OVER + what)


def mark_first_over(ax, mgt, values, first_mgt, colour, write_mgt=True):
    """A marker on the curve (mgt, values) at first_mgt, the first MGT over its limit (none where inf: never), and
    that MGT written beside it (``write_mgt``)."""
    if np.isfinite(first_mgt):
        step = int(np.searchsorted(mgt, first_mgt))
        ax.plot(
            [mgt[step]],
            [values[step]],
            ls="none",
            marker="o",
            ms=7,
            mfc="none",
            mec=colour,
            mew=1.4,
            zorder=4,
            gid=FIRST_OVER,
        )
        if write_mgt:
            ax.annotate(
                f"{mgt[step]:g} MGT",
                (mgt[step], values[step]),
                xytext=(5.0, -9.0),
                textcoords="offset points",
                fontsize=LABEL_FONT_PT,
                color=colour,
                gid=FIRST_OVER_MGT,
                zorder=4,
                bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.5},
            )


LEGEND_CHARACTERS_PER_AXES = 100
"""About how many characters of a legend at LABEL_FONT_PT fit across one of metrics.png's axes."""


def legend_columns(handles) -> int:
    """Up to 3 columns, as many as the longest label lets fit across the axes (long variant names: one)."""
    longest = max(len(h.get_label()) for h in handles)
    return max(1, min(3, len(handles), LEGEND_CHARACTERS_PER_AXES // (longest + 6)))


WRITTEN_CROSSINGS = 10
"""metrics.png writes the MGT beside the markers of at most this many curves (more would hide the curves)."""


def metric_groups(result):
    """[(name, variants)] of metrics.png's curves: a variant each, or with realisations a point each."""
    return point_groups(result) if has_realisations(result) else [(n, [v]) for v, n in enumerate(result.variant_names)]


def plot_metrics(result, out_dir):
    """Deviation and gradient against MGT for every variant (with realisations: every point's median and
    percentile bands over them), each curve's first MGT over its limit marked and written (with realisations: the
    median over them of that MGT), with the EN 14730-2 classes, the study's flatness limit and each gradient limit
    (QI = 1) the variants are judged against, their labels inside the axes, the legends above them and, where a
    limit is a QI, a line under the axes that says what QI is."""
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.6))
    over, limits = exceedance_mgt(result), result_limits(result)
    groups = metric_groups(result)
    realisations = has_realisations(result)
    curves = []
    for g, (name, members) in enumerate(groups):
        for ax, metric, limit_name in (
            (a1, "vertical_deviation_mm", "flatness"),
            (a2, "max_gradient_mrad", "gradient"),
        ):
            line = draw_spread(
                ax,
                result.mgt,
                result.metrics[metric][:, members].T,
                f"C{g % 10}",
                label=name,
                band_labels=g == 0,
                gid=METRIC_LINE,
            )
            mark_first_over(
                ax,
                result.mgt,
                line.get_ydata(),
                quantile(over[limit_name][members], 0.5),
                line.get_color(),
                write_mgt=len(groups) <= WRITTEN_CROSSINGS,
            )
        curves.append(line)
    draw_metric_limits(a1, a2, limits)
    shown = curves if len(curves) <= 10 else []
    bands = [h for h in a1.get_legend_handles_labels()[0] if h.get_gid() == BAND]
    over_handle = first_over_handle(" (the median over the realisations)" if realisations else "")
    for ax, handles in ((a1, shown + bands + [over_handle]), (a2, [over_handle])):
        ax.grid(alpha=0.3)
        ax.legend(
            handles=handles,
            loc="lower left",
            bbox_to_anchor=(0.0, 1.01),
            ncols=legend_columns(handles),
            fontsize=LABEL_FONT_PT,
            frameon=False,
            borderaxespad=0.0,
        )
    if any(lim.gradient_from_speed for lim in limits):
        fig.supxlabel(QI_CAPTION, fontsize=LABEL_FONT_PT + 1, gid=QI_CAPTION_GID)
    return save_figure(fig, out_dir, "metrics")


def draw_metric_limits(a1, a2, limits):
    """The flatness limits (EN 14730-2's classes, and the study's, dashed) on the deviation's axes ``a1`` and the
    gradient limits on ``a2``, each labelled inside its axes."""
    study_flatness = {lim.flatness_mm for lim in limits}
    flatness = sorted(set(EN14730_FLATNESS_LIMITS_MM) | study_flatness)
    for limit in flatness:
        study = limit in study_flatness
        a1.axhline(limit, color="k", ls="--" if study else ":", lw=1.0 if study else 0.8)
    gradients = sorted({(lim.gradient_mrad, lim.gradient_label) for lim in limits})
    for limit, _ in gradients:
        a2.axhline(limit, color="k", ls="--", lw=1.0)
    a1.set(xlabel="traffic (MGT)", ylabel="max vertical deviation (mm)")
    a2.set(xlabel="traffic (MGT)", ylabel="max absolute gradient (mrad)")
    label_limits(
        a1, [(lim, f"{'study limit' if lim in study_flatness else 'EN 14730-2'} {lim:g} mm") for lim in flatness]
    )
    label_limits(a2, gradients)


def write_tables(result, out_dir):
    """The CSV tables that apply to this result (metrics, exceedance, and with a Monte Carlo or a calibration's
    draws their own); returns the paths written."""
    paths = [
        write_metrics_csv(result, out_dir / "metrics.csv"),
        write_exceedance_csv(result, out_dir / "exceedance.csv"),
    ]
    return paths + write_realisation_tables(result, out_dir)


def figure_tasks(result, out_dir):
    """The figures of :func:`plot_all` as (function, arguments) calls, each writing its own files and returning
    their paths, the costliest first: a profiles page each, then the metrics, contours, life and RCF figures
    (those that do not apply return no path). They are independent, so they may be drawn in any order or at once
    (:mod:`.figure_workers`)."""
    out_dir = Path(out_dir)
    pages = [(_profiles_page, (result, out_dir, variants, name)) for variants, name in profile_pages(result)]
    return pages + [
        (draw, (result, out_dir)) for draw in (plot_metrics, plot_contours, plot_life, plot_rcf, plot_rcf_damage)
    ]


def plot_all(result, out_dir):
    """Every figure that applies to this result, and its CSV tables; returns the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return write_tables(result, out_dir) + [
        path for draw, args in figure_tasks(result, out_dir) for path in draw(*args)
    ]


def plot_rcf_damage(result, out_dir):
    """rcf_damage.png/.pdf, with fatigue.enabled: the crack-initiation index and the surface fatigue index
    along the rail per variant (rcf_figure.draw_damage_along)."""
    if not has_fatigue(result):
        return []
    fig, axes = subplots(2, 1, figsize=(8.0, 6.4), sharex=True)
    draw_damage_along(axes, result)
    return save_figure(fig, out_dir, "rcf_damage")


def plot_rcf(result, out_dir):
    """rcf.png/.pdf, with fatigue.enabled and a sweep over two numeric keys: which comes first at each point of
    the sweep, the wear limit or crack initiation (rcf_figure.draw_first_to_come)."""
    axes_keys = numeric_sweep_axes(result)
    if not has_fatigue(result) or axes_keys is None:
        return []
    fig, ax = subplots(1, 1, figsize=(7.2, 5.2))
    label_all_inside(fig, draw_first_to_come(fig, ax, result, *axes_keys))
    return save_figure(fig, out_dir, "rcf")


def plot_weld(result, v, row, out_dir):
    """weld__NAME.png/.pdf for one assessed weld, from its centre: its hardness, its profile after every step (the
    uniform wear removed) and its metrics against the limits, the first MGT beyond each marked."""
    from matplotlib import cm, colors

    name = result.variant_names[v]
    fig, (ah, ap, am) = subplots(1, 3, figsize=(16, 4.2))
    ah.plot(x_from_weld_mm(result), result.hardness_hv[v], "k", lw=1, label="hardness (HV)")
    lo, hi = float(row["traverse_from_mm"]), float(row["traverse_to_mm"])
    ah.axvspan(lo, hi, color="tab:blue", alpha=0.08, label="measured traverse")
    ah.set(xlabel=X_FROM_WELD_LABEL, ylabel="hardness (HV)", title=f"{name}: hardness")
    ah.legend(fontsize=LABEL_FONT_PT)
    norm = colors.Normalize(vmin=0.0, vmax=max(result.mgt[-1], 1e-9))
    draw_profiles(ap, result, v, norm, cm.viridis, max_lines=40)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cm.viridis), ax=ap, label="traffic (MGT)")
    ap.set(
        xlabel=X_FROM_WELD_LABEL,
        ylabel=HEIGHT_LABEL,
        title=f"profile; limiting: {row['limiting_metric']}"
        + (f" at {row['limiting_x_mm']} mm" if row["limiting_x_mm"] else ""),
    )
    over = exceedance_mgt(result)
    curves = []
    for (label, metric, limit), colour in zip(result_limits(result)[v].checked(), ("tab:blue", "tab:red", "tab:green")):
        first = row[f"first_mgt_over_{label}_limit"]
        share = result.metrics[metric][:, v] / limit
        curves += am.plot(
            result.mgt,
            share,
            color=colour,
            label=f"{label}: {metric.replace('_', ' ')} / {limit:.3g} (first over: {first})",
        )
        mark_first_over(am, result.mgt, share, over[label][v], colour)
    am.axhline(1.0, color="k", ls="--", lw=1)
    am.set(xlabel="traffic (MGT)", ylabel="metric / its limit", title="against the limits")
    am.legend(handles=curves + [first_over_handle()], fontsize=LABEL_FONT_PT)
    for ax in (ah, ap, am):
        ax.grid(alpha=0.3)
    return save_figure(fig, out_dir, f"weld__{name}")
