"""A study's rail cases: the ``[[variant]]`` table, each variant's hardness and initial geometry over the wear
section (the models that draw them: :mod:`diffwear_ti.study.variants`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.errors import ParameterError
from .spec import ParameterGroup, param

HARDNESS_MODELS = ("homogeneous", "weld_repair", "csv")
GEOMETRY_MODELS = ("flat", "cosine", "dipped_weld", "csv")
WELD_REPAIR = {"hardness_model": ("weld_repair",)}
HARDNESS_CSV = {"hardness_model": ("csv",)}


@dataclass(frozen=True)
class Variant(ParameterGroup):
    """One rail case of a study: its hardness and initial geometry over the wear section.

    Positions are measured in the section (weld at ``section.weld_position_m``); CSV files hold
    (position mm from the section start, or from the weld with ``csv_positions = 'weld'``, value).
    """

    SECTION = "variant"
    name: str = param("variant name", "text", default="base")
    hardness_model: str = param("hardness along the section", "choice", default="homogeneous", choices=HARDNESS_MODELS)
    variation_length_m: float = param(
        "weld repair: variation length lambda of the HAZ hardness, m", "positive", default=0.07, used_with=WELD_REPAIR
    )
    magnitude_hv: float = param(
        "weld repair: peak-to-peak hardness variation Delta, HV", "nonnegative", default=0.0, used_with=WELD_REPAIR
    )
    repair_length_m: float = param(
        "weld repair: length of the repair (weld metal), m", "positive", default=0.03, used_with=WELD_REPAIR
    )
    weld_hardness_hv: float = param(
        "weld repair: hardness of the weld metal, HV (0: the parent rail's)",
        "nonnegative",
        default=0.0,
        used_with=WELD_REPAIR,
    )
    weld_wear_factor: float = param(
        "weld repair: factor on the wear coefficient in the weld metal, -",
        "positive",
        default=1.0,
        used_with=WELD_REPAIR,
    )
    hardness_csv: str = param(
        "hardness_model 'csv': file of (position mm, HV)", "text", default="", used_with=HARDNESS_CSV
    )
    geometry_model: str = param("initial rail geometry", "choice", default="flat", choices=GEOMETRY_MODELS)
    irregularity_length_m: float = param(
        "geometry 'cosine' or 'dipped_weld': length, m",
        "positive",
        default=0.2,
        used_with={"geometry_model": ("cosine", "dipped_weld")},
    )
    irregularity_height_m: float = param(
        "geometry 'cosine': height (negative: a dip), m",
        "finite",
        default=1e-4,
        used_with={"geometry_model": ("cosine",)},
    )
    dip_angle_rad: float = param(
        "geometry 'dipped_weld': total dip angle, rad",
        "nonnegative",
        default=0.0,
        used_with={"geometry_model": ("dipped_weld",)},
    )
    geometry_csv: str = param(
        "geometry_model 'csv': file of (position mm, height mm)",
        "text",
        default="",
        used_with={"geometry_model": ("csv",)},
    )
    csv_positions: str = param(
        "what the positions of hardness_csv and geometry_csv are measured from: the "
        "section start, or the weld centre (section.weld_position_m; negative before it)",
        "choice",
        default="section_start",
        choices=("section_start", "weld"),
    )

    def _check_consistency(self):
        if self.hardness_model == "csv" and not self.hardness_csv:
            raise ParameterError("variant.hardness_csv", "needs a file for hardness_model 'csv'")
        if self.geometry_model == "csv" and not self.geometry_csv:
            raise ParameterError("variant.geometry_csv", "needs a file for geometry_model 'csv'")
        if self.geometry_model == "dipped_weld" and self.dip_angle_rad <= 0:
            raise ParameterError("variant.dip_angle_rad", "must be > 0 for geometry_model 'dipped_weld'")
