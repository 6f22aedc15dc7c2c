"""Local wear laws (docs/model.md section 6; the paper's Eq. 5).

Archard, locally over the slip zone: over a time step dt the rail at X_c + S + x
loses depth dw = k(v, p, H) p(x) s(x) V dt / H(X), H in Pa, v = s V the sliding
velocity. Jendel's map gives k by regime:
    p >= c_p H                : K4 (catastrophic)
    v <  v1                   : K1 (mild)
    v1 <= v <= v2             : K2 (severe)
    v >  v2                   : K3
Frictional work (T-gamma), the alternative: dw = k_fw q(x) s(x) V dt, q the traction.
"""

import numpy as np
import taichi as ti

from ..core.constants import HV_TO_PA
from ..core.layout import Layout
from . import slip as sl
from .geometry import grid_value_ti
from .resolved_pressure import WEAR_MODES, edge_shifts, edge_shifts_ti, mode_sum, mode_sum_ti
from .slip import pressure_ti, slip_ti, slip_zone_angle_steps, slip_zone_mass_ti, slip_zone_masses

WEAR_LAW = Layout(
    "wear law",
    [
        ("k_mild", "-", "K1, slip velocity below the mild limit"),
        ("k_severe", "-", "K2, slip velocity between the limits"),
        ("k_fast", "-", "K3, slip velocity above the severe limit"),
        ("k_catastrophic", "-", "K4, pressure above the pressure limit"),
        ("mild_limit_m_s", "m/s", "slip velocity where K1 gives way to K2"),
        ("severe_limit_m_s", "m/s", "slip velocity where K2 gives way to K3"),
        ("pressure_hardness_limit", "-", "p / H from which K4 applies"),
        ("frictional_work_rate_m2_n", "m^2/N", "frictional-work law: depth per frictional energy per area"),
    ],
)


def wear_law_row(wear_law):
    """The ``WEAR_LAW`` row of a :class:`~diffwear_ti.config.groups.WearLaw`."""
    return WEAR_LAW.pack(
        k_mild=wear_law.k_mild,
        k_severe=wear_law.k_severe,
        k_fast=wear_law.k_fast,
        k_catastrophic=wear_law.k_catastrophic,
        mild_limit_m_s=wear_law.slip_velocity_mild_limit_m_s,
        severe_limit_m_s=wear_law.slip_velocity_severe_limit_m_s,
        pressure_hardness_limit=wear_law.pressure_hardness_limit,
        frictional_work_rate_m2_n=wear_law.frictional_work_rate_m2_n,
    )


def archard_coefficient(slip_velocity_m_s, pressure_pa, hardness_hv, wear_law):
    """Jendel's wear map k(v, p, H), dimensionless; ``wear_law`` a :class:`~diffwear_ti.config.groups.WearLaw`."""
    v = np.abs(np.asarray(slip_velocity_m_s, dtype=np.float64))
    p = np.asarray(pressure_pa, dtype=np.float64)
    h_pa = np.asarray(hardness_hv, dtype=np.float64) * HV_TO_PA
    k = np.where(
        v < wear_law.slip_velocity_mild_limit_m_s,
        wear_law.k_mild,
        np.where(v <= wear_law.slip_velocity_severe_limit_m_s, wear_law.k_severe, wear_law.k_fast),
    )
    return np.where(p >= wear_law.pressure_hardness_limit * h_pa, wear_law.k_catastrophic, k)


@ti.func
def archard_coefficient_ti(slip_velocity: ti.f64, pressure: ti.f64, hardness_hv: ti.f64, law: ti.template()) -> ti.f64:
    """Twin of :func:`archard_coefficient` for one point; ``law`` a ``WEAR_LAW`` row."""
    v = ti.abs(slip_velocity)
    k = law[WEAR_LAW.k_fast]
    if v < law[WEAR_LAW.mild_limit_m_s]:
        k = law[WEAR_LAW.k_mild]
    elif v <= law[WEAR_LAW.severe_limit_m_s]:
        k = law[WEAR_LAW.k_severe]
    if pressure >= law[WEAR_LAW.pressure_hardness_limit] * hardness_hv * HV_TO_PA:
        k = law[WEAR_LAW.k_catastrophic]
    return k


def archard_depth_rate(pressure_pa, slip, speed_m_s, hardness_hv, wear_law):
    """Local Archard wear depth rate dw/dt = k p s V / H, m/s."""
    s = np.asarray(slip, dtype=np.float64)
    v = s * speed_m_s
    k = archard_coefficient(v, pressure_pa, hardness_hv, wear_law)
    return k * np.asarray(pressure_pa, dtype=np.float64) * v / (np.asarray(hardness_hv, dtype=np.float64) * HV_TO_PA)


def frictional_work_depth_rate(traction_pa, slip, speed_m_s, wear_law):
    """Frictional-work wear depth rate dw/dt = k_fw |q| s V, m/s."""
    return (
        wear_law.frictional_work_rate_m2_n
        * np.abs(np.asarray(traction_pa, dtype=np.float64))
        * (np.asarray(slip, dtype=np.float64) * speed_m_s)
    )


def wear_depth_rate(pressure_pa, traction_pa, slip, speed_m_s, hardness_hv, wear_law):
    """The configured law's local depth rate, m/s."""
    if wear_law.law == "archard":
        return archard_depth_rate(pressure_pa, slip, speed_m_s, hardness_hv, wear_law)
    return frictional_work_depth_rate(traction_pa, slip, speed_m_s, wear_law)


WEAR_SUBINTERVALS = 16
"""Sub-intervals of the slip zone per time step: each carries its exact share of the integral of
p s (closed form), its wear coefficient and hardness at its midpoint, and is deposited on the rail
grid at its midpoint with linear (cloud-in-cell) weights, which conserves the worn volume."""

SLIP_ARC_STEPS, SLIP_CUBE_STEPS = slip_zone_angle_steps(WEAR_SUBINTERVALS)
"""The sub-intervals' angle steps (slip.slip_zone_angle_steps), the same for every patch."""
_ARC_STEPS, _CUBE_STEPS = SLIP_ARC_STEPS.tolist(), SLIP_CUBE_STEPS.tolist()  # the kernel's constants


def step_wear_volumes(
    place_x_m,
    p0_pa,
    a0_m,
    creepage,
    slip_gradient_1_m,
    speed_m_s,
    dt_s,
    mu,
    hardness_at,
    wear_law,
    at_contact_point=False,
    scale_at=None,
    pressure_modes=None,
):
    """Worn volume per unit width (m^2) of one time step's slip zone, per sub-interval, and where it lands.

    hardness_at: a function of the global position (m) returning HV; scale_at (optional): the factor on the
    wear coefficient there (weld metal, k(H) law); pressure_modes (optional, contact.pressure 'resolved'): the
    wear fit's WEAR_ROWS coefficients (physics.resolved_pressure.tabulated_modes by wear_operator_table()): the
    patch moves to the ends they give (:func:`edge_corrected_patch`) and their bounded modes'
    :func:`resolved_ratio` scales each sub-interval's integral of p s and the pressure its wear coefficient sees.
    Returns (positions_m, volumes_m2); volumes are zero where there is no slip. The kernel's twins:
    :func:`edge_corrected_patch_ti`, :func:`slip_zone_edge_ti`, :func:`subinterval_mass_ti` (with
    :func:`slip_zone_steps_ti`), :func:`resolved_ratio_ti` and :func:`subinterval_wear_ti`.
    """
    q = WEAR_SUBINTERVALS
    xi = abs(creepage)
    if p0_pa <= 0.0 or xi <= 0.0:
        return np.full(q, place_x_m), np.zeros(q)
    modes_p0, modes_a, offset = p0_pa, a0_m, 0.0
    if pressure_modes is not None:
        place_x_m, p0_pa, a0_m, slip_gradient_1_m, offset = edge_corrected_patch(
            place_x_m, p0_pa, a0_m, slip_gradient_1_m, pressure_modes
        )
    d0 = xi / slip_gradient_1_m
    lo, hi = sl.slip_zone(a0_m, d0)
    edges = lo + (hi - lo) * np.arange(q + 1) / q
    mass = slip_zone_masses(p0_pa, a0_m, d0, xi, slip_gradient_1_m, SLIP_ARC_STEPS, SLIP_CUBE_STEPS)
    mid = 0.5 * (edges[1:] + edges[:-1])
    ratio = np.ones(q)
    if pressure_modes is not None:
        ratio = np.array([resolved_ratio(pressure_modes, modes_p0, m + offset, modes_a) for m in mid])
        mass = mass * ratio
    positions = np.full(q, place_x_m) if at_contact_point else place_x_m + mid
    h = np.array([hardness_at(x) for x in positions])
    if wear_law.law == "archard":
        v = sl.slip(mid, xi, a0_m, slip_gradient_1_m) * speed_m_s
        k = archard_coefficient(v, sl.pressure(mid, p0_pa, a0_m) * ratio, h, wear_law)
        volumes = k * mass * speed_m_s * dt_s / (h * HV_TO_PA)
    else:
        volumes = wear_law.frictional_work_rate_m2_n * mu * mass * speed_m_s * dt_s
    if scale_at is not None:
        volumes = volumes * np.array([scale_at(x) for x in positions])
    return positions, volumes


def edge_corrected_patch(place_x_m, p0_pa, a0_m, slip_gradient_1_m, modes):
    """The patch the wear sees on the ends the relief moves (the wear fit's edge modes,
    physics.resolved_pressure.edge_shifts): (place_x_m, p0_pa, a_m, slip_gradient_1_m, offset_m) with
    a = a0 (1 + stretch), local x = 0 moved by offset = a0 shift, and p0 a / a0, which is what the fit's
    p0 sqrt(1 - xi^2) + stretch p0 / sqrt(1 - xi^2) is to first order (p0 (1 + s) sqrt(1 - xi^2 / (1 + s)^2));
    the load the stretch adds, the fit's bounded modes take off. K, proportional to p0 / a, stays. The slip zone
    lies at the trailing end, so it moves with it. A sub-interval at local x = mid of the new patch lies at
    mid + offset of the old one, where its bounded modes are read."""
    stretch, shift = edge_shifts(modes, p0_pa)
    a_m = a0_m * (1.0 + stretch)
    offset_m = a0_m * shift
    return place_x_m + offset_m, p0_pa * (a_m / a0_m), a_m, slip_gradient_1_m, offset_m


def resolved_ratio(modes, p0_pa, mid_m, a0_m):
    """The resolved pressure over the ellipse's at a sub-interval's middle, 1 + mode_sum / p0 (>= 0) of the
    WEAR_MODES bounded modes (the edge modes move the patch instead: edge_corrected_patch): the factor on its
    integral of p s and on the pressure its wear coefficient sees. The ratio is smooth to the patch's edge (the
    square root is the ellipse's, which the integral's closed form holds), so its value at the middle stands for
    the sub-interval (a sixteenth of the slip zone: 1 % of the change on 10 mm waves). Where the moved patch
    reaches beyond the old one's ends, the ratio at the end holds (the polynomials grow fast outside [-1, 1])."""
    xi = min(max(mid_m / a0_m, -1.0), 1.0)
    return max(1.0 + float(mode_sum(np.asarray(modes)[:WEAR_MODES], xi)[0]) / p0_pa, 0.0)


@ti.func
def edge_corrected_patch_ti(patch, modes: ti.template()):
    """Twin of :func:`edge_corrected_patch` on a :class:`SlipPatch`: (the moved patch, offset_m)."""
    stretch, shift = edge_shifts_ti(modes, patch.p0_pa)
    a0 = patch.a_m
    a = a0 * (1.0 + stretch)
    offset = a0 * shift
    out = patch
    out.place_x_m = patch.place_x_m + offset
    out.p0_pa = patch.p0_pa * (a / a0)
    out.a_m = a
    return out, offset


@ti.func
def resolved_ratio_ti(modes: ti.template(), p0: ti.f64, mid: ti.f64, a0: ti.f64) -> ti.f64:
    """Twin of :func:`resolved_ratio`."""
    return ti.max(1.0 + mode_sum_ti(modes, ti.min(ti.max(mid / a0, -1.0), 1.0), WEAR_MODES) / p0, 0.0)


@ti.dataclass
class SlipPatch:
    """One time step's contact patch as the wear sees it: the rail position of local x = 0 (m), the peak
    pressure (Pa), the semi-axis along the rail (m), |creepage| (-) and the slip gradient K (1/m)."""

    place_x_m: ti.f64
    p0_pa: ti.f64
    a_m: ti.f64
    creepage: ti.f64
    slip_gradient_1_m: ti.f64


@ti.func
def slip_zone_edge_ti(patch: SlipPatch, q: ti.i32) -> ti.f64:
    """Local x at edge q of the slip zone's sub-intervals (the ``edges`` of :func:`step_wear_volumes`); the
    caller makes sure there is slip (p0 > 0, creepage > 0)."""
    a0 = patch.a_m
    lo = -a0
    hi = ti.min(2.0 * (patch.creepage / patch.slip_gradient_1_m) - a0, a0)
    return lo + (hi - lo) * q / WEAR_SUBINTERVALS


@ti.func
def slip_zone_steps_ti():
    """SLIP_ARC_STEPS and SLIP_CUBE_STEPS as the kernel's constant vectors."""
    return ti.Vector(_ARC_STEPS), ti.Vector(_CUBE_STEPS)


@ti.func
def subinterval_mass_ti(patch: SlipPatch, d_arc: ti.f64, d_cube: ti.f64) -> ti.f64:
    """The integral of p s over one sub-interval of the slip zone (the ``mass`` of :func:`step_wear_volumes`)."""
    xi, k = patch.creepage, patch.slip_gradient_1_m
    return slip_zone_mass_ti(patch.p0_pa, patch.a_m, xi / k, xi, k, d_arc, d_cube)


@ti.func
def subinterval_wear_ti(
    patch: SlipPatch,
    mass: ti.f64,
    mid: ti.f64,
    ratio: ti.f64,
    speed: ti.f64,
    dt: ti.f64,
    mu: ti.f64,
    hardness: ti.template(),
    scale: ti.template(),
    hardness_start: ti.i32,
    n_grid: ti.i32,
    grid_x0: ti.f64,
    grid_dx: ti.f64,
    law: ti.template(),
    frictional_work: ti.template(),
    at_contact_point: ti.template(),
    scaled: ti.template(),
):
    """(position, volume) of the sub-interval centred at local x = mid that carries ``mass`` = its integral
    of p s, the pressure there the ellipse's times ``ratio`` (the resolved pressure's :func:`resolved_ratio_ti`,
    else 1): the twin of one entry of :func:`step_wear_volumes`."""
    position = patch.place_x_m + mid
    if ti.static(at_contact_point):
        position = patch.place_x_m
    volume = 0.0
    if ti.static(frictional_work):
        volume = law[WEAR_LAW.frictional_work_rate_m2_n] * mu * mass * speed * dt
    else:
        h = grid_value_ti(hardness, hardness_start, n_grid, grid_x0, grid_dx, position)
        v = slip_ti(mid, patch.creepage, patch.a_m, patch.slip_gradient_1_m) * speed
        k = archard_coefficient_ti(v, pressure_ti(mid, patch.p0_pa, patch.a_m) * ratio, h, law)
        volume = k * mass * speed * dt / (h * HV_TO_PA)
    if ti.static(scaled):
        volume *= grid_value_ti(scale, hardness_start, n_grid, grid_x0, grid_dx, position)
    return position, volume


def hat_antiderivative(u):
    """Integral of the unit hat max(0, 1 - |u|) from -inf to u."""
    if u <= -1.0:
        return 0.0
    if u <= 0.0:
        return 0.5 * (u + 1.0) * (u + 1.0)
    if u <= 1.0:
        return 1.0 - 0.5 * (1.0 - u) * (1.0 - u)
    return 1.0


@ti.func
def hat_antiderivative_ti(u: ti.f64) -> ti.f64:
    """Twin of :func:`hat_antiderivative`."""
    result = 1.0
    if u <= -1.0:
        result = 0.0
    elif u <= 0.0:
        result = 0.5 * (u + 1.0) * (u + 1.0)
    elif u <= 1.0:
        result = 1.0 - 0.5 * (1.0 - u) * (1.0 - u)
    return result


def deposit(wear_row_m, x0_m, dx_m, positions_m, volumes_m2, travel_m):
    """Add volumes (m^2) to a grid row as depth (m), in order; outside the row: dropped.

    Each volume is spread evenly over [position - travel, position], the stretch its point of the
    patch swept during the step, and projected on the grid's linear hat functions. For a steady
    contact the stretches of successive steps tile the rail, so the deposit is exactly uniform
    whatever the time step and grid (no step-to-step ripple); the volume is kept exactly.
    The kernel's twin deposits one volume: :func:`deposit_ti`.
    """
    n = wear_row_m.size
    for x, vol in zip(positions_m, volumes_m2):
        t_lo, t_hi = (x - travel_m - x0_m) / dx_m, (x - x0_m) / dx_m  # the stretch in grid units
        depth = vol / travel_m
        j_lo, j_hi = max(int(np.floor(t_lo)), 0), min(int(np.floor(t_hi)) + 1, n - 1)
        for j in range(j_lo, j_hi + 1):
            wear_row_m[j] += depth * (hat_antiderivative(t_hi - j) - hat_antiderivative(t_lo - j))
    return wear_row_m


@ti.func
def deposit_ti(
    wear: ti.template(),
    row_start: ti.i32,
    n: ti.i32,
    x0: ti.f64,
    dx: ti.f64,
    position: ti.f64,
    volume: ti.f64,
    travel: ti.f64,
):
    """Twin of :func:`deposit` for one volume, into the n points of ``wear`` from ``row_start`` (a flat table
    of rows). The row is its member's alone, so each point is read and written back, not added to atomically:
    Taichi compiles ``+=`` on a table to an atomic add (a compare-and-swap loop on the CPU), which gives the same
    sum here at several times the cost."""
    t_lo, t_hi = (position - travel - x0) / dx, (position - x0) / dx
    depth = volume / travel
    j_lo = ti.max(ti.cast(ti.floor(t_lo), ti.i32), 0)
    j_hi = ti.min(ti.cast(ti.floor(t_hi), ti.i32) + 1, n - 1)
    for j in range(j_lo, j_hi + 1):
        share = depth * (hat_antiderivative_ti(t_hi - j) - hat_antiderivative_ti(t_lo - j))
        wear[row_start + j] = wear[row_start + j] + share
