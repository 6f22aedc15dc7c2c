"""The wear engine: wear in the kernel against closed forms and its NumPy twin, the wear loop's
conservation, stability, convergence and resume, and the paper's central finding."""

import dataclasses

import numpy as np
import pytest

from diffwear_ti import ParameterError, Study, Variant
from diffwear_ti.core.constants import HV_TO_PA
from diffwear_ti.engine import layouts, section_grid
from diffwear_ti.physics import hertz, slip, static_contact
from diffwear_ti.physics import wear as pw
from diffwear_ti.results.result import StudyResult
from diffwear_ti.runs.runner import run_configs
from diffwear_ti.study.run import run_study


def with_numerics(config, **changes):
    return config.replace(numerics=dataclasses.replace(config.numerics, **changes))


@pytest.fixture(scope="module")
def steady(taichi_cpu, paper):
    """Constant load (co-running track on a flat rail) and constant creepage: a closed-form case."""
    from diffwear_ti.engine.host import DynamicsEngine

    cfg = with_numerics(paper, track_model="co_running")
    return DynamicsEngine(cfg)


def steady_vehicle(paper, name="passenger_loco"):
    return dataclasses.replace(paper.vehicle(name), traction_mode="constant_creepage", creepage=1e-3)


def closed_form_wear(config, vehicle, hardness_hv, xi=1e-3):
    """k/H * integral of p s over the patch, per passage (m), at the static load."""
    patch = static_contact.static_patch(config, vehicle)
    a, b, p0 = patch["a_m"], patch["b_m"], patch["p0_pa"]
    cx = float(hertz.strip_slip_coefficient(a / b, config.rail.poisson_ratio))
    k_slip = slip.slip_gradient(
        p0, a, config.contact.friction_coefficient, config.rail.shear_modulus_pa, config.rail.poisson_ratio, cx
    )
    integral = slip.pressure_slip_antiderivative(a, p0, a, xi / k_slip, xi, k_slip)
    return config.wear.k_mild * integral / (hardness_hv * HV_TO_PA)


def test_flat_homogeneous_wear_is_uniform_and_exact(steady, paper):
    from diffwear_ti.physics.filters import contact_filter
    from diffwear_ti.study.traffic import filter_cutoff_m

    cases = [(steady_vehicle(paper, name), None, None, 0) for name in ("passenger_loco", "freight_loco")]
    members, rows = steady.build(cases)
    n = steady.section.n_points
    result = steady.run(members, rows, record=False, hardness_hv=np.full((1, n), 274.0))
    axles = np.array([[v.axles_per_mgt() for v, *_ in cases]])
    total = steady.sum_wear(result, np.array([[0, 1]]), axles)[0]
    expected = sum(closed_form_wear(steady.config, v, 274.0) * a for (v, *_), a in zip(cases, axles[0]))
    assert np.allclose(total, expected, rtol=1e-6, atol=0)
    filtered = contact_filter(
        total, steady.section.grid_spacing_m, filter_cutoff_m(steady.config, steady.config.vehicles[0])
    )
    assert np.allclose(filtered, expected, rtol=1e-6, atol=0)


def test_kernel_wear_equals_numpy_twin(steady, paper):
    from diffwear_ti.physics.profiles import weld_repair_hardness

    veh = steady_vehicle(paper)
    members, rows = steady.build([(veh, None, None, 0)])
    x_sec = steady.section.section_x()
    hardness = weld_repair_hardness(x_sec, 274.0, 0.05, 120.0, steady.section.weld_m, 0.03)[None, :]
    result = steady.run(members, rows, record_every=1, hardness_hv=hardness)
    rec = result.records
    twin = np.zeros(steady.section.n_points)
    cfg = steady.config
    start = steady.section.start_m - section_grid.RUN_OUT_M
    for k in range(1, rec["x_wheel_m"].shape[1]):
        xw = rec["x_wheel_m"][0, k]
        if not np.isfinite(xw) or xw < start:
            continue
        vals = section_grid.row_values(rows[0], steady.section.row_x0_m, steady.section.grid_spacing_m, xw)
        a, p0, xi = rec["a_m"][0, k], rec["p0_pa"][0, k], rec["creepage"][0, k]
        k_slip = (
            2
            * (1 - cfg.rail.poisson_ratio)
            * cfg.contact.friction_coefficient
            * p0
            / (vals[layouts.CONTACT_ROW.cx] * cfg.rail.shear_modulus_pa * a)
        )
        pos, vol = pw.step_wear_volumes(
            rec["x_contact_m"][0, k],
            p0,
            a,
            xi,
            k_slip,
            veh.speed_m_s,
            steady.dt_s,
            cfg.contact.friction_coefficient,
            lambda x: np.interp(x, x_sec, hardness[0]),
            cfg.wear,
        )
        pw.deposit(twin, steady.section.start_m, steady.section.grid_spacing_m, pos, vol, veh.speed_m_s * steady.dt_s)
    assert np.max(np.abs(result.wear[0] - twin)) < 1e-9 * np.max(twin)


def test_wear_and_recording_are_values_of_one_compiled_kernel(steady, paper, monkeypatch):
    """Whether a launch wears and records is a launch value: a passage recorded without wear, worn without
    records, and both, launch one compiled kernel (no compile when only what a launch keeps changes), and each
    keeps the same bits as the others where they keep the same thing."""
    from diffwear_ti.engine import kernel

    primal = kernel.integrate._primal  # Taichi's compiled-kernel holder: each switch set is a key of its own
    materialize, keys = type(primal).materialize, []

    def materialize_and_note(self, key=None, args=None, arg_features=None):
        if self is primal:
            keys.append(key)
        return materialize(self, key=key, args=args, arg_features=arg_features)

    monkeypatch.setattr(type(primal), "materialize", materialize_and_note)
    members, rows = steady.build([(steady_vehicle(paper), None, None, 0)])
    hardness = np.full((1, steady.section.n_points), 274.0)
    recorded = steady.run(members, rows, record=True)
    worn = steady.run(members, rows, record=False, hardness_hv=hardness, share_run_in=False)
    both = steady.run(members, rows, record=True, hardness_hv=hardness)
    assert len(keys) == 3 and len(set(keys)) == 1
    assert recorded.wear_buffer is None and worn.records == {}
    assert np.array_equal(both.wear, worn.wear)
    assert all(np.array_equal(both.records[k], recorded.records[k], equal_nan=True) for k in recorded.records)


def test_doubled_hardness_halves_wear(steady, paper):
    veh = steady_vehicle(paper)
    members, rows = steady.build([(veh, None, None, 0)])
    x = steady.section.section_x() - steady.section.start_m
    hardness = np.where(x < 0.5, 274.0, 548.0)[None, :]
    w = steady.run(members, rows, record=False, hardness_hv=hardness).wear[0]
    soft = w[(x > 0.1) & (x < 0.4)].mean()
    hard = w[(x > 0.6) & (x < 0.9)].mean()
    assert hard / soft == pytest.approx(0.5, rel=1e-4)


def test_frictional_work_law_in_the_kernel(steady, paper):
    from diffwear_ti.engine.host import DynamicsEngine

    cfg = steady.config.replace(wear=dataclasses.replace(steady.config.wear, law="frictional_work"))
    eng = DynamicsEngine(cfg, track=steady.track)
    veh = steady_vehicle(paper)
    w = eng.run(
        *eng.build([(veh, None, None, 0)]), record=False, hardness_hv=np.full((1, eng.section.n_points), 274.0)
    ).wear[0]
    # k_fw mu integral of p s: the same closed form, with the frictional-work rate for k/H
    archard = closed_form_wear(cfg, veh, 274.0)
    expected = (
        archard
        / cfg.wear.k_mild
        * (274.0 * HV_TO_PA)
        * cfg.wear.frictional_work_rate_m2_n
        * cfg.contact.friction_coefficient
    )
    assert np.allclose(w, expected, rtol=1e-6, atol=0)


def test_placement_options_keep_volume(steady, paper):
    from diffwear_ti.engine.host import DynamicsEngine

    veh = steady_vehicle(paper)
    n = steady.section.n_points
    hardness = np.full((1, n), 274.0)
    base = steady.run(*steady.build([(veh, None, None, 0)]), record=False, hardness_hv=hardness).wear[0]
    for change in ({"placement": "contact_point"}, {"geometric_shift": False}):
        cfg = steady.config.replace(wear=dataclasses.replace(steady.config.wear, **change))
        other = DynamicsEngine(cfg, track=steady.track)
        w = other.run(*other.build([(veh, None, None, 0)]), record=False, hardness_hv=hardness).wear[0]
        inner = slice(200, -200)
        assert w[inner].sum() == pytest.approx(base[inner].sum(), rel=1e-3)


def short_study(paper, variants, total_mgt, **numerics):
    cfg = paper.replace(variants=tuple(variants), study=Study(total_mgt=total_mgt))
    return with_numerics(cfg, **numerics) if numerics else cfg


WELD70 = Variant(name="l70", hardness_model="weld_repair", variation_length_m=0.07, magnitude_hv=140.0)
WELD10 = Variant(name="l10", hardness_model="weld_repair", variation_length_m=0.01, magnitude_hv=140.0)
FLAT = Variant(name="flat")


@pytest.fixture(scope="module")
def weld_50(taichi_cpu, paper):
    return run_study(short_study(paper, [WELD70, WELD10, FLAT], 50.0))


def test_lambda_10_wears_far_less_differentially_than_70(weld_50):
    dev = weld_50.metrics["vertical_deviation_mm"][-1]
    assert dev[1] < 0.2 * dev[0]
    assert dev[0] > 0.05  # the 70 mm case forms a real pattern


def test_no_step_at_the_section_ends(weld_50, paper, engine):
    """The dynamics sees the rail beyond the section at the level of the nearest section end."""
    z = weld_50.profiles_m[-1, 0]
    row = section_grid.contact_row(z, paper, paper.vehicles[0], engine.section)
    zc = row[layouts.CONTACT_ROW.zc_m]
    m = engine.section.row_margin_points
    assert np.allclose(zc[: m - 5], z[0], rtol=0, atol=1e-12)
    assert np.allclose(zc[-m + 5 :], z[-1], rtol=0, atol=1e-12)
    assert np.max(np.abs(np.diff(zc))) <= 1.05 * np.max(np.abs(np.diff(z))) + 1e-12


def test_worn_volume_is_the_traffic_s(weld_50):
    """Each step's mean wear is what the traffic's passages remove, whatever the filter does."""
    mean_step = weld_50.wear_m.mean(axis=2)
    assert np.all(mean_step > 0)
    assert np.allclose(mean_step[:, 2], mean_step[0, 2], rtol=2e-3)  # flat rail: steady


def short_wave_amplitude_m(profile, dx, cutoff):
    z = profile - np.polyval(np.polyfit(np.arange(profile.size), profile, 1), np.arange(profile.size))
    spec = np.abs(np.fft.rfft(z * np.hanning(z.size))) * 2 / (0.5 * z.size)
    k = np.fft.rfftfreq(z.size, d=dx)
    return spec[k > 1.0 / cutoff].max()


def test_flat_rail_stable_for_150_mgt(taichi_cpu, paper):
    from diffwear_ti.study.traffic import filter_cutoff_m

    result = run_study(short_study(paper, [FLAT, WELD70], 150.0))
    dx = paper.numerics.grid_spacing_m
    cutoff = min(filter_cutoff_m(paper, v) for v in paper.vehicles)
    for v in range(2):
        assert short_wave_amplitude_m(result.profiles_m[-1, v], dx, cutoff) < 1e-6
    # the flat rail's pattern repeats with the sleepers (the section's ends, held level, bend it a little)
    x = result.x_m
    z = result.profiles_m[-1, 0]
    z = z - np.polyval(np.polyfit(x, z, 1), x)
    shift = round(paper.track.sleeper_spacing_m / dx)
    assert np.corrcoef(z[:-shift][500:], z[shift:][500:])[0, 1] > 0.9
    assert result.diagnostics["two_point_contact"][:, 0].max() == 0


@pytest.mark.parametrize("change", [{"grid_spacing_m": 1e-4}, {"time_step_s": 1e-5}])
def test_resolution_converged_at_50_mgt(taichi_cpu, paper, weld_50, change):
    fine = run_study(short_study(paper, [WELD70], 50.0, **change))
    base = weld_50.profiles_m[-1, 0]
    x_base = weld_50.x_m
    other = np.interp(x_base, fine.x_m, fine.profiles_m[-1, 0])
    shape_diff = (other - other.mean()) - (base - base.mean())
    max_dev = weld_50.metrics["vertical_deviation_mm"][-1, 0] * 1e-3
    assert np.max(np.abs(shape_diff)) < 0.01 * max_dev
    assert other.mean() == pytest.approx(base.mean(), rel=5e-3)


def test_half_mgt_steps_agree(taichi_cpu, paper, weld_50):
    half = run_study(short_study(paper, [WELD70], 50.0, wear_step_mgt=0.5))
    a = half.metrics["vertical_deviation_mm"][-1, 0]
    b = weld_50.metrics["vertical_deviation_mm"][-1, 0]
    assert abs(a - b) / b < 0.02


def test_resume_equals_uninterrupted(taichi_cpu, paper, tmp_path):
    cfg = short_study(paper, [WELD70, FLAT], 6.0)
    full = run_study(cfg)
    stop = int(np.random.default_rng().integers(1, 6))
    partial = run_study(cfg, checkpoint_dir=tmp_path, stop_after_steps=stop)
    assert partial.wear_m.shape[0] == stop
    resumed = run_study(cfg, checkpoint_dir=tmp_path, resume=True)
    assert np.array_equal(resumed.profiles_m, full.profiles_m)
    assert np.array_equal(resumed.mgt, full.mgt)
    for name in full.metrics:
        assert np.array_equal(resumed.metrics[name], full.metrics[name])
    with pytest.raises(ValueError, match="another config"):
        run_study(short_study(paper, [WELD70], 6.0), checkpoint_dir=tmp_path, resume=True)


def test_result_file_round_trip(weld_50, tmp_path):
    path = tmp_path / "result.npz"
    weld_50.save(path)
    back = StudyResult.load(path)
    assert back.config == weld_50.config
    assert np.array_equal(back.profiles_m, weld_50.profiles_m)
    assert set(back.metrics) == set(weld_50.metrics) and set(back.diagnostics) == set(weld_50.diagnostics)


def test_max_depth_steps(taichi_cpu, paper):
    cfg = short_study(paper, [WELD70], 3.0).replace(
        study=Study(total_mgt=3.0, step_mode="max_depth", max_step_depth_m=2e-6)
    )
    result = run_study(cfg)
    assert np.max(result.wear_m) == pytest.approx(2e-6, rel=1e-9)
    assert result.mgt[-1] == pytest.approx(3.0)


def test_bad_study_input_refused(taichi_cpu, paper, tmp_path):
    """The runner checks a config before its wear loop starts."""
    bad = tmp_path / "h.csv"
    bad.write_text("0,274\n500,-3\n1000,274\n")
    with pytest.raises(ValueError, match="h.csv: hardness traverse: reads -3 HV at 500 mm"):
        run_configs(short_study(paper, [Variant(hardness_model="csv", hardness_csv=str(bad))], 1.0))
    with pytest.raises(ValueError, match="magnitude_hv"):
        run_configs(short_study(paper, [Variant(hardness_model="weld_repair", magnitude_hv=600.0)], 1.0))
    with pytest.raises(ParameterError, match="numerics.wear_step_mgt"):
        with_numerics(paper, wear_step_mgt=0.0)
    data = paper.to_dict()
    data["vehicle"][0]["tonnage_share"] = 0.9
    with pytest.raises(ParameterError, match="tonnage_share"):
        type(paper).from_dict(data)


def test_monte_carlo_traffic_reproducible(taichi_cpu, paper, tmp_path):
    from diffwear_ti import Traffic

    cfg = short_study(paper, [WELD70], 4.0).replace(
        traffic=Traffic(samples_per_vehicle=3, speed_cv=0.1, axle_load_cv=0.05, torque_cv=0.2, friction_cv=0.1, seed=11)
    )
    a = run_study(cfg)
    partial = run_study(cfg, checkpoint_dir=tmp_path, stop_after_steps=2)
    b = run_study(cfg, checkpoint_dir=tmp_path, resume=True)
    assert partial.wear_m.shape[0] == 2
    assert np.array_equal(a.profiles_m, b.profiles_m)
    other_seed = run_study(cfg.replace(traffic=dataclasses.replace(cfg.traffic, seed=12)))
    assert not np.array_equal(a.profiles_m, other_seed.profiles_m)
    # the mean wear is the traffic's to within the sampling spread of 1/axle load
    nominal = run_study(short_study(paper, [WELD70], 4.0))
    assert a.metrics["mean_wear_mm"][-1, 0] == pytest.approx(nominal.metrics["mean_wear_mm"][-1, 0], rel=0.15)


def test_drawn_vehicles_have_their_rotational_step_checked_once_a_step(taichi_cpu, paper, monkeypatch):
    """The variants of one realisation draw the same passages: the engine's check of the rotational step (which
    depends on the vehicle alone) is asked once a step for each vehicle drawn, in the order drawn, not once per
    variant (the Monte Carlo benchmark spent a tenth of its host time on the repeats)."""
    from diffwear_ti import Traffic
    from diffwear_ti.study.traffic import step_passages
    from diffwear_ti.study.wear_study import WearStudy

    cfg = short_study(paper, [WELD70, WELD10], 1.0).replace(
        traffic=Traffic(samples_per_vehicle=3, speed_cv=0.1, axle_load_cv=0.05, torque_cv=0.2, friction_cv=0.1, seed=11)
    )
    study = WearStudy(cfg)
    asked = []
    monkeypatch.setattr(study.engine, "check_time_step", lambda vehicles: asked.append(list(vehicles)))
    study.step_members(study.initial_profile_m, step=0)
    drawn = [p.vehicle for variant in study.variant_configs for p in step_passages(0, variant)]
    assert asked == [list(dict.fromkeys(drawn))]
    assert len(asked[0]) == len(drawn) // 2  # both variants drew the same six passages


COACH = {
    "name": "coach",
    "speed_km_h": 120.0,
    "axle_load_t": 10.0,
    "unsprung_mass_kg": 1200.0,
    "tractive_torque_n_m": 0.0,
    "wheel_inertia_kg_m2": 60.0,
    "wheel_radius_m": 0.40,
    "traction_mode": "free_wheel",
    "creepage": 0.0,
    "tonnage_share": 0.0,
}


def test_a_vehicle_of_zero_tonnage_changes_nothing(taichi_cpu, paper):
    """Issue 8: a free-rolling coach of zero share used to move the traffic's filter cut-off (its patch is the
    smallest) and with it every result; now the run is bit-identical to the run without it."""
    from diffwear_ti import Vehicle

    base = short_study(paper, [WELD10, WELD70], 3.0)
    with_coach = base.replace(vehicles=base.vehicles + (Vehicle(**COACH),))
    from same_result import assert_same_result

    assert_same_result(run_study(base), run_study(with_coach))


def test_each_vehicle_type_filtered_with_its_own_patch(taichi_cpu, paper):
    """The wear of mixed traffic is the share-weighted sum of each vehicle type's wear alone (to round-off):
    no vehicle's filter depends on who else is in the traffic. Each type's cut-off is its own 2 a0, unless
    wear.filter_cutoff_m overrides it."""
    from diffwear_ti.study.traffic import filter_cutoff_m
    from diffwear_ti.study.wear_study import WearStudy

    cfg = short_study(paper, [WELD10, WELD70], 1.0)
    shares = [v.tonnage_share for v in cfg.vehicles]
    alone = []
    for k in range(2):
        vehicles = tuple(dataclasses.replace(v, tonnage_share=float(i == k)) for i, v in enumerate(cfg.vehicles))
        study = WearStudy(cfg.replace(vehicles=vehicles))
        alone.append(study.wear_per_mgt(study.initial_profile_m)[0])
    study = WearStudy(cfg)
    mixed = study.wear_per_mgt(study.initial_profile_m)[0]
    assert np.allclose(mixed, shares[0] * alone[0] + shares[1] * alone[1], rtol=1e-12, atol=0)
    patches = [2.0 * static_contact.static_patch(cfg, v)["a_m"] for v in cfg.vehicles]
    assert [filter_cutoff_m(cfg, v) for v in cfg.vehicles] == patches and patches[0] != patches[1]
    fixed = cfg.replace(wear=dataclasses.replace(cfg.wear, filter_cutoff_m=0.02))
    assert [filter_cutoff_m(fixed, v) for v in fixed.vehicles] == [0.02, 0.02]


def test_weld_metal_wear_factor(steady, paper):
    """variant.weld_wear_factor scales the wear coefficient in the weld metal only: a factor 2 doubles the
    steady wear well inside the repair (more than a patch from its fusion lines) and leaves the parent rail."""
    from diffwear_ti.study.variants import variant_wear_scale

    veh = steady_vehicle(paper)
    members, rows = steady.build([(veh, None, None, 0)])
    x = steady.section.section_x() - steady.section.start_m
    hardness = np.full((1, x.size), 274.0)
    repair = Variant(hardness_model="weld_repair", magnitude_hv=0.0, repair_length_m=0.06, weld_wear_factor=2.0)
    scale = variant_wear_scale(repair, paper, x, hardness[0])[None, :]
    assert set(np.unique(scale)) == {1.0, 2.0}
    base = steady.run(members, rows, record=False, hardness_hv=hardness).wear[0].copy()
    weld = steady.run(members, rows, record=False, hardness_hv=hardness, wear_scale=scale).wear[0]
    a0 = static_contact.static_patch(paper, veh)["a_m"]
    deep = np.abs(x - 0.5) < 0.03 - 1.5 * a0
    parent = np.abs(x - 0.5) > 0.03 + 1.5 * a0
    assert np.allclose(weld[deep], 2.0 * base[deep], rtol=1e-12, atol=0)
    assert np.array_equal(weld[parent], base[parent])
    # an all-ones scale is no scale at all, bit for bit (the kernel does not even read it)
    ones = steady.run(members, rows, record=False, hardness_hv=hardness, wear_scale=np.ones_like(scale)).wear[0]
    assert np.array_equal(ones, base)


def test_hardness_dependent_wear_coefficient(steady, paper):
    """k(H) = k (H/H0)^-n on top of Archard's 1/H: on a rail twice as hard as the parent, the wear is 2^-n times
    the n = 0 wear (n = 0 is the paper's law and runs the unscaled kernel)."""
    from diffwear_ti.study.variants import variant_wear_scale

    veh = steady_vehicle(paper)
    members, rows = steady.build([(veh, None, None, 0)])
    x = steady.section.section_x() - steady.section.start_m
    hardness = np.full((1, x.size), 548.0)
    base = steady.run(members, rows, record=False, hardness_hv=hardness).wear[0].copy()
    for n in (0.5, 2.0):
        cfg = paper.replace(wear=dataclasses.replace(paper.wear, hardness_exponent=n))
        scale = variant_wear_scale(Variant(), cfg, x, hardness[0])[None, :]
        worn = steady.run(members, rows, record=False, hardness_hv=hardness, wear_scale=scale).wear[0]
        assert np.allclose(worn, 2.0**-n * base, rtol=1e-12, atol=0)
    assert np.all(variant_wear_scale(Variant(), paper, x, hardness[0]) == 1.0)


def test_runaway_causes_in_order_and_kept():
    """A step's runaway cause: loss of contact before two-point contact before growth; a stopped variant keeps
    its cause; none where the step stayed valid (the codes index results.schema.RUNAWAY_CAUSES from 1)."""
    from diffwear_ti.results.schema import RUNAWAY_CAUSES
    from diffwear_ti.study.run import runaway_causes

    assert RUNAWAY_CAUSES == ("loss_of_contact", "two_point_contact", "growth")
    configs = [Study(max_growth_mm_per_mgt=0.05)] * 5
    configs = [type("C", (), {"study": s})() for s in configs]
    diagnostics = {
        "loss_of_contact": np.array([1.0, 0.0, 0.0, 1.0, 0.0]),
        "two_point_contact": np.array([1.0, 1.0, 0.0, 0.0, 0.0]),
    }
    growth = np.array([1.0, 1.0, 1.0, 0.0, 0.01])
    stopped = np.array([0, 0, 0, 0, 2])
    assert runaway_causes(stopped, diagnostics, growth, configs).tolist() == [1.0, 2.0, 3.0, 1.0, 2.0]


def test_growth_beyond_the_bound_stops_the_variant(taichi_cpu, paper):
    """With a growth bound of 1e-3 mm/MGT, between the weld repair's (3e-3) and the flat rail's (1.2e-4), the
    repair stops after its first step and the flat rail runs on; a study whose every variant stopped ends
    there."""
    cfg = short_study(paper, [WELD70, FLAT], 3.0)
    cfg = cfg.replace(study=dataclasses.replace(cfg.study, max_growth_mm_per_mgt=1e-3))
    result = run_study(cfg)
    assert result.diagnostics["runaway_cause"][:, 0].tolist() == [3.0, 3.0, 3.0]
    assert result.diagnostics["runaway_cause"][:, 1].tolist() == [0.0, 0.0, 0.0]
    assert np.array_equal(result.profiles_m[3, 0], result.profiles_m[1, 0])
    alone = run_study(cfg.replace(variants=(WELD70,)))
    assert alone.mgt.tolist() == [0.0, 1.0]


def test_a_drawn_friction_coefficient_sets_the_starting_creepage(paper):
    """A passage drawn with its own friction coefficient starts at the steady creepage for that coefficient
    (the fixed creepage of constant_creepage traction too), not the config's nominal one."""
    from diffwear_ti.engine.layouts import MEMBER
    from diffwear_ti.engine.member_rows import member_parameters

    section = section_grid.SectionGeometry.from_config(paper, paper.numerics.model_bays * paper.track.sleeper_spacing_m)
    for mode in ("constant_torque", "constant_creepage"):
        vehicle = dataclasses.replace(paper.vehicles[0], traction_mode=mode, creepage=0.0)
        drawn = member_parameters(paper, vehicle, section, 2e-5, 0, friction_coefficient=0.2)
        expected = static_contact.steady_creepage(paper, vehicle, 0.2)
        assert drawn[MEMBER.creepage] == expected
        assert expected != static_contact.steady_creepage(paper, vehicle)  # the nominal mu = 0.3 differs
        assert drawn[MEMBER.friction_coefficient] == 0.2


def test_a_coefficient_scale_sweep_shares_one_launch_and_scales_the_wear(taichi_cpu, paper):
    """wear.coefficient_scale multiplies every wear coefficient: its variants run in one launch (it acts through
    the variant's wear factor), a factor 2 doubles the first step's wear to the bit (scaling by 2 is exact in
    binary arithmetic, the filter is linear), and 1 is the law as given."""
    from diffwear_ti.config.sharing import engine_keys
    from diffwear_ti.runs.sweep import plan

    data = paper.to_dict()
    data["variant"] = [
        {"name": "weld", "hardness_model": "weld_repair", "variation_length_m": 0.05, "magnitude_hv": 140.0}
    ]
    data["study"] = {"total_mgt": 2.0}
    data["sweep"] = {"wear.coefficient_scale": [1.0, 2.0], "wear.hardness_exponent": [0.0, 0.5]}
    run_plan = plan(data)
    assert len(run_plan.groups) == 1 and engine_keys(run_plan.configs[0]) == engine_keys(run_plan.configs[3])
    result = run_configs(data)
    scale, exponent = result.swept["wear.coefficient_scale"], result.swept["wear.hardness_exponent"]
    for n in (0.0, 0.5):
        one, two = (next(v for v in range(4) if scale[v] == s and exponent[v] == n) for s in (1.0, 2.0))
        assert np.array_equal(result.wear_m[0, two], 2.0 * result.wear_m[0, one])
    plain = run_configs({k: v for k, v in data.items() if k != "sweep"})
    assert np.array_equal(
        plain.wear_m[:, 0], result.wear_m[:, next(v for v in range(4) if scale[v] == 1.0 and exponent[v] == 0.0)]
    )
