"""A reference for the normal contact of wheel and rail: two elastic half-spaces (combined modulus E*), no friction,
solved on a uniform grid of rectangular cells by the boundary-element method.

- The gap before deformation: the wheel, radius R along the rail and half the transverse relative curvature B
  across it (physics.hertz.wheel_rail_curvatures), over the rail of height Z(x) uniform across the width:
  h(x, y) = R - sqrt(R^2 - (x - X)^2) + B y^2 - Z(x), and the gap under load g = h - delta + w, delta the
  approach (the wheel's lowest point at height -delta), w the elastic displacement of both surfaces.
- The pressure is constant over each cell, the gap is collocated at the cells' centres. The displacement at
  (x, y) under a unit pressure on the rectangle |x'| <= c, |y'| <= d is Love's (A.E.H. Love, "Stress produced in
  a semi-infinite solid by pressure on part of the boundary", Phil. Trans. R. Soc. A 228 (1929) 377-420; Johnson,
  Contact Mechanics (1985), section 3.2, eq. 3.25), for the two bodies together

      w = (1 / (pi E*)) [F(x + c, y + d) - F(x - c, y + d) - F(x + c, y - d) + F(x - c, y - d)],
      F(u, v) = u asinh(v / |u|) + v asinh(u / |v|)

  (the log terms of eq. 3.25, u ln(v + r) + v ln(u + r), less the terms u ln|u| and v ln|v| that cancel in the
  difference, written as asinh, which keeps them exact where u or v is small or negative).
- The displacement of all cells is the discrete convolution of the pressure with those coefficients, by FFT on
  the grid zero-padded to twice its size, which makes the circular convolution the exact linear one (Liu, Wang
  and Liu, Wear 243 (2000) 101-111).
- The pressure: Polonsky and Keer's constrained conjugate gradient (Wear 231 (1999) 206-219), p >= 0 everywhere,
  g = 0 where p > 0, g >= 0 where p = 0; at a given load the approach is the multiplier of the load constraint
  (the mean over the contact of h + w), at a given approach the load follows.
"""

from dataclasses import dataclass

import numpy as np

from ..core.constants import contact_modulus_pa
from .hertz import hertz_ellipse, wheel_rail_curvatures

TOLERANCE = 1e-10
"""The solves stop where an iteration changes the pressure by less than this, as a sum of |change| over the sum
of the pressure (Polonsky and Keer's criterion)."""

MAX_ITERATIONS = 2000


def love_rectangle(u_m, v_m, half_x_m, half_y_m):
    """The integral of 1/r over the rectangle |x'| <= half_x, |y'| <= half_y seen from (u, v), m (Love 1929;
    the displacement is this times p / (pi E*))."""

    def antiderivative(s, t):
        with np.errstate(divide="ignore", invalid="ignore"):
            first = np.where(s == 0.0, 0.0, s * np.arcsinh(t / np.where(s == 0.0, 1.0, np.abs(s))))
            second = np.where(t == 0.0, 0.0, t * np.arcsinh(s / np.where(t == 0.0, 1.0, np.abs(t))))
        return first + second

    return (
        antiderivative(u_m + half_x_m, v_m + half_y_m)
        - antiderivative(u_m - half_x_m, v_m + half_y_m)
        - antiderivative(u_m + half_x_m, v_m - half_y_m)
        + antiderivative(u_m - half_x_m, v_m - half_y_m)
    )


class HalfSpace:
    """The grid of cells (centres x_m along the rail, y_m across, both uniform) and its influence coefficients,
    ready for the displacement of any pressure field by one zero-padded FFT convolution."""

    def __init__(self, x_m, y_m, contact_modulus_pa):
        self.x_m = np.asarray(x_m, dtype=np.float64)
        self.y_m = np.asarray(y_m, dtype=np.float64)
        self.dx_m = float(self.x_m[1] - self.x_m[0])
        self.dy_m = float(self.y_m[1] - self.y_m[0])
        self.contact_modulus_pa = float(contact_modulus_pa)
        nx, ny = self.x_m.size, self.y_m.size
        self.shape = (nx, ny)
        # offsets 0..n-1 then -n..-1 in the padded grid (the offset n itself is never used in the first n cells)
        ix = np.concatenate([np.arange(nx), np.arange(-nx, 0)]) * self.dx_m
        iy = np.concatenate([np.arange(ny), np.arange(-ny, 0)]) * self.dy_m
        u, v = np.meshgrid(ix, iy, indexing="ij")
        kernel = love_rectangle(u, v, 0.5 * self.dx_m, 0.5 * self.dy_m) / (np.pi * self.contact_modulus_pa)
        self.kernel_spectrum = np.fft.rfft2(kernel)
        self.cell_area_m2 = self.dx_m * self.dy_m

    def displacement(self, pressure_pa):
        """The normal displacement of both surfaces together at the cells' centres, m."""
        nx, ny = self.shape
        spectrum = np.fft.rfft2(pressure_pa, s=(2 * nx, 2 * ny))
        return np.fft.irfft2(spectrum * self.kernel_spectrum, s=(2 * nx, 2 * ny))[:nx, :ny]


@dataclass(frozen=True)
class HalfSpaceContact:
    """A solved contact: the pressure and the gap under load on the cells (Pa and m, x along the rail by y
    across), the load (N), the approach (m), the contact area (m^2), the patch's semi-axes along and across the
    rail (m, from the contact's extent along the centre lines) and its centre along the rail (m), and the solver's
    iterations."""

    x_m: np.ndarray
    y_m: np.ndarray
    pressure_pa: np.ndarray
    gap_m: np.ndarray
    normal_force_n: float
    approach_m: float
    contact_area_m2: float
    a_m: float
    b_m: float
    centre_m: float
    iterations: int

    @property
    def peak_pressure_pa(self) -> float:
        return float(self.pressure_pa.max())

    @property
    def centre_line_pressure_pa(self):
        """The pressure on the cells of the line y = 0 (the grid's middle row across), Pa."""
        return self.pressure_pa[:, self.y_m.size // 2]


def _extent(coordinate_m, pressure_pa, gap_m, start):
    """(low edge, high edge) of the run of contact cells through index ``start`` of a line of cells. Each edge lies
    between the last cell in contact and the first out, where the gap outside, which grows as the distance^(3/2)
    from a smooth edge, extrapolated as gap^(2/3) linearly from the first two cells out falls to zero."""
    inside = pressure_pa > 0.0
    if not inside[start]:
        return coordinate_m[start], coordinate_m[start]
    step = coordinate_m[1] - coordinate_m[0]
    edges = []
    for direction in (-1, 1):
        i = start
        while inside[i + direction]:
            i += direction
        first, second = (max(gap_m[i + k * direction], 0.0) ** (2.0 / 3.0) for k in (1, 2))
        back = first / (second - first) if second > first else 1.0
        edges.append(coordinate_m[i] + direction * step * (1.0 - min(max(back, 0.0), 1.0)))
    return edges[0], edges[1]


def _finish(space, pressure_pa, gap_m, approach_m, iterations):
    margin = np.zeros(space.shape, dtype=bool)
    margin[:2], margin[-2:], margin[:, :2], margin[:, -2:] = True, True, True, True
    if np.any(pressure_pa[margin] > 0.0):
        raise ValueError("the contact reaches the two outer cells of the grid: widen the grid")
    row = space.y_m.size // 2
    peak = int(np.argmax(pressure_pa[:, row]))
    x_lo, x_hi = _extent(space.x_m, pressure_pa[:, row], gap_m[:, row], peak)
    column = int(np.clip(np.rint((0.5 * (x_lo + x_hi) - space.x_m[0]) / space.dx_m), 0, space.x_m.size - 1))
    y_lo, y_hi = _extent(space.y_m, pressure_pa[column], gap_m[column], row)
    return HalfSpaceContact(
        x_m=space.x_m,
        y_m=space.y_m,
        pressure_pa=pressure_pa,
        gap_m=gap_m,
        normal_force_n=float(pressure_pa.sum() * space.cell_area_m2),
        approach_m=float(approach_m),
        contact_area_m2=float(np.count_nonzero(pressure_pa > 0.0) * space.cell_area_m2),
        a_m=0.5 * (x_hi - x_lo),
        b_m=0.5 * (y_hi - y_lo),
        centre_m=0.5 * (x_hi + x_lo),
        iterations=iterations,
    )


def _constrained_cg(space, separation_m, pressure_pa, approach_m, normal_load_n, tolerance):
    """Polonsky and Keer's iteration from ``pressure_pa``: at the load ``normal_load_n`` (``approach_m`` None) or
    at the approach ``approach_m`` (the load None). Returns (pressure, gap, approach, iterations)."""
    p = np.array(pressure_pa, dtype=np.float64)
    search = np.zeros_like(p)
    g_norm_old, conjugate = 1.0, False
    at_load = normal_load_n is not None
    for iteration in range(1, MAX_ITERATIONS + 1):
        contact = p > 0.0
        gap = space.displacement(p) + separation_m
        if at_load:
            approach_m = gap[contact].mean()
        gap -= approach_m
        g_norm = np.sum(gap[contact] ** 2)
        search = np.where(contact, gap + (g_norm / g_norm_old if conjugate else 0.0) * search, 0.0)
        g_norm_old = g_norm
        response = space.displacement(search)
        if at_load:
            response -= response[contact].mean()
        curvature = np.sum(response[contact] * search[contact])
        step = np.sum(gap[contact] * search[contact]) / curvature if curvature > 0.0 else 0.0
        previous = p
        p = np.maximum(np.where(contact, p - step * search, 0.0), 0.0)
        entering = (p == 0.0) & (gap < 0.0)
        conjugate = not np.any(entering)
        p = np.where(entering, p - step * gap, p)
        if at_load:
            p *= normal_load_n / (p.sum() * space.cell_area_m2)
        change = np.sum(np.abs(p - previous)) / max(np.sum(p), np.finfo(float).tiny)
        if change < tolerance or not np.any(p > 0.0):
            break
    else:
        raise RuntimeError(
            f"the constrained conjugate gradient did not reach {tolerance:g} in {MAX_ITERATIONS} "
            f"iterations (last change {change:.3g})"
        )
    gap = space.displacement(p) + separation_m
    if at_load:
        approach_m = gap[p > 0.0].mean()
    return p, gap - approach_m, approach_m, iteration


def solve_at_load(space, separation_m, normal_load_n, tolerance=TOLERANCE):
    """The contact carrying ``normal_load_n`` (N) over the separation h (m, on the cells), from a uniform
    pressure where h is within a tenth of its range of its minimum."""
    start = separation_m <= separation_m.min() + 0.1 * np.ptp(separation_m)
    p = np.where(start, normal_load_n / (np.count_nonzero(start) * space.cell_area_m2), 0.0)
    p, gap, approach, iterations = _constrained_cg(space, separation_m, p, None, float(normal_load_n), tolerance)
    return _finish(space, p, gap, approach, iterations)


def solve_at_approach(space, separation_m, approach_m, tolerance=TOLERANCE):
    """The contact at the approach ``approach_m`` (m) over the separation h (m, on the cells), from the pressure
    of the rigid interference, E* (delta - h) / the patch's half-length scale."""
    interference = np.maximum(approach_m - separation_m, 0.0)
    scale = np.sqrt(max(np.count_nonzero(interference) * space.cell_area_m2, space.cell_area_m2))
    p = space.contact_modulus_pa * interference / scale
    p, gap, approach, iterations = _constrained_cg(space, separation_m, p, float(approach_m), None, tolerance)
    return _finish(space, p, gap, approach, iterations)


def wheel_rail_separation(x_cells_m, y_cells_m, x_rail_m, height_m, x_wheel_m, wheel_radius_m, curvature_b_1_m):
    """h(x, y) = R - sqrt(R^2 - (x - X)^2) + B y^2 - Z(x) on the cells (m), Z linear between the rail's grid
    points (as in physics.equivalent_ellipse)."""
    s = np.asarray(x_cells_m, dtype=np.float64) - x_wheel_m
    along = s * s / (wheel_radius_m + np.sqrt(wheel_radius_m**2 - s * s))
    z = np.interp(x_cells_m, x_rail_m, height_m)
    return (along - z)[:, None] + curvature_b_1_m * np.asarray(y_cells_m, dtype=np.float64)[None, :] ** 2


def wheel_on_rail(
    config,
    vehicle,
    x_rail_m,
    height_m,
    x_wheel_m,
    normal_load_n=None,
    approach_m=None,
    cells=(129, 97),
    extent=(1.6, 1.25),
    tolerance=TOLERANCE,
):
    """The BEM contact of ``vehicle``'s wheel over the rail (x_rail_m, height_m) of ``config``, at a load or at
    an approach: the grid of ``cells`` (along, across; odd, so that a cell is centred on the wheel) spans
    +- ``extent`` times the Hertz semi-axes of the static load on a flat rail about the wheel."""
    rail = config.rail
    e_star = contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio)
    A, B = wheel_rail_curvatures(vehicle.wheel_radius_m, 0.0, rail.crown_radius_m, vehicle.wheel_transverse_radius_m)
    hertz = hertz_ellipse(vehicle.static_wheel_load_n, A, B, rail.youngs_modulus_pa, rail.poisson_ratio)
    half_x, half_y = extent[0] * float(hertz["a_m"]), extent[1] * float(hertz["b_m"])
    x = x_wheel_m + np.linspace(-half_x, half_x, cells[0])
    y = np.linspace(-half_y, half_y, cells[1])
    space = HalfSpace(x, y, e_star)
    separation = wheel_rail_separation(x, y, x_rail_m, height_m, x_wheel_m, vehicle.wheel_radius_m, float(B))
    if normal_load_n is not None:
        return solve_at_load(space, separation, normal_load_n, tolerance)
    return solve_at_approach(space, separation, approach_m, tolerance)
