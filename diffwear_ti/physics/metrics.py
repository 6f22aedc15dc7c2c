"""Surface-quality metrics of a longitudinal rail profile (docs/model.md section 10).

Profiles are sampled on a uniform grid (spacing dx_m, heights in m); results are
in mm and mrad, the units of the acceptance rules they are compared with.
"""

from __future__ import annotations

import numpy as np

DUTCH_SAMPLE_M = 0.005
DUTCH_AVERAGE_POINTS = 5
# ProRail limits on the maximum absolute gradient, mrad, by line speed, km/h
DUTCH_LIMIT_SPEED_KM_H = np.array([40.0, 140.0, 300.0])
DUTCH_LIMIT_MRAD = np.array([3.2, 1.8, 1.0])

EN14730_FLATNESS_LIMITS_MM = (0.2, 0.15, 0.1)
ARTC_RAMP_CHANGE_LIMIT_MRAD = 7.0


def _scalar_or_array(values):
    """A float for one profile, an array for a stack of them (the metrics work along the last axis)."""
    return float(values) if np.ndim(values) == 0 else values


def _window(profile_m, dx_m, x0_m, start_m, length_m):
    z = np.asarray(profile_m, dtype=np.float64)
    x = x0_m + dx_m * np.arange(z.shape[-1])
    if start_m is None:
        return x, z
    keep = (x >= start_m - 1e-12) & (x <= start_m + length_m + 1e-12)
    if np.count_nonzero(keep) < 3:
        raise ValueError("assessment window: fewer than three grid points inside it")
    return x[keep], z[..., keep]


def vertical_deviation_mm(profile_m, dx_m, x0_m=0.0, window_start_m=None, window_length_m=1.0):
    """Peak-to-valley (mm) after removing the least-squares straight line through the window.

    Window: [window_start_m, window_start_m + window_length_m], or the whole profile when
    window_start_m is None. Profiles along the last axis (one value per profile).
    """
    _, residual = detrended_residual_m(profile_m, dx_m, x0_m, window_start_m, window_length_m)
    return _scalar_or_array(1.0e3 * (residual.max(axis=-1) - residual.min(axis=-1)))


def detrended_residual_m(profile_m, dx_m, x0_m=0.0, window_start_m=None, window_length_m=1.0):
    """(x, heights less their least-squares straight line and mean) in the window: what the vertical deviation
    is the peak-to-valley of."""
    x, z = _window(profile_m, dx_m, x0_m, window_start_m, window_length_m)
    xc = x - x.mean()
    # a sum along each row (not a BLAS product), so a profile's value does not depend on the stack it is in
    slope = np.sum(z * xc, axis=-1) / np.sum(xc * xc)
    return x, z - z.mean(axis=-1, keepdims=True) - np.multiply.outer(slope, xc)


def versine_mm(profile_m, dx_m, base_m=1.0):
    """Largest |mid-chord offset| (mm) under a straightedge of ``base_m`` slid along the profile."""
    z = np.asarray(profile_m, dtype=np.float64)
    n = z.shape[-1]
    half = round(0.5 * base_m / dx_m)
    if 2 * half >= n:
        raise ValueError(f"base_m: a {base_m} m straightedge does not fit on the {dx_m * (n - 1)} m profile")
    offset = z[..., half : n - half] - 0.5 * (z[..., : n - 2 * half] + z[..., 2 * half :])
    return _scalar_or_array(1.0e3 * np.max(np.abs(offset), axis=-1))


def resample(profile_m, dx_m, step_m):
    """Linear resampling of grid profiles (last axis) at ``step_m`` from their first point."""
    z = np.asarray(profile_m, dtype=np.float64)
    n = z.shape[-1]
    t = np.arange(0.0, dx_m * (n - 1) + 1e-12, step_m) / dx_m
    i = np.minimum(np.floor(t).astype(np.int64), n - 2)
    w = t - i
    return z[..., i] * (1.0 - w) + z[..., i + 1] * w


def dutch_gradient_mrad(profile_m, dx_m):
    """Maximum absolute gradient (mrad) by the Dutch method.

    Resample at 5 mm, 5-point moving average (25 mm), first difference over 5 mm, max |.|.
    """
    _, gradient = dutch_gradient_along_mrad(profile_m, dx_m)
    return _scalar_or_array(np.max(np.abs(gradient), axis=-1))


def dutch_gradient_along_mrad(profile_m, dx_m):
    """(x, gradient in mrad) of the Dutch method along the profile (x: the middle of each 5 mm difference)."""
    z5 = resample(profile_m, dx_m, DUTCH_SAMPLE_M)
    m = z5.shape[-1]
    if m < DUTCH_AVERAGE_POINTS + 1:
        raise ValueError("profile_m: too short for the Dutch gradient (needs 30 mm)")
    smooth = (
        sum(z5[..., k : m - DUTCH_AVERAGE_POINTS + 1 + k] for k in range(DUTCH_AVERAGE_POINTS)) / DUTCH_AVERAGE_POINTS
    )
    x = DUTCH_SAMPLE_M * (0.5 * DUTCH_AVERAGE_POINTS + np.arange(smooth.shape[-1] - 1))
    return x, 1.0e3 * np.diff(smooth, axis=-1) / DUTCH_SAMPLE_M


def dutch_gradient_limit_mrad(speed_km_h):
    """ProRail's gradient limit for a line speed (linear between 40, 140 and 300 km/h, held outside)."""
    speed = np.asarray(speed_km_h, dtype=np.float64)
    if np.any(~np.isfinite(speed)) or np.any(speed <= 0):
        raise ValueError("speed_km_h: must be finite and > 0")
    return np.interp(speed, DUTCH_LIMIT_SPEED_KM_H, DUTCH_LIMIT_MRAD)


def dutch_quality_index(profile_m, dx_m, speed_km_h):
    """QI = maximum absolute gradient / the speed's limit; accepted if QI <= 1."""
    return dutch_gradient_mrad(profile_m, dx_m) / float(dutch_gradient_limit_mrad(speed_km_h))


def ramp_angle_change_mrad(profile_m, dx_m, base_m=0.05):
    """Largest change of ramp angle (mrad) between adjacent chords of ``base_m`` (ARTC: 7 mrad over 50 mm)."""
    _, change = ramp_angle_change_along_mrad(profile_m, dx_m, base_m)
    return _scalar_or_array(np.max(np.abs(change), axis=-1))


def ramp_angle_change_along_mrad(profile_m, dx_m, base_m=0.05):
    """(x, ramp-angle change in mrad) at every grid point with a whole chord of ``base_m`` on each side."""
    z = np.asarray(profile_m, dtype=np.float64)
    n = z.shape[-1]
    steps = round(base_m / dx_m)
    if 2 * steps >= n:
        raise ValueError(f"base_m: two {base_m} m chords do not fit on the profile")
    behind = (z[..., steps : n - steps] - z[..., : n - 2 * steps]) / (steps * dx_m)
    ahead = (z[..., 2 * steps :] - z[..., steps : n - steps]) / (steps * dx_m)
    return dx_m * np.arange(steps, n - steps), 1.0e3 * (ahead - behind)


def worst_position_m(metric, profile_m, dx_m):
    """Where along one profile (m from its first point) a metric is set: the point farthest from the least-
    squares line (``vertical_deviation_mm``), the steepest gradient (``max_gradient_mrad``), the sharpest
    ramp change (``ramp_angle_change_mrad``)."""
    along = {
        "vertical_deviation_mm": detrended_residual_m,
        "max_gradient_mrad": dutch_gradient_along_mrad,
        "ramp_angle_change_mrad": ramp_angle_change_along_mrad,
    }[metric]
    x, values = along(np.asarray(profile_m, dtype=np.float64), dx_m)
    return float(x[int(np.argmax(np.abs(values)))])


def surface_quality(profile_m, dx_m, speed_km_h=None):
    """All metrics of one profile as a dict (mm, mrad; QI when a line speed is given)."""
    out = {
        "vertical_deviation_mm": vertical_deviation_mm(profile_m, dx_m),
        "versine_mm": versine_mm(profile_m, dx_m),
        "max_gradient_mrad": dutch_gradient_mrad(profile_m, dx_m),
        "ramp_angle_change_mrad": ramp_angle_change_mrad(profile_m, dx_m),
    }
    if speed_km_h is not None:
        out["quality_index"] = out["max_gradient_mrad"] / float(dutch_gradient_limit_mrad(speed_km_h))
    return out
