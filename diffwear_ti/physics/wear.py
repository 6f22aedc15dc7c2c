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
