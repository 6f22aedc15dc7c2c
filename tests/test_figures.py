"""The figures say what they show, read back through matplotlib's objects: positions from the weld centre, axes in
the swept keys' own units (a torque in N m is not a length), colour bars named once with their unit, every line
named in a legend or a label that stays inside its axes, each variant's first MGT over a limit marked where the
limits module puts it, what lasts the whole study in a colour of its own, and no statistic named where there is
none (a deterministic run has no mean or median)."""

import dataclasses
import itertools

import numpy as np
import pytest
from matplotlib import cm, colors
from matplotlib.contour import ContourSet
from matplotlib.text import Text

from diffwear_ti import Variant, preset
from diffwear_ti.report import figure_base, figures, grids, sweep_figures
from diffwear_ti.results.intervals import quantile
from diffwear_ti.results.limits import exceedance_mgt
from diffwear_ti.results.result import StudyResult
from diffwear_ti.results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES


def made_result(metrics, swept=None, weld_position_m=0.5, **study):
    """A result with the given metrics (each steps x variants; the others zero), one step per MGT, on an 11-point
    1 m section with its weld at ``weld_position_m``: no engine."""
    n_steps, n = next(iter(metrics.values())).shape
    paper = preset()
    config = paper.replace(
        variants=tuple(Variant(name=f"v{i}") for i in range(n)),
        section=dataclasses.replace(paper.section, weld_position_m=weld_position_m),
        study=dataclasses.replace(paper.study, **study),
    )
    full = {k: np.asarray(metrics.get(k, np.zeros((n_steps, n))), dtype=float) for k in METRIC_NAMES}
    x = np.linspace(0.0, 1.0, 11)
    profiles = np.zeros((n_steps, n, x.size)) + 1e-5 * np.arange(n_steps)[:, None, None] * np.cos(6 * x)
    return StudyResult(
        config=config,
        x_m=x,
        hardness_hv=np.full((n, x.size), 274.0) + 20.0 * np.sin(6 * x),
        initial_profile_m=np.zeros((n, x.size)),
        mgt=np.arange(n_steps, dtype=float),
        profiles_m=profiles,
        wear_m=np.zeros((n_steps - 1, n, x.size)),
        metrics=full,
        diagnostics={k: np.zeros((n_steps - 1, n)) for k in DIAGNOSTIC_NAMES},
        swept=swept or {},
    )


def swept_result(swept_values, seeds=(0,)):
    """A result over the product of two swept keys (and Monte Carlo seeds), its metrics made up: no engine."""
    (xkey, xs), (ykey, ys) = swept_values.items()
    combos = list(itertools.product(xs, ys, seeds))
    rng = np.random.default_rng(1)
    metrics = {k: np.cumsum(rng.uniform(0.0, 0.1, (3, len(combos))), axis=0) for k in METRIC_NAMES}
    swept = {xkey: [c[0] for c in combos], ykey: [c[1] for c in combos]}
    if len(seeds) > 1:
        swept["traffic.seed"] = [c[2] for c in combos]
    return made_result(metrics, swept)


@pytest.fixture
def drawn(monkeypatch):
    """The figures a plot function made, kept open instead of saved."""
    figs = []

    def keep(fig, out_dir, name):
        figs.append(fig)
        return []

    for module in (figures, sweep_figures):
        monkeypatch.setattr(module, "save_figure", keep)
    yield figs
    for fig in figs:
        figure_base.pyplot().close(fig)


def test_key_axes_take_the_unit_from_the_key():
    assert grids.key_axis("vehicle[0].tractive_torque_n_m") == ("tractive torque (N m)", 1.0)
    assert grids.key_axis("variant.variation_length_m") == ("variation length lambda (mm)", 1e3)
    assert grids.key_axis("vehicle.speed_km_h") == ("speed (km/h)", 1.0)
    assert grids.key_axis("variant.magnitude_hv") == ("hardness variation Delta (HV)", 1.0)
    assert grids.key_axis("wear.hardness_exponent") == ("hardness exponent", 1.0)


def test_torque_axis_in_newton_metres_and_plain_titles(drawn, tmp_path):
    result = swept_result(
        {
            "vehicle[0].tractive_torque_n_m": [-6000.0, -4000.0, -2000.0],
            "variant.variation_length_m": [0.01, 0.04, 0.07],
        }
    )
    figures.plot_contours(result, tmp_path)
    ax = drawn[0].axes[0]
    assert ax.get_xlabel() == "tractive torque (N m)" and ax.get_ylabel() == "variation length lambda (mm)"
    assert ax.get_xlim()[0] <= -6000.0 and ax.get_xlim()[1] >= -2000.0 and ax.get_xlim()[1] < 0.0
    assert ax.get_ylim()[0] <= 10.0 and ax.get_ylim()[1] >= 70.0
    colour_bars = sorted(a.get_ylabel() for a in drawn[0].axes if a.get_ylabel().startswith("max "))
    assert colour_bars == ["max gradient (mrad)", "max vertical deviation (mm)"]
    titles = [a.get_title() for a in drawn[0].axes if a.get_title()]
    assert titles == ["after 2 MGT"] * 2
    figures.plot_life(result, tmp_path)
    life_titles = [a.get_title() for a in drawn[1].axes if a.get_title()]
    assert life_titles == ["life: MGT to the first limit broken"]


def test_monte_carlo_titles_name_their_statistic(drawn, tmp_path):
    result = swept_result(
        {"variant.magnitude_hv": [60.0, 140.0], "variant.variation_length_m": [0.01, 0.07]}, seeds=(0, 1, 2)
    )
    figures.plot_contours(result, tmp_path)
    titles = [a.get_title() for a in drawn[0].axes if a.get_title()]
    assert titles == (
        ["mean over the realisations after 2 MGT"] * 2
        + ["95th percentile over the realisations after 2 MGT"] * 2
        + ["5th percentile over the realisations after 2 MGT"] * 2
    )
    figures.plot_life(result, tmp_path)
    life_titles = [a.get_title() for a in drawn[1].axes if a.get_title()]
    assert life_titles == [
        "life: median over the realisations of the MGT to the first limit broken",
        "life: 5th percentile over the realisations of the MGT to the first limit broken",
    ]


def texts_of(fig):
    """Every text a figure shows (titles, axis and colour-bar labels, legends, tick labels), lower case."""
    return [t.get_text().lower() for t in fig.findobj(Text) if t.get_text()]


def legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def crossing_result(deviation_top_mm=0.3):
    """Two variants over six MGT steps: v0's deviation passes the 0.2 mm study limit first at step 3 and its
    gradient the 2.5 mrad limit first at step 4; v1 stays within both. ``deviation_top_mm`` is v0's last value."""
    deviation = np.array([[0.0, 0.0], [0.05, 0.01], [0.12, 0.02], [0.21, 0.03], [0.25, 0.04], [deviation_top_mm, 0.05]])
    gradient = np.array([[0.0, 0.0], [1.0, 0.2], [2.0, 0.4], [2.5, 0.6], [3.0, 0.8], [3.5, 1.0]])
    return made_result(
        {"vertical_deviation_mm": deviation, "max_gradient_mrad": gradient},
        flatness_limit_mm=0.2,
        gradient_limit_mrad=2.5,
    )


def with_weld_repair(result, variation_length_m, repair_length_m):
    """The result with every variant a weld repair of that lambda and repair length (the weld zone's)."""
    variants = tuple(
        dataclasses.replace(v, variation_length_m=variation_length_m, repair_length_m=repair_length_m)
        for v in result.config.variants
    )
    return dataclasses.replace(result, config=result.config.replace(variants=variants))


def gid_lines(ax, gid):
    return [line for line in ax.get_lines() if line.get_gid() == gid]


@pytest.mark.parametrize("weld_position_m, zone_mm", [(0.3, (-115.0, 115.0)), (0.05, (-50.0, 115.0))])
def test_profiles_zoom_on_the_weld_zone_at_a_few_labelled_mgt(drawn, tmp_path, weld_position_m, zone_mm):
    """lambda 50 mm and a 30 mm repair: the zone is 15 + 2 x 50 = 115 mm either side of the weld centre, cut at
    the section's start where the weld lies 50 mm from it; six of the eleven MGT, 0 and the last among them."""
    result = with_weld_repair(
        made_result({"vertical_deviation_mm": np.zeros((11, 1))}, weld_position_m=weld_position_m), 0.05, 0.03
    )
    figures.plot_profiles(result, tmp_path)
    zone_ax, hardness_ax, full_ax = drawn[0].axes
    x_mm = 1e3 * (result.x_m - weld_position_m)
    assert zone_ax.get_xlim() == hardness_ax.get_xlim() == pytest.approx(zone_mm)
    assert full_ax.get_xlim()[0] <= x_mm[0] and full_ax.get_xlim()[1] >= x_mm[-1]
    steps = [0, 2, 4, 6, 8, 10]
    for ax in (zone_ax, full_ax):
        assert ax.get_xlabel() == "position from the weld centre (mm)"
        lines = gid_lines(ax, figures.PROFILE_LINE)
        assert [line.get_label() for line in lines] == [f"{result.mgt[s]:g} MGT" for s in steps]
        for line, s in zip(lines, steps):
            np.testing.assert_allclose(line.get_xdata(), x_mm, atol=1e-9)
            np.testing.assert_array_equal(line.get_ydata(), figures.profile_heights_mm(result, 0)[s])
    inside = (x_mm >= zone_mm[0]) & (x_mm <= zone_mm[1])
    profiles = figures.profile_heights_mm(result, 0)[steps]
    seen = np.concatenate(
        [profiles[:, inside].ravel()] + [[np.interp(end, x_mm, p) for p in profiles] for end in zone_mm]
    )  # the lines within the zone
    bottom, top = zone_ax.get_ylim()
    assert bottom <= seen.min() and seen.max() <= top and top - bottom < 1.2 * np.ptp(seen)  # zoomed in y too
    (hardness,) = hardness_ax.get_lines()
    assert hardness_ax.get_ylabel() == "hardness (HV)" and hardness.get_label() == "hardness (HV)"
    np.testing.assert_array_equal(hardness.get_ydata(), result.hardness_hv[0])
    assert not gid_lines(hardness_ax, figures.PROFILE_LINE) and not hardness_ax.get_legend()
    (legend,) = drawn[0].legends
    assert [t.get_text() for t in legend.get_texts()] == [f"{result.mgt[s]:g} MGT" for s in steps] + ["weld zone"]


def bands_of(ax):
    return [c for c in ax.collections if c.get_gid() == figures.BAND]


def band_edges(band, x):
    """(low, high) of a fill_between band at each x."""
    vertices = band.get_paths()[0].vertices
    edges = [vertices[np.isclose(vertices[:, 0], xi), 1] for xi in x]
    return np.array([e.min() for e in edges]), np.array([e.max() for e in edges])


def test_realisations_are_drawn_as_their_median_and_percentile_bands(drawn, tmp_path):
    """Five Monte Carlo seeds at each of four points: four rows of profiles and four curves a metric, each the
    median over the point's five variants with its 5-95 % and 25-75 % bands, not a panel or curve a seed."""
    result = swept_result(
        {"variant.magnitude_hv": [60.0, 140.0], "variant.variation_length_m": [0.01, 0.07]}, seeds=(0, 1, 2, 3, 4)
    )
    result.profiles_m = result.profiles_m * np.linspace(0.5, 1.5, 20)[None, :, None]  # the seeds wear apart
    groups = figures.point_groups(result)
    assert [members for _, members in groups] == [list(range(5 * p, 5 * p + 5)) for p in range(4)]
    figures.plot_profiles(result, tmp_path)
    axes = drawn[0].axes
    assert len(axes) == 3 * len(groups)
    x_mm = figures.x_from_weld_mm(result)
    for (name, members), zone_ax in zip(groups, axes[::3]):
        assert zone_ax.get_title(loc="left") == f"{name} (the median of 5 realisations)"
        last = np.stack([figures.profile_heights_mm(result, v)[-1] for v in members])
        np.testing.assert_allclose(gid_lines(zone_ax, figures.PROFILE_LINE)[-1].get_ydata(), np.median(last, axis=0))
        for band, (low, high) in zip(bands_of(zone_ax), ((5, 95), (25, 75))):
            edges = band_edges(band, x_mm)
            np.testing.assert_allclose(edges, np.percentile(last, [low, high], axis=0), atol=1e-12)
    figures.plot_metrics(result, tmp_path)
    over = exceedance_mgt(result)
    for ax, metric, limit in zip(
        drawn[1].axes[:2], ("vertical_deviation_mm", "max_gradient_mrad"), ("flatness", "gradient")
    ):
        curves = gid_lines(ax, figures.METRIC_LINE)
        assert [c.get_label() for c in curves] == [name for name, _ in groups]
        assert len(bands_of(ax)) == 2 * len(groups)
        for curve, (_, members) in zip(curves, groups):
            np.testing.assert_array_equal(curve.get_ydata(), np.median(result.metrics[metric][:, members], axis=1))
        markers = gid_lines(ax, figures.FIRST_OVER)
        expected = [quantile(over[limit][members], 0.5) for _, members in groups]
        assert [m.get_xdata()[0] for m in markers] == [e for e in expected if np.isfinite(e)]
    assert "first over the limit (the median over the realisations)" in legend_texts(drawn[1].axes[0])


def test_calibration_draws_are_no_contour_axis(drawn, tmp_path):
    """A sweep over lambda with a calibration's parameter draws: one swept key, so no contours, and the profiles
    and metrics are drawn per lambda over its draws."""
    result = made_result(
        {"vertical_deviation_mm": np.arange(12.0).reshape(3, 4)},
        swept={"variant.variation_length_m": [0.01, 0.01, 0.07, 0.07], "calibration.draw": [0, 1, 0, 1]},
    )
    assert figures.numeric_sweep_axes(result) is None
    assert figures.plot_contours(result, tmp_path) == [] and figures.plot_life(result, tmp_path) == []
    assert figures.point_groups(result) == [("variation_length_m=0.01", [0, 1]), ("variation_length_m=0.07", [2, 3])]
    seeds_only = made_result({"vertical_deviation_mm": np.zeros((2, 3))}, swept={"traffic.seed": [1, 2, 3]})
    seeds_only = dataclasses.replace(
        seeds_only,
        config=seeds_only.config.replace(
            variants=tuple(
                dataclasses.replace(v, name=f"weld_repair__seed={i + 1}")
                for i, v in enumerate(seeds_only.config.variants)
            )
        ),
    )
    assert figures.point_groups(seeds_only) == [("weld_repair", [0, 1, 2])]  # the median of every seed, not seed 1
    figures.plot_metrics(result, tmp_path)
    np.testing.assert_array_equal(
        [c.get_ydata() for c in gid_lines(drawn[0].axes[0], figures.METRIC_LINE)], [[0.5, 4.5, 8.5], [2.5, 6.5, 10.5]]
    )


def weld_row(result, v):
    """The assessment row plot_weld reads for variant v: a traverse of +-100 mm and the first MGT over each limit."""
    over = exceedance_mgt(result)
    return {
        "traverse_from_mm": "-100",
        "traverse_to_mm": "100",
        "limiting_metric": "flatness",
        "limiting_x_mm": "",
        **{f"first_mgt_over_{k}_limit": "never" if np.isinf(over[k][v]) else f"{over[k][v]:g}" for k in over},
    }


def test_the_weld_figure_is_from_the_weld_centre_and_marks_the_first_mgt_over_each_limit(drawn, tmp_path):
    result = crossing_result()
    figures.plot_weld(result, 0, weld_row(result, 0), tmp_path)
    hardness_ax, profile_ax, limits_ax = drawn[0].axes[:3]
    assert hardness_ax.get_xlabel() == profile_ax.get_xlabel() == "position from the weld centre (mm)"
    np.testing.assert_allclose(hardness_ax.get_lines()[0].get_xdata(), 1e3 * (result.x_m - 0.5), atol=1e-9)
    assert "hardness (HV)" in legend_texts(hardness_ax)
    markers = [line for line in limits_ax.get_lines() if line.get_gid() == figures.FIRST_OVER]
    assert [(m.get_xdata()[0], m.get_ydata()[0]) for m in markers] == [(3.0, 0.21 / 0.2), (4.0, 3.0 / 2.5)]
    assert "first over the limit" in legend_texts(limits_ax)


def limit_labels(ax):
    return [t for t in ax.texts if t.get_gid() == figures.LIMIT_LABEL]


@pytest.mark.parametrize("deviation_top_mm", [0.3, 4.0])
def test_limit_labels_stay_inside_their_axes_apart_and_clear_of_the_legend(drawn, tmp_path, deviation_top_mm):
    """At 4 mm the three classes (0.1, 0.15 and 0.2 mm) lie within a line of text of each other."""
    figures.plot_metrics(crossing_result(deviation_top_mm), tmp_path)
    fig = drawn[0]
    fig.canvas.draw()
    a1, a2 = fig.axes
    for ax, expected in (
        (a1, {0.1: "EN 14730-2 0.1 mm", 0.15: "EN 14730-2 0.15 mm", 0.2: "study limit 0.2 mm"}),
        (a2, {2.5: "gradient limit 2.5 mrad"}),
    ):
        labels = limit_labels(ax)
        assert {t.get_position()[1]: t.get_text() for t in labels} == expected
        assert {line.get_ydata()[0] for line in ax.get_lines() if line.get_linestyle() in ("--", ":")} == set(expected)
        boxes = [t.get_window_extent() for t in labels]
        for box in boxes:
            assert ax.bbox.x0 <= box.x0 and box.x1 <= ax.bbox.x1 and ax.bbox.y0 <= box.y0 and box.y1 <= ax.bbox.y1
        assert not any(a.overlaps(b) for a, b in itertools.combinations(boxes, 2))
        legend = ax.get_legend().get_window_extent()
        assert not legend.overlaps(ax.bbox)  # the legend is outside the axes, so it covers no line
    study_y = a1.transData.transform((0.0, 0.2))[1]
    assert not a1.get_legend().get_window_extent().y0 <= study_y <= a1.get_legend().get_window_extent().y1


def test_the_first_mgt_over_each_limit_is_marked(drawn, tmp_path):
    result = crossing_result()
    figures.plot_metrics(result, tmp_path)
    over = exceedance_mgt(result)
    assert over["flatness"][0] == 3.0 and over["gradient"][0] == 4.0  # the steps the made-up metrics cross at
    assert np.isinf(over["flatness"][1]) and np.isinf(over["gradient"][1])
    for ax, metric, limit in zip(
        drawn[0].axes[:2], ("vertical_deviation_mm", "max_gradient_mrad"), ("flatness", "gradient")
    ):
        markers = [line for line in ax.get_lines() if line.get_gid() == figures.FIRST_OVER]
        assert len(markers) == 1  # v1 never goes over
        step = int(over[limit][0])
        assert (markers[0].get_xdata()[0], markers[0].get_ydata()[0]) == (
            result.mgt[step],
            result.metrics[metric][step, 0],
        )
        assert markers[0].get_markeredgecolor() == ax.get_lines()[0].get_color()  # v0's own colour
        assert "first over the limit" in legend_texts(ax)


def life_result(seeds=(0,)):
    """lambda x Delta on a 3 x 3 grid, four MGT steps: at Delta = 60 HV nothing breaks a limit; above it the
    deviation passes 0.2 mm at step 3, or (lambda = 10 mm) at step 1."""
    lengths, magnitudes = (0.01, 0.04, 0.07), (60.0, 100.0, 140.0)
    combos = list(itertools.product(lengths, magnitudes, seeds))
    deviation = np.zeros((4, len(combos)))
    for v, (length, magnitude, _) in enumerate(combos):
        if magnitude > 60.0:
            deviation[1 if length == 0.01 else 3 :, v] = 0.3
    swept = {"variant.variation_length_m": [c[0] for c in combos], "variant.magnitude_hv": [c[1] for c in combos]}
    if len(seeds) > 1:
        swept["traffic.seed"] = [c[2] for c in combos]
    return made_result({"vertical_deviation_mm": deviation}, swept, flatness_limit_mm=0.2, gradient_limit_mrad=1e3)


def test_what_lasts_the_whole_study_has_its_own_colour_and_legend_entry(drawn, tmp_path):
    figures.plot_life(life_result(), tmp_path)
    ax = drawn[0].axes[0]
    beyond = colors.to_rgba(sweep_figures.BEYOND_COLOUR)
    viridis = cm.viridis(np.linspace(0.0, 1.0, 256))
    assert np.min(np.abs(viridis - beyond).sum(axis=1)) > 0.1  # in no band of the colour map
    (filled,) = [c for c in ax.collections if isinstance(c, ContourSet) and c.filled]
    bands = filled.get_facecolor()
    np.testing.assert_array_equal(bands[-1], beyond)
    assert not any(np.array_equal(band, beyond) for band in bands[:-1])
    assert filled.levels[-2] == 3.0  # the top life band ends at the study's end, then the lasting band
    lasting = [c for c in ax.collections if c.get_label().startswith("within")]
    assert [c.get_label() for c in lasting] == ["within every limit for the whole 3 MGT"]
    np.testing.assert_array_equal(lasting[0].get_facecolor()[0], beyond)
    # the lasting points are the three at Delta = 60 HV, lambda 10, 40 and 70 mm
    assert sorted(map(tuple, lasting[0].get_offsets().tolist())) == [(10.0, 60.0), (40.0, 60.0), (70.0, 60.0)]
    assert legend_texts(ax) == ["within every limit for the whole 3 MGT"]


def test_no_statistic_is_named_without_monte_carlo(drawn, tmp_path):
    result = life_result()
    for plot in (figures.plot_profiles, figures.plot_metrics, figures.plot_contours, figures.plot_life):
        plot(result, tmp_path)
    figures.plot_weld(result, 4, weld_row(result, 4), tmp_path)
    for fig in drawn:
        words = {w for text in texts_of(fig) for w in text.replace(":", " ").split()}
        assert not words & {"mean", "median", "average", "percentile"}, texts_of(fig)
    figures.plot_life(life_result(seeds=(0, 1, 2)), tmp_path)
    assert any("median over the realisations" in text for text in texts_of(drawn[-1]))


def test_each_crossing_is_marked_with_its_mgt_written_beside_it(drawn, tmp_path):
    """v0's deviation first passes the 0.2 mm limit at 3 MGT and its gradient 2.5 mrad at 4 MGT: each marker has
    that MGT written at it, in v0's colour; v1 never crosses."""
    result = crossing_result()
    figures.plot_metrics(result, tmp_path)
    for ax, mgt in zip(drawn[0].axes[:2], (3.0, 4.0)):
        (marker,) = gid_lines(ax, figures.FIRST_OVER)
        (written,) = [t for t in ax.texts if t.get_gid() == figures.FIRST_OVER_MGT]
        assert written.get_text() == f"{mgt:g} MGT" and written.xy == (marker.get_xdata()[0], marker.get_ydata()[0])
        assert written.get_color() == marker.get_markeredgecolor()


def qi_captions(fig):
    return [t for t in fig.findobj(Text) if "QI, the quality index" in t.get_text()]


def test_qi_is_explained_once_where_a_figure_names_it(drawn, tmp_path):
    """With the gradient limit of the line speed (study.gradient_limit_mrad = 0) metrics.png labels its limit
    QI = 1 and says once, under its axes, what QI is; with a fixed gradient limit it names no QI and says nothing.
    contours.png's QI = 1 line gets the same one line."""
    by_speed = made_result({"max_gradient_mrad": np.array([[0.0, 0.0], [1.0, 3.0]])}, gradient_limit_mrad=0.0)
    figures.plot_metrics(by_speed, tmp_path)
    (caption,) = qi_captions(drawn[0])
    assert caption is drawn[0]._supxlabel and "over the gradient limit at the line speed" in caption.get_text()
    assert any(t.get_text().startswith("QI = 1: ") for t in limit_labels(drawn[0].axes[1]))
    figures.plot_metrics(crossing_result(), tmp_path)
    assert not qi_captions(drawn[1]) and not any("QI" in text for text in texts_of(drawn[1]))
    result = swept_result(
        {"variant.magnitude_hv": [60.0, 100.0, 140.0], "variant.variation_length_m": [0.01, 0.04, 0.07]}
    )
    result.metrics["max_gradient_mrad"][-1] *= 2.5 / np.median(result.metrics["max_gradient_mrad"][-1])
    result = dataclasses.replace(
        result, config=result.config.replace(study=dataclasses.replace(result.config.study, gradient_limit_mrad=2.5))
    )
    figures.plot_contours(result, tmp_path)
    assert len(qi_captions(drawn[2])) == 1
    assert "QI = 1" in [t.get_text() for ax in drawn[2].axes for t in ax.texts]


def contour_labels(fig):
    return [(ax, t) for ax in fig.axes for c in ax.collections if isinstance(c, ContourSet) for t in c.labelTexts]


@pytest.mark.parametrize("plot", ["contours", "life"])
def test_contour_labels_stay_inside_their_axes(drawn, tmp_path, plot):
    """Every contour label of a two-key sweep's figures, drawn, lies within its axes: none is cut off by an edge;
    each level is labelled once."""
    if plot == "contours":
        result = swept_result(
            {
                "vehicle[0].tractive_torque_n_m": [-6000.0, -4000.0, -2000.0],
                "variant.variation_length_m": [0.01, 0.04, 0.07],
            }
        )
        figures.plot_contours(result, tmp_path)
    else:
        figures.plot_life(life_result(), tmp_path)
    fig = drawn[0]
    fig.canvas.draw()
    labels = contour_labels(fig)
    assert labels
    for ax, label in labels:
        box = label.get_window_extent()
        assert ax.bbox.x0 <= box.x0 and box.x1 <= ax.bbox.x1 and ax.bbox.y0 <= box.y0 and box.y1 <= ax.bbox.y1, (
            label.get_text()
        )
    for ax in fig.axes:
        for c in ax.collections:
            if isinstance(c, ContourSet) and not c.filled:
                texts = [t.get_text() for t in c.labelTexts]
                assert len(texts) == len(set(texts))  # each level once


def readme_output_list():
    """The README's paragraph on what `run` writes, on one line."""
    from pathlib import Path

    text = (Path(__file__).parent.parent / "README.md").read_text(encoding="utf-8")
    return " ".join(text.split("What `run` writes into `--out`:", 1)[1].split("\n\n", 1)[0].split())


def named(text):
    import re

    return set(re.findall(r"`([\w.]+\.(?:png|csv|npz|toml))`", text))


def test_the_readme_lists_what_a_run_writes(tmp_path, monkeypatch):
    """Every table and figure a run writes is in the README's list (each figure also as PDF), the contours and the
    life only under 'for a sweep over two numeric keys', as only such a sweep writes them. (The figures are built
    but not drawn: the names are save_figure's.)"""

    def names_only(fig, out_dir, name):
        figure_base.pyplot().close(fig)
        return [out_dir / f"{name}.png", out_dir / f"{name}.pdf"]

    for module in (figures, sweep_figures):
        monkeypatch.setattr(module, "save_figure", names_only)
    listed = readme_output_list()
    before, two_keys = listed.split("for a sweep over two numeric keys", 1)
    two_keys = two_keys.split(";", 1)[0]
    plain = {p.name for p in figures.plot_all(crossing_result(), tmp_path / "plain")}
    two_by_two = swept_result({"variant.magnitude_hv": [60.0, 140.0], "variant.variation_length_m": [0.01, 0.07]})
    swept = {p.name for p in figures.plot_all(two_by_two, tmp_path / "swept")}
    assert {n for n in plain if not n.endswith(".pdf")} <= named(before)
    assert all(n.replace(".pdf", ".png") in plain for n in plain if n.endswith(".pdf"))
    assert swept - plain == {"contours.png", "contours.pdf", "life.png", "life.pdf"}
    assert named(two_keys) == {"contours.png", "life.png"} and not named(before) & named(two_keys)
