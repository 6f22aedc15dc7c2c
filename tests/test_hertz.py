import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from diffwear_ti.core.constants import contact_modulus_pa
from diffwear_ti.physics import hertz
from diffwear_ti.physics.hertz import (
    elliptic_ke,
    hertz_ellipse,
    kalker_c11,
    strip_slip_coefficient,
    wheel_rail_curvatures,
)

E, NU = 210e9, 0.3


def test_elliptic_integrals_match_scipy():
    m = np.array([0.0, 1e-9, 1e-4, 0.3, 0.7, 0.99, 1 - 1e-10])
    k, e = elliptic_ke(m)
    assert np.allclose(k, ellipk(m), rtol=1e-13, atol=0)
    assert np.allclose(e, ellipe(m), rtol=1e-13, atol=0)


def test_circular_contact_matches_closed_form():
    # two spheres of radius R: A = B = 1/(2R)... here A = B = 1/R_eff / 2
    r_eff = 0.5
    n = np.array([1e3, 5e4, 1.2e5])
    out = hertz_ellipse(n, 1 / (2 * r_eff), 1 / (2 * r_eff), E, NU)
    e_star = contact_modulus_pa(E, NU)
    a = np.cbrt(3 * n * r_eff / (4 * e_star))
    assert np.allclose(out["a_m"], a, rtol=1e-12)
    assert np.allclose(out["b_m"], a, rtol=1e-12)
    assert np.allclose(out["p0_pa"], 3 * n / (2 * np.pi * a * a), rtol=1e-12)
    assert np.allclose(out["approach_m"], a * a / r_eff, rtol=1e-12)
    assert np.allclose(out["hertz_constant_n_m15"], 4 / 3 * e_star * np.sqrt(r_eff), rtol=1e-12)


def test_paper_passenger_loco():
    A, B = wheel_rail_curvatures(0.46, 0.0, 0.3)
    out = hertz_ellipse(98.1e3, A, B, E, NU)
    assert out["a_m"] == pytest.approx(7.1e-3, rel=0.01)
    assert out["b_m"] == pytest.approx(5.35e-3, rel=0.01)
    assert out["p0_pa"] == pytest.approx(1.23e9, rel=0.01)


def test_ellipse_satisfies_hertz_relations():
    """Load, curvature ratio and approach are consistent with N = C_H delta^1.5 for elongated ellipses both ways."""
    A = np.array([0.2, 1.0, 5.0, 40.0])
    B = np.array([3.0, 1.7, 1.0, 1.1])
    out = hertz_ellipse(8e4, A, B, E, NU)
    assert np.allclose(2 / 3 * np.pi * out["a_m"] * out["b_m"] * out["p0_pa"], 8e4, rtol=1e-12)
    assert np.allclose(out["hertz_constant_n_m15"] * out["approach_m"] ** 1.5, 8e4, rtol=1e-10)
    # the smaller curvature gives the longer semi-axis
    assert np.all((out["a_m"] > out["b_m"]) == (A < B))


def test_crest_shortens_and_dip_lengthens_the_patch():
    out = hertz_ellipse(98.1e3, *wheel_rail_curvatures(0.46, np.array([-1.0, 0.0, 1.0]), 0.3), E, NU)
    assert out["a_m"][0] < out["a_m"][1] < out["a_m"][2]


def test_too_concave_rail_refused():
    with pytest.raises(ValueError, match="curvature_a_1_m"):
        hertz_ellipse(1e5, *wheel_rail_curvatures(0.46, 2.5, 0.3), E, NU)


def test_c11_limits_and_table_point():
    assert kalker_c11(1e-9, 0.3) == pytest.approx(np.pi**2 / (4 * 0.7), rel=1e-6)
    assert kalker_c11(0.0, 0.3) == pytest.approx(3.525, abs=5e-4)
    assert kalker_c11(1.0, 0.3) == pytest.approx(4.30, rel=0.01)
    # tabulated nodes are reproduced
    assert kalker_c11(0.5, 0.25) == pytest.approx(3.62, abs=1e-12)
    assert kalker_c11(2.0, 0.5) == pytest.approx(6.12, abs=1e-12)  # b/a = 0.5


def test_c11_grows_with_a_over_b_and_nu():
    g = np.linspace(0.05, 12.0, 200)
    c = kalker_c11(g, 0.3)
    assert np.all(np.diff(c) > 0)
    assert np.all(kalker_c11(g, 0.35) > c)


def test_strip_coefficient_is_one_for_a_narrow_strip():
    assert strip_slip_coefficient(0.0, 0.3) == pytest.approx(1.0, abs=1e-12)
    assert strip_slip_coefficient(1.33, 0.3, "carter") == 1.0
    assert strip_slip_coefficient(1.33, 0.3) > 1.0


def test_tabulated_hertz_within_1e7():
    from diffwear_ti.physics.hertz import hertz_ellipse_tabulated

    rng = np.random.default_rng(3)
    A = np.exp(rng.uniform(np.log(0.05), np.log(50), 500))
    B = np.exp(rng.uniform(np.log(0.05), np.log(50), 500))
    exact = hertz_ellipse(1e5, A, B, E, NU)
    table = hertz_ellipse_tabulated(1e5, A, B, E, NU)
    for key in exact:
        assert np.allclose(table[key], exact[key], rtol=1e-7, atol=0), key


def test_hollow_tread_is_a_conformal_pair(paper):
    """A hollow (concave) tread whose transverse curvature leaves B equal to A gives a circular patch: the
    closed form a = (3 N R / (4 E*))^(1/3), p0 = 3 N / (2 pi a^2), R the wheel radius."""
    from diffwear_ti.core.constants import contact_modulus_pa

    rail, r_wheel, n = paper.rail, 0.46, 98.1e3
    a_curv = 0.5 / r_wheel
    r_tread = 1.0 / (2 * a_curv - 1.0 / rail.crown_radius_m)  # B = A: negative, a hollow tread
    A, B = wheel_rail_curvatures(r_wheel, 0.0, rail.crown_radius_m, r_tread)
    assert B == pytest.approx(A, rel=1e-12) and r_tread < -rail.crown_radius_m
    out = hertz_ellipse(n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    a = (3 * n * r_wheel / (4 * e_star)) ** (1 / 3)
    assert out["a_m"] == pytest.approx(a, rel=1e-9) and out["b_m"] == pytest.approx(a, rel=1e-9)
    assert out["p0_pa"] == pytest.approx(3 * n / (2 * np.pi * a * a), rel=1e-9)


def test_worn_treads_lower_the_peak_pressure(paper):
    """Hollow treads of -1 to -0.45 m lower p0 by about 12 to 30 % against a flat tread (docs/model.md section 8)."""
    rail, n = paper.rail, paper.vehicles[0].static_wheel_load_n

    def p0(r_tread):
        A, B = wheel_rail_curvatures(0.46, 0.0, rail.crown_radius_m, r_tread)
        return float(hertz_ellipse(n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)["p0_pa"])

    flat = p0(np.inf)
    assert 0.08 < 1 - p0(-1.0) / flat < 0.16
    assert 0.25 < 1 - p0(-0.45) / flat < 0.35


def test_a_hollow_tread_sharper_than_the_rail_is_refused(paper):
    from diffwear_ti import ParameterError

    data = paper.to_dict()
    data["vehicle"][0]["wheel_transverse_radius_m"] = -0.25  # the crown is 0.3 m: no positive curvature across
    with pytest.raises(ParameterError, match=r"vehicle\[0\].wheel_transverse_radius_m: a hollow tread"):
        type(paper).from_dict(data)
    data["vehicle"][0]["wheel_transverse_radius_m"] = 0.0
    with pytest.raises(ParameterError, match="wheel_transverse_radius_m"):
        type(paper).from_dict(data)


def test_a_single_ratios_eccentricity_is_kept_with_the_bits_of_its_solve():
    """hertz.eccentricity keeps each single ratio's solve (a Monte Carlo's drawn loads of one wheel share it): the
    kept value is the array solve's, bit for bit, and so is every patch built on it."""
    ratios = np.array([1.0, 1.0 + 1e-9, 1.7, 3.7, 40.0, 1e4])
    solved = hertz.eccentricity(ratios)
    for ratio, m in zip(ratios, solved):
        assert hertz.eccentricity(float(ratio)) == m and hertz.eccentricity(np.float64(ratio)) == m
    loads = np.array([4e4, 8e4, 1.6e5])
    together = hertz.hertz_ellipse(loads, 2.0, 7.4, 2.1e11, 0.3)
    for i, load in enumerate(loads):
        alone = hertz.hertz_ellipse(load, 2.0, 7.4, 2.1e11, 0.3)
        assert all(float(alone[k]) == together[k][i] for k in together)
