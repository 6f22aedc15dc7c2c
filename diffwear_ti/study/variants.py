"""A variant's rail on the section grid: its hardness, its wear-coefficient factor and its initial geometry."""

from __future__ import annotations

import numpy as np

from ..config.study_config import Config
from ..config.variant import Variant
from ..physics import profiles


def variant_hardness(variant: Variant, config: Config, x_section_m):
    """Hardness (HV) of one variant at section positions x_section_m (m from the section start)."""
    h0 = config.rail.hardness_hv
    if variant.hardness_model == "homogeneous":
        return np.full(x_section_m.shape, h0)
    if variant.hardness_model == "weld_repair":
        return profiles.weld_repair_hardness(
            x_section_m,
            h0,
            variant.variation_length_m,
            variant.magnitude_hv,
            config.section.weld_position_m,
            variant.repair_length_m,
            weld_hv=variant.weld_hardness_hv or None,
        )
    return profiles.read_hardness_csv(variant.hardness_csv, csv_positions_m(variant, config, x_section_m))


def csv_positions_m(variant: Variant, config: Config, x_section_m):
    """The section's positions in the frame of the variant's CSV files (from the section start or the weld)."""
    return x_section_m - config.section.weld_position_m if variant.csv_positions == "weld" else x_section_m


def variant_wear_scale(variant: Variant, config: Config, x_section_m, hardness_hv):
    """The factor on the wear coefficient along the section: the weld metal's ``weld_wear_factor`` inside a
    weld repair, times (H / H0)^-n of the hardness-dependent law (``wear.hardness_exponent``), H0 the parent's,
    times ``wear.coefficient_scale``."""
    scale = np.ones(x_section_m.shape)
    if variant.hardness_model == "weld_repair":
        inside = np.abs(x_section_m - config.section.weld_position_m) < 0.5 * variant.repair_length_m
        scale = np.where(inside, variant.weld_wear_factor, 1.0)
    n = config.wear.hardness_exponent
    if n != 0.0:
        scale = scale * (np.asarray(hardness_hv) / config.rail.hardness_hv) ** (-n)
    if config.wear.coefficient_scale != 1.0:
        scale = scale * config.wear.coefficient_scale
    return scale


def variant_geometry(variant: Variant, config: Config, x_section_m):
    """Initial rail height (m) of one variant at section positions x_section_m."""
    weld = config.section.weld_position_m
    if variant.geometry_model == "flat":
        return np.zeros(x_section_m.shape)
    if variant.geometry_model == "cosine":
        return profiles.cosine_irregularity(
            x_section_m, weld, variant.irregularity_length_m, variant.irregularity_height_m
        )
    if variant.geometry_model == "dipped_weld":
        return profiles.dipped_weld(x_section_m, weld, variant.dip_angle_rad, variant.irregularity_length_m)
    return profiles.read_geometry_csv(variant.geometry_csv, csv_positions_m(variant, config, x_section_m))
