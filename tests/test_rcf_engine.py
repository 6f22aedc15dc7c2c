"""Rolling contact fatigue in the kernel (fatigue.enabled): the Taichi twins of physics.fatigue against their
references, and a steady passage's damage and fatigue index rows against the references of its own records."""

import dataclasses

import numpy as np
import pytest
import taichi as ti

from diffwear_ti import Fatigue
from diffwear_ti.physics import fatigue
from diffwear_ti.physics import plasticity as pl

EPS = np.finfo(float).eps


@ti.kernel
def twins(
    traction: ti.types.ndarray(),
    normal: ti.types.ndarray(),
    a: ti.types.ndarray(),
    b: ti.types.ndarray(),
    k: ti.types.ndarray(),
    tgamma: ti.types.ndarray(),
    fi_out: ti.types.ndarray(),
    damage_out: ti.types.ndarray(),
    threshold: ti.f64,
    peak: ti.f64,
    zero: ti.f64,
    peak_damage: ti.f64,
):
    for i in range(traction.shape[0]):
        fi_out[i] = fatigue.fi_surface_ti(traction[i], normal[i], a[i], b[i], k[i])
        damage_out[i] = fatigue.tgamma_damage_per_axle_ti(tgamma[i], threshold, peak, zero, peak_damage)


def test_taichi_twins_match_the_references(taichi_cpu):
    rng = np.random.default_rng(7)
    n = 5000
    traction = rng.uniform(-60e3, 60e3, n)
    normal = rng.uniform(20e3, 150e3, n)
    a, b = rng.uniform(3e-3, 9e-3, (2, n))
    k = pl.shear_yield_pa(rng.uniform(200.0, 450.0, n))
    tgamma = np.concatenate([rng.uniform(0.0, 250.0, n - 4), [15.0, 65.0, 175.0, 40.0]])
    params = Fatigue()
    fi_out, damage_out = np.zeros(n), np.zeros(n)
    twins(
        traction,
        normal,
        a,
        b,
        k,
        tgamma,
        fi_out,
        damage_out,
        params.tgamma_threshold_n,
        params.tgamma_peak_n,
        params.tgamma_zero_n,
        params.peak_damage_per_axle,
    )
    fi_ref = fatigue.fi_surface(traction, normal, a, b, k)
    damage_ref = fatigue.tgamma_damage(tgamma, params)
    # the same float64 operations up to their order: a few ulps of the terms' size
    assert np.allclose(fi_out, fi_ref, rtol=0, atol=8 * EPS * (np.abs(fi_ref) + 2.0))
    assert np.allclose(damage_out, damage_ref, rtol=0, atol=8 * EPS * params.peak_damage_per_axle)
    assert np.any(damage_ref == 0) and np.any(damage_ref > 0.5 * params.peak_damage_per_axle)


@pytest.fixture(scope="module")
def steady_fatigue(taichi_cpu, paper):
    """The co-running track (constant load on a flat rail), a wheel at a constant creepage large enough for
    T gamma over the damage threshold, with the fatigue on; the passage recorded and wearing."""
    from diffwear_ti.engine.host import DynamicsEngine

    cfg = paper.replace(
        numerics=dataclasses.replace(paper.numerics, track_model="co_running"), fatigue=Fatigue(enabled=True)
    )
    engine = DynamicsEngine(cfg)
    vehicle = dataclasses.replace(paper.vehicle("passenger_loco"), traction_mode="constant_creepage", creepage=2e-3)
    members, rows = engine.build([(vehicle, None, None, 0)])
    n = engine.section.n_points
    hardness = np.full((1, n), 274.0)
    return engine, engine.run(members, rows, record=True, hardness_hv=hardness, share_run_in=False), hardness


def over_section(engine, records):
    x = records["x_contact_m"][0]
    return (x > engine.section.start_m) & (x < engine.section.start_m + engine.section.length_m)


def test_steady_passage_damage_is_one_passage_s(steady_fatigue, paper):
    """Where the load and creepage are steady every section point gets d(T gamma) of the step's records once:
    the deposit's weights over a passage sum to one."""
    engine, result, _ = steady_fatigue
    rec = result.records
    inside = over_section(engine, rec)
    tgamma = fatigue.wear_number_n(rec["creep_force_n"][0][inside], rec["creepage"][0][inside])
    expected = fatigue.tgamma_damage(tgamma, paper.fatigue)
    assert np.ptp(expected) < 1e-9 * expected.mean() and expected.mean() > 0  # steady, above the threshold
    damage = result.damage[0][5:-5]  # away from the section ends
    assert np.allclose(damage, expected.mean(), rtol=1e-9, atol=0)


def test_steady_passage_fatigue_index_is_the_records(steady_fatigue, paper):
    """Each point's largest FI_surf of the passage, at the mean yield law and at the law a standard error lower,
    is the NumPy twin's (fatigue.fi_surface_at_yield_laws) of the step records' largest."""
    engine, result, hardness = steady_fatigue
    rec = result.records
    inside = over_section(engine, rec)
    by_law = fatigue.fi_surface_at_yield_laws(
        rec["creep_force_n"][0][inside],
        rec["normal_force_n"][0][inside],
        rec["a_m"][0][inside],
        rec["b_m"][0][inside],
        hardness[0, 0],
        1e6 * paper.plasticity.yield_intercept_mpa,
        1e6 * paper.plasticity.yield_slope_mpa_per_hv,
        1e6 * paper.plasticity.yield_standard_error_mpa,
    )
    assert result.fi_surface.shape[1] == len(pl.YIELD_LAWS)
    for law, fi in enumerate(by_law):
        assert np.allclose(result.fi_surface[0, law][5:-5], fi.max(), rtol=0, atol=1e-9)
    assert np.all(result.fi_surface[0, 1][5:-5] > result.fi_surface[0, 0][5:-5])  # a weaker rail: nearer RCF


def test_fatigue_off_leaves_no_rows(taichi_cpu, paper):
    from diffwear_ti.engine.host import DynamicsEngine

    engine = DynamicsEngine(paper.replace(numerics=dataclasses.replace(paper.numerics, track_model="co_running")))
    members, rows = engine.build([(paper.vehicle("passenger_loco"), None, None, 0)])
    result = engine.run(members, rows, record=False, hardness_hv=np.full((1, engine.section.n_points), 274.0))
    assert result.damage is None and result.fi_surface is None
