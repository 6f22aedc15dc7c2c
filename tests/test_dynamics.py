"""The Taichi ensemble engine against the float64 Newmark reference and known dynamics."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from diffwear_ti.config import bounds
from diffwear_ti.contact.reference import run_reference_passage
from diffwear_ti.engine import layouts, member_rows, section_grid
from diffwear_ti.physics import profiles, static_contact


def vehicle(paper, name="passenger_loco", **changes):
    return dataclasses.replace(paper.vehicle(name), **changes)


def dip(engine, angle_rad, length_m=0.5):
    return profiles.dipped_weld(engine.section.section_x(), engine.section.weld_m, angle_rad, length_m)


def run_one(engine, veh, profile=None, record_every=1):
    members, rows = engine.build([(veh, profile, None)])
    return members, rows, engine.run(members, rows, record_every=record_every)


def reference(engine, members, rows, record_every=1):
    return run_reference_passage(
        engine.track,
        members[0],
        rows[0],
        engine.section.row_x0_m,
        engine.section.grid_spacing_m,
        engine.dt_s,
        record_every,
    )


def rms_difference(a, b, base):
    """RMS of a - b over the RMS of b's dynamic part (b - base): 1 % means 1 % of the force variation."""
    return np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean((b - base) ** 2))


def test_start_in_static_equilibrium(engine, paper):
    veh = paper.vehicle("passenger_loco")
    _members, _rows, result = run_one(engine, veh, record_every=100)
    x_c = result.records["x_contact_m"][0, 0]
    full = engine.track.rail_deflection(engine.track.static_deflection(x_c, veh.static_wheel_load_n), x_c)
    assert result.records["rail_deflection_m"][0, 0] == pytest.approx(full, rel=1e-9)
    assert result.records["normal_force_n"][0, 0] == veh.static_wheel_load_n
    assert result.records["creepage"][0, 0] == pytest.approx(static_contact.steady_creepage(paper, veh), rel=1e-12)


def test_smooth_rail_sleeper_passing_and_reference(engine, paper):
    veh = paper.vehicle("passenger_loco")
    members, rows, result = run_one(engine, veh)
    n = result.records["normal_force_n"][0]
    x = result.records["x_wheel_m"][0]
    p0 = veh.static_wheel_load_n
    settled = x > engine.section.path_start_m + 1.0
    assert np.mean(n[settled]) == pytest.approx(p0, rel=2e-3)
    # force maxima one sleeper bay apart: the sleeper-passing frequency V / 0.65 m
    i = np.flatnonzero(settled)
    peaks = [k for k in i[1:-1] if n[k] > n[k - 1] and n[k] >= n[k + 1]]
    spacing = np.diff(x[peaks])
    assert np.allclose(spacing, paper.track.sleeper_spacing_m, rtol=0.02)
    ref = reference(engine, members, rows)
    section = x >= engine.section.start_m
    assert rms_difference(n[section], ref["normal_force_n"][section], p0) < 0.01


def test_dipped_weld_matches_reference(engine, paper):
    veh = paper.vehicle("passenger_loco")
    members, rows, result = run_one(engine, veh, dip(engine, 0.01))
    ref = reference(engine, members, rows)
    x = result.records["x_wheel_m"][0]
    section = x >= engine.section.start_m
    for name in ("normal_force_n", "creepage"):
        eng_v, ref_v = result.records[name][0][section], ref[name][section]
        base = veh.static_wheel_load_n if name == "normal_force_n" else ref[name][0]
        assert rms_difference(eng_v, ref_v, base) < 0.01, name
    assert result.summary["max_normal_force_n"][0] > 1.5 * veh.static_wheel_load_n


def test_peak_force_rises_with_speed_and_dip_angle(engine, paper):
    cases = [(vehicle(paper, speed_km_h=s), dip(engine, 0.01), None) for s in (60.0, 100.0, 140.0)]
    cases += [(vehicle(paper), dip(engine, a), None) for a in (0.004, 0.008, 0.016)]
    members, rows = engine.build(cases)
    peak = engine.run(members, rows, record=False).summary["max_normal_force_n"]
    assert peak[0] < peak[1] < peak[2]
    assert peak[3] < peak[4] < peak[5]


def test_deep_dip_loses_contact_and_reports_it(engine, paper):
    veh = paper.vehicle("passenger_loco")
    members, rows, result = run_one(engine, veh, dip(engine, 0.04))
    assert result.summary["loss_of_contact_steps"][0] > 0
    flags = result.records["flags"][0].astype(int)
    lost = (flags & layouts.FLAG_LOSS_OF_CONTACT) > 0
    assert np.all(result.records["normal_force_n"][0][lost] == 0.0)
    # the reference loses contact at the same places
    ref = reference(engine, members, rows)
    ref_lost = (ref["flags"].astype(int) & layouts.FLAG_LOSS_OF_CONTACT) > 0
    assert abs(int(lost.sum()) - int(ref_lost.sum())) <= 0.05 * lost.sum() + 2
    gentle = run_one(engine, veh, dip(engine, 0.005), record_every=50)[2]
    assert gentle.summary["loss_of_contact_steps"][0] == 0


def test_constant_torque_creepage_rises_where_load_falls(engine, paper):
    from diffwear_ti.physics import creep

    veh = paper.vehicle("passenger_loco")
    result = run_one(engine, veh, dip(engine, 0.005))[2]
    rec = result.records
    section = rec["x_wheel_m"][0] >= engine.section.start_m
    n, xi = rec["normal_force_n"][0][section], rec["creepage"][0][section]
    assert np.corrcoef(n, xi)[0, 1] < -0.8  # the paper's Figure 6
    assert xi[np.argmin(n)] > xi[np.argmax(n)]
    # and it follows the quasi-static creepage the torque needs at the instantaneous load (with the
    # lag of the wheel's inertia)
    saturation = creep.saturation_creepage(
        n,
        rec["a_m"][0][section],
        rec["b_m"][0][section],
        paper.contact.friction_coefficient,
        paper.rail.shear_modulus_pa,
        paper.rail.poisson_ratio,
    )
    quasi_static = creep.carter_creepage(veh.tractive_force_n, n, saturation, paper.contact.friction_coefficient)
    assert np.corrcoef(quasi_static, xi)[0, 1] > 0.85
    # at 10 mrad the load falls below T / (mu R): no steady creepage exists there, the creepage rises further
    deep = run_one(engine, veh, dip(engine, 0.01))[2]
    assert deep.summary["min_normal_force_n"][0] * paper.contact.friction_coefficient < veh.tractive_force_n
    assert deep.summary["max_creepage"][0] > 1.3 * result.summary["max_creepage"][0]


def test_constant_creepage_and_free_wheel_keep_creepage(engine, paper):
    for mode in ("constant_creepage", "free_wheel"):
        veh = vehicle(paper, traction_mode=mode, creepage=1.2e-3)
        result = run_one(engine, veh, dip(engine, 0.01), record_every=10)[2]
        assert np.all(result.records["creepage"][0] == 1.2e-3)
        fx = result.records["creep_force_n"][0]
        assert np.std(fx) > 0  # the creep force follows the load


def test_constant_creepage_default_is_the_steady_one(engine, paper):
    veh = vehicle(paper, traction_mode="constant_creepage", creepage=0.0)
    result = run_one(engine, veh, record_every=100)[2]
    steady = static_contact.steady_creepage(paper, paper.vehicle("passenger_loco"))
    assert np.all(result.records["creepage"][0] == steady)


def test_constant_power_keeps_torque_times_speed(engine, paper):
    veh = vehicle(paper, traction_mode="constant_power")
    members, _rows, result = run_one(engine, veh, dip(engine, 0.01))
    omega = result.records["omega_rad_s"][0]
    fx = result.records["creep_force_n"][0]
    h = engine.dt_s
    # the explicit step: J (omega_{n+1} - omega_n) / h + R F_x,n = T_n
    torque = veh.wheel_inertia_kg_m2 * np.diff(omega) / h + veh.wheel_radius_m * fx[:-1]
    power = torque * omega[:-1]
    assert np.allclose(power, members[0, layouts.MEMBER.power_w], rtol=1e-6)
    assert np.ptp(torque) / veh.tractive_torque_n_m > 1e-4  # and the torque does vary


def test_rotation_step_is_stable_and_converged(engine, paper):
    veh = paper.vehicle("passenger_loco")
    bound = member_rows.rotation_stable_step_s(paper, veh)
    assert engine.dt_s < bound / 10
    slow = dataclasses.replace(veh, wheel_inertia_kg_m2=0.05)
    with pytest.raises(ValueError, match="numerics.time_step_s"):
        engine.build([(slow, None, None)])


def test_run_in_long_enough(engine, paper):
    veh = paper.vehicle("passenger_loco")
    members, rows = engine.build([(veh, dip(engine, 0.01), None)])
    longer_section = dataclasses.replace(engine.section, run_in_m=2 * engine.section.run_in_m)
    long_member = member_rows.member_parameters(paper, veh, longer_section, engine.dt_s, 0)
    both = engine.run(np.array([members[0], long_member]), rows)
    x0, x1 = both.records["x_wheel_m"]
    n0, n1 = both.records["normal_force_n"]
    grid = engine.section.section_x()[:-10]
    f0 = np.interp(grid, x0[np.isfinite(x0)], n0[np.isfinite(n0)])
    f1 = np.interp(grid, x1[np.isfinite(x1)], n1[np.isfinite(n1)])
    assert np.max(np.abs(f0 - f1)) < 1e-3 * veh.static_wheel_load_n


@pytest.mark.parametrize("change", ["time_step", "model_length", "cutoff"])
def test_peak_force_converged(engine, paper, change):
    from diffwear_ti.engine.host import DynamicsEngine

    veh = paper.vehicle("passenger_loco")
    members, rows = engine.build([(veh, dip(engine, 0.01), None)])
    base = engine.run(members, rows, record=False).summary["max_normal_force_n"][0]
    if change == "time_step":
        cfg = paper.replace(numerics=dataclasses.replace(paper.numerics, time_step_s=paper.numerics.time_step_s / 2))
        other = DynamicsEngine(cfg, track=engine.track)
    elif change == "model_length":
        cfg = paper.replace(numerics=dataclasses.replace(paper.numerics, model_bays=60))
        other = DynamicsEngine(cfg)
    else:
        other = DynamicsEngine(paper, track=engine.track, cutoff_hz=1.6 * paper.numerics.modal_cutoff_hz)
    m2, r2 = other.build([(veh, dip(other, 0.01), None)])
    refined = other.run(m2, r2, record=False).summary["max_normal_force_n"][0]
    assert abs(refined - base) / base < 0.005


def test_ensemble_equals_members_alone(engine):
    from ensemble_case import make_ensemble

    members, rows = make_ensemble(engine)
    together = engine.run(members, rows, record_every=25)
    for k in range(members.shape[0]):
        member = members[k : k + 1].copy()
        member[0, layouts.MEMBER.row] = 0
        row = int(members[k, layouts.MEMBER.row])
        alone = engine.run(member, rows[row : row + 1], record_every=25)
        for name in ("normal_force_n", "creepage", "rail_deflection_m"):
            a, b = alone.records[name][0], together.records[name][k]
            ok = np.isfinite(b)
            assert np.array_equal(a[: ok.sum()], b[ok]), (k, name)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 20000), min_size=0, max_size=60), st.integers(1, 8))
def test_thread_bins_deal_every_member_once_to_equal_work(steps, n_bins):
    """Longest first to the least loaded bin (Graham's LPT rule): every member in exactly one bin, in ascending
    index there, and the largest bin above the mean by less than the longest member (the rule's bound)."""
    work = np.array(steps, dtype=float)
    order, bins = member_rows.thread_bins(work, n_bins)
    assert sorted(order.tolist()) == list(range(len(work)))
    assert bins[0] == 0 and bins[-1] == len(work) and np.all(np.diff(bins) >= 0)
    assert len(bins) - 1 == min(n_bins, max(len(work), 1))
    loads = [work[order[bins[b] : bins[b + 1]]].sum() for b in range(len(bins) - 1)]
    if len(work) > len(bins) - 1:
        for b in range(len(bins) - 1):
            assert np.all(np.diff(order[bins[b] : bins[b + 1]]) > 0)
    if len(work):
        assert max(loads) - work.sum() / len(loads) <= work.max() + 1e-9
    again = member_rows.thread_bins(work, n_bins)
    assert np.array_equal(again[0], order) and np.array_equal(again[1], bins)


@settings(max_examples=60, deadline=None)
@given(n_members=st.integers(1, 50), n_modes=st.integers(1, 40), member_fastest=st.booleans(), axles=st.integers(1, 3))
def test_modal_layouts_are_permutations(n_members, n_modes, member_fastest, axles):
    """Either layout of the modal table gives every (member, mode, column) its own slot, and the GPU's puts
    neighbouring members side by side; of several wheels on one rail, each wheel's shape has two columns of its
    own after the single wheel's table (which is MODAL_STATE as it is)."""
    from diffwear_ti.engine.state import MODAL_STATE, modal_columns, modal_index, shape_column

    columns = modal_columns(axles)
    assert columns == MODAL_STATE.count + 2 * (axles - 1) and shape_column(axles - 1) + 2 == columns
    index = modal_index(n_members, n_modes, member_fastest, axles)
    assert np.array_equal(np.sort(index.ravel()), np.arange(n_members * n_modes * columns))
    if member_fastest:
        assert np.all(np.diff(index, axis=0) == 1)
    else:
        assert np.array_equal(index[0].ravel(), np.arange(n_modes * columns))


def test_thread_bins_one_member_a_bin_longest_first():
    order, bins = member_rows.thread_bins([3.0, 9.0, 5.0], 3)
    assert order.tolist() == [1, 2, 0] and bins.tolist() == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="n_bins"):
        member_rows.thread_bins([1.0], 0)
    with pytest.raises(ValueError, match="work"):
        member_rows.thread_bins([1.0, np.nan], 2)


def test_gpu_layout_gives_the_same_bits(engine):
    """The GPU's layout (each member its own bin, longest first; the modal table with members side by side;
    Taichi ndarrays, uploaded and read back), run here on the CPU, shared run-ins included, against the CPU's
    (one bin a thread, a member's modes together, NumPy arrays in place): records, wear and summaries are the
    same bits, so the layout is free to choose per device. The track's and the model's constant tables are the
    device's too (the nodal mode shapes a Taichi ndarray of vectors)."""
    from ensemble_case import ensemble_hardness, make_ensemble

    from diffwear_ti.engine.backend import KernelArrays
    from diffwear_ti.engine.launch import KernelLauncher

    members, rows = make_ensemble(engine)
    hardness = ensemble_hardness(engine)
    members[:, layouts.MEMBER.variant] = np.arange(members.shape[0]) % hardness.shape[0]
    bins_per_thread = engine.run(members, rows, record_every=25)
    worn = engine.run(members, rows, record=False, hardness_hv=hardness)
    wear, summary = worn.wear.copy(), worn.summary
    launcher = engine.launcher
    device = KernelLauncher(engine.config, engine.track, engine.basis, engine.section, engine.dt_s, KernelArrays(False))
    assert not isinstance(device.track_tables.mode_shapes, np.ndarray)
    host = launcher.cpu_threads, launcher.arrays, launcher.track_tables, launcher.model_tables
    launcher.cpu_threads, launcher.member_fastest = None, True
    launcher.arrays, launcher.track_tables, launcher.model_tables = (
        device.arrays,
        device.track_tables,
        device.model_tables,
    )
    engine.run_ins.clear()  # the run-ins too integrate in the GPU's layout
    try:
        one_a_bin = engine.run(members, rows, record_every=25)
        worn_alone = engine.run(members, rows, record=False, hardness_hv=hardness)
        assert not isinstance(worn_alone.wear_buffer, np.ndarray)
    finally:
        launcher.cpu_threads, launcher.arrays, launcher.track_tables, launcher.model_tables = host
        launcher.member_fastest = False
        engine.run_ins.clear()
    for name, value in bins_per_thread.records.items():
        assert np.array_equal(value, one_a_bin.records[name], equal_nan=True), name
    assert np.array_equal(wear, worn_alone.wear)
    for name, value in summary.items():
        assert np.array_equal(value, worn_alone.summary[name], equal_nan=True), name


def test_launches_beyond_32_bit_tables_are_refused_before_the_kernel(engine):
    """Members x their wear row (or modal state) and members x records must stay inside the kernel's 32-bit
    indices: one member more is refused with the reason, before anything is allocated or launched."""
    from ensemble_case import make_ensemble

    from diffwear_ti.engine.state import MODAL_STATE

    members, rows = make_ensemble(engine, n_members=1)
    per_member = max(engine.section.n_points, engine.basis.n_modes * MODAL_STATE.count)
    fits = bounds.INT32_MAX // per_member
    with pytest.raises(ValueError, match="32 bits"):
        engine.check_members(np.repeat(members, fits + 1, axis=0), rows)
    engine.check_members(np.repeat(members, fits, axis=0), rows)
    n_record = int(members[0, layouts.MEMBER.n_steps]) + 1
    too_many = bounds.INT32_MAX // (n_record * layouts.RECORD.count) + 1
    with pytest.raises(ValueError, match="record_every"):
        engine.run(np.repeat(members, too_many, axis=0), rows, record_every=1)


def test_same_results_with_one_and_two_threads(engine, tmp_path):
    from ensemble_case import make_ensemble, run_worker

    members, rows = make_ensemble(engine)
    two = engine.run(members, rows, record_every=25)
    one = run_worker(tmp_path / "one_thread.npz", threads=1)
    for name in ("normal_force_n", "creepage", "rail_deflection_m", "creep_force_n"):
        assert np.array_equal(one[name], two.records[name], equal_nan=True), name
    # the wear of every member and the per-variant sums are bit-identical too
    from ensemble_case import ensemble_groups, ensemble_hardness

    groups = ensemble_groups(members)
    worn = engine.run(members, rows, record=False, hardness_hv=ensemble_hardness(engine))
    assert np.array_equal(one["wear"], worn.wear)
    assert np.array_equal(one["total"], engine.sum_wear(worn, *groups))
    # and a whole study: contact-row kernel, shared run-in, per-vehicle filter, wear sums
    from ensemble_case import short_weld_study

    from diffwear_ti.study.run import run_study

    assert np.array_equal(one["study_profiles"], run_study(short_weld_study()).profiles_m)


def test_bad_input_refused_before_the_kernel(engine, paper):
    veh = paper.vehicle("passenger_loco")
    members, rows = engine.build([(veh, None, None)])
    with pytest.raises(ValueError, match="rows"):
        engine.run(members, rows[:, :, :-3])
    with pytest.raises(ValueError, match="profile_m"):
        section_grid.contact_row(np.zeros(10), paper, veh, engine.section)
    fast = members.copy()
    fast[0, layouts.MEMBER.speed_m_s] = 200.0  # 720 km/h
    with pytest.raises(ValueError, match="speed_m_s up to 200.0 m/s puts the sleeper-passing frequency"):
        engine.run(fast, rows)
    heavy = members.copy()
    heavy[0, layouts.MEMBER.static_load_n] = 1e6
    with pytest.raises(ValueError, match="wheel load"):
        engine.run(heavy, rows)
    bad_row = members.copy()
    bad_row[0, layouts.MEMBER.row] = 3
    with pytest.raises(ValueError, match="row index"):
        engine.run(bad_row, rows)
    nan = members.copy()
    nan[0, layouts.MEMBER.friction_coefficient] = np.nan
    with pytest.raises(ValueError, match="finite"):
        engine.run(nan, rows)


def test_co_running_track_tuned_to_the_beam(engine, paper):
    from diffwear_ti.engine.host import DynamicsEngine

    cfg = paper.replace(numerics=dataclasses.replace(paper.numerics, track_model="co_running"))
    simple = DynamicsEngine(cfg)
    assert simple.basis.n_modes == 2
    # the fit: within 3 dB RMS over 20-2000 Hz, static stiffness within 5 % of the beam's at mid-span
    assert simple.track.fit_error_db < 3.0
    beam_static = engine.track.rail_deflection(
        engine.track.static_deflection(engine.track.mid_span_m(), 1.0), engine.track.mid_span_m()
    )
    assert simple.track.static_compliance_m_n() == pytest.approx(beam_static, rel=0.05)
    veh = paper.vehicle("passenger_loco")
    members, rows = simple.build([(veh, dip(simple, 0.01), None)])
    result = simple.run(members, rows)
    ref = reference(simple, members, rows)
    section = result.records["x_wheel_m"][0] >= simple.section.start_m
    assert (
        rms_difference(
            result.records["normal_force_n"][0][section], ref["normal_force_n"][section], veh.static_wheel_load_n
        )
        < 0.01
    )
    # against the beam model: the dipped-weld peak force within 10 %, no sleeper-passing variation on a smooth rail
    beam_peak = engine.run(*engine.build([(veh, dip(engine, 0.01), None)]), record=False).summary["max_normal_force_n"]
    assert result.summary["max_normal_force_n"][0] == pytest.approx(beam_peak[0], rel=0.10)
    smooth = simple.run(*simple.build([(veh, None, None)]), record=False).summary
    assert smooth["max_normal_force_n"][0] - smooth["min_normal_force_n"][0] < 1e-6 * veh.static_wheel_load_n


def test_shared_run_in_equals_the_full_run_in(engine, paper):
    """Members started from the shared run-in state give the full passage's wear and summaries to 1e-9,
    on worn rails whose level at the section's start is not zero (the run-in ran at level 0)."""
    x = engine.section.section_x()
    hardness = np.stack(
        [profiles.weld_repair_hardness(x, 274.0, lam, 140.0, engine.section.weld_m, 0.03) for lam in (0.03, 0.07)]
    )
    cases = []
    for v, level in enumerate((-4e-5, 2e-5)):
        worn = level + profiles.cosine_irregularity(x, engine.section.weld_m, 0.07, -3e-5)
        for vehicle in paper.vehicles:
            cases.append((vehicle, worn, None, v))
    members, rows = engine.build(cases)
    full = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=False)
    full_wear = full.wear.copy()
    engine.run_ins.clear()  # the session's engine: count this test's run-ins only
    shared = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=True)
    assert np.max(np.abs(shared.wear - full_wear)) <= 1e-9 * np.max(np.abs(full_wear))
    for name in (
        "max_normal_force_n",
        "min_normal_force_n",
        "max_creepage",
        "min_creepage",
        "max_p0_pa",
        "subsurface_yield_mean_max_ratio",
        "above_shakedown_low_max_ratio",
    ):
        assert shared.summary[name] == pytest.approx(full.summary[name], rel=1e-9), name
    for name in ("steps", "loss_of_contact_steps", "two_point_steps", "subsurface_yield_mean_steps"):
        assert np.array_equal(shared.summary[name], full.summary[name]), name
    # the run-ins were integrated once per approach (two vehicles) and kept for the next call
    assert len(engine.run_ins) == 2


def test_default_run_in_converged_over_the_monte_carlo_range(engine, paper):
    """The default run-in keeps the section's contact force within 1e-4 P0 of a 6 m run-in at every corner
    of the sampled traffic (+-3 standard deviations of speed, axle load, torque and friction)."""
    import itertools

    cases, members, rows = [], [], []
    for vehicle in paper.vehicles:
        for s, load, torque, mu in itertools.product((0.7, 1.3), (0.85, 1.15), (0.4, 1.6), (0.7, 1.3)):
            cases.append(
                (
                    dataclasses.replace(
                        vehicle,
                        speed_km_h=vehicle.speed_km_h * s,
                        axle_load_t=vehicle.axle_load_t * load,
                        tractive_torque_n_m=vehicle.tractive_torque_n_m * torque,
                    ),
                    paper.contact.friction_coefficient * mu,
                )
            )
    flat = np.zeros(engine.section.n_points)
    for k, (veh, mu) in enumerate(cases):
        rows.append(section_grid.contact_row(flat, paper, veh, engine.section))
        for run_in in (paper.numerics.run_in_length_m, 6.0):
            members.append(
                member_rows.member_parameters(paper, veh, engine.section, engine.dt_s, k, mu, 0, run_in_m=run_in)
            )
    result = engine.run(np.array(members), np.array(rows), record_every=5, share_run_in=False)
    grid = engine.section.section_x()
    worst = 0.0
    for k, (veh, _) in enumerate(cases):
        forces = []
        for i in (2 * k, 2 * k + 1):
            ok = np.isfinite(result.records["x_wheel_m"][i])
            forces.append(np.interp(grid, result.records["x_wheel_m"][i][ok], result.records["normal_force_n"][i][ok]))
        worst = max(worst, np.max(np.abs(forces[0] - forces[1])) / veh.static_wheel_load_n)
    assert worst < 1e-4


def test_timoshenko_rail_matches_the_reference(taichi_cpu, paper):
    """On a Timoshenko rail the engine's dipped-weld passage matches the float64 Newmark passage on the same
    finite-element track (both use the element's interdependent shape functions at the contact point)."""
    from diffwear_ti.engine.host import DynamicsEngine

    cfg = paper.replace(track=dataclasses.replace(paper.track, rail_beam="timoshenko"))
    eng = DynamicsEngine(cfg)
    assert eng.basis.shear_parameter > 1.0
    veh = paper.vehicle("passenger_loco")
    members, rows, result = run_one(eng, veh, dip(eng, 0.01))
    ref = reference(eng, members, rows)
    x = result.records["x_wheel_m"][0]
    section = x >= eng.section.start_m
    n = result.records["normal_force_n"][0][section]
    assert rms_difference(n, ref["normal_force_n"][section], veh.static_wheel_load_n) < 0.01


@pytest.mark.parametrize("host", [True, False])
def test_kernel_arrays_keep_values_by_name(taichi_cpu, host):
    """NumPy arrays in place (the CPU's) or Taichi ndarrays (a GPU's): an upload holds its values, a name keeps
    its array while the shape and type hold, an unchanged upload is not copied again, and what comes back to
    the host is a copy; a constant table can hold one vector a row (the track's nodal mode shapes)."""
    from diffwear_ti.engine.backend import KernelArrays

    arrays = KernelArrays(host=host)
    values = np.arange(6.0).reshape(2, 3)
    first = arrays.upload("a", values)
    assert np.array_equal(KernelArrays.to_host(first), values)
    assert arrays.upload("a", 2 * values) is first and np.array_equal(KernelArrays.to_host(first), 2 * values)
    assert arrays.buffer("a", (3, 2)) is not first
    index = arrays.upload("i", np.array([3, -1], dtype=np.int64), np.int32)
    assert KernelArrays.to_host(index).dtype == np.int32 and list(KernelArrays.to_host(index)) == [3, -1]
    held = arrays.upload_unchanged("h", values)
    assert arrays.upload_unchanged("h", values.copy()) is held
    changed = arrays.upload_unchanged("h", values + 1.0)
    assert np.array_equal(KernelArrays.to_host(changed), values + 1.0)
    back = KernelArrays.to_host(changed)
    back[:] = 0.0
    assert np.array_equal(KernelArrays.to_host(changed), values + 1.0)
    vectors = arrays.constant(values, vectors=True)  # a table a kernel reads a row of as one vector
    assert np.array_equal(KernelArrays.to_host(vectors), values)
    if not host:
        assert tuple(vectors.shape) == (2,) and vectors.n == 3
