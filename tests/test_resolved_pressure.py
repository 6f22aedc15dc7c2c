"""The resolved pressure as the kernel computes it (physics.resolved_pressure's tabulated operator, the wear's
integral of the resolved p s, engine.pressure_stage): the table against the solve it tabulates, the tabulated
peak against the solve on the rail's own grid, the Taichi twins against their NumPy twins, and a passage of the
engine against both."""

import itertools

import numpy as np
import pytest
import taichi as ti

from diffwear_ti.engine.layouts import CONTACT_ROW
from diffwear_ti.physics import equivalent_ellipse as ee
from diffwear_ti.physics import resolved_pressure as rp
from diffwear_ti.physics import slip, wear
from diffwear_ti.physics.hertz import contact_modulus_pa, hertz_ellipse, wheel_rail_curvatures
from diffwear_ti.physics.wear import WEAR_SUBINTERVALS

RNG = np.random.default_rng(20261217)
SAME_ARITHMETIC = 1e-12
"""The twins run the same sums in the same order (LLVM may contract a multiply-add where NumPy rounds twice)."""


@pytest.fixture(scope="module")
def e_star(paper):
    return contact_modulus_pa(paper.rail.youngs_modulus_pa, paper.rail.poisson_ratio)


@pytest.mark.parametrize("beta", [0.23, 0.5, 0.77, 1.0, 1.9, 4.1])
def test_the_table_interpolates_the_solve(beta):
    """Between its log-spaced b / a the table is the solve at that b / a within 1e-3 of its largest entry (6e-5
    measured at the midpoints): the operator is smooth in b / a."""
    k, w = rp.beta_position(beta)
    table = rp.operator_table()
    interpolated = (1.0 - w) * table[k] + w * table[k + 1]
    direct = rp.mode_operator(beta)
    assert np.max(np.abs(interpolated - direct)) < 1e-3 * np.max(np.abs(direct))


def grid_rail(relief):
    """(x, z, dx): the rail of the tests on a 0.2 mm grid (the section grid's spacing), a gentle slope and
    curvature under the relief."""
    dx = 2e-4
    x = np.arange(-0.05, 0.05 + 0.5 * dx, dx)
    return x, relief(x) + 3e-4 * x + 0.02 * x * x, dx


WAVES = {
    "flat": lambda x: 0.0 * x,
    "1um_10mm": lambda x: 1e-6 * np.cos(2 * np.pi * x / 0.01),
    "3um_10mm": lambda x: 3e-6 * np.cos(2 * np.pi * x / 0.01),
    "5um_10mm": lambda x: 5e-6 * np.cos(2 * np.pi * x / 0.01),
    "20um_70mm": lambda x: 20e-6 * np.cos(2 * np.pi * x / 0.07),
    "3um_10mm_and_10um_70mm": lambda x: 3e-6 * np.cos(2 * np.pi * x / 0.01) + 10e-6 * np.cos(2 * np.pi * x / 0.07),
}


@pytest.mark.parametrize("wave", sorted(WAVES))
@pytest.mark.parametrize("x_wheel_m", [0.0, 0.0025, 0.005])
def test_the_tabulated_peak_is_the_solve_on_the_grid(paper, e_star, wave, x_wheel_m):
    """The kernel's peak (32 points of the patch, the tabulated operator) against resolved_pressure on the rail's
    0.2 mm grid (about 60 points) for the same patch: within 1 % of the peak (0.6 % measured, on 5 um of 10 mm
    over a crest; the grid solve is itself 1-4 % from the half-space there, tests/test_contact_patch.py)."""
    import diffwear_ti

    loco = paper.vehicle("passenger_loco")
    x, z, dx = grid_rail(WAVES[wave])
    load = loco.static_wheel_load_n
    ellipse = diffwear_ti.contact_patch(paper, loco, x, z, x_wheel_m, normal_load_n=load, model="non_hertzian")
    solved = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel_m, normal_load_n=load, model="non_hertzian", pressure="resolved"
    )
    modes = rp.tabulated_modes(
        rp.operator_table(),
        z,
        x[0],
        dx,
        ellipse.a_m,
        ellipse.b_m,
        ellipse.centre_m,
        e_star,
        x_wheel_m,
        loco.wheel_radius_m,
    )
    peak = rp.resolved_peak(modes, ellipse.peak_pressure_pa)
    assert peak == pytest.approx(solved.peak_pressure_pa, rel=0.01)


def test_a_straight_rail_keeps_the_ellipse(e_star):
    """On a straight rail (linear between grid points exactly), the patch centred where the gap's parabola has
    its vertex (the equivalent ellipse's centre on a smooth rail: X + R x the slope), the relief is zero to
    rounding: the modes vanish and the peak is p0 within 1e-10."""
    dx = 2e-4
    x = np.arange(0.0, 0.1, dx)
    slope, x_wheel, radius = 2e-3, 0.05, 0.46
    z = 1e-4 + slope * x
    modes = rp.tabulated_modes(
        rp.operator_table(), z, x[0], dx, 6e-3, 4.5e-3, x_wheel + radius * slope, e_star, x_wheel, radius
    )
    assert rp.resolved_peak(modes, 1.2e9) == pytest.approx(1.2e9, rel=1e-10)
    wear_modes = rp.tabulated_modes(
        rp.wear_operator_table(), z, x[0], dx, 6e-3, 4.5e-3, x_wheel + radius * slope, e_star, x_wheel, radius
    )
    assert np.max(np.abs(wear_modes)) < 1e-10 * 1.2e9  # no change of pressure, no end moved


def test_the_edge_basis_is_the_cell_mean():
    """edge_basis against adaptive quadrature (scipy's QUADPACK, which takes the end's integrable singularity) of
    1 / sqrt(1 - xi^2) and xi / sqrt(1 - xi^2) over cells inside the patch and at both its ends: within 1e-10."""
    from scipy.integrate import quad

    low = np.array([-1.0, -0.9, -0.3, 0.5, 0.9375])
    high = low + 0.0625
    exact = rp.edge_basis(low, high)
    for i, (lo, hi) in enumerate(zip(low, high)):
        fine = [
            quad(f, lo, hi, epsabs=0.0, epsrel=1e-11, limit=200)[0] / (hi - lo)
            for f in (lambda t: 1.0 / np.sqrt(1.0 - t * t), lambda t: t / np.sqrt(1.0 - t * t))
        ]
        assert np.allclose(exact[i], fine, rtol=1e-10, atol=0.0)


def test_the_moved_patch_is_the_fits_pressure_to_first_order():
    """edge_corrected_patch's moved ellipse, p0' sqrt(1 - ((x - c') / a')^2), against the fit's own pressure
    p0 sqrt(1 - xi^2) + (stretch + shift xi) p0 / sqrt(1 - xi^2) inside the patch (|xi| <= 0.9): they differ by the
    second order only, at most (stretch^2 + shift^2) p0 / (1 - xi^2)^(3/2) (0.67-0.85 of it measured), for ends
    moved by 1e-4-1e-2 a. Keeping the ellipse's load instead (p0 a0 / a) would be off by 2 stretch p0 sqrt(1 - xi^2),
    a first-order error: the load the stretch adds, the fit's bounded modes already take off."""
    p0, a, place, slip_gradient = 1.2e9, 7e-3, 0.3, 150.0
    xi = np.linspace(-0.9, 0.9, 181)
    for stretch, shift in ((1e-4, -2e-4), (3e-3, 1e-3), (-1e-2, 5e-3)):
        modes = np.zeros(rp.WEAR_ROWS)
        modes[rp.WEAR_MODES :] = stretch * p0, shift * p0
        moved_place, moved_p0, moved_a, moved_k, offset = wear.edge_corrected_patch(place, p0, a, slip_gradient, modes)
        assert moved_k == slip_gradient and offset == pytest.approx(shift * a, rel=1e-12)
        moved = slip.pressure(place + a * xi - moved_place, moved_p0, moved_a)
        fit = p0 * np.sqrt(1.0 - xi**2) + (stretch + shift * xi) * p0 / np.sqrt(1.0 - xi**2)
        second_order = (stretch**2 + shift**2) * p0 / (1.0 - xi**2) ** 1.5
        assert np.all(np.abs(moved - fit) <= second_order)


@pytest.mark.parametrize("offset", [0.005, 0.02, 0.05])
def test_the_shift_mode_finds_the_centre_of_a_misplaced_patch(e_star, paper, offset):
    """A patch of Hertz's a and b put a fraction ``offset`` of a ahead of the vertex of a smooth gap (flat rail):
    the relief is a tilt about the patch's centre, and the wear fit's shift mode moves the ends back onto the
    vertex: shift = -offset within 5 % (3.8 % measured: a first-order solve on 32 cells), no stretch (the gap is a
    parabola)."""
    loco = paper.vehicle("passenger_loco")
    curvature_a, curvature_b = wheel_rail_curvatures(
        loco.wheel_radius_m, 0.0, paper.rail.crown_radius_m, loco.wheel_transverse_radius_m
    )
    hertz = hertz_ellipse(
        loco.static_wheel_load_n, curvature_a, curvature_b, paper.rail.youngs_modulus_pa, paper.rail.poisson_ratio
    )
    a, b, p0 = (float(hertz[k]) for k in ("a_m", "b_m", "p0_pa"))
    dx = 2e-5
    x = np.arange(-0.05, 0.05, dx)
    modes = rp.tabulated_modes(
        rp.wear_operator_table(), 0.0 * x, x[0], dx, a, b, offset * a, e_star, 0.0, loco.wheel_radius_m
    )
    stretch, shift = rp.edge_shifts(modes, p0)
    assert shift == pytest.approx(-offset, rel=0.05)
    assert abs(stretch) < 1e-12


@pytest.fixture(scope="module")
def kernels(taichi_cpu):
    @ti.kernel
    def resolve(
        rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
        table: ti.types.ndarray(dtype=ti.f64, ndim=3),
        wear_table: ti.types.ndarray(dtype=ti.f64, ndim=3),
        patches: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        x0: ti.f64,
        dx: ti.f64,
        e_star: ti.f64,
        radius: ti.f64,
    ):
        for i in range(patches.shape[0]):
            profile = ee.ProfileRow(
                r=0, height=CONTACT_ROW.height_m, integral=CONTACT_ROW.height_integral_m2, x0=x0, dx=dx
            )
            modes, wear_modes = rp.relief_modes_ti(
                table,
                wear_table,
                rows,
                profile,
                patches[i, 0],
                patches[i, 1],
                patches[i, 2],
                e_star,
                patches[i, 4],
                radius,
            )
            for k in ti.static(range(rp.MODES)):
                out[i, k] = modes[k]
            for k in ti.static(range(rp.WEAR_ROWS)):
                out[i, rp.MODES + 1 + k] = wear_modes[k]
            out[i, rp.MODES] = rp.resolved_peak_ti(modes, patches[i, 3])

    @ti.kernel
    def slip_zone(
        patches: ti.types.ndarray(dtype=ti.f64, ndim=2),
        modes_in: ti.types.ndarray(dtype=ti.f64, ndim=2),
        hardness: ti.types.ndarray(dtype=ti.f64, ndim=1),
        law: ti.types.ndarray(dtype=ti.f64, ndim=1),
        out: ti.types.ndarray(dtype=ti.f64, ndim=3),
        x0: ti.f64,
        dx: ti.f64,
        speed: ti.f64,
        dt: ti.f64,
        mu: ti.f64,
    ):
        for i in range(patches.shape[0]):
            patch = wear.SlipPatch(
                place_x_m=patches[i, 0],
                p0_pa=patches[i, 1],
                a_m=patches[i, 2],
                creepage=patches[i, 3],
                slip_gradient_1_m=patches[i, 4],
            )
            modes = ti.Vector([modes_in[i, k] for k in ti.static(range(rp.WEAR_ROWS))])
            d_arc, d_cube = wear.slip_zone_steps_ti()
            modes_p0, modes_a = patch.p0_pa, patch.a_m
            patch, offset = wear.edge_corrected_patch_ti(patch, modes)
            x_lo = wear.slip_zone_edge_ti(patch, 0)
            for q in range(WEAR_SUBINTERVALS):
                x_hi = wear.slip_zone_edge_ti(patch, q + 1)
                mid = 0.5 * (x_hi + x_lo)
                ratio = wear.resolved_ratio_ti(modes, modes_p0, mid + offset, modes_a)
                out[i, q, 0], out[i, q, 1] = wear.subinterval_wear_ti(
                    patch,
                    wear.subinterval_mass_ti(patch, d_arc[q], d_cube[q]) * ratio,
                    mid,
                    ratio,
                    speed,
                    dt,
                    mu,
                    hardness,
                    hardness,
                    0,
                    hardness.shape[0],
                    x0,
                    dx,
                    law,
                    False,
                    False,
                    False,
                )
                x_lo = x_hi

    return {"resolve": resolve, "slip_zone": slip_zone}


def test_relief_modes_and_peak_twins(kernels, e_star):
    """relief_modes_ti and resolved_peak_ti against tabulated_modes and resolved_peak on a rough row, patches of
    random size, aspect (across the table's whole range and beyond it) and place."""
    n_points, dx, x0 = 2001, 2e-4, -0.2
    x = x0 + dx * np.arange(n_points)
    height = 1e-4 + 3e-6 * np.cos(2 * np.pi * x / 0.01) + 1e-6 * RNG.standard_normal(n_points)
    rows = np.zeros((1, CONTACT_ROW.count, n_points))
    rows[0, CONTACT_ROW.height_m] = height
    rows[0, CONTACT_ROW.height_integral_m2] = ee.cumulative_integral(height, dx)
    n, radius = 40, 0.46
    patches = np.stack(
        [RNG.uniform(3e-3, 8e-3, n), np.zeros(n), RNG.uniform(-0.1, 0.1, n), RNG.uniform(0.6e9, 1.6e9, n), np.zeros(n)],
        axis=1,
    )
    patches[:, 1] = patches[:, 0] * np.exp(RNG.uniform(np.log(0.1), np.log(8.0), n))
    patches[:, 4] = patches[:, 2] + RNG.uniform(-1e-3, 1e-3, n)  # the wheel a little off the patch's centre
    out = np.zeros((n, rp.MODES + 1 + rp.WEAR_ROWS))
    table, wear_table = (np.ascontiguousarray(t) for t in (rp.operator_table(), rp.wear_operator_table()))
    kernels["resolve"](rows, table, wear_table, patches, out, x0, dx, e_star, radius)
    for i, (a, b, centre, p0, x_wheel) in enumerate(patches):
        modes = rp.tabulated_modes(table, height, x0, dx, a, b, centre, e_star, x_wheel, radius)
        assert np.max(np.abs(out[i, : rp.MODES] - modes)) <= SAME_ARITHMETIC * np.max(np.abs(modes))
        assert out[i, rp.MODES] == pytest.approx(rp.resolved_peak(modes, p0), rel=SAME_ARITHMETIC)
        wear_modes = rp.tabulated_modes(wear_table, height, x0, dx, a, b, centre, e_star, x_wheel, radius)
        assert np.max(np.abs(out[i, rp.MODES + 1 :] - wear_modes)) <= SAME_ARITHMETIC * np.max(np.abs(wear_modes))


def test_resolved_slip_zone_wear_twin(kernels, paper):
    """The slip zone's wear under the resolved pressure (the patch moved by the edge modes, the sub-intervals'
    p s and the pressure of their wear coefficient scaled by resolved_ratio) against step_wear_volumes with
    pressure_modes, partial and full slip, on pressure changes up to 40 % of p0 (some sub-intervals' ratio clipped
    at zero) and ends moved by up to 0.5 a (some held at EDGE_SHIFT_LIMIT)."""
    n = 40
    hardness = RNG.uniform(200.0, 400.0, 301)
    patches = np.empty((n, 5))
    patches[:, 0] = RNG.uniform(0.01, 0.05, n)
    patches[:, 1] = RNG.uniform(0.8e9, 1.6e9, n)
    patches[:, 2] = RNG.uniform(5e-3, 8e-3, n)
    patches[:, 4] = RNG.uniform(0.2, 1.0, n)
    patches[:, 3] = RNG.uniform(0.05, 1.5, n) * patches[:, 4] * patches[:, 2]
    modes = RNG.standard_normal((n, rp.WEAR_ROWS)) * (0.4 * patches[:, 1:2] / rp.WEAR_MODES)
    modes[:, rp.WEAR_MODES :] = RNG.standard_normal((n, rp.EDGE_MODES)) * 0.15 * patches[:, 1:2]  # some held
    out = np.zeros((n, WEAR_SUBINTERVALS, 2))
    kernels["slip_zone"](patches, modes, hardness, wear.wear_law_row(paper.wear), out, 0.0, 2e-4, 33.3, 2e-5, 0.3)
    for i in range(n):

        def at(x):
            return np.interp(x, 2e-4 * np.arange(301), hardness)

        pos, vol = wear.step_wear_volumes(
            patches[i, 0],
            patches[i, 1],
            patches[i, 2],
            patches[i, 3],
            patches[i, 4],
            33.3,
            2e-5,
            0.3,
            at,
            paper.wear,
            pressure_modes=modes[i],
        )
        assert np.allclose(out[i, :, 0], pos, rtol=SAME_ARITHMETIC, atol=0.0)
        assert np.allclose(out[i, :, 1], vol, rtol=SAME_ARITHMETIC, atol=SAME_ARITHMETIC * np.max(vol))


@pytest.mark.parametrize("slip_zone", ["full", "partial"])
@pytest.mark.parametrize("x_wheel_m", [0.0, 0.0025, 0.005])
def test_the_resolved_wear_is_the_integral_of_the_resolved_pressure_times_the_slip(paper, e_star, slip_zone, x_wheel_m):
    """Each sub-interval's p s under the resolved pressure (the ellipse's closed form times resolved_ratio at
    its middle) against a fine trapezoid of max(p, 0) s, for the pressure change of 3 um waves of 10 mm under
    the patch. Measured against the change the resolution makes over the slip zone (the sum of |fine - ellipse|):
    each sub-interval within 4 % of it (0.3-1 % inside, up to 3.0 % on the one at the patch's edge, where the
    ratio changes fastest and the fine pressure is clipped at zero), their sum within 5 % (3.9 % measured)."""
    import diffwear_ti

    loco = paper.vehicle("passenger_loco")
    x, z, dx = grid_rail(WAVES["3um_10mm"])
    patch = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel_m, normal_load_n=loco.static_wheel_load_n, model="non_hertzian"
    )
    a, p0 = patch.a_m, patch.peak_pressure_pa
    modes = rp.tabulated_modes(
        rp.wear_operator_table(), z, x[0], dx, a, patch.b_m, patch.centre_m, e_star, x_wheel_m, loco.wheel_radius_m
    )[: rp.WEAR_MODES]  # the bounded modes on the ellipse
    k_slip = 1.0 / a
    creepage = {"full": 1.5 * a * k_slip, "partial": 0.4 * a * k_slip}[slip_zone]
    lo, hi = slip.slip_zone(a, creepage / k_slip)
    edges = lo + (hi - lo) * np.arange(WEAR_SUBINTERVALS + 1) / WEAR_SUBINTERVALS
    mass = slip.slip_zone_masses(p0, a, creepage / k_slip, creepage, k_slip, wear.SLIP_ARC_STEPS, wear.SLIP_CUBE_STEPS)
    mids = 0.5 * (edges[1:] + edges[:-1])
    resolved = mass * np.array([wear.resolved_ratio(modes, p0, mid, a) for mid in mids])
    fine = []
    for x_lo, x_hi in itertools.pairwise(edges):
        xs = np.linspace(x_lo, x_hi, 4001)
        p = np.maximum(slip.pressure(xs, p0, a) + rp.pressure_change(modes, xs / a), 0.0)
        f = p * slip.slip(xs, creepage, a, k_slip)
        fine.append(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(xs)))
    fine = np.array(fine)
    change = np.sum(np.abs(fine - mass))
    assert change > 0.05 * np.sum(mass)  # the waves move the wear: 7-13 % here
    assert np.max(np.abs(resolved - fine)) < 0.04 * change
    assert abs(np.sum(resolved - fine)) < 0.05 * change


@pytest.fixture(scope="module")
def resolved_passages(taichi_cpu, paper):
    """One passenger passage over 3 um waves of 10 mm (and 20 um of 70 mm) on a 300 HV rail, by the
    non-Hertzian contact with the ellipse's pressure and with the resolved one: (engine, rows, result) each."""
    import dataclasses

    from diffwear_ti.engine.host import DynamicsEngine

    out = {}
    for pressure in ("ellipse", "resolved"):
        config = paper.replace(contact=dataclasses.replace(paper.contact, model="non_hertzian", pressure=pressure))
        engine = DynamicsEngine(config)
        x = engine.section.section_x()
        profile = 3e-6 * np.cos(2 * np.pi * x / 0.01) + 20e-6 * np.cos(2 * np.pi * x / 0.07)
        members, rows = engine.build([(config.vehicle("passenger_loco"), profile, None)])
        hardness = np.full((1, x.size), 300.0)
        out[pressure] = engine, rows, engine.run(members, rows, hardness_hv=hardness, share_run_in=False)
    return out


def test_the_engine_resolves_the_pressure_of_every_step(resolved_passages, e_star):
    """The kernel's passage with contact.pressure 'resolved': the dynamics are the ellipse's bit for bit (the
    pressure does not act on them), and every step's recorded peak is the NumPy twin's (tabulated_modes and
    resolved_peak on the step's patch and the row's profile) within 1e-10; the peaks move by up to 5-10 %."""
    engine, rows, resolved = resolved_passages["resolved"]
    _, _, ellipse = resolved_passages["ellipse"]
    records, plain = resolved.records, ellipse.records
    for channel in ("normal_force_n", "a_m", "b_m", "x_contact_m", "creepage"):
        assert np.array_equal(records[channel], plain[channel]), channel
    force, a, b, centre, x_wheel = (records[c][0] for c in ("normal_force_n", "a_m", "b_m", "x_contact_m", "x_wheel_m"))
    loaded = np.flatnonzero(force > 0.0)[::25]
    height = rows[0][CONTACT_ROW.height_m]
    radius = engine.config.vehicle("passenger_loco").wheel_radius_m

    def twin_peak(k):
        modes = rp.tabulated_modes(
            rp.operator_table(),
            height,
            engine.section.row_x0_m,
            engine.section.grid_spacing_m,
            a[k],
            b[k],
            centre[k],
            e_star,
            x_wheel[k],
            radius,
        )
        return rp.resolved_peak(modes, 1.5 * force[k] / (np.pi * a[k] * b[k]))

    twin = np.array([twin_peak(k) for k in loaded])
    assert np.allclose(records["p0_pa"][0][loaded], twin, rtol=1e-10, atol=0.0)
    change = records["p0_pa"][0][loaded] / plain["p0_pa"][0][loaded] - 1.0
    assert 0.05 < np.max(np.abs(change)) < 0.2


def test_the_resolved_wear_follows_the_crests(resolved_passages):
    """The resolved pressure wears the 10 mm crests more and the troughs less than the ellipse's: the wear's
    10 mm content in phase with the rail's rises (what flattens short waves). The load is kept, so the total wear
    changes only by how the pressure change falls on the slip zone: within 2 % (1.2 % measured)."""
    engine, _, resolved = resolved_passages["resolved"]
    _, _, ellipse = resolved_passages["ellipse"]
    x = engine.section.section_x()
    wave = np.cos(2 * np.pi * x / 0.01)
    inside = (x > x[0] + 0.1) & (x < x[-1] - 0.1)

    def crest_content(w):
        w = w[0][inside]
        return float(np.dot(w - w.mean(), wave[inside]) / np.dot(wave[inside], wave[inside]))

    assert crest_content(resolved.wear) > crest_content(ellipse.wear) + 0.05 * np.std(ellipse.wear[0][inside])
    assert np.sum(resolved.wear) == pytest.approx(np.sum(ellipse.wear), rel=0.02)
