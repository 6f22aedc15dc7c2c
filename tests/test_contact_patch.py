"""diffwear_ti.contact_patch, the quasi-static contact of one wheel on a given rail by either contact model: Hertz's
ellipse on a smooth rail, the equivalent ellipse's force against the elastic half-space (physics.halfspace_bem)
on a rough one, the peak pressure it does not resolve, and its refusals."""

import dataclasses

import numpy as np
import pytest

import diffwear_ti
from diffwear_ti import ParameterError
from diffwear_ti.physics import halfspace_bem as hb
from diffwear_ti.physics.hertz import hertz_ellipse, wheel_rail_curvatures

MODELS = ("hertz", "non_hertzian")
TOLERANCE = {"hertz": 1e-7, "non_hertzian": 5e-6}
"""Against Hertz's exact ellipse: the Hertz model's tabulated ellipse (hertz_ellipse_tabulated, within 1e-7); the
equivalent ellipse's transverse table (T(s) linear between 4001 points in ln s: its b is 2.4e-6 off)."""


def rail_grid(half_length_m=0.1, spacing_m=2e-5):
    return np.arange(-half_length_m, half_length_m + 0.5 * spacing_m, spacing_m)


@pytest.fixture(scope="module")
def loco(paper):
    return paper.vehicle("passenger_loco")


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("curvature_1_m, x_wheel_m", [(0.0, 1.23e-3), (-0.5, 0.0), (0.3, 0.0)])
def test_smooth_rail_is_hertz(paper, loco, model, curvature_1_m, x_wheel_m):
    """On a rail of constant curvature (flat under a wheel between grid points, a crest, a dip) both models are
    Hertz's contact of the rail's curvature: at Hertz's approach of the static load the load, a, b and p0, at
    the load the approach (see TOLERANCE), the patch centred under the wheel, and the centre-line pressure's
    integral Hertz's line load at y = 0, 3 N / (4 b) (1e-4: the trapezoid sum over the square-root edges, of order
    (dx / a)^1.5; 2.5e-5 measured)."""
    x = rail_grid()
    z = 0.5 * curvature_1_m * x**2
    A, B = wheel_rail_curvatures(loco.wheel_radius_m, curvature_1_m, paper.rail.crown_radius_m)
    exact = hertz_ellipse(loco.static_wheel_load_n, A, B, paper.rail.youngs_modulus_pa, paper.rail.poisson_ratio)
    exact = {k: float(v) for k, v in exact.items()}
    tolerance = TOLERANCE[model]
    at_approach = diffwear_ti.contact_patch(paper, loco, x, z, x_wheel_m, approach_m=exact["approach_m"], model=model)
    assert at_approach.model == model
    assert at_approach.normal_force_n == pytest.approx(loco.static_wheel_load_n, rel=tolerance)
    assert at_approach.a_m == pytest.approx(exact["a_m"], rel=tolerance)
    assert at_approach.b_m == pytest.approx(exact["b_m"], rel=tolerance)
    assert at_approach.peak_pressure_pa == pytest.approx(exact["p0_pa"], rel=tolerance)
    assert at_approach.centre_m == pytest.approx(x_wheel_m, abs=1e-9)
    line_load = np.trapezoid(at_approach.pressure_pa, at_approach.x_m)
    assert line_load == pytest.approx(0.75 * at_approach.normal_force_n / at_approach.b_m, rel=1e-4)
    at_load = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel_m, normal_load_n=loco.static_wheel_load_n, model=model
    )
    assert at_load.approach_m == pytest.approx(exact["approach_m"], rel=tolerance)
    assert at_load.normal_force_n == pytest.approx(loco.static_wheel_load_n, rel=1e-12)


def test_model_defaults_to_the_config_and_no_contact_is_zero(paper, loco):
    """Without ``model`` the config's contact.model answers; a wheel held clear of the rail carries nothing."""
    x = rail_grid()
    z = 2e-6 * np.cos(2 * np.pi * x / 0.01)
    ellipse = paper.replace(contact=dataclasses.replace(paper.contact, model="non_hertzian"))
    default = diffwear_ti.contact_patch(ellipse, loco, x, z, 0.0, normal_load_n=80e3)
    named = diffwear_ti.contact_patch(paper, loco, x, z, 0.0, normal_load_n=80e3, model="non_hertzian")
    assert default.model == "non_hertzian"
    assert default.peak_pressure_pa == named.peak_pressure_pa
    for model in MODELS:
        clear = diffwear_ti.contact_patch(paper, loco, x, z, 0.0, approach_m=-1e-5, model=model)
        assert clear.normal_force_n == 0.0 and clear.peak_pressure_pa == 0.0 and not np.any(clear.pressure_pa)
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.normal_force_n = 0.0


def wavy_rail(amplitude_m, wavelength_m):
    x = rail_grid()
    return x, amplitude_m * np.cos(2 * np.pi * x / wavelength_m)


@pytest.mark.parametrize("amplitude_m, wavelength_m", [(2e-6, 0.01), (10e-6, 0.07)])
@pytest.mark.parametrize("over", ["crest", "trough"])
def test_ellipse_force_is_the_half_space_force(paper, loco, amplitude_m, wavelength_m, over):
    """On a rail with 2 um waves of 10 mm or 10 um of 70 mm, the wheel over a crest or a trough: at the approach
    that carries the static load on the elastic half-space, the equivalent ellipse carries the same load within
    0.5 % (its load is exact to first order in the roughness; 0.04 % and 0.004 % measured), where the Hertz
    spring on the envelope is 2 % off on the short waves (studies/pressure_gap.py)."""
    x, z = wavy_rail(amplitude_m, wavelength_m)
    x_wheel = 0.0 if over == "crest" else 0.5 * wavelength_m
    load = loco.static_wheel_load_n
    bem = hb.wheel_on_rail(paper, loco, x, z, x_wheel, normal_load_n=load)
    ellipse = diffwear_ti.contact_patch(paper, loco, x, z, x_wheel, approach_m=bem.approach_m, model="non_hertzian")
    assert ellipse.normal_force_n == pytest.approx(load, rel=5e-3)


def test_ellipse_peak_pressure_is_low_on_short_waves(paper, loco):
    """The known gap: on 5 um waves of 10 mm with the wheel over a crest, the equivalent ellipse's peak pressure
    under the static load is 13 % below the elastic half-space's: it has the right load but Hertz's shape
    (the crest's local pressure, Westergaard's pi E* eps / L, is not in it). This is what the resolved pressure
    of the issue "The pressure the rail really feels" must close; the test holds the gap to be real (> 5 %)."""
    x, z = wavy_rail(5e-6, 0.01)
    load = loco.static_wheel_load_n
    bem = hb.wheel_on_rail(paper, loco, x, z, 0.0, normal_load_n=load)
    ellipse = diffwear_ti.contact_patch(paper, loco, x, z, 0.0, normal_load_n=load, model="non_hertzian")
    assert ellipse.peak_pressure_pa == pytest.approx(1.5 * load / (np.pi * ellipse.a_m * ellipse.b_m), rel=1e-12)
    assert 1.0 - ellipse.peak_pressure_pa / bem.peak_pressure_pa > 0.05


X = rail_grid(0.02, 1e-4)
BAD = [
    ({"config": "preset"}, "config"),
    ({"vehicle": "tram"}, "vehicle"),
    ({"vehicle": 3}, "vehicle"),
    ({"model": "kalker"}, "model"),
    ({"x_m": X[::-1]}, "x_m"),
    ({"x_m": np.append(X[:-1], X[-1] + 1e-5)}, "x_m"),
    ({"x_m": X[:2], "height_m": X[:2]}, "x_m"),
    ({"x_m": np.where(X == X[5], np.nan, X)}, "x_m"),
    ({"height_m": X[:-1]}, "height_m"),
    ({"height_m": np.full(X.size, np.inf)}, "height_m"),
    ({"x_wheel_m": 0.5}, "x_wheel_m"),
    ({"x_wheel_m": "middle"}, "x_wheel_m"),
    ({"normal_load_n": None}, "normal_load_n"),
    ({"approach_m": 1e-4}, "normal_load_n"),
    ({"normal_load_n": -1.0}, "normal_load_n"),
    ({"normal_load_n": None, "approach_m": np.nan}, "approach_m"),
]


@pytest.mark.parametrize("change, key", BAD, ids=[f"{key}-{i}" for i, (_, key) in enumerate(BAD)])
def test_bad_input_is_refused_naming_the_argument(paper, change, key):
    """Each bad argument raises ParameterError naming it (the wrong type, a non-uniform, reversed, short or
    non-finite grid, heights that do not match it, a wheel off the grid, neither or both of load and approach)."""
    arguments = {
        "config": paper,
        "vehicle": "passenger_loco",
        "x_m": X,
        "height_m": np.zeros_like(X),
        "x_wheel_m": 0.0,
        "normal_load_n": 98e3,
        "approach_m": None,
        "model": None,
    }
    arguments.update(change)
    positional = [arguments.pop(k) for k in ("config", "vehicle", "x_m", "height_m", "x_wheel_m")]
    with pytest.raises(ParameterError) as caught:
        diffwear_ti.contact_patch(*positional, **arguments)
    assert caught.value.key == key


@pytest.mark.parametrize("model", ["hertz", "non_hertzian"])
def test_resolved_pressure_is_the_ellipse_on_a_smooth_rail_and_keeps_the_load(paper, loco, model):
    """On a rail curved as a quadratic the relief left after the patch-scale fit is zero: the resolved pressure is
    the ellipse's (1e-9 of p0: rounding in the fit); on a wavy rail it moves pressure without changing the load
    (the centre-line pressure times the patch's local width pi b(x) / 2 sums to the same force, 1e-9)."""
    x = rail_grid()
    smooth = -0.5 * x**2 / 2.0  # a concave dip of 2 m radius
    load = loco.static_wheel_load_n
    plain = diffwear_ti.contact_patch(paper, loco, x, smooth, 0.0, normal_load_n=load, model=model)
    resolved = diffwear_ti.contact_patch(
        paper, loco, x, smooth, 0.0, normal_load_n=load, model=model, pressure="resolved"
    )
    assert np.max(np.abs(resolved.pressure_pa - plain.pressure_pa)) < 1e-9 * plain.peak_pressure_pa
    x, z = wavy_rail(3e-6, 0.01)
    plain = diffwear_ti.contact_patch(paper, loco, x, z, 0.0, normal_load_n=load, model=model)
    resolved = diffwear_ti.contact_patch(paper, loco, x, z, 0.0, normal_load_n=load, model=model, pressure="resolved")
    width = 0.5 * np.pi * plain.b_m * np.sqrt(np.maximum(1 - ((x - plain.centre_m) / plain.a_m) ** 2, 0.0))
    assert np.sum(resolved.pressure_pa * width) == pytest.approx(np.sum(plain.pressure_pa * width), rel=1e-9)
    assert resolved.peak_pressure_pa > 1.03 * plain.peak_pressure_pa  # over a crest: more


@pytest.mark.parametrize(
    "amplitude_m, wavelength_m, tolerance",
    [(1e-6, 0.01, 0.015), (3e-6, 0.01, 0.03), (5e-6, 0.01, 0.05), (10e-6, 0.07, 0.005), (20e-6, 0.07, 0.005)],
)
@pytest.mark.parametrize("phase", [0.0, 0.25, 0.5])
def test_resolved_peak_pressure_against_the_half_space(paper, loco, amplitude_m, wavelength_m, tolerance, phase):
    """The resolved pressure's peak against the half-space's (BEM), the equivalent ellipse at the static load:
    within 1.5 % on 1 um and 3 % on 3 um waves of 10 mm, 0.5 % on 10-20 um of 70 mm, with the wheel over a crest,
    a slope or a trough (the ellipse alone: 3 %, 8.5 % and 0.1 %); on 5 um of 10 mm within 5 % (the ellipse:
    13 %): a first-order correction on the ellipse's extent, the rest is the patch's own change of shape."""
    x, z = wavy_rail(amplitude_m, wavelength_m)
    x_wheel = phase * wavelength_m
    load = loco.static_wheel_load_n
    bem = hb.wheel_on_rail(paper, loco, x, z, x_wheel, normal_load_n=load)
    resolved = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel, normal_load_n=load, model="non_hertzian", pressure="resolved"
    )
    assert resolved.peak_pressure_pa == pytest.approx(bem.peak_pressure_pa, rel=tolerance)


def test_an_unknown_pressure_is_refused(paper, loco):
    x, z = wavy_rail(1e-6, 0.01)
    with pytest.raises(ParameterError, match="pressure"):
        diffwear_ti.contact_patch(paper, loco, x, z, 0.0, normal_load_n=1e5, pressure="exact")


@pytest.mark.parametrize("short_m, long_m, tolerance", [(3e-6, 10e-6, 0.03), (5e-6, 20e-6, 0.05)])
@pytest.mark.parametrize("x_wheel_m", [0.0, 0.005])
def test_resolved_pressure_on_both_wavelengths_at_load_and_at_approach(
    paper, loco, short_m, long_m, tolerance, x_wheel_m
):
    """A rail carrying both waves, 10 mm and 70 mm, the wheel over a crest and a trough of the short one:
    the resolved peak against the half-space's at the static load and at the half-space's approach, within the
    short wave's tolerance above (3 % with 3 um, 5 % with 5 um; 2.6 % and 4.0 % measured), and at that approach
    the force within 0.5 % of the load (0.24 % measured). The kernel's tabulated peak (physics.resolved_pressure,
    32 points of the patch) is held to the same."""
    from diffwear_ti.physics import resolved_pressure as rp
    from diffwear_ti.physics.hertz import contact_modulus_pa

    x = rail_grid()
    z = short_m * np.cos(2 * np.pi * x / 0.01) + long_m * np.cos(2 * np.pi * x / 0.07)
    load = loco.static_wheel_load_n
    bem = hb.wheel_on_rail(paper, loco, x, z, x_wheel_m, normal_load_n=load)
    at_load = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel_m, normal_load_n=load, model="non_hertzian", pressure="resolved"
    )
    at_approach = diffwear_ti.contact_patch(
        paper, loco, x, z, x_wheel_m, approach_m=bem.approach_m, model="non_hertzian", pressure="resolved"
    )
    assert at_load.peak_pressure_pa == pytest.approx(bem.peak_pressure_pa, rel=tolerance)
    assert at_approach.peak_pressure_pa == pytest.approx(bem.peak_pressure_pa, rel=tolerance)
    assert at_approach.normal_force_n == pytest.approx(load, rel=0.005)
    e_star = contact_modulus_pa(paper.rail.youngs_modulus_pa, paper.rail.poisson_ratio)
    modes = rp.tabulated_modes(
        rp.operator_table(),
        z,
        x[0],
        x[1] - x[0],
        at_load.a_m,
        at_load.b_m,
        at_load.centre_m,
        e_star,
        x_wheel_m,
        loco.wheel_radius_m,
    )
    ellipse_peak = 1.5 * load / (np.pi * at_load.a_m * at_load.b_m)
    assert rp.resolved_peak(modes, ellipse_peak) == pytest.approx(bem.peak_pressure_pa, rel=tolerance)


@pytest.mark.parametrize("wavelength_m", [0.01, 0.015, 0.02])
def test_the_resolved_wear_follows_the_half_space(paper, wavelength_m):
    """The wear a 1 um wave of 10-20 mm gets from traffic (contact/wear_transfer_reference.py: the wheel at 8 points
    over the wave, the driven locos' slip zone), its part in phase with the rail. The engine's wear of a step
    (wear.step_wear_volumes) under the resolved pressure, its slip zone on the patch whose ends the edge modes
    move, is 0.7-1.1 of the half-space's pressure on its own patch's slip zone (0.77-0.90 measured: the crests
    wear a little slower); under the ellipse's pressure and ends under 0.7 of it (0.26-0.45): where the trailing
    end is decides the wear of such a wave, and the ellipse's is not where the half-space's is."""
    from diffwear_ti.contact import wear_transfer_reference as reference

    loco = paper.vehicle("passenger_loco")
    constants, creepage = reference.driven_setup(paper, loco)
    transfer = {
        model: in_phase
        for model, (in_phase, _) in reference.wear_transfer(
            paper, loco, wavelength_m, 1e-6, 8, constants, creepage
        ).items()
    }
    assert 0.7 < transfer["resolved"] / transfer["BEM"] < 1.1
    assert transfer["ellipse"] < 0.7 * transfer["BEM"]
