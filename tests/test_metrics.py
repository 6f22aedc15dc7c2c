import numpy as np
import pytest

from diffwear_ti.physics import metrics, profiles

DX = 1e-4
X = np.arange(0.0, 1.0 + DX / 2, DX)


def test_straight_ramp():
    z = 2.5e-3 * X + 1e-3
    assert metrics.dutch_gradient_mrad(z, DX) == pytest.approx(2.5, rel=1e-9)
    assert metrics.vertical_deviation_mm(z, DX) == pytest.approx(0.0, abs=1e-12)
    assert metrics.versine_mm(z, DX) == pytest.approx(0.0, abs=1e-12)
    assert metrics.ramp_angle_change_mrad(z, DX) == pytest.approx(0.0, abs=1e-9)


def test_cosine_bump():
    h, length = 1e-4, 0.2
    z = profiles.cosine_irregularity(X, 0.5, length, h) + 3e-4 * X  # with a trend to remove
    assert metrics.vertical_deviation_mm(z - 3e-4 * X, DX) == pytest.approx(0.1, rel=1e-6)
    assert metrics.versine_mm(profiles.cosine_irregularity(X, 0.5, length, h), DX) == pytest.approx(0.1, rel=1e-6)
    # analytic max gradient pi h / L, reduced by the 25 mm average and the 5 mm difference
    k = 2 * np.pi / length
    step = metrics.DUTCH_SAMPLE_M
    average = np.sin(5 * k * step / 2) / (5 * np.sin(k * step / 2))
    difference = np.sin(k * step / 2) / (k * step / 2)
    expected = 1e3 * np.pi * h / length * average * difference
    z0 = profiles.cosine_irregularity(X, 0.5, length, h)
    assert metrics.dutch_gradient_mrad(z0, DX) == pytest.approx(expected, rel=5e-3)


def test_vertical_deviation_removes_trend_in_a_window():
    z = profiles.cosine_irregularity(X, 0.5, 0.2, 1e-4) + 1e-3 * X
    assert metrics.vertical_deviation_mm(z, DX, window_start_m=0.0, window_length_m=1.0) < 0.12
    assert metrics.vertical_deviation_mm(z - 1e-3 * X, DX, window_start_m=0.3, window_length_m=0.4) == pytest.approx(
        0.1, rel=1e-6
    )


def test_ramp_angle_change_of_a_kink():
    z = np.where(X < 0.5, 0.0, 4e-3 * (X - 0.5))
    assert metrics.ramp_angle_change_mrad(z, DX) == pytest.approx(4.0, rel=1e-6)


def test_quality_index():
    assert metrics.dutch_gradient_limit_mrad(140.0) == pytest.approx(1.8)
    assert metrics.dutch_gradient_limit_mrad(90.0) == pytest.approx(2.5)
    z = 0.9e-3 * X
    assert metrics.dutch_quality_index(z, DX, 140.0) == pytest.approx(0.5, rel=1e-9)
    out = metrics.surface_quality(z, DX, 140.0)
    assert set(out) == {
        "vertical_deviation_mm",
        "versine_mm",
        "max_gradient_mrad",
        "ramp_angle_change_mrad",
        "quality_index",
    }


def test_worst_positions_where_the_profile_says():
    """A V-shaped dip (two straight flanks meeting at x = 0.40 m) on a flat 1 m profile: the deviation is set at
    the V's bottom, the ramp change at the bottom too (the flanks' kink, exact on the grid); a half-cosine step
    whose slope peaks at x = 0.70 m sets the Dutch gradient there (within the 5 mm sampling)."""
    from diffwear_ti.physics.metrics import worst_position_m

    dx = 0.001
    x = dx * np.arange(1001)
    v = -1e-4 * np.clip(1 - np.abs(x - 0.40) / 0.05, 0, None)
    assert worst_position_m("vertical_deviation_mm", v, dx) == pytest.approx(0.40, abs=dx)
    assert worst_position_m("ramp_angle_change_mrad", v, dx) == pytest.approx(0.40, abs=dx)
    step = -5e-5 * (1 - np.cos(np.pi * np.clip((x - 0.65) / 0.10, 0, 1)))
    assert worst_position_m("max_gradient_mrad", step, dx) == pytest.approx(0.70, abs=0.005)
