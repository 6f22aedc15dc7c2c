"""A traverse read back as the paper's lambda/Delta weld repair: the fit inverts physics.profiles'
weld_repair_hardness to its search grid (0.1 mm), and on the synthetic surveys of studies/welds (HV10 every 2 mm
with a 4 HV scatter) it finds the repairs they were drawn from, its residual the scatter."""

from pathlib import Path

import numpy as np
import pytest

from diffwear_ti.physics.hardness_fit import FINE_STEP_M, fit_weld_repair
from diffwear_ti.physics.profiles import read_profile_points, weld_repair_hardness

WELDS = Path(__file__).resolve().parents[1] / "studies" / "welds"


@pytest.mark.parametrize(
    "before, after, delta_hv, repair_m, weld_hv, spacing_m, on_grid",
    [
        (0.045, 0.045, 120.0, 0.03, 240.0, 2e-3, True),  # aluminothermic, weld metal softer
        (0.01537, 0.01537, 60.0, 0.02, None, 1e-3, False),  # flash butt, off the search grid
        (0.030, 0.0617, 120.0, 0.025, 250.0, 2e-4, True),  # asymmetric, dense
        (0.080, 0.070, 90.0, 0.05, 300.0, 5e-3, True),  # wide, weld metal harder
    ],
)
def test_noise_free_repairs_are_recovered(before, after, delta_hv, repair_m, weld_hv, spacing_m, on_grid):
    x = np.arange(-0.15, 0.15 + 1e-12, spacing_m)
    h = np.where(
        x < 0,
        weld_repair_hardness(x, 274.0, before, delta_hv, 0.0, repair_m, weld_hv=weld_hv),
        weld_repair_hardness(x, 274.0, after, delta_hv, 0.0, repair_m, weld_hv=weld_hv),
    )
    fit = fit_weld_repair(x, h)
    for side, length in ((fit.before, before), (fit.after, after)):
        assert abs(side.variation_length_m - length) <= FINE_STEP_M  # the search's resolution
        assert abs(side.parent_hv - 274.0) < 2.0 and abs(side.magnitude_hv - delta_hv) < 0.02 * delta_hv
    assert fit.variation_length_m == max(fit.before.variation_length_m, fit.after.variation_length_m)
    assert abs(fit.repair_length_m - repair_m) <= 2 * FINE_STEP_M + spacing_m
    if on_grid:  # the repair is a point of the search grid: the fit is the model itself
        assert fit.rms_hv < 1e-9


@pytest.mark.parametrize(
    "name, before_m, after_m, delta_hv, repair_m",
    [
        ("weld_A", 0.015, 0.015, 60.0, 0.02),
        ("weld_B", 0.045, 0.045, 120.0, 0.03),
        ("weld_C", 0.030, 0.060, 120.0, 0.03),
    ],
)
def test_the_synthetic_surveys_give_the_repairs_they_were_drawn_from(name, before_m, after_m, delta_hv, repair_m):
    """studies/welds/make_traverses.py draws each from a known repair with a 4 HV scatter: lambda within 2 mm,
    Delta within 8 HV (the scatter over the few readings of a heat-affected zone), the residual the scatter."""
    x, h = read_profile_points(WELDS / f"{name}.csv", column_scale=1.0, value_name="hardness_hv")
    fit = fit_weld_repair(x, h)
    assert abs(fit.before.variation_length_m - before_m) <= 2e-3 and abs(fit.after.variation_length_m - after_m) <= 2e-3
    assert abs(fit.magnitude_hv - delta_hv) <= 8.0 and abs(fit.repair_length_m - repair_m) <= 2e-3
    assert 3.0 < fit.rms_hv < 5.0


def test_one_side_unmeasured_is_refused():
    x = np.linspace(0.0, 0.1, 51)
    with pytest.raises(ValueError, match="each side"):
        fit_weld_repair(x, np.full(x.size, 274.0))
