"""The pressure resolved on the profile in the time loop (contact.pressure 'resolved', with the non-Hertzian
contact; docs/model.md section 3b).

After the step's patch is found, its pressure change is taken from the rail's relief under it
(physics.resolved_pressure.relief_modes_ti: the relief sampled at the patch's points, the tabulated operator of
its b / a): the peak it gives replaces the ellipse's in the plasticity verdicts, the summary and the records,
and the wear stage scales each slip-zone sub-interval by the resolved pressure over the ellipse's, from the
coarser modes the wear sees (physics.wear.resolved_ratio_ti), on the patch whose ends the same fit moves
(physics.wear.edge_corrected_patch_ti: the slip zone at the trailing end, Carter's strip theory on that patch).
"""

import taichi as ti

from ..physics.resolved_pressure import WEAR_ROWS, relief_modes_ti, resolved_peak_ti
from .contact_stage import profile_row
from .state import ENGINE, Member, StepContact


@ti.func
def no_modes():
    """The pressure change of the ellipse itself, as the wear sees it: none."""
    return ti.Vector([0.0] * WEAR_ROWS)


@ti.func
def resolve_pressure(
    contact: StepContact,
    p: Member,
    x_wheel: ti.f64,
    rows: ti.template(),
    engine: ti.template(),
    operator: ti.template(),
    wear_operator: ti.template(),
):
    """(the contact with its resolved peak, the pressure change's modes as the wear sees them) of the step's
    patch on member p's profile under its wheel at x_wheel: the peak from MODES modes, the wear's fit of
    WEAR_ROWS (physics.resolved_pressure: its bounded modes and its ends' stretch and shift); without contact,
    the contact as it is and no change."""
    out = contact
    wear_modes = no_modes()
    if contact.p_ellipse > 0.0:
        modes, wear_modes = relief_modes_ti(
            operator,
            wear_operator,
            rows,
            profile_row(p.row, engine),
            contact.a,
            contact.b,
            contact.x_contact,
            engine[ENGINE.contact_modulus_pa],
            x_wheel,
            p.wheel_radius,
        )
        out.p_peak = resolved_peak_ti(modes, contact.p_ellipse)
    return out, wear_modes


@ti.func
def pressure_step(
    contact: StepContact, p: Member, x_wheel: ti.f64, rows: ti.template(), tables: ti.template(), switch: ti.template()
):
    """The step's contact and pressure change: resolve_pressure with ``switch.resolved_pressure`` (the launch's
    KernelSwitches; ``tables``: the model's, with the peak's and the wear's operator tables), else the contact as
    it is and no change (compiled out)."""
    out, modes = contact, no_modes()
    if ti.static(switch.resolved_pressure):
        out, modes = resolve_pressure(
            contact, p, x_wheel, rows, tables.engine_scalars, tables.pressure_operator, tables.wear_operator
        )
    return out, modes
