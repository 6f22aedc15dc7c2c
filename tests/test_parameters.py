import math

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import Config, ParameterError, config_to_toml, load_config, preset, save_config
from diffwear_ti.config.groups import Contact, Track
from diffwear_ti.config.vehicle import Vehicle


def paper_dict():
    return preset().to_dict()


def test_preset_is_table_1(paper):
    assert paper.rail.youngs_modulus_pa == 210e9
    assert paper.rail.second_moment_m4 == pytest.approx(3038e-8)
    assert paper.track.sleeper_spacing_m == 0.65
    passenger, freight = paper.vehicle("passenger_loco"), paper.vehicle("freight_loco")
    assert passenger.speed_m_s == pytest.approx(120 / 3.6)
    assert passenger.static_wheel_load_n == pytest.approx(98.1e3, rel=1e-3)
    assert freight.wheel_radius_m == 0.60 and freight.tractive_torque_n_m == 6500.0
    # both locos use about 0.1 of the adhesion (docs/model.md section 1)
    for v in (passenger, freight):
        use = v.tractive_force_n / (paper.contact.friction_coefficient * v.static_wheel_load_n)
        assert 0.25 < use < 0.4  # T/(R N) ~ 0.1 of N, a third of mu
    # c = 2 zeta sqrt(k m) with the half sleeper
    assert paper.track.pad_damping_n_s_m == pytest.approx(2 * 0.1 * math.sqrt(195e6 * 162.5))


def test_axles_per_mgt(paper):
    v = paper.vehicle("passenger_loco")
    assert v.axles_per_mgt() == pytest.approx(0.5 * 1e6 / 20.0)


def test_toml_round_trip(tmp_path, paper):
    path = tmp_path / "c.toml"
    save_config(paper, path)
    assert load_config(path) == paper
    assert Config.from_dict(tomllib.loads(config_to_toml(paper))) == paper


def test_flat_tread_written_as_inf(paper):
    text = config_to_toml(paper)
    assert "wheel_transverse_radius_m = inf" in text


@pytest.mark.parametrize(
    "section,key,value,reason",
    [
        ("track", "pad_stiffness_n_m", -1.0, "must lie in [1e+06, 1e+11]"),
        ("track", "ballast_stiffness_n_m", 0.0, "must lie in [1e+06, 1e+11]"),
        ("contact", "friction_coefficient", 0.0, "> 0"),
        ("contact", "friction_coefficient", -0.3, "> 0"),
        ("rail", "youngs_modulus_pa", float("nan"), "NaN"),
        ("rail", "density_kg_m3", float("inf"), "finite"),
        ("rail", "hardness_hv", "hard", "number"),
        ("rail", "poisson_ratio", True, "number"),
        ("numerics", "elements_per_bay", 2.5, "integer"),
        ("contact", "cx_mode", "kalkerr", "one of"),
        ("contact", "pressure", "exact", "one of"),
        ("contact", "pressure", "resolved", "needs contact.model = 'non_hertzian'"),
    ],
)
def test_bad_group_value_names_key(section, key, value, reason):
    data = paper_dict()
    data[section][key] = value
    with pytest.raises(ParameterError) as err:
        Config.from_dict(data)
    assert f"{section}.{key}" in str(err.value)
    assert reason in str(err.value)


@pytest.mark.parametrize(
    "key,value,reason",
    [
        ("speed_km_h", 0.0, "> 0"),
        ("unsprung_mass_kg", 25000.0, "must lie in [50, 10000] (a wheelset: 1800 kg, not t)"),
        ("wheel_radius_m", float("nan"), "NaN"),
        ("axle_load_t", float("-inf"), "finite"),
        ("traction_mode", "turbo", "one of"),
        ("name", 3, "string"),
    ],
)
def test_bad_vehicle_value_names_key(key, value, reason):
    data = paper_dict()
    data["vehicle"][1][key] = value
    with pytest.raises(ParameterError) as err:
        Config.from_dict(data)
    assert f"vehicle[1].{key}" in str(err.value) or f"vehicle.{key}" in str(err.value)
    assert reason in str(err.value)


def test_an_unsprung_mass_heavier_than_the_axle_load_is_refused():
    data = paper_dict()
    data["vehicle"][1]["axle_load_t"] = 2.0  # its 2500 kg wheelset would be heavier than the 2 t axle
    with pytest.raises(ParameterError, match=r"vehicle\[1\]\.unsprung_mass_kg: must be less than the axle load"):
        Config.from_dict(data)


def test_missing_key_named():
    data = paper_dict()
    del data["rail"]["second_moment_m4"]
    with pytest.raises(ParameterError, match=r"rail\.second_moment_m4: missing key"):
        Config.from_dict(data)


def test_missing_section_named():
    data = paper_dict()
    del data["track"]
    with pytest.raises(ParameterError, match=r"track: missing section"):
        Config.from_dict(data)


def test_unknown_key_named():
    data = paper_dict()
    data["track"]["sleeper_spaceing_m"] = 0.6
    with pytest.raises(ParameterError, match=r"track\.sleeper_spaceing_m: unknown key"):
        Config.from_dict(data)


def test_unknown_section_named():
    data = paper_dict()
    data["vehicles"] = []
    with pytest.raises(ParameterError, match=r"vehicles: unknown section"):
        Config.from_dict(data)


def test_shares_must_sum_to_one():
    data = paper_dict()
    data["vehicle"][0]["tonnage_share"] = 0.7
    with pytest.raises(ParameterError, match=r"vehicle\.tonnage_share: shares must sum to 1"):
        Config.from_dict(data)


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    text = config_to_toml(preset()).replace("friction_coefficient = 0.3", "friction_coefficient = -0.3")
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_config(path)
    assert str(path) in str(err.value) and "contact.friction_coefficient" in str(err.value)
    path.write_text("[rail\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_config(path)


def test_direct_construction_validates():
    with pytest.raises(ParameterError, match=r"contact\.friction_coefficient"):
        Contact(friction_coefficient=float("nan"))
    with pytest.raises(ParameterError, match=r"track\.sleeper_mass_kg"):
        Track(
            sleeper_spacing_m=0.65,
            pad_stiffness_n_m=1e8,
            pad_damping_ratio=0.1,
            sleeper_mass_kg=-3,
            ballast_stiffness_n_m=1e8,
            ballast_damping_ratio=0.5,
        )
    with pytest.raises(ParameterError, match=r"vehicle\.creepage"):
        Vehicle(
            name="x",
            speed_km_h=100,
            axle_load_t=20,
            unsprung_mass_kg=1000,
            tractive_torque_n_m=0,
            wheel_inertia_kg_m2=100,
            wheel_radius_m=0.46,
            traction_mode="constant_creepage",
            creepage=1.5,
        )


def test_unknown_preset():
    with pytest.raises(ParameterError, match="unknown parameter set"):
        preset("nope")


def test_docs_document_every_key():
    """docs/keys.md's key tables are the declarations rendered (every key, its unit and default), exactly."""
    from pathlib import Path

    from diffwear_ti.config.keys import key_tables_markdown

    readme = (Path(__file__).parent.parent / "docs" / "keys.md").read_text()
    block = readme.split("<!-- keys:start -->\n", 1)[1].split("<!-- keys:end -->", 1)[0]
    assert block == key_tables_markdown()


# EN 13674-1 (2011, and R370CrHT, R400HT of its later editions), Table "Hardness": the running-surface hardness range
# of each grade, HBW
EN_13674_1_HBW = {
    "R200": (200, 240),
    "R220": (220, 260),
    "R260": (260, 300),
    "R260Mn": (260, 300),
    "R320Cr": (320, 360),
    "R350HT": (350, 390),
    "R350LHT": (350, 390),
    "R370CrHT": (370, 410),
    "R400HT": (400, 440),
}


def graded(grade, hardness_hv=None):
    """The paper's config with rail.grade set, and rail.hardness_hv given only where not None."""
    data = paper_dict()
    data["rail"].pop("hardness_hv")
    data["rail"]["grade"] = grade
    if hardness_hv is not None:
        data["rail"]["hardness_hv"] = hardness_hv
    return data


@pytest.mark.parametrize("grade, range_hbw", EN_13674_1_HBW.items())
def test_a_grade_gives_the_middle_of_its_range_in_hv(grade, range_hbw):
    """HV = HB / 0.95 at the middle of the grade's Brinell range."""
    expected_hv = 0.5 * (range_hbw[0] + range_hbw[1]) / 0.95
    assert Config.from_dict(graded(grade)).rail.hardness_hv == pytest.approx(expected_hv, rel=1e-12)


def test_the_grades_are_those_of_the_standard():
    from diffwear_ti.config.grades import GRADE_NAMES

    assert GRADE_NAMES == tuple(EN_13674_1_HBW)


def test_an_explicit_hardness_wins_over_the_grade():
    config = Config.from_dict(graded("R350HT", hardness_hv=274.0))
    assert config.rail.hardness_hv == 274.0 and config.rail.grade == "R350HT"


@pytest.mark.parametrize("grade", ["R999", "r260", 260])
def test_an_unknown_grade_is_refused_listing_the_grades(grade):
    with pytest.raises(ParameterError) as err:
        Config.from_dict(graded(grade))
    assert "rail.grade" in str(err.value) and all(name in str(err.value) for name in EN_13674_1_HBW)


@pytest.mark.parametrize("hardness_hv", [None, 274.0])
def test_a_graded_rail_round_trips_through_toml(tmp_path, hardness_hv):
    """Written and read back, the same Config; a grade that stands for the hardness is written alone, so that a
    sweep over rail.grade of the written config still sets the hardness; a config without a grade writes none."""
    from diffwear_ti.runs.sweep import expand

    config = Config.from_dict(graded("R260", hardness_hv))
    path = tmp_path / "graded.toml"
    save_config(config, path)
    assert load_config(path) == config
    written = tomllib.loads(path.read_text())["rail"]
    assert written["grade"] == "R260" and ("hardness_hv" in written) == (hardness_hv is not None)
    swept_data = {**tomllib.loads(config_to_toml(config)), "sweep": {"rail.grade": ["R200", "R400HT"]}}
    if hardness_hv is not None:  # the explicit hardness wins: a grade sweep would change nothing, and is refused
        with pytest.raises(ParameterError, match="sweep.rail.grade"):
            expand(swept_data)
    else:
        configs, _, _ = expand(swept_data)
        assert [c.rail.hardness_hv for c in configs] == [pytest.approx(220 / 0.95), pytest.approx(420 / 0.95)]
    assert "grade" not in tomllib.loads(config_to_toml(preset()))["rail"]


def test_the_grade_table_is_no_parameter_set():
    with pytest.raises(ParameterError, match="unknown parameter set"):
        preset("rail_grades_en13674_1")


def test_a_sweep_over_grades_shares_one_launch():
    """The grade only names the hardness, which every variant of a launch may have of its own."""
    from diffwear_ti.runs.sweep import plan

    run_plan = plan({**graded("R260"), "sweep": {"rail.grade": list(EN_13674_1_HBW)}})
    assert len(run_plan.groups) == 1 and run_plan.n_variants == len(EN_13674_1_HBW)


def test_a_sweep_groups_its_combinations_by_the_engine_they_share():
    """An engine key (numerics.wear_step_mgt) swept inside a per-variant one: one RunGroup per engine, each with
    its combinations' configs, their positions among the combinations and a base with one variant each."""
    from diffwear_ti.commands.configs import default_study_data
    from diffwear_ti.runs.sweep import expand, plan

    data = default_study_data()
    data["sweep"] = {"contact.friction_coefficient": [0.25, 0.3, 0.35], "numerics.wear_step_mgt": [0.5, 1.0]}
    configs, _, _ = expand(data)
    run_plan = plan(data)
    assert [group.indices for group in run_plan.groups] == [[0, 2, 4], [1, 3, 5]]
    for group, step_mgt in zip(run_plan.groups, [0.5, 1.0]):
        assert group.variant_configs == [configs[i] for i in group.indices]
        assert {c.numerics.wear_step_mgt for c in group.variant_configs} == {group.base.numerics.wear_step_mgt}
        assert group.base.numerics.wear_step_mgt == step_mgt
        assert [c.contact.friction_coefficient for c in group.variant_configs] == [0.25, 0.3, 0.35]
        assert group.base.variants == tuple(c.variants[0] for c in group.variant_configs)
    assert run_plan.n_variants == 6 and run_plan.total_mgt == 2 * configs[0].study.total_mgt


def test_a_grade_sweep_over_an_explicit_hardness_is_refused():
    """An explicit rail.hardness_hv wins over rail.grade, so sweeping the grade of such a config would run the
    same rail every time: refused, naming the sweep's key."""
    from diffwear_ti.commands.configs import default_study_data
    from diffwear_ti.runs.sweep import expand

    data = default_study_data()
    data["sweep"] = {"rail.grade": ["R260", "R350HT"]}
    assert "hardness_hv" in data["rail"]
    with pytest.raises(ParameterError, match="sweep.rail.grade"):
        expand(data)
    del data["rail"]["hardness_hv"]
    configs, _, _ = expand(data)
    assert configs[0].rail.hardness_hv < configs[1].rail.hardness_hv
