"""The checks of a run's variants before Taichi starts (:func:`diffwear_ti.runs.preflight.preflight` runs them):
each variant's hardness and geometry on the section grid (CSV files read and checked, paths relative to the
config's folder), a weld repair that fits on the section, a rail irregularity a wheel can follow, the yield law
positive over the hardness, and every measured traverse read and checked once, before anything reads its
hardness."""

import math

import numpy as np

from ..config.bounds import HARDNESS_RANGE_HV, HEIGHT_RMS_PLAUSIBLE_M, TRAVERSE_END_TOLERANCE, TRAVERSE_MIN_CELLS
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..engine import section_grid
from ..physics import metrics, profiles
from ..study.variants import variant_geometry, variant_hardness


def section_points_m(config: Config):
    """The points of the section grid the checks read the variants on, m from the section start."""
    dx = config.numerics.grid_spacing_m
    return dx * np.arange(round(config.section.length_m / dx) + 1)


def repair_misfit(config: Config, variation_length_m: float, repair_length_m: float):
    """Why a weld repair does not fit on the section, or None where it does: the heat-affected zone reaches
    repair_length_m / 2 + lambda from the repair centre (``section.weld_position_m``), which must stay within
    the distance from the centre to each of the section's ends."""
    reach = 0.5 * repair_length_m + variation_length_m
    centre = config.section.weld_position_m
    ends = (("start", centre), ("end", config.section.length_m - centre))
    side, room = min(ends, key=lambda end: end[1])
    if reach <= room * (1.0 + 1e-12):
        return None
    return (
        f"the repair's heat-affected zone reaches repair_length_m / 2 + lambda = {1e3 * 0.5 * repair_length_m:g}"
        f" + {1e3 * variation_length_m:g} = {1e3 * reach:g} mm from the repair centre, beyond the section's "
        f"{side}, {1e3 * room:g} mm from it (section.weld_position_m = {centre:g} m, section.length_m = "
        f"{config.section.length_m:g} m): such a repair's hardness does not fit on the section"
    )


def check_variant(config: Config, index: int, source):
    """The variant's hardness and geometry on the section grid: readable, finite, plausible (a weld repair
    within the section)."""

    variant = config.variants[0] if len(config.variants) == 1 else config.variants[index]
    key = f"variant[{index}]"
    if variant.hardness_model == "weld_repair":
        misfit = repair_misfit(config, variant.variation_length_m, variant.repair_length_m)
        if misfit:
            raise ParameterError(f"{key}.variation_length_m", f"{variant.name}: {misfit}", source)
    dx = config.numerics.grid_spacing_m
    x = section_points_m(config)
    try:
        hardness = variant_hardness(variant, config, x)
    except (OSError, ValueError, UnicodeDecodeError) as err:
        field = "hardness_csv" if variant.hardness_model == "csv" else "magnitude_hv"
        raise ParameterError(f"{key}.{field}", f"{variant.name}: {err}", source) from None
    if not np.all(np.isfinite(hardness)) or np.any(hardness <= 0):
        raise ParameterError(
            f"{key}.hardness_model", f"{variant.name}: the hardness must be finite and > 0 along the section", source
        )
    law = config.plasticity
    low = law.yield_intercept_mpa + law.yield_slope_mpa_per_hv * hardness.min() - law.yield_standard_error_mpa
    if low <= 0:
        raise ParameterError(
            "plasticity.yield_standard_error_mpa",
            f"the yield law less one standard error is "
            f"{low:.0f} MPa at {hardness.min():.0f} HV ({variant.name}): it must stay positive",
            source,
        )
    try:
        geometry = variant_geometry(variant, config, x)
    except (OSError, ValueError, UnicodeDecodeError) as err:
        field = "geometry_csv" if variant.geometry_model == "csv" else "geometry_model"
        raise ParameterError(f"{key}.{field}", f"{variant.name}: {err}", source) from None
    if not np.all(np.isfinite(geometry)):
        raise ParameterError(f"{key}.geometry_model", f"{variant.name}: the geometry must be finite", source)
    if variant.geometry_model == "csv":
        check_measured_heights(geometry, config, f"{key}.geometry_csv", variant.name, source)
    steepest = float(np.max(np.abs(np.diff(geometry)))) / dx if geometry.size > 1 else 0.0
    radius = max(v.wheel_radius_m for v in config.vehicles)
    reach = radius * steepest / math.sqrt(1.0 + steepest**2)
    if reach >= section_grid.SEARCH_HALF_WIDTH_M:
        field = {"cosine": "irregularity_height_m", "dipped_weld": "dip_angle_rad"}.get(
            variant.geometry_model, "geometry_csv"
        )
        raise ParameterError(
            f"{key}.{field}",
            f"{variant.name}: slopes up to {1e3 * steepest:.0f} mrad put the "
            f"contact point up to {1e3 * reach:.0f} mm from the wheel centre, beyond the "
            f"{1e3 * section_grid.SEARCH_HALF_WIDTH_M:.0f} mm the contact search covers: not a rail "
            f"irregularity a wheel can follow",
            source,
        )


def height_rms_refusal(rms_m, over=""):
    """Why a measured profile whose heights vary about their line by ``rms_m`` (m, ``over`` where) is refused: outside
    HEIGHT_RMS_PLAUSIBLE_M its heights are in m or um read as mm; None inside (a run's geometry and a calibration's
    profiles are held to this one bound)."""
    low, high = HEIGHT_RMS_PLAUSIBLE_M
    if low <= rms_m <= high:
        return None
    return (
        f"its heights vary by {1e3 * rms_m:.3g} mm rms about their line{over}, outside {1e3 * low:g}-{1e3 * high:g} "
        f"mm of a rail: heights in m or um where mm were meant? (a header names the unit: height_mm, height_um, "
        f"height_m)"
    )


def check_measured_heights(geometry_m, config: Config, key, name, source):
    """Refuses a measured profile whose heights over the section are not a rail's (height_rms_refusal)."""
    _, residual = metrics.detrended_residual_m(
        geometry_m, config.numerics.grid_spacing_m, 0.0, 0.0, config.section.length_m
    )
    refusal = height_rms_refusal(float(np.sqrt(np.mean(residual**2))), " over the section")
    if refusal:
        raise ParameterError(key, f"{name}: {refusal}", source)


def check_traverse(variant, config: Config, key="variant", source=None) -> list:
    """A measured hardness traverse (hardness_model 'csv'), checked before anything that reads its hardness: its
    span at least TRAVERSE_MIN_CELLS grid cells and at most the section, every reading within HARDNESS_RANGE_HV;
    returns warnings for a traverse that does not straddle the weld centre and for an end held far from
    ``rail.hardness_hv``."""
    path = variant.hardness_csv
    try:
        positions, hardness = profiles.read_profile_points(path, column_scale=1.0, value_name="hardness_hv")
    except (OSError, ValueError) as err:
        raise ParameterError(f"{key}.hardness_csv", f"{variant.name}: {err}", source) from None
    span, cell = positions[-1] - positions[0], config.numerics.grid_spacing_m
    if span < TRAVERSE_MIN_CELLS * cell:
        raise ParameterError(
            "hardness traverse",
            f"spans {1e3 * span:.3g} mm, less than {TRAVERSE_MIN_CELLS} grid "
            f"cells ({1e3 * TRAVERSE_MIN_CELLS * cell:g} mm): positions in m where mm were meant? "
            f"(a header names the unit: position_mm or position_m)",
            str(path),
        )
    if span > config.section.length_m:
        raise ParameterError(
            "hardness traverse",
            f"spans {1e3 * span:.0f} mm, longer than the "
            f"{1e3 * config.section.length_m:.0f} mm wear section (section.length_m)",
            str(path),
        )
    lo, hi = HARDNESS_RANGE_HV
    outside = np.flatnonzero((hardness < lo) | (hardness > hi))
    if outside.size:
        k = outside[0]
        raise ParameterError(
            "hardness traverse",
            f"reads {hardness[k]:g} HV at {1e3 * positions[k]:g} mm, outside "
            f"{lo:g}-{hi:g} HV of rail steels: another unit, or a scaled column?",
            str(path),
        )
    parent = config.rail.hardness_hv
    weld = 0.0 if variant.csv_positions == "weld" else config.section.weld_position_m
    from_weld_mm = 1e3 * (positions[[0, -1]] - weld)
    held = hardness[0] if from_weld_mm[0] >= 0 else hardness[-1]
    one_side = (
        []
        if from_weld_mm[0] < 0 < from_weld_mm[1]
        else [
            (
                f"{path}: reads {from_weld_mm[0]:g} to {from_weld_mm[1]:g} mm from the weld centre, one side of it "
                f"only: the other side is held at the end value, {held:g} HV, and assess fits no lambda and Delta"
            )
        ]
    )
    return one_side + [
        f"{path}: its {end} end, {value:g} HV, is held along the section, {abs(value / parent - 1):.0%} away from "
        f"rail.hardness_hv = {parent:g} HV"
        for end, value in (("first", hardness[0]), ("last", hardness[-1]))
        if abs(value - parent) > TRAVERSE_END_TOLERANCE * parent
    ]


def check_traverses(groups, source) -> list:
    """Every variant's measured traverse (:func:`check_traverse`), before anything reads its hardness (the steps
    of 'max_depth', the yield law); their warnings, each once."""
    warnings = []
    for group in groups:
        for i, cfg in enumerate(group.variant_configs):
            variant = cfg.variants[0] if len(cfg.variants) == 1 else cfg.variants[i]
            if variant.hardness_model == "csv":
                warnings += [w for w in check_traverse(variant, cfg, f"variant[{i}]", source) if w not in warnings]
    return warnings
