"""The wear section on its grid, and the rail profile as the wheel sees it there: *contact rows*.

A passage starts ``numerics.run_in_length_m`` before the wear section and ends at the section's end. The rail
profile enters as contact rows on a grid over the wear section (plus a margin): for the wheel centre above
each grid point, the envelope z_c and shift S (geometry, docs/model.md section 3), and from the least-squares
curvature at the contact point the Hertz data that scale with the load: a = a1 N^(1/3), b = b1 N^(1/3),
N = C_H delta^1.5, and Carter's saturation creepage xi_s = mu xs1 N^(1/3) (Kalker-matched, docs/model.md
section 4). Beyond the row the values of its end points hold (the rail continues at the level of the section's
ends, so the dynamics never sees a step). :func:`contact_row` is the NumPy reference of the contact-row kernel
(:mod:`diffwear_ti.engine.contact_rows`)."""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..config.study_config import Config
from ..config.vehicle import Vehicle
from ..physics import equivalent_ellipse, geometry, hertz
from ..physics.static_contact import MAX_CONCAVITY_OF_WHEEL, static_patch
from .layouts import CONTACT_ROW

SEARCH_HALF_WIDTH_M = 0.05
RUN_OUT_M = 0.05


@dataclass(frozen=True)
class SectionGeometry:
    """Where the wear section lies in the track model (model coordinates, m)."""

    start_m: float
    length_m: float
    weld_m: float
    run_in_m: float
    grid_spacing_m: float

    @classmethod
    def from_config(cls, config: Config, track_length_m: float):
        sec, num = config.section, config.numerics
        bays = round(track_length_m / config.track.sleeper_spacing_m)
        weld = (bays // 2) * config.track.sleeper_spacing_m + sec.weld_offset_from_sleeper_m
        start = weld - sec.weld_position_m
        geometry_ = cls(
            start_m=start,
            length_m=sec.length_m,
            weld_m=weld,
            run_in_m=num.run_in_length_m,
            grid_spacing_m=num.grid_spacing_m,
        )
        margin = 3.0 * config.track.sleeper_spacing_m
        if start - num.run_in_length_m < margin or start + sec.length_m + RUN_OUT_M > track_length_m - margin:
            raise ValueError(
                f"numerics.model_bays: the {track_length_m:.2f} m track model is too short for a "
                f"{num.run_in_length_m} m run-in and a {sec.length_m} m section with {margin:.2f} m clear at both ends"
            )
        return geometry_

    @property
    def n_points(self) -> int:
        return round(self.length_m / self.grid_spacing_m) + 1

    def section_x(self):
        """Model X of the section's grid points, m."""
        return self.start_m + self.grid_spacing_m * np.arange(self.n_points)

    @property
    def row_margin_points(self) -> int:
        return int(np.ceil(SEARCH_HALF_WIDTH_M / self.grid_spacing_m)) + 2

    @property
    def row_x0_m(self) -> float:
        return self.start_m - self.row_margin_points * self.grid_spacing_m

    @property
    def row_points(self) -> int:
        return self.n_points + 2 * self.row_margin_points

    @property
    def path_start_m(self) -> float:
        return self.start_m - self.run_in_m

    @property
    def path_end_m(self) -> float:
        """The wheel runs on past the section's end, so its last points are swept by the whole patch."""
        return self.start_m + self.length_m + RUN_OUT_M


def contact_row(profile_m, config: Config, vehicle: Vehicle, section: SectionGeometry, contact_half_length_m=None):
    """The contact row (CONTACT_ROW.count channels x section.row_points) of one section profile and one wheel.

    profile_m: rail height on the section grid (``section.n_points`` values, m).
    contact_half_length_m: the window of the least-squares curvature (default: the static
    Hertz semi-axis a of this wheel on a flat rail). The float64 reference of
    :class:`diffwear_ti.contact_rows.ContactRowBuilder`.
    """
    z = np.asarray(profile_m, dtype=np.float64)
    if z.shape != (section.n_points,):
        raise ValueError(f"profile_m: needs {section.n_points} values on the section grid, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError("profile_m: must be finite everywhere")
    rail = config.rail
    radius = vehicle.wheel_radius_m
    m = section.row_margin_points
    padded = np.pad(z, m, mode="edge")
    dx = section.grid_spacing_m
    if contact_half_length_m is None:
        contact_half_length_m = static_patch(config, vehicle)["a_m"]
    z_c, shift, offset = geometry.wheel_envelope(padded, dx, radius, SEARCH_HALF_WIDTH_M)
    _, curvature = geometry.lsq_slope_curvature(padded, dx, contact_half_length_m)
    too_concave = geometry.concave_beyond_wheel(curvature, radius)
    two_point = geometry.two_point_contact(offset, too_concave)
    # curvature at the contact point of each wheel position; where it is concave beyond the
    # wheel, the Hertz data are those of a rail just flatter than the wheel (two-point flagged)
    k_contact = geometry.interpolate_on_grid(curvature, 0.0, dx, dx * np.arange(padded.size) + shift)
    k_contact = np.minimum(k_contact, MAX_CONCAVITY_OF_WHEEL / radius)
    A, B = hertz.wheel_rail_curvatures(radius, k_contact, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    unit = hertz.hertz_ellipse_tabulated(np.ones_like(A), A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    c11 = hertz.kalker_c11(unit["a_m"] / unit["b_m"], rail.poisson_ratio)
    row = np.empty((CONTACT_ROW.count, padded.size))
    row[CONTACT_ROW.zc_m] = z_c
    row[CONTACT_ROW.shift_m] = shift
    row[CONTACT_ROW.hertz_constant] = unit["hertz_constant_n_m15"]
    row[CONTACT_ROW.a_unit_m] = unit["a_m"]
    row[CONTACT_ROW.b_unit_m] = unit["b_m"]
    row[CONTACT_ROW.saturation_unit] = 2.0 / (rail.shear_modulus_pa * unit["a_m"] * unit["b_m"] * c11)
    row[CONTACT_ROW.two_point] = two_point.astype(np.float64)
    row[CONTACT_ROW.cx] = hertz.strip_slip_coefficient(
        unit["a_m"] / unit["b_m"], rail.poisson_ratio, config.contact.cx_mode
    )
    row[CONTACT_ROW.height_m] = padded
    row[CONTACT_ROW.height_integral_m2] = equivalent_ellipse.cumulative_integral(padded, dx)
    row[CONTACT_ROW.curvature_b_1_m] = B
    row[CONTACT_ROW.cx_kalker] = float(config.contact.cx_mode == "kalker")
    return row


# ---------------------------------------------------------------- per-step physics: NumPy twins beside ti.func


def row_position(x0_m, dx_m, n_points, x_m):
    """(i, w): the grid interval of position x_m (linear weight w; end values held outside)."""
    t = min(max((x_m - x0_m) / dx_m, 0.0), n_points - 1.0)
    i = min(int(np.floor(t)), n_points - 2)
    return i, t - i


STEPPED_CHANNELS = CONTACT_ROW.height_m
"""The contact-row channels looked up at every step (the first ones; the profile channels after them are
read where they are needed)."""


def row_values(row, x0_m, dx_m, x_m):
    """The stepped channels of a contact row at wheel position x_m: linear between grid points, end values
    held outside; the two-point channel is that of the nearest grid point."""
    i, w = row_position(x0_m, dx_m, row.shape[1], x_m)
    out = row[:STEPPED_CHANNELS, i] * (1.0 - w) + row[:STEPPED_CHANNELS, i + 1] * w
    out[CONTACT_ROW.two_point] = row[CONTACT_ROW.two_point, i + int(w >= 0.5)]
    return out


@ti.func
def row_position_ti(x0: ti.f64, dx: ti.f64, n: ti.i32, x: ti.f64):
    """Twin of :func:`row_position`."""
    t = ti.min(ti.max((x - x0) / dx, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
    return i, t - i


@ti.func
def row_channel_ti(rows: ti.template(), r: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64, channel: ti.template()):
    """One stepped channel of row r at wheel position x, as :func:`row_values_ti` gives it."""
    i, w = row_position_ti(x0, dx, rows.shape[2], x)
    return rows[r, channel, i] * (1.0 - w) + rows[r, channel, i + 1] * w


@ti.func
def row_values_ti(rows: ti.template(), r: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64):
    """Twin of :func:`row_values`: the stepped channels of row r at wheel position x, as a vector."""
    i, w = row_position_ti(x0, dx, rows.shape[2], x)
    out = ti.Vector([0.0] * STEPPED_CHANNELS)
    for c in ti.static(range(STEPPED_CHANNELS)):
        out[c] = rows[r, c, i] * (1.0 - w) + rows[r, c, i + 1] * w
    nearest = i
    if w >= 0.5:
        nearest = i + 1
    out[CONTACT_ROW.two_point] = rows[r, CONTACT_ROW.two_point, nearest]
    return out
