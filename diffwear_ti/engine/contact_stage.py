"""The contact stages of a member's time step, each a ``ti.func`` beside its NumPy twin (named in its docstring):
the contact row at the wheel's point, the rail's free response, the implicit contact force (Hertz, or the
equivalent ellipse's), the patch and its traction (the creep force and where the step's wear lands), composed
by :func:`diffwear_ti.engine.stages.wheel_rail_step`."""

import taichi as ti

from ..core.constants import PI
from ..physics.creep import carter_force_ti
from ..physics.equivalent_ellipse import Patch, ProfileRow, contact_force_ti
from ..physics.hertz import kalker_c11_ti
from . import section_grid, wheel_contact
from .beam import deflection_shape_ti
from .layouts import CONTACT_ROW
from .state import ENGINE, MODAL_STATE, Member, ModalStrides, StepContact, Wheel, modal_slot
from .track import MODE_COEF, coefficient_slot, mode_shape_ti

# ---------------------------------------------------------------- stages


@ti.func
def contact_at(rows: ti.template(), row_index: ti.i32, engine: ti.template(), x_wheel: ti.f64, n_elements: ti.i32):
    """The contact row at the wheel position (section_grid.row_values), the contact point x_wheel + S, and the
    track element under it with its shape functions (beam.deflection_shape)."""
    row = section_grid.row_values_ti(rows, row_index, engine[ENGINE.row_x0_m], engine[ENGINE.row_dx_m], x_wheel)
    x_contact = x_wheel + row[CONTACT_ROW.shift_m]
    e, shape = deflection_shape_ti(
        x_contact, engine[ENGINE.element_length_m], n_elements, engine[ENGINE.shear_parameter]
    )
    return row, x_contact, e, shape


@ti.func
def contact_point_at(
    rows: ti.template(), row_index: ti.i32, engine: ti.template(), x_wheel: ti.f64, n_elements: ti.i32
):
    """contact_at's track element and shape functions alone (under the contact point x_wheel + S), where a stage
    needs no more of the row: the next step's free response."""
    shift = section_grid.row_channel_ti(
        rows, row_index, engine[ENGINE.row_x0_m], engine[ENGINE.row_dx_m], x_wheel, CONTACT_ROW.shift_m
    )
    return deflection_shape_ti(
        x_wheel + shift, engine[ENGINE.element_length_m], n_elements, engine[ENGINE.shear_parameter]
    )


@ti.func
def free_mode(
    modal: ti.template(), z: ti.i64, col: ti.i32, j: ti.i32, phi: ti.template(), coef: ti.template(), e: ti.i32, shape
) -> ti.f64:
    """Mode j's term of free_response (its state at ``z``): weight_j Re(phi_j(x) zeta_j); keeps phi_j(x) for
    the mode's advance."""
    n_modes = coef.shape[0] // MODE_COEF.count
    pr, pi_ = mode_shape_ti(phi, e, n_modes, j, shape)
    modal[z + MODAL_STATE.shape_re * col] = pr
    modal[z + MODAL_STATE.shape_im * col] = pi_
    return coef[coefficient_slot(j) + MODE_COEF.weight] * (
        pr * modal[z + MODAL_STATE.zeta_re * col] - pi_ * modal[z + MODAL_STATE.zeta_im * col]
    )


@ti.func
def free_response(
    modal: ti.template(), strides: ModalStrides, m: ti.i32, phi: ti.template(), coef: ti.template(), e: ti.i32, shape
) -> ti.f64:
    """sum_j weight_j Re(phi_j(x) zeta_j) (ModalBasis.free_deflection); keeps phi_j(x) for the modes' advance
    (advance_then_free_response)."""
    n_modes = coef.shape[0] // MODE_COEF.count
    w_free = 0.0
    for j in range(n_modes):
        w_free += free_mode(modal, modal_slot(strides, m, j), strides.column, j, phi, coef, e, shape)
    return w_free


@ti.func
def advance_mode(modal: ti.template(), z: ti.i64, col: ti.i32, j: ti.i32, coef: ti.template(), force: ti.f64):
    """Mode j's state (at ``z``) after the step: zeta_j <- e_j zeta_j + c2_j phi_j(x) F, phi_j(x) as free_mode
    kept it."""
    c = coefficient_slot(j)
    pr, pi_ = modal[z + MODAL_STATE.shape_re * col], modal[z + MODAL_STATE.shape_im * col]
    zr, zi = modal[z + MODAL_STATE.zeta_re * col], modal[z + MODAL_STATE.zeta_im * col]
    er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
    cr, ci = coef[c + MODE_COEF.c2_re], coef[c + MODE_COEF.c2_im]
    modal[z + MODAL_STATE.zeta_re * col] = er * zr - ei * zi + (cr * pr - ci * pi_) * force
    modal[z + MODAL_STATE.zeta_im * col] = er * zi + ei * zr + (cr * pi_ + ci * pr) * force


@ti.func
def advance_then_free_response(
    modal: ti.template(), strides: ModalStrides, m: ti.i32, track: ti.template(), force: ti.f64, e: ti.i32, shape
) -> ti.f64:
    """zeta_j <- e_j zeta_j + c2_j phi_j(x) F under the step's force (ModalBasis.advance, phi_j(x) as free_mode
    kept it) and, in the same pass over the modes, free_response at the next step's point (element ``e``, its shape
    functions), which it returns: the arithmetic of an advance pass then a free_response pass, in the same order,
    without reading every mode's state and coefficients twice."""
    phi, coef = ti.static(track.mode_shapes, track.step_coefficients)
    n_modes = coef.shape[0] // MODE_COEF.count
    w_free = 0.0
    for j in range(n_modes):
        z = modal_slot(strides, m, j)
        advance_mode(modal, z, strides.column, j, coef, force)
        w_free += free_mode(modal, z, strides.column, j, phi, coef, e, shape)
    return w_free


@ti.func
def solve_contact(
    wheel: Wheel,
    p0: ti.f64,
    m_w: ti.f64,
    w_free: ti.f64,
    compliance: ti.f64,
    zc: ti.f64,
    hertz_constant: ti.f64,
    dt: ti.f64,
) -> Wheel:
    """The implicit wheel-rail step (wheel_contact.wheel_rail_step): the wheel advanced exactly for a force linear
    over the step, the rail affine in the step's end force, and that force from the Hertz spring."""
    out = wheel
    a_w = (p0 - wheel.force) / m_w
    z_free = wheel.z + dt * wheel.vz + (dt * dt / 3.0) * a_w + (dt * dt / 6.0) * p0 / m_w
    total = dt * dt / (6.0 * m_w) + compliance
    out.force = wheel_contact.solve_contact_force_ti(z_free - w_free + zc, total, hertz_constant, wheel.force)
    out.z = z_free - dt * dt * out.force / (6.0 * m_w)
    out.vz = wheel.vz + 0.5 * dt * (a_w + (p0 - out.force) / m_w)
    out.rail = w_free + compliance * out.force
    return out


@ti.func
def solve_contact_ellipse(
    wheel: Wheel,
    p: Member,
    w_free: ti.f64,
    compliance: ti.f64,
    x_wheel: ti.f64,
    a_guess: ti.f64,
    xc_guess: ti.f64,
    rows: ti.template(),
    tables: ti.template(),
):
    """solve_contact with the equivalent ellipse's force (physics.equivalent_ellipse.contact_force): the same
    wheel and rail updates; returns the wheel and the patch."""
    engine = ti.static(tables.engine_scalars)
    p0, m_w, dt = p.static_load, p.wheel_mass, engine[ENGINE.dt_s]
    out = wheel
    a_w = (p0 - wheel.force) / m_w
    z_free = wheel.z + dt * wheel.vz + (dt * dt / 3.0) * a_w + (dt * dt / 6.0) * p0 / m_w
    total = dt * dt / (6.0 * m_w) + compliance
    patch = contact_force_ti(
        tables.transverse_heights,
        rows,
        profile_row(p.row, engine),
        z_free - w_free,
        total,
        x_wheel,
        p.wheel_radius,
        rows[p.row, CONTACT_ROW.curvature_b_1_m, 0],
        engine[ENGINE.contact_modulus_pa],
        a_guess,
        xc_guess,
        wheel.force,
    )
    out.force = patch.force
    out.z = z_free - dt * dt * out.force / (6.0 * m_w)
    out.vz = wheel.vz + 0.5 * dt * (a_w + (p0 - out.force) / m_w)
    out.rail = w_free + compliance * out.force
    return out, patch


@ti.func
def profile_row(row_index: ti.i32, engine: ti.template()) -> ProfileRow:
    """Where a member's rail profile is in the contact rows (its contact row's height channels)."""
    return ProfileRow(
        r=row_index,
        height=CONTACT_ROW.height_m,
        integral=CONTACT_ROW.height_integral_m2,
        x0=engine[ENGINE.row_x0_m],
        dx=engine[ENGINE.row_dx_m],
    )


@ti.func
def ellipse_slip_data(
    patch: Patch,
    shear_modulus: ti.f64,
    nu: ti.f64,
    cx_kalker: ti.f64,
    kalker_short: ti.template(),
    kalker_long: ti.template(),
):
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
    p0 = peak_pressure(force, a, b)
    return StepContact(
        a=a,
        b=b,
        cx=row[CONTACT_ROW.cx],
        saturation=mu * row[CONTACT_ROW.saturation_unit] * cube,
        p_peak=p0,
        x_contact=x_contact,
        two_point=row[CONTACT_ROW.two_point],
        p_ellipse=p0,
    )


@ti.func
def ellipse_patch(
    patch: Patch, row, p: Member, x_contact: ti.f64, rows: ti.template(), tables: ti.template()
) -> StepContact:
    """The equivalent ellipse's patch (contact.model 'non_hertzian'), its slip data at its own a/b."""
    engine = ti.static(tables.engine_scalars)
    unit_saturation, cx = ellipse_slip_data(
        patch,
        engine[ENGINE.shear_modulus_pa],
        engine[ENGINE.poisson_ratio],
        rows[p.row, CONTACT_ROW.cx_kalker, 0],
        tables.kalker_short_table,
        tables.kalker_long_table,
    )
    x_load = x_contact
    if patch.force > 0.0:  # the track took the load at the envelope's point, a fraction of a mm away
        x_load = patch.xc
    p0 = peak_pressure(patch.force, patch.a, patch.b)
    return StepContact(
        a=patch.a,
        b=patch.b,
        cx=cx,
        saturation=p.friction_coefficient * unit_saturation,
        p_peak=p0,
        x_contact=x_load,
        two_point=row[CONTACT_ROW.two_point],
        p_ellipse=p0,
    )


@ti.func
def with_traction(contact: StepContact, wheel: Wheel, p: Member, x_wheel: ti.f64, switch: ti.template()) -> StepContact:
    """The step's contact with what every later stage reads of it, computed once: the creep force (Carter, at the
    wheel's creepage) and where the step's wear and damage land (the shifted contact point, or the wheel centre
    without the geometric shift)."""
    out = contact
    out.creep_force = carter_force_ti(wheel.creepage, wheel.force, contact.saturation, p.friction_coefficient)
    out.x_deposit = contact.x_contact
    if ti.static(not switch.geometric_shift):
        out.x_deposit = x_wheel
    return out
