"""Rolling contact fatigue beside wear (physics/fatigue.py, the [fatigue] group): Ekberg's surface fatigue index by
hand on the paper's passenger wheel and against the shakedown map, the T-gamma damage function at its breakpoints,
and the law by which wear removes damage against its closed forms."""

import math
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import Config, Fatigue, ParameterError, config_to_toml, load_config, preset, save_config
from diffwear_ti.physics import fatigue, hertz
from diffwear_ti.physics import plasticity as pl

TABLE = Path(__file__).parent.parent / "diffwear_ti" / "config" / "parameter_sets" / "rcf_damage_burstow_2004.toml"
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def paper():
    return preset()


def passenger_patch(paper):
    """The passenger wheel's Hertz patch under its static load on the flat rail (a flat tread: no transverse
    curvature of the wheel)."""
    wheel = paper.vehicle("passenger_loco")
    normal_n = wheel.static_wheel_load_n
    patch = hertz.hertz_ellipse(
        normal_n,
        0.5 / wheel.wheel_radius_m,
        0.5 / paper.rail.crown_radius_m,
        paper.rail.youngs_modulus_pa,
        paper.rail.poisson_ratio,
    )
    return wheel, normal_n, float(patch["a_m"]), float(patch["b_m"]), float(patch["p0_pa"])


# ---------------------------------------------------------------- 1. the surface fatigue index


def test_surface_index_by_hand_on_the_passenger_wheel(paper):
    """FI_surf = |T|/N - 2 pi a b k / (3 N) with T = torque / radius = 4500 / 0.46 N and k = (-90.7 + 2.876 * 274)
    MPa / sqrt(3): about -0.23, no surface-initiated RCF from the loco's traction on a flat rail."""
    wheel, normal_n, a_m, b_m, _ = passenger_patch(paper)
    traction_n = 4500.0 / 0.46
    shear_yield = (-90.7e6 + 2.876e6 * 274.0) / math.sqrt(3.0)
    by_hand = traction_n / normal_n - 2.0 * math.pi * a_m * b_m * shear_yield / (3.0 * normal_n)
    computed = fatigue.fi_surface(wheel.tractive_force_n, normal_n, a_m, b_m, pl.shear_yield_pa(274.0))
    assert computed == pytest.approx(by_hand, rel=1e-13)
    assert -0.24 < by_hand < -0.22
    assert fatigue.fi_surface(-traction_n, normal_n, a_m, b_m, shear_yield) == computed  # braking: the same |T|


def test_surface_index_is_the_traction_less_k_over_p0(paper):
    """N = 2 pi a b p0 / 3, so FI_surf = mu_used - k / p0, p0 Hertz's peak pressure."""
    _, normal_n, a_m, b_m, p0_pa = passenger_patch(paper)
    shear_yield = 4.0e8
    for traction_n in (0.0, 0.1 * normal_n, 0.45 * normal_n):
        expected = traction_n / normal_n - shear_yield / p0_pa
        assert fatigue.fi_surface(traction_n, normal_n, a_m, b_m, shear_yield) == pytest.approx(
            expected, rel=1e-13, abs=1e-15
        )


@pytest.mark.parametrize("mu_used", [0.1, 0.3, 0.5])
def test_index_zero_is_the_surface_branch_of_the_shakedown_map(mu_used):
    """At FI_surf = 0, p0 / k = 1 / mu_used; above it (a softer rail) FI_surf > 0, below it < 0."""
    a_m, b_m, normal_n = 7.1e-3, 5.4e-3, 98.1e3
    p0_pa = 3.0 * normal_n / (2.0 * math.pi * a_m * b_m)
    at_limit = mu_used * p0_pa
    assert fatigue.fi_surface(mu_used * normal_n, normal_n, a_m, b_m, at_limit) == pytest.approx(0.0, abs=4 * EPS)
    assert fatigue.fi_surface(mu_used * normal_n, normal_n, a_m, b_m, 0.99 * at_limit) > 0
    assert fatigue.fi_surface(mu_used * normal_n, normal_n, a_m, b_m, 1.01 * at_limit) < 0


def test_index_zero_meets_the_computed_shakedown_limit_beyond_the_subsurface_regime():
    """Past mu = 0.3 Johnson's map, computed by physics.plasticity (Melan, perfectly plastic line contact), follows
    p0 = k / mu: there FI_surf at the computed limit is zero to the map's 1e-3."""
    mu_used = 0.5
    limit_p0_over_k = pl.shakedown_line_contact(mu_used)[0]
    a_m, b_m, normal_n = 7.1e-3, 5.4e-3, 98.1e3
    p0_pa = 3.0 * normal_n / (2.0 * math.pi * a_m * b_m)
    index = fatigue.fi_surface(mu_used * normal_n, normal_n, a_m, b_m, p0_pa / limit_p0_over_k)
    assert abs(index) < mu_used * 1e-3


def test_the_two_yield_laws_are_those_of_the_plasticity_margins(paper):
    """At the mean law k = Y(H)/sqrt(3); one standard error below, k - se/sqrt(3): the index rises by
    2 pi a b se / (3 sqrt(3) N)."""
    wheel, normal_n, a_m, b_m, _ = passenger_patch(paper)
    law = paper.plasticity
    se_pa = law.yield_standard_error_mpa * 1e6
    mean, low = fatigue.fi_surface_at_yield_laws(
        wheel.tractive_force_n,
        normal_n,
        a_m,
        b_m,
        274.0,
        law.yield_intercept_mpa * 1e6,
        law.yield_slope_mpa_per_hv * 1e6,
        se_pa,
    )
    assert pl.YIELD_LAWS == ("mean", "low")
    shear_yield = (law.yield_intercept_mpa + law.yield_slope_mpa_per_hv * 274.0) * 1e6 / math.sqrt(3.0)
    assert mean == pytest.approx(fatigue.fi_surface(wheel.tractive_force_n, normal_n, a_m, b_m, shear_yield), rel=1e-13)
    rise = 2.0 * math.pi * a_m * b_m * se_pa / (3.0 * math.sqrt(3.0) * normal_n)
    assert low - mean == pytest.approx(rise, rel=1e-9)
    assert -0.19 < low < -0.17  # still no surface RCF at the weaker law


def test_an_unloaded_contact_is_refused():
    with pytest.raises(ValueError, match="normal_n"):
        fatigue.fi_surface(1.0, 0.0, 1e-3, 1e-3, 4e8)


# ---------------------------------------------------------------- 2. the T-gamma damage function


def test_the_defaults_are_the_shipped_table():
    """Fatigue()'s defaults are read from the parameter set that cites them: Burstow's 15, 65, 175 N, a peak of
    1e-5 per axle (100 000 axles to initiation), 0.1 mm; the switch ``enabled``, a model option, is no value of it
    (off by default)."""
    table = tomllib.loads(TABLE.read_text(encoding="utf-8"))["fatigue"]
    assert Fatigue().to_dict() == dict(table, enabled=False)
    assert table == {
        "tgamma_threshold_n": 15.0,
        "tgamma_peak_n": 65.0,
        "tgamma_zero_n": 175.0,
        "peak_damage_per_axle": 1.0e-5,
        "initiation_depth_m": 1.0e-4,
    }


def test_the_table_is_no_parameter_set():
    with pytest.raises(ParameterError, match="unknown parameter set"):
        preset("rcf_damage_burstow_2004")


def test_damage_is_zero_up_to_the_threshold_and_from_the_upper_breakpoint():
    params = Fatigue()
    tgamma = np.array([0.0, 1.0, 14.999, 15.0, 175.0, 175.001, 300.0, 1e6])
    assert np.all(fatigue.tgamma_damage(tgamma, params) == 0.0)


def test_damage_at_the_peak_and_the_midpoints_exactly():
    params = Fatigue()
    assert fatigue.tgamma_damage(65.0, params) == 1.0e-5
    assert fatigue.tgamma_damage(40.0, params) == 0.5e-5  # (15 + 65) / 2
    assert fatigue.tgamma_damage(120.0, params) == 0.5e-5  # (65 + 175) / 2


@pytest.mark.parametrize("fraction", [0.1, 0.25, 0.6, 0.9])
def test_damage_is_linear_on_each_branch(fraction):
    params = Fatigue()
    rising = fatigue.tgamma_damage(15.0 + fraction * 50.0, params)
    falling = fatigue.tgamma_damage(175.0 - fraction * 110.0, params)
    assert rising == pytest.approx(fraction * 1.0e-5, rel=4 * EPS)
    assert falling == pytest.approx(fraction * 1.0e-5, rel=4 * EPS)


def test_the_falling_branch_is_the_published_implementations():
    """Its line -9.09e-8 Tgamma + 1.59e-5 (three significant digits, so within half a unit of the last digit of
    each: 0.005e-8 * 175 N + 0.005e-5)."""
    tgamma = np.linspace(65.0, 175.0, 23)
    published = -9.09e-8 * tgamma + 1.59e-5
    rounding = 0.005e-8 * 175.0 + 0.005e-5
    assert np.all(np.abs(fatigue.tgamma_damage(tgamma, Fatigue()) - published) <= rounding)


def test_damage_is_continuous_at_every_breakpoint():
    """Either side of each breakpoint within h the damage differs by at most the steeper slope times h."""
    params = Fatigue()
    h = 1e-7
    slope = 1.0e-5 / 50.0
    for breakpoint in (15.0, 65.0, 175.0):
        left, right = fatigue.tgamma_damage(np.array([breakpoint - h, breakpoint + h]), params)
        assert abs(right - left) <= 2 * h * slope * (1 + 1e-6)


def test_a_free_rolling_wheel_does_no_damage():
    """T gamma = |T gamma|: zero with no traction or with no creepage, and so no damage."""
    params = Fatigue()
    assert fatigue.wear_number_n(0.0, 0.003) == 0.0 and fatigue.wear_number_n(9.8e3, 0.0) == 0.0
    assert fatigue.tgamma_damage(
        fatigue.wear_number_n(np.array([0.0, 9.8e3]), np.array([0.003, 0.0])), params
    ).tolist() == [0.0, 0.0]
    assert fatigue.wear_number_n(-9.8e3, -0.003) == pytest.approx(29.4, rel=1e-15)  # braking: the same


def test_the_papers_locos_stay_below_the_threshold(paper):
    """At their steady creepage on the flat rail both locos' T gamma is about 7.5 N, half the threshold: the
    function predicts no RCF damage from their traction on tangent track."""
    from diffwear_ti.physics.static_contact import steady_creepage

    for wheel in paper.vehicles:
        tgamma = fatigue.wear_number_n(wheel.tractive_force_n, steady_creepage(paper, wheel))
        assert 7.0 < tgamma < 8.0
        assert fatigue.tgamma_damage(tgamma, paper.fatigue) == 0.0


def test_the_papers_traffic_would_need_about_21_n_to_crack_before_wear(paper):
    """Its flat-rail wear, about 5.4 um per MGT, takes off dw / d_init = 0.054 of the index per MGT; with every axle
    at one T gamma, D* > 1 needs a damage per axle above 0.054 / (47 700 axles per MGT): T gamma above ~20.6 N. At
    22 N: dD = 1e-5 (7/50) 47 700 = 0.067 per MGT, D* = 1.24, a crack after -ln(1 - 1/1.24) / 0.054 = 30 MGT."""
    from diffwear_ti.physics.static_contact import flat_rail_wear_per_mgt_m

    wear_per_mgt_m = flat_rail_wear_per_mgt_m(paper)
    assert wear_per_mgt_m == pytest.approx(5.4e-6, rel=0.01)
    axles_per_mgt = sum(wheel.axles_per_mgt() for wheel in paper.vehicles)
    params = paper.fatigue

    def steps(tgamma_n):
        increment = fatigue.tgamma_damage(tgamma_n, params) * axles_per_mgt
        return fatigue.steps_to_initiation(increment, wear_per_mgt_m, params.initiation_depth_m)

    assert steps(20.0) == math.inf and steps(22.0) == pytest.approx(30.4, rel=0.02)


# ---------------------------------------------------------------- the [fatigue] group in a config


@pytest.mark.parametrize(
    "key,value,named",
    [
        ("tgamma_peak_n", 15.0, "fatigue.tgamma_peak_n"),
        ("tgamma_zero_n", 60.0, "fatigue.tgamma_zero_n"),
        ("peak_damage_per_axle", 0.0, "fatigue.peak_damage_per_axle"),
        ("peak_damage_per_axle", 2.0, "fatigue.peak_damage_per_axle"),
        ("initiation_depth_m", -1e-4, "fatigue.initiation_depth_m"),
        ("tgamma_threshold_n", "15", "fatigue.tgamma_threshold_n"),
    ],
)
def test_bad_fatigue_values_are_refused_naming_the_key(tmp_path, capsys, paper, key, value, named):
    """From a file through the command line: exit 2, one message naming the key, no traceback, nothing run."""
    from diffwear_ti.cli import main
    from diffwear_ti.config.study_config import toml_text

    data = paper.to_dict()
    data["fatigue"] = {key: value}
    path = tmp_path / "bad.toml"
    path.write_text(toml_text(data))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert named in err and str(path) in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_a_config_without_fatigue_takes_the_defaults_and_writes_none(paper):
    """Configs written before the group read as before; a default group is not written, so their checkpoints
    resume (the checkpoint compares the written tables)."""
    from diffwear_ti.config.compare import config_differences

    assert paper.fatigue == Fatigue()
    assert "fatigue" not in tomllib.loads(config_to_toml(paper))
    changed = paper.replace(fatigue=Fatigue(initiation_depth_m=3e-4))
    refused, _ = config_differences([paper.to_dict()], [changed.to_dict()])
    assert refused and all(key.startswith("fatigue.") for key in refused)
    assert any(
        key.startswith("fatigue.initiation_depth_m ('<absent>' in the checkpoint, 0.0003 now") for key in refused
    )


def test_a_set_fatigue_group_round_trips_through_toml(tmp_path, paper):
    config = paper.replace(fatigue=Fatigue(tgamma_threshold_n=20.0, initiation_depth_m=2.5e-4))
    path = tmp_path / "fatigue.toml"
    save_config(config, path)
    assert load_config(path) == config
    assert tomllib.loads(path.read_text())["fatigue"]["tgamma_threshold_n"] == 20.0
    assert Config.from_dict(tomllib.loads(config_to_toml(config))).fatigue.initiation_depth_m == 2.5e-4


# ---------------------------------------------------------------- 3. wear removes damage


def test_without_wear_damage_accumulates():
    index = 0.0
    for _ in range(1000):
        index = fatigue.damage_index_after_step(index, 1.0e-3, 0.0, 1.0e-4)
    assert index == pytest.approx(1.0, rel=1000 * EPS)
    assert fatigue.steps_to_initiation(1.0e-3, 0.0, 1.0e-4) == pytest.approx(1000.0, rel=1e-15)


def test_a_negative_wear_depth_removes_nothing():
    assert fatigue.damage_index_after_step(0.3, 0.01, -1e-6, 1e-4) == pytest.approx(0.31, rel=1e-15)


@pytest.mark.parametrize("wear_ratio", [1.0, 2.0, 5.0])
def test_fast_wear_keeps_the_index_at_most_a_steps_damage(wear_ratio):
    """Wear of at least d_init per step: from any index at most the step's damage, it stays at most that and
    settles at dD / r (dD itself at r = 1)."""
    increment, depth = 2.0e-3, 1.0e-4
    index, history = increment, []
    for _ in range(200):
        index = fatigue.damage_index_after_step(index, increment, wear_ratio * depth, depth)
        history.append(float(index))
    assert max(history) <= increment * (1 + 4 * EPS)
    assert history[-1] == pytest.approx(increment / wear_ratio, rel=1e-12)


@pytest.mark.parametrize("wear_m", [1e-6, 5e-6, 2e-5])
def test_the_index_reaches_its_steady_state(wear_m):
    """Steady dD and dw: D -> D* = dD d_init / dw, closed form; the approach D_n = D* (1 - exp(-n dw / d_init))."""
    increment, depth = 1.0e-4, 1.0e-4
    steady = fatigue.steady_damage_index(increment, wear_m, depth)
    assert steady == pytest.approx(increment * depth / wear_m, rel=1e-15)
    index, r = 0.0, wear_m / depth
    steps = int(60.0 / r)
    for n in range(1, steps + 1):
        index = fatigue.damage_index_after_step(index, increment, wear_m, depth)
        if n in (1, steps // 7, steps // 2):
            assert index == pytest.approx(steady * -math.expm1(-n * r), rel=1e-9)
    assert index == pytest.approx(steady, rel=1e-9)


@pytest.mark.parametrize("wear_m", [1.2e-8, 3e-7, 2e-5, 1e-4])
def test_a_step_does_not_depend_on_how_it_is_cut(wear_m):
    """One step of (dD, dw) gives what two of (dD/2, dw/2) give, across the series' branch too."""
    depth, increment, start = 1.0e-4, 3.0e-3, 0.4
    whole = fatigue.damage_index_after_step(start, increment, wear_m, depth)
    half = fatigue.damage_index_after_step(start, increment / 2, wear_m / 2, depth)
    halves = fatigue.damage_index_after_step(half, increment / 2, wear_m / 2, depth)
    assert halves == pytest.approx(whole, rel=1e-13)


def test_the_accrued_fraction_is_one_minus_exp_over_r():
    """(1 - exp(-r))/r against NumPy's expm1 across the series' bound, and 1 at r = 0."""
    r = np.concatenate([np.geomspace(1e-12, 10.0, 400), [fatigue.SERIES_BELOW * (1 - 1e-12), fatigue.SERIES_BELOW]])
    assert fatigue.accrued_fraction(0.0) == 1.0
    assert np.allclose(fatigue.accrued_fraction(r), -np.expm1(-r) / r, rtol=2e-12, atol=0)


def test_steps_to_initiation_against_the_steps_themselves():
    """From D = 0 under steady dD and dw the index first reaches 1 at the step after n = -ln(1 - 1/D*) / r; where
    D* <= 1 wear comes first and it never does."""
    increment, wear_m, depth = 1.0e-2, 2.0e-8, 1.0e-4  # D* = dD d_init / dw = 50
    n = float(fatigue.steps_to_initiation(increment, wear_m, depth))
    index, step = 0.0, 0
    while index < 1.0 and step < 10 * n:
        index = fatigue.damage_index_after_step(index, increment, wear_m, depth)
        step += 1
    assert step == math.ceil(n)
    assert fatigue.steady_damage_index(1.0e-4, 2.0e-8, depth) == pytest.approx(0.5, rel=1e-15)
    assert fatigue.steps_to_initiation(1.0e-4, 2.0e-8, depth) == math.inf  # D* = 0.5: wear comes first
    assert fatigue.steps_to_initiation(0.0, 0.0, depth) == math.inf
