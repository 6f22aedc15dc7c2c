"""The Taichi kernel's passage of several wheels on one rail against the float64 bogie reference
(contact.bogie_reference), and what it reduces to: the single wheel where the wheels are far apart."""

import numpy as np
import pytest

from diffwear_ti.contact import bogie_reference
from diffwear_ti.engine import bogie_vehicle, layouts
from diffwear_ti.engine.layouts import MEMBER
from diffwear_ti.engine.member_rows import AxleLayout, member_parameters, with_axles
from diffwear_ti.physics import profiles


def dip(engine, angle_rad, length_m=0.5):
    return profiles.dipped_weld(engine.section.section_x(), engine.section.weld_m, angle_rad, length_m)


def bogie_members(members, axles, spacing_m, driven_mask=None, dt_s=2e-5, frame=None):
    """The members as bogies of ``axles`` wheels ``spacing_m`` apart (member_rows.with_axles), independent or on
    ``frame``."""
    driven = tuple(k + 1 for k in range(axles) if driven_mask is None or (driven_mask >> k) & 1)
    layout = AxleLayout(
        axles=axles,
        axle_spacing_m=spacing_m,
        suspension="independent" if frame is None else "bogie",
        driven_axles=driven,
        frame=frame,
    )
    return np.array([with_axles(member, layout, dt_s) for member in members])


FRAME = bogie_vehicle.BogieFrame(
    frame_mass_kg=2600.0, pitch_inertia_kg_m2=1400.0, primary_stiffness_n_m=1.2e6, primary_damping_n_s_m=1.0e4
)
"""Half a typical passenger bogie frame on its primary suspension (the vehicle keys' defaults)."""


def rms_difference(a, b, base):
    """RMS of a - b over the RMS of b's dynamic part (b - base): 1 % means 1 % of the force variation."""
    return np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean((b - base) ** 2))


@pytest.mark.parametrize(
    "axles, spacing, driven_mask, frame",
    [(2, 2.5, 3, None), (2, 2.5, 1, None), (2, 2.5, 3, FRAME), (3, 1.8, 5, FRAME)],
    ids=["independent, both driven", "independent, leading driven", "framed", "three framed"],
)
def test_bogies_match_the_bogie_reference(engine, paper, axles, spacing, driven_mask, frame):
    """Two wheels 2.5 m apart (and three 1.8 m apart) over a 10 mrad dipped weld, each on its constant P0 or on
    half a bogie frame: the kernel's forces and creepages of each wheel are the float64 Newmark bogie's within 1 %
    of their dynamic part (the single wheel's tolerance against its reference; the frame changes the force by
    7-8 % of it); an undriven wheel rolls free at zero creepage. The passages start 1.5 m before the section, not
    the config's 4.5 m: both sides start in the same equilibrium, so the comparison needs no run-in to converge
    (the differences, 6e-5 to 1.5e-3, are those of the 4.5 m run-in to three digits) and the float64 reference
    steps 40 % fewer times."""
    veh = paper.vehicle("passenger_loco")
    _, rows = engine.build([(veh, dip(engine, 0.01), None)])
    single = member_parameters(paper, veh, engine.section, engine.dt_s, 0, run_in_m=1.5)[np.newaxis]
    assert engine.dt_s == 2e-5
    members = bogie_members(single, axles, spacing, driven_mask, frame=frame)
    result = engine.run(members, rows)
    offsets = bogie_vehicle.axle_offsets_m(axles, spacing)
    driven = np.array([(driven_mask >> k) & 1 for k in range(axles)], dtype=bool)
    reference = bogie_reference.run_reference_bogie(
        engine.track,
        members[0],
        rows[0],
        engine.section.row_x0_m,
        engine.section.grid_spacing_m,
        engine.dt_s,
        offsets,
        frame,
        driven=driven,
        n_steps=int(members[0, MEMBER.n_steps]),
    )
    p0 = veh.static_wheel_load_n
    for k, wheel in enumerate(reference):
        x = result.records["x_wheel_m"][0, k]
        assert np.array_equal(x, wheel["x_wheel_m"])
        section = x >= engine.section.start_m
        force = result.records["normal_force_n"][0, k]
        assert rms_difference(force[section], wheel["normal_force_n"][section], p0) < 0.01, k
        creepage = result.records["creepage"][0, k]
        if driven[k]:
            assert rms_difference(creepage[section], wheel["creepage"][section], wheel["creepage"][0]) < 0.01, k
        else:
            assert np.all(creepage == 0.0)
    assert result.summary["max_normal_force_n"][0] == pytest.approx(
        max(np.max(w["normal_force_n"][w["x_wheel_m"] >= engine.section.start_m]) for w in reference), rel=2e-3
    )


def test_a_bogie_starts_in_the_whole_bogies_static_equilibrium(engine, paper):
    """Every wheel starts at P0, its rail deflected by both wheels' loads: the finite-element static deflection
    (the modes' and the residual's, its cross term between the wheels included: 3e-4 of the deflection 1.2 m
    apart), and a flat rail keeps it there but for sleeper passing."""
    veh = paper.vehicle("passenger_loco")
    single, rows = engine.build([(veh, None, None)])
    members = bogie_members(single, 2, 1.2)
    result = engine.run(members, rows, record_every=1000)
    p0 = veh.static_wheel_load_n
    x_c = result.records["x_contact_m"][0, :, 0]
    loads = sum(engine.track.load_vector(x, p0) for x in x_c)
    static = np.linalg.solve(engine.track.K, loads)
    for k in range(2):
        assert result.records["normal_force_n"][0, k, 0] == p0
        full = engine.track.rail_deflection(static, x_c[k])
        assert result.records["rail_deflection_m"][0, k, 0] == pytest.approx(full, rel=1e-9)
        assert np.nanmax(np.abs(result.records["normal_force_n"][0, k] - p0)) < 0.05 * p0


def test_axle_spacing_the_track_cannot_hold_is_refused_by_name(engine, paper):
    single, rows = engine.build([(paper.vehicle("passenger_loco"), None, None)])
    with pytest.raises(ValueError, match="axle_spacing_m"):
        engine.run(bogie_members(single, 2, 20.0), rows)
    with pytest.raises(ValueError, match="one axle count"):
        engine.run(np.concatenate([single, bogie_members(single, 2, 2.5)]), np.concatenate([rows, rows]))
    assert layouts.MEMBER.count == single.shape[1]


def test_bogies_share_run_ins_and_give_the_same_bits_in_any_layout(engine, paper):
    """Bogie members of two vehicles on worn rails of two hardness variants: started from their shared run-ins
    they wear as the full passages do (1e-9), and one member a bin in the GPU's modal layout gives the bits of
    the CPU's bins, wear, summaries and the per-variant sums."""
    from diffwear_ti.engine.backend import KernelArrays

    x = engine.section.section_x()
    hardness = np.stack(
        [profiles.weld_repair_hardness(x, 274.0, lam, 140.0, engine.section.weld_m, 0.03) for lam in (0.03, 0.07)]
    )
    cases = [
        (vehicle, level + profiles.cosine_irregularity(x, engine.section.weld_m, 0.07, -3e-5), None, v)
        for v, level in enumerate((-4e-5, 2e-5))
        for vehicle in paper.vehicles
    ]
    single, rows = engine.build(cases)
    members = bogie_members(single, 2, 2.5)
    full = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=False)
    full_wear = full.wear.copy()
    engine.run_ins.clear()
    shared = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=True)
    assert len(engine.run_ins) == 2
    assert np.max(np.abs(shared.wear - full_wear)) <= 1e-9 * np.max(np.abs(full_wear))
    for name in ("max_normal_force_n", "min_normal_force_n", "max_p0_pa"):
        assert shared.summary[name] == pytest.approx(full.summary[name], rel=1e-9), name
    groups = (np.array([[0, 1], [2, 3]]), np.full((2, 2), 0.5))
    total = engine.sum_wear(shared, *groups)
    launcher = engine.launcher
    threads, host_arrays = launcher.cpu_threads, launcher.arrays
    launcher.cpu_threads, launcher.member_fastest, launcher.arrays = None, True, KernelArrays(host=False)
    engine.run_ins.clear()
    try:
        alone = engine.run(members, rows, record=False, hardness_hv=hardness)
        alone_wear, alone_total = alone.wear.copy(), engine.sum_wear(alone, *groups)
    finally:
        launcher.cpu_threads, launcher.member_fastest, launcher.arrays = threads, False, host_arrays
        engine.run_ins.clear()
    assert np.array_equal(alone_wear, shared.wear) and np.array_equal(alone_total, total)
    for name, value in shared.summary.items():
        assert np.array_equal(value, alone.summary[name], equal_nan=True), name


def test_wheels_far_apart_wear_per_mgt_as_the_single_wheel(taichi_cpu, paper):
    """Two independent wheels 30 m apart on a 114-bay track: a passage of the bogie is two axle passages, so its
    passages per MGT halve (study.traffic), and its wear per MGT is the single wheel's: to 1e-6 relative over the
    section, to 1e-5 of the largest at every point (each wheel runs as the single wheel does, its run-in the
    longer by its place in the bogie; what is left are the waves between the wheels and the rounding). The rail
    has four beam elements a bay, not eight: both sides run on the same track, whose eigenproblem is then an
    eighth of the work (the differences: 4e-7 and 2.2e-6 with four, 1.3e-7 and 2.3e-6 with eight; 15 m apart
    the largest would be 5e-5)."""
    import dataclasses

    from diffwear_ti.engine.host import DynamicsEngine
    from diffwear_ti.study.traffic import step_passages

    numerics = dataclasses.replace(paper.numerics, model_bays=114, elements_per_bay=4, modal_cutoff_hz=2000.0)
    single = dataclasses.replace(paper.vehicle("passenger_loco"), tonnage_share=1.0)
    bogie = dataclasses.replace(single, axles=2, axle_spacing_m=30.0, suspension="independent")
    config = dataclasses.replace(paper, numerics=numerics, vehicles=[single])
    bogie_config = dataclasses.replace(config, vehicles=[bogie])
    (one,), (two,) = step_passages(0, config), step_passages(0, bogie_config)
    assert two.passages_per_mgt == one.passages_per_mgt / 2
    engine = DynamicsEngine(config)
    x = engine.section.section_x()
    profile = profiles.cosine_irregularity(x, engine.section.weld_m, 0.07, -3e-5)
    hardness = np.full((1, x.size), 274.0)
    members, rows = engine.build([(bogie, profile, None)])
    assert members[0, MEMBER.axles] == 2 and members[0, MEMBER.axle_spacing_m] == 30.0
    bogie_per_mgt = engine.run(members, rows, record=False, hardness_hv=hardness).wear[0] * two.passages_per_mgt
    run_ins = [engine.section.run_in_m + offset for offset in (0.0, 30.0)]
    wheels = np.array([member_parameters(config, single, engine.section, engine.dt_s, 0, run_in_m=r) for r in run_ins])
    per_wheel = engine.run(wheels, rows, record=False, hardness_hv=hardness).wear
    single_per_mgt = 0.5 * (per_wheel[0] + per_wheel[1]) * one.passages_per_mgt
    assert abs(bogie_per_mgt.sum() / single_per_mgt.sum() - 1.0) < 1e-6
    assert np.max(np.abs(bogie_per_mgt - single_per_mgt)) < 1e-5 * np.max(np.abs(single_per_mgt))


def test_checks_before_a_run_refuse_a_bogie_the_engine_cannot_run_by_its_key(paper):
    """Before anything runs: a suspension the engine does not know, refused naming the key as the config is read
    (the option's choices are the engine's); a bogie the engine runs passes (its spacing:
    tests/test_bogie_config.py; mixed axle counts run: tests/test_mixed_axles.py)."""
    from diffwear_ti.config.study_config import Config
    from diffwear_ti.core.errors import ParameterError
    from diffwear_ti.runs.preflight import check_vehicles

    def check(**keys):
        vehicles = [{**paper.vehicles[0].to_dict(), **keys}, *(v.to_dict() for v in paper.vehicles[1:])]
        config = Config.from_dict({**paper.to_dict(), "vehicle": vehicles}, source="study.toml")
        check_vehicles(config, 0, "study.toml", config.numerics.model_bays * config.track.sleeper_spacing_m)

    check(axles=2, axle_spacing_m=2.5, suspension="independent")
    check(axles=1)
    check(axles=2, axle_spacing_m=2.5, suspension="bogie")
    with pytest.raises(ParameterError, match=r"vehicle\[0\]\.suspension: .*'sprung'"):
        check(axles=2, axle_spacing_m=2.5, suspension="sprung")


def test_framed_bogies_share_run_ins(engine, paper):
    """Framed bogies on worn rails, started from their shared run-ins (the frame's Newmark state carried, its
    springs' ends moved to the rail's level) wear as the full passages do, to 1e-9."""
    x = engine.section.section_x()
    hardness = np.full((1, x.size), 274.0)
    cases = [
        (
            paper.vehicle("passenger_loco"),
            level + profiles.cosine_irregularity(x, engine.section.weld_m, 0.07, -3e-5),
            None,
        )
        for level in (-4e-5, 2e-5)
    ]
    single, rows = engine.build(cases)
    members = bogie_members(single, 2, 2.5, frame=FRAME)
    full = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=False)
    full_wear = full.wear.copy()
    engine.run_ins.clear()
    shared = engine.run(members, rows, record=False, hardness_hv=hardness, share_run_in=True)
    engine.run_ins.clear()
    assert np.max(np.abs(shared.wear - full_wear)) <= 1e-9 * np.max(np.abs(full_wear))
    assert shared.summary["min_normal_force_n"] == pytest.approx(full.summary["min_normal_force_n"], rel=1e-9)
