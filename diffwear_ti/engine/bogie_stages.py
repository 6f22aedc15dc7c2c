"""The stages of several wheels on one rail (docs/model.md section 2a), as ``ti.func`` each beside its NumPy twin
(in :mod:`diffwear_ti.engine.bogie_vehicle` and :mod:`diffwear_ti.contact.bogie_reference`), and the member's
passage they compose.

A member of ``switch.axles`` = K > 1 wheels (a compile-time count: K = 1 compiles the single wheel's passage of
:mod:`diffwear_ti.engine.kernel`, untouched) runs its K wheels on one rail model: they share the member's modal
state, each has its own contact row, creepage and rotation, and the implicit step solves the K contact forces
together, the K x K compliance being the track's (the modes' reciprocal responses between the contact points,
and each point's residual) plus the wheels' own. The wheels are independent (each on its constant share P0 of
the load); the stages each wheel runs on its own (the section's extremes, the wear, the fatigue, the record)
are the single wheel's, fed the wheel's own state and contact.
"""

import taichi as ti

from .bogie_frame import FRAMES, load_frame, store_frame, vehicle_advance, vehicle_free
from .bogie_modes import bogie_advance_modes, bogie_free_response, residual_cross_ti, wheel_places, wheel_points
from .bogie_state import (
    CONTACTS,
    WHEELS,
    contact_of,
    put_contact,
    put_wheel,
    select_contact,
    select_wheel,
    wheel_driven,
    wheel_of,
)
from .contact_stage import hertz_patch, with_traction
from .fatigue_stage import clear_section_rows, fatigue_stage
from .layouts import CONTACT_ROW, WHEEL_STATE
from .pressure_stage import no_modes
from .stages import (
    no_extremes,
    rotate,
    section_stage,
    start_contact,
    step_flags,
    store,
    store_summary,
    wear_stage,
    write_record,
)
from .state import ENGINE, MODAL_STATE, Extremes, Member, ModalStrides, Wheel, member_of, modal_slot
from .track import MODE_COEF, coefficient_slot, mode_shape_ti, quadratic_form_ti
from .wheel_contact import CONTACT_NEWTON_ITERATIONS, CONTACT_TOLERANCE, solve_contact_force_ti

GAUSS_SEIDEL_SWEEPS = 200
"""Sweeps of the fallback of the K x K Newton (bogie_vehicle._gauss_seidel_forces's count)."""


@ti.func
def bogie_static_start(
    p: Member,
    m: ti.i32,
    places: ti.template(),
    members: ti.template(),
    track: ti.template(),
    modal: ti.template(),
    strides: ModalStrides,
    k_wheels: ti.template(),
):
    """The modes' static equilibrium under P0 at every wheel's contact point (twin: the superposition of
    ModalBasis.start_state), written into ``modal``; returns each wheel's rail deflection (m), modes' plus
    its own point's residual."""
    phi, coef, residual = ti.static(track.mode_shapes, track.step_coefficients, track.residual_blocks)
    p0 = p.static_load
    n_modes = coef.shape[0] // MODE_COEF.count
    n_elements = residual.shape[0]
    w_rail = ti.Vector.zero(ti.f64, k_wheels)
    for j in range(n_modes):
        c = coefficient_slot(j)
        z = modal_slot(strides, m, j)
        pr, pi_ = ti.Vector.zero(ti.f64, k_wheels), ti.Vector.zero(ti.f64, k_wheels)
        eta_r, eta_i, start_r, start_i = 0.0, 0.0, 0.0, 0.0
        dr, di = coef[c + MODE_COEF.start_re], coef[c + MODE_COEF.start_im]
        for k in ti.static(range(k_wheels)):
            _, _, e, shape = places[k]
            pr[k], pi_[k] = mode_shape_ti(phi, e, n_modes, j, shape)
            eta_r += (pr[k] * coef[c + MODE_COEF.static_re] - pi_[k] * coef[c + MODE_COEF.static_im]) * p0
            eta_i += (pr[k] * coef[c + MODE_COEF.static_im] + pi_[k] * coef[c + MODE_COEF.static_re]) * p0
            start_r += (dr * pr[k] - di * pi_[k]) * p0
            start_i += (dr * pi_[k] + di * pr[k]) * p0
        for k in ti.static(range(k_wheels)):
            w_rail[k] += coef[c + MODE_COEF.weight] * (pr[k] * eta_r - pi_[k] * eta_i)
        er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
        modal[z + MODAL_STATE.zeta_re * strides.column] = er * eta_r - ei * eta_i + start_r
        modal[z + MODAL_STATE.zeta_im * strides.column] = er * eta_i + ei * eta_r + start_i
    for a in ti.static(range(k_wheels)):
        _, _, e, shape = places[a]
        w_rail[a] += quadratic_form_ti(residual, e, shape) * p0
        for b in ti.static(range(a + 1, k_wheels)):
            cross = residual_cross_ti(members, e, shape, places[b][2], places[b][3], n_elements) * p0
            w_rail[a] += cross
            w_rail[b] += cross
    return w_rail


@ti.func
def bogie_start(
    p: Member,
    m: ti.i32,
    rows: ti.template(),
    members: ti.template(),
    track: ti.template(),
    out: ti.template(),
    tables: ti.template(),
    strides: ModalStrides,
    from_state: ti.i32,
    k_wheels: ti.template(),
):
    """The K wheels at the first step: the whole bogie's static equilibrium under P0 per wheel, each wheel
    Hertz's approach above the rail under it, a driven wheel at the starting creepage and an undriven one rolling
    free (bogie_reference.BogieReferencePassage.start); or the state carried in ``out`` (a shared run-in)."""
    state, engine = ti.static(out.wheel_state, tables.engine_scalars)
    wheels = WHEELS[k_wheels]()
    for k in ti.static(range(k_wheels)):
        r = m * k_wheels + k
        put_wheel(
            wheels,
            k,
            Wheel(
                z=state[r, WHEEL_STATE.wheel_displacement_m],
                vz=state[r, WHEEL_STATE.wheel_velocity_m_s],
                force=state[r, WHEEL_STATE.normal_force_n],
                omega=state[r, WHEEL_STATE.omega_rad_s],
                creepage=state[r, WHEEL_STATE.creepage],
                rail=state[r, WHEEL_STATE.rail_deflection_m],
            ),
        )
    if from_state == 0:
        places = wheel_places(rows, p, engine, p.x_start, track.residual_blocks.shape[0], k_wheels)
        w_rail = bogie_static_start(p, m, places, members, track, out.modal_state, strides, k_wheels)
        for k in ti.static(range(k_wheels)):
            row = places[k][0]
            approach = (p.static_load / row[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - row[CONTACT_ROW.zc_m]
            omega, creepage = p.speed / p.wheel_radius, 0.0
            if (p.driven_axle_mask >> k) & 1:
                omega, creepage = p.omega0, p.creepage0
            put_wheel(
                wheels,
                k,
                Wheel(
                    z=w_rail[k] + approach, vz=0.0, force=p.static_load, omega=omega, creepage=creepage, rail=w_rail[k]
                ),
            )
    return wheels


@ti.func
def solve_contact_forces_ti(delta_free, compliance, hertz, guess, k_wheels: ti.template()):
    """Twin of bogie_vehicle.solve_contact_forces: the K forces N >= 0 with N_j = C_H,j max(delta_free_j -
    sum_k C_jk N_k, 0)^1.5, by Newton on the K equations, each force kept >= 0; should it not converge, nonlinear
    Gauss-Seidel of each wheel's safeguarded scalar Newton."""
    forces = ti.max(guess, 0.0)
    converged = 0
    for _ in range(CONTACT_NEWTON_ITERATIONS):
        d = ti.max(delta_free - compliance @ forces, 0.0)
        root = ti.sqrt(d)
        residual = forces - hertz * d * root
        jacobian = ti.Matrix.identity(ti.f64, k_wheels)
        for a in ti.static(range(k_wheels)):
            for b in ti.static(range(k_wheels)):
                jacobian[a, b] += 1.5 * hertz[a] * root[a] * compliance[a, b]
        new = ti.max(forces - jacobian.inverse() @ residual, 0.0)
        done = 1
        for a in ti.static(range(k_wheels)):
            if ti.abs(new[a] - forces[a]) > CONTACT_TOLERANCE * (ti.abs(forces[a]) + 1.0):
                done = 0
        forces = new
        if done == 1:
            converged = 1
            break
    if converged == 0:
        for _ in range(GAUSS_SEIDEL_SWEEPS):
            previous = forces
            for a in ti.static(range(k_wheels)):
                others = 0.0
                for b in ti.static(range(k_wheels)):
                    if ti.static(b != a):
                        others += compliance[a, b] * forces[b]
                forces[a] = solve_contact_force_ti(delta_free[a] - others, compliance[a, a], hertz[a], forces[a])
            settled = 1
            for a in ti.static(range(k_wheels)):
                if ti.abs(forces[a] - previous[a]) > 4.0 * CONTACT_TOLERANCE * (ti.abs(previous[a]) + 1.0):
                    settled = 0
            if settled == 1:
                break
    return forces


@ti.func
def bogie_contact_step(
    wheels: ti.template(),
    p: Member,
    x_lead: ti.f64,
    places: ti.template(),
    w_free,
    track_compliance,
    z_free,
    wheel_compliance,
    switch: ti.template(),
):
    """The implicit step of the K wheels on the rail (bogie_reference.BogieReferencePassage.wheel_rail): the K
    forces solved together against the track's step compliance and the wheels' own (bogie_frame.vehicle_free),
    and each wheel's rail deflection, patch, creepage and traction (its displacement: bogie_frame.vehicle_advance)."""
    k_wheels = ti.static(switch.axles)
    compliance = track_compliance + wheel_compliance
    delta_free, hertz = ti.Vector.zero(ti.f64, k_wheels), ti.Vector.zero(ti.f64, k_wheels)
    for k in ti.static(range(k_wheels)):
        row = places[k][0]
        delta_free[k] = z_free[k] - w_free[k] + row[CONTACT_ROW.zc_m]
        hertz[k] = row[CONTACT_ROW.hertz_constant]
    forces = solve_contact_forces_ti(delta_free, compliance, hertz, wheels.force, k_wheels)
    out = wheels
    out.force = forces
    out.rail = w_free + track_compliance @ forces
    contacts = CONTACTS[k_wheels]()
    for k in ti.static(range(k_wheels)):
        row, x_contact = places[k][0], places[k][1]
        if wheel_driven(p, k):
            out.creepage[k] = (p.wheel_radius * out.omega[k] - p.speed) / p.speed
        contact = hertz_patch(row, forces[k], p.friction_coefficient, x_contact)
        put_contact(contacts, k, with_traction(contact, wheel_of(out, k), p, x_lead - k * p.axle_spacing, switch))
    return out, contacts


@ti.func
def wheels_on_the_section(
    ext: Extremes,
    wheels: ti.template(),
    contacts: ti.template(),
    p: Member,
    m: ti.i32,
    x_lead: ti.f64,
    out: ti.template(),
    tables: ti.template(),
    section: ti.template(),
    switch: ti.template(),
) -> Extremes:
    """After a step, each wheel at its own place (``x_lead`` less its offset): the section's extremes, its wear and
    its fatigue; the member's extremes so far."""
    engine = ti.static(tables.engine_scalars)
    for k in range(switch.axles):
        wheel, contact = select_wheel(wheels, k, switch.axles), select_contact(contacts, k, switch.axles)
        x_wheel = x_lead - k * p.axle_spacing
        if x_wheel >= engine[ENGINE.section_start_m]:
            ext = section_stage(ext, wheel, contact, p, tables, section, switch)
        if section.wear_on != 0:
            wear_stage(out.wear_table, m, wheel, contact, p, x_wheel, tables, section, no_modes(), switch)
            if ti.static(switch.fatigue):
                fatigue_stage(out, m, wheel, contact, p, x_wheel, tables, section)
    return ext


@ti.func
def record_wheels(
    wheels: ti.template(),
    contacts: ti.template(),
    p: Member,
    m: ti.i32,
    n: ti.i32,
    x_lead: ti.f64,
    out: ti.template(),
    counts: ti.template(),
    switch: ti.template(),
):
    """After step n, each wheel's record (row m K + k) where the step is a recorded one."""
    if counts.recording != 0:
        if (n + 1) % counts.record_interval == 0:
            for k in range(switch.axles):
                wheel, contact = select_wheel(wheels, k, switch.axles), select_contact(contacts, k, switch.axles)
                x_wheel = x_lead - k * p.axle_spacing
                row = (n + 1) // counts.record_interval
                write_record(
                    out.record_table, m * switch.axles + k, row, x_wheel, wheel, contact, step_flags(wheel, contact)
                )


@ti.func
def bogie_first_step(
    m: ti.i32,
    members: ti.template(),
    rows: ti.template(),
    track: ti.template(),
    out: ti.template(),
    tables: ti.template(),
    section: ti.template(),
    counts: ti.template(),
    strides: ModalStrides,
    switch: ti.template(),
):
    """The passage's first step, where bogie_passage's loop starts: member m's row of the member table, its
    section rows cleared, the wheels and the frame at the bogie's static equilibrium (or as a run-in left them),
    and each wheel's first contact (recorded where the recording is on)."""
    k_wheels = ti.static(switch.axles)
    engine, records = ti.static(tables.engine_scalars, out.record_table)
    dt, record_every = engine[ENGINE.dt_s], counts.record_interval
    p = member_of(members.table, m)
    clear_section_rows(out, m, section, switch)
    wheels = bogie_start(p, m, rows, members, track, out, tables, strides, counts.start_from_state, k_wheels)
    frame = FRAMES[k_wheels]()
    frame.z0 = wheels.z  # the static equilibrium: the springs at their preloads
    if ti.static(switch.framed):
        if counts.start_from_state != 0:
            load_frame(out.frame_state, m, frame, k_wheels)
    x_first = p.x_start + p.first_step * dt * p.speed
    contacts = CONTACTS[k_wheels]()
    for k in ti.static(range(k_wheels)):
        x_wheel = x_first - k * p.axle_spacing
        contact = start_contact(p, wheel_of(wheels, k), rows, engine, x_wheel, switch)
        put_contact(contacts, k, contact)
        if counts.recording != 0:
            if p.first_step % record_every == 0:
                write_record(
                    records, m * k_wheels + k, p.first_step // record_every, x_wheel, wheel_of(wheels, k), contact, 0.0
                )
    return p, wheels, frame, contacts


@ti.func
def bogie_passage(
    m: ti.i32,
    members: ti.template(),
    rows: ti.template(),
    track: ti.template(),
    out: ti.template(),
    tables: ti.template(),
    section: ti.template(),
    counts: ti.template(),
    strides: ModalStrides,
    switch: ti.template(),
):
    """Member m's passage of ``switch.axles`` wheels: each step every driven wheel's rotation; every wheel's
    contact row and track element, the modes' free response at every contact point, the wheels' implicit step
    together, the modes advanced under all the forces (in one pass with the next step's free response); then each
    wheel's section extremes, wear, fatigue and record at its own position (records and carried states in rows
    m K + k)."""
    k_wheels = ti.static(switch.axles)
    engine = ti.static(tables.engine_scalars)
    dt = engine[ENGINE.dt_s]
    p, wheels, frame, contacts = bogie_first_step(
        m, members, rows, track, out, tables, section, counts, strides, switch
    )
    ext = no_extremes()
    n_elements = track.residual_blocks.shape[0]
    first_points = wheel_points(rows, p, engine, p.x_start + (p.first_step + 1) * dt * p.speed, n_elements, k_wheels)
    w_free, compliance = bogie_free_response(out.modal_state, strides, m, members, track, first_points, k_wheels)
    for n in range(p.first_step, p.n_steps):
        for k in ti.static(range(k_wheels)):
            if wheel_driven(p, k):
                wheels.omega[k] = rotate(wheel_of(wheels, k), p, contact_of(contacts, k), dt)
        x_lead = p.x_start + (n + 1) * dt * p.speed
        places = wheel_places(rows, p, engine, x_lead, n_elements, k_wheels)
        z_free, wheel_compliance, q_free = vehicle_free(wheels, frame, p, m, members, dt, switch)
        stepped, contacts = bogie_contact_step(
            wheels, p, x_lead, places, w_free, compliance, z_free, wheel_compliance, switch
        )
        wheels, frame = vehicle_advance(wheels, stepped, frame, z_free, q_free, p, m, members, dt, switch)
        next_points = wheel_points(rows, p, engine, p.x_start + (n + 2) * dt * p.speed, n_elements, k_wheels)
        w_free, compliance = bogie_advance_modes(
            out.modal_state, strides, m, members, track, wheels.force, next_points, k_wheels
        )
        ext = wheels_on_the_section(ext, wheels, contacts, p, m, x_lead, out, tables, section, switch)
        record_wheels(wheels, contacts, p, m, n, x_lead, out, counts, switch)
    for k in ti.static(range(k_wheels)):
        store(out.wheel_state, m * k_wheels + k, wheel_of(wheels, k))
    if ti.static(switch.framed):
        store_frame(out.frame_state, m, frame, k_wheels)
    store_summary(out.summary_table, m, ext)
