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
from ..physics import creep
from ..physics import equivalent_ellipse as ee
from .passage import CONTACT_ROW, MEMBER, RECORD
from ..physics.creep import carter_force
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


def run_reference_passage(track: TrackModel, member, row, row_x0_m, row_dx_m, dt_s, record_every=1,
                          contact_model="hertz", contact_modulus_pa=None):
    """Integrate one passage; ``member`` is a row of :func:`passage.member_parameters`.

    contact_model: "hertz" (the Hertz spring of the row) or "non_hertzian" (the equivalent ellipse on the
    row's profile, :mod:`physics.equivalent_ellipse`, with ``contact_modulus_pa`` E*). Returns a dict of
    arrays, one per record channel (``passage.RECORD``), sampled every ``record_every`` steps from step 0.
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
    approach = (p0 / vals[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - vals[CONTACT_ROW.zc_m]
    ellipse = None
    if contact_model == "non_hertzian":
        ellipse = _Ellipse(row, row_x0_m, row_dx_m, radius, contact_modulus_pa)
        approach = ellipse.static_approach(approach, p0, x_start, x_c, vals[CONTACT_ROW.a_unit_m] * np.cbrt(p0))
    z = w_rail + approach
    vz, az = 0.0, 0.0
    force = p0
    omega = member[MEMBER.omega0_rad_s]
    xi = member[MEMBER.creepage]
    saturation = mu * vals[CONTACT_ROW.saturation_unit] * np.cbrt(force)
    patch = None

    n_rec = n_steps // record_every + 1
    rec = np.zeros((RECORD.count, n_rec))

    def record(k, x_wheel, x_contact, flags, vals):
        cube = np.cbrt(force)
        a, b = vals[CONTACT_ROW.a_unit_m] * cube, vals[CONTACT_ROW.b_unit_m] * cube
        if patch is not None:
            a, b = patch["a"], patch["b"]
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
        if ellipse is None:
            force = ps.solve_contact_force(z_pred - w_free + vals[CONTACT_ROW.zc_m], compliance,
                                           vals[CONTACT_ROW.hertz_constant], force)
        else:
            a_guess = vals[CONTACT_ROW.a_unit_m] * np.cbrt(max(force, 1e-3 * p0))
            patch = ellipse.force(z_pred - w_free, compliance, x_wheel, a_guess, x_c, force)
            force = patch["force"]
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
        if patch is not None:
            saturation = float(creep.saturation_creepage(force, patch["a"], patch["b"], mu, track.rail.shear_modulus_pa,
                                                         track.rail.poisson_ratio))
            x_c = patch["xc"] if force > 0 else x_c
        if ps.is_driven(mode):
            xi = (radius * omega - v_speed) / v_speed
        flags = (ps.FLAG_LOSS_OF_CONTACT if force <= 0.0 else 0) + (
            ps.FLAG_TWO_POINT if vals[CONTACT_ROW.two_point] > 0.5 else 0)
        if (n + 1) % record_every == 0:
            record((n + 1) // record_every, x_wheel, x_c, flags, vals)
    return RECORD.unpack(rec.T)


class _Ellipse:
    """The equivalent-ellipse contact of one row (physics.equivalent_ellipse), for the reference passage."""

    def __init__(self, row, row_x0_m, row_dx_m, radius_m, contact_modulus_pa):
        self.table = ee.transverse_table()
        self.height, self.integral = row[CONTACT_ROW.height_m], row[CONTACT_ROW.height_integral_m2]
        self.x0, self.dx, self.radius, self.modulus = row_x0_m, row_dx_m, radius_m, contact_modulus_pa
        self.curvature_b = row[CONTACT_ROW.curvature_b_1_m, 0]

    def static_approach(self, approach, load_n, x_wheel, x_contact, a_guess):
        """The approach at which the ellipse carries ``load_n`` (Newton from the Hertz approach)."""
        for _ in range(4):
            p = ee.optimal_patch(self.table, self.height, self.integral, self.x0, self.dx, approach, x_wheel,
                                 self.radius, self.curvature_b, self.modulus, a_guess, x_contact)
            if p["stiffness"] > 0:
                approach += (load_n - p["force"]) / p["stiffness"]
            a_guess = p["a"]
        return approach

    def force(self, free_approach, compliance, x_wheel, a_guess, x_contact, force):
        return ee.contact_force(self.table, self.height, self.integral, self.x0, self.dx, free_approach, compliance,
                                x_wheel, self.radius, self.curvature_b, self.modulus, a_guess, x_contact, force)
