"""The rail steel grades of EN 13674-1 (``rail.grade``): each grade's hardness range, and the hardness a grade
stands for where ``rail.hardness_hv`` is not given. The table, with its citation, is
``parameter_sets/rail_grades_en13674_1.toml``."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.constants import HB_PER_HV
from ..core.errors import ParameterError
from .shipped import shipped_table

GRADES_FILE = "rail_grades_en13674_1.toml"
"""The grade table among the parameter sets (a table, not a config: :func:`~.study_config.preset` refuses it)."""


@dataclass(frozen=True)
class RailGrade:
    """One steel grade: its hardness range on the running surface, HBW, and what steel it is."""

    name: str
    hardness_min_hbw: float
    hardness_max_hbw: float
    steel: str

    @property
    def hardness_hbw(self) -> float:
        """The middle of the range, HBW."""
        return 0.5 * (self.hardness_min_hbw + self.hardness_max_hbw)

    @property
    def hardness_hv(self) -> float:
        """The middle of the range as Vickers hardness, HV (HV = HB / HB_PER_HV)."""
        return self.hardness_hbw / HB_PER_HV


def read_grades() -> dict:
    """{name: RailGrade} of the shipped table, in its order."""
    return {name: RailGrade(name, **row) for name, row in shipped_table(GRADES_FILE).items()}


RAIL_GRADES = read_grades()
GRADE_NAMES = tuple(RAIL_GRADES)


def grade_hardness_hv(grade) -> float:
    """The hardness ``rail.grade`` stands for, HV; an unknown grade is refused, naming the grades there are."""
    if not isinstance(grade, str) or grade not in RAIL_GRADES:
        raise ParameterError(
            "rail.grade", f"unknown grade {grade!r}; the grades of EN 13674-1: {', '.join(GRADE_NAMES)}"
        )
    return RAIL_GRADES[grade].hardness_hv
