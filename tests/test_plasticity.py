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
    _mu, ratio, limit, _depth = pl.elastic_limit_table(0.3)
    none = int(np.argmin(np.abs(ratio)))  # the axis is signed: braking below zero
    assert ratio[none] == 0.0
    assert np.all(np.diff(limit[:, -1]) < 0)  # full sliding (Johnson's Figure 10 case)
    assert np.allclose(limit[0, :], limit[0, 0])  # mu = 0: traction plays no part
    assert np.allclose(limit[:, none], limit[0, 0])  # no traction: mu plays no part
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


def test_surface_limit_closed_form_and_traction():
    """Frictionless, the surface's largest sqrt(J2) is at the patch's centre, where sx = sz = -p0 and
    sy = -2 nu p0 (plane strain): the surface limit is sqrt(3) / (1 - 2 nu). Traction lowers it."""
    nu = 0.3
    assert pl.elastic_limit(0.0, 0.0, nu, surface=True) == pytest.approx(np.sqrt(3) / (1 - 2 * nu), rel=1e-6)
    assert 1 / pl.max_surface_von_mises(0.3, 0.5)[0] < np.sqrt(3) / (1 - 2 * nu)
    # the locos' regime: first yield is below the surface (3.1), the surface limit far above it
    assert pl.elastic_limit(0.3, 0.1, surface=True) > 1.1 * pl.elastic_limit(0.3, 0.1)


def test_braking_uses_the_traction_sign():
    """Full sliding: driving and braking are mirror images in x, the same limits. Partial slip: the stick zone
    stays at the leading edge while the traction reverses, so they differ; the tables hold both signs."""
    drive = pl.max_von_mises(0.3, 1.0, driving=True)
    brake = pl.max_von_mises(0.3, 1.0, driving=False)
    assert brake[0] == pytest.approx(drive[0], rel=1e-9) and brake[1] == pytest.approx(-drive[1], abs=2e-4)
    assert pl.elastic_limit(0.3, 0.25) != pytest.approx(pl.elastic_limit(0.3, -0.25), rel=1e-3)
    assert pl.elastic_limit(0.3, -0.25) == pytest.approx(
        1 / pl.max_von_mises(0.3, 0.25 / 0.3, driving=False)[0], rel=0.01
    )


def test_shakedown_map_of_line_contact():
    """Johnson's shakedown map, computed: 4k at zero traction for both idealisations (Johnson & Jefferis);
    perfectly plastic 2.90k at Q/P = 0.3; beyond the subsurface regime the surface governs, p0 = k/mu exactly
    (the residual stress cannot reduce the surface's orthogonal shear mu p)."""
    t = pl.limit_tables(0.3)
    computed = {mu: pl.shakedown_line_contact(mu) for mu in (0.0, 0.3, 0.4, 0.5)}
    pp0, kh0 = computed[0.0]
    assert pp0 == pytest.approx(4.0, rel=5e-3) and kh0 == pytest.approx(4.0, rel=5e-3)
    assert computed[0.3][0] == pytest.approx(2.90, rel=0.01)
    for mu in (0.4, 0.5):
        pp, kh = computed[mu]
        assert pp == pytest.approx(1 / mu, rel=1e-3) and kh == pytest.approx(1 / mu, rel=1e-3)
    for mu, limits in computed.items():  # the shipped table's rows at these tractions: the same arithmetic
        k = int(np.flatnonzero(np.isclose(t.traction, mu, rtol=0.0, atol=1e-12))[0])
        assert (t.perfectly_plastic[k], t.kinematic[k]) == pytest.approx(limits, rel=1e-12, abs=0.0)
    assert np.all(np.diff(t.perfectly_plastic) <= 1e-9) and np.all(np.diff(t.kinematic) <= 1e-9)
    assert np.all(t.kinematic >= t.perfectly_plastic - 1e-9)  # a back stress may translate txz, a residual may not
    assert pl.shakedown_limit(0.1, kinematic=False) < pl.shakedown_limit(0.1)


def test_the_shipped_tables_are_what_this_module_computes():
    """The package's tables of Poisson's ratio 0.3 (plasticity.PACKAGED_TABLES, read instead of computed): their
    axes, and entries of each table recomputed here, corners and inside, driving and braking, each to 1e-12 (the
    same arithmetic); the shakedown rows are recomputed in test_shakedown_map_of_line_contact."""
    from diffwear_ti.physics import ellipse_stress as es

    line, ellipse = pl._packaged("rolling_limits", 0.3), pl._packaged("ellipse_corrections", 0.3)
    assert line is not None and ellipse is not None
    t = pl.limit_tables(0.3)
    assert np.array_equal(t.mu, np.linspace(0.0, pl.TABLE_MU_MAX, pl.TABLE_MU_POINTS))
    u = np.linspace(-1.0, 1.0, pl.TABLE_RATIO_POINTS)
    assert np.array_equal(t.ratio, np.sign(u) * (1.0 - (1.0 - np.abs(u)) ** 2))
    assert np.array_equal(t.traction, pl.SHAKEDOWN_TRACTION) and np.array_equal(t.aspect, pl.ASPECT_POINTS)
    exact = {"rel": 1e-12, "abs": 0.0}
    for i, j in ((0, 0), (0, 40), (12, 20), (24, 3), (24, 37), (7, 29), (18, 11)):
        mu, r = t.mu[i], t.ratio[j]
        value, _, depth = pl.max_von_mises(mu, abs(r), 0.3, driving=r >= 0)
        assert (t.first_yield[i, j], t.first_yield_depth[i, j]) == pytest.approx((1.0 / value, depth), **exact)
        surface = 1.0 / pl.max_surface_von_mises(mu, abs(r), 0.3, driving=r >= 0)[0]
        assert t.surface[i, j] == pytest.approx(surface, **exact)
    line_kinematic = pl._line_kinematic_von_mises(0.3)
    for k in (0, 4):
        g = pl.ASPECT_POINTS[k]
        assert t.first_yield_3d[k] == pytest.approx(es.first_yield_on_axis(g, 0.3)[0] / t.first_yield[0, 0], **exact)
        assert t.shakedown_3d[k] == pytest.approx(es.kinematic_shakedown(g, 0.3) / line_kinematic, **exact)
        assert t.surface_3d[k] == pytest.approx(es.surface_yield(g, 0.3) * (1.0 - 0.6) / np.sqrt(3.0), **exact)
    assert pl._packaged("rolling_limits", 0.29) is None  # another ratio is computed (and cached)


def test_ellipse_stresses_against_the_circular_closed_form():
    from diffwear_ti.physics import ellipse_stress as es

    for r in (0.3, 0.7, 0.95):  # on the surface (Johnson eq. 3.41)
        s = es.surface_stresses(r, 0.0, 1.0, 1.0, 0.3)
        assert np.allclose(s[:3], es.circular_surface_stresses(r, 1.0, 0.3), atol=5e-4)

    z = np.linspace(0.05, 2.0, 30)
    s = es.ellipse_stresses(np.zeros_like(z), np.zeros_like(z), z, 1.0, 1.0, 0.3)
    s_r, s_z = es.circular_axis_stresses(z, 1.0, 0.3)
    assert np.allclose(s[0], s_r, atol=1e-10) and np.allclose(s[1], s_r, atol=1e-10)
    assert np.allclose(s[2], s_z, atol=1e-10)
    assert np.allclose(s[3:], 0.0, atol=1e-12)  # no shear on the axis


def test_three_dimensional_first_yield_and_shakedown():
    """Circular patch, von Mises, nu = 0.3: first yield at p0 = 1.60 Y, depth 0.48a (Johnson, Contact Mechanics
    section 6.2). The first-yield factor depends on the aspect only through max/min (a frictionless patch's axis);
    the line contact's kinematic limit by the same von Mises ball is 4k."""
    from diffwear_ti.physics import ellipse_stress as es

    limit, depth = es.first_yield_on_axis(1.0, 0.3)
    assert limit / np.sqrt(3) == pytest.approx(1.60, rel=0.01) and depth == pytest.approx(0.48, abs=0.01)
    assert es.first_yield_on_axis(0.5, 0.3)[0] == pytest.approx(es.first_yield_on_axis(2.0, 0.3)[0], rel=1e-6)
    assert pl._line_kinematic_von_mises(0.3) == pytest.approx(4.0, rel=5e-3)
    t = pl.limit_tables(0.3)
    assert np.all(t.first_yield_3d < 1.0)  # an ellipse yields before a line contact
    assert pl.ellipse_factor(1.0) == pytest.approx(1.60 * np.sqrt(3) / t.first_yield[0, 0], rel=0.01)
    # the circular patch's surface: largest sqrt(J2) = (1 - 2 nu) p0 / 3 at the edge (Johnson eq. 3.41), a limit
    # of 3 / (1 - 2 nu) kappa, sqrt(3) above plane strain's
    assert es.surface_yield(1.0, 0.3) == pytest.approx(3 / 0.4, rel=3e-3)
    assert pl.ellipse_factor(1.0, limit="surface") == pytest.approx(np.sqrt(3), rel=3e-3)
    assert np.all(np.diff(t.shakedown_3d) > 0)  # longer along the rolling direction: a higher shakedown limit


def test_processes_sharing_the_cache_compute_a_table_once(tmp_path, monkeypatch):
    """Two workers that need the same table at once (xdist's or Dask's, one cache folder): the first computes it,
    the second waits for its file and reads it instead of computing it again; both get the same arrays."""
    import threading
    import time

    monkeypatch.setenv("DIFFWEAR_CACHE_DIR", str(tmp_path))
    computed = []

    def compute():
        computed.append(threading.get_ident())
        time.sleep(0.3)  # long enough for the other worker to find no file yet
        return {"value": np.arange(3.0)}

    tables = [None, None]

    def worker(k):
        tables[k] = pl._cached("shared_test_table", 0.3, compute)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(computed) == 1
    assert all(np.array_equal(t["value"], np.arange(3.0)) for t in tables)
    assert pl._cache_file("shared_test_table", 0.3).is_file()
