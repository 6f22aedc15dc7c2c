"""What one wheel passage needs, shared by the Taichi engine and the float64 reference.

A passage is one wheel of one vehicle type running over the track model: it
starts ``numerics.run_in_length_m`` before the wear section, in static
equilibrium at the steady creepage for its torque, and ends at the section's end.

The rail profile enters as *contact rows* on a grid over the wear section
(plus a margin): for the wheel centre above each grid point, the envelope
z_c and shift S (geometry, MODEL.md section 3), and from the least-squares
curvature at the contact point the Hertz data that scale with the load:
a = a1 N^(1/3), b = b1 N^(1/3), N = C_H delta^1.5, and Carter's saturation
creepage xi_s = mu xs1 N^(1/3) (Kalker-matched, MODEL.md section 4). Beyond
the row the values of its end points hold (the rail continues at the level of
the section's ends, so the dynamics never sees a step).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .parameters import Config, Vehicle
from .physics import creep, geometry, hertz

TRACTION_CODES = {"constant_torque": 0, "constant_power": 1, "constant_creepage": 2, "free_wheel": 3}

# contact-row channels
ROW_ZC, ROW_SHIFT, ROW_CH, ROW_A1, ROW_B1, ROW_XS1, ROW_TWO_POINT, ROW_CX = range(8)
ROW_CHANNELS = 8

# per-member parameter columns
(P_SPEED, P_WHEEL_MASS, P_LOAD, P_RADIUS, P_INERTIA, P_TORQUE, P_MODE, P_CREEPAGE, P_MU, P_X_START,
 P_N_STEPS, P_ROW, P_OMEGA0, P_POWER, P_VARIANT) = range(15)
MEMBER_COLUMNS = 15

# record channels
(R_X_WHEEL, R_X_CONTACT, R_NORMAL, R_CREEPAGE, R_CREEP_FORCE, R_A, R_B, R_P0, R_RAIL, R_WHEEL, R_OMEGA,
 R_FLAGS) = range(12)
RECORD_CHANNELS = 12
RECORD_NAMES = ("x_wheel_m", "x_contact_m", "normal_force_n", "creepage", "creep_force_n", "a_m", "b_m", "p0_pa",
                "rail_deflection_m", "wheel_displacement_m", "omega_rad_s", "flags")
FLAG_LOSS_OF_CONTACT = 1
FLAG_TWO_POINT = 2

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
        bays = int(round(track_length_m / config.track.sleeper_spacing_m))
        weld = (bays // 2) * config.track.sleeper_spacing_m + sec.weld_offset_from_sleeper_m
        start = weld - sec.weld_position_m
        geometry_ = cls(start_m=start, length_m=sec.length_m, weld_m=weld, run_in_m=num.run_in_length_m,
                        grid_spacing_m=num.grid_spacing_m)
        margin = 3.0 * config.track.sleeper_spacing_m
        if start - num.run_in_length_m < margin or start + sec.length_m + RUN_OUT_M > track_length_m - margin:
            raise ValueError(
                f"numerics.model_bays: the {track_length_m:.2f} m track model is too short for a "
                f"{num.run_in_length_m} m run-in and a {sec.length_m} m section with {margin:.2f} m clear at both ends")
        return geometry_

    @property
    def n_points(self) -> int:
        return int(round(self.length_m / self.grid_spacing_m)) + 1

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
    """Contact rows (ROW_CHANNELS x row_points) for one section profile and one wheel.

    profile_m: rail height on the section grid (``section.n_points`` values, m).
    contact_half_length_m: the window of the least-squares curvature (default: the static
    Hertz semi-axis a of this wheel on a flat rail).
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
    k_contact = np.minimum(k_contact, 0.999 / radius)
    A, B = hertz.wheel_rail_curvatures(radius, k_contact, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    unit = hertz.hertz_ellipse_tabulated(np.ones_like(A), A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    c11 = hertz.kalker_c11(unit["a_m"] / unit["b_m"], rail.poisson_ratio)
    xs1 = 2.0 / (rail.shear_modulus_pa * unit["a_m"] * unit["b_m"] * c11)
    row = np.empty((ROW_CHANNELS, padded.size))
    row[ROW_ZC] = z_c
    row[ROW_SHIFT] = shift
    row[ROW_CH] = unit["hertz_constant_n_m15"]
    row[ROW_A1] = unit["a_m"]
    row[ROW_B1] = unit["b_m"]
    row[ROW_XS1] = xs1
    row[ROW_TWO_POINT] = two_point.astype(np.float64)
    row[ROW_CX] = hertz.strip_slip_coefficient(unit["a_m"] / unit["b_m"], rail.poisson_ratio, config.contact.cx_mode)
    return row


@functools.lru_cache(maxsize=256)
def static_patch(config: Config, vehicle: Vehicle):
    """Hertz patch of the static wheel load on a flat rail (dict of floats; cached, do not modify)."""
    rail = config.rail
    A, B = hertz.wheel_rail_curvatures(vehicle.wheel_radius_m, 0.0, rail.crown_radius_m,
                                       vehicle.wheel_transverse_radius_m)
    out = hertz.hertz_ellipse(vehicle.static_wheel_load_n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    return {k: float(v) for k, v in out.items()}


def steady_creepage(config: Config, vehicle: Vehicle) -> float:
    """Creepage transmitting the tractive torque at the static load on a flat rail (Carter inverse)."""
    patch = static_patch(config, vehicle)
    mu = config.contact.friction_coefficient
    xs = creep.saturation_creepage(vehicle.static_wheel_load_n, patch["a_m"], patch["b_m"], mu,
                                   config.rail.shear_modulus_pa, config.rail.poisson_ratio)
    try:
        return float(creep.carter_creepage(vehicle.tractive_force_n, vehicle.static_wheel_load_n, xs, mu))
    except ValueError:
        raise ValueError(f"vehicle.tractive_torque_n_m: {vehicle.name}'s torque {vehicle.tractive_torque_n_m} N m "
                         f"exceeds the adhesion mu N R at the static load") from None


def member_parameters(config: Config, vehicle: Vehicle, section: SectionGeometry, dt_s: float, row_index: int,
                      friction_coefficient=None, variant_index: int = 0):
    """One row of the member parameter table (MEMBER_COLUMNS floats)."""
    mu = config.contact.friction_coefficient if friction_coefficient is None else friction_coefficient
    v = vehicle.speed_m_s
    xi0 = steady_creepage(config, vehicle) if vehicle.traction_mode != "free_wheel" else 0.0
    if vehicle.traction_mode == "constant_creepage":
        xi_fixed = vehicle.creepage if vehicle.creepage != 0.0 else xi0
    elif vehicle.traction_mode == "free_wheel":
        xi_fixed = vehicle.creepage
    else:
        xi_fixed = xi0
    omega0 = v * (1.0 + xi_fixed) / vehicle.wheel_radius_m
    n_steps = int(np.ceil((section.path_end_m - section.path_start_m) / (v * dt_s)))
    p = np.zeros(MEMBER_COLUMNS)
    p[P_SPEED] = v
    p[P_WHEEL_MASS] = vehicle.wheel_mass_kg
    p[P_LOAD] = vehicle.static_wheel_load_n
    p[P_RADIUS] = vehicle.wheel_radius_m
    p[P_INERTIA] = vehicle.wheel_inertia_kg_m2
    p[P_TORQUE] = vehicle.tractive_torque_n_m
    p[P_MODE] = TRACTION_CODES[vehicle.traction_mode]
    p[P_CREEPAGE] = xi_fixed
    p[P_MU] = mu
    p[P_X_START] = section.path_start_m
    p[P_N_STEPS] = n_steps
    p[P_ROW] = row_index
    p[P_OMEGA0] = omega0
    p[P_POWER] = vehicle.tractive_torque_n_m * omega0
    p[P_VARIANT] = variant_index
    return p


def rotation_stable_step_s(config: Config, vehicle: Vehicle, load_factor=3.0) -> float:
    """Largest stable step of the explicit rotational equation, s.

    Linearised: d(xi)/dt = -(R^2 k_xi / (J V)) xi with k_xi = G a b C11 the creep stiffness
    (the Carter slope at xi = 0). Forward Euler is stable for dt < 2 J V / (R^2 k_xi); k_xi is
    taken at ``load_factor`` times the static load (a b grows as N^(2/3)) to cover dynamic peaks.
    """
    patch = static_patch(config, vehicle)
    rail = config.rail
    c11 = float(hertz.kalker_c11(patch["a_m"] / patch["b_m"], rail.poisson_ratio))
    k_xi = rail.shear_modulus_pa * patch["a_m"] * patch["b_m"] * c11 * load_factor ** (2.0 / 3.0)
    return 2.0 * vehicle.wheel_inertia_kg_m2 * vehicle.speed_m_s / (vehicle.wheel_radius_m**2 * k_xi)


# ---------------------------------------------------------------- per-step physics (scalar twins of the kernel's)

CONTACT_NEWTON_ITERATIONS = 60
CONTACT_TOLERANCE = 1e-14


def solve_contact_force(delta_free_m, compliance_m_n, hertz_constant, guess_n):
    """F >= 0 with F = C_H (delta_free - c F)^1.5 (Hertz spring in series with the linear response).

    Safeguarded Newton in the bracket [0, delta_free/c]; F = 0 where delta_free <= 0 (loss of contact).
    The same iteration runs in the Taichi kernel.
    """
    if delta_free_m <= 0.0:
        return 0.0
    lo, hi = 0.0, delta_free_m / compliance_m_n
    f = min(max(guess_n, lo), hi)
    for _ in range(CONTACT_NEWTON_ITERATIONS):
        d = max(delta_free_m - compliance_m_n * f, 0.0)
        r = f - hertz_constant * d * np.sqrt(d)
        if r > 0.0:
            hi = f
        else:
            lo = f
        slope = 1.0 + 1.5 * hertz_constant * compliance_m_n * np.sqrt(d)
        f_new = f - r / slope
        if f_new <= lo or f_new >= hi:
            f_new = 0.5 * (lo + hi)
        if abs(f_new - f) <= CONTACT_TOLERANCE * (abs(f) + 1.0):
            return f_new
        f = f_new
    return f


def row_two_point(row, x0_m, dx_m, x_m):
    """The two-point flag of the grid point nearest to wheel position x_m."""
    i = int(round(min(max((x_m - x0_m) / dx_m, 0.0), row.shape[1] - 1.0)))
    return row[ROW_TWO_POINT, i] > 0.5


def row_values(row, x0_m, dx_m, x_m):
    """Linear interpolation of every row channel at wheel position x_m (end values held outside)."""
    n = row.shape[1]
    t = min(max((x_m - x0_m) / dx_m, 0.0), n - 1.0)
    i = min(int(t), n - 2)
    w = t - i
    return row[:, i] * (1.0 - w) + row[:, i + 1] * w
