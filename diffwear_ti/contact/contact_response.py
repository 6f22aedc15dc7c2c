"""The contact models' quasi-static response to roughness (issue 8's yardstick, and docs/contact_models.png).

Roughness r(x) = amplitude cos(2 pi x / L), uniform across the width, a crest under the wheel, at fixed
approach: H(L) is the force change over k_H (the contact stiffness) and the amplitude. The elastic half-space
gives H = sin(ka)/(ka) (a the patch's semi-axis along the rail); the equivalent ellipse reproduces it to
first order; the paper's Hertz spring on the rigid wheel's envelope follows it at long waves (through the
least-squares curvature) but not below the patch length.
"""

import numpy as np

from ..engine import section_grid
from ..engine.layouts import CONTACT_ROW
from ..physics import equivalent_ellipse as ee
from ..physics.hertz import contact_modulus_pa, hertz_ellipse, wheel_rail_curvatures

GRID_HALF_LENGTH_M = 0.2
GRID_SPACING_M = 1e-4


def roughness_response(config, vehicle, wavelengths_m, amplitude_m=1e-8, table=None):
    """(half-space sin(ka)/(ka), equivalent ellipse H, Hertz + envelope H, a) at the vehicle's static load."""
    table = ee.transverse_table() if table is None else table
    rail = config.rail
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    load, radius = vehicle.static_wheel_load_n, vehicle.wheel_radius_m
    A, B = wheel_rail_curvatures(radius, 0.0, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    h = hertz_ellipse(load, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    delta, a = float(h["approach_m"]), float(h["a_m"])
    dx = GRID_SPACING_M
    x = np.arange(-GRID_HALF_LENGTH_M, GRID_HALF_LENGTH_M + 0.5 * dx, dx)

    def ellipse_force(z):
        return ee.optimal_patch(
            table, z, ee.cumulative_integral(z, dx), x[0], dx, delta, 0.0, radius, float(B), e_star, a, 0.0
        )

    base = ellipse_force(np.zeros_like(x))
    section = section_grid.SectionGeometry.from_config(config, 30.0)
    xs = section.section_x() - section.weld_m
    at_weld = int(np.argmin(np.abs(xs))) + section.row_margin_points
    flat_row = section_grid.contact_row(np.zeros(section.n_points), config, vehicle, section)
    d0 = (load / flat_row[CONTACT_ROW.hertz_constant, at_weld]) ** (2 / 3)
    ellipse, envelope = [], []
    for wavelength in np.asarray(wavelengths_m, dtype=np.float64):
        k = 2 * np.pi / wavelength
        patch = ellipse_force(amplitude_m * np.cos(k * x))
        ellipse.append((patch["force"] - base["force"]) / (base["stiffness"] * amplitude_m))
        row = section_grid.contact_row(amplitude_m * np.cos(k * xs), config, vehicle, section)
        force = row[CONTACT_ROW.hertz_constant, at_weld] * (d0 + row[CONTACT_ROW.zc_m, at_weld]) ** 1.5
        envelope.append((force - load) / (1.5 * load / d0 * amplitude_m))
    exact = np.sinc(2 * a / np.asarray(wavelengths_m))  # sin(ka)/(ka): np.sinc(u) = sin(pi u)/(pi u)
    return exact, np.array(ellipse), np.array(envelope), a
