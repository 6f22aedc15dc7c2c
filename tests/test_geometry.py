import numpy as np
import pytest

from diffwear_ti.physics import geometry, profiles

R = 0.46
DX = 1e-4
X = np.arange(0.0, 1.0 + DX / 2, DX)


def bump(height=1e-4, length=0.2):
    return profiles.cosine_irregularity(X, 0.5, length, height)


def test_flat_rail_has_no_shift_and_no_envelope():
    z_c, s, _ = geometry.wheel_envelope(np.zeros_like(X), DX, R)
    assert np.all(z_c == 0.0) and np.all(s == 0.0)


def test_bump_shift_signs_and_envelope_bound():
    z = bump()
    z_c, s, _ = geometry.wheel_envelope(z, DX, R)
    crest = 0.5
    before = (X > 0.41) & (X < crest - 0.005)
    after = (X > crest + 0.005) & (X < 0.59)
    assert np.all(s[before] > 0)
    assert np.all(s[after] < 0)
    assert np.all(z_c <= z.max() + 1e-15)
    assert np.all(z_c >= z - 1e-15)  # the wheel never penetrates the rail under its centre
    assert z_c[np.argmin(np.abs(X - crest))] == pytest.approx(z.max(), abs=1e-12)


def test_equation_1_holds_where_contact_is_single():
    h, length = 1e-4, 0.2
    z = bump(h, length)
    z_c, s, _ = geometry.wheel_envelope(z, DX, R)
    contact = X + s
    t = (contact - 0.5) / length + 0.5
    slope = np.where((t > 0) & (t < 1), 0.5 * h * 2 * np.pi / length * np.sin(2 * np.pi * t), 0.0)
    expected = slope / np.sqrt(1 + slope**2)
    inside = (X > 0.45) & (X < 0.55)
    # grid interpolation of Z' limits the match to O(dx^2): 0.1 % of the largest S/R
    assert np.max(np.abs(s[inside] / R - expected[inside])) < 1e-3 * np.max(np.abs(expected))
    # and the envelope is the circle through the contact point
    z_at_contact = profiles.cosine_irregularity(contact, 0.5, length, h)
    assert np.allclose(z_c, z_at_contact + np.sqrt(R**2 - s**2) - R, atol=1e-10)


def test_lsq_curvature_of_a_parabola_is_exact():
    z = 0.3 * (X - 0.4) ** 2 - 0.01 * X
    slope, curv = geometry.lsq_slope_curvature(z, DX, 0.007)
    interior = slice(100, -100)
    assert np.allclose(curv[interior], 0.6, rtol=1e-9)
    assert np.allclose(slope[interior], 0.6 * (X[interior] - 0.4) - 0.01, rtol=0, atol=1e-12)


def test_lsq_curvature_of_cosine_converges():
    h, length = 1e-4, 0.2
    z = bump(h, length)
    exact = 0.5 * h * (2 * np.pi / length) ** 2
    t = (X - 0.4) / length
    analytic = exact * np.cos(2 * np.pi * t)
    inside = (X > 0.405) & (X < 0.595)  # away from the curvature jumps at the bump's ends
    errors = []
    for half_window in (0.004, 0.002, 0.001):
        _, curv = geometry.lsq_slope_curvature(z, DX, half_window)
        errors.append(np.max(np.abs(curv[inside] - analytic[inside])) / exact)
    assert errors[-1] < 2e-3
    # the fit's bias falls as the window squared
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)


def test_sharp_dip_is_two_point_and_gentle_dip_is_not():
    sharp = profiles.cosine_irregularity(X, 0.5, 0.03, -5e-4)  # Z'' = 11 1/m > 1/R
    geo = geometry.contact_geometry(sharp, DX, R, 0.007)
    assert geo["too_concave"].any()
    assert geo["two_point"].any()
    flagged = X[geo["two_point"]]
    assert flagged.min() > 0.45 and flagged.max() < 0.55
    # the contact point jumps across the dip bottom: no wheel position touches it
    contact = X + geo["shift_m"]
    assert not np.any(np.abs(contact - 0.5) < 0.002)
    gentle = profiles.cosine_irregularity(X, 0.5, 0.2, -1e-4)  # Z'' = 0.05 1/m
    geo = geometry.contact_geometry(gentle, DX, R, 0.007)
    assert not geo["too_concave"].any() and not geo["two_point"].any()


def test_interpolate_on_grid():
    v = np.array([0.0, 1.0, 4.0])
    assert np.allclose(geometry.interpolate_on_grid(v, 1.0, 0.5, [0.5, 1.25, 1.75, 5.0]), [0.0, 0.5, 2.5, 4.0])
