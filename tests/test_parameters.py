import math

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import Config, ParameterError, config_to_toml, load_config, preset, save_config
from diffwear_ti.config.groups import Contact, Track, Vehicle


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


@pytest.mark.parametrize("section,key,value,reason", [
    ("track", "pad_stiffness_n_m", -1.0, "> 0"),
    ("track", "ballast_stiffness_n_m", 0.0, "> 0"),
    ("contact", "friction_coefficient", 0.0, "> 0"),
    ("contact", "friction_coefficient", -0.3, "> 0"),
    ("rail", "youngs_modulus_pa", float("nan"), "NaN"),
    ("rail", "density_kg_m3", float("inf"), "finite"),
    ("rail", "hardness_hv", "hard", "number"),
    ("rail", "poisson_ratio", True, "number"),
    ("numerics", "elements_per_bay", 2.5, "integer"),
    ("contact", "cx_mode", "kalkerr", "one of"),
])
def test_bad_group_value_names_key(section, key, value, reason):
    data = paper_dict()
    data[section][key] = value
    with pytest.raises(ParameterError) as err:
        Config.from_dict(data)
    assert f"{section}.{key}" in str(err.value)
    assert reason in str(err.value)


@pytest.mark.parametrize("key,value,reason", [
    ("speed_km_h", 0.0, "> 0"),
    ("unsprung_mass_kg", 25000.0, "less than the axle load"),
    ("wheel_radius_m", float("nan"), "NaN"),
    ("axle_load_t", float("-inf"), "finite"),
    ("traction_mode", "turbo", "one of"),
    ("name", 3, "string"),
])
def test_bad_vehicle_value_names_key(key, value, reason):
    data = paper_dict()
    data["vehicle"][1][key] = value
    with pytest.raises(ParameterError) as err:
        Config.from_dict(data)
    assert f"vehicle[1].{key}" in str(err.value) or f"vehicle.{key}" in str(err.value)
    assert reason in str(err.value)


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
        Track(sleeper_spacing_m=0.65, pad_stiffness_n_m=1e8, pad_damping_ratio=0.1, sleeper_mass_kg=-3,
              ballast_stiffness_n_m=1e8, ballast_damping_ratio=0.5)
    with pytest.raises(ParameterError, match=r"vehicle\.creepage"):
        Vehicle(name="x", speed_km_h=100, axle_load_t=20, unsprung_mass_kg=1000, tractive_torque_n_m=0,
                wheel_inertia_kg_m2=100, wheel_radius_m=0.46, traction_mode="constant_creepage", creepage=1.5)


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
