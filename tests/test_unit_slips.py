"""A value in another unit than its key's (cm^2 for m^2, mm for m, MN/m for N/m, a percentage for a ratio, t for kg)
is refused before a run, naming the key and what a value looks like: the audit found each of these run with exit 0.
The plausible ranges lie a factor of ten or more beyond any rail's, track's or vehicle's, so every shipped rail
section, grade and study stays inside them."""

import math

import pytest

from diffwear_ti.config.grades import GRADE_NAMES
from diffwear_ti.config.groups import Rail
from diffwear_ti.config.rail_sections import SECTION_NAMES
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.runs.preflight import preflight
from diffwear_ti.runs.sweep import plan

SLIPS = [
    ("rail", "area_m2", 76.7, "cm^2 are 1e-4 m^2"),
    ("rail", "second_moment_m4", 3038.0, "cm^4 are 1e-8 m^4"),
    ("rail", "density_kg_m3", 7.85, "7850 kg/m^3"),
    ("rail", "youngs_modulus_pa", 210.0, "not GPa"),
    ("rail", "crown_radius_m", 300.0, "not mm"),
    ("rail", "hardness_hv", 2740.0, "R260 274 HV"),
    ("track", "sleeper_spacing_m", 650.0, "not mm"),
    ("track", "pad_stiffness_n_m", 195.0, "not MN/m"),
    ("track", "ballast_stiffness_n_m", 65.0, "not MN/m"),
    ("track", "pad_damping_ratio", 10.0, "10 % is 0.1"),
    ("track", "ballast_damping_ratio", 50.0, "50 % is 0.5"),
    ("track", "sleeper_mass_kg", 0.325, "not t"),
    ("vehicle", "unsprung_mass_kg", 1.8, "not t"),
    ("vehicle", "wheel_radius_m", 460.0, "not mm"),
]


def check(data):
    preflight(plan(data, "cfg.toml").groups, "cfg.toml", memory_limit_bytes=math.inf)


@pytest.mark.parametrize("group,key,value,hint", SLIPS, ids=[f"{g}.{k}" for g, k, _, _ in SLIPS])
def test_a_value_in_another_unit_is_refused_naming_the_key(short_study, group, key, value, hint):
    data = short_study()
    (data[group][0] if group == "vehicle" else data[group])[key] = value
    named = f"{group}[0].{key}" if group == "vehicle" else f"{group}.{key}"
    with pytest.raises(ParameterError, match="must lie in") as refusal:
        check(data)
    assert refusal.value.key == named and hint in refusal.value.reason, refusal.value


def test_a_grid_in_mm_is_refused_for_the_contact_it_cannot_resolve(short_study):
    """0.2 (mm meant) for numerics.grid_spacing_m: six section points under a 7 mm contact, which ran to 0.0016 mm
    against 0.0032 mm on the right grid, exit 0. The least a grid may be is a fifth of the smallest contact
    half-length of the traffic; the tests' coarse 0.5 mm grid is well inside it."""
    data = short_study()
    data["numerics"]["grid_spacing_m"] = 0.2
    with pytest.raises(ParameterError, match="too coarse") as refusal:
        check(data)
    assert refusal.value.key == "numerics.grid_spacing_m" and "a0 = 7.12 mm" in refusal.value.reason
    data["numerics"]["grid_spacing_m"] = 1.4e-3  # a0 / 1.4 mm = 5.1 cells: accepted
    check(data)
    data["numerics"]["grid_spacing_m"] = 1.5e-3
    with pytest.raises(ParameterError, match="fewer than 5"):
        check(data)


@pytest.mark.parametrize("section", SECTION_NAMES)
def test_every_shipped_rail_section_and_grade_is_plausible(paper, section):
    """Each EN 13674-1 section's area and second moment, and each grade's hardness, build a rail."""
    rail = paper.rail.to_dict()
    for key in ("area_m2", "second_moment_m4", "hardness_hv"):
        del rail[key]
    for grade in GRADE_NAMES:
        built = Rail.from_dict({**rail, "section": section, "grade": grade})
        assert built.section == section and 150.0 <= built.hardness_hv <= 600.0


@pytest.mark.parametrize(
    "header,scale,refused", [("height_mm", 1.0, False), ("height", 1e-3, True), ("height_m", 1e-3, False)]
)
def test_a_measured_profile_in_m_under_a_header_without_a_unit_is_refused(
    short_study, tmp_path, header, scale, refused
):
    """A 0.05 mm dip (a cosine over 200 mm about the weld) written in m under a header that names no unit is read as
    mm, 1000 times too shallow (it ran with exit 0); with its unit named, or in mm, it is the dip it is."""
    import numpy as np

    x_mm = np.arange(-100.0, 101.0, 2.0)
    dip_mm = -0.025 * (1.0 + np.cos(np.pi * x_mm / 100.0))
    rows = "\n".join(f"{x:g},{z * scale:.10f}" for x, z in zip(x_mm, dip_mm))
    (tmp_path / "dip.csv").write_text(f"position_mm,{header}\n{rows}\n")
    data = short_study()
    data["variant"] = [
        {"name": "dip", "geometry_model": "csv", "geometry_csv": str(tmp_path / "dip.csv"), "csv_positions": "weld"}
    ]
    if refused:
        with pytest.raises(ParameterError, match="heights in m or um where mm were meant") as refusal:
            check(data)
        assert refusal.value.key == "variant[0].geometry_csv"
    else:
        check(data)
