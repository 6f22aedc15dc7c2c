"""Hardness profiles and geometric irregularities along the rail (docs/model.md section 9).

Positions X in m on the rail grid; heights Z in m (a crest is Z > 0); hardness in HV.
"""

from __future__ import annotations

import numpy as np

from .profile_files import read_profile_points


def weld_repair_hardness(
    x_m, parent_hv, variation_length_m, magnitude_hv, repair_centre_m, repair_length_m, weld_hv=None
):
    """The lambda/Delta hardness of a weld repair (the paper's Figure 12 representation).

    Over u in [0, lambda] from each fusion line into the parent rail,
    H = H0 + (Delta/2) sin(2 pi u / lambda): a peak near the fusion line, a soft
    trough further out, H0 again at u = lambda; mirrored on both sides. Inside the
    repair (|X - centre| < L_r/2) the weld material has ``weld_hv`` (default H0).
    """
    for name, value in (
        ("parent_hv", parent_hv),
        ("variation_length_m", variation_length_m),
        ("repair_length_m", repair_length_m),
    ):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name}: must be finite and > 0, got {value!r}")
    if not np.isfinite(magnitude_hv) or magnitude_hv < 0 or magnitude_hv / 2 >= parent_hv:
        raise ValueError(f"magnitude_hv: must be >= 0 and below twice the parent hardness, got {magnitude_hv!r}")
    x = np.asarray(x_m, dtype=np.float64)
    u = np.abs(x - repair_centre_m) - 0.5 * repair_length_m
    haz = (u >= 0) & (u <= variation_length_m)
    h = np.full(x.shape, float(parent_hv))
    h = np.where(haz, parent_hv + 0.5 * magnitude_hv * np.sin(2.0 * np.pi * u / variation_length_m), h)
    return np.where(u < 0, parent_hv if weld_hv is None else weld_hv, h)


def cosine_irregularity(x_m, centre_m, length_m, height_m):
    """Z = (h/2)(1 - cos(2 pi (X - X0)/L)) over one length L centred at ``centre_m``, zero elsewhere.

    height_m > 0 is a bump (the paper's 200 mm / 0.1 mm case), < 0 a dip.
    """
    if not np.isfinite(length_m) or length_m <= 0:
        raise ValueError(f"length_m: must be finite and > 0, got {length_m!r}")
    x = np.asarray(x_m, dtype=np.float64)
    t = (x - centre_m) / length_m + 0.5
    inside = (t >= 0) & (t <= 1)
    return np.where(inside, 0.5 * height_m * (1.0 - np.cos(2.0 * np.pi * t)), 0.0)


def dipped_weld(x_m, centre_m, total_dip_angle_rad, length_m):
    """A dipped weld: two straight ramps meeting at the weld, each of slope total_angle/2, over ``length_m``.

    The depth is (total_angle/2)(length/2); the total dip angle is the change of slope at the weld
    (Jenkins et al. 1974).
    """
    if not np.isfinite(total_dip_angle_rad) or total_dip_angle_rad <= 0:
        raise ValueError(f"total_dip_angle_rad: must be finite and > 0, got {total_dip_angle_rad!r}")
    if not np.isfinite(length_m) or length_m <= 0:
        raise ValueError(f"length_m: must be finite and > 0, got {length_m!r}")
    x = np.asarray(x_m, dtype=np.float64)
    half = 0.5 * length_m
    r = np.abs(x - centre_m)
    return np.where(r < half, -0.5 * total_dip_angle_rad * (half - r), 0.0)


def read_profile_csv(path, x_m, column_scale=1.0e-3, value_name="value"):
    """Read a measured profile (:func:`~diffwear_ti.physics.profile_files.read_profile_points`) and interpolate
    it onto the grid x_m; outside the measured range the end values are held. ``column_scale`` converts the value
    column from the unit of a header-less file (1e-3 for a height in mm to m, 1 for a hardness in HV)."""
    positions, values = read_profile_points(path, column_scale, value_name)
    return np.interp(np.asarray(x_m, dtype=np.float64), positions, values)


def read_hardness_csv(path, x_m):
    """A measured hardness profile (position mm, HV) on the grid; every value must be > 0."""
    h = read_profile_csv(path, x_m, column_scale=1.0, value_name="hardness_hv")
    if np.any(h <= 0):
        raise ValueError(f"{path}: hardness_hv must be > 0 everywhere")
    return h


def read_geometry_csv(path, x_m):
    """A measured vertical profile (position mm, height mm) on the grid, in m."""
    return read_profile_csv(path, x_m, column_scale=1.0e-3, value_name="height_mm")
