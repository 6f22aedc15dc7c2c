import numpy as np
import pytest
from scipy.integrate import quad

from diffwear_ti.physics import creep, slip

# Vollebregt's CONTACT program, example carter2d
A0, R, G, NU, MU = 1e-3, 0.5, 82e9, 0.28, 0.3
LOAD_N_M = np.pi * A0**2 * G / (4 * R * (1 - NU))
CREEPAGE = 0.024e-2


def test_carter2d_example():
    p0 = 2 * LOAD_N_M / (np.pi * A0)
    assert p0 / 1e6 == pytest.approx(113.9, abs=0.05)
    k = slip.slip_gradient(p0, A0, MU, G, NU, 1.0)
    d0 = slip.slip_half_length(CREEPAGE, k)
    traction_ratio = 1 - (1 - d0 / A0) ** 2
    assert traction_ratio == pytest.approx(0.640, abs=5e-4)
    # CONTACT's numerical solution gives 0.648: Carter's analytic value is within 1.5 %
    assert abs(traction_ratio - 0.648) / 0.648 < 0.015
    xs = creep.saturation_creepage_2d(p0, MU, G, NU)
    assert creep.carter_force_ratio(CREEPAGE, xs) == pytest.approx(traction_ratio, rel=1e-12)


@pytest.mark.parametrize("d0_over_a0", [0.05, 0.4, 0.9, 1.0])
def test_slip_traction_integrates_to_carter(d0_over_a0):
    p0 = 2 * LOAD_N_M / (np.pi * A0)
    d0 = d0_over_a0 * A0
    f = quad(
        lambda x: slip.traction(x, p0, A0, d0, MU), -A0, A0, points=[2 * d0 - A0], limit=200, epsabs=0, epsrel=1e-12
    )[0]
    expected = MU * LOAD_N_M * (1 - (1 - d0_over_a0) ** 2)
    assert f == pytest.approx(expected, rel=1e-6)


def test_traction_limited_by_friction_and_zero_slip_in_stick():
    p0 = 2 * LOAD_N_M / (np.pi * A0)
    k = slip.slip_gradient(p0, A0, MU, G, NU, 1.0)
    x = np.linspace(-A0, A0, 2001)
    q = slip.traction(x, p0, A0, slip.slip_half_length(CREEPAGE, k), MU)
    s = slip.slip(x, CREEPAGE, A0, k)
    p = slip.pressure(x, p0, A0)
    assert np.all(q <= MU * p + 1e-6 * p0)
    assert np.all(q >= -1e-9)
    slipping = s > 0
    assert np.allclose(q[slipping], MU * p[slipping], rtol=1e-9, atol=1e-6)
    d0 = slip.slip_half_length(CREEPAGE, k)
    assert np.all(s[x > 2 * d0 - A0 + 1e-12] == 0)


def test_slip_branches_meet_at_d0_equal_a0():
    k = 600.0
    x = np.linspace(-A0, A0, 101)
    xi = k * A0
    below = slip.slip(x, xi * (1 - 1e-9), A0, k)
    above = slip.slip(x, xi * (1 + 1e-9), A0, k)
    assert np.allclose(below, above, rtol=0, atol=xi * 1e-8)
    assert np.allclose(above, k * (A0 - x), rtol=0, atol=xi * 1e-8)


def test_slip_at_trailing_edge_closed_form():
    """Partial slip: s(-a0) = K sqrt((a0 + d0)^2 - (a0 - d0)^2) = 2 sqrt(K a0 |xi|)."""
    k = 600.0
    xi = 0.3 * k * A0
    d0 = xi / k
    s_trailing = slip.slip(-A0, xi, A0, k)
    assert s_trailing == pytest.approx(k * np.sqrt((A0 + d0) ** 2 - (A0 - d0) ** 2), rel=1e-12)
    assert s_trailing == pytest.approx(2 * np.sqrt(xi * k * A0), rel=1e-12)


def test_kalker_matched_slope():
    n, a, b = 98.1e3, 7.1e-3, 5.35e-3
    xs = creep.saturation_creepage(n, a, b, MU, 80.77e9, 0.3)
    from diffwear_ti.physics.hertz import kalker_c11

    small = 1e-9
    slope = creep.carter_force(small, n, xs, MU) / small
    assert slope == pytest.approx(80.77e9 * a * b * kalker_c11(a / b, 0.3), rel=1e-6)


def test_carter_inverse_round_trip_and_saturation():
    n, xs = 98.1e3, 2.5e-3
    xi = np.array([-2e-3, -1e-4, 0.0, 5e-4, 2.4e-3])
    f = creep.carter_force(xi, n, xs, MU)
    assert np.allclose(creep.carter_creepage(f, n, xs, MU), xi, rtol=1e-10, atol=1e-15)
    assert creep.carter_force(3 * xs, n, xs, MU) == pytest.approx(MU * n)
    assert creep.carter_force(-3 * xs, n, xs, MU) == pytest.approx(-MU * n)
    with pytest.raises(ValueError, match="force_n"):
        creep.carter_creepage(1.01 * MU * n, n, xs, MU)
    assert np.isnan(creep.carter_creepage(1.01 * MU * n, n, xs, MU, on_saturation="nan"))


@pytest.mark.parametrize("xi_over_ka", [0.1, 0.6, 0.999, 1.0, 1.7])
def test_pressure_slip_antiderivative_is_exact(xi_over_ka):
    p0, a0, k = 1.2e9, 7e-3, 0.6
    xi = xi_over_ka * k * a0
    d0 = xi / k
    lo, hi = slip.slip_zone(a0, d0)
    for x1 in np.linspace(lo, hi, 7):
        exact = quad(
            lambda x: slip.pressure(x, p0, a0) * slip.slip(x, xi, a0, k), lo, x1, limit=200, epsabs=0, epsrel=1e-13
        )[0]
        g = slip.pressure_slip_antiderivative(x1, p0, a0, d0, xi, k)
        assert g == pytest.approx(exact, rel=1e-10, abs=1e-12 * p0 * a0 * xi)
    # constant beyond the slip zone
    assert slip.pressure_slip_antiderivative(a0, p0, a0, d0, xi, k) == pytest.approx(
        slip.pressure_slip_antiderivative(hi, p0, a0, d0, xi, k), rel=1e-14
    )


@pytest.mark.parametrize("xi_over_ka", [0.1, 0.6, 0.999, 1.0, 1.7])
def test_slip_zone_masses_are_the_antiderivative_over_equal_sub_intervals(xi_over_ka):
    """The angle steps hold for any patch: the masses equal G's differences at the equal sub-intervals'
    edges (to G's own rounding), each the quadrature of p s, and add up to G over the whole zone."""
    n = 16
    d_arc, d_cube = slip.slip_zone_angle_steps(n)
    for p0, a0, k in ((1.2e9, 7e-3, 0.6), (0.7e9, 4.1e-3, 1.9)):
        xi = xi_over_ka * k * a0
        d0 = xi / k
        lo, hi = slip.slip_zone(a0, d0)
        edges = lo + (hi - lo) * np.arange(n + 1) / n
        masses = slip.slip_zone_masses(p0, a0, d0, xi, k, d_arc, d_cube)
        g = slip.pressure_slip_antiderivative(edges, p0, a0, d0, xi, k)
        total = g[-1]
        assert np.all(masses >= 0.0)
        assert np.max(np.abs(masses - np.diff(g))) <= 1e-14 * total
        assert masses.sum() == pytest.approx(total, rel=1e-14)
        for q in (0, 5, n - 1):
            exact = quad(
                lambda x: slip.pressure(x, p0, a0) * slip.slip(x, xi, a0, k),  # noqa: B023  # run at once
                edges[q],
                edges[q + 1],
                limit=200,
                epsabs=0,
                epsrel=1e-13,
            )[0]
            assert masses[q] == pytest.approx(exact, rel=1e-10, abs=1e-12 * total)
