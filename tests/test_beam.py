"""The rail's beam elements against the closed forms of a simply supported span, and in the track."""

import dataclasses
import math

import numpy as np
import pytest

from diffwear_ti.engine import beam
from diffwear_ti.engine.track import TrackModel, pinned_pinned_frequency_hz

SPAN = 0.65


def rail_data(paper):
    r = paper.rail
    return r.bending_stiffness_n_m2, r.mass_per_length_kg_m, r.shear_stiffness_n, r.rotary_inertia_kg_m


def simply_supported(n_elements, ei, rho_a, kga=math.inf, rho_i=0.0, span=SPAN):
    """K and M of a simply supported span of n elements (w fixed at both ends, rotations free)."""
    le = span / n_elements
    ke, me = beam.element_matrices(ei, rho_a, le, kga, rho_i)
    n = 2 * (n_elements + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_elements):
        idx = slice(2 * e, 2 * e + 4)
        K[idx, idx] += ke
        M[idx, idx] += me
    free = [i for i in range(n) if i not in (0, n - 2)]
    return K[np.ix_(free, free)], M[np.ix_(free, free)], free


def test_euler_bernoulli_element_is_hermites(paper):
    """At Phi = 0 the element is the Hermite cubic: the textbook stiffness and consistent mass matrices."""
    ei, rho_a, _, _ = rail_data(paper)
    le = 0.08
    k, m = beam.element_matrices(ei, rho_a, le)
    k_ref = (
        ei
        / le**3
        * np.array(
            [
                [12, 6 * le, -12, 6 * le],
                [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                [-12, -6 * le, 12, -6 * le],
                [6 * le, 2 * le**2, -6 * le, 4 * le**2],
            ]
        )
    )
    m_ref = (
        rho_a
        * le
        / 420
        * np.array(
            [
                [156, 22 * le, 54, -13 * le],
                [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                [54, 13 * le, 156, -22 * le],
                [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
            ]
        )
    )
    assert np.allclose(k, k_ref, rtol=1e-12, atol=1e-12 * np.abs(k_ref).max())
    assert np.allclose(m, m_ref, rtol=1e-12, atol=1e-12 * np.abs(m_ref).max())


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_static_deflection_of_a_span_is_exact(paper, theory):
    """The element solves the static beam equations exactly: two elements already give the closed form
    P L^3 / (48 EI) + P L / (4 kappa G A) at mid-span, whatever the shear parameter (no locking)."""
    ei, rho_a, kga, rho_i = rail_data(paper)
    if theory == "euler_bernoulli":
        kga, rho_i = math.inf, 0.0
    for n in (2, 8):
        K, _, free = simply_supported(n, ei, rho_a, kga, rho_i)
        f = np.zeros(len(free))
        f[free.index(2 * (n // 2))] = 1e5
        w = np.linalg.solve(K, f)[free.index(2 * (n // 2))]
        assert w == pytest.approx(beam.simply_supported_static_deflection_m(1e5, SPAN, ei, kga), rel=1e-10)
    # and a slender-beam limit: a stiff shear gives back Euler-Bernoulli
    K, _, free = simply_supported(8, ei, rho_a, 1e6 * kga, rho_i)
    f = np.zeros(len(free))
    f[free.index(8)] = 1e5
    assert np.linalg.solve(K, f)[free.index(8)] == pytest.approx(1e5 * SPAN**3 / (48 * ei), rel=1e-5)


def test_natural_frequencies_converge_to_the_timoshenko_closed_form(paper):
    """The first three bending frequencies of the span converge to the closed form with elements, at second
    order (the log-log slope of the error is -2: the interdependent interpolation's consistent mass), and the
    shear branch appears at sqrt(kappa G A / rho I) / 2 pi."""
    ei, rho_a, kga, rho_i = rail_data(paper)
    exact = beam.simply_supported_frequencies_hz(SPAN, ei, rho_a, kga, rho_i)
    counts = (8, 16, 32, 64)
    errors, shear_branch = [], None
    for n in counts:
        K, M, _ = simply_supported(n, ei, rho_a, kga, rho_i)
        f = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
        errors.append(np.abs(f[:3] - exact) / exact)
        shear_branch = f[3]
    errors = np.array(errors)
    assert errors[-1].max() < 1e-3
    for mode in range(3):
        slope = np.polyfit(np.log(counts), np.log(errors[:, mode]), 1)[0]
        assert -2.3 < slope < -1.8, mode
    assert shear_branch == pytest.approx(math.sqrt(kga / rho_i) / (2 * np.pi), rel=2e-3)
    # shear and rotary inertia lower the pinned-pinned frequency of a 0.65 m bay from 1210 to about 940 Hz
    assert exact[0] == pytest.approx(939.2, rel=1e-3)
    assert beam.simply_supported_frequencies_hz(SPAN, ei, rho_a)[0] == pytest.approx(1210.2, rel=1e-3)


@pytest.fixture(scope="module")
def timoshenko_track(paper):
    return TrackModel(paper.rail, dataclasses.replace(paper.track, rail_beam="timoshenko"), paper.numerics)


def peaks(freq, mag):
    return [freq[i] for i in range(1, len(freq) - 1) if mag[i] > mag[i - 1] and mag[i] > mag[i + 1]]


def test_timoshenko_track_pinned_pinned_and_statics(timoshenko_track, paper):
    """The track's receptance at mid-span peaks at the Timoshenko span's pinned-pinned frequency (within 1 %),
    its modal model holds that peak, and the rail deflects more under a static load than Euler-Bernoulli's."""
    track = timoshenko_track
    ei, rho_a, kga, rho_i = rail_data(paper)
    pp = pinned_pinned_frequency_hz(ei, rho_a, SPAN, kga, rho_i)
    freq = np.geomspace(600.0, 1300.0, 700)
    mid = np.abs(track.receptance(track.mid_span_m(), freq))
    assert abs(peaks(freq, mid)[-1] - pp) / pp < 0.01
    basis = track.modes()
    modal = np.abs(basis.receptance(track.mid_span_m(), freq, track.residual_compliance_at(basis, track.mid_span_m())))
    assert np.max(np.abs(modal - mid) / mid) < 0.01
    euler = TrackModel(paper.rail, paper.track, paper.numerics)
    x = track.mid_span_m()
    w_t = track.rail_deflection(track.static_deflection(x, 98.1e3), x)
    w_e = euler.rail_deflection(euler.static_deflection(x, 98.1e3), x)
    assert 1.02 < w_t / w_e < 1.15


def test_timoshenko_track_converges_with_elements_per_bay(timoshenko_track, paper):
    """8 elements per bay (the default) against 16: the pinned-pinned peak within 0.5 %, the static deflection
    within 0.1 %."""
    fine = TrackModel(
        paper.rail,
        dataclasses.replace(paper.track, rail_beam="timoshenko"),
        dataclasses.replace(paper.numerics, elements_per_bay=16),
    )
    freq = np.geomspace(800.0, 1100.0, 600)
    pks = [peaks(freq, np.abs(t.receptance(t.mid_span_m(), freq)))[-1] for t in (timoshenko_track, fine)]
    assert abs(pks[0] - pks[1]) / pks[1] < 0.005
    w = [
        t.rail_deflection(t.static_deflection(t.mid_span_m(), 98.1e3), t.mid_span_m()) for t in (timoshenko_track, fine)
    ]
    assert abs(w[0] - w[1]) / w[1] < 1e-3
