"""The float64 reference of a bogie's passage: several wheels on one finite-element track, Newmark average
acceleration.

The generalisation of :mod:`diffwear_ti.contact.reference` (one wheel) to K wheels that share the track: the
oracle of the multi-wheel engine. Every degree of freedom of the track and of the vehicle is integrated by
Newmark's trapezoidal rule; the contact is the Hertz spring of each wheel's contact row.

The vehicle, per rail, leading wheel first:

- ``suspension = "independent"``: each wheel carries its constant share P0 of the load (the unsprung mass
  on a constant force, as the single-wheel model), the wheels coupled only through the rail;
- ``suspension = "bogie"``: half a bogie frame (bounce z_f and pitch theta, both down and nose-down
  positive) on one primary spring and damper per wheel. The sprung mass is a constant force on the frame.
  The springs' preloads are those of the static equilibrium of the whole bogie on the track, so that at the
  start every contact carries P0 whatever the rail's deflection under each wheel.

Equations, with e_k = z_f + l_k theta - (z_k - z_k0) the compression of wheel k's primary spring beyond its
preload (l_k the wheel's lever arm ahead of the frame centre) and N_k its contact force:

    m_w z_k'' = P0 + k_p e_k + c_p e_k' - N_k
    m_f z_f'' = -sum_k (k_p e_k + c_p e_k'),    J theta'' = -sum_k l_k (k_p e_k + c_p e_k')

Over a time step the track and the vehicle are linear, so the rail under wheel j and wheel j's displacement
at the step's end are affine in the K end forces: the approach is delta_j = delta_free_j - sum_k C_jk N_k,
with C = G + H the track's (G) and the vehicle's (H) step compliances, and the K forces solve
N_j = C_H,j max(delta_j, 0)^1.5 together (:func:`solve_contact_forces`).
"""

from __future__ import annotations

import numpy as np

from ..engine import layouts, section_grid, wheel_contact
from ..engine.bogie_vehicle import FramedWheels, IndependentWheels, lever_arms_m, solve_contact_forces
from ..engine.layouts import CONTACT_ROW, MEMBER, RECORD
from ..engine.track import TrackModel
from ..physics.creep import carter_force
from .reference import NewmarkTrack


class BogieReferencePassage:
    """One passage of K wheels: the track's displacements, the vehicle's state, each wheel's contact force,
    rotation and creepage, and each wheel's records so far."""

    def __init__(
        self, track: TrackModel, member, row, row_x0_m, row_dx_m, dt_s, offsets_m, frame, driven, record_every, n_steps
    ):
        self.track, self.member, self.row, self.x0, self.dx = track, member, row, row_x0_m, row_dx_m
        self.offsets = np.asarray(offsets_m, dtype=np.float64)
        k = self.offsets.size
        self.newmark = NewmarkTrack(track, dt_s)
        self.record_every, self.n_steps = record_every, n_steps
        self.rec = np.zeros((k, RECORD.count, n_steps // record_every + 1))
        self.frame, self.dt_s = frame, dt_s
        mode = int(member[MEMBER.traction_mode])
        self.driven = driven
        self.modes = np.where(driven, mode, layouts.FREE_WHEEL).astype(int)
        self.start()

    def wheel_x(self, n):
        """Each wheel's centre position at step n, m (model coordinates)."""
        return self.member[MEMBER.start_x_m] + n * self.newmark.h * self.member[MEMBER.speed_m_s] - self.offsets

    def row_values(self, x_wheels):
        return [section_grid.row_values(self.row, self.x0, self.dx, x) for x in x_wheels]

    def start(self):
        """The whole bogie in static equilibrium under P0 per wheel at each wheel's first contact point."""
        member, track = self.member, self.track
        p0, mu = member[MEMBER.static_load_n], member[MEMBER.friction_coefficient]
        x_wheels = self.wheel_x(0)
        vals = self.row_values(x_wheels)
        self.x_c = np.array([x + v[CONTACT_ROW.shift_m] for x, v in zip(x_wheels, vals)])
        self.loads = np.stack([track.load_vector(x) for x in self.x_c], axis=1)
        self.u = np.linalg.solve(track.K, self.loads @ np.full(self.x_c.size, p0))
        self.vel, self.acc = np.zeros_like(self.u), np.zeros_like(self.u)
        self.w_rail = self.loads.T @ self.u
        approach = np.array([(p0 / v[CONTACT_ROW.hertz_constant]) ** (2.0 / 3.0) - v[CONTACT_ROW.zc_m] for v in vals])
        m_w = member[MEMBER.wheel_mass_kg]
        if self.frame is None:
            self.vehicle = IndependentWheels(self.w_rail + approach, m_w, p0, self.dt_s)
        else:
            self.vehicle = FramedWheels(
                self.w_rail + approach, m_w, p0, self.frame, lever_arms_m(self.offsets), self.dt_s
            )
        self.force = np.full(self.x_c.size, p0)
        self.omega = np.where(
            self.driven, member[MEMBER.omega0_rad_s], member[MEMBER.speed_m_s] / member[MEMBER.wheel_radius_m]
        )
        self.xi = np.where(self.driven, member[MEMBER.creepage], 0.0)
        self.saturation = np.array([mu * v[CONTACT_ROW.saturation_unit] * np.cbrt(p0) for v in vals])
        self.record(0, x_wheels, np.zeros(self.x_c.size), vals)

    def record(self, k, x_wheels, flags, vals):
        mu, z = self.member[MEMBER.friction_coefficient], self.vehicle.z
        for j, v in enumerate(vals):
            force = self.force[j]
            cube = np.cbrt(force)
            a, b = v[CONTACT_ROW.a_unit_m] * cube, v[CONTACT_ROW.b_unit_m] * cube
            creep_force = float(carter_force(self.xi[j], force, self.saturation[j], mu))
            self.rec[j, :, k] = (
                x_wheels[j],
                self.x_c[j],
                force,
                self.xi[j],
                creep_force,
                a,
                b,
                1.5 * force / (np.pi * a * b) if force > 0 else 0.0,
                self.w_rail[j],
                z[j],
                self.omega[j],
                flags[j],
            )

    def step(self, n):
        """Time step n: each wheel's explicit rotation with the creep force at its start, then the implicit step
        of the track, the vehicle and the K contacts together."""
        member, h = self.member, self.newmark.h
        mu, radius, speed = (
            member[MEMBER.friction_coefficient],
            member[MEMBER.wheel_radius_m],
            member[MEMBER.speed_m_s],
        )
        for j, mode in enumerate(self.modes):
            creep_force = float(carter_force(self.xi[j], self.force[j], self.saturation[j], mu))
            self.omega[j] = wheel_contact.rotate_wheel(
                self.omega[j],
                member[MEMBER.tractive_torque_n_m],
                member[MEMBER.power_w],
                mode,
                creep_force,
                radius,
                member[MEMBER.wheel_inertia_kg_m2],
                h,
            )
        x_wheels = self.wheel_x(n + 1)
        vals = self.row_values(x_wheels)
        self.x_c = np.array([x + v[CONTACT_ROW.shift_m] for x, v in zip(x_wheels, vals)])
        self.wheel_rail(vals)
        for j, mode in enumerate(self.modes):
            if wheel_contact.is_driven(mode):
                self.xi[j] = (radius * self.omega[j] - speed) / speed
        flags = np.array(
            [
                (layouts.FLAG_LOSS_OF_CONTACT if f <= 0.0 else 0)
                + (layouts.FLAG_TWO_POINT if v[CONTACT_ROW.two_point] > 0.5 else 0)
                for f, v in zip(self.force, vals)
            ],
            dtype=np.float64,
        )
        if (n + 1) % self.record_every == 0:
            self.record((n + 1) // self.record_every, x_wheels, flags, vals)

    def wheel_rail(self, vals):
        """The implicit step: the K forces that close every wheel on the rail at the step's end."""
        loads = np.stack([self.track.load_vector(x) for x in self.x_c], axis=1)
        u_free, g_vecs = self.newmark.free_and_unit(self.u, self.vel, self.acc, loads)
        w_free, track_compliance = loads.T @ u_free, loads.T @ g_vecs
        z_free, wheel_compliance = self.vehicle.free()
        zc = np.array([v[CONTACT_ROW.zc_m] for v in vals])
        hertz = np.array([v[CONTACT_ROW.hertz_constant] for v in vals])
        delta_free = z_free - w_free + zc
        self.force = solve_contact_forces(delta_free, wheel_compliance + track_compliance, hertz, self.force)
        self.u, self.vel, self.acc = self.newmark.advance(self.u, self.vel, self.acc, u_free + g_vecs @ self.force)
        self.vehicle.advance(z_free, self.force)
        self.w_rail = w_free + track_compliance @ self.force
        mu = self.member[MEMBER.friction_coefficient]
        self.saturation = np.array([mu * v[CONTACT_ROW.saturation_unit] * np.cbrt(f) for v, f in zip(vals, self.force)])


def run_reference_bogie(
    track: TrackModel,
    member,
    row,
    row_x0_m,
    row_dx_m,
    dt_s,
    offsets_m,
    frame=None,
    driven=None,
    record_every=1,
    n_steps=None,
):
    """Integrate one passage of ``len(offsets_m)`` wheels; ``member`` is a row of
    :func:`member_rows.member_parameters` (its start position is the leading wheel's).

    offsets_m: each wheel's distance behind the leading wheel (:func:`axle_offsets_m`). frame: a
    :class:`BogieFrame` (suspension "bogie") or None ("independent"). driven: per wheel, whether it runs in the
    member's traction mode (default: all); an undriven wheel rolls free at zero creepage. n_steps: default the
    member's, plus the steps that bring the last wheel as far as the leading wheel's end.
    Returns one dict of arrays per wheel, leading first (``layouts.RECORD`` channels, every ``record_every`` steps).
    """
    offsets = np.asarray(offsets_m, dtype=np.float64)
    if offsets.ndim != 1 or offsets.size < 1 or offsets[0] != 0.0 or np.any(np.diff(offsets) <= 0):
        raise ValueError(f"offsets_m: must start at 0 and increase, got {offsets_m!r}")
    driven = np.ones(offsets.size, dtype=bool) if driven is None else np.asarray(driven, dtype=bool)
    if driven.shape != offsets.shape:
        raise ValueError(f"driven: one flag per wheel ({offsets.size}), got {driven.size}")
    if n_steps is None:
        travel = member[MEMBER.speed_m_s] * dt_s
        n_steps = int(member[MEMBER.n_steps]) + int(np.ceil(offsets[-1] / travel - 1e-9))
    passage = BogieReferencePassage(
        track, member, row, row_x0_m, row_dx_m, dt_s, offsets, frame, driven, record_every, n_steps
    )
    for n in range(n_steps):
        passage.step(n)
    return [RECORD.unpack(passage.rec[j].T) for j in range(offsets.size)]
