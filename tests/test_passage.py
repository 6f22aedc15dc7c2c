"""``diffwear passage`` and ``diffwear_ti.passage``: one passage's records per wheel, read back from passage.csv
against the result they came from, the dipped-weld forces P1 and P2, and bad input refused before anything runs."""

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from diffwear_ti import ParameterError, Variant, Vehicle, load_config, save_config
from diffwear_ti.report.passage import PASSAGE_COLUMNS, SUMMARY_COLUMNS
from diffwear_ti.runs.passage_run import P1_WINDOW_S, P2_WINDOW_S, WheelPassage, weld_forces

DIPPED_WELD = Path(__file__).parent.parent / "studies" / "dipped_weld.toml"
WRITTEN = 5e-9
"""The relative error of a value written to 9 significant figures."""


def rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def made_wheel(speed_m_s=20.0, p1_at_s=0.3e-3, p2_at_s=4e-3, end_s=12e-3):
    """A wheel whose force is its static load with a narrow bump (P1's, 60 kN at ``p1_at_s``) and a broad one (P2's,
    80 kN at ``p2_at_s``) after the weld, recorded every 10 us from 5 ms before it to ``end_s`` after."""
    t = np.arange(-5e-3, end_s + 1e-9, 1e-5)
    force = 100e3 + 60e3 * np.exp(-(((t - p1_at_s) / 0.1e-3) ** 2)) + 80e3 * np.exp(-(((t - p2_at_s) / 2e-3) ** 2))
    x = speed_m_s * t
    return WheelPassage(
        axle=1,
        speed_m_s=speed_m_s,
        static_load_n=100e3,
        x_from_weld_m=x,
        normal_force_n=force,
        creepage=np.zeros_like(x),
        contact_x_from_weld_m=x,
        loss_of_contact=np.zeros(x.size, bool),
    )


def test_p1_is_the_first_peak_and_p2_the_largest_force_after():
    wheel = made_wheel()
    forces = weld_forces(wheel)
    t = wheel.x_from_weld_m / wheel.speed_m_s
    k1 = np.argmin(np.abs(t - 0.3e-3))
    assert forces.p1_n == wheel.normal_force_n[k1] and forces.p1_x_from_weld_m == wheel.x_from_weld_m[k1]
    window = (t > P2_WINDOW_S[0]) & (t <= P2_WINDOW_S[1])
    assert forces.p2_n == wheel.normal_force_n[window].max() and forces.p2_n > forces.p1_n
    assert forces.p2_x_from_weld_m == pytest.approx(wheel.speed_m_s * 4e-3, abs=wheel.speed_m_s * 2e-5)
    assert forces.p2_searched_to_s == pytest.approx(P2_WINDOW_S[1], abs=1e-9)


def test_no_p1_of_its_own_and_a_short_record():
    """A force that rises straight into P2 has no P1 (NaN, not the rise's end); records that end before P2's
    window does are searched to their end, and say so."""
    rising = made_wheel(p1_at_s=3 * P1_WINDOW_S[1])  # the narrow bump after P1's window: no peak inside it
    assert np.isnan(weld_forces(rising).p1_n) and np.isnan(weld_forces(rising).p1_x_from_weld_m)
    short = weld_forces(made_wheel(end_s=6e-3))
    assert short.p2_searched_to_s == pytest.approx(6e-3, abs=1e-9) and np.isfinite(short.p2_n)


@pytest.fixture(scope="module")
def written(tmp_path_factory, run_cli):
    """diffwear passage of studies/dipped_weld.toml (the passenger loco) and its folder."""
    out = tmp_path_factory.mktemp("passage") / "out"
    assert run_cli("passage", DIPPED_WELD, "--out", out) == 0
    return out


def assert_written_as(out, wheels):
    """passage.csv and passage_summary.csv in ``out`` hold ``wheels`` (leading first, then by step) to the 9
    figures they are written to; the figure is there."""
    table = rows(out / "passage.csv")
    assert tuple(table[0]) == PASSAGE_COLUMNS
    assert len(table) == sum(w.x_from_weld_m.size for w in wheels)
    start = 0
    for wheel in wheels:
        own = table[start : start + wheel.x_from_weld_m.size]
        start += len(own)
        assert {int(r["wheel"]) for r in own} == {wheel.axle}
        for column, values, scale in (
            ("x_from_weld_mm", wheel.x_from_weld_m, 1e3),
            ("normal_force_kn", wheel.normal_force_n, 1e-3),
            ("creepage", wheel.creepage, 1.0),
            ("contact_x_from_weld_mm", wheel.contact_x_from_weld_m, 1e3),
        ):
            read = np.array([float(r[column]) for r in own])
            assert np.allclose(read, scale * values, rtol=WRITTEN, atol=0), column
        assert [int(r["loss_of_contact"]) for r in own] == wheel.loss_of_contact.astype(int).tolist()
    summary = rows(out / "passage_summary.csv")
    assert tuple(summary[0]) == SUMMARY_COLUMNS and len(summary) == len(wheels)
    for row, wheel in zip(summary, wheels):
        forces = weld_forces(wheel)
        assert int(row["wheel"]) == wheel.axle
        for column, value, scale in (
            ("static_load_kn", wheel.static_load_n, 1e-3),
            ("p1_kn", forces.p1_n, 1e-3),
            ("p1_x_from_weld_mm", forces.p1_x_from_weld_m, 1e3),
            ("p2_kn", forces.p2_n, 1e-3),
            ("p2_x_from_weld_mm", forces.p2_x_from_weld_m, 1e3),
            ("p2_searched_to_ms", forces.p2_searched_to_s, 1e3),
        ):
            assert float(row[column]) == pytest.approx(scale * value, rel=WRITTEN), column
    assert (out / "passage.png").stat().st_size > 0 and (out / "passage.pdf").stat().st_size > 0


def test_passage_csv_reads_back_against_the_passage(written, taichi_cpu):
    import diffwear_ti

    wheels = diffwear_ti.passage(load_config(DIPPED_WELD), "passenger_loco", "dipped_weld_10mrad")
    assert len(wheels) == 1
    assert_written_as(written, wheels)


def test_passage_runs_the_whole_path_over_the_dip(written, taichi_cpu):
    """From the run-in's start at the static load to the run-out's end; behind the 10 mrad dip at 120 km/h a P1
    of its own within a millisecond and a larger P2."""
    config = load_config(DIPPED_WELD)
    wheel = rows(written / "passage.csv")
    x = np.array([float(r["x_from_weld_mm"]) for r in wheel])
    force = np.array([float(r["normal_force_kn"]) for r in wheel])
    section = config.section
    assert x[0] == pytest.approx(-1e3 * (config.numerics.run_in_length_m + section.weld_position_m), rel=1e-12)
    assert x[-1] == pytest.approx(1e3 * (section.length_m - section.weld_position_m + 0.05), abs=1.0)
    assert force[0] == pytest.approx(1e-3 * config.vehicle("passenger_loco").static_wheel_load_n, rel=1e-9)
    summary = rows(written / "passage_summary.csv")[0]
    p1, p2 = float(summary["p1_kn"]), float(summary["p2_kn"])
    assert 1.3 * force[0] < p1 < p2  # a dip of 10 mrad: both well above the static load
    assert 0 < float(summary["p1_x_from_weld_mm"]) <= 1e3 * 33.34 * P1_WINDOW_S[1]


def test_loss_of_contact_per_step(paper, taichi_cpu):
    """A 30 mrad dip at 120 km/h lifts the wheel: flagged at exactly the steps its force is 0; vehicle and variant
    given as objects give the same passage as by their names."""
    from diffwear_ti.runs.passage_run import passage

    dip = Variant(name="deep", geometry_model="dipped_weld", dip_angle_rad=0.03, irregularity_length_m=0.3)
    config = paper.replace(variants=(Variant(), dip))
    wheel = passage(config, paper.vehicles[0], dip, record_every=4)[0]
    assert wheel.loss_of_contact.any() and np.array_equal(wheel.loss_of_contact, wheel.normal_force_n <= 0.0)
    again = passage(config, "passenger_loco", "deep", record_every=4)[0]
    assert np.array_equal(again.normal_force_n, wheel.normal_force_n)
    assert np.all(np.diff(wheel.x_from_weld_m) > 0)


def test_bad_passage_input_is_refused(paper, tmp_path, run_cli, capsys):
    """Exit 2, one line naming the flag or the key, nothing written; from Python a ParameterError."""
    from diffwear_ti.runs.passage_run import passage

    out = tmp_path / "out"
    for flags, named in (
        (["--vehicle", "tram"], "--vehicle: no vehicle named 'tram'"),
        (["--variant", "crack"], "--variant: no variant named 'crack'"),
    ):
        assert run_cli("passage", DIPPED_WELD, "--out", out, *flags) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and named in err[0], err
    bogie = tmp_path / "bogie.toml"
    save_config(
        paper.replace(
            vehicles=(dataclasses.replace(paper.vehicles[0], axles=2, axle_spacing_m=40.0), paper.vehicles[1])
        ),
        bogie,
    )
    assert run_cli("passage", bogie, "--out", out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vehicle[0].axle_spacing_m" in err[0], err
    assert not out.exists()
    with pytest.raises(ParameterError, match="--vehicle: no vehicle named 'tram'"):
        passage(paper, "tram")
    with pytest.raises(ParameterError, match="record_every: must be a positive integer"):
        passage(paper, record_every=0)


def test_wheel_passages_of_several_wheels(paper):
    """Records of K wheels (one RECORD dict per wheel, leading first, as the bogie reference returns them) become one
    entry per wheel, numbered from the leading axle; unwritten records (NaN) left out, the loss-of-contact flag
    read from the flags (1 loss of contact, 2 two-point contact)."""
    from diffwear_ti.engine.layouts import RECORD
    from diffwear_ti.runs.passage_run import wheel_passages

    n = 6
    records = []
    for k in range(2):
        record = {name: np.full(n, np.nan) for name in RECORD.names}
        x = 10.0 - 2.5 * k + 0.01 * np.arange(n)
        record.update(
            x_wheel_m=x,
            x_contact_m=x + 1e-3,
            normal_force_n=np.array([90e3, 0.0, 0.0, 95e3, 96e3, 97e3]) + k,
            creepage=np.full(n, 1e-3 * k),
            flags=np.array([0.0, 1.0, 3.0, 2.0, 0.0, 0.0]),
        )
        record["x_wheel_m"][-1] = np.nan  # never written
        records.append(record)
    wheels = wheel_passages(records, paper.vehicles[0], weld_m=10.0)
    assert [w.axle for w in wheels] == [1, 2]
    for k, wheel in enumerate(wheels):
        assert wheel.x_from_weld_m.size == n - 1
        assert np.allclose(wheel.x_from_weld_m, -2.5 * k + 0.01 * np.arange(n - 1), rtol=0, atol=1e-12)
        assert np.allclose(wheel.contact_x_from_weld_m - wheel.x_from_weld_m, 1e-3, rtol=0, atol=1e-12)
        assert wheel.loss_of_contact.tolist() == [False, True, True, False, False]
        assert wheel.normal_force_n[0] == 90e3 + k and wheel.speed_m_s == paper.vehicles[0].speed_m_s


def bogie_config(spacing_m=1.2, suspension="bogie", **numerics):
    """studies/dipped_weld.toml's passenger loco alone as a 2-axle bogie ``spacing_m`` apart, on a run-in of 0.3 m
    (every wheel starts in the bogie's static equilibrium; the short run-in keeps the passage short)."""
    config = load_config(DIPPED_WELD)
    vehicle = dataclasses.replace(
        config.vehicle("passenger_loco"),
        axles=2,
        axle_spacing_m=spacing_m,
        suspension=suspension,
        tonnage_share=1.0,
    )
    numerics = dataclasses.replace(config.numerics, run_in_length_m=0.3, **numerics)
    return config.replace(vehicles=(vehicle,), numerics=numerics)


@pytest.fixture(scope="module")
def bogie(taichi_cpu):
    """(config, diffwear_ti.passage of it): a 2-axle bogie on half a frame, 1.2 m apart, over the 10 mrad dip."""
    import diffwear_ti

    config = bogie_config()
    return config, diffwear_ti.passage(config)


def test_a_bogies_passage_csv_reads_back_wheel_by_wheel(bogie, tmp_path, run_cli, capsys):
    """diffwear passage of a 2-axle bogie: one row per recorded step and wheel, leading first, read back against
    diffwear_ti.passage's arrays, and P1 and P2 of each wheel; each wheel's positions are its own from the weld
    (the trailing wheel 1.2 m behind the leading at every step), and each passes the whole dip and P2's window."""
    config, wheels = bogie
    path = tmp_path / "bogie.toml"
    save_config(config, path)
    assert run_cli("passage", path, "--out", tmp_path / "out") == 0
    err = capsys.readouterr().err
    assert [wheel.axle for wheel in wheels] == [1, 2]
    assert_written_as(tmp_path / "out", wheels)
    lead, trail = wheels
    assert lead.x_from_weld_m.size == trail.x_from_weld_m.size
    assert np.allclose(lead.x_from_weld_m - trail.x_from_weld_m, 1.2, rtol=0, atol=1e-9)
    speed_m_s = config.vehicles[0].speed_m_s
    for wheel in wheels:
        assert wheel.x_from_weld_m[0] < -0.25 and wheel.x_from_weld_m[-1] > speed_m_s * P2_WINDOW_S[1]
        assert np.isfinite(weld_forces(wheel).p2_n) and f"wheel {wheel.axle}: static" in err


def rms_difference(a, b, base):
    """RMS of a - b over the RMS of b's dynamic part (b - base): 1 % means 1 % of the force variation."""
    return np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean((b - base) ** 2))


def test_a_bogies_wheels_are_the_bogie_references(bogie):
    """Each wheel of the passage against the float64 Newmark bogie (contact.bogie_reference, the same half frame
    on primary springs, from the same member): the same positions, and force and creepage within 1 % of their
    dynamic part, the kernel's tolerance against it (tests/test_bogie_engine.py)."""
    from diffwear_ti.contact.bogie_reference import run_reference_bogie
    from diffwear_ti.engine.bogie_vehicle import axle_offsets_m
    from diffwear_ti.engine.layouts import MEMBER
    from diffwear_ti.engine.member_rows import axle_layout
    from diffwear_ti.runs.passage_run import passage_config, passage_member, wheel_passages

    config, wheels = bogie
    engine, members, rows = passage_member(passage_config(config))
    vehicle, section = config.vehicles[0], engine.section
    layout = axle_layout(vehicle)
    reference = run_reference_bogie(
        engine.track,
        members[0],
        rows[0],
        section.row_x0_m,
        section.grid_spacing_m,
        engine.dt_s,
        axle_offsets_m(layout.axles, layout.axle_spacing_m),
        layout.frame,
        n_steps=int(members[0, MEMBER.n_steps]),
    )
    p0 = vehicle.static_wheel_load_n
    for wheel, own in zip(wheels, wheel_passages(reference, vehicle, section.weld_m), strict=True):
        assert np.array_equal(wheel.x_from_weld_m, own.x_from_weld_m)
        assert rms_difference(wheel.normal_force_n, own.normal_force_n, p0) < 0.01, wheel.axle
        assert rms_difference(wheel.creepage, own.creepage, own.creepage[0]) < 0.01, wheel.axle


def test_wheels_far_apart_each_give_the_single_wheels_p1_and_p2(taichi_cpu):
    """Two independent wheels 12 m apart on a 50-bay track model (32.5 m, its modes to 2 kHz as in
    tests/test_bogie_engine.py's far-apart test): each wheel's P1 and P2 are the single wheel's on a run-in as long
    as its own (the trailing wheel's 12 m longer), at the same positions from the weld, to 2e-3 of their rise above
    the static load. What is left is the other wheel's wave through the rail: 8e-4 of P2's rise at the leading
    wheel, 2e-4 at the trailing (1e-5 30 m apart on 114 bays); the bogie's own effect at 1.2 m is 10 % (the
    trailing wheel's P2 above)."""
    import diffwear_ti

    config = bogie_config(12.0, "independent", model_bays=50, modal_cutoff_hz=2000.0)
    single = dataclasses.replace(config.vehicles[0], axles=1, axle_spacing_m=Vehicle.axle_spacing_m)
    p0 = single.static_wheel_load_n
    wheels = diffwear_ti.passage(config)
    assert [wheel.axle for wheel in wheels] == [1, 2]
    for wheel in wheels:
        run_in_m = config.numerics.run_in_length_m + 12.0 * (wheel.axle - 1)
        alone = config.replace(
            vehicles=(single,), numerics=dataclasses.replace(config.numerics, run_in_length_m=run_in_m)
        )
        (own,) = diffwear_ti.passage(alone)
        forces, single_forces = weld_forces(wheel), weld_forces(own)
        for force, single_force in ((forces.p1_n, single_forces.p1_n), (forces.p2_n, single_forces.p2_n)):
            assert abs(force - single_force) < 2e-3 * (single_force - p0), wheel.axle
        assert forces.p1_x_from_weld_m == single_forces.p1_x_from_weld_m
        assert forces.p2_x_from_weld_m == single_forces.p2_x_from_weld_m


def test_a_bogie_on_a_one_wheel_model_is_refused_before_it_runs(tmp_path, run_cli, capsys):
    """The contact and track models that run one wheel only ('non_hertzian', 'co_running') with a bogie: exit 2,
    one line naming the key, before Taichi runs and nothing written (the engine refused them only in its launch,
    with a traceback); from Python a ParameterError."""
    from diffwear_ti.runs.passage_run import passage

    config = bogie_config()
    out = tmp_path / "out"
    for changed, key in (
        (config.replace(contact=dataclasses.replace(config.contact, model="non_hertzian")), "contact.model"),
        (
            config.replace(numerics=dataclasses.replace(config.numerics, track_model="co_running")),
            "numerics.track_model",
        ),
    ):
        path = tmp_path / "bogie.toml"
        save_config(changed, path)
        assert run_cli("passage", path, "--out", out) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{key}: " in err[0] and "2 axles" in err[0], err
        assert not out.exists()
        with pytest.raises(ParameterError, match=key):
            passage(changed)
