"""The quasi-static contact of one wheel on a given rail profile, by either contact model (``contact.model``).

:func:`contact_patch` answers at a normal load or at an approach delta (m: the wheel's lowest point stands at
height -delta, the rail's heights Z measured up from the same datum), with the centre-line pressure on the
profile's grid:

- ``hertz`` (the paper's, docs/model.md section 3): the Hertz spring N = C_H (delta + z_c)^1.5 on the rigid
  wheel's envelope z_c over the profile, the contact point at X + S, and the Hertz ellipse of the rail's
  least-squares curvature over the static contact length at that point: the steps of the engine's NumPy
  reference (:func:`diffwear_ti.engine.section_grid.contact_row`), with the profile's own grid as the row's;
- ``non_hertzian`` (docs/model.md section 3a): the equivalent ellipse of Barber's maximum-load theorem on the
  profile (:mod:`diffwear_ti.physics.equivalent_ellipse`), iterated to convergence from the Hertz patch; at a
  load, the approach by Newton on the convex load-approach law.

Both give an elliptical pressure, p0 sqrt(1 - (x - centre)^2 / a^2) on the centre line, p0 = 3 N / (2 pi a b).
Beyond the grid's ends the rail continues at the end heights (as in the engine).
"""

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from ..config.options import BY_KEY
from ..config.study_config import Config
from ..config.vehicle import Vehicle
from ..core.constants import contact_modulus_pa
from ..core.errors import ParameterError
from ..engine.section_grid import SEARCH_HALF_WIDTH_M
from ..physics import equivalent_ellipse as ee
from ..physics import geometry, hertz
from ..physics.resolved_pressure import resolved_pressure
from ..physics.static_contact import MAX_CONCAVITY_OF_WHEEL, static_patch

UNIFORM_GRID_TOLERANCE = 1e-6
"""The largest departure of a grid step from the mean step, relative, that still counts as a uniform grid."""

RELATIVE_TOLERANCE = 1e-12
"""The equivalent ellipse's iterations stop where the patch (and, at a load, the force) changes by less."""

MAX_ITERATIONS = 50


@dataclass(frozen=True)
class ContactPatch:
    """One wheel's quasi-static contact: the model, the normal force (N) and approach (m), the pressure on the
    centre line at the profile's grid points x_m (Pa), its peak (Pa), the semi-axes along (a) and across (b)
    the rail (m) and the patch's centre along the rail (m). Without contact the force, pressure and semi-axes
    are zero and the centre is the rigid wheel's contact point."""

    model: str
    normal_force_n: float
    approach_m: float
    x_m: np.ndarray
    pressure_pa: np.ndarray
    peak_pressure_pa: float
    a_m: float
    b_m: float
    centre_m: float


PRESSURES = ("ellipse", "resolved")
"""The centre-line pressure: the patch's ellipse, or resolved on the profile (physics.resolved_pressure)."""


def contact_patch(
    config, vehicle, x_m, height_m, x_wheel_m, *, normal_load_n=None, approach_m=None, model=None, pressure="ellipse"
):
    """The contact of ``vehicle``'s wheel (a :class:`Vehicle`, or the name of one of ``config``'s) with its centre
    above x_wheel_m (m) on the rail of ``config`` whose height is height_m (m, up positive) on the uniform grid
    x_m (m), at exactly one of normal_load_n (N, > 0) and approach_m (m), by ``model`` (default
    ``config.contact.model``), its centre-line pressure the patch's ellipse or (``pressure="resolved"``) the
    ellipse's plus the half-space response to the relief inside the patch, the force kept. Returns a
    :class:`ContactPatch`; bad input raises ParameterError naming the argument, before anything is computed."""
    if pressure not in PRESSURES:
        raise ParameterError("pressure", f"must be one of {', '.join(PRESSURES)}, got {pressure!r}")
    config, vehicle, model = _checked_setup(config, vehicle, model)
    patch = _contact_patch(config, vehicle, x_m, height_m, x_wheel_m, normal_load_n, approach_m, model)
    if pressure == "ellipse" or patch.normal_force_n <= 0.0:
        return patch
    rail = config.rail
    resolved, _ = resolved_pressure(
        patch.x_m,
        np.asarray(height_m, dtype=np.float64),
        patch.a_m,
        patch.b_m,
        patch.centre_m,
        patch.peak_pressure_pa,
        contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio),
        float(x_wheel_m),
        vehicle.wheel_radius_m,
    )
    return dataclasses.replace(patch, pressure_pa=resolved, peak_pressure_pa=float(resolved.max()))


def _contact_patch(config, vehicle, x_m, height_m, x_wheel_m, normal_load_n, approach_m, model):
    """The contact of a checked config, vehicle and model (_checked_setup) on the rail given, the rest checked
    here."""
    x, z = _checked_profile(x_m, height_m)
    x_wheel_m = _checked_number("x_wheel_m", x_wheel_m)
    if not x[0] <= x_wheel_m <= x[-1]:
        raise ParameterError("x_wheel_m", f"{x_wheel_m:g} m lies outside the grid x_m [{x[0]:g}, {x[-1]:g}] m")
    if (normal_load_n is None) == (approach_m is None):
        raise ParameterError("normal_load_n", "give exactly one of normal_load_n and approach_m")
    if normal_load_n is not None:
        normal_load_n = _checked_number("normal_load_n", normal_load_n)
        if normal_load_n <= 0.0:
            raise ParameterError("normal_load_n", f"must be > 0, got {normal_load_n:g} N")
    else:
        approach_m = _checked_number("approach_m", approach_m)
    spring = _hertz_spring(config, vehicle, x, z, x_wheel_m)
    if model == "hertz":
        return _hertz_patch(spring, x, normal_load_n, approach_m)
    return _ellipse_patch(config, vehicle, x, z, x_wheel_m, spring, normal_load_n, approach_m)


# ---------------------------------------------------------------- the checks


def _checked_setup(config, vehicle, model):
    if not isinstance(config, Config):
        raise ParameterError("config", f"must be a diffwear_ti.Config, got {type(config).__name__}")
    if isinstance(vehicle, str):
        names = [v.name for v in config.vehicles]
        if vehicle not in names:
            raise ParameterError("vehicle", f"no vehicle named {vehicle!r} in the config; it has {names}")
        vehicle = config.vehicle(vehicle)
    elif not isinstance(vehicle, Vehicle):
        raise ParameterError(
            "vehicle", f"must be a diffwear_ti.Vehicle or a vehicle's name, got {type(vehicle).__name__}"
        )
    model = config.contact.model if model is None else model
    choices = BY_KEY["contact.model"].choices
    if model not in choices:
        raise ParameterError("model", f"must be one of {', '.join(choices)}, got {model!r}")
    return config, vehicle, model


def _checked_number(name, value):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(number):
        raise ParameterError(name, f"must be a finite number, got {value!r}")
    return number


def _checked_profile(x_m, height_m):
    try:
        x = np.asarray(x_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("x_m", "must be an array of numbers") from None
    try:
        z = np.asarray(height_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("height_m", "must be an array of numbers") from None
    if x.ndim != 1 or x.size < 3:
        raise ParameterError("x_m", f"must be one-dimensional with at least 3 points, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ParameterError("x_m", "must be finite everywhere")
    steps = np.diff(x)
    if np.any(steps <= 0.0):
        raise ParameterError("x_m", "must increase strictly")
    if np.max(np.abs(steps - steps.mean())) > UNIFORM_GRID_TOLERANCE * steps.mean():
        raise ParameterError("x_m", f"must be a uniform grid (steps from {steps.min():g} to {steps.max():g} m)")
    if z.shape != x.shape:
        raise ParameterError("height_m", f"needs one height per point of x_m ({x.size}), got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ParameterError("height_m", "must be finite everywhere")
    return x, z


# ---------------------------------------------------------------- the models


@dataclass(frozen=True)
class _Spring:
    """The Hertz spring of the contact row at the wheel: the envelope z_c (m), the contact point (m), C_H
    (N/m^1.5), the semi-axes per N^(1/3) (m) and half the transverse relative curvature B (1/m)."""

    envelope_m: float
    contact_point_m: float
    hertz_constant: float
    a_unit_m: float
    b_unit_m: float
    curvature_b_1_m: float


def _hertz_spring(config, vehicle, x, z, x_wheel_m):
    rail, radius = config.rail, vehicle.wheel_radius_m
    x0, dx = float(x[0]), float(x[1] - x[0])
    z_c, shift, _ = geometry.wheel_envelope(z, dx, radius, SEARCH_HALF_WIDTH_M)
    _, curvature = geometry.lsq_slope_curvature(z, dx, static_patch(config, vehicle)["a_m"])
    envelope = float(geometry.interpolate_on_grid(z_c, x0, dx, x_wheel_m))
    contact_point = x_wheel_m + float(geometry.interpolate_on_grid(shift, x0, dx, x_wheel_m))
    k_contact = min(
        float(geometry.interpolate_on_grid(curvature, x0, dx, contact_point)), MAX_CONCAVITY_OF_WHEEL / radius
    )
    A, B = hertz.wheel_rail_curvatures(radius, k_contact, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    unit = hertz.hertz_ellipse_tabulated(1.0, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    return _Spring(
        envelope_m=envelope,
        contact_point_m=contact_point,
        hertz_constant=float(unit["hertz_constant_n_m15"]),
        a_unit_m=float(unit["a_m"]),
        b_unit_m=float(unit["b_m"]),
        curvature_b_1_m=float(B),
    )


def _elliptical(model, x, force, approach, a, b, centre):
    if force <= 0.0 or a <= 0.0 or b <= 0.0:
        return ContactPatch(
            model=model,
            normal_force_n=0.0,
            approach_m=approach,
            x_m=x,
            pressure_pa=np.zeros_like(x),
            peak_pressure_pa=0.0,
            a_m=0.0,
            b_m=0.0,
            centre_m=centre,
        )
    p0 = 1.5 * force / (np.pi * a * b)
    pressure = p0 * np.sqrt(np.maximum(1.0 - ((x - centre) / a) ** 2, 0.0))
    return ContactPatch(
        model=model,
        normal_force_n=force,
        approach_m=approach,
        x_m=x,
        pressure_pa=pressure,
        peak_pressure_pa=p0,
        a_m=a,
        b_m=b,
        centre_m=centre,
    )


def _hertz_patch(spring, x, normal_load_n, approach_m):
    if normal_load_n is not None:
        force = normal_load_n
        approach_m = (force / spring.hertz_constant) ** (2.0 / 3.0) - spring.envelope_m
    else:
        compression = approach_m + spring.envelope_m
        force = spring.hertz_constant * compression**1.5 if compression > 0.0 else 0.0
    cube = np.cbrt(force)
    return _elliptical(
        "hertz", x, force, approach_m, spring.a_unit_m * cube, spring.b_unit_m * cube, spring.contact_point_m
    )


@functools.lru_cache(maxsize=1)
def _table():
    return ee.transverse_table()


def _ellipse_at(head, tail, approach_m, a_guess_m, centre_guess_m):
    """The equivalent ellipse at an approach, its (a, x_c) iterated to their fixed point from the guess (head: the
    profile's arguments of optimal_patch before the approach, tail: the wheel's after it)."""
    patch = {"a": a_guess_m, "xc": centre_guess_m}
    for _ in range(MAX_ITERATIONS):
        new = ee.optimal_patch(_table(), *head, approach_m, *tail, patch["a"], patch["xc"])
        settled = (
            abs(new["a"] - patch["a"]) <= RELATIVE_TOLERANCE * new["a"]
            and abs(new["xc"] - patch["xc"]) <= RELATIVE_TOLERANCE * new["a"]
        )
        patch = new
        if settled or new["force"] <= 0.0:
            break
    return patch


def _ellipse_patch(config, vehicle, x, z, x_wheel_m, spring, normal_load_n, approach_m):
    rail = config.rail
    dx = float(x[1] - x[0])
    head = (z, ee.cumulative_integral(z, dx), float(x[0]), dx)
    tail = (
        x_wheel_m,
        vehicle.wheel_radius_m,
        spring.curvature_b_1_m,
        contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio),
    )
    hertz_guess = _hertz_patch(spring, x, normal_load_n, approach_m)
    a_guess = hertz_guess.a_m if hertz_guess.a_m > 0.0 else static_patch(config, vehicle)["a_m"]
    if approach_m is not None:
        patch = _ellipse_at(head, tail, approach_m, a_guess, spring.contact_point_m)
    else:
        # P(delta) is convex (a maximum of lines): Newton from the Hertz spring's approach
        approach_m, patch = hertz_guess.approach_m, {"a": a_guess, "xc": spring.contact_point_m}
        for _ in range(MAX_ITERATIONS):
            patch = _ellipse_at(head, tail, approach_m, patch["a"], patch["xc"])
            if abs(normal_load_n - patch["force"]) <= RELATIVE_TOLERANCE * normal_load_n:
                break
            if patch["stiffness"] <= 0.0:  # no contact yet: down by the flat rail's Hertz compression
                approach_m += (normal_load_n / spring.hertz_constant) ** (2.0 / 3.0)
            else:
                approach_m += (normal_load_n - patch["force"]) / patch["stiffness"]
    return _elliptical("non_hertzian", x, patch["force"], approach_m, patch["a"], patch["b"], patch["xc"])
