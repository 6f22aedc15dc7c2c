"""The Taichi ensemble engine of the vertical and traction dynamics and the wear (docs/model.md sections 2, 4-6).

One ensemble member per wheel passage, each with its own speed, load, wheel,
torque, traction mode, friction and contact row. The outermost (parallel) loop
runs over members and each member's whole time loop runs inside one kernel
launch, as a sequence of named stages, each a ``ti.func`` beside its NumPy
twin, in the order they run:

    start           static equilibrium, or the state carried from a shared run-in, and the contact the first
                    step starts from
    free_response   the rail deflection the modes give at the first step's contact point without its force
                    (ModalBasis.free_deflection; at every later step advance_modes gives it)
    rotate          the explicit rotational step of a driven wheel (wheel_contact.rotate_wheel)
    contact_at      the contact row at the wheel position (section_grid.row_values)
    solve_contact   the implicit wheel-rail step (wheel_contact.wheel_rail_step); with contact.model
                    'non_hertzian', solve_contact_ellipse (physics.equivalent_ellipse.contact_force)
    with_traction   the step's creep force (creep.carter_force) and deposit point, computed once for the
                    stages after it and the next step's rotation
    advance_modes   the modal state after the step (ModalBasis.advance) and, in the same pass over the modes,
                    the next step's free_response (contact_stage.advance_then_free_response)
    resolve         with contact.pressure 'resolved', the pressure change the relief under the patch gives and
                    its peak (pressure_stage; physics.resolved_pressure), which plasticity and wear then use
    plasticity      p0 over the surface, first-yield and shakedown limits (physics.plasticity.plastic_margins)
    summarise       the section's extremes and flags (wheel_contact.summarise_records)
    wear            the slip zone's worn volumes (physics.wear.step_wear_volumes)
    deposit         spread over the stretch each swept (physics.wear.deposit)
    fatigue         with fatigue.enabled, the T-gamma damage and surface fatigue index where the wear lands
                    (fatigue_stage; physics.fatigue)
    write_record    the step's record (layouts.RECORD), every record_interval steps

``integrate`` is the scheduling (the parallel loop's slots and the members' bins); ``member_passage`` is one
member's passage of one wheel (several wheels on one rail, ``switch.axles`` > 1, run
bogie_stages.bogie_passage), whose time loop reads as the steps that compose the stages: wheel_rail_step
(contact_at, solve_contact, the patch the force gives and with_traction), advance_modes, section_stage
(plasticity, summarise) and wear_stage (wear, deposit). The stages take the launch's bundles
(:mod:`diffwear_ti.engine.state`: the track's modes, the model's constant tables and the section's rows, built
once per engine or per launch) and the whole switch set. The NumPy reference of a whole passage's dynamics is
reference.run_reference_passage.

The track is the finite-element model of :mod:`diffwear_ti.engine.track` reduced to
its complex modes below the cut-off, each advanced exactly over a step for a
contact force linear over the step, plus the static compliance of the dropped
modes (residual flexibility). The wheel-rail force is found implicitly at the
end of every step, so the contact spring sets no stability limit. The
rotational equation is explicit (the paper's scheme), its bound checked before
any kernel runs.

Parallel layout. The parallel loop runs over bins of members, each bin's
members in turn (member_rows.thread_bins). On the CPU there is one bin per thread,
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

import taichi as ti

from .bogie_stages import bogie_passage
from .contact_stage import advance_then_free_response, contact_point_at, free_response
from .fatigue_stage import clear_section_rows, fatigue_stage
from .pressure_stage import pressure_step
from .stages import (
    no_extremes,
    rotate,
    section_stage,
    start,
    start_contact,
    step_flags,
    store,
    store_summary,
    wear_stage,
    wheel_rail_step,
    write_record,
)
from .state import (
    ENGINE,
    KernelState,
    LaunchCounts,
    MemberTables,
    ModalStrides,
    ModelTables,
    SectionRows,
    TrackTables,
    member_of,
    modal_strides_ti,
)
from .track import MODE_COEF


@ti.func
def member_passage(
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
    """Member m's whole passage, its time loop stage by stage (the stages' list is the module's docstring)."""
    engine, records = ti.static(tables.engine_scalars, out.record_table)
    dt, record_every = engine[ENGINE.dt_s], counts.record_interval
    p = member_of(members.table, m)
    clear_section_rows(out, m, section, switch)
    wheel = start(p, m, rows, track, out, tables, strides, counts.start_from_state, switch)
    x_first = p.x_start + p.first_step * dt * p.speed
    contact = start_contact(p, wheel, rows, engine, x_first, switch)
    if counts.recording != 0:
        if p.first_step % record_every == 0:
            write_record(records, m, p.first_step // record_every, x_first, wheel, contact, 0.0)
    ext = no_extremes()
    n_elements = track.residual_blocks.shape[0]
    e, shape = contact_point_at(rows, p.row, engine, p.x_start + (p.first_step + 1) * dt * p.speed, n_elements)
    w_free = free_response(out.modal_state, strides, m, track.mode_shapes, track.step_coefficients, e, shape)
    for n in range(p.first_step, p.n_steps):
        if p.driven:
            wheel.omega = rotate(wheel, p, contact, dt)
        x_wheel = p.x_start + (n + 1) * dt * p.speed
        wheel, contact = wheel_rail_step(wheel, w_free, p, x_wheel, rows, track, tables, switch)
        e_next, shape_next = contact_point_at(rows, p.row, engine, p.x_start + (n + 2) * dt * p.speed, n_elements)
        w_free = advance_then_free_response(out.modal_state, strides, m, track, wheel.force, e_next, shape_next)
        contact, modes = pressure_step(contact, p, x_wheel, rows, tables, switch)
        if x_wheel >= engine[ENGINE.section_start_m]:
            ext = section_stage(ext, wheel, contact, p, tables, section, switch)
        if section.wear_on != 0:
            wear_stage(out.wear_table, m, wheel, contact, p, x_wheel, tables, section, modes, switch)
            if ti.static(switch.fatigue):
                fatigue_stage(out, m, wheel, contact, p, x_wheel, tables, section)
        if counts.recording != 0:
            if (n + 1) % record_every == 0:
                write_record(records, m, (n + 1) // record_every, x_wheel, wheel, contact, step_flags(wheel, contact))
    store(out.wheel_state, m, wheel)
    store_summary(out.summary_table, m, ext)


@ti.kernel
def integrate(
    members: MemberTables,
    rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
    track: TrackTables,
    out: KernelState,
    tables: ModelTables,
    section: SectionRows,
    counts: LaunchCounts,
    switch: ti.template(),
):
    """Every member's passage, scheduled: the parallel loop's slots, a bin of members per slot block, each
    member's passage in turn (the bundles are declared in :mod:`diffwear_ti.engine.state`; ``switch`` is a
    :class:`~diffwear_ti.engine.state.KernelSwitches`, one compiled kernel per value)."""
    order, bins = ti.static(members.thread_order, members.thread_bins)
    stride = counts.member_stride
    strides = modal_strides_ti(
        out.modal_state, track.step_coefficients.shape[0] // MODE_COEF.count, switch.member_fastest, switch.axles
    )
    for slot in range((bins.shape[0] - 1) * stride):
        if slot % stride == 0:
            thread_bin = slot // stride
            for q in range(bins[thread_bin], bins[thread_bin + 1]):
                if ti.static(switch.axles == 1):
                    member_passage(order[q], members, rows, track, out, tables, section, counts, strides, switch)
                else:
                    bogie_passage(order[q], members, rows, track, out, tables, section, counts, strides, switch)


@ti.kernel
def sum_wear_rows(
    wear: ti.types.ndarray(dtype=ti.f64, ndim=1),
    member_index: ti.types.ndarray(dtype=ti.i32, ndim=2),
    weight: ti.types.ndarray(dtype=ti.f64, ndim=2),
    total: ti.types.ndarray(dtype=ti.f64, ndim=2),
):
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
