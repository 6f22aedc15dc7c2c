import numpy as np
import pytest
from scipy.integrate import quad

from diffwear_ti.physics import plasticity as pl


def flamant_integral(x, z, p0, q0):
    """Stresses under p0 sqrt(1-x^2) and q0 sqrt(1-x^2) by integrating Flamant's line-load solution."""
    def kernel(xi, comp):
        dx = x - xi
        r4 = (dx * dx + z * z) ** 2
        w = np.sqrt(max(0.0, 1 - xi * xi))
        p, q = p0 * w, q0 * w
        sx = -(2 / np.pi) * (p * dx * dx * z + q * dx**3) / r4
        sz = -(2 / np.pi) * (p * z**3 + q * dx * z * z) / r4
        t = -(2 / np.pi) * (p * dx * z * z + q * dx * dx * z) / r4
        return (sx, sz, t)[comp]
    return np.array([quad(kernel, -1, 1, args=(c,), limit=400, epsabs=1e-13)[0] for c in range(3)])


@pytest.mark.parametrize("x,z", [(0.3, 0.5), (-0.7, 0.2), (1.5, 0.4), (0.0, 0.7)])
def test_closed_form_matches_flamant_integral(x, z):
    assert np.allclose(pl.hertz_line_stresses(x, z, 1, 1, 0), flamant_integral(x, z, 1, 0), atol=1e-9)
    assert np.allclose(pl.hertz_line_stresses(x, z, 1, 0, 1), flamant_integral(x, z, 0, 1), atol=1e-9)


def test_surface_stress_closed_form():
    x = np.linspace(-0.9, 0.9, 7)
    sx, sz, txz = pl.hertz_line_stresses(x, 0.0, 1.0, 1.0, 0.3)
    assert np.allclose(sz, -np.sqrt(1 - x * x))
    assert np.allclose(sx, -np.sqrt(1 - x * x) - 2 * 0.3 * x)  # Johnson: -p(x) - 2 q0 x / a
    assert np.allclose(txz, -0.3 * np.sqrt(1 - x * x))


def test_frictionless_elastic_limit_and_depth():
    value, x, z = pl.max_von_mises(0.0, 1.0, 0.3)
    assert 1 / value == pytest.approx(3.107, rel=0.005)
    assert x == pytest.approx(0.0, abs=1e-3)
    assert z == pytest.approx(0.70, abs=0.02)


def test_full_sliding_values_and_surface_transition():
    assert 1 / pl.max_von_mises(0.1, 1.0)[0] == pytest.approx(3.063, rel=0.005)
    assert 1 / pl.max_von_mises(0.2, 1.0)[0] == pytest.approx(2.936, rel=0.005)
    assert pl.max_von_mises(0.25, 1.0)[2] > 0.1
    assert pl.max_von_mises(0.28, 1.0)[2] == 0.0


def test_limit_falls_monotonically_with_mu():
    mu, ratio, limit, depth = pl.elastic_limit_table(0.3)
    assert np.all(np.diff(limit[:, -1]) < 0)  # full sliding (Johnson's Figure 10 case)
    assert np.allclose(limit[0, :], limit[0, 0])  # mu = 0: traction plays no part
    assert np.allclose(limit[:, 0], limit[0, 0])  # no traction: mu plays no part
    # the locos' regime, Q/N ~ 0.1 at mu = 0.3: partial slip barely moves the limit
    assert pl.elastic_limit(0.3, 0.1) == pytest.approx(3.107, rel=0.005)


def test_interpolated_limit_and_onset():
    assert pl.elastic_limit(0.0, 0.0) == pytest.approx(3.107, rel=0.005)
    assert pl.elastic_limit(0.2, 0.2) == pytest.approx(2.936, rel=0.005)
    # between the table's nodes, interpolation stays within 1 % of the direct maximisation
    for mu, q_over_n in ((0.33, 0.2), (0.17, 0.05), (0.45, 0.44)):
        direct = 1 / pl.max_von_mises(mu, q_over_n / mu)[0]
        assert pl.elastic_limit(mu, q_over_n) == pytest.approx(direct, rel=0.01)
    kappa = pl.shear_yield_pa(274.0)
    assert kappa == pytest.approx((-90.7 + 2.876 * 274) * 1e6 / np.sqrt(3))
    assert not pl.plastic_onset(0.9 * 3.1 * kappa, 274.0, 0.0, 0.0)
    assert pl.plastic_onset(1.02 * 3.107 * kappa, 274.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="traction_ratio"):
        pl.elastic_limit(0.2, 0.3)
