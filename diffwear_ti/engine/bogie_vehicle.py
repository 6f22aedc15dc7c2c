"""The vehicle of a bogie's passage, per rail, in float64 (the twin of :mod:`.bogie_frame`'s kernel stages): the
wheels' spacing and lever arms, independent wheels or half a frame on primary springs (their Newmark step), and
the K x K contact solve of the wheels' forces together. :mod:`diffwear_ti.contact.bogie_reference` runs them on
the finite-element track; docs/model.md section 2a has the equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import wheel_contact


@dataclass(frozen=True)
class BogieFrame:
    """Half a bogie frame (the part over one rail) on its primary suspension."""

    frame_mass_kg: float
    """half the frame's mass"""
    pitch_inertia_kg_m2: float
    """half the frame's pitch inertia about its centre"""
    primary_stiffness_n_m: float
    """vertical primary stiffness per wheel"""
    primary_damping_n_s_m: float
    """vertical primary damping per wheel"""

    def __post_init__(self):
        for name in ("frame_mass_kg", "pitch_inertia_kg_m2", "primary_stiffness_n_m"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name}: must be finite and > 0, got {value!r}")
        if not np.isfinite(self.primary_damping_n_s_m) or self.primary_damping_n_s_m < 0:
            raise ValueError(f"primary_damping_n_s_m: must be finite and >= 0, got {self.primary_damping_n_s_m!r}")


def axle_offsets_m(axles, axle_spacing_m):
    """Each wheel's distance behind the leading wheel, m (leading first)."""
    if axles not in (1, 2, 3):
        raise ValueError(f"axles: must be 1, 2 or 3, got {axles!r}")
    return axle_spacing_m * np.arange(axles, dtype=np.float64)


def lever_arms_m(offsets_m):
    """Each wheel's lever arm ahead of the frame centre (the wheels' mid-point), m."""
    offsets = np.asarray(offsets_m, dtype=np.float64)
    return 0.5 * (offsets[0] + offsets[-1]) - offsets


class IndependentWheels:
    """K unsprung masses, each on its constant force P0: Newmark's average acceleration of z'' = (P0 - N)/m_w,
    written as :class:`reference.ReferencePassage` writes it for one wheel."""

    def __init__(self, start_z_m, wheel_mass_kg, static_load_n, dt_s):
        self.m, self.p0, self.h = wheel_mass_kg, static_load_n, dt_s
        self.z = np.array(start_z_m, dtype=np.float64)
        self.vz = np.zeros_like(self.z)
        self.az = np.zeros_like(self.z)

    def free(self):
        """The wheels' displacements at the step's end without contact forces, and the wheels' step compliance
        matrix (m/N)."""
        h = self.h
        z_free = self.z + h * self.vz + 0.25 * h * h * (self.az + self.p0 / self.m)
        return z_free, np.diag(np.full(self.z.size, 0.25 * h * h / self.m))

    def advance(self, z_free, forces_n):
        h = self.h
        az_new = (self.p0 - forces_n) / self.m
        self.z = z_free - 0.25 * h * h * forces_n / self.m
        self.vz = self.vz + 0.5 * h * (self.az + az_new)
        self.az = az_new


class FramedWheels:
    """K wheels and half a bogie frame: the vehicle's K + 2 degrees of freedom (each wheel's displacement from
    its start z0, the frame's bounce and pitch from theirs) stepped by Newmark's average acceleration."""

    def __init__(self, start_z_m, wheel_mass_kg, static_load_n, frame: BogieFrame, lever_arms, dt_s):
        self.z0 = np.array(start_z_m, dtype=np.float64)
        n_wheels = self.z0.size
        self.k, self.p0, self.h = n_wheels, static_load_n, dt_s
        n = n_wheels + 2
        mass = np.diag(
            np.concatenate([np.full(n_wheels, wheel_mass_kg), [frame.frame_mass_kg, frame.pitch_inertia_kg_m2]])
        )
        spring = np.zeros((n, n))
        for k, arm in enumerate(lever_arms):
            a = np.zeros(n)
            a[k], a[n_wheels], a[n_wheels + 1] = -1.0, 1.0, arm
            spring += np.outer(a, a)
        self.M, self.K = mass, frame.primary_stiffness_n_m * spring
        self.C = frame.primary_damping_n_s_m * spring
        h = dt_s
        self.k_eff_inv = np.linalg.inv(self.K + (2.0 / h) * self.C + (4.0 / h**2) * self.M)
        self.q, self.v, self.a = np.zeros(n), np.zeros(n), np.zeros(n)
        self.load = np.concatenate([np.full(n_wheels, static_load_n), [0.0, 0.0]])

    def free(self):
        h = self.h
        rhs = (
            self.load
            + self.M @ ((4.0 / h**2) * self.q + (4.0 / h) * self.v + self.a)
            + self.C @ ((2.0 / h) * self.q + self.v)
        )
        self.q_free = self.k_eff_inv @ rhs
        return self.z0 + self.q_free[: self.k], self.k_eff_inv[: self.k, : self.k].copy()

    def advance(self, z_free, forces_n):
        h = self.h
        q_new = self.q_free - self.k_eff_inv[:, : self.k] @ forces_n
        a_new = (4.0 / h**2) * (q_new - self.q) - (4.0 / h) * self.v - self.a
        self.v = self.v + 0.5 * h * (self.a + a_new)
        self.q, self.a = q_new, a_new

    @property
    def z(self):
        return self.z0 + self.q[: self.k]

    @property
    def frame_state(self):
        """(bounce m, pitch rad) of the frame from its start."""
        return self.q[self.k], self.q[self.k + 1]


def solve_contact_forces(delta_free_m, compliance_m_n, hertz_constants, guess_n):
    """The K forces N >= 0 with N_j = C_H,j max(delta_free_j - sum_k C_jk N_k, 0)^1.5, C symmetric positive definite.

    One wheel is :func:`wheel_contact.solve_contact_force` (the same bits). For several, Newton on the K
    equations, each force kept >= 0 (a wheel out of contact has N = 0 and delta <= 0); should it not converge,
    nonlinear Gauss-Seidel of each wheel's safeguarded scalar Newton, which converges for a diagonally dominant C.
    """
    delta_free = np.asarray(delta_free_m, dtype=np.float64)
    compliance = np.asarray(compliance_m_n, dtype=np.float64)
    hertz = np.asarray(hertz_constants, dtype=np.float64)
    if delta_free.size == 1:
        return np.array(
            [
                wheel_contact.solve_contact_force(
                    delta_free[0], compliance[0, 0], hertz[0], float(np.asarray(guess_n)[0])
                )
            ]
        )
    tolerance = wheel_contact.CONTACT_TOLERANCE
    forces = np.maximum(np.asarray(guess_n, dtype=np.float64), 0.0)
    identity = np.eye(delta_free.size)
    for _ in range(wheel_contact.CONTACT_NEWTON_ITERATIONS):
        d = np.maximum(delta_free - compliance @ forces, 0.0)
        residual = forces - hertz * d * np.sqrt(d)
        jacobian = identity + (1.5 * hertz * np.sqrt(d))[:, None] * compliance
        new = np.maximum(forces - np.linalg.solve(jacobian, residual), 0.0)
        if np.all(np.abs(new - forces) <= tolerance * (np.abs(forces) + 1.0)):
            return new
        forces = new
    return _gauss_seidel_forces(delta_free, compliance, hertz, forces)


def _gauss_seidel_forces(delta_free, compliance, hertz, forces):
    forces = forces.copy()
    for _ in range(200):
        previous = forces.copy()
        for j in range(forces.size):
            others = compliance[j] @ forces - compliance[j, j] * forces[j]
            forces[j] = wheel_contact.solve_contact_force(delta_free[j] - others, compliance[j, j], hertz[j], forces[j])
        if np.all(np.abs(forces - previous) <= 4.0 * wheel_contact.CONTACT_TOLERANCE * (np.abs(previous) + 1.0)):
            return forces
    raise RuntimeError("the wheels' contact forces did not converge")
