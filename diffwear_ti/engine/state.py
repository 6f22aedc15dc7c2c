"""The kernel's state, declared once for the kernel and the host: the packed tables (member summary, modal state,
engine scalars) and the Taichi structs a member's time loop carries (Wheel, Extremes, Member, StepContact, the
modal strides)."""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..core.layout import Layout
from ..physics.plasticity import PLASTIC_MARGINS
from . import wheel_contact
from .layouts import MEMBER
from .track import NODAL_SHAPE

SUMMARY = Layout(
    "member summary over the wear section",
    [
        ("max_normal_force_n", "N", "largest contact force"),
        ("min_normal_force_n", "N", "smallest contact force"),
        ("loss_of_contact_steps", "-", "steps without contact"),
        ("two_point_steps", "-", "steps flagged two-point"),
        ("max_creepage", "-", "largest creepage"),
        ("min_creepage", "-", "smallest creepage"),
        ("max_p0_pa", "Pa", "largest peak pressure"),
        ("steps", "-", "steps over the section"),
    ]
    + [
        column
        for margin in PLASTIC_MARGINS
        for column in (
            (f"{margin}_max_ratio", "-", f"largest p0 over the {margin} limit for the local hardness"),
            (f"{margin}_x_m", "m", "where it was (model coordinates)"),
            (f"{margin}_steps", "-", f"steps with p0 over the {margin} limit"),
        )
    ],
)


N_MARGINS = len(PLASTIC_MARGINS)


MARGINS_START = SUMMARY.count - 3 * N_MARGINS


MODAL_STATE = Layout(
    "modal state of a member, per mode",
    [
        ("zeta_re", "m s", "Re of the mode's state zeta"),
        ("zeta_im", "m s", "Im"),
        ("shape_re", "-", "Re of the mode's deflection at this step's contact point (kept for the modes' advance)"),
        ("shape_im", "-", "Im"),
    ],
)
"""Of several wheels on one rail, each wheel k > 0 has two columns more after these, its shape's (re, im) at
``shape_column(k)`` (modal_columns)."""


def modal_columns(axles: int = 1) -> int:
    """Columns a mode of the modal table holds for ``axles`` wheels on one rail: ``MODAL_STATE``'s, and the
    shape (re, im) of each wheel after the first (the single wheel's table is ``MODAL_STATE`` as it is)."""
    return MODAL_STATE.count + 2 * (axles - 1)


def shape_column(k):
    """The column of wheel k's shape (re; im the next) in the modal table (modal_columns)."""
    return MODAL_STATE.shape_re + 2 * k


def modal_strides(n_members: int, n_modes: int, member_fastest: bool, axles: int = 1):
    """(member, mode, column) strides of the flat modal table (``MODAL_STATE``, modal_columns) of n_members x
    n_modes.

    Members outermost on a CPU: a member's state is contiguous, in its thread's cache. Members innermost
    on a GPU (``member_fastest``): the threads of a warp run neighbouring members, so their loads of a
    mode's column fall side by side (coalesced). The kernel's twin is :func:`modal_strides_ti`."""
    columns = modal_columns(axles)
    if member_fastest:
        return 1, columns * n_members, n_members
    return n_modes * columns, columns, 1


def modal_index(n_members: int, n_modes: int, member_fastest: bool, axles: int = 1):
    """The flat index of every (member, mode, column) of the modal table (modal_columns)."""
    member, mode, column = modal_strides(n_members, n_modes, member_fastest, axles)
    return (
        np.arange(n_members)[:, None, None] * member
        + np.arange(n_modes)[None, :, None] * mode
        + np.arange(modal_columns(axles))[None, None, :] * column
    )


ENGINE = Layout(
    "engine scalars",
    [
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
        ("tgamma_threshold_n", "N", "T gamma up to which an axle does no RCF damage (fatigue.tgamma_threshold_n)"),
        ("tgamma_peak_n", "N", "T gamma of the largest damage per axle"),
        ("tgamma_zero_n", "N", "T gamma from which an axle does no RCF damage again"),
        ("peak_damage_per_axle", "-", "damage per axle passage at tgamma_peak_n"),
    ],
)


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
    """What ``summarise`` keeps over the section, by the names of its ``SUMMARY`` columns."""

    max_normal_force_n: ti.f64
    min_normal_force_n: ti.f64
    loss_of_contact_steps: ti.f64
    two_point_steps: ti.f64
    max_creepage: ti.f64
    min_creepage: ti.f64
    max_p0_pa: ti.f64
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
    """A ``MEMBER`` row as the start and the time loop read it, in the layout's units: speed m/s, static load N,
    wheel mass kg, friction coefficient -, wheel radius m, wheel inertia kg m^2, tractive torque N m, power W,
    start x m, angular velocity at step 0 rad/s, starting creepage -; the contact row, variant, traction mode,
    first step and step count as indices, ``driven`` 1 for a traction mode that turns the wheel by its torque
    or power; of a bogie, the axle spacing m and the driven wheels' bits (wheel k's is 1 << k)."""

    speed: ti.f64
    static_load: ti.f64
    wheel_mass: ti.f64
    friction_coefficient: ti.f64
    wheel_radius: ti.f64
    wheel_inertia: ti.f64
    tractive_torque: ti.f64
    power: ti.f64
    x_start: ti.f64
    omega0: ti.f64
    creepage0: ti.f64
    row: ti.i32
    variant: ti.i32
    traction_mode: ti.i32
    driven: ti.i32
    first_step: ti.i32
    n_steps: ti.i32
    axle_spacing: ti.f64
    driven_axle_mask: ti.i32


@ti.dataclass
class StepContact:
    """The step's contact as the later stages read it: the patch's semi-axes (m), slip-zone coefficient c_x,
    saturation creepage, peak pressure (Pa; resolved on the profile with contact.pressure 'resolved'), contact
    point (m), two-point flag (1.0 or 0.0), the ellipse's own peak p0 (Pa; its slip zone's), and what the step's
    traction gives once the creepage is known (stages.with_traction): the creep force (N) and the point (m) where
    the step's wear and damage land."""

    a: ti.f64
    b: ti.f64
    cx: ti.f64
    saturation: ti.f64
    p_peak: ti.f64
    x_contact: ti.f64
    two_point: ti.f64
    p_ellipse: ti.f64
    creep_force: ti.f64
    x_deposit: ti.f64


@ti.func
def modal_strides_ti(
    modal: ti.template(), n_modes: ti.i32, member_fastest: ti.template(), axles: ti.template()
) -> ModalStrides:
    """Twin of :func:`modal_strides` for the members the table ``modal`` holds. The layout is a compile-time
    choice: the CPU's strides are then constants in the mode loops."""
    columns = ti.static(modal_columns(axles))
    n_members = modal.shape[0] // (n_modes * columns)
    out = ModalStrides(member=n_modes * columns, mode=columns, column=1)
    if ti.static(member_fastest):
        out = ModalStrides(member=1, mode=columns * n_members, column=n_members)
    return out


@ti.func
def modal_slot(strides: ModalStrides, m: ti.i32, j: ti.i32) -> ti.i64:
    """Where member m's mode j starts in the flat modal table (its columns are ``strides.column`` apart). In 64-bit
    arithmetic: the compiler then folds each column's offset into the load's address, where 32-bit indices are
    sign-extended one by one."""
    return ti.cast(m, ti.i64) * strides.member + ti.cast(j, ti.i64) * strides.mode


@ti.func
def member_of(members: ti.template(), m: ti.i32) -> Member:
    """Member m's row of the ``MEMBER`` table, read once."""
    return Member(
        speed=members[m, MEMBER.speed_m_s],
        static_load=members[m, MEMBER.static_load_n],
        wheel_mass=members[m, MEMBER.wheel_mass_kg],
        friction_coefficient=members[m, MEMBER.friction_coefficient],
        wheel_radius=members[m, MEMBER.wheel_radius_m],
        wheel_inertia=members[m, MEMBER.wheel_inertia_kg_m2],
        tractive_torque=members[m, MEMBER.tractive_torque_n_m],
        power=members[m, MEMBER.power_w],
        x_start=members[m, MEMBER.start_x_m],
        omega0=members[m, MEMBER.omega0_rad_s],
        creepage0=members[m, MEMBER.creepage],
        row=ti.cast(members[m, MEMBER.row], ti.i32),
        variant=ti.cast(members[m, MEMBER.variant], ti.i32),
        traction_mode=ti.cast(members[m, MEMBER.traction_mode], ti.i32),
        driven=wheel_contact.is_driven_ti(ti.cast(members[m, MEMBER.traction_mode], ti.i32)),
        first_step=ti.cast(members[m, MEMBER.first_step], ti.i32),
        n_steps=ti.cast(members[m, MEMBER.n_steps], ti.i32),
        axle_spacing=members[m, MEMBER.axle_spacing_m],
        driven_axle_mask=ti.cast(members[m, MEMBER.driven_axle_mask], ti.i32),
    )


# ---------------------------------------------------------------- the kernel's argument bundles


def ndarray(ndim, dtype=ti.f64):
    return ti.types.ndarray(dtype=dtype, ndim=ndim)


MemberTables = ti.types.argpack(
    table=ndarray(2),
    thread_order=ndarray(1, ti.i32),
    thread_bins=ndarray(1, ti.i32),
    residual_cross=ndarray(2),
    cross_first_offset=ti.i32,
    vehicle_matrices=ndarray(2),
)
"""The members of a launch: the ``MEMBER`` table, and their order and bins over the threads
(member_rows.thread_bins); of several wheels on one rail, the track's residual cross term between their contact
points (TrackModel.residual_cross_blocks from element offset ``cross_first_offset`` on; one zero row else), and
of a framed bogie each member's Newmark matrices (bogie_frame.vehicle_matrices; one zero row else)."""
TrackTables = ti.types.argpack(
    mode_shapes=ti.types.ndarray(dtype=ti.types.vector(NODAL_SHAPE.count, ti.f64), ndim=1),
    step_coefficients=ndarray(1),
    residual_blocks=ndarray(2),
    compliance_blocks=ndarray(2),
)
"""The track's modes: nodal shapes (a track.NODAL_SHAPE vector per node and mode: one index a load of four
values), per-step coefficients (track.MODE_COEF, flat), and per element the residual and the step's compliance
blocks."""
KernelState = ti.types.argpack(
    modal_state=ndarray(1),
    wheel_state=ndarray(2),
    record_table=ndarray(3),
    summary_table=ndarray(2),
    wear_table=ndarray(1),
    damage_table=ndarray(1),
    fi_surface_table=ndarray(1),
    frame_state=ndarray(2),
)
"""What the kernel reads and writes per member: the modal state (MODAL_STATE), the wheel's carried state
(layouts.WHEEL_STATE), the records (layouts.RECORD), the summary (SUMMARY), the wear rows (m per passage) and,
with the fatigue on, the rows of T-gamma damage (- per passage) and of the largest surface fatigue index (-);
of a framed bogie, its vehicle's carried Newmark state (bogie_frame.FRAME_STATE; one zero row else)."""
ModelTables = ti.types.argpack(
    engine_scalars=ndarray(1),
    wear_law=ndarray(1),
    first_yield=ndarray(2),
    surface_yield=ndarray(2),
    shakedown=ndarray(2),
    aspect=ndarray(2),
    transverse_heights=ndarray(2),
    kalker_short_table=ndarray(2),
    kalker_long_table=ndarray(2),
    pressure_operator=ndarray(3),
    wear_operator=ndarray(3),
)
"""The model's constant data, built once per engine: the engine scalars (ENGINE), the wear law row, the plasticity
limit tables, the equivalent ellipse's transverse table, Kalker's tables and the resolved pressure's operator
tables (physics.resolved_pressure: the peak's operator_table of MODES, and the wear's wear_operator_table of
WEAR_ROWS)."""
SectionRows = ti.types.argpack(
    hardness_rows=ndarray(1), wear_scale_rows=ndarray(1), section_points=ti.i32, wear_on=ti.i32
)
"""The launch's variants on the section grid: each variant's hardness (HV) and wear-factor rows, the rows' length
(section grid points), and 1 where the launch wears the section (and, with the fatigue on, damages it)."""
LaunchCounts = ti.types.argpack(member_stride=ti.i32, record_interval=ti.i32, start_from_state=ti.i32, recording=ti.i32)
"""The launch's counts: parallel iterations per bin, steps per record, 1 where the members start from a carried
state, and 1 where the launch records its steps. The wear and the recording are launch values, not compiled
switches: a study's launches, its run-ins and a recorded passage of the same model run one compiled kernel."""


@dataclass(frozen=True)
class KernelSwitches:
    """The kernel's compile-time switches (one compiled kernel per value; the model options' switches come from
    config.options.kernel_switches, by the same names): the modal table's layout, the frictional-work law, wear at
    the contact point, the geometric shift, a wear factor, the non-Hertzian contact, rolling contact fatigue (run
    where the launch wears the section), the pressure resolved on the profile, the axles and the frame. Whether a
    launch wears and records is a launch value (SectionRows.wear_on, LaunchCounts.recording)."""

    member_fastest: bool
    frictional_work: bool
    at_contact_point: bool
    geometric_shift: bool
    scaled: bool
    non_hertzian: bool
    fatigue: bool = False
    resolved_pressure: bool = False
    axles: int = 1
    """the wheels of every member of the launch on one rail: 1 compiles the single wheel's passage"""
    framed: bool = False
    """the launch's bogies on half a frame (bogie_frame), not independent wheels"""
