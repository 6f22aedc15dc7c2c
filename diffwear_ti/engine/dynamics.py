"""The Taichi ensemble engine of the vertical and traction dynamics and the wear (MODEL.md sections 2, 4-6).

One ensemble member per wheel passage, each with its own speed, load, wheel,
torque, traction mode, friction and contact row. The outermost (parallel) loop
runs over members and each member's whole time loop runs inside one kernel
launch, as a sequence of named stages, each a ``ti.func`` beside its NumPy
twin:

    start           static equilibrium, or the state carried from a shared run-in
    rotate          the explicit rotational step of a driven wheel (passage.rotate_wheel)
    contact_at      the contact row at the wheel position (passage.row_values)
    free_response   the rail deflection the modes give without the step's force (ModalBasis.free_deflection)
    solve_contact   the implicit wheel-rail step (passage.wheel_rail_step); with contact.model
                    'non_hertzian', solve_contact_ellipse (physics.equivalent_ellipse.contact_force)
    advance_modes   the modal state after the step (ModalBasis.advance)
    summarise       the section's extremes and flags (passage.summarise_records)
    plasticity      p0 over the surface, first-yield and shakedown limits (physics.plasticity.plastic_margins)
    wear            the slip zone's worn volumes (physics.wear.step_wear_volumes)
    deposit         spread over the stretch each swept (physics.wear.deposit)

The kernel's time loop reads as three steps that compose them: wheel_rail_step
(contact_at, free_response, solve_contact, advance_modes and the patch the
force gives), section_stage (plasticity, summarise) and wear_stage (wear,
deposit); the NumPy reference of a whole passage's dynamics is
reference.run_reference_passage.

The track is the finite-element model of :mod:`diffwear_ti.track` reduced to
its complex modes below the cut-off, each advanced exactly over a step for a
contact force linear over the step, plus the static compliance of the dropped
modes (residual flexibility). The wheel-rail force is found implicitly at the
end of every step, so the contact spring sets no stability limit. The
rotational equation is explicit (the paper's scheme), its bound checked before
any kernel runs.

Parallel layout. The parallel loop runs over bins of members, each bin's
members in turn (passage.thread_bins). On the CPU there is one bin per thread,
dealt longest first to equal work, and each bin owns a block of
``CPU_MEMBER_STRIDE`` iterations: Taichi 1.7 cuts a CPU range-for into tasks of
up to 512 iterations, so a loop over 40 members would run on one thread. On a
step of the weld study (studies/bench_thread_scaling.py), 2 threads ran about
1.6x faster than 1 with one member a task, longest first, and 1.75-1.96x with
one bin of equal work per thread. On CUDA each member is its own bin: one
member per GPU thread, and the modal table holds members side by side
(modal_strides) so that a warp's loads coalesce. Neither choice changes a bit.

Shared run-in. Every passage of a vehicle type with the same parameters sees
the same flat rail, up to a constant height, until the contact row's first
point. That stretch is integrated once per distinct parameter set (and kept
for later calls), and each member starts from the stored state; the result
equals the full run to rounding (tested to 1e-9).

Members never share memory, and the wear sums run in a fixed order, so results
do not depend on the thread count or on the other members.
"""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from . import passage as ps
from .backend import KernelArrays, LaunchClock, taichi_settings
from .contact_rows import ContactRows
from ..core.layout import Layout
from ..config.parameters import Config
from .passage import CONTACT_ROW, MEMBER, RECORD, WHEEL_STATE
from ..physics.creep import carter_force_ti
from ..physics.geometry import grid_value_ti
from ..physics.equivalent_ellipse import Patch, ProfileRow, contact_force_ti, optimal_patch_ti, transverse_table
from ..physics.hertz import contact_modulus_pa, interp_at_ti, kalker_c11_ti, kalker_tables, search_ti
from ..physics.plasticity import (PLASTIC_MARGINS, SQRT3, bilinear_ti, limit_table_arrays, limit_tables,
                                 rolling_cell_ti)
from ..physics.slip import slip_gradient_ti
from ..physics.wear import (WEAR_SUBINTERVALS, SlipPatch, deposit_ti, slip_zone_edge_ti, slip_zone_steps_ti,
                           subinterval_mass_ti, subinterval_wear_ti, wear_law_row)
from .beam import deflection_shape_ti
from .track import MODE_COEF, CoRunningTrack, TrackModel, mode_shape_ti, nodal_shape_table, quadratic_form_ti

CPU_MEMBER_STRIDE = ps.CPU_MEMBER_STRIDE

PI = 3.141592653589793

SUMMARY = Layout("member summary over the wear section", [
    ("max_normal_force_n", "N", "largest contact force"),
    ("min_normal_force_n", "N", "smallest contact force"),
    ("loss_of_contact_steps", "-", "steps without contact"),
    ("two_point_steps", "-", "steps flagged two-point"),
    ("max_creepage", "-", "largest creepage"),
    ("min_creepage", "-", "smallest creepage"),
    ("max_p0_pa", "Pa", "largest peak pressure"),
    ("steps", "-", "steps over the section"),
] + [column for margin in PLASTIC_MARGINS for column in (
    (f"{margin}_max_ratio", "-", f"largest p0 over the {margin} limit for the local hardness"),
    (f"{margin}_x_m", "m", "where it was (model coordinates)"),
    (f"{margin}_steps", "-", f"steps with p0 over the {margin} limit"))])
N_MARGINS = len(PLASTIC_MARGINS)
MARGINS_START = SUMMARY.count - 3 * N_MARGINS

MODAL_STATE = Layout("modal state of a member, per mode", [
    ("zeta_re", "m s", "Re of the mode's state zeta"), ("zeta_im", "m s", "Im"),
    ("shape_re", "-", "Re of the mode's deflection at this step's contact point (kept for advance_modes)"),
    ("shape_im", "-", "Im"),
])


def modal_strides(n_members: int, n_modes: int, member_fastest: bool):
    """(member, mode, column) strides of the flat ``MODAL_STATE`` table of n_members x n_modes.

    Members outermost on a CPU: a member's state is contiguous, in its thread's cache. Members innermost
    on a GPU (``member_fastest``): the threads of a warp run neighbouring members, so their loads of a
    mode's column fall side by side (coalesced). The kernel's twin is :func:`modal_strides_ti`."""
    if member_fastest:
        return 1, MODAL_STATE.count * n_members, n_members
    return n_modes * MODAL_STATE.count, MODAL_STATE.count, 1


def modal_index(n_members: int, n_modes: int, member_fastest: bool):
    """The flat index of every (member, mode, column) of the ``MODAL_STATE`` table."""
    member, mode, column = modal_strides(n_members, n_modes, member_fastest)
    return (np.arange(n_members)[:, None, None] * member + np.arange(n_modes)[None, :, None] * mode
            + np.arange(MODAL_STATE.count)[None, None, :] * column)

ENGINE = Layout("engine scalars", [
    ("dt_s", "s", "time step"),
    ("row_x0_m", "m", "model position of the contact rows' first point"),
    ("row_dx_m", "m", "spacing of the contact rows and of the section grid"),
    ("element_length_m", "m", "rail element length"),
    ("shear_parameter", "-", "the rail elements' Phi = 12 EI / (kappa G A L^2), 0 for Euler-Bernoulli"),
    ("section_start_m", "m", "model position of the wear section's first point"),
    ("wear_start_m", "m", "wheel position from which the wear is deposited"),
    ("poisson_ratio", "-", "nu"),
    ("shear_modulus_pa", "Pa", "G"),
    ("limit_mu_max", "-", "friction coefficient at the last row of the elastic-limit table"),
    ("yield_intercept_pa", "Pa", "yield law Y = intercept + slope HV"),
    ("yield_slope_pa_per_hv", "Pa/HV", "yield law slope"),
    ("yield_standard_error_pa", "Pa", "the yield law's standard error"),
    ("contact_modulus_pa", "Pa", "E* = E / (2 (1 - nu^2)) of the wheel-rail pair"),
])


@dataclass
class EnsembleResult:
    """Histories (members x records) per channel when recorded, per-member summaries over the section, and
    (with hardness) every member's wear row, m per passage: ``wear`` copies it to the host on first use,
    ``wear_buffer`` is the device array :meth:`DynamicsEngine.sum_wear` reads."""

    records: dict
    summary: dict
    wear_buffer: object = None
    _wear: np.ndarray = None

    @property
    def wear(self):
        """members x section points (valid until the engine's next run, which reuses the buffer)."""
        if self._wear is None and self.wear_buffer is not None:
            self._wear = KernelArrays.to_host(self.wear_buffer).reshape(len(self.summary["steps"]), -1)
        return self._wear


@ti.dataclass
class Wheel:
    """A member's state carried from step to step (the twin of one ``WHEEL_STATE`` row)."""

    z: ti.f64
    vz: ti.f64
    force: ti.f64
    omega: ti.f64
    creepage: ti.f64
    rail: ti.f64


@ti.dataclass
class Extremes:
    """What ``summarise`` keeps over the section (the ``SUMMARY`` columns)."""

    max_n: ti.f64
    min_n: ti.f64
    loss_steps: ti.f64
    two_point_steps: ti.f64
    max_xi: ti.f64
    min_xi: ti.f64
    max_p0: ti.f64
    steps: ti.f64
    margin_max: ti.types.vector(N_MARGINS, ti.f64)
    margin_x: ti.types.vector(N_MARGINS, ti.f64)
    margin_steps: ti.types.vector(N_MARGINS, ti.f64)


@ti.dataclass
class ModalStrides:
    """The strides of the flat ``MODAL_STATE`` table (modal_strides)."""

    member: ti.i32
    mode: ti.i32
    column: ti.i32


@ti.dataclass
class Member:
    """The columns of a ``MEMBER`` row that the start and the time loop read, in the layout's units: speed m/s,
    static load N, wheel mass kg, mu -, wheel radius m, start x m, angular velocity at step 0 rad/s, starting
    creepage -; the contact row, variant, first step and step count as indices, ``driven`` 1 for a traction
    mode that turns the wheel by its torque or power."""

    speed: ti.f64
    static_load: ti.f64
    wheel_mass: ti.f64
    mu: ti.f64
    wheel_radius: ti.f64
    x_start: ti.f64
    omega0: ti.f64
    creepage0: ti.f64
    row: ti.i32
    variant: ti.i32
    driven: ti.i32
    first_step: ti.i32
    n_steps: ti.i32


@ti.dataclass
class StepContact:
    """The step's contact as the later stages read it: the patch's semi-axes (m), slip-zone coefficient c_x,
    saturation creepage, peak pressure (Pa), contact point (m) and two-point flag (1.0 or 0.0)."""

    a: ti.f64
    b: ti.f64
    cx: ti.f64
    saturation: ti.f64
    p_peak: ti.f64
    x_contact: ti.f64
    two_point: ti.f64


@ti.func
def modal_strides_ti(modal: ti.template(), n_modes: ti.i32, member_fastest: ti.template()) -> ModalStrides:
    """Twin of :func:`modal_strides` for the members the table ``modal`` holds. The layout is a compile-time
    choice: the CPU's strides are then constants in the mode loops."""
    n_members = modal.shape[0] // (n_modes * MODAL_STATE.count)
    out = ModalStrides(member=n_modes * MODAL_STATE.count, mode=MODAL_STATE.count, column=1)
    if ti.static(member_fastest):
        out = ModalStrides(member=1, mode=MODAL_STATE.count * n_members, column=n_members)
    return out


# ---------------------------------------------------------------- stages

@ti.func
def static_start(p: Member, m: ti.i32, e: ti.i32, shape, phi: ti.template(), coef: ti.template(),
                 residual: ti.template(), modal: ti.template(), strides: ModalStrides) -> ti.f64:
    """The truncated modes' static equilibrium under P0 at the contact point, written into ``modal`` (twin:
    ModalBasis.start_state); returns the rail deflection (m) under P0, the modes' plus the residual's."""
    p0 = p.static_load
    n_modes = coef.shape[0] // MODE_COEF.count
    w_rail = 0.0
    for j in range(n_modes):
        pr, pi_ = mode_shape_ti(phi, e, n_modes, j, shape)
        c = j * MODE_COEF.count
        z = m * strides.member + j * strides.mode
        eta_r = (pr * coef[c + MODE_COEF.static_re] - pi_ * coef[c + MODE_COEF.static_im]) * p0
        eta_i = (pr * coef[c + MODE_COEF.static_im] + pi_ * coef[c + MODE_COEF.static_re]) * p0
        w_rail += coef[c + MODE_COEF.weight] * (pr * eta_r - pi_ * eta_i)
        er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
        dr, di = coef[c + MODE_COEF.start_re], coef[c + MODE_COEF.start_im]
        modal[z + MODAL_STATE.zeta_re * strides.column] = er * eta_r - ei * eta_i + (dr * pr - di * pi_) * p0
        modal[z + MODAL_STATE.zeta_im * strides.column] = er * eta_i + ei * eta_r + (dr * pi_ + di * pr) * p0
    return w_rail + quadratic_form_ti(residual, e, shape) * p0


@ti.func
def static_approach(p: Member, row, x_contact: ti.f64, rows: ti.template(), engine: ti.template(),
                    transverse: ti.template(), non_hertzian: ti.template()) -> ti.f64:
    """The approach (m) at which the contact carries P0: Hertz's (P0 / C_H)^(2/3) less the envelope height;
    non-Hertzian, the equivalent ellipse's, by Newton from Hertz's (reference: _Ellipse.static_approach)."""
    approach = (p.static_load / row[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - row[CONTACT_ROW.zc_m]
    if ti.static(non_hertzian):
        profile = profile_row(p.row, engine)
        a_guess = row[CONTACT_ROW.a_unit_m] * p.static_load ** (1.0 / 3.0)
        for iteration in range(4):
            patch = optimal_patch_ti(transverse, rows, profile, approach, p.x_start, p.wheel_radius,
                                     rows[profile.r, CONTACT_ROW.curvature_b_1_m, 0],
                                     engine[ENGINE.contact_modulus_pa], a_guess, x_contact)
            if patch.stiffness > 0.0:
                approach += (p.static_load - patch.force) / patch.stiffness
            a_guess = patch.a
    return approach


@ti.func
def start(p: Member, m: ti.i32, rows: ti.template(), phi: ti.template(), coef: ti.template(),
          residual: ti.template(), modal: ti.template(), strides: ModalStrides, state: ti.template(),
          engine: ti.template(), transverse: ti.template(), from_state: ti.i32, non_hertzian: ti.template()) -> Wheel:
    """The member's state at its first step: the static start under P0 at the contact point, at the starting
    creepage, or the state carried in ``state``/``modal`` (a shared run-in)."""
    wheel = Wheel(z=state[m, WHEEL_STATE.wheel_displacement_m], vz=state[m, WHEEL_STATE.wheel_velocity_m_s],
                  force=state[m, WHEEL_STATE.normal_force_n], omega=state[m, WHEEL_STATE.omega_rad_s],
                  creepage=state[m, WHEEL_STATE.creepage], rail=state[m, WHEEL_STATE.rail_deflection_m])
    if from_state == 0:
        row, x_contact, e, shape = contact_at(rows, p.row, engine, p.x_start, residual.shape[0])
        w_rail = static_start(p, m, e, shape, phi, coef, residual, modal, strides)
        approach = static_approach(p, row, x_contact, rows, engine, transverse, non_hertzian)
        wheel = Wheel(z=w_rail + approach, vz=0.0, force=p.static_load, omega=p.omega0, creepage=p.creepage0,
                      rail=w_rail)
    return wheel


@ti.func
def rotate(wheel: Wheel, members: ti.template(), m: ti.i32, saturation: ti.f64, dt: ti.f64) -> ti.f64:
    """The wheel's angular velocity after the explicit rotational step (passage.rotate_wheel)."""
    fx = carter_force_ti(wheel.creepage, wheel.force, saturation, members[m, MEMBER.friction_coefficient])
    return ps.rotate_wheel_ti(wheel.omega, members[m, MEMBER.tractive_torque_n_m], members[m, MEMBER.power_w],
                              ti.cast(members[m, MEMBER.traction_mode], ti.i32), fx,
                              members[m, MEMBER.wheel_radius_m], members[m, MEMBER.wheel_inertia_kg_m2], dt)


@ti.func
def contact_at(rows: ti.template(), row_index: ti.i32, engine: ti.template(), x_wheel: ti.f64, n_elements: ti.i32):
    """The contact row at the wheel position (passage.row_values), the contact point x_wheel + S, and the
    track element under it with its shape functions (beam.deflection_shape)."""
    row = ps.row_values_ti(rows, row_index, engine[ENGINE.row_x0_m], engine[ENGINE.row_dx_m], x_wheel)
    x_contact = x_wheel + row[CONTACT_ROW.shift_m]
    e, shape = deflection_shape_ti(x_contact, engine[ENGINE.element_length_m], n_elements,
                                   engine[ENGINE.shear_parameter])
    return row, x_contact, e, shape


@ti.func
def free_response(modal: ti.template(), strides: ModalStrides, m: ti.i32, phi: ti.template(), coef: ti.template(),
                  e: ti.i32, shape) -> ti.f64:
    """sum_j weight_j Re(phi_j(x) zeta_j) (ModalBasis.free_deflection); keeps phi_j(x) for advance_modes."""
    n_modes = coef.shape[0] // MODE_COEF.count
    col = strides.column
    w_free = 0.0
    for j in range(n_modes):
        pr, pi_ = mode_shape_ti(phi, e, n_modes, j, shape)
        z = m * strides.member + j * strides.mode
        modal[z + MODAL_STATE.shape_re * col] = pr
        modal[z + MODAL_STATE.shape_im * col] = pi_
        w_free += coef[j * MODE_COEF.count + MODE_COEF.weight] * (
            pr * modal[z + MODAL_STATE.zeta_re * col] - pi_ * modal[z + MODAL_STATE.zeta_im * col])
    return w_free


@ti.func
def solve_contact(wheel: Wheel, p0: ti.f64, m_w: ti.f64, w_free: ti.f64, compliance: ti.f64, zc: ti.f64,
                  hertz_constant: ti.f64, dt: ti.f64) -> Wheel:
    """The implicit wheel-rail step (passage.wheel_rail_step): the wheel advanced exactly for a force linear
    over the step, the rail affine in the step's end force, and that force from the Hertz spring."""
    out = wheel
    a_w = (p0 - wheel.force) / m_w
    z_free = wheel.z + dt * wheel.vz + (dt * dt / 3.0) * a_w + (dt * dt / 6.0) * p0 / m_w
    total = dt * dt / (6.0 * m_w) + compliance
    out.force = ps.solve_contact_force_ti(z_free - w_free + zc, total, hertz_constant, wheel.force)
    out.z = z_free - dt * dt * out.force / (6.0 * m_w)
    out.vz = wheel.vz + 0.5 * dt * (a_w + (p0 - out.force) / m_w)
    out.rail = w_free + compliance * out.force
    return out


@ti.func
def solve_contact_ellipse(wheel: Wheel, p0: ti.f64, m_w: ti.f64, w_free: ti.f64, compliance: ti.f64, dt: ti.f64,
                          transverse: ti.template(), rows: ti.template(), profile: ProfileRow, x_wheel: ti.f64,
                          radius: ti.f64, curvature_b: ti.f64, contact_modulus: ti.f64, a_guess: ti.f64,
                          xc_guess: ti.f64):
    """solve_contact with the equivalent ellipse's force (physics.equivalent_ellipse.contact_force): the same
    wheel and rail updates; returns the wheel and the patch."""
    out = wheel
    a_w = (p0 - wheel.force) / m_w
    z_free = wheel.z + dt * wheel.vz + (dt * dt / 3.0) * a_w + (dt * dt / 6.0) * p0 / m_w
    total = dt * dt / (6.0 * m_w) + compliance
    patch = contact_force_ti(transverse, rows, profile, z_free - w_free, total, x_wheel, radius, curvature_b,
                             contact_modulus, a_guess, xc_guess, wheel.force)
    out.force = patch.force
    out.z = z_free - dt * dt * out.force / (6.0 * m_w)
    out.vz = wheel.vz + 0.5 * dt * (a_w + (p0 - out.force) / m_w)
    out.rail = w_free + compliance * out.force
    return out, patch


@ti.func
def profile_row(row_index: ti.i32, engine: ti.template()) -> ProfileRow:
    """Where a member's rail profile is in the contact rows (its contact row's height channels)."""
    return ProfileRow(r=row_index, height=CONTACT_ROW.height_m,
                      integral=CONTACT_ROW.height_integral_m2, x0=engine[ENGINE.row_x0_m], dx=engine[ENGINE.row_dx_m])


@ti.func
def ellipse_slip_data(patch: Patch, shear_modulus: ti.f64, nu: ti.f64, cx_kalker: ti.f64, kalker_short: ti.template(),
                      kalker_long: ti.template()):
    """(saturation creepage per mu, c_x) of the equivalent ellipse (creep.saturation_creepage and
    hertz.strip_slip_coefficient of its a/b); zeros without contact."""
    saturation, cx = 0.0, 1.0
    if patch.force > 0.0:
        c11 = kalker_c11_ti(patch.a / patch.b, kalker_short, kalker_long)
        saturation = 2.0 * patch.force / (shear_modulus * patch.a * patch.b * c11)
        if cx_kalker > 0.5:
            cx = c11 * 4.0 * (1.0 - nu) / (PI * PI)
    return saturation, cx


@ti.func
def advance_modes(modal: ti.template(), strides: ModalStrides, m: ti.i32, coef: ti.template(), force: ti.f64):
    """zeta_j <- e_j zeta_j + c2_j phi_j(x) F (ModalBasis.advance), phi_j(x) from free_response."""
    n_modes = coef.shape[0] // MODE_COEF.count
    col = strides.column
    for j in range(n_modes):
        z = m * strides.member + j * strides.mode
        c = j * MODE_COEF.count
        pr, pi_ = modal[z + MODAL_STATE.shape_re * col], modal[z + MODAL_STATE.shape_im * col]
        zr, zi = modal[z + MODAL_STATE.zeta_re * col], modal[z + MODAL_STATE.zeta_im * col]
        er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
        cr, ci = coef[c + MODE_COEF.c2_re], coef[c + MODE_COEF.c2_im]
        modal[z + MODAL_STATE.zeta_re * col] = er * zr - ei * zi + (cr * pr - ci * pi_) * force
        modal[z + MODAL_STATE.zeta_im * col] = er * zi + ei * zr + (cr * pi_ + ci * pr) * force


@ti.func
def summarise(ext: Extremes, wheel: Wheel, p_peak: ti.f64, two_point: ti.f64, margins, x_contact: ti.f64) -> Extremes:
    """Extremes and counts over the section (twin: passage.summarise_records), and each plasticity margin's
    largest value, where, and its steps over 1."""
    out = ext
    out.max_n = ti.max(ext.max_n, wheel.force)
    out.min_n = ti.min(ext.min_n, wheel.force)
    out.max_xi = ti.max(ext.max_xi, wheel.creepage)
    out.min_xi = ti.min(ext.min_xi, wheel.creepage)
    out.max_p0 = ti.max(ext.max_p0, p_peak)
    out.steps = ext.steps + 1.0
    if wheel.force <= 0.0:
        out.loss_steps = ext.loss_steps + 1.0
    if two_point > 0.5:
        out.two_point_steps = ext.two_point_steps + 1.0
    for k in ti.static(range(N_MARGINS)):
        if margins[k] > ext.margin_max[k]:
            out.margin_max[k] = margins[k]
            out.margin_x[k] = x_contact
        if margins[k] > 1.0:
            out.margin_steps[k] = ext.margin_steps[k] + 1.0
    return out


@ti.func
def plasticity(p_peak: ti.f64, q_over_n: ti.f64, a_over_b: ti.f64, hardness_hv: ti.f64, mu: ti.f64,
               first_table: ti.template(), surface_table: ti.template(), shakedown_table: ti.template(),
               aspect_table: ti.template(), engine: ti.template()):
    """p0 over the surface, first-yield and shakedown limits at the mean law and at mean - 1 standard error
    (twin: physics.plasticity.plastic_margins), in PLASTIC_MARGINS order. The tables that share an abscissa
    share its search."""
    i, j, wi, wj = rolling_cell_ti(first_table.shape[0], first_table.shape[1], mu, q_over_n,
                                   engine[ENGINE.limit_mu_max])
    n_aspect = aspect_table.shape[1]
    k = search_ti(aspect_table, 0, n_aspect, a_over_b)
    surface = bilinear_ti(surface_table, i, j, wi, wj) * interp_at_ti(aspect_table, 0, 3, n_aspect, a_over_b, k)
    first = bilinear_ti(first_table, i, j, wi, wj) * interp_at_ti(aspect_table, 0, 1, n_aspect, a_over_b, k)
    traction = ti.abs(q_over_n)
    n_traction = shakedown_table.shape[1]
    t = search_ti(shakedown_table, 0, n_traction, traction)
    shakedown = ti.min(interp_at_ti(shakedown_table, 0, 1, n_traction, traction, t),
                       interp_at_ti(shakedown_table, 0, 2, n_traction, traction, t))
    shakedown = shakedown * interp_at_ti(aspect_table, 0, 2, n_aspect, a_over_b, k)
    y = engine[ENGINE.yield_intercept_pa] + engine[ENGINE.yield_slope_pa_per_hv] * hardness_hv
    mean, low = y / SQRT3, (y - engine[ENGINE.yield_standard_error_pa]) / SQRT3
    return ti.Vector([p_peak / (surface * mean), p_peak / (surface * low), p_peak / (first * mean),
                      p_peak / (first * low), p_peak / (shakedown * mean), p_peak / (shakedown * low)])


@ti.func
def wear(wear_rows: ti.template(), m: ti.i32, patch: SlipPatch, speed: ti.f64, mu: ti.f64, hardness: ti.template(),
         scale: ti.template(), variant: ti.i32, n_sec: ti.i32, law: ti.template(), engine: ti.template(),
         frictional_work: ti.template(), at_contact_point: ti.template(), scaled: ti.template()):
    """The slip zone's worn volume, sub-interval by sub-interval (wear.step_wear_volumes), each deposited over
    the stretch it swept (wear.deposit), into member m's row of the flat wear table."""
    dt = engine[ENGINE.dt_s]
    x0 = engine[ENGINE.section_start_m]
    dx = engine[ENGINE.row_dx_m]
    d_arc, d_cube = slip_zone_steps_ti()
    x_lo = slip_zone_edge_ti(patch, 0)
    for q in range(WEAR_SUBINTERVALS):
        x_hi = slip_zone_edge_ti(patch, q + 1)
        position, volume = subinterval_wear_ti(patch, subinterval_mass_ti(patch, d_arc[q], d_cube[q]),
                                               0.5 * (x_hi + x_lo), speed, dt, mu, hardness, scale, variant * n_sec,
                                               n_sec, x0, dx, law, frictional_work, at_contact_point, scaled)
        deposit_ti(wear_rows, m * n_sec, n_sec, x0, dx, position, volume, speed * dt)
        x_lo = x_hi


@ti.func
def step_flags(wheel: Wheel, contact: StepContact) -> ti.f64:
    """A record's flags (passage.FLAG_*): loss of contact, two-point contact."""
    flags = 0.0
    if wheel.force <= 0.0:
        flags += ps.FLAG_LOSS_OF_CONTACT
    if contact.two_point > 0.5:
        flags += ps.FLAG_TWO_POINT
    return flags


@ti.func
def write_record(records: ti.template(), m: ti.i32, k: ti.i32, x_wheel: ti.f64, wheel: Wheel,
                 contact: StepContact, mu: ti.f64, flags: ti.f64):
    if k < records.shape[1]:
        records[m, k, RECORD.x_wheel_m] = x_wheel
        records[m, k, RECORD.x_contact_m] = contact.x_contact
        records[m, k, RECORD.normal_force_n] = wheel.force
        records[m, k, RECORD.creepage] = wheel.creepage
        records[m, k, RECORD.creep_force_n] = carter_force_ti(wheel.creepage, wheel.force, contact.saturation, mu)
        records[m, k, RECORD.a_m] = contact.a
        records[m, k, RECORD.b_m] = contact.b
        records[m, k, RECORD.p0_pa] = contact.p_peak
        records[m, k, RECORD.rail_deflection_m] = wheel.rail
        records[m, k, RECORD.wheel_displacement_m] = wheel.z
        records[m, k, RECORD.omega_rad_s] = wheel.omega
        records[m, k, RECORD.flags] = flags


@ti.func
def store(state: ti.template(), m: ti.i32, wheel: Wheel):
    state[m, WHEEL_STATE.wheel_displacement_m] = wheel.z
    state[m, WHEEL_STATE.wheel_velocity_m_s] = wheel.vz
    state[m, WHEEL_STATE.normal_force_n] = wheel.force
    state[m, WHEEL_STATE.omega_rad_s] = wheel.omega
    state[m, WHEEL_STATE.creepage] = wheel.creepage
    state[m, WHEEL_STATE.rail_deflection_m] = wheel.rail


@ti.func
def store_summary(summary: ti.template(), m: ti.i32, ext: Extremes):
    summary[m, SUMMARY.max_normal_force_n] = ext.max_n
    summary[m, SUMMARY.min_normal_force_n] = ext.min_n
    summary[m, SUMMARY.loss_of_contact_steps] = ext.loss_steps
    summary[m, SUMMARY.two_point_steps] = ext.two_point_steps
    summary[m, SUMMARY.max_creepage] = ext.max_xi
    summary[m, SUMMARY.min_creepage] = ext.min_xi
    summary[m, SUMMARY.max_p0_pa] = ext.max_p0
    summary[m, SUMMARY.steps] = ext.steps
    for k in ti.static(range(N_MARGINS)):
        summary[m, MARGINS_START + 3 * k] = ext.margin_max[k]
        summary[m, MARGINS_START + 3 * k + 1] = ext.margin_x[k]
        summary[m, MARGINS_START + 3 * k + 2] = ext.margin_steps[k]


# ---------------------------------------------------------------- the kernel

@ti.func
def member_of(members: ti.template(), m: ti.i32) -> Member:
    """Member m's row of the ``MEMBER`` table, read once."""
    return Member(speed=members[m, MEMBER.speed_m_s], static_load=members[m, MEMBER.static_load_n],
                  wheel_mass=members[m, MEMBER.wheel_mass_kg], mu=members[m, MEMBER.friction_coefficient],
                  wheel_radius=members[m, MEMBER.wheel_radius_m], x_start=members[m, MEMBER.start_x_m],
                  omega0=members[m, MEMBER.omega0_rad_s], creepage0=members[m, MEMBER.creepage],
                  row=ti.cast(members[m, MEMBER.row], ti.i32), variant=ti.cast(members[m, MEMBER.variant], ti.i32),
                  driven=ps.is_driven_ti(ti.cast(members[m, MEMBER.traction_mode], ti.i32)),
                  first_step=ti.cast(members[m, MEMBER.first_step], ti.i32),
                  n_steps=ti.cast(members[m, MEMBER.n_steps], ti.i32))


@ti.func
def peak_pressure(force: ti.f64, a: ti.f64, b: ti.f64) -> ti.f64:
    """Hertz's p0 = 3 N / (2 pi a b); 0 without contact."""
    p_peak = 0.0
    if force > 0.0:
        p_peak = 1.5 * force / (PI * a * b)
    return p_peak


@ti.func
def hertz_patch(row, force: ti.f64, mu: ti.f64, x_contact: ti.f64) -> StepContact:
    """The Hertz patch of the contact row's unit data under ``force`` (hertz.hertz_ellipse_tabulated)."""
    cube = force ** (1.0 / 3.0)
    a, b = row[CONTACT_ROW.a_unit_m] * cube, row[CONTACT_ROW.b_unit_m] * cube
    return StepContact(a=a, b=b, cx=row[CONTACT_ROW.cx], saturation=mu * row[CONTACT_ROW.saturation_unit] * cube,
                       p_peak=peak_pressure(force, a, b), x_contact=x_contact,
                       two_point=row[CONTACT_ROW.two_point])


@ti.func
def ellipse_patch(patch: Patch, row, p: Member, x_contact: ti.f64, rows: ti.template(), engine: ti.template(),
                  kalker_short: ti.template(), kalker_long: ti.template()) -> StepContact:
    """The equivalent ellipse's patch (contact.model 'non_hertzian'), its slip data at its own a/b."""
    unit_saturation, cx = ellipse_slip_data(patch, engine[ENGINE.shear_modulus_pa], engine[ENGINE.poisson_ratio],
                                            rows[p.row, CONTACT_ROW.cx_kalker, 0], kalker_short, kalker_long)
    x_load = x_contact
    if patch.force > 0.0:  # the track took the load at the envelope's point, a fraction of a mm away
        x_load = patch.xc
    return StepContact(a=patch.a, b=patch.b, cx=cx, saturation=p.mu * unit_saturation,
                       p_peak=peak_pressure(patch.force, patch.a, patch.b), x_contact=x_load,
                       two_point=row[CONTACT_ROW.two_point])


@ti.func
def start_contact(p: Member, wheel: Wheel, rows: ti.template(), engine: ti.template(),
                  x_wheel: ti.f64) -> StepContact:
    """The contact the first step starts from: the Hertz patch of the row at the wheel position under the
    starting force (its saturation creepage drives the first rotational step)."""
    row = ps.row_values_ti(rows, p.row, engine[ENGINE.row_x0_m], engine[ENGINE.row_dx_m], x_wheel)
    return hertz_patch(row, wheel.force, p.mu, x_wheel + row[CONTACT_ROW.shift_m])


@ti.func
def wheel_rail_step(wheel: Wheel, p: Member, m: ti.i32, x_wheel: ti.f64, rows: ti.template(), phi: ti.template(),
                    coef: ti.template(), residual: ti.template(), compliance: ti.template(), modal: ti.template(),
                    strides: ModalStrides, engine: ti.template(), transverse: ti.template(),
                    kalker_short: ti.template(), kalker_long: ti.template(), non_hertzian: ti.template()):
    """One time step of the wheel on the track: the contact row and track element at the wheel position,
    the modes' free response, the implicit contact solve, the modes advanced under its force, and the patch
    that carries it; then a driven wheel's creepage from its rotation."""
    dt = engine[ENGINE.dt_s]
    row, x_contact, e, shape = contact_at(rows, p.row, engine, x_wheel, residual.shape[0])
    w_free = free_response(modal, strides, m, phi, coef, e, shape)
    g = quadratic_form_ti(compliance, e, shape)
    out = wheel
    contact = StepContact()
    if ti.static(non_hertzian):
        a_guess = row[CONTACT_ROW.a_unit_m] * ti.max(wheel.force, 1e-3 * p.static_load) ** (1.0 / 3.0)
        out, patch = solve_contact_ellipse(wheel, p.static_load, p.wheel_mass, w_free, g, dt, transverse, rows,
                                           profile_row(p.row, engine), x_wheel, p.wheel_radius,
                                           rows[p.row, CONTACT_ROW.curvature_b_1_m, 0],
                                           engine[ENGINE.contact_modulus_pa], a_guess, x_contact)
        contact = ellipse_patch(patch, row, p, x_contact, rows, engine, kalker_short, kalker_long)
    else:
        out = solve_contact(wheel, p.static_load, p.wheel_mass, w_free, g, row[CONTACT_ROW.zc_m],
                            row[CONTACT_ROW.hertz_constant], dt)
        contact = hertz_patch(row, out.force, p.mu, x_contact)
    advance_modes(modal, strides, m, coef, out.force)
    if p.driven:
        out.creepage = (p.wheel_radius * out.omega - p.speed) / p.speed
    return out, contact


@ti.func
def section_stage(ext: Extremes, wheel: Wheel, contact: StepContact, p: Member, hardness: ti.template(),
                  n_sec: ti.i32, first_table: ti.template(), surface_table: ti.template(),
                  shakedown_table: ti.template(), aspect_table: ti.template(), engine: ti.template(),
                  wear_on: ti.template()) -> Extremes:
    """A step over the wear section: the plasticity margins at the local hardness (with the wear on), then
    the section's extremes."""
    margins = ti.Vector([0.0] * N_MARGINS)
    if ti.static(wear_on):
        if wheel.force > 0.0:
            q_over_n = carter_force_ti(wheel.creepage, wheel.force, contact.saturation, p.mu) / wheel.force
            h_here = grid_value_ti(hardness, p.variant * n_sec, n_sec, engine[ENGINE.section_start_m],
                                   engine[ENGINE.row_dx_m], contact.x_contact)
            margins = plasticity(contact.p_peak, q_over_n, contact.a / contact.b, h_here, p.mu, first_table,
                                 surface_table, shakedown_table, aspect_table, engine)
    return summarise(ext, wheel, contact.p_peak, contact.two_point, margins, contact.x_contact)


@ti.func
def wear_stage(wear_rows: ti.template(), m: ti.i32, wheel: Wheel, contact: StepContact, p: Member,
               x_wheel: ti.f64, hardness: ti.template(), scale: ti.template(), n_sec: ti.i32, law: ti.template(),
               engine: ti.template(), frictional_work: ti.template(), at_contact_point: ti.template(),
               shift_on: ti.template(), scaled: ti.template()):
    """Wear from the wear start on, where the patch slips: at the shifted contact point (or under the wheel
    centre without the geometric shift)."""
    xi = ti.abs(wheel.creepage)
    if x_wheel >= engine[ENGINE.wear_start_m] and wheel.force > 0.0 and xi > 0.0:
        x_place = contact.x_contact
        if ti.static(not shift_on):
            x_place = x_wheel
        k_slip = slip_gradient_ti(contact.p_peak, contact.a, p.mu, engine[ENGINE.shear_modulus_pa],
                                  engine[ENGINE.poisson_ratio], contact.cx)
        patch = SlipPatch(place_x_m=x_place, p0_pa=contact.p_peak, a_m=contact.a, creepage=xi,
                          slip_gradient_1_m=k_slip)
        wear(wear_rows, m, patch, p.speed, p.mu, hardness, scale, p.variant, n_sec, law, engine, frictional_work,
             at_contact_point, scaled)


@ti.kernel
def _integrate(members: ti.types.ndarray(dtype=ti.f64, ndim=2), order: ti.types.ndarray(dtype=ti.i32, ndim=1),
               bins: ti.types.ndarray(dtype=ti.i32, ndim=1),
               rows: ti.types.ndarray(dtype=ti.f64, ndim=3), phi: ti.types.ndarray(dtype=ti.f64, ndim=1),
               coef: ti.types.ndarray(dtype=ti.f64, ndim=1), residual: ti.types.ndarray(dtype=ti.f64, ndim=2),
               compliance: ti.types.ndarray(dtype=ti.f64, ndim=2), modal: ti.types.ndarray(dtype=ti.f64, ndim=1),
               state: ti.types.ndarray(dtype=ti.f64, ndim=2),
               records: ti.types.ndarray(dtype=ti.f64, ndim=3), summary: ti.types.ndarray(dtype=ti.f64, ndim=2),
               hardness: ti.types.ndarray(dtype=ti.f64, ndim=1), wear_scale: ti.types.ndarray(dtype=ti.f64, ndim=1),
               wear_rows: ti.types.ndarray(dtype=ti.f64, ndim=1),
               law: ti.types.ndarray(dtype=ti.f64, ndim=1), engine: ti.types.ndarray(dtype=ti.f64, ndim=1),
               first_table: ti.types.ndarray(dtype=ti.f64, ndim=2), surface_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
               shakedown_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
               aspect_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
               transverse: ti.types.ndarray(dtype=ti.f64, ndim=2), kalker_short: ti.types.ndarray(dtype=ti.f64, ndim=2),
               kalker_long: ti.types.ndarray(dtype=ti.f64, ndim=2), n_sec: ti.i32, stride: ti.i32, record_every: ti.i32,
               from_state: ti.i32, member_fastest: ti.template(), recording: ti.template(), wear_on: ti.template(),
               frictional_work: ti.template(), at_contact_point: ti.template(), shift_on: ti.template(),
               scaled: ti.template(), non_hertzian: ti.template()):
    dt = engine[ENGINE.dt_s]
    strides = modal_strides_ti(modal, coef.shape[0] // MODE_COEF.count, member_fastest)
    for slot in range((bins.shape[0] - 1) * stride):
        if slot % stride == 0:
            thread_bin = slot // stride
            for q in range(bins[thread_bin], bins[thread_bin + 1]):
                m = order[q]
                p = member_of(members, m)
                if ti.static(wear_on):
                    for j in range(n_sec):
                        wear_rows[m * n_sec + j] = 0.0
                wheel = start(p, m, rows, phi, coef, residual, modal, strides, state, engine, transverse,
                              from_state, non_hertzian)
                x_first = p.x_start + p.first_step * dt * p.speed
                contact = start_contact(p, wheel, rows, engine, x_first)
                if ti.static(recording):
                    if p.first_step % record_every == 0:
                        write_record(records, m, p.first_step // record_every, x_first, wheel, contact, p.mu, 0.0)
                ext = Extremes(max_n=-1.0e300, min_n=1.0e300, max_xi=-1.0e300, min_xi=1.0e300)
                for n in range(p.first_step, p.n_steps):
                    if p.driven:
                        wheel.omega = rotate(wheel, members, m, contact.saturation, dt)
                    x_wheel = p.x_start + (n + 1) * dt * p.speed
                    wheel, contact = wheel_rail_step(wheel, p, m, x_wheel, rows, phi, coef, residual, compliance,
                                                     modal, strides, engine, transverse, kalker_short, kalker_long,
                                                     non_hertzian)
                    if x_wheel >= engine[ENGINE.section_start_m]:
                        ext = section_stage(ext, wheel, contact, p, hardness, n_sec, first_table, surface_table,
                                            shakedown_table, aspect_table, engine, wear_on)
                    if ti.static(wear_on):
                        wear_stage(wear_rows, m, wheel, contact, p, x_wheel, hardness, wear_scale, n_sec, law,
                                   engine, frictional_work, at_contact_point, shift_on, scaled)
                    if ti.static(recording):
                        if (n + 1) % record_every == 0:
                            write_record(records, m, (n + 1) // record_every, x_wheel, wheel, contact, p.mu,
                                         step_flags(wheel, contact))
                store(state, m, wheel)
                store_summary(summary, m, ext)


@ti.kernel
def _sum_wear(wear: ti.types.ndarray(dtype=ti.f64, ndim=1), member_index: ti.types.ndarray(dtype=ti.i32, ndim=2),
              weight: ti.types.ndarray(dtype=ti.f64, ndim=2), total: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """total[g, i] = sum over k of weight[g, k] wear[member_index[g, k], i], k in order (owner computes:
    no atomics, so the sum is bit-identical on any thread count); ``wear`` is the flat members x points table."""
    n = total.shape[1]
    for g, i in ti.ndrange(total.shape[0], n):
        acc = 0.0
        for k in range(member_index.shape[1]):
            mi = member_index[g, k]
            if mi >= 0:
                acc += weight[g, k] * wear[mi * n + i]
        total[g, i] = acc


class DynamicsEngine:
    """Builds the track once and integrates ensembles of passages on it.

    Taichi must be initialised first (:func:`diffwear_ti.backend.init_taichi`). The mode data live in
    Taichi ndarrays made once; the kernel takes ndarrays, so it compiles once per set of model options
    whatever the ensemble size, and changing only values never recompiles.
    """

    def __init__(self, config: Config, track=None, cutoff_hz=None):
        settings = taichi_settings()
        if settings is None:
            raise RuntimeError("Taichi is not initialised: call diffwear_ti.backend.init_taichi() first")
        self.config = config
        self._arrays = KernelArrays()
        self.dt_s = config.numerics.time_step_s
        if track is None:
            track = TrackModel(config.rail, config.track, config.numerics)
            if config.numerics.track_model == "co_running":
                track = CoRunningTrack(track)
        self.track = track
        self.section = ps.SectionGeometry.from_config(config, self.track.length_m)
        self.basis = self.track.modes(cutoff_hz)
        residual = self.track.residual_compliance_blocks(self.basis)
        compliance = self.basis.step_compliance_blocks(self.dt_s) + residual
        self._coef = self._arrays.constant(self.basis.kernel_coefficients(self.dt_s).ravel())
        self._phi = self._arrays.constant(nodal_shape_table(self.basis))
        self._residual = self._arrays.constant(residual.reshape(self.track.n_elements, 16))
        self._compliance = self._arrays.constant(compliance.reshape(self.track.n_elements, 16))
        tables = limit_tables(float(config.rail.poisson_ratio))
        self.limit_mu_max = float(tables.mu[-1])
        self._limit_tables = tuple(self._arrays.constant(t)
                                   for t in limit_table_arrays(float(config.rail.poisson_ratio)))
        self._law = self._arrays.constant(wear_law_row(config.wear))
        self.non_hertzian = config.contact.model == "non_hertzian"
        short, long_ = kalker_tables(config.rail.poisson_ratio)
        transverse = transverse_table() if self.non_hertzian else np.zeros((1, 2))  # read only by non_hertzian
        self._contact_tables = tuple(self._arrays.constant(t) for t in (transverse, short, long_))
        self._engine = self._arrays.constant(ENGINE.pack(
            dt_s=self.dt_s, row_x0_m=self.section.row_x0_m, row_dx_m=self.section.grid_spacing_m,
            element_length_m=self.track.element_length_m, shear_parameter=self.basis.shear_parameter,
            section_start_m=self.section.start_m,
            wear_start_m=self.section.start_m - ps.RUN_OUT_M, poisson_ratio=config.rail.poisson_ratio,
            shear_modulus_pa=config.rail.shear_modulus_pa, limit_mu_max=self.limit_mu_max,
            yield_intercept_pa=1e6 * config.plasticity.yield_intercept_mpa,
            yield_slope_pa_per_hv=1e6 * config.plasticity.yield_slope_mpa_per_hv,
            yield_standard_error_pa=1e6 * config.plasticity.yield_standard_error_mpa,
            contact_modulus_pa=contact_modulus_pa(config.rail.youngs_modulus_pa, config.rail.poisson_ratio)))
        cpu = self._arrays.on_cpu
        self.member_stride = CPU_MEMBER_STRIDE if cpu else 1
        self.cpu_threads = ti.lang.impl.current_cfg().cpu_max_num_threads if cpu else None
        self.member_fastest = not cpu  # the modal table's layout (modal_strides)
        self._run_in_cache = {}
        self.clock = LaunchClock()

    def check_members(self, members, rows):
        """members (float64) and rows (a NumPy array, or the :class:`ContactRows` of the row kernel, whose
        inputs it checked), refused with the reason before any kernel runs."""
        members = np.asarray(members, dtype=np.float64)
        if not isinstance(rows, ContactRows):
            rows = np.asarray(rows, dtype=np.float64)
        if members.ndim != 2 or members.shape[1] != MEMBER.count:
            raise ValueError(f"members: needs shape (n, {MEMBER.count}), got {members.shape}")
        shape = tuple(rows.shape)
        if len(shape) != 3 or shape[1] != CONTACT_ROW.count or shape[2] != self.section.row_points:
            raise ValueError(f"rows: needs shape (n_rows, {CONTACT_ROW.count}, {self.section.row_points}) "
                             f"(the section grid plus its margins), got {shape}")
        if not np.all(np.isfinite(members)):
            raise ValueError("members: every parameter must be finite")
        if isinstance(rows, np.ndarray):
            if not np.all(np.isfinite(rows)):
                raise ValueError("rows: every value must be finite")
            if np.any(rows[:, CONTACT_ROW.hertz_constant] <= 0):
                raise ValueError("rows: the Hertz constant must be > 0")
        col = MEMBER.unpack(members)
        idx = col["row"]
        if np.any(idx < 0) or np.any(idx >= shape[0]) or np.any(idx != np.round(idx)):
            raise ValueError(f"members: row index must be an integer in [0, {rows.shape[0]})")
        if np.any(col["speed_m_s"] <= 0):
            raise ValueError("members: speed_m_s must be > 0")
        load = col["static_load_n"]
        if np.any(load <= 0) or np.any(load > self.track.max_wheel_load_n):
            raise ValueError(f"members: static wheel load must lie in (0, {self.track.max_wheel_load_n}] N, "
                             f"the range the linear track model was built for")
        passing_hz = col["speed_m_s"] / self.track.spacing_m
        if np.any(20.0 * passing_hz > self.basis.cutoff_hz):
            raise ValueError(f"members: speed_m_s up to {col['speed_m_s'].max():.1f} m/s puts the sleeper-passing "
                             f"frequency above 1/20 of the {self.basis.cutoff_hz} Hz modal cut-off the track was "
                             f"built for")
        mu = col["friction_coefficient"]
        if np.any(mu <= 0) or np.any(mu > self.limit_mu_max):
            raise ValueError(f"members: friction_coefficient must lie in (0, {self.limit_mu_max:g}], the range of "
                             f"the elastic-limit table")
        start, end = col["start_x_m"], col["start_x_m"] + col["n_steps"] * col["speed_m_s"] * self.dt_s
        margin = 3.0 * self.track.spacing_m
        if np.any(start < margin) or np.any(end > self.track.length_m - margin):
            raise ValueError(f"members: every passage must stay {margin:.2f} m clear of the {self.track.length_m:.2f} "
                             f"m track model's ends")
        first = col["first_step"]
        if np.any(first < 0) or np.any(first >= col["n_steps"]) or np.any(first != np.round(first)):
            raise ValueError("members: first_step must be an integer in [0, n_steps)")
        per_member = max(self.section.n_points, self.basis.n_modes * MODAL_STATE.count)
        if members.shape[0] * per_member > ps.INT32_MAX:
            raise ValueError(f"members: {members.shape[0]} in one launch is more than the "
                             f"{ps.INT32_MAX // per_member} whose wear rows and modal states the kernel indexes "
                             f"in 32 bits")
        return members, rows

    def check_time_step(self, vehicles):
        for v in vehicles:
            if v.traction_mode in ("constant_torque", "constant_power"):
                bound = ps.rotation_stable_step_s(self.config, v)
                if self.dt_s > bound:
                    raise ValueError(f"numerics.time_step_s: {self.dt_s} s exceeds the stable bound {bound:.3g} s of "
                                     f"the explicit rotational equation for {v.name}")

    # ---- the run
    def run(self, members, rows, record_every: int = 1, record: bool = True, hardness_hv=None,
            share_run_in=None, wear_scale=None) -> EnsembleResult:
        """Integrate every member; returns histories (if ``record``) and per-member summaries.

        hardness_hv: (n_variants, section points) hardness rows, HV. When given, every member also
        wears its own row of the section grid (``result.wear``, m per passage), with the hardness of
        its variant (``MEMBER.variant``) and the options of ``config.wear``.
        share_run_in: start members from the shared run-in state (default: when not recording); the
        records of a shared member begin where its run-in ends.
        wear_scale: (n_variants, section points) factor on the wear coefficient (weld metal, k(H) law); None
        or all ones leaves the wear law as it is, bit for bit.
        """
        members, rows = self.check_members(members, rows)
        if not isinstance(record_every, int) or isinstance(record_every, bool) or record_every < 1:
            raise ValueError(f"record_every: must be a positive integer, got {record_every!r}")
        wear_on = hardness_hv is not None
        n_sec = self.section.n_points
        if wear_on:
            hardness_hv = np.asarray(hardness_hv, dtype=np.float64)
            if hardness_hv.ndim != 2 or hardness_hv.shape[1] != n_sec:
                raise ValueError(f"hardness_hv: needs shape (n_variants, {n_sec}) on the section grid, "
                                 f"got {hardness_hv.shape}")
            if not np.all(np.isfinite(hardness_hv)) or np.any(hardness_hv <= 0):
                raise ValueError("hardness_hv: must be finite and > 0 everywhere")
            variant = members[:, MEMBER.variant]
            if np.any(variant < 0) or np.any(variant >= hardness_hv.shape[0]):
                raise ValueError(f"members: variant index must lie in [0, {hardness_hv.shape[0]})")
        else:
            hardness_hv = np.full((1, n_sec), 1.0)
        scaled = wear_scale is not None and not np.all(np.asarray(wear_scale) == 1.0)
        if scaled:
            wear_scale = np.asarray(wear_scale, dtype=np.float64)
            if wear_scale.shape != hardness_hv.shape or not np.all(np.isfinite(wear_scale)) or np.any(wear_scale < 0):
                raise ValueError(f"wear_scale: needs the hardness rows' shape {hardness_hv.shape}, finite and >= 0")
        else:
            wear_scale = np.ones((1, 2))
        share = (not record) if share_run_in is None else bool(share_run_in)
        stops = np.array([ps.run_in_store_step(mem, self.section.row_x0_m, self.dt_s) for mem in members])
        share = share and bool(np.all(stops > 0))  # every member starts before the rows' first point
        state = np.zeros((members.shape[0], WHEEL_STATE.count))
        zeta = None
        hardness = self._arrays.upload_unchanged("hardness", hardness_hv.ravel())
        wear_scale = self._arrays.upload_unchanged("wear_scale", wear_scale.ravel())
        static = self._static_flags(record, wear_on, scaled)
        if share:
            members, state, zeta = self._from_run_in(members, rows, stops, hardness, wear_scale, static)
        n = members.shape[0]
        max_steps = int(members[:, MEMBER.n_steps].max())
        n_record = max_steps // record_every + 1 if record else 0
        if n * n_record * RECORD.count > ps.INT32_MAX:
            raise ValueError(f"record_every: {n} members x {n_record} records each is more than the kernel "
                             f"indexes in 32 bits (record less often, or fewer members a launch)")
        records = self._arrays.buffer("records", (n, max(n_record, 1), RECORD.count))
        if record:
            records.fill(np.nan)
        summary = self._arrays.buffer("summary", (n, SUMMARY.count))
        wear = self._arrays.buffer("wear", (n * n_sec,) if wear_on else (2,))
        if zeta is None:
            modal = self._arrays.buffer("modal", (n * self.basis.n_modes * MODAL_STATE.count,))
        else:
            modal = self._arrays.upload("modal", self._modal_from_zeta(zeta))
        with self.clock.launch("dynamics"):
            self._launch(members, rows, modal, self._arrays.upload("state", state), records, summary, wear,
                         hardness, wear_scale, record_every, share, static)
            ti.sync()
        summ = self._arrays.to_host(summary)
        result_records = {}
        if record:
            result_records = RECORD.unpack(self._arrays.to_host(records))
        return EnsembleResult(records=result_records, summary=SUMMARY.unpack(summ),
                              wear_buffer=wear if wear_on else None)

    def _modal_from_zeta(self, zeta):
        """The flat ``MODAL_STATE`` table of members x modes from their zeta (members x modes x (re, im))."""
        modal = np.zeros(zeta.shape[0] * zeta.shape[1] * MODAL_STATE.count)
        index = modal_index(zeta.shape[0], zeta.shape[1], self.member_fastest)
        modal[index[..., MODAL_STATE.zeta_re]] = zeta[..., 0]
        modal[index[..., MODAL_STATE.zeta_im]] = zeta[..., 1]
        return modal

    def _zeta_from_modal(self, modal, n):
        table = modal[modal_index(n, self.basis.n_modes, self.member_fastest)]
        return np.stack([table[..., MODAL_STATE.zeta_re], table[..., MODAL_STATE.zeta_im]], axis=-1)

    def _static_flags(self, recording, wear_on, scaled):
        """The kernel's compile-time options of a launch. A run-in takes its members' launch's, less recording,
        so that a study's run-ins and steps share one compiled kernel: a run-in ends before the section, where
        wear and plasticity begin, and its wear rows stay empty."""
        law = self.config.wear
        return (recording, wear_on, law.law == "frictional_work", law.placement == "contact_point",
                law.geometric_shift, scaled, self.non_hertzian)

    def _launch(self, members, rows, modal, state, records, summary, wear, hardness, wear_scale, record_every,
                from_state, static, n_sec=None, prefix=""):
        """The one launch of the kernel (``prefix`` names the host-side buffers: the run-ins keep their own)."""
        device_rows = rows.device if isinstance(rows, ContactRows) else self._arrays.upload(prefix + "rows", rows)
        order, bins = self._schedule(members[:, MEMBER.n_steps] - members[:, MEMBER.first_step], prefix)
        _integrate(self._arrays.upload(prefix + "members", members), order, bins, device_rows, self._phi,
                   self._coef, self._residual, self._compliance, modal, state, records, summary, hardness, wear_scale,
                   wear, self._law, self._engine, *self._limit_tables, *self._contact_tables,
                   self.section.n_points if n_sec is None else n_sec, self.member_stride, record_every,
                   int(from_state), self.member_fastest, *static)

    def _schedule(self, work, prefix):
        """The kernel's (order, bins) on the device (passage.thread_bins): one bin of equal work per CPU thread,
        one member per bin on a GPU."""
        order, bins = ps.thread_bins(work, self.cpu_threads or max(len(work), 1))
        return (self._arrays.upload(prefix + "order", order, np.int32),
                self._arrays.upload(prefix + "bins", bins, np.int32))

    # ---- the shared run-in
    def _from_run_in(self, members, rows, stops, hardness, wear_scale, static):
        """Members that start from the shared run-in state: (members with first_step set, their wheel state,
        their modal state). Run-ins not yet in the cache are integrated first, in one launch of the members'
        kernel (hardness, wear_scale and static: that launch's)."""
        all_first = rows.first_points if isinstance(rows, ContactRows) else rows[:, :, 0]
        first_points = all_first[members[:, MEMBER.row].astype(int)]
        keys = []
        for mem, stop, point in zip(members, stops, first_points):
            approach = mem.copy()
            approach[[MEMBER.row, MEMBER.variant, MEMBER.first_step]] = 0.0
            approach[MEMBER.n_steps] = stop
            level = point.copy()
            level[[CONTACT_ROW.zc_m, CONTACT_ROW.height_m, CONTACT_ROW.height_integral_m2]] = 0.0
            keys.append((approach.tobytes(), level.tobytes()))
        missing = sorted(set(keys) - set(self._run_in_cache))
        if missing:
            with self.clock.launch("run_in"):
                self._integrate_run_ins(missing, hardness, wear_scale, static)
        used = set(keys)
        for k in list(self._run_in_cache):  # keep what this call used (a deterministic study reuses all)
            if k not in used:
                del self._run_in_cache[k]
        state = np.empty((members.shape[0], WHEEL_STATE.count))
        zeta = np.empty((members.shape[0], self.basis.n_modes, 2))
        for i, key in enumerate(keys):
            state[i], zeta[i] = self._run_in_cache[key]
        # the run-in saw the rail at height 0, the member sees the section's first point's level
        state[:, WHEEL_STATE.wheel_displacement_m] -= first_points[:, CONTACT_ROW.zc_m]
        members = members.copy()
        members[:, MEMBER.first_step] = stops
        return members, state, zeta

    def _integrate_run_ins(self, keys, hardness, wear_scale, static):
        approaches = np.array([np.frombuffer(a, dtype=np.float64) for a, _ in keys])
        levels = np.array([np.frombuffer(lv, dtype=np.float64) for _, lv in keys])
        approaches[:, MEMBER.row] = np.arange(len(keys))
        flat_rows = np.repeat(levels[:, :, None], 2, axis=2)  # the rail beyond the section: one level
        n = len(keys)
        state = self._arrays.buffer("run_in_state", (n, WHEEL_STATE.count))
        modal = self._arrays.buffer("run_in_modal", (n * self.basis.n_modes * MODAL_STATE.count,))
        # the rows beyond the section hold two points, and so do the (empty) wear rows
        buffer = self._arrays.buffer
        self._launch(approaches, flat_rows, modal, state, buffer("run_in_records", (1, 1, RECORD.count)),
                     buffer("run_in_summary", (n, SUMMARY.count)), buffer("run_in_wear", (2 * n,)),
                     hardness, wear_scale, record_every=1, from_state=False, static=(False,) + static[1:], n_sec=2,
                     prefix="run_in_")
        states, zetas = self._arrays.to_host(state), self._zeta_from_modal(self._arrays.to_host(modal), n)
        for i, key in enumerate(keys):
            self._run_in_cache[key] = (states[i], zetas[i])

    def sum_wear(self, result: "EnsembleResult", member_index, weight):
        """Per group, the weighted sum of its members' wear rows (fixed order, bit-reproducible).

        member_index: (n_groups, k) int, -1 for none; weight: (n_groups, k) passages each member stands for.
        """
        member_index = np.ascontiguousarray(member_index, dtype=np.int32)
        weight = np.ascontiguousarray(weight, dtype=np.float64)
        if member_index.shape != weight.shape or member_index.ndim != 2:
            raise ValueError("member_index, weight: need the same 2D shape")
        total = self._arrays.buffer("sum_total", (member_index.shape[0], self.section.n_points))
        with self.clock.launch("sum_wear"):
            _sum_wear(result.wear_buffer, self._arrays.upload("sum_index", member_index, np.int32),
                      self._arrays.upload("sum_weight", weight), total)
            return self._arrays.to_host(total)

    # ---- convenience: members and rows from vehicles and profiles
    def flat_profile(self):
        return np.zeros(self.section.n_points)

    def build(self, cases):
        """members, rows for a list of (vehicle, profile_m or None, friction or None[, variant]) cases, one row each."""
        members, rows = [], []
        for k, case in enumerate(cases):
            vehicle, profile, mu = case[:3]
            variant = case[3] if len(case) > 3 else 0
            prof = self.flat_profile() if profile is None else profile
            rows.append(ps.contact_row(prof, self.config, vehicle, self.section))
            members.append(ps.member_parameters(self.config, vehicle, self.section, self.dt_s, k, mu, variant))
        self.check_time_step([c[0] for c in cases])
        return np.array(members), np.array(rows)
