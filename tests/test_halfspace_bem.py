"""The elastic half-space reference (physics.halfspace_bem) against what nobody here chose: the integral of 1/r it
is built on, the direct sum its FFT replaces, Hertz's ellipse, Westergaard's wave in full contact, and its own
two ways of being driven (at a load, at an approach)."""

import numpy as np
import pytest

from diffwear_ti.physics import halfspace_bem as hb
from diffwear_ti.physics.hertz import contact_modulus_pa, hertz_ellipse, wheel_rail_curvatures

HERTZ_CELLS = (97, 73)
HERTZ_EXTENT = (1.4, 1.3)
"""A grid of a / 34 by b / 28 cells; the patch's edges fall between cell centres (at 0.29 and 0.69 of a cell)."""


@pytest.fixture(scope="module")
def wheel(paper):
    """The paper's passenger wheel on its rail: (config, vehicle, Hertz's solution at the static load)."""
    vehicle = paper.vehicle("passenger_loco")
    rail = paper.rail
    A, B = wheel_rail_curvatures(vehicle.wheel_radius_m, 0.0, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    solution = hertz_ellipse(vehicle.static_wheel_load_n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    return paper, vehicle, {k: float(v) for k, v in solution.items()}


@pytest.fixture(scope="module")
def flat_rail():
    x = np.linspace(-0.05, 0.05, 2001)
    return x, np.zeros_like(x)


@pytest.fixture(scope="module")
def hertz_contact(wheel, flat_rail):
    config, vehicle, _ = wheel
    return hb.wheel_on_rail(
        config,
        vehicle,
        *flat_rail,
        0.0,
        normal_load_n=vehicle.static_wheel_load_n,
        cells=HERTZ_CELLS,
        extent=HERTZ_EXTENT,
    )


def ray_length(theta, u_m, v_m, half_x, half_y):
    """From (u, v) inside or on the rectangle |x| <= half_x, |y| <= half_y, the distance to its edge along theta."""
    c, s = np.cos(theta), np.sin(theta)
    along_x = ((half_x if c > 0 else -half_x) - u_m) / c if abs(c) > 1e-15 else np.inf
    along_y = ((half_y if s > 0 else -half_y) - v_m) / s if abs(s) > 1e-15 else np.inf
    return max(min(along_x, along_y), 0.0)


@pytest.mark.parametrize("u_m, v_m", [(0.0, 0.0), (0.2e-3, -0.1e-3), (0.5e-3, 0.1e-3), (1e-3, 0.0), (3e-3, -2e-3)])
def test_love_coefficient_is_the_integral_of_one_over_r(u_m, v_m):
    """Love's closed form is the integral of 1/r over the rectangle (1 mm by 0.6 mm) seen from inside, from its
    edge and from outside, against SciPy's adaptive quadrature (1e-8: the quadrature's tolerance): in polar
    coordinates about the point where it lies on the rectangle (the integral of 1/r is that of the ray's
    length over the angle), directly where it lies outside."""
    from scipy.integrate import dblquad, quad

    half_x, half_y = 0.5e-3, 0.3e-3
    if abs(u_m) <= half_x and abs(v_m) <= half_y:
        corners = sorted(
            np.mod(np.arctan2(sy * half_y - v_m, sx * half_x - u_m), 2 * np.pi) for sx in (-1, 1) for sy in (-1, 1)
        )
        exact, _ = quad(
            ray_length,
            0.0,
            2 * np.pi,
            args=(u_m, v_m, half_x, half_y),
            points=corners,
            epsabs=0.0,
            epsrel=1e-12,
            limit=200,
        )
    else:
        exact, _ = dblquad(
            lambda y, x: 1.0 / np.hypot(u_m - x, v_m - y), -half_x, half_x, -half_y, half_y, epsabs=0.0, epsrel=1e-11
        )
    assert float(hb.love_rectangle(u_m, v_m, half_x, half_y)) == pytest.approx(exact, rel=1e-8)


def test_fft_displacement_is_the_direct_sum():
    """The zero-padded FFT convolution is the linear one: every cell's displacement equals the sum over all cells
    of Love's coefficient times the pressure (to rounding, 1e-12 of the largest)."""
    rng = np.random.default_rng(3)
    x, y = 1e-4 * np.arange(9), 1.5e-4 * np.arange(7)
    space = hb.HalfSpace(x, y, 1e11)
    pressure = rng.uniform(0.0, 1e9, space.shape)
    u = x[:, None, None, None] - x[None, None, :, None]
    v = y[None, :, None, None] - y[None, None, None, :]
    coefficients = hb.love_rectangle(u, v, 0.5e-4, 0.75e-4) / (np.pi * 1e11)
    direct = np.einsum("ijkl,kl->ij", coefficients, pressure)
    assert np.max(np.abs(space.displacement(pressure) - direct)) < 1e-12 * np.max(np.abs(direct))


def test_hertz_ellipse(wheel, hertz_contact):
    """The passenger wheel (R 0.46 m, 98.1 kN, rail crown 0.3 m) on a flat rail is Hertz's contact: the semi-axes,
    the peak pressure and the approach within 0.5 % (the discretisation: the patch's edges resolved to cells of
    a / 34 and b / 28; the measured errors are 0.21 % (a) and below), the contact area to the cells' staircase (2 %),
    and complementarity holds (no pressure below zero; gap zero under pressure, open outside)."""
    _, vehicle, exact = wheel
    c = hertz_contact
    assert c.a_m == pytest.approx(exact["a_m"], rel=5e-3)
    assert c.b_m == pytest.approx(exact["b_m"], rel=5e-3)
    assert c.peak_pressure_pa == pytest.approx(exact["p0_pa"], rel=5e-3)
    assert c.approach_m == pytest.approx(exact["approach_m"], rel=5e-3)
    assert c.contact_area_m2 == pytest.approx(np.pi * exact["a_m"] * exact["b_m"], rel=2e-2)
    assert c.normal_force_n == pytest.approx(vehicle.static_wheel_load_n, rel=1e-12)
    assert abs(c.centre_m) < 1e-9
    contact = c.pressure_pa > 0.0
    assert np.all(c.pressure_pa >= 0.0)
    assert np.max(np.abs(c.gap_m[contact])) < 1e-6 * exact["approach_m"]
    assert np.min(c.gap_m[~contact]) > -1e-6 * exact["approach_m"]


def test_westergaard_wave_in_full_contact(wheel, flat_rail):
    """A wave eps cos(2 pi x / L) on the rail, L = a / 3 (7 waves along the patch), changes the pressure inside
    the patch by Westergaard's full-contact answer p* cos(2 pi x / L), p* = pi E* eps / L (Westergaard, J. Appl.
    Mech. 6 (1939) A49-A53; Johnson, Contact Mechanics, section 13.2), at the same approach. Fitted over the
    middle 60 % of the patch beside a smooth even change of the patch (1, x^2, x^4); within 2 % (the wave on
    13 cells a wavelength: 0.6 % measured; the patch's width, 14 wavelengths, makes it two-dimensional)."""
    config, vehicle, exact = wheel
    rail = config.rail
    wavelength, eps = exact["a_m"] / 3.0, 0.5e-6
    x = np.linspace(flat_rail[0][0], flat_rail[0][-1], 20001)
    solve = {"approach_m": exact["approach_m"], "cells": (129, 73), "extent": (1.37, 1.27)}
    smooth = hb.wheel_on_rail(config, vehicle, x, np.zeros_like(x), 0.0, **solve)
    wavy = hb.wheel_on_rail(config, vehicle, x, eps * np.cos(2 * np.pi * x / wavelength), 0.0, **solve)
    change = wavy.centre_line_pressure_pa - smooth.centre_line_pressure_pa
    middle = np.abs(smooth.x_m) < 0.6 * exact["a_m"]
    k, xs = 2 * np.pi / wavelength, smooth.x_m[middle]
    basis = np.column_stack([np.cos(k * xs), np.sin(k * xs), np.ones_like(xs), xs**2, xs**4])
    fit, *_ = np.linalg.lstsq(basis, change[middle], rcond=None)
    amplitude = np.pi * contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio) * eps / wavelength
    assert fit[0] == pytest.approx(amplitude, rel=2e-2)
    assert abs(fit[1]) < 1e-3 * amplitude  # a crest under the wheel: no odd part
    assert np.max(np.abs(change[middle] - basis @ fit)) < 0.02 * amplitude


def test_load_and_approach_agree(wheel, flat_rail, hertz_contact):
    """Solved at the approach the load's solve found, the contact carries that load back (1e-6: the solves stop
    at a 1e-10 change of the pressure) with the same patch."""
    config, vehicle, _ = wheel
    again = hb.wheel_on_rail(
        config, vehicle, *flat_rail, 0.0, approach_m=hertz_contact.approach_m, cells=HERTZ_CELLS, extent=HERTZ_EXTENT
    )
    assert again.normal_force_n == pytest.approx(vehicle.static_wheel_load_n, rel=1e-6)
    assert np.array_equal(again.pressure_pa > 0.0, hertz_contact.pressure_pa > 0.0)
    assert again.a_m == pytest.approx(hertz_contact.a_m, rel=1e-6)
