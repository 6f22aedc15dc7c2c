"""The stages of a member's time loop, as ``ti.func`` each beside its NumPy twin (named in its docstring), and
the three steps the kernel's loop composes of them: wheel_rail_step, section_stage and wear_stage
(:mod:`diffwear_ti.engine.kernel` has the loop and the stages' list)."""

import taichi as ti

from ..physics.equivalent_ellipse import optimal_patch_ti
from ..physics.geometry import grid_value_ti
from ..physics.hertz import interp_at_ti, search_ti
from ..physics.plasticity import SQRT3, bilinear_ti, rolling_cell_ti
from ..physics.slip import slip_gradient_ti
from ..physics.wear import (
    WEAR_SUBINTERVALS,
    SlipPatch,
    deposit_ti,
    edge_corrected_patch_ti,
    resolved_ratio_ti,
    slip_zone_edge_ti,
    slip_zone_steps_ti,
    subinterval_mass_ti,
    subinterval_wear_ti,
)
from . import layouts, section_grid, wheel_contact
from .contact_stage import (
    contact_at,
    ellipse_patch,
    hertz_patch,
    profile_row,
    solve_contact,
    solve_contact_ellipse,
    with_traction,
)
from .layouts import CONTACT_ROW, RECORD, WHEEL_STATE
from .state import (
    ENGINE,
    MARGINS_START,
    MODAL_STATE,
    N_MARGINS,
    SUMMARY,
    Extremes,
    Member,
    ModalStrides,
    StepContact,
    Wheel,
    modal_slot,
)
from .track import MODE_COEF, coefficient_slot, mode_shape_ti, quadratic_form_ti

# ---------------------------------------------------------------- stages


@ti.func
def static_start(
    p: Member, m: ti.i32, e: ti.i32, shape, track: ti.template(), modal: ti.template(), strides: ModalStrides
) -> ti.f64:
    """The truncated modes' static equilibrium under P0 at the contact point, written into ``modal`` (twin:
    ModalBasis.start_state); returns the rail deflection (m) under P0, the modes' plus the residual's."""
    phi, coef, residual = ti.static(track.mode_shapes, track.step_coefficients, track.residual_blocks)
    p0 = p.static_load
    n_modes = coef.shape[0] // MODE_COEF.count
    w_rail = 0.0
    for j in range(n_modes):
        pr, pi_ = mode_shape_ti(phi, e, n_modes, j, shape)
        c = coefficient_slot(j)
        z = modal_slot(strides, m, j)
        eta_r = (pr * coef[c + MODE_COEF.static_re] - pi_ * coef[c + MODE_COEF.static_im]) * p0
        eta_i = (pr * coef[c + MODE_COEF.static_im] + pi_ * coef[c + MODE_COEF.static_re]) * p0
        w_rail += coef[c + MODE_COEF.weight] * (pr * eta_r - pi_ * eta_i)
        er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
        dr, di = coef[c + MODE_COEF.start_re], coef[c + MODE_COEF.start_im]
        modal[z + MODAL_STATE.zeta_re * strides.column] = er * eta_r - ei * eta_i + (dr * pr - di * pi_) * p0
        modal[z + MODAL_STATE.zeta_im * strides.column] = er * eta_i + ei * eta_r + (dr * pi_ + di * pr) * p0
    return w_rail + quadratic_form_ti(residual, e, shape) * p0


@ti.func
def static_approach(
    p: Member, row, x_contact: ti.f64, rows: ti.template(), tables: ti.template(), switch: ti.template()
) -> ti.f64:
    """The approach (m) at which the contact carries P0: Hertz's (P0 / C_H)^(2/3) less the envelope height;
    non-Hertzian, the equivalent ellipse's, by Newton from Hertz's (reference: _Ellipse.static_approach)."""
    engine, transverse = ti.static(tables.engine_scalars, tables.transverse_heights)
    approach = (p.static_load / row[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - row[CONTACT_ROW.zc_m]
    if ti.static(switch.non_hertzian):
        profile = profile_row(p.row, engine)
        a_guess = row[CONTACT_ROW.a_unit_m] * p.static_load ** (1.0 / 3.0)
        for iteration in range(4):
            patch = optimal_patch_ti(
                transverse,
                rows,
                profile,
                approach,
                p.x_start,
                p.wheel_radius,
                rows[profile.r, CONTACT_ROW.curvature_b_1_m, 0],
                engine[ENGINE.contact_modulus_pa],
                a_guess,
                x_contact,
            )
            if patch.stiffness > 0.0:
                approach += (p.static_load - patch.force) / patch.stiffness
            a_guess = patch.a
    return approach


@ti.func
def start(
    p: Member,
    m: ti.i32,
    rows: ti.template(),
    track: ti.template(),
    out: ti.template(),
    tables: ti.template(),
    strides: ModalStrides,
    from_state: ti.i32,
    switch: ti.template(),
) -> Wheel:
    """The member's state at its first step: the static start under P0 at the contact point, at the starting
    creepage, or the state carried in ``out``'s wheel and modal state (a shared run-in)."""
    state, modal, engine = ti.static(out.wheel_state, out.modal_state, tables.engine_scalars)
    wheel = Wheel(
        z=state[m, WHEEL_STATE.wheel_displacement_m],
        vz=state[m, WHEEL_STATE.wheel_velocity_m_s],
        force=state[m, WHEEL_STATE.normal_force_n],
        omega=state[m, WHEEL_STATE.omega_rad_s],
        creepage=state[m, WHEEL_STATE.creepage],
        rail=state[m, WHEEL_STATE.rail_deflection_m],
    )
    if from_state == 0:
        row, x_contact, e, shape = contact_at(rows, p.row, engine, p.x_start, track.residual_blocks.shape[0])
        w_rail = static_start(p, m, e, shape, track, modal, strides)
        approach = static_approach(p, row, x_contact, rows, tables, switch)
        wheel = Wheel(
            z=w_rail + approach, vz=0.0, force=p.static_load, omega=p.omega0, creepage=p.creepage0, rail=w_rail
        )
    return wheel


@ti.func
def rotate(wheel: Wheel, p: Member, contact: StepContact, dt: ti.f64) -> ti.f64:
    """The wheel's angular velocity after the explicit rotational step (wheel_contact.rotate_wheel), under the
    creep force at the step's start (the last step's contact)."""
    return wheel_contact.rotate_wheel_ti(
        wheel.omega,
        p.tractive_torque,
        p.power,
        p.traction_mode,
        contact.creep_force,
        p.wheel_radius,
        p.wheel_inertia,
        dt,
    )


@ti.func
def no_extremes() -> Extremes:
    """The section's extremes before its first step: every largest value below any, every smallest above."""
    return Extremes(
        max_normal_force_n=-1.0e300, min_normal_force_n=1.0e300, max_creepage=-1.0e300, min_creepage=1.0e300
    )


@ti.func
def summarise(ext: Extremes, wheel: Wheel, p_peak: ti.f64, two_point: ti.f64, margins, x_contact: ti.f64) -> Extremes:
    """Extremes and counts over the section (twin: wheel_contact.summarise_records), and each plasticity margin's
    largest value, where, and its steps over 1."""
    out = ext
    out.max_normal_force_n = ti.max(ext.max_normal_force_n, wheel.force)
    out.min_normal_force_n = ti.min(ext.min_normal_force_n, wheel.force)
    out.max_creepage = ti.max(ext.max_creepage, wheel.creepage)
    out.min_creepage = ti.min(ext.min_creepage, wheel.creepage)
    out.max_p0_pa = ti.max(ext.max_p0_pa, p_peak)
    out.steps = ext.steps + 1.0
    if wheel.force <= 0.0:
        out.loss_of_contact_steps = ext.loss_of_contact_steps + 1.0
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
def plasticity(
    p_peak: ti.f64, q_over_n: ti.f64, a_over_b: ti.f64, hardness_hv: ti.f64, mu: ti.f64, tables: ti.template()
):
    """p0 over the surface, first-yield and shakedown limits at the mean law and at mean - 1 standard error
    (twin: physics.plasticity.plastic_margins), in PLASTIC_MARGINS order. The tables that share an abscissa
    share its search."""
    first_table, surface_table, engine = ti.static(tables.first_yield, tables.surface_yield, tables.engine_scalars)
    shakedown_table, aspect_table = ti.static(tables.shakedown, tables.aspect)
    i, j, wi, wj = rolling_cell_ti(
        first_table.shape[0], first_table.shape[1], mu, q_over_n, engine[ENGINE.limit_mu_max]
    )
    n_aspect = aspect_table.shape[1]
    k = search_ti(aspect_table, 0, n_aspect, a_over_b)
    surface = bilinear_ti(surface_table, i, j, wi, wj) * interp_at_ti(aspect_table, 0, 3, n_aspect, a_over_b, k)
    first = bilinear_ti(first_table, i, j, wi, wj) * interp_at_ti(aspect_table, 0, 1, n_aspect, a_over_b, k)
    traction = ti.abs(q_over_n)
    n_traction = shakedown_table.shape[1]
    t = search_ti(shakedown_table, 0, n_traction, traction)
    shakedown = ti.min(
        interp_at_ti(shakedown_table, 0, 1, n_traction, traction, t),
        interp_at_ti(shakedown_table, 0, 2, n_traction, traction, t),
    )
    shakedown = shakedown * interp_at_ti(aspect_table, 0, 2, n_aspect, a_over_b, k)
    y = engine[ENGINE.yield_intercept_pa] + engine[ENGINE.yield_slope_pa_per_hv] * hardness_hv
    mean, low = y / SQRT3, (y - engine[ENGINE.yield_standard_error_pa]) / SQRT3
    return ti.Vector(
        [
            p_peak / (surface * mean),
            p_peak / (surface * low),
            p_peak / (first * mean),
            p_peak / (first * low),
            p_peak / (shakedown * mean),
            p_peak / (shakedown * low),
        ]
    )


@ti.func
def wear(
    wear_rows: ti.template(),
    m: ti.i32,
    patch: SlipPatch,
    p: Member,
    tables: ti.template(),
    section: ti.template(),
    modes: ti.template(),
    switch: ti.template(),
):
    """The slip zone's worn volume, sub-interval by sub-interval (wear.step_wear_volumes), each deposited over
    the stretch it swept (wear.deposit), into member m's row of the flat wear table (``section``: the launch's
    SectionRows); with
    ``switch.resolved_pressure``, under the pressure resolved on the profile (the wear fit's ``modes``), on the
    patch whose ends they move."""
    engine, law = ti.static(tables.engine_scalars, tables.wear_law)
    hardness, scale = ti.static(section.hardness_rows, section.wear_scale_rows)
    n_sec = section.section_points
    resolved = ti.static(switch.resolved_pressure)
    speed, mu, variant = p.speed, p.friction_coefficient, p.variant
    dt = engine[ENGINE.dt_s]
    x0 = engine[ENGINE.section_start_m]
    dx = engine[ENGINE.row_dx_m]
    d_arc, d_cube = slip_zone_steps_ti()
    modes_p0, modes_a, offset = patch.p0_pa, patch.a_m, 0.0
    if ti.static(resolved):
        patch, offset = edge_corrected_patch_ti(patch, modes)
    x_lo = slip_zone_edge_ti(patch, 0)
    for q in range(WEAR_SUBINTERVALS):
        x_hi = slip_zone_edge_ti(patch, q + 1)
        mid = 0.5 * (x_hi + x_lo)
        mass = subinterval_mass_ti(patch, d_arc[q], d_cube[q])
        ratio = 1.0
        if ti.static(resolved):
            ratio = resolved_ratio_ti(modes, modes_p0, mid + offset, modes_a)
            mass *= ratio
        position, volume = subinterval_wear_ti(
            patch,
            mass,
            mid,
            ratio,
            speed,
            dt,
            mu,
            hardness,
            scale,
            variant * n_sec,
            n_sec,
            x0,
            dx,
            law,
            switch.frictional_work,
            switch.at_contact_point,
            switch.scaled,
        )
        deposit_ti(wear_rows, m * n_sec, n_sec, x0, dx, position, volume, speed * dt)
        x_lo = x_hi


@ti.func
def step_flags(wheel: Wheel, contact: StepContact) -> ti.f64:
    """A record's flags (layouts.FLAG_*): loss of contact, two-point contact."""
    flags = 0.0
    if wheel.force <= 0.0:
        flags += layouts.FLAG_LOSS_OF_CONTACT
    if contact.two_point > 0.5:
        flags += layouts.FLAG_TWO_POINT
    return flags


@ti.func
def write_record(
    records: ti.template(), m: ti.i32, k: ti.i32, x_wheel: ti.f64, wheel: Wheel, contact: StepContact, flags: ti.f64
):
    if k < records.shape[1]:
        records[m, k, RECORD.x_wheel_m] = x_wheel
        records[m, k, RECORD.x_contact_m] = contact.x_contact
        records[m, k, RECORD.normal_force_n] = wheel.force
        records[m, k, RECORD.creepage] = wheel.creepage
        records[m, k, RECORD.creep_force_n] = contact.creep_force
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
    summary[m, SUMMARY.max_normal_force_n] = ext.max_normal_force_n
    summary[m, SUMMARY.min_normal_force_n] = ext.min_normal_force_n
    summary[m, SUMMARY.loss_of_contact_steps] = ext.loss_of_contact_steps
    summary[m, SUMMARY.two_point_steps] = ext.two_point_steps
    summary[m, SUMMARY.max_creepage] = ext.max_creepage
    summary[m, SUMMARY.min_creepage] = ext.min_creepage
    summary[m, SUMMARY.max_p0_pa] = ext.max_p0_pa
    summary[m, SUMMARY.steps] = ext.steps
    for k in ti.static(range(N_MARGINS)):
        summary[m, MARGINS_START + 3 * k] = ext.margin_max[k]
        summary[m, MARGINS_START + 3 * k + 1] = ext.margin_x[k]
        summary[m, MARGINS_START + 3 * k + 2] = ext.margin_steps[k]


# ---------------------------------------------------------------- the kernel


@ti.func
def start_contact(
    p: Member, wheel: Wheel, rows: ti.template(), engine: ti.template(), x_wheel: ti.f64, switch: ti.template()
) -> StepContact:
    """The contact the first step starts from: the Hertz patch of the row at the wheel position under the
    starting force (its creep force drives the first rotational step)."""
    row = section_grid.row_values_ti(rows, p.row, engine[ENGINE.row_x0_m], engine[ENGINE.row_dx_m], x_wheel)
    contact = hertz_patch(row, wheel.force, p.friction_coefficient, x_wheel + row[CONTACT_ROW.shift_m])
    return with_traction(contact, wheel, p, x_wheel, switch)


@ti.func
def wheel_rail_step(
    wheel: Wheel,
    w_free: ti.f64,
    p: Member,
    x_wheel: ti.f64,
    rows: ti.template(),
    track: ti.template(),
    tables: ti.template(),
    switch: ti.template(),
):
    """One time step of the wheel on the track: the contact row and track element at the wheel position, the
    implicit contact solve against the modes' free response there (``w_free``, m), and the patch that carries its
    force; then a driven wheel's creepage from its rotation, and the step's traction."""
    engine = ti.static(tables.engine_scalars)
    dt = engine[ENGINE.dt_s]
    row, x_contact, e, shape = contact_at(rows, p.row, engine, x_wheel, track.residual_blocks.shape[0])
    g = quadratic_form_ti(track.compliance_blocks, e, shape)
    out = wheel
    contact = StepContact()
    if ti.static(switch.non_hertzian):
        a_guess = row[CONTACT_ROW.a_unit_m] * ti.max(wheel.force, 1e-3 * p.static_load) ** (1.0 / 3.0)
        out, patch = solve_contact_ellipse(wheel, p, w_free, g, x_wheel, a_guess, x_contact, rows, tables)
        contact = ellipse_patch(patch, row, p, x_contact, rows, tables)
    else:
        out = solve_contact(
            wheel, p.static_load, p.wheel_mass, w_free, g, row[CONTACT_ROW.zc_m], row[CONTACT_ROW.hertz_constant], dt
        )
        contact = hertz_patch(row, out.force, p.friction_coefficient, x_contact)
    if p.driven:
        out.creepage = (p.wheel_radius * out.omega - p.speed) / p.speed
    return out, with_traction(contact, out, p, x_wheel, switch)


@ti.func
def section_stage(
    ext: Extremes,
    wheel: Wheel,
    contact: StepContact,
    p: Member,
    tables: ti.template(),
    section: ti.template(),
    switch: ti.template(),
) -> Extremes:
    """A step over the wear section: the plasticity margins at the local hardness (with the wear on), then
    the section's extremes."""
    margins = ti.Vector([0.0] * N_MARGINS)
    if section.wear_on != 0:
        if wheel.force > 0.0:
            engine = ti.static(tables.engine_scalars)
            n_sec = section.section_points
            h_here = grid_value_ti(
                section.hardness_rows,
                p.variant * n_sec,
                n_sec,
                engine[ENGINE.section_start_m],
                engine[ENGINE.row_dx_m],
                contact.x_contact,
            )
            margins = plasticity(
                contact.p_peak,
                contact.creep_force / wheel.force,
                contact.a / contact.b,
                h_here,
                p.friction_coefficient,
                tables,
            )
    return summarise(ext, wheel, contact.p_peak, contact.two_point, margins, contact.x_contact)


@ti.func
def wear_stage(
    wear_rows: ti.template(),
    m: ti.i32,
    wheel: Wheel,
    contact: StepContact,
    p: Member,
    x_wheel: ti.f64,
    tables: ti.template(),
    section: ti.template(),
    modes: ti.template(),
    switch: ti.template(),
):
    """Wear from the wear start on, where the patch slips, at the step's deposit point; with
    ``switch.resolved_pressure``, under the pressure resolved on the profile and on the patch whose ends the wear
    fit's ``modes`` move (wear)."""
    engine = ti.static(tables.engine_scalars)
    xi = ti.abs(wheel.creepage)
    if x_wheel >= engine[ENGINE.wear_start_m] and wheel.force > 0.0 and xi > 0.0:
        k_slip = slip_gradient_ti(
            contact.p_ellipse,
            contact.a,
            p.friction_coefficient,
            engine[ENGINE.shear_modulus_pa],
            engine[ENGINE.poisson_ratio],
            contact.cx,
        )
        patch = SlipPatch(
            place_x_m=contact.x_deposit, p0_pa=contact.p_ellipse, a_m=contact.a, creepage=xi, slip_gradient_1_m=k_slip
        )
        wear(wear_rows, m, patch, p, tables, section, modes, switch)
