"""The wheel-rail step and the wheel's rotation: the NumPy references beside their Taichi twins (the contact force
by Newton on the Hertz spring, the explicit rotational step, the implicit wheel-rail step, the records' summary)."""

import numpy as np
import taichi as ti

from .layouts import CONSTANT_POWER, CONSTANT_TORQUE, FLAG_TWO_POINT

CONTACT_NEWTON_ITERATIONS = 60


CONTACT_TOLERANCE = 1e-14


def is_driven(traction_mode) -> bool:
    """Whether the wheel's rotation is integrated (constant torque or power) rather than its creepage fixed."""
    return traction_mode == CONSTANT_TORQUE or traction_mode == CONSTANT_POWER


@ti.func
def is_driven_ti(traction_mode: ti.i32) -> ti.i32:
    return traction_mode == CONSTANT_TORQUE or traction_mode == CONSTANT_POWER


def solve_contact_force(delta_free_m, compliance_m_n, hertz_constant, guess_n):
    """F >= 0 with F = C_H (delta_free - c F)^1.5 (Hertz spring in series with the linear response).

    Safeguarded Newton in the bracket [0, delta_free/c]; F = 0 where delta_free <= 0 (loss of contact).
    The same iteration runs in the Taichi kernel (:func:`solve_contact_force_ti`).
    """
    if delta_free_m <= 0.0:
        return 0.0
    lo, hi = 0.0, delta_free_m / compliance_m_n
    f = min(max(guess_n, lo), hi)
    for _ in range(CONTACT_NEWTON_ITERATIONS):
        d = max(delta_free_m - compliance_m_n * f, 0.0)
        r = f - hertz_constant * d * np.sqrt(d)
        if r > 0.0:
            hi = f
        else:
            lo = f
        slope = 1.0 + 1.5 * hertz_constant * compliance_m_n * np.sqrt(d)
        f_new = f - r / slope
        if f_new <= lo or f_new >= hi:
            f_new = 0.5 * (lo + hi)
        if abs(f_new - f) <= CONTACT_TOLERANCE * (abs(f) + 1.0):
            return f_new
        f = f_new
    return f


@ti.func
def solve_contact_force_ti(delta_free: ti.f64, compliance: ti.f64, hertz_constant: ti.f64, guess: ti.f64) -> ti.f64:
    """Twin of :func:`solve_contact_force` (the same safeguarded Newton, the same tolerance)."""
    result = 0.0
    if delta_free > 0.0:
        lo = 0.0
        hi = delta_free / compliance
        f = ti.min(ti.max(guess, lo), hi)
        result = f
        for _ in range(CONTACT_NEWTON_ITERATIONS):
            d = ti.max(delta_free - compliance * f, 0.0)
            r = f - hertz_constant * d * ti.sqrt(d)
            if r > 0.0:
                hi = f
            else:
                lo = f
            slope = 1.0 + 1.5 * hertz_constant * compliance * ti.sqrt(d)
            f_new = f - r / slope
            if f_new <= lo or f_new >= hi:
                f_new = 0.5 * (lo + hi)
            if ti.abs(f_new - f) <= CONTACT_TOLERANCE * (ti.abs(f) + 1.0):
                result = f_new
                break
            f = f_new
            result = f
    return result


def wheel_rail_step(
    wheel, static_load_n, wheel_mass_kg, free_deflection_m, step_compliance_m_n, zc_m, hertz_constant, dt_s
):
    """One implicit wheel-rail step (the twin of the kernel's solve_contact stage).

    wheel: dict of ``WHEEL_STATE`` names at the step's start. The wheel is advanced exactly for a force
    linear over the step; the rail at the contact point is affine in the step's end force F
    (free deflection + compliance F); F solves the Hertz spring in series with both. Returns the dict at
    the step's end.
    """
    p0, m_w, h = static_load_n, wheel_mass_kg, dt_s
    a_w = (p0 - wheel["normal_force_n"]) / m_w
    z_free = (
        wheel["wheel_displacement_m"] + h * wheel["wheel_velocity_m_s"] + (h * h / 3.0) * a_w + (h * h / 6.0) * p0 / m_w
    )
    total = h * h / (6.0 * m_w) + step_compliance_m_n
    force = solve_contact_force(z_free - free_deflection_m + zc_m, total, hertz_constant, wheel["normal_force_n"])
    out = dict(wheel)
    out["normal_force_n"] = force
    out["wheel_displacement_m"] = z_free - h * h * force / (6.0 * m_w)
    out["wheel_velocity_m_s"] = wheel["wheel_velocity_m_s"] + 0.5 * h * (a_w + (p0 - force) / m_w)
    out["rail_deflection_m"] = free_deflection_m + step_compliance_m_n * force
    return out


def summarise_records(records, section_start_m):
    """The section's extremes and counts from a member's records (twin of the kernel's summarise stage,
    which sees every step; records sampled at every step give the same values)."""
    inside = records["x_wheel_m"] >= section_start_m
    force, creepage, p0 = records["normal_force_n"][inside], records["creepage"][inside], records["p0_pa"][inside]
    flags = records["flags"][inside].astype(int)
    return {
        "max_normal_force_n": force.max(),
        "min_normal_force_n": force.min(),
        "loss_of_contact_steps": float(np.count_nonzero(force <= 0.0)),
        "two_point_steps": float(np.count_nonzero(flags & FLAG_TWO_POINT)),
        "max_creepage": creepage.max(),
        "min_creepage": creepage.min(),
        "max_p0_pa": p0.max(),
        "steps": float(inside.sum()),
    }


def rotate_wheel(omega_rad_s, torque_n_m, power_w, traction_mode, creep_force_n, radius_m, inertia_kg_m2, dt_s):
    """One explicit step of J dw/dt = T - R F_x (T = P/w in the constant-power mode); other modes keep w."""
    if not is_driven(traction_mode):
        return omega_rad_s
    torque = power_w / omega_rad_s if traction_mode == CONSTANT_POWER else torque_n_m
    return omega_rad_s + dt_s * (torque - radius_m * creep_force_n) / inertia_kg_m2


@ti.func
def rotate_wheel_ti(
    omega: ti.f64,
    torque: ti.f64,
    power: ti.f64,
    traction_mode: ti.i32,
    creep_force: ti.f64,
    radius: ti.f64,
    inertia: ti.f64,
    dt: ti.f64,
) -> ti.f64:
    """Twin of :func:`rotate_wheel`."""
    result = omega
    if is_driven_ti(traction_mode):
        t = torque
        if traction_mode == CONSTANT_POWER:
            t = power / omega
        result = omega + dt * (t - radius * creep_force) / inertia
    return result
