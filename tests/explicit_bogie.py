"""An independent oracle for the bogie reference: the same finite-element track, wheels and frame integrated by the
explicit central-difference (leapfrog) scheme at a small step, the Hertz forces taken from the displacements.

Nothing is shared with the implicit reference but the matrices and the contact rows: no compliance, no Newmark,
no contact solve. Second order in the step for the stiffness and inertia, first order for the damping (its
velocity lags half a step), so at a step well below the stability limit it is the converged answer.
"""

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded
from scipy.sparse import csr_matrix

from diffwear_ti.engine import bogie_vehicle, section_grid
from diffwear_ti.engine.layouts import CONTACT_ROW, MEMBER


def _banded(matrix):
    rows, cols = np.nonzero(matrix)
    bandwidth = int(np.max(np.abs(rows - cols)))
    ab = np.zeros((bandwidth + 1, matrix.shape[0]))
    for k in range(bandwidth + 1):
        ab[bandwidth - k, k:] = np.diagonal(matrix, k)
    return ab


def stable_step_s(track):
    """2 / omega_max of the track alone (the Hertz springs are far softer than the rail's shortest elements)."""
    from scipy.linalg import eigh

    return 2.0 / np.sqrt(eigh(track.K, track.M, eigvals_only=True)[-1])


def run_explicit_bogie(track, member, row, row_x0_m, row_dx_m, dt_s, offsets_m, frame, n_steps, record_every):
    """Contact force of each wheel (leading first) every ``record_every`` steps, and each wheel's position there.

    The vertical problem only (the creepage does not act on it), from the static equilibrium of the whole bogie."""
    offsets = np.asarray(offsets_m, dtype=np.float64)
    k_wheels = offsets.size
    p0, m_w = member[MEMBER.static_load_n], member[MEMBER.wheel_mass_kg]
    speed = member[MEMBER.speed_m_s]
    arms = bogie_vehicle.lever_arms_m(offsets)
    # the static equilibrium: the track under P0 at every contact point, each Hertz spring at P0
    x_wheels = member[MEMBER.start_x_m] - offsets
    vals = [section_grid.row_values(row, row_x0_m, row_dx_m, x) for x in x_wheels]
    loads = np.stack([track.load_vector(x + val[CONTACT_ROW.shift_m]) for x, val in zip(x_wheels, vals)], axis=1)
    u = np.linalg.solve(track.K, loads @ np.full(k_wheels, p0))
    z0 = loads.T @ u + np.array(
        [(p0 / val[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - val[CONTACT_ROW.zc_m] for val in vals]
    )
    mass_factor = cholesky_banded(_banded(track.M), lower=False)
    stiffness, damping = csr_matrix(track.K), csr_matrix(track.C)
    v_half = np.zeros_like(u)
    dz, dz_v = np.zeros(k_wheels), np.zeros(k_wheels)  # the wheels' displacements from z0, velocities
    frame_q, frame_v = np.zeros(2), np.zeros(2)  # the frame's bounce and pitch, their rates
    forces_out, x_out = [], []
    for n in range(n_steps + 1):
        x_wheels = member[MEMBER.start_x_m] + n * dt_s * speed - offsets
        vals = [section_grid.row_values(row, row_x0_m, row_dx_m, x) for x in x_wheels]
        loads = np.stack([track.load_vector(x + val[CONTACT_ROW.shift_m]) for x, val in zip(x_wheels, vals)], axis=1)
        rail = loads.T @ u
        approach = z0 + dz - rail + np.array([val[CONTACT_ROW.zc_m] for val in vals])
        hertz = np.array([val[CONTACT_ROW.hertz_constant] for val in vals])
        forces = hertz * np.maximum(approach, 0.0) ** 1.5
        if n % record_every == 0:
            forces_out.append(forces)
            x_out.append(x_wheels)
        track_force = loads @ forces - stiffness @ u - damping @ v_half
        v_half = v_half + dt_s * cho_solve_banded((mass_factor, False), track_force)
        u = u + dt_s * v_half
        wheel_force = p0 - forces
        if frame is not None:
            spring = frame.primary_stiffness_n_m * (
                frame_q[0] + arms * frame_q[1] - dz
            ) + frame.primary_damping_n_s_m * (frame_v[0] + arms * frame_v[1] - dz_v)
            wheel_force = wheel_force + spring
            frame_v = frame_v - dt_s * np.array(
                [spring.sum() / frame.frame_mass_kg, (arms * spring).sum() / frame.pitch_inertia_kg_m2]
            )
            frame_q = frame_q + dt_s * frame_v
        dz_v = dz_v + dt_s * wheel_force / m_w
        dz = dz + dt_s * dz_v
    return np.array(forces_out).T, np.array(x_out).T
