"""The kernel's rolling contact fatigue stage (``fatigue.enabled``; docs/model.md section 8a): per step from the
wear start on, the T-gamma damage of one axle passage and Ekberg's surface fatigue index at each of the yield laws
(the mean, and the mean less one standard error: physics.plasticity.YIELD_LAWS), placed on the member's rows of
the section grid where the step's contact centre passes, as the wear is. A member has a damage row and one
fatigue-index row per law (FI_ROWS), side by side."""

import taichi as ti

from ..physics.fatigue import fi_surface_ti, tgamma_damage_per_axle_ti
from ..physics.geometry import grid_value_ti
from ..physics.plasticity import YIELD_LAWS, shear_yield_ti
from ..physics.wear import deposit_ti
from .state import ENGINE, Member, StepContact, Wheel

NOT_REACHED = -1.0e300
"""A fatigue index row's value at the points no contact centre passed (below any index)."""
FI_ROWS = len(YIELD_LAWS)
"""Fatigue-index rows per member: one per yield law, in YIELD_LAWS order."""


@ti.func
def clear_section_rows(out: ti.template(), m: ti.i32, section: ti.template(), switch: ti.template()):
    """Member m's rows of the section grid in ``out`` (the kernel's state) before its passage, where the launch
    wears the section (``section``: the launch's SectionRows): no wear, no damage, no fatigue index reached (the
    rows exist only where the launch wears, the fatigue's only with the fatigue on too)."""
    wear_rows, damage_rows, fi_rows = ti.static(out.wear_table, out.damage_table, out.fi_surface_table)
    n_sec = section.section_points
    if section.wear_on != 0:
        for j in range(n_sec):
            wear_rows[m * n_sec + j] = 0.0
        if ti.static(switch.fatigue):
            for j in range(n_sec):
                damage_rows[m * n_sec + j] = 0.0
            for j in range(FI_ROWS * n_sec):
                fi_rows[m * FI_ROWS * n_sec + j] = NOT_REACHED


@ti.func
def raise_over_stretch_ti(
    rows: ti.template(),
    row_start: ti.i32,
    n: ti.i32,
    x0: ti.f64,
    dx: ti.f64,
    position: ti.f64,
    travel: ti.f64,
    value: ti.f64,
):
    """Each point deposit_ti spreads a volume swept over [position - travel, position] on raised to ``value``
    (the largest value of a passage at every point it crossed)."""
    t_lo, t_hi = (position - travel - x0) / dx, (position - x0) / dx
    j_lo = ti.max(ti.cast(ti.floor(t_lo), ti.i32), 0)
    j_hi = ti.min(ti.cast(ti.floor(t_hi), ti.i32) + 1, n - 1)
    for j in range(j_lo, j_hi + 1):
        rows[row_start + j] = ti.max(rows[row_start + j], value)


@ti.func
def fatigue_stage(
    out: ti.template(),
    m: ti.i32,
    wheel: Wheel,
    contact: StepContact,
    p: Member,
    x_wheel: ti.f64,
    tables: ti.template(),
    section: ti.template(),
):
    """One step's damage and fatigue index into ``out``'s rows (the kernel's state), where the step's wear lands
    (contact.x_deposit), at the hardness of the launch's ``section`` rows. The damage d(T gamma) of the step's
    creep force T and creepage gamma is deposited as a
    uniform quantity over the stretch the centre swept, volume d V dt: a rail point gets the damage of one
    passage over it (deposit_ti's hats sum to 1 over a passage)."""
    damage_rows, fi_rows = ti.static(out.damage_table, out.fi_surface_table)
    engine, hardness = ti.static(tables.engine_scalars, section.hardness_rows)
    n_sec = section.section_points
    if x_wheel >= engine[ENGINE.wear_start_m] and wheel.force > 0.0:
        x_place = contact.x_deposit
        x0, dx = engine[ENGINE.section_start_m], engine[ENGINE.row_dx_m]
        travel = p.speed * engine[ENGINE.dt_s]
        row = m * n_sec
        traction = contact.creep_force
        damage = tgamma_damage_per_axle_ti(
            ti.abs(traction * wheel.creepage),
            engine[ENGINE.tgamma_threshold_n],
            engine[ENGINE.tgamma_peak_n],
            engine[ENGINE.tgamma_zero_n],
            engine[ENGINE.peak_damage_per_axle],
        )
        if damage > 0.0:
            deposit_ti(damage_rows, row, n_sec, x0, dx, x_place, damage * travel, travel)
        h_here = grid_value_ti(hardness, p.variant * n_sec, n_sec, x0, dx, contact.x_contact)
        intercept = engine[ENGINE.yield_intercept_pa]
        for law in ti.static(range(FI_ROWS)):  # the mean law, then the one a standard error lower
            k = shear_yield_ti(
                h_here, intercept - law * engine[ENGINE.yield_standard_error_pa], engine[ENGINE.yield_slope_pa_per_hv]
            )
            raise_over_stretch_ti(
                fi_rows,
                (m * FI_ROWS + law) * n_sec,
                n_sec,
                x0,
                dx,
                x_place,
                travel,
                fi_surface_ti(traction, wheel.force, contact.a, contact.b, k),
            )
