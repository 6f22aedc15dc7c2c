"""A vehicle's bogie keys: their defaults, and every bad value refused before anything runs (exit 2, one line that
names the key)."""

import dataclasses
import math
from pathlib import Path

import pytest

from diffwear_ti import Config, ParameterError, Study, Vehicle, config_to_toml, preset, save_config
from diffwear_ti.config.bounds import (
    MIN_AXLE_SPACING_CONTACT_LENGTHS,
    TRACK_END_CLEARANCE_BAYS,
    longest_axle_spacing_m,
    track_holds,
)
from diffwear_ti.config.study_config import toml_text, tomllib
from diffwear_ti.config.vehicle import BOGIE_KEYS
from diffwear_ti.engine import section_grid
from diffwear_ti.physics import static_contact
from diffwear_ti.runs.preflight import check_bogie, preflight
from diffwear_ti.runs.sweep import single_group


def short(paper):
    """The paper's config on a short study (were a check to let a bad bogie through, the run stays short)."""
    return paper.replace(study=Study(total_mgt=1.0))


def with_vehicle(config, **changes):
    return config.replace(vehicles=(dataclasses.replace(config.vehicles[0], **changes), *config.vehicles[1:]))


def check_spacing(config):
    """The checks of every bogie's axle spacing (:func:`check_bogie`), on the paper's track model."""
    length = config.numerics.model_bays * config.track.sleeper_spacing_m
    section = section_grid.SectionGeometry.from_config(config, length)
    for i, vehicle in enumerate(config.vehicles):
        check_bogie(config, vehicle, f"vehicle[{i}]", section, length, None)


def test_defaults_are_the_single_wheel(paper):
    v = paper.vehicles[0]
    assert (v.axles, v.axle_spacing_m, v.suspension) == (1, 2.5, "bogie")
    assert (v.bogie_frame_mass_kg, v.bogie_pitch_inertia_kg_m2) == (2600.0, 1400.0)
    assert (v.primary_stiffness_n_m, v.primary_damping_n_s_m) == (1.2e6, 1.0e4)
    assert v.driven_axles == () and v.driven_axle_numbers == (1,)
    bogie = dataclasses.replace(v, axles=3)
    assert bogie.driven_axle_numbers == (1, 2, 3)  # default: every axle of a vehicle with a torque
    assert dataclasses.replace(v, axles=3, driven_axles=[3, 1]).driven_axle_numbers == (3, 1)


def test_single_wheel_config_writes_no_bogie_keys(paper):
    """A single wheel at the bogie defaults is written as before bogies; a bogie writes every key and reads back."""
    written = tomllib.loads(config_to_toml(paper))["vehicle"][0]
    assert "axles" not in written and "suspension" not in written and "driven_axles" not in written
    bogie = with_vehicle(paper, axles=2, axle_spacing_m=2.2, suspension="independent", driven_axles=[2])
    data = tomllib.loads(config_to_toml(bogie))
    assert data["vehicle"][0]["axles"] == 2 and data["vehicle"][0]["driven_axles"] == [2]
    assert Config.from_dict(data) == bogie


@pytest.mark.parametrize(
    "changes, key, reason",
    [
        ({"axles": 4}, "axles", "must lie in [1, 3], got 4"),
        ({"axles": 0}, "axles", "must lie in [1, 3], got 0"),
        ({"axles": 2, "bogie_frame_mass_kg": 0.0}, "bogie_frame_mass_kg", "must be > 0"),
        ({"axles": 2, "bogie_frame_mass_kg": -2600.0}, "bogie_frame_mass_kg", "must be > 0"),
        ({"axles": 2, "bogie_pitch_inertia_kg_m2": 0.0}, "bogie_pitch_inertia_kg_m2", "must be > 0"),
        ({"axles": 2, "primary_stiffness_n_m": 0.0}, "primary_stiffness_n_m", "must be > 0"),
        ({"axles": 2, "primary_damping_n_s_m": -1.0}, "primary_damping_n_s_m", "must be >= 0"),
        ({"axles": 2, "driven_axles": [3]}, "driven_axles", "names axle 3, but the vehicle has 2"),
        ({"driven_axles": [2]}, "driven_axles", "names axle 2, but the vehicle has 1"),
        ({"axles": 3, "driven_axles": [0]}, "driven_axles[0]", "must lie in [1, 3], got 0"),
        ({"axles": 2, "driven_axles": [1, 1]}, "driven_axles", "names an axle twice"),
        ({"axles": 2, "suspension": "rigid"}, "suspension", "must be one of ['bogie', 'independent']"),
    ],
)
def test_bad_bogie_is_refused_by_the_command(paper, tmp_path, run_cli, capsys, changes, key, reason):
    data = short(paper).to_dict()
    data["vehicle"][1].update(changes)
    path = tmp_path / "bogie.toml"
    path.write_text(toml_text(data))
    assert run_cli("run", path, "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"vehicle[1].{key}: {reason}" in err[0], err
    assert not (tmp_path / "out").exists()


def spacing_refusal(paper, tmp_path, run_cli, capsys, config):
    path = tmp_path / "bogie.toml"
    save_config(config, path)
    assert run_cli("run", path, "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vehicle[0].axle_spacing_m" in err[0], err
    assert not (tmp_path / "out").exists()
    return err[0]


def test_spacing_under_two_contact_lengths_is_refused(paper, tmp_path, run_cli, capsys):
    vehicle = paper.vehicles[0]
    contact_length = 2.0 * static_contact.static_patch(paper, vehicle)["a_m"]  # 2 a of the static load
    assert 5e-3 < contact_length < 30e-3
    shortest = MIN_AXLE_SPACING_CONTACT_LENGTHS * contact_length
    message = spacing_refusal(
        paper, tmp_path, run_cli, capsys, with_vehicle(short(paper), axles=2, axle_spacing_m=0.99 * shortest)
    )
    assert "shorter than 2 static contact lengths" in message
    check_spacing(with_vehicle(short(paper), axles=2, axle_spacing_m=1.01 * shortest))


def test_spacing_beyond_the_track_model_is_refused(paper, tmp_path, run_cli, capsys):
    """The longest spacing: the last wheel starts its run-in that much further back, the leading wheel ends as far
    beyond the run-out, each 3 bays clear of the model's ends (40 bays of 0.65 m, the weld near the middle)."""
    length = paper.numerics.model_bays * paper.track.sleeper_spacing_m
    section = section_grid.SectionGeometry.from_config(paper, length)
    clearance = TRACK_END_CLEARANCE_BAYS * paper.track.sleeper_spacing_m
    behind = section.start_m - paper.numerics.run_in_length_m - clearance  # the run-in's side is the shorter
    assert behind < length - clearance - section.path_end_m
    for axles in (2, 3):
        longest = longest_axle_spacing_m(
            axles, section.path_start_m, section.path_end_m, length, paper.track.sleeper_spacing_m
        )
        assert math.isclose(longest, behind / (axles - 1), rel_tol=1e-12)
        check_spacing(with_vehicle(short(paper), axles=axles, axle_spacing_m=longest))
        message = spacing_refusal(
            paper, tmp_path, run_cli, capsys, with_vehicle(short(paper), axles=axles, axle_spacing_m=longest + 0.01)
        )
        assert f"at most {longest:.3g} m" in message and "numerics.model_bays" in message
    assert longest_axle_spacing_m(1, section.path_start_m, section.path_end_m, length, 0.65) == math.inf


def test_bogie_keys_refused_in_python(paper):
    """The same checks from Python: the vehicle's own keys when it is built, the spacing by the checks before a
    run."""
    with pytest.raises(ParameterError, match=r"vehicle\.axles: must lie in \[1, 3\]"):
        dataclasses.replace(paper.vehicles[0], axles=5)
    with pytest.raises(ParameterError, match=r"vehicle\[1\]\.driven_axles"):
        Config.from_dict(
            {
                **paper.to_dict(),
                "vehicle": [paper.vehicles[0].to_dict(), {**paper.vehicles[1].to_dict(), "driven_axles": [2]}],
            }
        )
    far = with_vehicle(short(paper), axles=2, axle_spacing_m=30.0)
    with pytest.raises(ParameterError, match=r"vehicle\[0\]\.axle_spacing_m: 30 m between 2 axles"):
        preflight(single_group(far).groups)
    assert Vehicle.describe()[-1][0] == "vehicle.driven_axles"


def test_bogie_parameter_set_is_the_papers_locos_as_bogies(paper):
    """The Bo-Bo and Co-Co parameter set: the paper's config in every key but the bogies', whose spacings fit the
    track model."""
    bogies = preset("sichani_bezin_2019_bogies")
    assert [(v.name, v.axles, v.suspension) for v in bogies.vehicles] == [
        ("passenger_loco", 2, "bogie"),
        ("freight_loco", 3, "bogie"),
    ]
    single = [dataclasses.replace(v, axles=1, **{k: getattr(Vehicle, k) for k in BOGIE_KEYS}) for v in bogies.vehicles]
    assert bogies.replace(vehicles=tuple(single)) == paper
    assert all(v.driven_axle_numbers == tuple(range(1, v.axles + 1)) for v in bogies.vehicles)  # locos: all driven
    check_spacing(bogies)


def test_the_longest_spacing_is_the_bound_of_the_engines_own_check(paper):
    """bounds.longest_axle_spacing_m (the checks before a run) is where bounds.track_holds (the engine's check of
    a launch, the leading wheel running on by the bogie's length) turns false, for 2 and 3 axles."""
    length = paper.numerics.model_bays * paper.track.sleeper_spacing_m
    section = section_grid.SectionGeometry.from_config(paper, length)
    for axles in (2, 3):
        longest = longest_axle_spacing_m(
            axles, section.path_start_m, section.path_end_m, length, paper.track.sleeper_spacing_m
        )

        def holds(spacing, axles=axles):
            end = section.path_end_m + (axles - 1) * spacing
            return bool(track_holds(section.path_start_m, end, axles, spacing, length, paper.track.sleeper_spacing_m))

        assert holds(longest * (1 - 1e-9)) and not holds(longest * (1 + 1e-9))


def test_bogie_study_is_checked():
    """studies/bogie.toml: every combination a valid config (the Fig. 13 corners x single wheel and bogie x the
    two pads), and every one passes the checks before a run."""
    from diffwear_ti.runs import runner
    from diffwear_ti.runs.sweep import plan

    data = tomllib.loads((Path(__file__).parent.parent / "studies" / "bogie.toml").read_text())
    study = plan(data)
    assert len(study.configs) == 2 * 2 * 2 * 2
    assert {c.vehicles[0].axles for c in study.configs} == {1, 2}
    assert {c.track.pad_stiffness_n_m for c in study.configs} == {195e6, 60e6}
    runner.check(study)
