"""The rail sections of EN 13674-1:2011 by name (``rail.section``): each section's cross-section area, its second
moment of area about the horizontal axis and its mass per metre, and the rail keys a section sets. The table, with
its citation and what was checked, is ``parameter_sets/rail_sections_en13674_1.toml``."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.errors import ParameterError
from .shipped import shipped_table

SECTIONS_FILE = "rail_sections_en13674_1.toml"
"""The section table among the parameter sets (a table, not a config: :func:`~.study_config.preset` refuses it)."""
SECTION_AGREEMENT = 1e-3
"""The relative difference by which an explicit area or second moment may differ from its section's: 0.1 %, the
rounding of a value given to four figures (the paper's 3.038e-5 m^4 for 60E1's 3038.3 cm^4 agrees)."""


@dataclass(frozen=True)
class RailSection:
    """One rail section: its area, cm^2, second moment about the horizontal axis, cm^4, and mass, kg/m."""

    name: str
    area_cm2: float
    second_moment_cm4: float
    mass_kg_m: float

    @property
    def area_m2(self) -> float:
        return 1e-4 * self.area_cm2

    @property
    def second_moment_m4(self) -> float:
        return 1e-8 * self.second_moment_cm4

    def rail_keys(self) -> dict:
        """{rail key: value} of what the section sets."""
        return {"area_m2": self.area_m2, "second_moment_m4": self.second_moment_m4}


def read_sections() -> dict:
    """{name: RailSection} of the shipped table, in its order."""
    return {name: RailSection(name, **row) for name, row in shipped_table(SECTIONS_FILE).items()}


RAIL_SECTIONS = read_sections()
SECTION_NAMES = tuple(RAIL_SECTIONS)


def rail_section(name) -> RailSection:
    """The section ``rail.section`` names; an unknown one is refused, naming the sections there are."""
    if not isinstance(name, str) or name not in RAIL_SECTIONS:
        raise ParameterError(
            "rail.section", f"unknown section {name!r}; the sections of EN 13674-1: {', '.join(SECTION_NAMES)}"
        )
    return RAIL_SECTIONS[name]


def agrees(value, section_value) -> bool:
    return isinstance(value, (int, float)) and abs(value - section_value) <= SECTION_AGREEMENT * section_value


def with_section(rail: dict) -> dict:
    """A ``[rail]`` table with what its section sets filled in: an area or second moment given too is kept where
    it agrees with the section's (SECTION_AGREEMENT), and refused, naming both keys, where it does not."""
    section = rail_section(rail["section"])
    for key, value in section.rail_keys().items():
        if key in rail and not agrees(rail[key], value):
            raise ParameterError(
                f"rail.{key}",
                f"{rail[key]!r} disagrees with rail.section = {section.name!r}, "
                f"whose {key} is {value:.6g} (EN 13674-1): give one of them",
            )
    return {**section.rail_keys(), **rail}


def is_the_sections(rail: dict) -> bool:
    """Whether a table's area and second moment are exactly its section's (a config then writes the section
    alone)."""
    return all(rail.get(key) == value for key, value in rail_section(rail["section"]).rail_keys().items())
