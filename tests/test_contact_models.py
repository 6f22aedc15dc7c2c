"""The non-Hertzian contact (the equivalent ellipse of Barber's theorem): Hertz on a smooth rail, the elastic
half-space's response to roughness, the Taichi twin, the engine against the reference passage, no growth of
short waves without the post-filter, and the Fig. 13 answers beside the paper's model."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import tomllib

from diffwear_ti.engine import layouts, section_grid
from diffwear_ti.physics import equivalent_ellipse as ee
from diffwear_ti.physics import static_contact
from diffwear_ti.physics.hertz import contact_modulus_pa, hertz_ellipse, wheel_rail_curvatures

E, NU = 210e9, 0.3
E_STAR = contact_modulus_pa(E, NU)
STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def table():
    return ee.transverse_table()


def grid(half_length_m=0.2, dx_m=1e-4):
    x = np.arange(-half_length_m, half_length_m + 0.5 * dx_m, dx_m)
    return x, x[0], dx_m


@pytest.mark.parametrize(
    "curvature_a, curvature_b", [(1.087, 1.667), (0.833, 1.667), (1.087, 0.1667), (1.667, 1.667), (5.0, 0.5)]
)
def test_punch_stiffness_is_the_hertz_contact_stiffness(curvature_a, curvature_b):
    """kappa(b/a) E* a, the elliptical flat punch's stiffness, is Hertz's dP/d delta = 1.5 P / delta of the same
    ellipse (Hertz's own formulas: an independent path through the eccentricity), to rounding."""
    h = hertz_ellipse(80e3, curvature_a, curvature_b, E, NU)
    a, b = float(h["a_m"]), float(h["b_m"])
    stiffness = float(ee.punch_stiffness_ratio(b / a)) * E_STAR * a
    assert stiffness == pytest.approx(1.5 * 80e3 / float(h["approach_m"]), rel=1e-10)
    assert float(ee.punch_stiffness_ratio(1.0)) == pytest.approx(2.0, rel=1e-14)  # the circle: 2 a E*


def test_transverse_table_is_the_maximum(table):
    """T(s) = max over t of kappa(s sqrt t)(1 - t), against SciPy's bounded search, and dT/ds against the
    table's own differences (table spacing: the 1e-5 of linear interpolation)."""
    from scipy.optimize import minimize_scalar

    for s in (0.01, 0.3, 1.0, 2.7, 40.0):
        best = minimize_scalar(
            lambda u, s=s: -float(ee.punch_stiffness_ratio(s * np.sqrt(np.exp(u)))) * (1 - np.exp(u)),
            bounds=(-40, -1e-12),
            method="bounded",
            options={"xatol": 1e-12},
        )
        t_value, t_slope, beta, kappa = ee.table_at(table, s)
        assert t_value == pytest.approx(-best.fun, rel=1e-6)
        h = 1e-3 * s
        numeric = (ee.table_at(table, s + h)[0] - ee.table_at(table, s - h)[0]) / (2 * h)
        assert t_slope == pytest.approx(numeric, rel=1e-3)
        assert kappa == pytest.approx(float(ee.punch_stiffness_ratio(beta)), rel=1e-6)  # both interpolated


@pytest.mark.parametrize("rail_curvature", [0.0, 0.4, -0.6])
@pytest.mark.parametrize("wheel_radius, crown_radius", [(0.46, 0.3), (0.6, 0.3), (0.42, 3.0)])
def test_smooth_rail_is_hertz(table, rail_curvature, wheel_radius, crown_radius):
    """On a rail of constant curvature the equivalent ellipse is Hertz's: over approaches giving 20-200 kN,
    the force-approach law, the semi-axes and the peak pressure within 1e-4 (the table's interpolation; the
    requirement is 2 %), centred on the wheel's contact point."""
    x, x0, dx = grid()
    z = 0.5 * rail_curvature * x**2
    s = ee.cumulative_integral(z, dx)
    A, B = wheel_rail_curvatures(wheel_radius, rail_curvature, crown_radius)
    for load in (20e3, 80e3, 200e3):
        h = hertz_ellipse(load, A, B, E, NU)
        p = ee.optimal_patch(
            table,
            z,
            s,
            x0,
            dx,
            float(h["approach_m"]),
            0.0,
            wheel_radius,
            float(B),
            E_STAR,
            0.7 * float(h["a_m"]),
            1e-3,
        )
        assert p["force"] == pytest.approx(load, rel=1e-4)
        assert p["a"] == pytest.approx(float(h["a_m"]), rel=1e-4)
        assert p["b"] == pytest.approx(float(h["b_m"]), rel=1e-4)
        assert 1.5 * p["force"] / (np.pi * p["a"] * p["b"]) == pytest.approx(float(h["p0_pa"]), rel=1e-4)
        assert abs(p["xc"]) < 1e-6  # from a 1 mm guess: the fixed point closes by R Z'' per iteration
        assert p["stiffness"] == pytest.approx(1.5 * load / float(h["approach_m"]), rel=1e-4)


CONTACT_ROW = layouts.CONTACT_ROW


def test_roughness_response_is_the_elastic_half_space(table):
    """Roughness uniform across the width, wavelength L = 5-200 mm, a crest under the wheel: the equivalent
    ellipse's response H(L) is the half-space's sin(ka)/(ka) within 0.02 (-0.22 near L = 10 mm for this
    wheel: inverted, not removed). The paper's Hertz spring on the rigid wheel's envelope
    follows it at long waves (the least-squares curvature over the contact length), but has no inverted lobe
    and passes more than all of the 5-8 mm waves."""
    from diffwear_ti import preset
    from diffwear_ti.contact.contact_response import roughness_response

    config = preset()
    wavelengths = np.geomspace(0.005, 0.2, 30)
    exact, ellipse, envelope, _a = roughness_response(
        config, config.vehicle("passenger_loco"), wavelengths, table=table
    )
    assert np.max(np.abs(ellipse - exact)) < 0.02
    near_10 = np.argmin(np.abs(wavelengths - 0.01))
    assert ellipse[near_10] < -0.15
    short = wavelengths < 0.008
    assert np.all(envelope[short] > 0.8) and np.max(np.abs(envelope - exact)) > 1.0


@pytest.fixture(scope="module")
def nh_config(paper):
    return paper.replace(contact=dataclasses.replace(paper.contact, model="non_hertzian"))


def test_taichi_twin_equals_the_reference(taichi_cpu, table, nh_config):
    """contact_force_ti on a rough, dipped row equals contact_force (NumPy) at 1e-9 over wheel positions and
    approaches, loss of contact included."""
    import taichi as ti

    config = nh_config
    section = section_grid.SectionGeometry.from_config(config, 30.0)
    xs = section.section_x()
    vehicle = config.vehicle("passenger_loco")
    profile = 3e-6 * np.sin(2 * np.pi * xs / 0.011) - 1e-4 * np.exp(-(((xs - section.weld_m) / 0.04) ** 2))
    row = section_grid.contact_row(profile, config, vehicle, section)
    x0, dx = section.row_x0_m, section.grid_spacing_m
    positions = section.weld_m + np.linspace(-0.08, 0.08, 17)
    approaches = np.array([-2e-5, 2e-5, 1e-4, 3e-4])
    cases = np.array([(x, d) for x in positions for d in approaches])
    rows_dev = ti.ndarray(ti.f64, (1,) + row.shape)
    rows_dev.from_numpy(row[None])
    table_dev = ti.ndarray(ti.f64, table.shape)
    table_dev.from_numpy(table)
    cases_dev = ti.ndarray(ti.f64, cases.shape)
    cases_dev.from_numpy(cases)
    out = ti.ndarray(ti.f64, (cases.shape[0], 4))
    a_guess = float(static_contact.static_patch(config, vehicle)["a_m"])
    compliance = 2e-9

    @ti.kernel
    def run(
        rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
        table: ti.types.ndarray(dtype=ti.f64, ndim=2),
        cases: ti.types.ndarray(dtype=ti.f64, ndim=2),
        out: ti.types.ndarray(dtype=ti.f64, ndim=2),
    ):
        for i in range(cases.shape[0]):
            p = ee.ProfileRow(r=0, height=CONTACT_ROW.height_m, integral=CONTACT_ROW.height_integral_m2, x0=x0, dx=dx)
            patch = ee.contact_force_ti(
                table,
                rows,
                p,
                cases[i, 1],
                compliance,
                cases[i, 0],
                vehicle.wheel_radius_m,
                rows[0, CONTACT_ROW.curvature_b_1_m, 0],
                E_STAR,
                a_guess,
                cases[i, 0],
                5e4,
            )
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = patch.force, patch.a, patch.b, patch.xc

    run(rows_dev, table_dev, cases_dev, out)
    got = out.to_numpy()
    for (x, d), (force, a, b, xc) in zip(cases, got):
        ref = ee.contact_force(
            table,
            row[CONTACT_ROW.height_m],
            row[CONTACT_ROW.height_integral_m2],
            x0,
            dx,
            d,
            compliance,
            x,
            vehicle.wheel_radius_m,
            row[CONTACT_ROW.curvature_b_1_m, 0],
            E_STAR,
            a_guess,
            x,
            5e4,
        )
        assert force == pytest.approx(ref["force"], rel=1e-9, abs=1e-6)
        if ref["force"] > 0:
            assert (a, b, xc) == pytest.approx((ref["a"], ref["b"], ref["xc"]), rel=1e-9)
    assert np.any(got[:, 0] == 0.0) and np.any(got[:, 0] > 8e4)


@pytest.mark.parametrize("case", ["smooth", "dipped_weld", "short_waves"])
def test_engine_matches_the_reference_passage(taichi_cpu, nh_config, case):
    """The kernel's non-Hertzian passage against the float64 Newmark reference with the same contact: the
    force within 1 % of its dynamic part (as for Hertz), on a smooth rail, a 10 mrad dipped weld and 2 um
    waves of 10 mm."""
    from diffwear_ti.contact.reference import run_reference_passage
    from diffwear_ti.engine.host import DynamicsEngine
    from diffwear_ti.physics import profiles

    engine = DynamicsEngine(nh_config)
    x = engine.section.section_x()
    profile = {
        "smooth": None,
        "dipped_weld": profiles.dipped_weld(x, engine.section.weld_m, 0.01, 0.5),
        "short_waves": 2e-6 * np.sin(2 * np.pi * (x - x[0]) / 0.01),
    }[case]
    vehicle = nh_config.vehicle("passenger_loco")
    members, rows = engine.build([(vehicle, profile, None)])
    result = engine.run(members, rows)
    ref = run_reference_passage(
        engine.track,
        members[0],
        rows[0],
        engine.section.row_x0_m,
        engine.section.grid_spacing_m,
        engine.dt_s,
        contact_model="non_hertzian",
        contact_modulus_pa=E_STAR,
    )
    section = result.records["x_wheel_m"][0] >= engine.section.start_m
    force, ref_force = result.records["normal_force_n"][0][section], ref["normal_force_n"][section]
    dynamic = np.sqrt(np.mean((ref_force - vehicle.static_wheel_load_n) ** 2))
    assert np.sqrt(np.mean((force - ref_force) ** 2)) < 0.01 * dynamic
    assert np.allclose(result.records["a_m"][0][section], ref["a_m"][section], rtol=1e-3)


def rough_rail_csv(path, seed=7, rms_m=1e-6):
    """A 1 m rail with seeded random roughness of 1 um RMS over wavelengths 2-200 mm (position mm, height mm)."""
    dx = 2e-4
    x = np.arange(0.0, 1.0 + 0.5 * dx, dx)
    rng = np.random.default_rng(seed)
    spectrum = np.fft.rfft(rng.normal(size=x.size))
    k = np.fft.rfftfreq(x.size, dx)
    spectrum[(k < 1 / 0.2) | (k > 1 / 0.002)] = 0.0
    z = np.fft.irfft(spectrum, n=x.size)
    np.savetxt(path, np.c_[1e3 * x, 1e3 * rms_m * z / z.std()], delimiter=",")
    return x


def band_growth(x, initial, final, shortest_m, longest_m):
    """RMS ratio final/initial of the profile's content between two wavelengths (trend and mean removed)."""

    def spectrum(z):
        z = z - np.polyval(np.polyfit(x, z, 1), x)
        return np.abs(np.fft.rfft(z * np.hanning(z.size)))

    k = np.fft.rfftfreq(x.size, x[1] - x[0])
    band = (k > 1 / longest_m) & (k <= 1 / shortest_m)
    return np.sqrt(np.sum(spectrum(final)[band] ** 2) / np.sum(spectrum(initial)[band] ** 2))


def rough_rail_run(tmp_path, model, mgt, pressure="ellipse"):
    from diffwear_ti.commands.configs import default_study_data
    from diffwear_ti.config.study_config import Config
    from diffwear_ti.study.run import run_study

    x = rough_rail_csv(tmp_path / "rough.csv")
    data = default_study_data()
    data["variant"] = [{"name": "rough", "geometry_model": "csv", "geometry_csv": str(tmp_path / "rough.csv")}]
    data["contact"]["model"] = model
    data["contact"]["pressure"] = pressure
    data.setdefault("wear", {})["contact_filter"] = False
    data["study"] = {"total_mgt": mgt}
    result = run_study(Config.from_dict(data))
    return x, result


def test_no_post_filter_needed(taichi_cpu, tmp_path):
    """non_hertzian, no contact filter, a flat rail with 1 um seeded random roughness under the two locos for
    150 MGT: no wavelength below 2 a0 (12 mm) grows (its content shrinks), contact is never lost. The paper's
    Hertz spring without the filter lets the same roughness grow tenfold within 30 MGT."""
    x, result = rough_rail_run(tmp_path, "non_hertzian", 150.0)
    initial, final = result.profiles_m[0, 0], result.profiles_m[-1, 0]
    for shortest, longest in ((0.002, 0.006), (0.006, 0.012)):
        assert band_growth(x, initial, final, shortest, longest) < 1.0
    assert result.diagnostics["loss_of_contact"].max() == 0.0
    x, hertz = rough_rail_run(tmp_path, "hertz", 30.0)
    assert band_growth(x, hertz.profiles_m[0, 0], hertz.profiles_m[-1, 0], 0.006, 0.012) > 10.0


def test_no_post_filter_needed_with_the_resolved_pressure(taichi_cpu, tmp_path):
    """The same rough rail under the pressure resolved on the profile (contact.pressure 'resolved'), no contact
    filter, 150 MGT in steps of 1 MGT: no variant runs away, its 2-6 mm content falls to under 0.3 of itself (0.20
    measured; the ellipse's pressure: 0.095. The wear fit reads the relief smoothed, so below 3 mm the ellipse's
    pressure does most of the wearing, and the 1.5-3 mm content creeps back after 60 MGT, as it does under the
    ellipse's), its 6-12 and 12-25 mm content to under a tenth (0.02: the crests wear nearer the half-space's
    rate; the ellipse's pressure leaves 0.05 and 0.04)."""
    x, result = rough_rail_run(tmp_path, "non_hertzian", 150.0, pressure="resolved")
    initial, final = result.profiles_m[0, 0], result.profiles_m[-1, 0]
    assert result.mgt[-1] == 150.0 and np.all(result.diagnostics["runaway_cause"] == 0)
    assert band_growth(x, initial, final, 0.002, 0.006) < 0.3
    for shortest, longest in ((0.006, 0.012), (0.012, 0.025)):
        assert band_growth(x, initial, final, shortest, longest) < 0.1


FIG13_MAGNITUDES_HV = [60.0, 140.0]
"""The Figure 13 grid's least and largest Delta: each point of the grid is run as it is in the whole grid, bit for bit
(the wear steps are fixed, no point's passage depends on another's), so the checks below hold on these eight points
as they did on all 20, at two fifths of the cost."""


def fig13_run(model, pressure="ellipse", contact_filter=True):
    """The paper's Figure 13 grid (its four lambda, Delta at FIG13_MAGNITUDES_HV) after 50 MGT by the contact model
    given."""
    from diffwear_ti.runs.runner import run_configs

    data = tomllib.loads((STUDIES / "fig13.toml").read_text())
    data["sweep"]["variant.magnitude_hv"] = FIG13_MAGNITUDES_HV
    data["contact"]["model"] = model
    data["contact"]["pressure"] = pressure
    data.setdefault("wear", {})["contact_filter"] = contact_filter
    return run_configs(data)


@pytest.fixture(scope="module")
def fig13_paper_model(taichi_cpu):
    """Figure 13 by the paper's model: Hertz with its contact filter."""
    return fig13_run("hertz")


def fig13_ratios(result, paper_model):
    """{metric: ratio to the paper's model at 50 MGT} and the variation lengths (m) of the points."""
    lengths = np.array(paper_model.swept["variant.variation_length_m"])
    return {
        metric: result.metrics[metric][-1] / paper_model.metrics[metric][-1]
        for metric in ("vertical_deviation_mm", "max_gradient_mrad")
    }, lengths


def test_fig13_agrees_with_the_paper_model_for_long_repairs(fig13_paper_model):
    """The paper's Fig. 13 points after 50 MGT: with contact.model 'non_hertzian' (the contact filter as by
    default), the vertical deviation and the gradient of every lambda >= 30 mm point lie within 15 % of the
    Hertz model's with the filter."""
    ratios, lengths = fig13_ratios(fig13_run("non_hertzian"), fig13_paper_model)
    assert np.count_nonzero(lengths >= 0.03) == 3 * len(FIG13_MAGNITUDES_HV)
    for metric, ratio in ratios.items():
        assert np.all(np.abs(ratio[lengths >= 0.03] - 1.0) < 0.15), (metric, ratio)


def test_fig13_by_the_resolved_pressure_without_the_filter(fig13_paper_model):
    """Figure 13 by the resolved pressure (non_hertzian, contact.pressure 'resolved') with no contact filter,
    against the paper's model: nothing runs away; lambda >= 50 mm lies within 10 % of it (deviation 1.02-1.06,
    gradient 0.97-1.00 measured); lambda = 30 mm's gradients within 15 % (0.86-0.89), its deviation 12-20 % below
    (0.83-0.86: waves of 10-40 mm wear 1.25-3.5 times faster than under the ellipse's pressure, nearer the
    half-space's rate, and faster than the filtered Hertz model lets them; docs/model.md section 3b); lambda = 10
    mm's deviation within 25 % (1.02-1.14)."""
    result = fig13_run("non_hertzian", pressure="resolved", contact_filter=False)
    assert np.all(result.diagnostics["runaway_cause"] == 0)
    ratios, lengths = fig13_ratios(result, fig13_paper_model)
    deviation, gradient = ratios["vertical_deviation_mm"], ratios["max_gradient_mrad"]
    long_, at_30, at_10 = lengths >= 0.05, np.isclose(lengths, 0.03), np.isclose(lengths, 0.01)
    assert np.all(np.abs(deviation[long_] - 1.0) < 0.10) and np.all(np.abs(gradient[long_] - 1.0) < 0.10)
    assert np.all(np.abs(gradient[at_30] - 1.0) < 0.15), gradient
    assert np.all((deviation[at_30] > 0.80) & (deviation[at_30] < 0.88)), deviation
    assert np.all(np.abs(deviation[at_10] - 1.0) < 0.25), deviation
