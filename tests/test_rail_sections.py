"""Rail sections by name (rail.section): EN 13674-1's area and second moment set the rail, an explicit value that
disagrees is refused naming both keys, and a config written with a section reads back to the same rail."""

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import Config, ParameterError, config_to_toml, load_config, preset, save_config
from diffwear_ti.config.rail_sections import SECTION_NAMES

# EN 13674-1:2011, Annex A: area (cm^2), second moment about the horizontal axis (cm^4), mass per metre (kg/m)
EN_13674_1_SECTIONS = {
    "60E1": (76.70, 3038.3, 60.21),
    "60E2": (76.48, 3022.0, 60.03),
    "54E1": (69.77, 2337.9, 54.77),
    "49E1": (62.92, 1816.0, 49.39),
}
RAIL_STEEL_DENSITY_KG_M3 = 7850.0


def sectioned(section, **explicit):
    """The paper's config with rail.section set, and rail.area_m2 and second_moment_m4 only as given."""
    data = preset().to_dict()
    for key in ("area_m2", "second_moment_m4"):
        data["rail"].pop(key)
    data["rail"].update(section=section, **explicit)
    return data


def test_the_sections_are_those_of_the_table():
    assert SECTION_NAMES == tuple(EN_13674_1_SECTIONS)


@pytest.mark.parametrize("section, values", EN_13674_1_SECTIONS.items())
def test_a_section_sets_its_area_and_second_moment(section, values):
    area_cm2, second_moment_cm4, mass_kg_m = values
    rail = Config.from_dict(sectioned(section)).rail
    assert rail.section == section
    assert rail.area_m2 == pytest.approx(1e-4 * area_cm2, rel=1e-12)
    assert rail.second_moment_m4 == pytest.approx(1e-8 * second_moment_cm4, rel=1e-12)
    assert rail.bending_stiffness_n_m2 == pytest.approx(210e9 * 1e-8 * second_moment_cm4, rel=1e-12)
    # the standard's mass per metre is the area at its density of rail steel, to the 0.01 kg/m it is given to
    assert rail.density_kg_m3 == RAIL_STEEL_DENSITY_KG_M3
    assert rail.mass_per_length_kg_m == pytest.approx(mass_kg_m, abs=0.01)


def test_the_papers_rounded_values_agree_with_60e1():
    """The paper's 3.038e-5 m^4 is 60E1's 3038.3 cm^4 to four figures: kept, with the section named."""
    paper = preset().rail
    rail = Config.from_dict(sectioned("60E1", area_m2=paper.area_m2, second_moment_m4=paper.second_moment_m4)).rail
    assert (rail.area_m2, rail.second_moment_m4, rail.section) == (paper.area_m2, paper.second_moment_m4, "60E1")


@pytest.mark.parametrize(
    "key, value", [("area_m2", 76.7e-4), ("second_moment_m4", 3.038e-5), ("second_moment_m4", 1.01 * 2337.9e-8)]
)
def test_a_value_that_disagrees_with_its_section_is_refused_naming_both_keys(key, value):
    data = sectioned("54E1", **{key: value})
    with pytest.raises(ParameterError) as err:
        Config.from_dict(data, source="config.toml")
    message = str(err.value)
    assert message.startswith(f"config.toml: rail.{key}: ") and "rail.section = '54E1'" in message


def test_a_value_within_a_tenth_of_a_percent_is_kept():
    rail = Config.from_dict(sectioned("54E1", second_moment_m4=1.0009 * 2337.9e-8)).rail
    assert rail.second_moment_m4 == 1.0009 * 2337.9e-8


@pytest.mark.parametrize("section", ["UIC60", "60e1", 60])
def test_an_unknown_section_is_refused_listing_the_sections(section):
    with pytest.raises(ParameterError) as err:
        Config.from_dict(sectioned(section))
    assert "rail.section" in str(err.value) and all(name in str(err.value) for name in EN_13674_1_SECTIONS)


def test_a_sectioned_rail_round_trips_through_toml_with_the_section_alone(tmp_path):
    config = Config.from_dict(sectioned("49E1"))
    path = tmp_path / "sectioned.toml"
    save_config(config, path)
    written = tomllib.loads(path.read_text())["rail"]
    assert written["section"] == "49E1" and "area_m2" not in written and "second_moment_m4" not in written
    assert load_config(path) == config
    assert "section" not in tomllib.loads(config_to_toml(preset()))["rail"]  # no section: none written


def test_a_sweep_over_sections_gives_each_its_rail():
    from diffwear_ti.runs.sweep import expand, plan

    data = {**sectioned("60E1"), "sweep": {"rail.section": ["60E1", "54E1", "49E1"]}}
    configs, _, swept = expand(data)
    assert [c.rail.second_moment_m4 for c in configs] == [
        pytest.approx(1e-8 * EN_13674_1_SECTIONS[s][1], rel=1e-12) for s in swept["rail.section"]
    ]
    assert len(plan(data).groups) == 3  # the section builds the track: one launch each


def test_the_section_table_is_no_parameter_set():
    with pytest.raises(ParameterError, match="unknown parameter set"):
        preset("rail_sections_en13674_1")


def test_the_templates_agree_on_the_parent_hardness():
    """Every template's rail is the paper's 274 HV (R260's 260 HBW, the least of its range), not the grade's
    middle for some and the paper's for others."""
    from diffwear_ti.config.groups import Rail
    from diffwear_ti.config.templates import TEMPLATE_NAMES, template_text

    for name in TEMPLATE_NAMES:
        rail = Rail.from_dict(tomllib.loads(template_text(name, "case.toml"))["rail"])
        assert rail.hardness_hv == preset().rail.hardness_hv == 274.0, name
