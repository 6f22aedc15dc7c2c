"""Local wear laws (MODEL.md section 6; the paper's Eq. 5).

Archard, locally over the slip zone: over a time step dt the rail at X_c + S + x
loses depth dw = k(v, p, H) p(x) s(x) V dt / H(X), H in Pa, v = s V the sliding
velocity. Jendel's map gives k by regime:
    p >= c_p H                : K4 (catastrophic)
    v <  v1                   : K1 (mild)
    v1 <= v <= v2             : K2 (severe)
    v >  v2                   : K3
Frictional work (T-gamma), the alternative: dw = k_fw q(x) s(x) V dt, q the traction.
"""

from __future__ import annotations

import numpy as np

from ..constants import HV_TO_PA


def archard_coefficient(slip_velocity_m_s, pressure_pa, hardness_hv, wear_law):
    """Jendel's wear map k(v, p, H), dimensionless; ``wear_law`` a :class:`~diffwear_ti.parameters.WearLaw`."""
    v = np.abs(np.asarray(slip_velocity_m_s, dtype=np.float64))
    p = np.asarray(pressure_pa, dtype=np.float64)
    h_pa = np.asarray(hardness_hv, dtype=np.float64) * HV_TO_PA
    k = np.where(v < wear_law.slip_velocity_mild_limit_m_s, wear_law.k_mild,
                 np.where(v <= wear_law.slip_velocity_severe_limit_m_s, wear_law.k_severe, wear_law.k_fast))
    return np.where(p >= wear_law.pressure_hardness_limit * h_pa, wear_law.k_catastrophic, k)


def archard_depth_rate(pressure_pa, slip, speed_m_s, hardness_hv, wear_law):
    """Local Archard wear depth rate dw/dt = k p s V / H, m/s."""
    s = np.asarray(slip, dtype=np.float64)
    v = s * speed_m_s
    k = archard_coefficient(v, pressure_pa, hardness_hv, wear_law)
    return k * np.asarray(pressure_pa, dtype=np.float64) * v / (np.asarray(hardness_hv, dtype=np.float64) * HV_TO_PA)


def frictional_work_depth_rate(traction_pa, slip, speed_m_s, wear_law):
    """Frictional-work wear depth rate dw/dt = k_fw |q| s V, m/s."""
    return wear_law.frictional_work_rate_m2_n * np.abs(np.asarray(traction_pa, dtype=np.float64)) * (
        np.asarray(slip, dtype=np.float64) * speed_m_s)


def wear_depth_rate(pressure_pa, traction_pa, slip, speed_m_s, hardness_hv, wear_law):
    """The configured law's local depth rate, m/s."""
    if wear_law.law == "archard":
        return archard_depth_rate(pressure_pa, slip, speed_m_s, hardness_hv, wear_law)
    return frictional_work_depth_rate(traction_pa, slip, speed_m_s, wear_law)


WEAR_SUBINTERVALS = 16
"""Sub-intervals of the slip zone per time step: each carries its exact share of the integral of
p s (closed form), its wear coefficient and hardness at its midpoint, and is deposited on the rail
grid at its midpoint with linear (cloud-in-cell) weights, which conserves the worn volume."""


def step_wear_volumes(place_x_m, p0_pa, a0_m, creepage, slip_gradient_1_m, speed_m_s, dt_s, mu,
                      hardness_at, wear_law, at_contact_point=False):
    """Worn volume per unit width (m^2) of one time step's slip zone, per sub-interval, and where it lands.

    hardness_at: a function of the global position (m) returning HV. Returns (positions_m, volumes_m2);
    volumes are zero where there is no slip. The scalar twin of the kernel's deposit.
    """
    from . import slip as sl

    q = WEAR_SUBINTERVALS
    xi = abs(creepage)
    if p0_pa <= 0.0 or xi <= 0.0:
        return np.full(q, place_x_m), np.zeros(q)
    d0 = xi / slip_gradient_1_m
    lo, hi = sl.slip_zone(a0_m, d0)
    edges = lo + (hi - lo) * np.arange(q + 1) / q
    g = sl.pressure_slip_antiderivative(edges, p0_pa, a0_m, d0, xi, slip_gradient_1_m)
    mass = g[1:] - g[:-1]
    mid = 0.5 * (edges[1:] + edges[:-1])
    positions = np.full(q, place_x_m) if at_contact_point else place_x_m + mid
    h = np.array([hardness_at(x) for x in positions])
    if wear_law.law == "archard":
        v = sl.slip(mid, xi, a0_m, slip_gradient_1_m) * speed_m_s
        k = archard_coefficient(v, sl.pressure(mid, p0_pa, a0_m), h, wear_law)
        volumes = k * mass * speed_m_s * dt_s / (h * HV_TO_PA)
    else:
        volumes = wear_law.frictional_work_rate_m2_n * mu * mass * speed_m_s * dt_s
    return positions, volumes


def hat_antiderivative(u):
    """Integral of the unit hat max(0, 1 - |u|) from -inf to u."""
    if u <= -1.0:
        return 0.0
    if u <= 0.0:
        return 0.5 * (u + 1.0) * (u + 1.0)
    if u <= 1.0:
        return 1.0 - 0.5 * (1.0 - u) * (1.0 - u)
    return 1.0


def deposit(wear_row_m, x0_m, dx_m, positions_m, volumes_m2, travel_m):
    """Add volumes (m^2) to a grid row as depth (m), in order; outside the row: dropped.

    Each volume is spread evenly over [position - travel, position], the stretch its point of the
    patch swept during the step, and projected on the grid's linear hat functions. For a steady
    contact the stretches of successive steps tile the rail, so the deposit is exactly uniform
    whatever the time step and grid (no step-to-step ripple); the volume is kept exactly.
    """
    n = wear_row_m.size
    for x, vol in zip(positions_m, volumes_m2):
        lo, hi = x - travel_m, x
        j_lo = max(int(np.floor((lo - x0_m) / dx_m)), 0)
        j_hi = min(int(np.floor((hi - x0_m) / dx_m)) + 1, n - 1)
        for j in range(j_lo, j_hi + 1):
            xj = x0_m + j * dx_m
            share = hat_antiderivative((hi - xj) / dx_m) - hat_antiderivative((lo - xj) / dx_m)
            wear_row_m[j] += vol * share / travel_m
    return wear_row_m
