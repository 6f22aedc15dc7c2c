"""The vehicle of several wheels on one rail, as ``ti.func`` stages beside their NumPy twins in
:mod:`diffwear_ti.engine.bogie_reference`: independent wheels (each on its constant P0, advanced exactly for a
force linear over the step, the single wheel's solve_contact) or half a bogie frame on primary springs (the
wheels' and the frame's K + 2 degrees of freedom by Newmark's average acceleration, FramedWheels). Each gives,
before the contact solve, the wheels' displacements without the step's contact forces and their compliance, and
after it, the vehicle advanced under the forces."""

import functools

import numpy as np
import taichi as ti

from .bogie_vehicle import BogieFrame, FramedWheels, lever_arms_m
from .layouts import MEMBER
from .state import Member


def vehicle_matrices(member, axles, dt_s):
    """One member's row of the framed vehicle's Newmark matrices: K_eff^-1 (n x n, n = axles + 2), the mass
    diagonal (n) and the damping matrix (n x n), flat (FramedWheels' own)."""
    frame = BogieFrame(
        frame_mass_kg=member[MEMBER.frame_mass_kg],
        pitch_inertia_kg_m2=member[MEMBER.frame_pitch_inertia_kg_m2],
        primary_stiffness_n_m=member[MEMBER.primary_stiffness_n_m],
        primary_damping_n_s_m=member[MEMBER.primary_damping_n_s_m],
    )
    offsets = member[MEMBER.axle_spacing_m] * np.arange(axles)
    wheels = FramedWheels(
        np.zeros(axles), member[MEMBER.wheel_mass_kg], member[MEMBER.static_load_n], frame, lever_arms_m(offsets), dt_s
    )
    return np.concatenate([wheels.k_eff_inv.ravel(), np.diag(wheels.M), wheels.C.ravel()])


@functools.cache
def frame_state_type(k: int):
    """The framed vehicle's Newmark state (q, v, a over the K wheels, the bounce and the pitch, from the start)
    and the wheels' start displacements z0."""
    n = ti.types.vector(k + 2, ti.f64)
    return ti.types.struct(q=n, v=n, a=n, z0=ti.types.vector(k, ti.f64))


FRAMES = {k: frame_state_type(k) for k in (2, 3)}

MAX_AXLES = 3
"""The most wheels of one member on one rail (a Co-Co bogie's three axles)."""
FRAME_STATE_COLUMNS = 3 * (MAX_AXLES + 2) + MAX_AXLES
"""A framed member's carried state, one row: q, v and a over the wheels, the bounce and the pitch (each
MAX_AXLES + 2 long, the unused left 0), then the wheels' start displacements z0."""
Q_START, V_START, A_START, Z0_START = 0, MAX_AXLES + 2, 2 * (MAX_AXLES + 2), 3 * (MAX_AXLES + 2)


def level_frame_state(frame_state, level_m):
    """A carried frame state moved to a rail ``level_m`` lower (per member): the wheels' start displacements
    (their springs' ends) follow the wheels, the Newmark state from the start does not."""
    out = np.array(frame_state, dtype=np.float64)
    out[:, Z0_START:] -= np.asarray(level_m)[:, None]
    return out


@ti.func
def load_frame(table: ti.template(), m: ti.i32, frame: ti.template(), k_wheels: ti.template()):
    for i in ti.static(range(k_wheels + 2)):
        frame.q[i] = table[m, Q_START + i]
        frame.v[i] = table[m, V_START + i]
        frame.a[i] = table[m, A_START + i]
    for i in ti.static(range(k_wheels)):
        frame.z0[i] = table[m, Z0_START + i]


@ti.func
def store_frame(table: ti.template(), m: ti.i32, frame: ti.template(), k_wheels: ti.template()):
    for i in ti.static(range(k_wheels + 2)):
        table[m, Q_START + i] = frame.q[i]
        table[m, V_START + i] = frame.v[i]
        table[m, A_START + i] = frame.a[i]
    for i in ti.static(range(k_wheels)):
        table[m, Z0_START + i] = frame.z0[i]


@ti.func
def vehicle_free(
    wheels: ti.template(),
    frame: ti.template(),
    p: Member,
    m: ti.i32,
    members: ti.template(),
    dt: ti.f64,
    switch: ti.template(),
):
    """The wheels' displacements at the step's end without contact forces, their K x K compliance, and (framed)
    the vehicle's free Newmark displacements (FramedWheels.free; IndependentWheels' twin is solve_contact's
    exact step for a force linear over the step)."""
    k_wheels = ti.static(switch.axles)
    n = ti.static(k_wheels + 2)
    table = ti.static(members.vehicle_matrices)
    z_free = ti.Vector.zero(ti.f64, k_wheels)
    compliance = ti.Matrix.zero(ti.f64, k_wheels, k_wheels)
    q_free = ti.Vector.zero(ti.f64, n)
    if ti.static(switch.framed):
        x_mass = (4.0 / (dt * dt)) * frame.q + (4.0 / dt) * frame.v + frame.a
        x_damping = (2.0 / dt) * frame.q + frame.v
        rhs = ti.Vector.zero(ti.f64, n)
        for i in ti.static(range(n)):
            if ti.static(i < k_wheels):
                rhs[i] = p.static_load
            rhs[i] += table[m, n * n + i] * x_mass[i]
            for j in ti.static(range(n)):
                rhs[i] += table[m, n * n + n + n * i + j] * x_damping[j]
        for i in ti.static(range(n)):
            for j in ti.static(range(n)):
                q_free[i] += table[m, n * i + j] * rhs[j]
        for i in ti.static(range(k_wheels)):
            z_free[i] = frame.z0[i] + q_free[i]
            for j in ti.static(range(k_wheels)):
                compliance[i, j] = table[m, n * i + j]
    else:
        p0, m_w = p.static_load, p.wheel_mass
        a_w = (p0 - wheels.force) / m_w
        z_free = wheels.z + dt * wheels.vz + (dt * dt / 3.0) * a_w + (dt * dt / 6.0) * p0 / m_w
        for i in ti.static(range(k_wheels)):
            compliance[i, i] = dt * dt / (6.0 * m_w)
    return z_free, compliance, q_free


@ti.func
def vehicle_advance(
    before: ti.template(),
    after: ti.template(),
    frame: ti.template(),
    z_free,
    q_free,
    p: Member,
    m: ti.i32,
    members: ti.template(),
    dt: ti.f64,
    switch: ti.template(),
):
    """The wheels' displacements and velocities after the step under its contact forces (``after.force``), and
    the frame's state (FramedWheels.advance; independent: solve_contact's)."""
    k_wheels = ti.static(switch.axles)
    n = ti.static(k_wheels + 2)
    table = ti.static(members.vehicle_matrices)
    out, frame_out = after, frame
    forces = after.force
    if ti.static(switch.framed):
        q_new = q_free
        for i in ti.static(range(n)):
            for j in ti.static(range(k_wheels)):
                q_new[i] -= table[m, n * i + j] * forces[j]
        a_new = (4.0 / (dt * dt)) * (q_new - frame.q) - (4.0 / dt) * frame.v - frame.a
        frame_out.v = frame.v + 0.5 * dt * (frame.a + a_new)
        frame_out.q, frame_out.a = q_new, a_new
        for i in ti.static(range(k_wheels)):
            out.z[i] = frame.z0[i] + q_new[i]
            out.vz[i] = frame_out.v[i]
    else:
        p0, m_w = p.static_load, p.wheel_mass
        a_w = (p0 - before.force) / m_w
        out.z = z_free - dt * dt * forces / (6.0 * m_w)
        out.vz = before.vz + 0.5 * dt * (a_w + (p0 - forces) / m_w)
    return out, frame_out
