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


import functools
from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..config.bounds import ROTATION_LOAD_FACTOR
from ..config.groups import Vehicle
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..core.layout import Layout
from ..physics import creep, equivalent_ellipse, geometry, hertz

# traction modes: the code stored in MEMBER.traction_mode
CONSTANT_TORQUE, CONSTANT_POWER, CONSTANT_CREEPAGE, FREE_WHEEL = range(4)
TRACTION_CODES = {"constant_torque": CONSTANT_TORQUE, "constant_power": CONSTANT_POWER,
                  "constant_creepage": CONSTANT_CREEPAGE, "free_wheel": FREE_WHEEL}

CONTACT_ROW = Layout("contact row", [
    ("zc_m", "m", "wheel-centre envelope z_c: the irregularity the dynamics sees"),
    ("shift_m", "m", "contact shift S: the contact point lies at X + S"),
    ("hertz_constant", "N/m^1.5", "C_H in N = C_H delta^1.5"),
    ("a_unit_m", "m/N^(1/3)", "semi-axis along the rail per N^(1/3)"),
    ("b_unit_m", "m/N^(1/3)", "semi-axis across the rail per N^(1/3)"),
    ("saturation_unit", "1/N^(1/3)", "Carter saturation creepage per mu N^(1/3) (Kalker-matched)"),
    ("two_point", "-", "1 where the contact point sits on or jumps over rail concave beyond the wheel"),
    ("cx", "-", "slip-zone coefficient c_x of the strip theory"),
    # the channels from here on are read where needed (physics.equivalent_ellipse), not interpolated per step
    ("height_m", "m", "rail height Z at the grid point (contact.model 'non_hertzian')"),
    ("height_integral_m2", "m^2", "integral of Z from the row's first point (exact for the piecewise-linear Z)"),
    ("curvature_b_1_m", "1/m", "B = (1/R_rail,t + 1/R_wheel,t) / 2, half the transverse relative curvature"),
    ("cx_kalker", "-", "1: c_x matched to Kalker's C11; 0: c_x = 1 (Carter)"),
])

MEMBER = Layout("member parameters", [
    ("speed_m_s", "m/s", "running speed V"),
    ("wheel_mass_kg", "kg", "unsprung mass of one wheel"),
    ("static_load_n", "N", "static wheel load P0 (a constant force)"),
    ("wheel_radius_m", "m", "rolling radius R"),
    ("wheel_inertia_kg_m2", "kg m^2", "rotational inertia J"),
    ("tractive_torque_n_m", "N m", "tractive torque T (negative: braking)"),
    ("traction_mode", "-", "one of the traction codes"),
    ("creepage", "-", "starting creepage (fixed in the constant-creepage and free-wheel modes)"),
    ("friction_coefficient", "-", "mu"),
    ("start_x_m", "m", "wheel-centre position at step 0 (model coordinates)"),
    ("n_steps", "-", "the last step of the passage"),
    ("row", "-", "index of the member's contact row"),
    ("omega0_rad_s", "rad/s", "angular velocity at step 0"),
    ("power_w", "W", "traction power of the constant-power mode"),
    ("variant", "-", "index of the member's hardness row"),
    ("first_step", "-", "the first step integrated (0: from static equilibrium; else from the carried state)"),
])

WHEEL_STATE = Layout("wheel state", [
    ("wheel_displacement_m", "m", "wheel displacement z_w (down positive)"),
    ("wheel_velocity_m_s", "m/s", "wheel velocity"),
    ("normal_force_n", "N", "contact force N"),
    ("omega_rad_s", "rad/s", "angular velocity of the wheel"),
    ("creepage", "-", "longitudinal creepage"),
    ("rail_deflection_m", "m", "rail deflection at the contact point"),
])

RECORD = Layout("record", [
    ("x_wheel_m", "m", "wheel-centre position"),
    ("x_contact_m", "m", "contact-point position X + S"),
    ("normal_force_n", "N", "contact force"),
    ("creepage", "-", "longitudinal creepage"),
    ("creep_force_n", "N", "Carter creep force"),
    ("a_m", "m", "Hertz semi-axis along the rail"),
    ("b_m", "m", "Hertz semi-axis across the rail"),
    ("p0_pa", "Pa", "peak Hertz pressure"),
    ("rail_deflection_m", "m", "rail deflection at the contact point"),
    ("wheel_displacement_m", "m", "wheel displacement"),
    ("omega_rad_s", "rad/s", "angular velocity of the wheel"),
    ("flags", "-", "FLAG_LOSS_OF_CONTACT + FLAG_TWO_POINT"),
])
FLAG_LOSS_OF_CONTACT = 1
FLAG_TWO_POINT = 2

"""The largest index the kernels count (Taichi's default 32-bit integers): flat per-member tables and step
counts must stay below it."""

CPU_MEMBER_STRIDE = 512
"""Iterations of the kernel's parallel loop per bin of members on the CPU: Taichi 1.7 cuts a CPU range-for into
tasks of up to 512 iterations, so each bin owns one task (dynamics)."""


def thread_bins(work, n_bins: int):
    """Members dealt to ``n_bins`` bins of nearly equal work, for a kernel whose parallel loop runs over bins and
    each bin's members in turn (dynamics: one bin per CPU thread, one member per bin on a GPU).

    work: per member, e.g. its time steps. Longest first, each member goes to the least loaded bin (the lowest
    bin on a tie), so the largest bin exceeds the mean by less than the longest member. Returns (order, bins):
    bin b holds ``order[bins[b]:bins[b + 1]]``, in ascending member index. Deterministic in ``work``; the
    member's result does not depend on its bin."""
    work = np.asarray(work, dtype=np.float64)
    if work.ndim != 1 or not np.all(np.isfinite(work)) or np.any(work < 0):
        raise ValueError("work: needs one finite value >= 0 per member")
    if not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
        raise ValueError(f"n_bins: must be a positive integer, got {n_bins!r}")
    n_bins = int(min(n_bins, max(len(work), 1)))
    if n_bins == len(work):  # one member a bin (GPU threads): longest first, so a warp's members end together
        return np.argsort(-work, kind="stable").astype(np.int32), np.arange(n_bins + 1, dtype=np.int32)
    load = np.zeros(n_bins)
    owner = np.empty(len(work), dtype=np.int64)
    for m in np.argsort(-work, kind="stable"):
        b = int(np.argmin(load))
        owner[m] = b
        load[b] += work[m]
    order = np.lexsort((np.arange(len(work)), owner)).astype(np.int32)
    bins = np.searchsorted(owner[order], np.arange(n_bins + 1)).astype(np.int32)
    return order, bins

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
    row[CONTACT_ROW.cx] = hertz.strip_slip_coefficient(unit["a_m"] / unit["b_m"], rail.poisson_ratio,
                                                       config.contact.cx_mode)
    row[CONTACT_ROW.height_m] = padded
    row[CONTACT_ROW.height_integral_m2] = equivalent_ellipse.cumulative_integral(padded, dx)
    row[CONTACT_ROW.curvature_b_1_m] = B
    row[CONTACT_ROW.cx_kalker] = float(config.contact.cx_mode == "kalker")
    return row


MAX_CONCAVITY_OF_WHEEL = 0.999
"""Where the rail is concave beyond the wheel (Z'' >= 1/R, two-point contact), the Hertz data are
those of a rail with Z'' = 0.999/R (the contact is flagged)."""


def static_patch(config: Config, vehicle: Vehicle):
    """Hertz patch of the static wheel load on a flat rail (dict of floats; cached, do not modify)."""
    return _static_patch(config.rail, vehicle)


@functools.lru_cache(maxsize=4096)
def _static_patch(rail, vehicle: Vehicle):
    A, B = hertz.wheel_rail_curvatures(vehicle.wheel_radius_m, 0.0, rail.crown_radius_m,
                                       vehicle.wheel_transverse_radius_m)
    out = hertz.hertz_ellipse(vehicle.static_wheel_load_n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    return {k: float(v) for k, v in out.items()}


def steady_creepage(config: Config, vehicle: Vehicle) -> float:
    """Creepage transmitting the tractive torque at the static load on a flat rail (Carter inverse)."""
    return _steady_creepage(config.rail, config.contact.friction_coefficient, vehicle)


@functools.lru_cache(maxsize=4096)
def _steady_creepage(rail, mu: float, vehicle: Vehicle) -> float:
    patch = _static_patch(rail, vehicle)
    xs = creep.saturation_creepage(vehicle.static_wheel_load_n, patch["a_m"], patch["b_m"], mu,
                                   rail.shear_modulus_pa, rail.poisson_ratio)
    try:
        return float(creep.carter_creepage(vehicle.tractive_force_n, vehicle.static_wheel_load_n, xs, mu))
    except ValueError:
        raise ValueError(f"vehicle.tractive_torque_n_m: {vehicle.name}'s torque {vehicle.tractive_torque_n_m} N m "
                         f"exceeds the adhesion mu N R at the static load") from None


def passage_steps(section: SectionGeometry, speed_m_s: float, dt_s: float, run_in_m: float) -> int:
    """Time steps from ``run_in_m`` before the section to the end of its run-out."""
    return int(np.ceil((section.path_end_m - (section.start_m - run_in_m)) / (speed_m_s * dt_s)))


def member_parameters(config: Config, vehicle: Vehicle, section: SectionGeometry, dt_s: float, row_index: int,
                      friction_coefficient=None, variant_index: int = 0, run_in_m=None):
    """One row of the member table (``MEMBER``), starting ``run_in_m`` (default the section's run-in)
    before the wear section in static equilibrium at the vehicle's steady creepage."""
    mu = config.contact.friction_coefficient if friction_coefficient is None else friction_coefficient
    run_in_m = section.run_in_m if run_in_m is None else run_in_m
    v = vehicle.speed_m_s
    xi0 = steady_creepage(config, vehicle) if vehicle.traction_mode != "free_wheel" else 0.0
    if vehicle.traction_mode == "constant_creepage":
        xi_fixed = vehicle.creepage if vehicle.creepage != 0.0 else xi0
    elif vehicle.traction_mode == "free_wheel":
        xi_fixed = vehicle.creepage
    else:
        xi_fixed = xi0
    omega0 = v * (1.0 + xi_fixed) / vehicle.wheel_radius_m
    return MEMBER.pack(
        speed_m_s=v, wheel_mass_kg=vehicle.wheel_mass_kg, static_load_n=vehicle.static_wheel_load_n,
        wheel_radius_m=vehicle.wheel_radius_m, wheel_inertia_kg_m2=vehicle.wheel_inertia_kg_m2,
        tractive_torque_n_m=vehicle.tractive_torque_n_m, traction_mode=TRACTION_CODES[vehicle.traction_mode],
        creepage=xi_fixed, friction_coefficient=mu, start_x_m=section.start_m - run_in_m,
        n_steps=passage_steps(section, v, dt_s, run_in_m), row=row_index, omega0_rad_s=omega0,
        power_w=vehicle.tractive_torque_n_m * omega0, variant=variant_index, first_step=0)


def rotation_stable_step_s(config: Config, vehicle: Vehicle, load_factor=ROTATION_LOAD_FACTOR) -> float:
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


def check_stable_step(config: Config, vehicle: Vehicle, where: str, source=None):
    """Refuses ``numerics.time_step_s`` beyond the explicit rotational equation's stable bound for a vehicle
    whose wheel rotates by its torque or power (``where`` names the vehicle in the message)."""
    if vehicle.traction_mode in ("constant_torque", "constant_power"):
        bound = rotation_stable_step_s(config, vehicle)
        step = config.numerics.time_step_s
        if step > bound:
            raise ParameterError("numerics.time_step_s", f"{step:g} s exceeds the stable bound {bound:.3g} s of the "
                                 f"explicit rotational equation for {where}", source)


def run_in_store_step(member, row_x0_m: float, dt_s: float) -> int:
    """The last step whose wheel position lies at or before the contact row's first point.

    Up to it the wheel sees the rail beyond the section (flat, at the level of the section's first
    point), so every passage of the same wheel, speed, load and traction has the same state there
    but for that level: the shared run-in stops here, and the section's passage starts here.
    """
    travel = member[MEMBER.speed_m_s] * dt_s
    return max(0, int(np.floor((row_x0_m - member[MEMBER.start_x_m]) / travel * (1.0 - 1e-12))))


# ---------------------------------------------------------------- per-step physics: NumPy twins beside ti.func

CONTACT_NEWTON_ITERATIONS = 60
CONTACT_TOLERANCE = 1e-14


def is_driven(traction_mode) -> bool:
    """Whether the wheel's rotation is integrated (constant torque or power) rather than its creepage fixed."""
    return traction_mode == CONSTANT_TORQUE or traction_mode == CONSTANT_POWER


@ti.func
def is_driven_ti(traction_mode: ti.i32) -> ti.i32:
    return traction_mode == CONSTANT_TORQUE or traction_mode == CONSTANT_POWER


def solve_contact_force(delta_free_m, compliance_m_n, hertz_constant, guess_n):
    """F >= 0 with F = C_H (delta_free - c F)^1.5 (Hertz spring in series with the linear response).

    Safeguarded Newton in the bracket [0, delta_free/c]; F = 0 where delta_free <= 0 (loss of contact).
    The same iteration runs in the Taichi kernel (:func:`solve_contact_force_ti`).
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


@ti.func
def solve_contact_force_ti(delta_free: ti.f64, compliance: ti.f64, hertz_constant: ti.f64, guess: ti.f64) -> ti.f64:
    """Twin of :func:`solve_contact_force` (the same safeguarded Newton, the same tolerance)."""
    result = 0.0
    if delta_free > 0.0:
        lo = 0.0
        hi = delta_free / compliance
        f = ti.min(ti.max(guess, lo), hi)
        result = f
        for _ in range(CONTACT_NEWTON_ITERATIONS):
            d = ti.max(delta_free - compliance * f, 0.0)
            r = f - hertz_constant * d * ti.sqrt(d)
            if r > 0.0:
                hi = f
            else:
                lo = f
            slope = 1.0 + 1.5 * hertz_constant * compliance * ti.sqrt(d)
            f_new = f - r / slope
            if f_new <= lo or f_new >= hi:
                f_new = 0.5 * (lo + hi)
            if ti.abs(f_new - f) <= CONTACT_TOLERANCE * (ti.abs(f) + 1.0):
                result = f_new
                break
            f = f_new
            result = f
    return result


def wheel_rail_step(wheel, static_load_n, wheel_mass_kg, free_deflection_m, step_compliance_m_n, zc_m,
                    hertz_constant, dt_s):
    """One implicit wheel-rail step (the twin of the kernel's solve_contact stage).

    wheel: dict of ``WHEEL_STATE`` names at the step's start. The wheel is advanced exactly for a force
    linear over the step; the rail at the contact point is affine in the step's end force F
    (free deflection + compliance F); F solves the Hertz spring in series with both. Returns the dict at
    the step's end.
    """
    p0, m_w, h = static_load_n, wheel_mass_kg, dt_s
    a_w = (p0 - wheel["normal_force_n"]) / m_w
    z_free = (wheel["wheel_displacement_m"] + h * wheel["wheel_velocity_m_s"] + (h * h / 3.0) * a_w
              + (h * h / 6.0) * p0 / m_w)
    total = h * h / (6.0 * m_w) + step_compliance_m_n
    force = solve_contact_force(z_free - free_deflection_m + zc_m, total, hertz_constant, wheel["normal_force_n"])
    out = dict(wheel)
    out["normal_force_n"] = force
    out["wheel_displacement_m"] = z_free - h * h * force / (6.0 * m_w)
    out["wheel_velocity_m_s"] = wheel["wheel_velocity_m_s"] + 0.5 * h * (a_w + (p0 - force) / m_w)
    out["rail_deflection_m"] = free_deflection_m + step_compliance_m_n * force
    return out


def summarise_records(records, section_start_m):
    """The section's extremes and counts from a member's records (twin of the kernel's summarise stage,
    which sees every step; records sampled at every step give the same values)."""
    inside = records["x_wheel_m"] >= section_start_m
    force, creepage, p0 = records["normal_force_n"][inside], records["creepage"][inside], records["p0_pa"][inside]
    flags = records["flags"][inside].astype(int)
    return dict(max_normal_force_n=force.max(), min_normal_force_n=force.min(),
                loss_of_contact_steps=float(np.count_nonzero(force <= 0.0)),
                two_point_steps=float(np.count_nonzero(flags & FLAG_TWO_POINT)), max_creepage=creepage.max(),
                min_creepage=creepage.min(), max_p0_pa=p0.max(), steps=float(inside.sum()))


def rotate_wheel(omega_rad_s, torque_n_m, power_w, traction_mode, creep_force_n, radius_m, inertia_kg_m2, dt_s):
    """One explicit step of J dw/dt = T - R F_x (T = P/w in the constant-power mode); other modes keep w."""
    if not is_driven(traction_mode):
        return omega_rad_s
    torque = power_w / omega_rad_s if traction_mode == CONSTANT_POWER else torque_n_m
    return omega_rad_s + dt_s * (torque - radius_m * creep_force_n) / inertia_kg_m2


@ti.func
def rotate_wheel_ti(omega: ti.f64, torque: ti.f64, power: ti.f64, traction_mode: ti.i32, creep_force: ti.f64,
                    radius: ti.f64, inertia: ti.f64, dt: ti.f64) -> ti.f64:
    """Twin of :func:`rotate_wheel`."""
    result = omega
    if is_driven_ti(traction_mode):
        t = torque
        if traction_mode == CONSTANT_POWER:
            t = power / omega
        result = omega + dt * (t - radius * creep_force) / inertia
    return result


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
def row_values_ti(rows: ti.template(), r: ti.i32, x0: ti.f64, dx: ti.f64, x: ti.f64):
    """Twin of :func:`row_values`: the stepped channels of row r at wheel position x, as a vector."""
    n = rows.shape[2]
    t = ti.min(ti.max((x - x0) / dx, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(t), ti.i32), n - 2)
    w = t - i
    out = ti.Vector([0.0] * STEPPED_CHANNELS)
    for c in ti.static(range(STEPPED_CHANNELS)):
        out[c] = rows[r, c, i] * (1.0 - w) + rows[r, c, i + 1] * w
    nearest = i
    if w >= 0.5:
        nearest = i + 1
    out[CONTACT_ROW.two_point] = rows[r, CONTACT_ROW.two_point, nearest]
    return out
