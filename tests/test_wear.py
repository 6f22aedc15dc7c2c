import numpy as np
import pytest

from diffwear_ti.config.groups import WearLaw
from diffwear_ti.core.constants import HV_TO_PA
from diffwear_ti.physics import wear

LAW = WearLaw()


def test_jendel_regions_and_boundaries():
    h = 274.0
    p_low = 0.5 * 0.8 * h * HV_TO_PA
    v = np.array([0.0, 0.1999, 0.2, 0.5, 0.7, 0.7001, 3.0])
    k = wear.archard_coefficient(v, p_low, h, LAW)
    assert list(k) == [1e-4, 1e-4, 30e-4, 30e-4, 30e-4, 1e-4, 1e-4]
    p_high = 0.8 * h * HV_TO_PA
    assert np.all(wear.archard_coefficient(v, p_high, h, LAW) == 300e-4)


def test_map_values_are_parameters():
    law = WearLaw(k_mild=5e-4, slip_velocity_mild_limit_m_s=0.1, pressure_hardness_limit=0.5)
    assert wear.archard_coefficient(0.15, 1e8, 274.0, law) == law.k_severe
    assert wear.archard_coefficient(0.05, 1e8, 274.0, law) == 5e-4
    assert wear.archard_coefficient(0.05, 0.5 * 274 * HV_TO_PA, 274.0, law) == law.k_catastrophic


def test_archard_rate_is_k_p_v_over_h_and_halves_with_double_hardness():
    p, s, v_train = 1.0e9, 1.0e-3, 33.3
    rate = wear.archard_depth_rate(p, s, v_train, 274.0, LAW)
    assert rate == pytest.approx(1e-4 * p * s * v_train / (274.0 * HV_TO_PA), rel=1e-15)
    assert wear.archard_depth_rate(p, s, v_train, 548.0, LAW) == pytest.approx(rate / 2, rel=1e-15)
    assert wear.archard_depth_rate(p, 0.0, v_train, 274.0, LAW) == 0.0


def test_frictional_work_law():
    law = WearLaw(law="frictional_work")
    q, s, v = 3e8, 2e-3, 20.0
    assert wear.wear_depth_rate(1e9, q, s, v, 274.0, law) == pytest.approx(law.frictional_work_rate_m2_n * q * s * v)
    # the default rate equals Archard's mild rate where q = mu p with mu = 0.3 on R260
    p = q / 0.3
    archard = wear.wear_depth_rate(p, q, s, v, 274.0, LAW)
    assert wear.wear_depth_rate(p, q, s, v, 274.0, law) == pytest.approx(archard, rel=0.01)
