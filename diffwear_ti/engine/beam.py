"""The rail's beam element: Euler-Bernoulli (Hermite cubic) or Timoshenko, two nodes, (w, theta) at each.

The Timoshenko element is Friedman and Kosmatka's interdependent interpolation element (1993): the deflection
and the section rotation are interpolated with shape functions that depend on the element's shear parameter
Phi = 12 EI / (kappa G A L^2), chosen so that the element solves the static beam equations exactly. It does not
lock in shear, whatever Phi, and at Phi = 0 it is the Hermite element. Deflection w is down positive, theta the
section's rotation; the shear strain is w' - theta.

    K_e = integral of EI theta'^2 + kappa G A (w' - theta)^2,   M_e = integral of rho A w^2 + rho I theta^2,

integrated with four Gauss points (exact: the integrands are polynomials of degree six at most). The closed
forms the tests check it against are beside it: a simply supported Timoshenko span's static deflection and its
natural frequencies.
"""

import math

import numpy as np
import taichi as ti

GAUSS_POINTS = 4


def shear_parameter(bending_stiffness_n_m2, shear_stiffness_n, element_length_m):
    """Phi = 12 EI / (kappa G A L^2) (0 for an Euler-Bernoulli beam, whose shear stiffness is infinite)."""
    if math.isinf(shear_stiffness_n):
        return 0.0
    return 12.0 * bending_stiffness_n_m2 / (shear_stiffness_n * element_length_m**2)


def deflection_shape(s, element_length_m, phi=0.0):
    """The four shape functions of the deflection (w_i, theta_i, w_j, theta_j) at local s in [0, 1]."""
    s = np.asarray(s, dtype=np.float64)
    s2, s3 = s * s, s * s * s
    L, d = element_length_m, 1.0 + phi
    return np.array(
        [
            (2 * s3 - 3 * s2 - phi * s + 1 + phi) / d,
            L * (s3 - (2 + phi / 2) * s2 + (1 + phi / 2) * s) / d,
            -(2 * s3 - 3 * s2 - phi * s) / d,
            L * (s3 - (1 - phi / 2) * s2 - (phi / 2) * s) / d,
        ]
    )


def rotation_shape(s, element_length_m, phi=0.0):
    """The four shape functions of the section rotation theta at local s."""
    s = np.asarray(s, dtype=np.float64)
    L, d = element_length_m, 1.0 + phi
    return np.array(
        [
            6 * (s * s - s) / (d * L),
            (3 * s * s - (4 + phi) * s + 1 + phi) / d,
            -6 * (s * s - s) / (d * L),
            (3 * s * s - (2 - phi) * s) / d,
        ]
    )


def element_matrices(
    bending_stiffness_n_m2, mass_per_length_kg_m, element_length_m, shear_stiffness_n=math.inf, rotary_inertia_kg_m=0.0
):
    """(K_e, M_e), 4 x 4, over (w_i, theta_i, w_j, theta_j): Euler-Bernoulli for an infinite shear stiffness
    kappa G A and no rotary inertia rho I, Timoshenko otherwise."""
    L = element_length_m
    phi = shear_parameter(bending_stiffness_n_m2, shear_stiffness_n, L)
    t, w = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    s, w = 0.5 * (t + 1.0), 0.5 * w * L
    dn = _deflection_slope(s, L, phi)
    n = deflection_shape(s, L, phi)
    r = rotation_shape(s, L, phi)
    dr = _rotation_slope(s, L, phi)
    k = bending_stiffness_n_m2 * np.einsum("iq,jq,q->ij", dr, dr, w)
    if phi > 0.0:
        gamma = dn - r
        k += shear_stiffness_n * np.einsum("iq,jq,q->ij", gamma, gamma, w)
    m = mass_per_length_kg_m * np.einsum("iq,jq,q->ij", n, n, w) + rotary_inertia_kg_m * np.einsum(
        "iq,jq,q->ij", r, r, w
    )
    return k, m


def _deflection_slope(s, L, phi):
    """d/dx of :func:`deflection_shape`."""
    d = 1.0 + phi
    return np.array(
        [
            (6 * s * s - 6 * s - phi) / (d * L),
            (3 * s * s - (4 + phi) * s + 1 + phi / 2) / d,
            -(6 * s * s - 6 * s - phi) / (d * L),
            (3 * s * s - (2 - phi) * s - phi / 2) / d,
        ]
    )


def _rotation_slope(s, L, phi):
    """d/dx of :func:`rotation_shape`."""
    d = 1.0 + phi
    return np.array(
        [
            6 * (2 * s - 1) / (d * L * L),
            (6 * s - (4 + phi)) / (d * L),
            -6 * (2 * s - 1) / (d * L * L),
            (6 * s - (2 - phi)) / (d * L),
        ]
    )


@ti.func
def deflection_shape_ti(x: ti.f64, element_length: ti.f64, n_elements: ti.i32, phi: ti.f64):
    """Twin of :func:`deflection_shape` at rail position x: (the element, its four shape-function values)."""
    e = ti.min(ti.max(ti.cast(ti.floor(x / element_length), ti.i32), 0), n_elements - 1)
    s = x / element_length - e
    s2 = s * s
    s3 = s2 * s
    L, d = element_length, 1.0 + phi
    return e, ti.Vector(
        [
            (2 * s3 - 3 * s2 - phi * s + 1 + phi) / d,
            L * (s3 - (2 + phi / 2) * s2 + (1 + phi / 2) * s) / d,
            -(2 * s3 - 3 * s2 - phi * s) / d,
            L * (s3 - (1 - phi / 2) * s2 - (phi / 2) * s) / d,
        ]
    )


# ---------------------------------------------------------------- closed forms of a simply supported span


def simply_supported_static_deflection_m(load_n, span_m, bending_stiffness_n_m2, shear_stiffness_n=math.inf):
    """Mid-span deflection under a central point load: P L^3 / (48 EI) + P L / (4 kappa G A)."""
    shear = 0.0 if math.isinf(shear_stiffness_n) else load_n * span_m / (4.0 * shear_stiffness_n)
    return load_n * span_m**3 / (48.0 * bending_stiffness_n_m2) + shear


def simply_supported_frequencies_hz(
    span_m, bending_stiffness_n_m2, mass_per_length_kg_m, shear_stiffness_n=math.inf, rotary_inertia_kg_m=0.0, modes=3
):
    """The bending frequencies of a simply supported span, Hz.

    Timoshenko: with k = n pi / L, omega^2 solves
    (rho I)(rho A / kGA) omega^4 - (rho A + rho I k^2 + EI k^2 rho A / kGA) omega^2 + EI k^4 = 0 (lower root);
    Euler-Bernoulli (kGA infinite, rho I = 0): omega^2 = EI k^4 / (rho A).
    """
    out = []
    for n in range(1, modes + 1):
        k = n * math.pi / span_m
        ei, ra, ri = bending_stiffness_n_m2, mass_per_length_kg_m, rotary_inertia_kg_m
        if math.isinf(shear_stiffness_n):
            qa, qb = 0.0, ra + ri * k * k
        else:
            qa, qb = ri * ra / shear_stiffness_n, ra + ri * k * k + ei * k * k * ra / shear_stiffness_n
        qc = ei * k**4
        omega2 = qc / qb if qa == 0.0 else (qb - math.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
        out.append(math.sqrt(omega2) / (2.0 * math.pi))
    return np.array(out)
