"""studies/time_step_convergence.py's own arithmetic: Richardson's observed order from three steps (the study itself
runs the weld study three times, so it is a study, not a test)."""

import pytest
from study_script import load_study_script


def load_script():
    return load_study_script("time_step_convergence")


@pytest.mark.parametrize("order", [1.0, 1.5, 2.0])
def test_the_observed_order_of_a_power_law_is_its_exponent(order):
    """g(h) = g0 + c h^p at 2h, h and h/2: the order read is p (to rounding)."""
    study = load_script()
    h, g0 = 2e-5, 2.5
    c = 0.05 * g0 / h**order  # 5 % at h: well above rounding
    values = [g0 + c * (step**order) for step in (2 * h, h, 0.5 * h)]
    assert study.observed_order(*values) == pytest.approx(order, abs=1e-6)


def test_no_order_is_read_from_rounding_or_from_differences_that_change_sign():
    study = load_script()
    assert study.observed_order(1.0 + 1e-9, 1.0 + 1e-10, 1.0) is None  # below READABLE_DIFFERENCE
    assert study.observed_order(1.02, 0.99, 1.0) is None  # g(2h) - g(h) and g(h) - g(h/2) of opposite signs
    assert study.relative_pct(1.02, 1.0) == pytest.approx(2.0)
