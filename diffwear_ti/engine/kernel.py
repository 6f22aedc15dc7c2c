"""The Taichi ensemble engine of the vertical and traction dynamics and the wear (docs/model.md sections 2, 4-6).

One ensemble member per wheel passage, each with its own speed, load, wheel,
torque, traction mode, friction and contact row. The outermost (parallel) loop
runs over members and each member's whole time loop runs inside one kernel
launch, as a sequence of named stages, each a ``ti.func`` beside its NumPy
twin:

    start           static equilibrium, or the state carried from a shared run-in
    rotate          the explicit rotational step of a driven wheel (wheel_contact.rotate_wheel)
    contact_at      the contact row at the wheel position (section_grid.row_values)
    free_response   the rail deflection the modes give without the step's force (ModalBasis.free_deflection)
    solve_contact   the implicit wheel-rail step (wheel_contact.wheel_rail_step); with contact.model
                    'non_hertzian', solve_contact_ellipse (physics.equivalent_ellipse.contact_force)
    advance_modes   the modal state after the step (ModalBasis.advance)
    summarise       the section's extremes and flags (wheel_contact.summarise_records)
    plasticity      p0 over the surface, first-yield and shakedown limits (physics.plasticity.plastic_margins)
    wear            the slip zone's worn volumes (physics.wear.step_wear_volumes)
    deposit         spread over the stretch each swept (physics.wear.deposit)
    fatigue         with fatigue.enabled, the T-gamma damage and surface fatigue index where the wear lands
                    (fatigue_stage; physics.fatigue)
    resolve         with contact.pressure 'resolved', the pressure change the relief under the patch gives and
                    its peak (pressure_stage; physics.resolved_pressure), which plasticity and wear then use

The kernel's time loop reads as three steps that compose them: wheel_rail_step
(contact_at, free_response, solve_contact, advance_modes and the patch the
force gives), section_stage (plasticity, summarise) and wear_stage (wear,
deposit); the NumPy reference of a whole passage's dynamics is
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

from .fatigue_stage import clear_section_rows, fatigue_stage
from .pressure_stage import pressure_step
from .stages import (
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
    Extremes,
    KernelState,
    LaunchCounts,
    MemberTables,
    ModelTables,
    TrackTables,
    member_of,
    modal_strides_ti,
)
from .track import MODE_COEF


@ti.kernel
def integrate(members: MemberTables, rows: ti.types.ndarray(dtype=ti.f64, ndim=3), track: TrackTables,
              out: KernelState, tables: ModelTables, counts: LaunchCounts, switch: ti.template()):
    """Every member's passage, the time loop inside (the bundles are declared in :mod:`diffwear_ti.engine.state`;
    ``switch`` is a :class:`~diffwear_ti.engine.state.KernelSwitches`, one compiled kernel per value)."""
    member_table, order, bins = ti.static(members.table, members.thread_order, members.thread_bins)
    phi, coef = ti.static(track.mode_shapes, track.step_coefficients)
    residual, compliance = ti.static(track.residual_blocks, track.compliance_blocks)
    modal, state, records = ti.static(out.modal_state, out.wheel_state, out.record_table)
    summary, wear_rows, damage, fi = ti.static(out.summary_table, out.wear_table, out.damage_table, out.fi_surface_table)
    engine, law = ti.static(tables.engine_scalars, tables.wear_law)
    hardness, wear_scale = ti.static(tables.hardness_rows, tables.wear_scale_rows)
    first_table, surface_table = ti.static(tables.first_yield, tables.surface_yield)
    shakedown_table, aspect_table = ti.static(tables.shakedown, tables.aspect)
    transverse, kalker_short, kalker_long, pressure_tables = ti.static(
        tables.transverse_heights, tables.kalker_short_table, tables.kalker_long_table,
        (tables.pressure_operator, tables.wear_operator))
    n_sec, stride, record_every, from_state = (counts.section_points, counts.member_stride, counts.record_interval,
                                               counts.start_from_state)
    recording, wear_on, non_hertzian = ti.static(switch.recording, switch.wear_on, switch.non_hertzian)
    dt = engine[ENGINE.dt_s]
    strides = modal_strides_ti(modal, coef.shape[0] // MODE_COEF.count, switch.member_fastest)
    for slot in range((bins.shape[0] - 1) * stride):
        if slot % stride == 0:
            thread_bin = slot // stride
            for q in range(bins[thread_bin], bins[thread_bin + 1]):
                m = order[q]
                p = member_of(member_table, m)
                clear_section_rows(wear_rows, damage, fi, m, n_sec, wear_on, switch.fatigue_on)
                wheel = start(p, m, rows, phi, coef, residual, modal, strides, state, engine, transverse,
                              from_state, non_hertzian)
                x_first = p.x_start + p.first_step * dt * p.speed
                contact = start_contact(p, wheel, rows, engine, x_first)
                if ti.static(recording):
                    if p.first_step % record_every == 0:
                        write_record(records, m, p.first_step // record_every, x_first, wheel, contact,
                                     p.friction_coefficient, 0.0)
                ext = Extremes(max_n=-1.0e300, min_n=1.0e300, max_xi=-1.0e300, min_xi=1.0e300)
                for n in range(p.first_step, p.n_steps):
                    if p.driven:
                        wheel.omega = rotate(wheel, p, contact.saturation, dt)
                    x_wheel = p.x_start + (n + 1) * dt * p.speed
                    wheel, contact = wheel_rail_step(wheel, p, m, x_wheel, rows, phi, coef, residual, compliance,
                                                     modal, strides, engine, transverse, kalker_short, kalker_long,
                                                     non_hertzian)
                    contact, modes = pressure_step(contact, p, x_wheel, rows, engine, pressure_tables, switch)
                    if x_wheel >= engine[ENGINE.section_start_m]:
                        ext = section_stage(ext, wheel, contact, p, hardness, n_sec, first_table, surface_table,
                                            shakedown_table, aspect_table, engine, wear_on)
                    if ti.static(wear_on):
                        wear_stage(wear_rows, m, wheel, contact, p, x_wheel, hardness, wear_scale, n_sec, law,
                                   engine, switch.frictional_work, switch.at_contact_point, switch.shift_on,
                                   switch.scaled, modes, switch.resolved_pressure)
                    if ti.static(switch.fatigue_on):
                        fatigue_stage(damage, fi, m, wheel, contact, p, x_wheel, hardness, n_sec, engine, switch)
                    if ti.static(recording):
                        if (n + 1) % record_every == 0:
                            write_record(records, m, (n + 1) // record_every, x_wheel, wheel, contact,
                                         p.friction_coefficient, step_flags(wheel, contact))
                store(state, m, wheel)
                store_summary(summary, m, ext)


@ti.kernel
def sum_wear_rows(wear: ti.types.ndarray(dtype=ti.f64, ndim=1), member_index: ti.types.ndarray(dtype=ti.i32, ndim=2),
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
