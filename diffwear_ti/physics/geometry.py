"""Contact geometry on the rail grid (docs/model.md section 3; the paper's Eq. 1).

The wheel is a rigid circle of radius R on the rail profile Z(X) (m, up positive).
For a wheel centre above X, the wheel-centre height (less R) is the envelope

    z_c(X) = max_s [Z(X + s) + sqrt(R^2 - s^2)] - R,

and the contact point lies at X + S, S the argmax; at a single contact point
S/R = Z'(X+S) / sqrt(1 + Z'(X+S)^2) (Eq. 1). z_c is the irregularity that the
dynamics sees and S places the wear. The rail's longitudinal slope and
curvature are those of the least-squares parabola through the profile over a
window (the contact length), the shape Hertz assumes.

Grid convention: samples Z[i] at X = x0 + i dx; outside the grid the profile
continues at the level of its nearest end (the rail outside the section does not wear).
"""

import functools

import numpy as np
import taichi as ti


def _padded(profile, pad):
    return np.pad(np.asarray(profile, dtype=np.float64), pad, mode="edge")


@functools.lru_cache(maxsize=256)
def lsq_parabola_weights(half_points):
    """Correlation weights giving slope*dx and curvature*dx^2 of the least-squares parabola through 2M+1 points
    (read-only arrays, kept for the next call: the contact rows ask for the same few every wear step)."""
    j = np.arange(-half_points, half_points + 1, dtype=np.float64)
    slope_w = j / np.sum(j * j)
    centred = j * j - np.mean(j * j)
    curv_w = 2.0 * centred / np.sum(centred * centred)
    slope_w.flags.writeable = False
    curv_w.flags.writeable = False
    return slope_w, curv_w


def lsq_slope_curvature(profile_m, dx_m, half_window_m):
    """Slope Z' (-) and curvature Z'' (1/m) at every grid point from the least-squares parabola
    through the points within +-half_window_m (at least one neighbour each side)."""
    half_points = lsq_half_points(half_window_m, dx_m)
    slope_w, curv_w = lsq_parabola_weights(half_points)
    z = _padded(profile_m, half_points)
    windows = np.lib.stride_tricks.sliding_window_view(z, 2 * half_points + 1)
    # heights relative to the window's centre: a level window gives exactly zero slope and curvature
    windows = windows - windows[:, half_points : half_points + 1]
    return windows @ slope_w / dx_m, windows @ curv_w / dx_m**2


def lsq_half_points(half_window_m, dx_m) -> int:
    """Grid points each side of the least-squares window (at least one)."""
    return max(1, round(half_window_m / dx_m))


def wheel_envelope(profile_m, dx_m, wheel_radius_m, search_half_width_m=0.05):
    """Wheel-centre envelope z_c (m) and contact shift S (m) for a wheel centre above every grid point.

    The maximum over grid offsets |s| <= search_half_width_m is refined to sub-grid
    accuracy by the parabola through the best offset and its two neighbours. The search
    is narrowed to what can hold the contact: at a contact point the circle's slope s/sqrt(R^2 - s^2)
    equals the rail's (one-sided) slope, so |S| <= R max|Z'|, with max|Z'| that of the grid's
    piecewise-linear profile.
    Returns (z_c, S, offset_index), offset_index the best grid offset (for two-point checks).
    """
    z = np.asarray(profile_m, dtype=np.float64)
    if search_half_width_m >= wheel_radius_m:
        raise ValueError("search_half_width_m: must be smaller than the wheel radius")
    max_slope = float(np.max(np.abs(np.diff(z)))) / dx_m if z.size > 1 else 0.0
    half = envelope_half_points(max_slope, wheel_radius_m, dx_m, search_half_width_m)
    circle = circle_drop(dx_m * np.arange(-half, half + 1, dtype=np.float64), wheel_radius_m)
    windows = np.lib.stride_tricks.sliding_window_view(_padded(z, half), 2 * half + 1)
    n = z.size
    best = np.empty(n, dtype=np.int64)
    chunk = max(1, 2_000_000 // (2 * half + 1))
    for start in range(0, n, chunk):
        best[start : start + chunk] = np.argmax(windows[start : start + chunk] + circle, axis=1)
    best = np.clip(best, 1, 2 * half - 1)
    rows = np.arange(n)
    f_minus = windows[rows, best - 1] + circle[best - 1]
    f_zero = windows[rows, best] + circle[best]
    f_plus = windows[rows, best + 1] + circle[best + 1]
    denom = f_minus - 2.0 * f_zero + f_plus
    safe = np.where(denom < 0, denom, -1.0)
    delta = np.where(denom < 0, 0.5 * (f_minus - f_plus) / safe, 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    z_c = f_zero - 0.25 * (f_minus - f_plus) * delta
    shift = (best - half + delta) * dx_m
    return z_c, shift, best - half


def envelope_half_points(max_slope, wheel_radius_m, dx_m, search_half_width_m):
    """Grid offsets each side that can hold the contact: |S| <= R max|Z'| (with a 5 % and two-point margin),
    at most ``search_half_width_m``, at least two."""
    reach = wheel_radius_m * max_slope / np.sqrt(1.0 + max_slope**2)
    return max(2, int(np.ceil(min(search_half_width_m, 1.05 * reach + 2.0 * dx_m) / dx_m)))


def circle_drop(s_m, wheel_radius_m):
    """sqrt(R^2 - s^2) - R, the wheel's height at offset s below its lowest point, without cancellation."""
    s = np.asarray(s_m, dtype=np.float64)
    return -s * s / (wheel_radius_m + np.sqrt(wheel_radius_m**2 - s * s))


def concave_beyond_wheel(curvature_1_m, wheel_radius_m):
    """Rail points whose concave curvature Z'' exceeds the wheel's 1/R (no single contact possible there)."""
    return np.asarray(curvature_1_m) > 1.0 / wheel_radius_m


def two_point_contact(offset_index, too_concave):
    """For each wheel position: True where the contact point sits on, or jumps over, rail points
    that are concave beyond the wheel (the wheel bridges them, touching on both sides).

    offset_index: the envelope's best grid offset per wheel position; too_concave: per rail point.
    """
    n = offset_index.size
    contact = np.clip(np.arange(n) + offset_index, 0, n - 1)
    nxt = np.append(contact[1:], contact[-1])
    lo = np.minimum(contact, nxt)
    hi = np.maximum(contact, nxt)
    counts = np.concatenate(([0], np.cumsum(np.asarray(too_concave, dtype=np.int64))))
    return counts[hi + 1] - counts[lo] > 0


def contact_geometry(profile_m, dx_m, wheel_radius_m, contact_half_length_m, search_half_width_m=0.05):
    """Everything the dynamics and the wear need from the profile, for one wheel radius.

    Returns a dict: ``z_c_m`` (envelope), ``shift_m`` (S), ``slope`` and ``curvature_1_m``
    (least-squares parabola over +-contact_half_length_m, at the rail points),
    ``too_concave`` (per rail point) and ``two_point`` (per wheel position).
    """
    z_c, shift, offset = wheel_envelope(profile_m, dx_m, wheel_radius_m, search_half_width_m)
    slope, curvature = lsq_slope_curvature(profile_m, dx_m, contact_half_length_m)
    too_concave = concave_beyond_wheel(curvature, wheel_radius_m)
    return {
        "z_c_m": z_c,
        "shift_m": shift,
        "slope": slope,
        "curvature_1_m": curvature,
        "too_concave": too_concave,
        "two_point": two_point_contact(offset, too_concave),
    }


def interpolate_on_grid(values, x0_m, dx_m, x_m):
    """Linear interpolation of grid values at positions x_m, held at the end values outside."""
    values = np.asarray(values, dtype=np.float64)
    t = np.clip((np.asarray(x_m, dtype=np.float64) - x0_m) / dx_m, 0.0, values.size - 1.0)
    i = np.minimum(np.floor(t).astype(np.int64), values.size - 2)
    w = t - i
    return values[i] * (1.0 - w) + values[i + 1] * w


@ti.func
def grid_value_ti(values: ti.template(), start: ti.i32, n: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64) -> ti.f64:
    """Twin of :func:`interpolate_on_grid` for the n grid values of a flat table from ``start``, at one position."""
    t = ti.min(ti.max((x - x0) / dx, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
    w = t - i
    return values[start + i] * (1.0 - w) + values[start + i + 1] * w
