"""The tables the host and the kernels share, each declared once (core.layout.Layout: names in order, units,
packing): a contact row, a member (one passage), a wheel's carried state, a record; the traction modes' codes and
a record's flags."""

from ..config.options import BY_KEY
from ..core.layout import Layout

TRACTION_CODES = {mode: code for code, mode in enumerate(BY_KEY["vehicle.traction_mode"].choices)}
"""The code of each traction mode (vehicle.traction_mode, declared in config.options) in MEMBER.traction_mode."""


CONSTANT_TORQUE, CONSTANT_POWER, CONSTANT_CREEPAGE, FREE_WHEEL = (
    TRACTION_CODES[m] for m in ("constant_torque", "constant_power", "constant_creepage", "free_wheel")
)


CONTACT_ROW = Layout(
    "contact row",
    [
        ("zc_m", "m", "wheel-centre envelope z_c: the irregularity the dynamics sees"),
        ("shift_m", "m", "contact shift S: the contact point lies at X + S"),
        ("hertz_constant", "N/m^1.5", "C_H in N = C_H delta^1.5"),
        ("a_unit_m", "m/N^(1/3)", "semi-axis along the rail per N^(1/3)"),
        ("b_unit_m", "m/N^(1/3)", "semi-axis across the rail per N^(1/3)"),
        ("saturation_unit", "1/N^(1/3)", "Carter saturation creepage per mu N^(1/3) (Kalker-matched)"),
        ("two_point", "-", "1 where the contact point sits on or jumps over rail concave beyond the wheel"),
        ("cx", "-", "slip-zone coefficient c_x of the strip theory"),
        # the channels from here on are read where needed (physics.equivalent_ellipse), not interpolated per step
        ("height_m", "m", "rail height Z at the grid point (contact.model 'non_hertzian')"),
        ("height_integral_m2", "m^2", "integral of Z from the row's first point (exact for the piecewise-linear Z)"),
        ("curvature_b_1_m", "1/m", "B = (1/R_rail,t + 1/R_wheel,t) / 2, half the transverse relative curvature"),
        ("cx_kalker", "-", "1: c_x matched to Kalker's C11; 0: c_x = 1 (Carter)"),
    ],
)


MEMBER = Layout(
    "member parameters",
    [
        ("speed_m_s", "m/s", "running speed V"),
        ("wheel_mass_kg", "kg", "unsprung mass of one wheel"),
        ("static_load_n", "N", "static wheel load P0 (a constant force)"),
        ("wheel_radius_m", "m", "rolling radius R"),
        ("wheel_inertia_kg_m2", "kg m^2", "rotational inertia J"),
        ("tractive_torque_n_m", "N m", "tractive torque T (negative: braking)"),
        ("traction_mode", "-", "one of the traction codes"),
        ("creepage", "-", "starting creepage (fixed in the constant-creepage and free-wheel modes)"),
        ("friction_coefficient", "-", "mu"),
        ("start_x_m", "m", "wheel-centre position at step 0 (model coordinates)"),
        ("n_steps", "-", "the last step of the passage"),
        ("row", "-", "index of the member's contact row"),
        ("omega0_rad_s", "rad/s", "angular velocity at step 0"),
        ("power_w", "W", "traction power of the constant-power mode"),
        ("variant", "-", "index of the member's hardness row"),
        ("first_step", "-", "the first step integrated (0: from static equilibrium; else from the carried state)"),
        ("axles", "-", "wheels of the member on the rail, leading first (a bogie's axles; 1: the single wheel)"),
        ("axle_spacing_m", "m", "distance between neighbouring wheels (start_x_m is the leading wheel's)"),
        ("driven_axle_mask", "-", "bit k set where wheel k runs in the traction mode (the others roll free)"),
        ("framed", "-", "1: the wheels on half a bogie frame (bounce, pitch) on primary springs; 0: independent"),
        ("frame_mass_kg", "kg", "half the bogie frame's mass"),
        ("frame_pitch_inertia_kg_m2", "kg m^2", "half the frame's pitch inertia"),
        ("primary_stiffness_n_m", "N/m", "vertical primary stiffness per wheel"),
        ("primary_damping_n_s_m", "N s/m", "vertical primary damping per wheel"),
    ],
)


WHEEL_STATE = Layout(
    "wheel state",
    [
        ("wheel_displacement_m", "m", "wheel displacement z_w (down positive)"),
        ("wheel_velocity_m_s", "m/s", "wheel velocity"),
        ("normal_force_n", "N", "contact force N"),
        ("omega_rad_s", "rad/s", "angular velocity of the wheel"),
        ("creepage", "-", "longitudinal creepage"),
        ("rail_deflection_m", "m", "rail deflection at the contact point"),
    ],
)


RECORD = Layout(
    "record",
    [
        ("x_wheel_m", "m", "wheel-centre position"),
        ("x_contact_m", "m", "contact-point position X + S"),
        ("normal_force_n", "N", "contact force"),
        ("creepage", "-", "longitudinal creepage"),
        ("creep_force_n", "N", "Carter creep force"),
        ("a_m", "m", "Hertz semi-axis along the rail"),
        ("b_m", "m", "Hertz semi-axis across the rail"),
        ("p0_pa", "Pa", "peak Hertz pressure"),
        ("rail_deflection_m", "m", "rail deflection at the contact point"),
        ("wheel_displacement_m", "m", "wheel displacement"),
        ("omega_rad_s", "rad/s", "angular velocity of the wheel"),
        ("flags", "-", "FLAG_LOSS_OF_CONTACT + FLAG_TWO_POINT"),
    ],
)


FLAG_LOSS_OF_CONTACT = 1


FLAG_TWO_POINT = 2


CPU_MEMBER_STRIDE = 512
"""Iterations of the kernel's parallel loop per bin of members on the CPU: Taichi 1.7 cuts a CPU range-for into
tasks of up to 512 iterations, so each bin owns one task (dynamics)."""
