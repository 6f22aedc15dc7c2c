"""Each bound of the model's validity is written once (config.bounds) and read by the config's checks, the checks
before a run and the engine's own: the predicates at their edges, NaN included."""

import numpy as np

from diffwear_ti.config import bounds


def test_wheel_load_bound_at_its_edges():
    inside = bounds.beyond_wheel_load([1.0, bounds.MAX_WHEEL_LOAD_N])
    outside = bounds.beyond_wheel_load([0.0, -1.0, np.nextafter(bounds.MAX_WHEEL_LOAD_N, np.inf), np.nan])
    assert not inside.any() and outside.all()


def test_friction_bound_at_its_edges():
    assert not bounds.beyond_friction_tables([1e-9, bounds.FRICTION_COEFFICIENT_MAX]).any()
    assert bounds.beyond_friction_tables([0.0, bounds.FRICTION_COEFFICIENT_MAX + 1e-12, np.nan]).all()


def test_modal_cutoff_bound_is_twenty_times_the_sleeper_passing_frequency():
    spacing, cutoff = 0.65, 5000.0
    edge = cutoff * spacing / bounds.SLEEPER_PASSING_CUTOFF_FACTOR  # 162.5 m/s: 250 Hz passing, 5 kHz modes
    assert not bounds.beyond_modal_cutoff([1.0, edge], spacing, cutoff).any()
    assert bounds.beyond_modal_cutoff([np.nextafter(edge, np.inf), np.nan], spacing, cutoff).all()


def test_a_passage_breaks_the_first_bound_in_one_order_with_one_reason():
    """The checks before a run and the engine's refusals word a broken bound from one place: friction first,
    then the wheel load, then the speed; each reason names its range."""
    track = {"sleeper_spacing_m": 0.65, "cutoff_hz": 5000.0}
    assert bounds.passage_out_of_bounds([1e5, 2e5], [50.0, 60.0], [0.3, 0.4], **track) is None
    quantity, reason = bounds.passage_out_of_bounds(1e5, 50.0, [0.3, 0.9], **track)
    assert quantity == "friction_coefficient" and f"{bounds.FRICTION_COEFFICIENT_MAX:g}]" in reason
    quantity, reason = bounds.passage_out_of_bounds([1e5, 4e5], 500.0, 0.3, **track)
    assert quantity == "static_wheel_load" and "300] kN" in reason
    quantity, reason = bounds.passage_out_of_bounds(1e5, 500.0, 0.3, **track)
    assert quantity == "speed" and "1/20 of the 5000 Hz" in reason
