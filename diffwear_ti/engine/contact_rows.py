"""The contact rows of every (profile, wheel) pair of a wear step in one Taichi launch.

The float64 reference is :func:`diffwear_ti.engine.section_grid.contact_row` (one row, NumPy); this is its
twin, the same steps with the same arithmetic, and a test holds them together:

- the wheel-centre envelope z_c and the contact shift S (the maximum of profile + circle over the
  grid offsets, refined by the parabola through the best offset and its neighbours; the search
  narrowed by the profile's steepest slope, as in :func:`physics.geometry.wheel_envelope`);
- the least-squares curvature over the contact length (:func:`physics.geometry.lsq_slope_curvature`);
- two-point contact (:func:`physics.geometry.two_point_contact`);
- the Hertz data at the contact point's curvature (:func:`physics.hertz.hertz_ellipse_tabulated`),
  Kalker's C11, Carter's saturation creepage and the slip-zone coefficient c_x.
"""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..core.constants import PI, contact_modulus_pa
from ..core.layout import Layout
from ..physics import geometry, hertz, static_contact
from ..physics.hertz import kalker_c11_ti, unit_hertz_ti
from . import section_grid
from .backend import KernelArrays, LaunchClock
from .layouts import CONTACT_ROW

PAIR = Layout(
    "contact-row pair",
    [
        ("profile", "-", "index of the profile (variant) in the profile table"),
        ("wheel_radius_m", "m", "rolling radius R"),
        ("curvature_b_1_m", "1/m", "B = (1/R_rail,t + 1/R_wheel,t) / 2"),
        ("lsq_half_points", "-", "grid points each side of the least-squares curvature window"),
        ("envelope_half_points", "-", "grid offsets each side searched for the envelope"),
        ("cx_kalker", "-", "1: c_x matched to Kalker's C11; 0: c_x = 1 (Carter)"),
    ],
)


@dataclass
class ContactRows:
    """Contact rows as the kernels hold them (``device``: pairs x CONTACT_ROW.count x row points, a NumPy array
    on the CPU, a device ndarray on a GPU; backend.KernelArrays) with their first points on the host (the level
    and Hertz data of the flat rail before the section, for the run-in)."""

    device: object
    first_points: np.ndarray

    @property
    def shape(self):
        return tuple(self.device.shape)

    def to_numpy(self):
        return KernelArrays.to_host(self.device)


def extended_profiles(padded_m, reach_points: int):
    """The padded profiles continued ``reach_points`` more at their end levels each side: where a window reaches
    past a row's ends it reads the end level, as the NumPy reference's clamped index does, and the kernel's loops
    read without clamping (one loop a window: half the machine code to load at each start, and as fast)."""
    return np.pad(padded_m, ((0, 0), (reach_points, reach_points)), mode="edge")


@ti.func
def envelope_at(
    extended: ti.template(), v: ti.i32, c: ti.i32, half: ti.i32, circle: ti.template(), p: ti.i32, dx: ti.f64
):
    """(z_c, S, best offset) for the wheel centre above point c of the extended profile v (twin of
    geometry.wheel_envelope)."""
    best = 0
    best_value = -1.0e300
    for o in range(2 * half + 1):
        value = extended[v, c + o - half] + circle[p, o]
        if value > best_value:
            best_value = value
            best = o
    best = ti.min(ti.max(best, 1), 2 * half - 1)
    f_minus = extended[v, c + best - 1 - half] + circle[p, best - 1]
    f_zero = extended[v, c + best - half] + circle[p, best]
    f_plus = extended[v, c + best + 1 - half] + circle[p, best + 1]
    denom = f_minus - 2.0 * f_zero + f_plus
    delta = 0.0
    if denom < 0:
        delta = ti.min(ti.max(0.5 * (f_minus - f_plus) / denom, -0.5), 0.5)
    return f_zero - 0.25 * (f_minus - f_plus) * delta, (best - half + delta) * dx, best - half


@ti.func
def lsq_curvature_at(
    extended: ti.template(), v: ti.i32, c: ti.i32, half_points: ti.i32, weights: ti.template(), p: ti.i32, dx: ti.f64
) -> ti.f64:
    """Curvature of the least-squares parabola through points c +- half_points of the extended profile v (twin of
    geometry.lsq_slope_curvature), heights relative to the window's centre; the weights are symmetric, so
    the points at +-j share theirs."""
    centre = extended[v, c]
    acc = 0.0
    for j in range(1, half_points + 1):
        acc += (extended[v, c + j] + extended[v, c - j] - 2.0 * centre) * weights[p, half_points + j]
    return acc / (dx * dx)


@ti.func
def two_point_at(
    offset: ti.template(), curvature: ti.template(), p: ti.i32, i: ti.i32, n_pad: ti.i32, radius: ti.f64
) -> ti.f64:
    """1 where the contact point of grid point i sits on, or jumps over to point i + 1's, rail points concave
    beyond the wheel (a two-point contact), else 0."""
    here = ti.min(ti.max(i + offset[p, i], 0), n_pad - 1)
    nxt = here
    if i + 1 < n_pad:
        nxt = ti.min(ti.max(i + 1 + offset[p, i + 1], 0), n_pad - 1)
    two_point = 0.0
    for k in range(ti.min(here, nxt), ti.max(here, nxt) + 1):
        if curvature[p, k] > 1.0 / radius:
            two_point = 1.0
    return two_point


@ti.func
def height_integral(extended: ti.template(), v: ti.i32, reach: ti.i32, rows: ti.template(), p: ti.i32, dx: ti.f64):
    """Row p's running integral of profile v's height Z, in order (equivalent_ellipse.cumulative_integral)."""
    acc = 0.0
    rows[p, CONTACT_ROW.height_integral_m2, 0] = 0.0
    for i in range(1, rows.shape[2]):
        acc += 0.5 * dx * (extended[v, reach + i] + extended[v, reach + i - 1])
        rows[p, CONTACT_ROW.height_integral_m2, i] = acc


@ti.kernel
def _contact_rows(
    extended: ti.types.ndarray(dtype=ti.f64, ndim=2),
    reach: ti.i32,
    pairs: ti.types.ndarray(dtype=ti.f64, ndim=2),
    circle: ti.types.ndarray(dtype=ti.f64, ndim=2),
    weights: ti.types.ndarray(dtype=ti.f64, ndim=2),
    hertz_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
    kalker_short: ti.types.ndarray(dtype=ti.f64, ndim=2),
    kalker_long: ti.types.ndarray(dtype=ti.f64, ndim=2),
    curvature: ti.types.ndarray(dtype=ti.f64, ndim=2),
    offset: ti.types.ndarray(dtype=ti.i32, ndim=2),
    rows: ti.types.ndarray(dtype=ti.f64, ndim=3),
    dx: ti.f64,
    contact_modulus: ti.f64,
    shear_modulus: ti.f64,
    nu: ti.f64,
    max_concavity: ti.f64,
):
    n_pad = rows.shape[2]
    for p, i in ti.ndrange(rows.shape[0], n_pad):
        v = ti.cast(pairs[p, PAIR.profile], ti.i32)
        c = reach + i
        zc, shift, best = envelope_at(
            extended, v, c, ti.cast(pairs[p, PAIR.envelope_half_points], ti.i32), circle, p, dx
        )
        rows[p, CONTACT_ROW.zc_m, i] = zc
        rows[p, CONTACT_ROW.shift_m, i] = shift
        offset[p, i] = best
        curvature[p, i] = lsq_curvature_at(
            extended, v, c, ti.cast(pairs[p, PAIR.lsq_half_points], ti.i32), weights, p, dx
        )
    for p, i in ti.ndrange(rows.shape[0], n_pad):
        radius = pairs[p, PAIR.wheel_radius_m]
        rows[p, CONTACT_ROW.two_point, i] = two_point_at(offset, curvature, p, i, n_pad, radius)
        # the Hertz data at the contact point's curvature (geometry.interpolate_on_grid)
        x = dx * i + rows[p, CONTACT_ROW.shift_m, i]
        t = ti.min(ti.max(x / dx, 0.0), n_pad - 1.0)
        j = ti.min(ti.cast(ti.floor(t), ti.i32), n_pad - 2)
        w = t - j
        k_contact = ti.min(curvature[p, j] * (1.0 - w) + curvature[p, j + 1] * w, max_concavity / radius)
        a1, b1, ch = unit_hertz_ti(
            0.5 * (1.0 / radius - k_contact), pairs[p, PAIR.curvature_b_1_m], hertz_table, contact_modulus
        )
        c11 = kalker_c11_ti(a1 / b1, kalker_short, kalker_long)
        rows[p, CONTACT_ROW.hertz_constant, i] = ch
        rows[p, CONTACT_ROW.a_unit_m, i] = a1
        rows[p, CONTACT_ROW.b_unit_m, i] = b1
        rows[p, CONTACT_ROW.saturation_unit, i] = 2.0 / (shear_modulus * a1 * b1 * c11)
        cx = 1.0
        if pairs[p, PAIR.cx_kalker] > 0.5:
            cx = c11 * 4.0 * (1.0 - nu) / (PI * PI)
        rows[p, CONTACT_ROW.cx, i] = cx
        rows[p, CONTACT_ROW.height_m, i] = extended[ti.cast(pairs[p, PAIR.profile], ti.i32), reach + i]
        rows[p, CONTACT_ROW.curvature_b_1_m, i] = pairs[p, PAIR.curvature_b_1_m]
        rows[p, CONTACT_ROW.cx_kalker, i] = pairs[p, PAIR.cx_kalker]
    for p in range(rows.shape[0]):
        height_integral(extended, ti.cast(pairs[p, PAIR.profile], ti.i32), reach, rows, p, dx)


@ti.kernel
def _first_points(rows: ti.types.ndarray(dtype=ti.f64, ndim=3), out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    for p, c in ti.ndrange(rows.shape[0], rows.shape[1]):
        out[p, c] = rows[p, c, 0]


class ContactRowBuilder:
    """Builds contact rows for one section geometry and rail (the engine-level elastic data)."""

    def __init__(self, config, section: section_grid.SectionGeometry):
        rail = config.rail
        self.section = section
        self.contact_modulus_pa = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
        self.shear_modulus_pa = rail.shear_modulus_pa
        self.poisson_ratio = rail.poisson_ratio
        short, long_ = hertz.kalker_tables(rail.poisson_ratio)
        self._arrays = KernelArrays()
        self._hertz = self._arrays.constant(hertz.unit_hertz_table())
        self._kalker_short, self._kalker_long = self._arrays.constant(short), self._arrays.constant(long_)
        self.clock = LaunchClock()

    def pair_row(self, config, vehicle, profile_index: int):
        """The PAIR row of one profile and one (nominal) wheel under one variant's config."""
        patch = static_contact.static_patch(config, vehicle)
        _, curvature_b = hertz.wheel_rail_curvatures(
            vehicle.wheel_radius_m, 0.0, config.rail.crown_radius_m, vehicle.wheel_transverse_radius_m
        )
        return PAIR.pack(
            profile=profile_index,
            wheel_radius_m=vehicle.wheel_radius_m,
            curvature_b_1_m=curvature_b,
            lsq_half_points=geometry.lsq_half_points(patch["a_m"], self.section.grid_spacing_m),
            envelope_half_points=0,
            cx_kalker=float(config.contact.cx_mode == "kalker"),
        )

    def build(self, profiles_m, pairs) -> ContactRows:
        """Rows for every pair (``PAIR`` rows; ``profile`` indexes ``profiles_m``, n_profiles x section points)."""
        profiles = np.ascontiguousarray(profiles_m, dtype=np.float64)
        pairs = np.array(pairs, dtype=np.float64, ndmin=2)
        sec = self.section
        if profiles.ndim != 2 or profiles.shape[1] != sec.n_points:
            raise ValueError(f"profiles_m: needs shape (n, {sec.n_points}), got {profiles.shape}")
        if not np.all(np.isfinite(profiles)):
            raise ValueError("profiles_m: must be finite everywhere")
        dx = sec.grid_spacing_m
        steepest = np.max(np.abs(np.diff(profiles, axis=1)), axis=1) / dx
        v = pairs[:, PAIR.profile].astype(int)
        pairs[:, PAIR.envelope_half_points] = [
            geometry.envelope_half_points(steepest[vi], radius, dx, section_grid.SEARCH_HALF_WIDTH_M)
            for vi, radius in zip(v, pairs[:, PAIR.wheel_radius_m])
        ]
        halves = pairs[:, PAIR.envelope_half_points].astype(int)
        circle = np.zeros((pairs.shape[0], 2 * halves.max() + 1))
        for p, (half, radius) in enumerate(zip(halves, pairs[:, PAIR.wheel_radius_m])):
            circle[p, : 2 * half + 1] = geometry.circle_drop(dx * np.arange(-half, half + 1, dtype=np.float64), radius)
        lsq = pairs[:, PAIR.lsq_half_points].astype(int)
        weights = np.zeros((pairs.shape[0], 2 * lsq.max() + 1))
        for p, hp in enumerate(lsq):
            weights[p, : 2 * hp + 1] = geometry.lsq_parabola_weights(hp)[1]
        n_pad = sec.row_points
        arrays = self._arrays
        rows = arrays.buffer("rows", (pairs.shape[0], CONTACT_ROW.count, n_pad))
        padded = np.pad(profiles, ((0, 0), (sec.row_margin_points, sec.row_margin_points)), mode="edge")
        reach = int(max(halves.max(), lsq.max()))
        with self.clock.launch("rows"):
            _contact_rows(
                arrays.upload("extended", extended_profiles(padded, reach)),
                reach,
                arrays.upload("pairs", pairs),
                arrays.upload("circle", circle),
                arrays.upload("weights", weights),
                self._hertz,
                self._kalker_short,
                self._kalker_long,
                arrays.buffer("curvature", (pairs.shape[0], n_pad)),
                arrays.buffer("offset", (pairs.shape[0], n_pad), np.int32),
                rows,
                dx,
                self.contact_modulus_pa,
                self.shear_modulus_pa,
                self.poisson_ratio,
                static_contact.MAX_CONCAVITY_OF_WHEEL,
            )
            if arrays.on_cpu:  # the rows are a NumPy array: read in place, no kernel to compile and load
                first_points = np.array(rows[:, :, 0])
            else:
                first = arrays.buffer("first", (pairs.shape[0], CONTACT_ROW.count))
                _first_points(rows, first)
                first_points = arrays.to_host(first)
        return ContactRows(device=rows, first_points=first_points)
