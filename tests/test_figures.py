"""The figures say what they show, read back through matplotlib's objects: axes in the swept keys' own units
(a torque in N m is not a length), colour bars named once with their unit, and no statistic named where there
is none (a deterministic run has no mean or median)."""

import itertools

import numpy as np
import pytest

from diffwear_ti import Variant, preset
from diffwear_ti.report import figures
from diffwear_ti.results.result import StudyResult
from diffwear_ti.results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES


def swept_result(swept_values, seeds=(0,)):
    """A result over the product of two swept keys (and Monte Carlo seeds), its metrics made up: no engine."""
    (xkey, xs), (ykey, ys) = swept_values.items()
    combos = list(itertools.product(xs, ys, seeds))
    config = preset().replace(variants=tuple(Variant(name=f"v{i}") for i in range(len(combos))))
    rng = np.random.default_rng(1)
    n_steps, n = 3, len(combos)
    metrics = {k: np.cumsum(rng.uniform(0.0, 0.1, (n_steps, n)), axis=0) for k in METRIC_NAMES}
    diagnostics = {k: np.zeros((n_steps - 1, n)) for k in DIAGNOSTIC_NAMES}
    swept = {xkey: [c[0] for c in combos], ykey: [c[1] for c in combos]}
    if len(seeds) > 1:
        swept["traffic.seed"] = [c[2] for c in combos]
    x = np.linspace(0.0, 1.0, 11)
    return StudyResult(config=config, x_m=x, hardness_hv=np.full((n, x.size), 274.0),
                       initial_profile_m=np.zeros((n, x.size)), mgt=np.arange(n_steps, dtype=float),
                       profiles_m=np.zeros((n_steps, n, x.size)), wear_m=np.zeros((n_steps - 1, n, x.size)),
                       metrics=metrics, diagnostics=diagnostics, swept=swept)


@pytest.fixture
def drawn(monkeypatch):
    """The figures a plot function made, kept open instead of saved."""
    figs = []

    def keep(fig, out_dir, name):
        figs.append(fig)
        return []

    monkeypatch.setattr(figures, "_save", keep)
    yield figs
    for fig in figs:
        figures._pyplot().close(fig)


def test_key_axes_take_the_unit_from_the_key():
    assert figures.key_axis("vehicle[0].tractive_torque_n_m") == ("tractive torque (N m)", 1.0)
    assert figures.key_axis("variant.variation_length_m") == ("variation length lambda (mm)", 1e3)
    assert figures.key_axis("vehicle.speed_km_h") == ("speed (km/h)", 1.0)
    assert figures.key_axis("variant.magnitude_hv") == ("hardness variation Delta (HV)", 1.0)
    assert figures.key_axis("wear.hardness_exponent") == ("hardness exponent", 1.0)


def test_torque_axis_in_newton_metres_and_plain_titles(drawn, tmp_path):
    result = swept_result({"vehicle[0].tractive_torque_n_m": [-6000.0, -4000.0, -2000.0],
                           "variant.variation_length_m": [0.01, 0.04, 0.07]})
    figures.plot_contours(result, tmp_path)
    ax = drawn[0].axes[0]
    assert ax.get_xlabel() == "tractive torque (N m)" and ax.get_ylabel() == "variation length lambda (mm)"
    assert ax.get_xlim()[0] <= -6000.0 and ax.get_xlim()[1] >= -2000.0 and ax.get_xlim()[1] < 0.0
    assert ax.get_ylim()[0] <= 10.0 <= 70.0 <= ax.get_ylim()[1]
    colour_bars = sorted(a.get_ylabel() for a in drawn[0].axes if a.get_ylabel().startswith("max "))
    assert colour_bars == ["max gradient (mrad)", "max vertical deviation (mm)"]
    titles = [a.get_title() for a in drawn[0].axes if a.get_title()]
    assert titles == ["after 2 MGT"] * 2
    figures.plot_life(result, tmp_path)
    life_titles = [a.get_title() for a in drawn[1].axes if a.get_title()]
    assert life_titles == ["life: MGT to the first limit broken"]


def test_monte_carlo_titles_name_their_statistic(drawn, tmp_path):
    result = swept_result({"variant.magnitude_hv": [60.0, 140.0], "variant.variation_length_m": [0.01, 0.07]},
                          seeds=(0, 1, 2))
    figures.plot_contours(result, tmp_path)
    titles = [a.get_title() for a in drawn[0].axes if a.get_title()]
    assert titles == (["mean over the realisations after 2 MGT"] * 2 + ["95th percentile over the realisations "
                      "after 2 MGT"] * 2 + ["5th percentile over the realisations after 2 MGT"] * 2)
    figures.plot_life(result, tmp_path)
    life_titles = [a.get_title() for a in drawn[1].axes if a.get_title()]
    assert life_titles == ["life: median over the realisations of the MGT to the first limit broken",
                           "life: 5th percentile over the realisations of the MGT to the first limit broken"]
