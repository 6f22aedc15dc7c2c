"""The float64 reference of the dynamics: full finite-element track, Newmark average acceleration.

One passage at a time, in NumPy/SciPy. It is the oracle for the Taichi engine's
tests and for verification, not the engine: the engine integrates truncated
complex modes exactly, this integrates every degree of freedom with Newmark's
trapezoidal rule (unconditionally stable, second order). Contact, traction and
records follow the same conventions (``passage`` module) so the two can be
compared channel by channel.
"""

from __future__ import annotations

import numpy as np

from . import passage as ps
from .passage import CONTACT_ROW, MEMBER, RECORD
from .physics.creep import carter_force
from .track import TrackModel


def _banded_upper(matrix, bandwidth):
    n = matrix.shape[0]
    ab = np.zeros((bandwidth + 1, n))
    for k in range(bandwidth + 1):
        ab[bandwidth - k, k:] = np.diagonal(matrix, k)
    return ab


def _bandwidth(matrix):
    rows, cols = np.nonzero(matrix)
    return int(np.max(np.abs(rows - cols)))


def run_reference_passage(track: TrackModel, member, row, row_x0_m, row_dx_m, dt_s, record_every=1):
    """Integrate one passage; ``member`` is a row of :func:`passage.member_parameters`.

    Returns a dict of arrays, one per record channel (``passage.RECORD``), sampled every
    ``record_every`` steps from step 0.
    """
    from scipy.linalg import cho_solve_banded, cholesky_banded
    from scipy.sparse import csr_matrix

    h = dt_s
    M, C, K = track.M, track.C, track.K
    k_eff = K + (2.0 / h) * C + (4.0 / h**2) * M
    bw = _bandwidth(k_eff)
    factor = cholesky_banded(_banded_upper(k_eff, bw), lower=False)
    Ms, Cs = csr_matrix(M), csr_matrix(C)

    def solve(b):
        return cho_solve_banded((factor, False), b)

    v_speed, m_w, p0 = member[MEMBER.speed_m_s], member[MEMBER.wheel_mass_kg], member[MEMBER.static_load_n]
    radius, inertia, mu = member[MEMBER.wheel_radius_m], member[MEMBER.wheel_inertia_kg_m2], member[MEMBER.friction_coefficient]
    mode = int(member[MEMBER.traction_mode])
    n_steps = int(member[MEMBER.n_steps])
    x_start = member[MEMBER.start_x_m]

    # static start under P0 at the first contact point
    vals = ps.row_values(row, row_x0_m, row_dx_m, x_start)
    x_c = x_start + vals[CONTACT_ROW.shift_m]
    u = track.static_deflection(x_c, p0)
    vel = np.zeros_like(u)
    acc = np.zeros_like(u)
    f_unit = track.load_vector(x_c)
    w_rail = f_unit @ u
    delta0 = (p0 / vals[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0)
    z = w_rail - vals[CONTACT_ROW.zc_m] + delta0
    vz, az = 0.0, 0.0
    force = p0
    omega = member[MEMBER.omega0_rad_s]
    xi = member[MEMBER.creepage]
    saturation = mu * vals[CONTACT_ROW.saturation_unit] * np.cbrt(force)

    n_rec = n_steps // record_every + 1
    rec = np.zeros((RECORD.count, n_rec))

    def record(k, x_wheel, x_contact, flags, vals):
        cube = np.cbrt(force)
        a, b = vals[CONTACT_ROW.a_unit_m] * cube, vals[CONTACT_ROW.b_unit_m] * cube
        rec[:, k] = (x_wheel, x_contact, force, xi, float(carter_force(xi, force, saturation, mu)), a, b,
                     1.5 * force / (np.pi * a * b) if force > 0 else 0.0, w_rail, z, omega, flags)

    record(0, x_start, x_c, 0.0, vals)
    for n in range(n_steps):
        # explicit rotational step with the creep force at the step's start (the paper's scheme)
        omega = ps.rotate_wheel(omega, member[MEMBER.tractive_torque_n_m], member[MEMBER.power_w], mode,
                                float(carter_force(xi, force, saturation, mu)), radius, inertia, h)
        x_wheel = x_start + (n + 1) * h * v_speed
        vals = ps.row_values(row, row_x0_m, row_dx_m, x_wheel)
        x_c = x_wheel + vals[CONTACT_ROW.shift_m]
        f_unit = track.load_vector(x_c)
        rhs = Ms @ ((4.0 / h**2) * u + (4.0 / h) * vel + acc) + Cs @ ((2.0 / h) * u + vel)
        u_free = solve(rhs)
        g_vec = solve(f_unit)
        w_free, g = f_unit @ u_free, f_unit @ g_vec
        z_pred = z + h * vz + 0.25 * h * h * (az + p0 / m_w)
        compliance = 0.25 * h * h / m_w + g
        force = ps.solve_contact_force(z_pred - w_free + vals[CONTACT_ROW.zc_m], compliance,
                                       vals[CONTACT_ROW.hertz_constant], force)
        u_new = u_free + force * g_vec
        acc_new = (4.0 / h**2) * (u_new - u) - (4.0 / h) * vel - acc
        vel = vel + 0.5 * h * (acc + acc_new)
        u, acc = u_new, acc_new
        az_new = (p0 - force) / m_w
        z = z_pred - 0.25 * h * h * force / m_w
        vz = vz + 0.5 * h * (az + az_new)
        az = az_new
        w_rail = w_free + g * force
        saturation = mu * vals[CONTACT_ROW.saturation_unit] * np.cbrt(force)
        if ps.is_driven(mode):
            xi = (radius * omega - v_speed) / v_speed
        flags = (ps.FLAG_LOSS_OF_CONTACT if force <= 0.0 else 0) + (
            ps.FLAG_TWO_POINT if vals[CONTACT_ROW.two_point] > 0.5 else 0)
        if (n + 1) % record_every == 0:
            record((n + 1) // record_every, x_wheel, x_c, flags, vals)
    return RECORD.unpack(rec.T)

