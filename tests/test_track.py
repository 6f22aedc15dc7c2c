"""The finite-element track against closed forms, and its modal reduction against the full model."""

import numpy as np
import pytest

from diffwear_ti.engine.beam import deflection_shape
from diffwear_ti.engine.track import TrackModel, pinned_pinned_frequency_hz, winkler_deflection_m

P = 98.1e3


@pytest.fixture(scope="module")
def track(paper):
    return TrackModel(paper.rail, paper.track, paper.numerics)


def peaks(freq, mag):
    return [freq[i] for i in range(1, len(freq) - 1) if mag[i] > mag[i - 1] and mag[i] > mag[i + 1]]


def test_static_deflection_near_winkler(track, paper):
    winkler = winkler_deflection_m(P, paper.rail.bending_stiffness_n_m2, track.foundation_modulus_n_m2())
    assert winkler == pytest.approx(0.86e-3, rel=0.005)
    mid = track.rail_deflection(track.static_deflection(track.mid_span_m(), P), track.mid_span_m())
    above = track.rail_deflection(track.static_deflection(track.above_sleeper_m(), P), track.above_sleeper_m())
    for w in (mid, above):
        assert abs(w - 0.86e-3) / 0.86e-3 < 0.10
    assert mid > above  # discrete supports add a little at mid-span


def test_modal_static_with_residual_equals_full_model(track):
    basis = track.modes()
    residual = track.residual_compliance_blocks(basis)
    for x in (track.mid_span_m(), track.above_sleeper_m(), track.mid_span_m() + 0.1):
        full = track.rail_deflection(track.static_deflection(x, P), x)
        e, s = track.element_at(x)
        n = deflection_shape(s, track.element_length_m)
        modal = basis.deflection(x, basis.static_state(x, P))
        assert abs(modal - full) / full < 0.01  # the truncated modes alone miss < 1 %
        assert modal + n @ residual[e] @ n * P == pytest.approx(full, rel=1e-9)


def test_receptance_peaks(track, paper):
    freq = np.geomspace(20.0, 2000.0, 600)  # 0.8 % steps
    basis = track.modes()
    pp_analytic = pinned_pinned_frequency_hz(
        paper.rail.bending_stiffness_n_m2, paper.rail.mass_per_length_kg_m, paper.track.sleeper_spacing_m
    )
    assert pp_analytic == pytest.approx(1.2e3, rel=0.03)
    for x in (track.mid_span_m(), track.above_sleeper_m()):
        direct = np.abs(track.receptance(x, freq))
        modal = np.abs(basis.receptance(x, freq, track.residual_compliance_at(basis, x)))
        pk_direct, pk_modal = peaks(freq, direct), peaks(freq, modal)
        assert len(pk_direct) == len(pk_modal) >= 2
        for a, b in zip(pk_direct, pk_modal):
            assert abs(a - b) / a < 0.03
        # the full-track resonance (rail and sleepers on the ballast) lies below 150 Hz
        assert pk_direct[0] < 150.0
        # with the residual flexibility the modal model's magnitude is within 1 % up to 2 kHz
        assert np.max(np.abs(modal - direct) / direct) < 0.01
    mid = np.abs(track.receptance(track.mid_span_m(), freq))
    pp = peaks(freq, mid)[-1]
    assert abs(pp - pp_analytic) / pp_analytic < 0.03  # pinned-pinned peak at mid-span
    above = np.abs(track.receptance(track.above_sleeper_m(), freq))
    i = np.argmin(np.abs(freq - pp_analytic))
    assert above[i] < mid[i]  # above a sleeper it is an anti-resonance


def test_too_short_model_refused(paper):
    import dataclasses

    with pytest.raises(ValueError, match="model_bays"):
        TrackModel(paper.rail, paper.track, dataclasses.replace(paper.numerics, model_bays=2))
