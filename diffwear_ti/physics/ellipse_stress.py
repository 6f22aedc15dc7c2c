"""Subsurface stresses under a frictionless Hertz ellipse, and the 3D corrections of the plasticity limits.

The stress field is Boussinesq's point-load solution (Johnson, Contact Mechanics, eq. 3.18) integrated over
the Hertz pressure p = p0 sqrt(1 - x^2/a^2 - y^2/b^2) by Gauss quadrature in elliptic polar coordinates
(x = a sin(phi) cos(theta), y = b sin(phi) sin(theta), which removes the square root at the edge). Compressive
stresses are negative, z is the depth. The closed form on the axis of a circular contact (Johnson eq. 3.48)
is beside it as the reference.

From the field, against the patch's aspect ratio g = a/b (a along the rolling direction):
- first yield (von Mises), the largest sqrt(J2) below the patch's centre (where it is for a frictionless
  patch);
- the kinematic-hardening shakedown limit, the smallest ball in deviatoric stress space (von Mises metric)
  that holds the stress cycle a point of the symmetry plane y = 0 sees as the patch rolls past (Melan-Koiter
  with unlimited kinematic hardening: the yield surface may translate, not grow).
Their ratios to the line-contact values (g -> 0: the 2D field) are the 3D corrections the engine applies to
the line-contact limits at the patch's g.
"""

import sys

import numpy as np


def boussinesq_stresses(x, y, z, force, poisson_ratio):
    """Stresses (sx, sy, sz, txy, txz, tyz) at (x, y, z), z > 0, from a normal point force at the origin."""
    x, y, z = (np.asarray(v, dtype=np.float64) for v in (x, y, z))
    nu = poisson_ratio
    r2 = x * x + y * y
    rho = np.sqrt(r2 + z * z)
    rho3, rho5 = rho**3, rho**5
    c = force / (2.0 * np.pi)
    safe_r2 = np.where(r2 > 0, r2, 1.0)
    # (1 - z/rho)/r^2 = 1/(rho (rho + z)), finite on the axis
    k = 1.0 / (rho * (rho + z))
    xx, yy, xy = (
        np.where(r2 > 0, x * x / safe_r2, 0.5),
        np.where(r2 > 0, y * y / safe_r2, 0.5),
        np.where(r2 > 0, x * y / safe_r2, 0.0),
    )
    sx = c * ((1 - 2 * nu) * (k * (xx - yy) + z * yy / rho3) - 3 * z * x * x / rho5)
    sy = c * ((1 - 2 * nu) * (k * (yy - xx) + z * xx / rho3) - 3 * z * y * y / rho5)
    sz = -3 * c * z**3 / rho5
    txy = c * ((1 - 2 * nu) * (k * xy - xy * z / rho3) - 3 * x * y * z / rho5)
    txz = -3 * c * x * z * z / rho5
    tyz = -3 * c * y * z * z / rho5
    return sx, sy, sz, txy, txz, tyz


def ellipse_stresses(x, y, z, a, b, poisson_ratio, p0=1.0, points=48):
    """Stresses at field points (arrays of one shape) under the Hertz pressure on an a x b ellipse."""
    t, w = np.polynomial.legendre.leggauss(points)
    phi = 0.25 * np.pi * (t + 1.0)  # radius sin(phi) in (0, 1)
    w_phi = 0.25 * np.pi * w
    theta = np.pi * (t + 1.0)  # (0, 2 pi)
    w_theta = np.pi * w
    P, T = np.meshgrid(phi, theta, indexing="ij")
    # p dA = p0 cos(phi) * a b sin(phi) cos(phi) dphi dtheta
    weight = (p0 * a * b * np.sin(P) * np.cos(P) ** 2 * np.outer(w_phi, w_theta)).ravel()
    sx0 = (a * np.sin(P) * np.cos(T)).ravel()
    sy0 = (b * np.sin(P) * np.sin(T)).ravel()
    shape = np.shape(x)
    fx, fy, fz = (np.ravel(np.broadcast_to(v, shape)) for v in (x, y, z))
    out = np.zeros((6, fx.size))
    chunk = max(1, 2_000_000 // sx0.size)
    for s in range(0, fx.size, chunk):
        e = slice(s, s + chunk)
        comps = boussinesq_stresses(fx[e, None] - sx0, fy[e, None] - sy0, fz[e, None], 1.0, poisson_ratio)
        for i, comp in enumerate(comps):
            out[i, e] = comp @ weight
    return tuple(o.reshape(shape) for o in out)


def circular_axis_stresses(z, a, poisson_ratio, p0=1.0):
    """(s_r = s_theta, s_z) on the axis of a circular Hertz contact (Johnson eq. 3.48), the closed form."""
    z = np.asarray(z, dtype=np.float64)
    s_r = -p0 * ((1 + poisson_ratio) * (1 - (z / a) * np.arctan(a / z)) - 0.5 / (1 + z * z / (a * a)))
    s_z = -p0 / (1 + z * z / (a * a))
    return s_r, s_z


def _sqrt_j2(sx, sy, sz, txy, txz, tyz):
    return np.sqrt(((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) / 6.0 + txy**2 + txz**2 + tyz**2)


def first_yield_on_axis(a_over_b, poisson_ratio, depths=200):
    """(p0/kappa at first yield, its depth z/a_min) under a frictionless a x b Hertz patch (von Mises)."""
    a, b = float(a_over_b), 1.0
    small = min(a, b)
    z = np.linspace(0.05, 2.0, depths) * small
    s = ellipse_stresses(np.zeros_like(z), np.zeros_like(z), z, a, b, poisson_ratio)
    j = _sqrt_j2(*s)
    k = int(np.argmax(j))
    lo, hi = z[max(k - 1, 0)], z[min(k + 1, depths - 1)]
    zz = np.linspace(lo, hi, 41)
    jj = _sqrt_j2(*ellipse_stresses(np.zeros_like(zz), np.zeros_like(zz), zz, a, b, poisson_ratio))
    k = int(np.argmax(jj))
    return 1.0 / jj[k], zz[k] / small


def deviatoric_coordinates(sx, sy, sz, txy, txz, tyz):
    """Coordinates of the deviatoric stress in which the Euclidean norm is sqrt(J2)."""
    e1 = (sx - sz) / np.sqrt(2.0)
    e2 = (2.0 * sy - sx - sz) / np.sqrt(6.0)
    return np.stack([e1 / np.sqrt(2.0), e2 / np.sqrt(2.0), txy, txz, tyz], axis=-1)


def smallest_ball_radius(points):
    """Radius of the smallest ball holding every point (n x d), by Welzl's move-to-front algorithm (exact)."""
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.random.default_rng(0).permutation(len(pts))]

    def ball(support):
        if not support:
            return np.zeros(pts.shape[1]), -1.0
        p0 = support[0]
        if len(support) == 1:
            return p0.copy(), 0.0
        d = np.array([s - p0 for s in support[1:]])
        gram = d @ d.T
        rhs = 0.5 * np.einsum("ij,ij->i", d, d)
        lam = np.linalg.lstsq(gram, rhs, rcond=None)[0]
        centre = p0 + lam @ d
        return centre, float(np.linalg.norm(centre - p0))

    def inside(centre, radius, p):
        return radius >= 0 and np.linalg.norm(p - centre) <= radius * (1 + 1e-12) + 1e-300

    def welzl(n, support):
        centre, radius = ball(support)
        if len(support) == pts.shape[1] + 1:
            return centre, radius
        for i in range(n):
            if not inside(centre, radius, pts[i]):
                centre, radius = welzl(i, support + [pts[i]])
        return centre, radius

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(pts) + 100))
    try:
        return welzl(len(pts), [])[1]
    finally:
        sys.setrecursionlimit(limit)


def kinematic_shakedown(a_over_b, poisson_ratio, depths=16, path_points=61, quadrature=32):
    """p0/kappa at the kinematic-hardening shakedown limit of a frictionless a x b Hertz patch rolling along x:
    1 / the largest radius, over the depths of the symmetry plane, of the smallest ball holding that point's
    deviatoric stress cycle (the unloaded state far from the patch included)."""
    a, b = float(a_over_b), 1.0
    small = min(a, b)
    z = np.linspace(0.2, 1.2, depths) * small
    x = np.linspace(-3.0, 3.0, path_points) * a
    X, Z = np.meshgrid(x, z, indexing="ij")
    s = ellipse_stresses(X, np.zeros_like(X), Z, a, b, poisson_ratio, points=quadrature)
    dev = deviatoric_coordinates(*s)
    radii = [smallest_ball_radius(np.vstack([dev[:, k], np.zeros((1, 5))])) for k in range(depths)]
    return 1.0 / max(radii)


def surface_stresses(x0, y0, a, b, poisson_ratio, p0=1.0, depth=1e-4, angles=96, radii=48):
    """Stresses just below the surface (depth ``depth`` x min(a, b)) at a point (x0, y0) inside the patch.

    The quadrature is centred on the point (polar coordinates, the radius graded as z sinh(t)), so the
    near-singular part of the kernel is resolved; the error is of order the depth (a stress gradient).
    """
    z = depth * min(a, b)
    t, w = np.polynomial.legendre.leggauss(angles)
    phi = np.pi * (t + 1.0)
    w_phi = np.pi * w
    c, s = np.cos(phi), np.sin(phi)
    # distance from (x0, y0) to the ellipse boundary along each direction
    qa = (c / a) ** 2 + (s / b) ** 2
    qb = 2.0 * (x0 * c / a**2 + y0 * s / b**2)
    qc = (x0 / a) ** 2 + (y0 / b) ** 2 - 1.0
    s_max = (-qb + np.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
    tr, wr = np.polynomial.legendre.leggauss(radii)
    top = np.arcsinh(s_max / z)
    u = 0.5 * (tr[None, :] + 1.0) * top[:, None]
    dist = z * np.sinh(u)
    weight = 0.5 * top[:, None] * wr[None, :] * z * np.cosh(u) * dist * w_phi[:, None]  # ds * s dphi
    xs, ys = x0 + dist * c[:, None], y0 + dist * s[:, None]
    pressure = p0 * np.sqrt(np.clip(1.0 - (xs / a) ** 2 - (ys / b) ** 2, 0.0, None))
    comps = boussinesq_stresses(x0 - xs, y0 - ys, np.full_like(xs, z), 1.0, poisson_ratio)
    return tuple(float(np.sum(comp * pressure * weight)) for comp in comps)


def circular_surface_stresses(r, a, poisson_ratio, p0=1.0):
    """(s_r, s_theta, s_z) on the surface inside a circular Hertz contact (Johnson eq. 3.41), the closed form."""
    r = np.asarray(r, dtype=np.float64)
    root = np.sqrt(np.clip(1.0 - (r / a) ** 2, 0.0, None))
    term = (1 - 2 * poisson_ratio) / 3.0 * (a * a / (r * r)) * (1.0 - root**3)
    return p0 * (term - root), p0 * (-term - 2 * poisson_ratio * root), -p0 * root


def _edge_value(at):
    """sqrt(J2) at the patch's edge along one axis: it approaches the edge like sqrt(1 - f) (the pressure's
    square root), so two points close to it are extrapolated in sqrt(1 - f)."""
    f1, f2 = 1.0 - 1e-3, 1.0 - 1e-4
    j1, j2 = at(f1, 1e-3 * (1 - f1)), at(f2, 1e-3 * (1 - f2))
    s1, s2 = np.sqrt(1 - f1), np.sqrt(1 - f2)
    return (j2 * s1 - j1 * s2) / (s1 - s2)


def surface_yield(a_over_b, poisson_ratio, points=24):
    """p0/kappa at first yield on the surface of a frictionless a x b Hertz patch: the largest sqrt(J2) along
    both axes of the patch, their ends included (for a Hertz patch it is at an end of an axis, where the
    in-plane shear peaks)."""
    a, b = float(a_over_b), 1.0

    def along_x(f, depth=1e-4):
        return _sqrt_j2(*surface_stresses(f * a, 0.0, a, b, poisson_ratio, depth=depth))

    def along_y(f, depth=1e-4):
        return _sqrt_j2(*surface_stresses(0.0, f * b, a, b, poisson_ratio, depth=depth))

    inner = np.linspace(0.0, 0.99, points)
    values = [along_x(f) for f in inner] + [along_y(f) for f in inner] + [_edge_value(along_x), _edge_value(along_y)]
    return 1.0 / max(values)
