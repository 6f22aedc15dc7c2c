"""The float64 reference of the dynamics: full finite-element track, Newmark average acceleration.

One passage at a time, in NumPy/SciPy. It is the oracle for the Taichi engine's
tests and for verification, not the engine: the engine integrates truncated
complex modes exactly, this integrates every degree of freedom with Newmark's
trapezoidal rule (unconditionally stable, second order). Contact, traction and
records follow the same conventions (:mod:`diffwear_ti.engine.layouts`,
:mod:`diffwear_ti.engine.wheel_contact`) so the two can be compared channel by channel.
"""

from __future__ import annotations

import numpy as np

from ..engine import layouts, section_grid, wheel_contact
from ..engine.layouts import CONTACT_ROW, MEMBER, RECORD
from ..engine.track import TrackModel
from ..physics import creep
from ..physics import equivalent_ellipse as ee
from ..physics.creep import carter_force


def _banded_upper(matrix, bandwidth):
    n = matrix.shape[0]
    ab = np.zeros((bandwidth + 1, n))
    for k in range(bandwidth + 1):
        ab[bandwidth - k, k:] = np.diagonal(matrix, k)
    return ab


def _bandwidth(matrix):
    rows, cols = np.nonzero(matrix)
    return int(np.max(np.abs(rows - cols)))


class NewmarkTrack:
    """The track's every degree of freedom stepped by Newmark's average acceleration: the effective stiffness
    factored once (banded Cholesky), each step one solve for the free response and one for the unit load."""

    def __init__(self, track: TrackModel, dt_s):
        from scipy.linalg import cholesky_banded, get_lapack_funcs
        from scipy.sparse import csr_matrix

        self.h = h = dt_s
        k_eff = track.K + (2.0 / h) * track.C + (4.0 / h**2) * track.M
        self.factor = cholesky_banded(_banded_upper(k_eff, _bandwidth(k_eff)), lower=False)
        (self.banded_solve,) = get_lapack_funcs(("pbtrs",), (self.factor,))
        self.M, self.C = csr_matrix(track.M), csr_matrix(track.C)

    def solve(self, b):
        """K_eff^-1 b by the factor: LAPACK's pbtrs, the call scipy.linalg.cho_solve_banded makes (the same bits),
        without its checks of the inputs at every one of a passage's tens of thousands of solves (the factor is
        this object's own, b a float64 vector of the track's)."""
        x, info = self.banded_solve(self.factor, np.asarray(b, dtype=np.float64), lower=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded solve failed (LAPACK pbtrs info={info})")
        return x

    def free_and_unit(self, u, vel, acc, f_unit):
        """The displacements after the step without the contact force, and under a unit contact force."""
        h = self.h
        rhs = self.M @ ((4.0 / h**2) * u + (4.0 / h) * vel + acc) + self.C @ ((2.0 / h) * u + vel)
        return self.solve(rhs), self.solve(f_unit)

    def advance(self, u, vel, acc, u_new):
        """(u, velocity, acceleration) at the end of the step that ends at ``u_new``."""
        h = self.h
        acc_new = (4.0 / h**2) * (u_new - u) - (4.0 / h) * vel - acc
        return u_new, vel + 0.5 * h * (acc + acc_new), acc_new


class ReferencePassage:
    """One passage's state: the track's displacements, the wheel (height, velocity, acceleration, rotation),
    the contact force and creepage, and the records so far."""

    def __init__(self, track, member, row, row_x0_m, row_dx_m, dt_s, record_every, contact_model, contact_modulus_pa):
        self.track, self.member, self.row, self.x0, self.dx = track, member, row, row_x0_m, row_dx_m
        self.newmark = NewmarkTrack(track, dt_s)
        self.record_every = record_every
        self.rec = np.zeros((RECORD.count, int(member[MEMBER.n_steps]) // record_every + 1))
        self.ellipse = None
        if contact_model == "non_hertzian":
            self.ellipse = _Ellipse(row, row_x0_m, row_dx_m, member[MEMBER.wheel_radius_m], contact_modulus_pa)
        self.patch = None
        self.start()

    def start(self):
        """Static start under P0 at the first contact point."""
        member, track, p0 = self.member, self.track, self.member[MEMBER.static_load_n]
        x_start = member[MEMBER.start_x_m]
        vals = section_grid.row_values(self.row, self.x0, self.dx, x_start)
        self.x_c = x_start + vals[CONTACT_ROW.shift_m]
        self.u = track.static_deflection(self.x_c, p0)
        self.vel = np.zeros_like(self.u)
        self.acc = np.zeros_like(self.u)
        self.w_rail = track.load_vector(self.x_c) @ self.u
        approach = (p0 / vals[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - vals[CONTACT_ROW.zc_m]
        if self.ellipse is not None:
            approach = self.ellipse.static_approach(
                approach, p0, x_start, self.x_c, vals[CONTACT_ROW.a_unit_m] * np.cbrt(p0)
            )
        self.z = self.w_rail + approach
        self.vz, self.az = 0.0, 0.0
        self.force = p0
        self.omega = member[MEMBER.omega0_rad_s]
        self.xi = member[MEMBER.creepage]
        self.saturation = member[MEMBER.friction_coefficient] * vals[CONTACT_ROW.saturation_unit] * np.cbrt(p0)
        self.record(0, x_start, 0.0, vals)

    def record(self, k, x_wheel, flags, vals):
        force, mu = self.force, self.member[MEMBER.friction_coefficient]
        cube = np.cbrt(force)
        a, b = vals[CONTACT_ROW.a_unit_m] * cube, vals[CONTACT_ROW.b_unit_m] * cube
        if self.patch is not None:
            a, b = self.patch["a"], self.patch["b"]
        self.rec[:, k] = (
            x_wheel,
            self.x_c,
            force,
            self.xi,
            float(carter_force(self.xi, force, self.saturation, mu)),
            a,
            b,
            1.5 * force / (np.pi * a * b) if force > 0 else 0.0,
            self.w_rail,
            self.z,
            self.omega,
            flags,
        )

    def step(self, n):
        """Time step n: the explicit rotation with the creep force at its start (the paper's scheme), then the
        implicit wheel-rail step; recorded every ``record_every`` steps."""
        member, h = self.member, self.newmark.h
        mu, radius, speed = (
            member[MEMBER.friction_coefficient],
            member[MEMBER.wheel_radius_m],
            member[MEMBER.speed_m_s],
        )
        mode = int(member[MEMBER.traction_mode])
        self.omega = wheel_contact.rotate_wheel(
            self.omega,
            member[MEMBER.tractive_torque_n_m],
            member[MEMBER.power_w],
            mode,
            float(carter_force(self.xi, self.force, self.saturation, mu)),
            radius,
            member[MEMBER.wheel_inertia_kg_m2],
            h,
        )
        x_wheel = member[MEMBER.start_x_m] + (n + 1) * h * speed
        vals = section_grid.row_values(self.row, self.x0, self.dx, x_wheel)
        self.x_c = x_wheel + vals[CONTACT_ROW.shift_m]
        self.wheel_rail(x_wheel, vals)
        if wheel_contact.is_driven(mode):
            self.xi = (radius * self.omega - speed) / speed
        flags = (layouts.FLAG_LOSS_OF_CONTACT if self.force <= 0.0 else 0) + (
            layouts.FLAG_TWO_POINT if vals[CONTACT_ROW.two_point] > 0.5 else 0
        )
        if (n + 1) % self.record_every == 0:
            self.record((n + 1) // self.record_every, x_wheel, flags, vals)

    def wheel_rail(self, x_wheel, vals):
        """The implicit wheel-rail step: the force that closes the wheel on the rail at the step's end."""
        h, m_w, p0 = self.newmark.h, self.member[MEMBER.wheel_mass_kg], self.member[MEMBER.static_load_n]
        f_unit = self.track.load_vector(self.x_c)
        u_free, g_vec = self.newmark.free_and_unit(self.u, self.vel, self.acc, f_unit)
        w_free, g = f_unit @ u_free, f_unit @ g_vec
        z_pred = self.z + h * self.vz + 0.25 * h * h * (self.az + p0 / m_w)
        compliance = 0.25 * h * h / m_w + g
        if self.ellipse is None:
            self.force = wheel_contact.solve_contact_force(
                z_pred - w_free + vals[CONTACT_ROW.zc_m], compliance, vals[CONTACT_ROW.hertz_constant], self.force
            )
        else:
            a_guess = vals[CONTACT_ROW.a_unit_m] * np.cbrt(max(self.force, 1e-3 * p0))
            self.patch = self.ellipse.force(z_pred - w_free, compliance, x_wheel, a_guess, self.x_c, self.force)
            self.force = self.patch["force"]
        force = self.force
        self.u, self.vel, self.acc = self.newmark.advance(self.u, self.vel, self.acc, u_free + force * g_vec)
        az_new = (p0 - force) / m_w
        self.z = z_pred - 0.25 * h * h * force / m_w
        self.vz = self.vz + 0.5 * h * (self.az + az_new)
        self.az = az_new
        self.w_rail = w_free + g * force
        mu = self.member[MEMBER.friction_coefficient]
        self.saturation = mu * vals[CONTACT_ROW.saturation_unit] * np.cbrt(force)
        if self.patch is not None:
            rail = self.track.rail
            self.saturation = float(
                creep.saturation_creepage(
                    force, self.patch["a"], self.patch["b"], mu, rail.shear_modulus_pa, rail.poisson_ratio
                )
            )
            self.x_c = self.patch["xc"] if force > 0 else self.x_c


def run_reference_passage(
    track: TrackModel,
    member,
    row,
    row_x0_m,
    row_dx_m,
    dt_s,
    record_every=1,
    contact_model="hertz",
    contact_modulus_pa=None,
):
    """Integrate one passage; ``member`` is a row of :func:`member_rows.member_parameters`.

    contact_model: "hertz" (the Hertz spring of the row) or "non_hertzian" (the equivalent ellipse on the
    row's profile, :mod:`physics.equivalent_ellipse`, with ``contact_modulus_pa`` E*). Returns a dict of
    arrays, one per record channel (``layouts.RECORD``), sampled every ``record_every`` steps from step 0.
    """
    passage = ReferencePassage(
        track, member, row, row_x0_m, row_dx_m, dt_s, record_every, contact_model, contact_modulus_pa
    )
    for n in range(int(member[MEMBER.n_steps])):
        passage.step(n)
    return RECORD.unpack(passage.rec.T)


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
            p = ee.optimal_patch(
                self.table,
                self.height,
                self.integral,
                self.x0,
                self.dx,
                approach,
                x_wheel,
                self.radius,
                self.curvature_b,
                self.modulus,
                a_guess,
                x_contact,
            )
            if p["stiffness"] > 0:
                approach += (load_n - p["force"]) / p["stiffness"]
            a_guess = p["a"]
        return approach

    def force(self, free_approach, compliance, x_wheel, a_guess, x_contact, force):
        return ee.contact_force(
            self.table,
            self.height,
            self.integral,
            self.x0,
            self.dx,
            free_approach,
            compliance,
            x_wheel,
            self.radius,
            self.curvature_b,
            self.modulus,
            a_guess,
            x_contact,
            force,
        )
