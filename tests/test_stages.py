"""Every kernel stage and Taichi twin against its float64 NumPy twin, through tiny kernels, on random inputs.

Same arithmetic on both sides, so the tolerance is 1e-12 relative (LLVM may contract a multiply-add
where NumPy rounds twice); integers and flags must agree exactly.
"""

import dataclasses

import numpy as np
import pytest
import taichi as ti

from diffwear_ti.engine import layouts, member_rows, section_grid, wheel_contact
from diffwear_ti.physics import creep, geometry, hertz, plasticity, slip, wear
from diffwear_ti.physics.wear import WEAR_LAW, WEAR_SUBINTERVALS

REL = 1e-12
RNG = np.random.default_rng(20261214)


def close(a, b, rel=REL):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return np.all(np.abs(a - b) <= rel * np.maximum(np.abs(b), np.max(np.abs(b)) * 1e-300) + 1e-300)


@pytest.fixture(scope="module")
def kernels(taichi_cpu):
    """The tiny kernels, defined after Taichi is initialised."""

    @ti.kernel
    def scalar_physics(
        x: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        law: ti.types.ndarray(dtype=ti.f64, ndim=1),
    ):
        for i in range(x.shape[0]):
            out[i, 0] = creep.carter_force_ti(x[i, 0], x[i, 1], x[i, 2], x[i, 3])
            out[i, 1] = slip.slip_zone_mass_ti(x[i, 5], x[i, 6], x[i, 7], x[i, 8], x[i, 9], x[i, 26], x[i, 27])
            out[i, 2] = slip.slip_ti(x[i, 4], x[i, 8], x[i, 6], x[i, 9])
            out[i, 3] = slip.pressure_ti(x[i, 4], x[i, 5], x[i, 6])
            out[i, 4] = wear.archard_coefficient_ti(x[i, 10], x[i, 11], x[i, 12], law)
            out[i, 5] = wear.hat_antiderivative_ti(x[i, 13])
            out[i, 6] = plasticity.shear_yield_ti(
                x[i, 12], plasticity.YIELD_INTERCEPT_PA, plasticity.YIELD_SLOPE_PA_PER_HV
            )
            out[i, 7] = wheel_contact.solve_contact_force_ti(x[i, 14], x[i, 15], x[i, 16], x[i, 17])
            out[i, 8] = wheel_contact.rotate_wheel_ti(
                x[i, 18], x[i, 19], x[i, 20], ti.cast(x[i, 21], ti.i32), out[i, 0], x[i, 22], x[i, 23], x[i, 24]
            )
            out[i, 9] = slip.slip_gradient_ti(x[i, 5], x[i, 6], x[i, 3], 80.77e9, 0.3, x[i, 25])

    @ti.kernel
    def lookups(
        x: ti.types.ndarray(dtype=ti.f64, ndim=1),
        grid: ti.types.ndarray(dtype=ti.f64, ndim=1),
        limit: ti.types.ndarray(dtype=ti.f64, ndim=2),
        q: ti.types.ndarray(dtype=ti.f64, ndim=1),
        mu: ti.types.ndarray(dtype=ti.f64, ndim=1),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        x0: ti.f64,
        dx: ti.f64,
        mu_max: ti.f64,
    ):
        for i in range(x.shape[0]):
            out[i, 0] = geometry.grid_value_ti(grid, 0, grid.shape[0], x0, dx, x[i])
            out[i, 1] = plasticity.rolling_limit_ti(limit, mu[i], q[i], mu_max)

    @ti.kernel
    def hertz_lookups(
        a: ti.types.ndarray(dtype=ti.f64, ndim=1),
        b: ti.types.ndarray(dtype=ti.f64, ndim=1),
        g: ti.types.ndarray(dtype=ti.f64, ndim=1),
        table: ti.types.ndarray(dtype=ti.f64, ndim=2),
        short: ti.types.ndarray(dtype=ti.f64, ndim=2),
        long_: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        modulus: ti.f64,
    ):
        for i in range(a.shape[0]):
            out[i, 0], out[i, 1], out[i, 2] = hertz.unit_hertz_ti(a[i], b[i], table, modulus)
            out[i, 3] = hertz.kalker_c11_ti(g[i], short, long_)
            out[i, 4] = hertz.interp_ti(short, 0, 1, short.shape[1], g[i])

    @ti.kernel
    def deposit(
        wear_row: ti.types.ndarray(dtype=ti.f64, ndim=1),
        pos: ti.types.ndarray(dtype=ti.f64, ndim=1),
        vol: ti.types.ndarray(dtype=ti.f64, ndim=1),
        x0: ti.f64,
        dx: ti.f64,
        travel: ti.f64,
    ):
        for _ in range(1):  # one thread: the deposits add up in order, as in the twin
            for k in range(pos.shape[0]):
                wear.deposit_ti(wear_row, 0, wear_row.shape[0], x0, dx, pos[k], vol[k], travel)

    @ti.kernel
    def slip_zone(
        patches: ti.types.ndarray(dtype=ti.f64, ndim=2),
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
            d_arc, d_cube = wear.slip_zone_steps_ti()
            x_lo = wear.slip_zone_edge_ti(patch, 0)
            for q in range(WEAR_SUBINTERVALS):
                x_hi = wear.slip_zone_edge_ti(patch, q + 1)
                mass = wear.subinterval_mass_ti(patch, d_arc[q], d_cube[q])
                out[i, q, 0], out[i, q, 1] = wear.subinterval_wear_ti(
                    patch,
                    mass,
                    0.5 * (x_hi + x_lo),
                    1.0,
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
                    True,
                )
                x_lo = x_hi

    @ti.kernel
    def rows_at(
        rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
        x: ti.types.ndarray(dtype=ti.f64, ndim=1),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        x0: ti.f64,
        dx: ti.f64,
    ):
        for i in range(x.shape[0]):
            v = section_grid.row_values_ti(rows, 0, x0, dx, x[i])
            for c in ti.static(range(section_grid.STEPPED_CHANNELS)):
                out[i, c] = v[c]

    return {
        "scalar_physics": scalar_physics,
        "lookups": lookups,
        "hertz_lookups": hertz_lookups,
        "deposit": deposit,
        "slip_zone": slip_zone,
        "rows_at": rows_at,
    }


def test_scalar_physics_twins(kernels, paper):
    n = 400
    law = paper.wear
    x = np.empty((n, 28))
    x[:, 0] = RNG.uniform(-3e-3, 3e-3, n)  # creepage
    x[:, 1] = RNG.uniform(0.0, 2e5, n)  # normal force
    x[:, 2] = RNG.uniform(5e-4, 4e-3, n)  # saturation creepage
    x[:, 3] = RNG.uniform(0.1, 0.5, n)  # mu
    x[:, 5] = RNG.uniform(0.5e9, 2e9, n)  # p0
    x[:, 6] = RNG.uniform(4e-3, 9e-3, n)  # a0
    x[:, 9] = RNG.uniform(0.2, 2.0, n)  # slip gradient K
    x[:, 8] = RNG.uniform(0.0, 2.0, n) * x[:, 9] * x[:, 6]  # |xi|: partial and full slip
    x[:, 7] = x[:, 8] / x[:, 9]  # d0
    x[:, 4] = RNG.uniform(-1.2, 1.2, n) * x[:, 6]  # local x
    x[:, 10] = RNG.uniform(0.0, 1.0, n)  # slip velocity: all three regimes
    x[:, 11] = RNG.uniform(0.5e9, 3e9, n)  # pressure: K4 sometimes
    x[:, 12] = RNG.uniform(180.0, 420.0, n)  # hardness
    x[:, 13] = RNG.uniform(-1.5, 1.5, n)  # hat argument
    x[:, 14] = RNG.uniform(-2e-5, 3e-4, n)  # free approach (loss of contact sometimes)
    x[:, 15] = RNG.uniform(1e-10, 1e-8, n)  # compliance
    x[:, 16] = RNG.uniform(5e10, 2e11, n)  # Hertz constant
    x[:, 17] = RNG.uniform(0.0, 2e5, n)  # guess
    x[:, 18] = RNG.uniform(40.0, 80.0, n)  # omega
    x[:, 19] = RNG.uniform(-8e3, 8e3, n)  # torque
    x[:, 20] = x[:, 19] * x[:, 18]  # power
    x[:, 21] = RNG.integers(0, 4, n)  # traction mode
    x[:, 22] = RNG.uniform(0.4, 0.6, n)  # radius
    x[:, 23] = RNG.uniform(100.0, 300.0, n)  # inertia
    x[:, 24] = 2e-5
    x[:, 25] = RNG.uniform(0.8, 1.3, n)  # c_x
    x[:, 26] = wear.SLIP_ARC_STEPS[np.arange(n) % WEAR_SUBINTERVALS]  # a sub-interval's angle steps
    x[:, 27] = wear.SLIP_CUBE_STEPS[np.arange(n) % WEAR_SUBINTERVALS]
    out = np.zeros((n, 10))
    kernels["scalar_physics"](x, out, wear.wear_law_row(law))
    assert close(out[:, 0], creep.carter_force(x[:, 0], x[:, 1], x[:, 2], x[:, 3]))
    masses = [slip.slip_zone_masses(*x[i, 5:10], x[i, 26], x[i, 27]) for i in range(n)]
    assert close(out[:, 1], masses)
    assert close(out[:, 2], [slip.slip(x[i, 4], x[i, 8], x[i, 6], x[i, 9]) for i in range(n)])
    assert close(out[:, 3], slip.pressure(x[:, 4], x[:, 5], x[:, 6]))
    assert np.array_equal(out[:, 4], wear.archard_coefficient(x[:, 10], x[:, 11], x[:, 12], law))
    assert np.array_equal(out[:, 5], [wear.hat_antiderivative(u) for u in x[:, 13]])
    assert close(out[:, 6], plasticity.shear_yield_pa(x[:, 12]))
    assert close(out[:, 7], [wheel_contact.solve_contact_force(*x[i, 14:18]) for i in range(n)], rel=1e-10)
    assert close(
        out[:, 8],
        [
            wheel_contact.rotate_wheel(
                x[i, 18], x[i, 19], x[i, 20], int(x[i, 21]), out[i, 0], x[i, 22], x[i, 23], x[i, 24]
            )
            for i in range(n)
        ],
    )
    assert close(out[:, 9], slip.slip_gradient(x[:, 5], x[:, 6], x[:, 3], 80.77e9, 0.3, x[:, 25]))


def test_lookup_twins(kernels):
    n = 500
    grid = RNG.uniform(200.0, 400.0, 101)
    x = RNG.uniform(-0.1, 1.1, n)
    mu_t, _, limit, _ = plasticity.elastic_limit_table(0.3)
    mu = RNG.uniform(0.0, mu_t[-1], n)
    q = mu * RNG.uniform(-1.0, 1.0, n)  # braking below zero
    out = np.zeros((n, 2))
    kernels["lookups"](x, grid, limit, q, mu, out, 0.0, 0.01, float(mu_t[-1]))
    assert close(out[:, 0], geometry.interpolate_on_grid(grid, 0.0, 0.01, x))
    assert close(out[:, 1], plasticity.elastic_limit(mu, q, 0.3))


def test_hertz_and_kalker_twins(kernels, paper):
    n = 500
    a = RNG.uniform(0.2, 3.0, n)
    b = RNG.uniform(0.2, 3.0, n)
    g = np.concatenate([RNG.uniform(0.0, 12.0, n - 3), [0.0, 1.0, 0.1]])
    short, long_ = hertz.kalker_tables(0.3)
    out = np.zeros((n, 5))
    modulus = paper.rail.youngs_modulus_pa / (2.0 * (1.0 - 0.3**2))
    kernels["hertz_lookups"](a, b, g, hertz.unit_hertz_table(), short, long_, out, modulus)
    ref = hertz.hertz_ellipse_tabulated(np.ones(n), a, b, paper.rail.youngs_modulus_pa, 0.3)
    assert close(out[:, 0], ref["a_m"]) and close(out[:, 1], ref["b_m"])
    assert close(out[:, 2], ref["hertz_constant_n_m15"])
    assert close(out[:, 3], hertz.kalker_c11(g, 0.3))
    assert close(out[:, 4], np.interp(g, short[0], short[1]))


def test_deposit_twin(kernels):
    row = np.zeros(300)
    pos = RNG.uniform(-0.002, 0.062, 64)
    vol = RNG.uniform(0.0, 1e-12, 64)
    kernels["deposit"](row, pos, vol, 0.0, 2e-4, 6.7e-4)
    twin = wear.deposit(np.zeros(300), 0.0, 2e-4, pos, vol, 6.7e-4)
    assert close(row, twin)


def test_slip_zone_wear_twin(kernels, paper):
    n = 50
    hardness = RNG.uniform(200.0, 400.0, 301)
    patches = np.empty((n, 5))
    patches[:, 0] = RNG.uniform(0.01, 0.05, n)  # where local x = 0 lands
    patches[:, 1] = RNG.uniform(0.8e9, 1.6e9, n)
    patches[:, 2] = RNG.uniform(5e-3, 8e-3, n)
    patches[:, 4] = RNG.uniform(0.2, 1.0, n)
    patches[:, 3] = RNG.uniform(0.05, 1.5, n) * patches[:, 4] * patches[:, 2]  # partial and full slip
    out = np.zeros((n, WEAR_SUBINTERVALS, 2))
    kernels["slip_zone"](patches, hardness, wear.wear_law_row(paper.wear), out, 0.0, 2e-4, 33.3, 2e-5, 0.3)
    for i in range(n):
        at = lambda x: np.interp(x, 2e-4 * np.arange(301), hardness)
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
            scale_at=at,
        )
        assert close(out[i, :, 0], pos) and close(out[i, :, 1], vol)


def test_row_lookup_twin(kernels):
    rows = RNG.uniform(0.0, 1.0, (1, layouts.CONTACT_ROW.count, 40))
    rows[0, layouts.CONTACT_ROW.two_point] = RNG.integers(0, 2, 40)
    x = RNG.uniform(-0.002, 0.01, 300)
    out = np.zeros((300, section_grid.STEPPED_CHANNELS))
    kernels["rows_at"](rows, x, out, 0.0, 2e-4)
    twin = np.array([section_grid.row_values(rows[0], 0.0, 2e-4, xi) for xi in x])
    assert close(out, twin)


def test_wear_law_row_declared_once(paper):
    row = wear.wear_law_row(paper.wear)
    assert row.shape == (WEAR_LAW.count,)
    assert row[WEAR_LAW.k_severe] == paper.wear.k_severe
    assert WEAR_LAW.label("mild_limit_m_s") == "mild_limit_m_s (m/s)"


# ---------------------------------------------------------------- the engine's own stages


@pytest.fixture(scope="module")
def stage_kernels(taichi_cpu):
    from diffwear_ti.engine import beam, contact_stage, track
    from diffwear_ti.engine import stages as engine_stages
    from diffwear_ti.engine import state as engine_state

    @ti.kernel
    def modal_stages(
        members: ti.types.ndarray(dtype=ti.f64, ndim=2),
        rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
        track_tables: engine_state.TrackTables,
        kernel_state: engine_state.KernelState,
        tables: engine_state.ModelTables,
        probe: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
        switch: ti.template(),
    ):
        phi, coef = ti.static(track_tables.mode_shapes, track_tables.step_coefficients)
        residual, modal, engine = ti.static(
            track_tables.residual_blocks, kernel_state.modal_state, tables.engine_scalars
        )
        strides = engine_state.modal_strides_ti(
            modal, coef.shape[0] // track.MODE_COEF.count, switch.member_fastest, switch.axles
        )
        for m in range(members.shape[0]):
            wheel = engine_stages.start(
                engine_state.member_of(members, m), m, rows, track_tables, kernel_state, tables, strides, 0, switch
            )
            out[m, 0] = wheel.rail
            out[m, 1] = wheel.z
            e, shape = beam.deflection_shape_ti(
                probe[m, 0],
                engine[engine_state.ENGINE.element_length_m],
                residual.shape[0],
                engine[engine_state.ENGINE.shear_parameter],
            )
            out[m, 2] = contact_stage.free_response(modal, strides, m, phi, coef, e, shape)
            # the kernel's one pass over the modes a step, twice: the advance under probe 1's force at probe 0's
            # point with the free response at the same point, then under probe 3's force with the free response
            # at probe 2's point
            out[m, 3] = contact_stage.advance_then_free_response(modal, strides, m, track_tables, probe[m, 1], e, shape)
            e_next, shape_next = beam.deflection_shape_ti(
                probe[m, 2],
                engine[engine_state.ENGINE.element_length_m],
                residual.shape[0],
                engine[engine_state.ENGINE.shear_parameter],
            )
            out[m, 4] = contact_stage.advance_then_free_response(
                modal, strides, m, track_tables, probe[m, 3], e_next, shape_next
            )

    @ti.kernel
    def contact_step(
        wheels: ti.types.ndarray(dtype=ti.f64, ndim=2),
        inputs: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
    ):
        for i in range(wheels.shape[0]):
            w = engine_state.Wheel(
                z=wheels[i, 0], vz=wheels[i, 1], force=wheels[i, 2], omega=0.0, creepage=0.0, rail=0.0
            )
            w = engine_stages.solve_contact(
                w, inputs[i, 0], inputs[i, 1], inputs[i, 2], inputs[i, 3], inputs[i, 4], inputs[i, 5], inputs[i, 6]
            )
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = w.z, w.vz, w.force, w.rail

    @ti.kernel
    def compliance(
        blocks: ti.types.ndarray(dtype=ti.f64, ndim=2),
        x: ti.types.ndarray(dtype=ti.f64, ndim=1),
        out: ti.types.ndarray(dtype=ti.f64, ndim=1),
        element_length: ti.f64,
        phi: ti.f64,
    ):
        for i in range(x.shape[0]):
            e, shape = beam.deflection_shape_ti(x[i], element_length, blocks.shape[0], phi)
            out[i] = track.quadratic_form_ti(blocks, e, shape)

    return {"modal_stages": modal_stages, "contact_step": contact_step, "compliance": compliance}


@pytest.mark.parametrize("member_fastest", [False, True], ids=["cpu_layout", "gpu_layout"])
def test_modal_stages_twins(engine, paper, stage_kernels, member_fastest):
    """start (static equilibrium and approach) and free_response against ModalBasis's NumPy twins and Hertz, with
    the modal table in either layout (dynamics.modal_strides: a member's modes together, or members side by side);
    then advance_then_free_response, the kernel's one pass over the modes a step, twice, against ModalBasis.advance
    followed by ModalBasis.free_deflection at the next point."""
    from diffwear_ti.engine.state import MODAL_STATE, KernelState, modal_index

    n = 6
    sec = engine.section
    members = np.array(
        [member_rows.member_parameters(paper, paper.vehicles[k % 2], sec, engine.dt_s, 0) for k in range(n)]
    )
    members[:, layouts.MEMBER.start_x_m] = RNG.uniform(2.0, engine.track.length_m - 2.0, n)
    members[:, layouts.MEMBER.static_load_n] = RNG.uniform(5e4, 1.5e5, n)
    rows = np.array([section_grid.contact_row(np.zeros(sec.n_points), paper, paper.vehicles[0], sec)])
    probe = np.column_stack(  # (point, force) of a step, twice
        [
            RNG.uniform(2.0, engine.track.length_m - 2.0, n) if k % 2 == 0 else RNG.uniform(5e4, 1.5e5, n)
            for k in range(4)
        ]
    )
    n_modes = engine.basis.n_modes
    modal = np.zeros(n * n_modes * MODAL_STATE.count)
    out = np.zeros((n, 5))
    empty = np.zeros(1)
    kernel_state = KernelState(
        modal_state=modal,
        wheel_state=np.zeros((n, layouts.WHEEL_STATE.count)),
        record_table=np.zeros((1, 1, 1)),
        summary_table=np.zeros((1, 1)),
        wear_table=empty,
        damage_table=empty,
        fi_surface_table=empty,
        frame_state=np.zeros((1, 1)),
    )
    switch = dataclasses.replace(engine.launcher.switches(scaled=False), member_fastest=member_fastest)
    stage_kernels["modal_stages"](
        members, rows, engine.launcher.track_tables, kernel_state, engine.launcher.model_tables, probe, out, switch
    )
    after = modal[modal_index(n, n_modes, member_fastest)]
    basis, track, dt = engine.basis, engine.track, engine.dt_s
    wheel = paper.vehicles[0]
    curvature_a, curvature_b = hertz.wheel_rail_curvatures(
        wheel.wheel_radius_m, 0.0, paper.rail.crown_radius_m, wheel.wheel_transverse_radius_m
    )
    for m in range(n):
        x0, p0 = members[m, layouts.MEMBER.start_x_m], members[m, layouts.MEMBER.static_load_n]
        zeta0, modal_deflection = basis.start_state(x0, p0, dt)
        rail = modal_deflection + track.residual_compliance_at(basis, x0) * p0
        assert close(out[m, 0], rail)
        # the wheel sits Hertz's approach under P0 (the exact ellipse; the row holds vehicle 0's wheel on a flat
        # rail, z_c = 0) above the rail: 1e-7 is the tabulated Hertz data's accuracy
        approach = hertz.hertz_ellipse(
            p0, curvature_a, curvature_b, paper.rail.youngs_modulus_pa, paper.rail.poisson_ratio
        )["approach_m"]
        assert out[m, 1] - out[m, 0] == pytest.approx(approach, rel=1e-7)
        # the rail under P0 is the full finite-element static deflection (residual flexibility)
        assert out[m, 0] == pytest.approx(track.rail_deflection(track.static_deflection(x0, p0), x0), rel=1e-9)
        assert close(out[m, 2], basis.free_deflection(zeta0, probe[m, 0]), rel=1e-10)
        zeta1 = basis.advance(zeta0, probe[m, 0], probe[m, 1], dt)
        assert close(out[m, 3], basis.free_deflection(zeta1, probe[m, 0]), rel=1e-10)
        zeta2 = basis.advance(zeta1, probe[m, 0], probe[m, 3], dt)
        assert close(after[m, :, MODAL_STATE.zeta_re], zeta2.real, rel=1e-10)
        assert close(after[m, :, MODAL_STATE.zeta_im], zeta2.imag, rel=1e-10)
        assert close(out[m, 4], basis.free_deflection(zeta2, probe[m, 2]), rel=1e-10)


def test_step_compliance_form_equals_the_modal_sum(engine, stage_kernels):
    """The per-element 4x4 form of the step compliance equals the sum over the modes plus the residual."""
    x = RNG.uniform(1.0, engine.track.length_m - 1.0, 200)
    out = np.zeros(x.size)
    stage_kernels["compliance"](
        engine.launcher.compliance, x, out, engine.track.element_length_m, engine.basis.shear_parameter
    )
    twin = [
        engine.basis.step_compliance(xi, engine.dt_s) + engine.track.residual_compliance_at(engine.basis, xi)
        for xi in x
    ]
    assert close(out, twin, rel=1e-10)


def test_solve_contact_stage_twin(stage_kernels):
    n = 300
    wheels = np.column_stack([RNG.uniform(-1e-3, 1e-3, n), RNG.uniform(-0.05, 0.05, n), RNG.uniform(0.0, 2e5, n)])
    inputs = np.column_stack(
        [
            RNG.uniform(5e4, 1.5e5, n),
            RNG.uniform(600.0, 1300.0, n),
            wheels[:, 0] + RNG.uniform(-2e-4, 1e-4, n),
            RNG.uniform(1e-10, 1e-8, n),
            RNG.uniform(-1e-4, 1e-4, n),
            RNG.uniform(5e10, 2e11, n),
            np.full(n, 2e-5),
        ]
    )
    out = np.zeros((n, 4))
    stage_kernels["contact_step"](wheels, inputs, out)
    for i in range(n):
        twin = wheel_contact.wheel_rail_step(
            {
                "wheel_displacement_m": wheels[i, 0],
                "wheel_velocity_m_s": wheels[i, 1],
                "normal_force_n": wheels[i, 2],
                "omega_rad_s": 0.0,
                "creepage": 0.0,
                "rail_deflection_m": 0.0,
            },
            *inputs[i],
        )
        assert close(
            out[i],
            [
                twin["wheel_displacement_m"],
                twin["wheel_velocity_m_s"],
                twin["normal_force_n"],
                twin["rail_deflection_m"],
            ],
            rel=1e-10,
        )


def test_summarise_stage_twin(engine, paper):
    """The kernel's section summary equals the summary of its own records taken at every step."""
    from diffwear_ti.physics import profiles

    x = engine.section.section_x()
    dip = profiles.dipped_weld(x, engine.section.weld_m, 0.03, 0.4)
    members, rows = engine.build([(paper.vehicles[0], dip, None), (paper.vehicles[1], None, None)])
    result = engine.run(members, rows, record_every=1)
    for m in range(2):
        rec = {k: v[m][np.isfinite(v[m])] for k, v in result.records.items()}
        twin = wheel_contact.summarise_records(rec, engine.section.start_m)
        for name, value in twin.items():
            assert result.summary[name][m] == value, name
    assert result.summary["loss_of_contact_steps"][0] > 0  # the deep dip really exercises the flags


def test_plasticity_stage_twin(engine, paper):
    """The kernel's six plasticity margins (surface, first yield, shakedown; mean law and mean - 1 standard
    error), their largest values and counts over the section, from its own records through
    physics.plasticity.plastic_margins, for a driving and a braking wheel on a weld repair."""
    import dataclasses

    from diffwear_ti.physics import profiles
    from diffwear_ti.physics.plasticity import PLASTIC_MARGINS

    x = engine.section.section_x()
    hardness = profiles.weld_repair_hardness(x, 274.0, 0.07, 140.0, engine.section.weld_m, 0.03)[None, :]
    braking = dataclasses.replace(paper.vehicles[1], tractive_torque_n_m=-6000.0)
    members, rows = engine.build([(paper.vehicles[0], None, None, 0), (braking, None, None, 0)])
    result = engine.run(members, rows, record_every=1, hardness_hv=hardness)
    law = paper.plasticity
    for m in range(2):
        rec = {k: v[m] for k, v in result.records.items()}
        inside = np.isfinite(rec["x_wheel_m"]) & (rec["x_wheel_m"] >= engine.section.start_m)
        margins = np.array(
            [
                plasticity.plastic_margins(
                    rec["p0_pa"][k],
                    rec["creep_force_n"][k] / rec["normal_force_n"][k],
                    rec["a_m"][k] / rec["b_m"][k],
                    np.interp(rec["x_contact_m"][k], x, hardness[0]),
                    members[m, layouts.MEMBER.friction_coefficient],
                    paper.rail.poisson_ratio,
                    1e6 * law.yield_intercept_mpa,
                    1e6 * law.yield_slope_mpa_per_hv,
                    1e6 * law.yield_standard_error_mpa,
                )
                for k in np.flatnonzero(inside)
            ]
        )
        for j, margin in enumerate(PLASTIC_MARGINS):
            assert result.summary[f"{margin}_max_ratio"][m] == pytest.approx(margins[:, j].max(), rel=1e-10), margin
            assert result.summary[f"{margin}_steps"][m] == np.count_nonzero(margins[:, j] > 1.0), margin
    # the braking wheel pulls the rail forwards: its traction ratio is negative and its limits differ
    assert result.records["creep_force_n"][1][5] < 0 < result.records["creep_force_n"][0][5]
