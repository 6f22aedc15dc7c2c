"""The K wheels' share of the modal state in the kernel (docs/model.md section 2a), each ``ti.func`` beside its
NumPy twin: where each wheel stands on the track (wheel_places, wheel_points), the modes' free response at every
contact point with the track's K x K step compliance (bogie_free_response: ModalBasis.free_deflection at each
point, TrackModel.residual_cross_blocks between the points), and the modes advanced under every wheel's force in
the same pass as the next step's free response (bogie_advance_modes: ModalBasis.advance).
"""

import taichi as ti

from .contact_stage import contact_at, contact_point_at
from .state import MODAL_STATE, Member, ModalStrides, modal_slot, shape_column
from .track import MODE_COEF, coefficient_slot, mode_shape_ti, quadratic_form_ti


@ti.func
def wheel_places(
    rows: ti.template(), p: Member, engine: ti.template(), x_lead: ti.f64, n_elements: ti.i32, k_wheels: ti.template()
):
    """Each wheel's contact_at (its row, contact point, element and shape functions), leading first: a list the
    compiler unrolls, wheel k ``k`` axle spacings behind the leading wheel at ``x_lead``."""
    return [
        contact_at(rows, p.row, engine, x_lead - k * p.axle_spacing, n_elements) for k in ti.static(range(k_wheels))
    ]


@ti.func
def wheel_points(
    rows: ti.template(), p: Member, engine: ti.template(), x_lead: ti.f64, n_elements: ti.i32, k_wheels: ti.template()
):
    """Each wheel's track element and shape functions alone (contact_point_at), as wheel_places places them."""
    return [
        contact_point_at(rows, p.row, engine, x_lead - k * p.axle_spacing, n_elements)
        for k in ti.static(range(k_wheels))
    ]


@ti.func
def residual_cross_ti(members: ti.template(), e_a: ti.i32, shape_a, e_b: ti.i32, shape_b, n_elements: ti.i32):
    """N_a^T R N_b: the track's residual cross compliance between the contact points of wheels a and b (a ahead,
    in elements e_a and e_b), from the launch's TrackModel.residual_cross_blocks; 0 at an element offset the
    launch's table does not hold."""
    blocks = ti.static(members.residual_cross)
    offset = e_a - e_b - members.cross_first_offset
    result = 0.0
    if offset >= 0 and (offset + 1) * n_elements <= blocks.shape[0]:
        r = offset * n_elements + e_a
        for i in ti.static(range(4)):
            for j in ti.static(range(4)):
                result += shape_a[i] * blocks[r, 4 * i + j] * shape_b[j]
    return result


@ti.func
def free_mode(
    modal: ti.template(),
    z: ti.i64,
    col: ti.i32,
    j: ti.i32,
    track: ti.template(),
    points: ti.template(),
    w_free,
    compliance,
    k_wheels: ti.template(),
):
    """Mode j's part of bogie_free_response (its state at ``z``): each wheel's shape phi_j (kept in the modal table
    for its advance), its deflection added to each wheel's ``w_free`` and its c1 term to the off-diagonal
    ``compliance``."""
    phi, coef = ti.static(track.mode_shapes, track.step_coefficients)
    n_modes = coef.shape[0] // MODE_COEF.count
    c = coefficient_slot(j)
    zr, zi = modal[z + MODAL_STATE.zeta_re * col], modal[z + MODAL_STATE.zeta_im * col]
    weight = coef[c + MODE_COEF.weight]
    c1r, c1i = coef[c + MODE_COEF.c1_re], coef[c + MODE_COEF.c1_im]
    pr, pi_ = ti.Vector.zero(ti.f64, k_wheels), ti.Vector.zero(ti.f64, k_wheels)
    for k in ti.static(range(k_wheels)):
        e, shape = points[k]
        pr[k], pi_[k] = mode_shape_ti(phi, e, n_modes, j, shape)
        w_free[k] += weight * (pr[k] * zr - pi_[k] * zi)
    for k in ti.static(range(k_wheels)):
        modal[z + ti.static(shape_column(k)) * col] = pr[k]
        modal[z + ti.static(shape_column(k) + 1) * col] = pi_[k]
    for a in ti.static(range(k_wheels)):
        for b in ti.static(range(a + 1, k_wheels)):
            product_r = pr[a] * pr[b] - pi_[a] * pi_[b]
            product_i = pr[a] * pi_[b] + pi_[a] * pr[b]
            compliance[a, b] += weight * (c1r * product_r - c1i * product_i)
    return w_free, compliance


@ti.func
def point_compliance(
    members: ti.template(), track: ti.template(), points: ti.template(), compliance, k_wheels: ti.template()
):
    """The step compliance completed: each point's own from the compliance blocks (its modes' and its residual),
    the residual's cross term between the points added, and the lower triangle mirrored."""
    n_elements = track.residual_blocks.shape[0]
    for a in ti.static(range(k_wheels)):
        e, shape = points[a]
        compliance[a, a] = quadratic_form_ti(track.compliance_blocks, e, shape)
        for b in ti.static(range(a + 1, k_wheels)):
            compliance[a, b] += residual_cross_ti(members, e, shape, points[b][0], points[b][1], n_elements)
        for b in ti.static(range(a)):
            compliance[a, b] = compliance[b, a]
    return compliance


@ti.func
def bogie_free_response(
    modal: ti.template(),
    strides: ModalStrides,
    m: ti.i32,
    members: ti.template(),
    track: ti.template(),
    points: ti.template(),
    k_wheels: ti.template(),
):
    """Each wheel's rail deflection without the step's forces (ModalBasis.free_deflection at each point) and the
    track's K x K step compliance: the modes' Re sum weight c1 phi(x_j) phi(x_k) and the residual's cross term
    between the points (``points``: wheel_points), each point's own from the compliance blocks (its modes' and
    its residual). Each wheel's phi_j is kept in the modal table for bogie_advance_modes."""
    n_modes = track.step_coefficients.shape[0] // MODE_COEF.count
    w_free = ti.Vector.zero(ti.f64, k_wheels)
    compliance = ti.Matrix.zero(ti.f64, k_wheels, k_wheels)
    for j in range(n_modes):
        z = modal_slot(strides, m, j)
        w_free, compliance = free_mode(modal, z, strides.column, j, track, points, w_free, compliance, k_wheels)
    return w_free, point_compliance(members, track, points, compliance, k_wheels)


@ti.func
def advance_mode(
    modal: ti.template(), z: ti.i64, col: ti.i32, j: ti.i32, track: ti.template(), forces, k_wheels: ti.template()
):
    """Mode j's state (at ``z``) advanced under every wheel's force, each wheel's phi_j as free_mode kept it."""
    coef = ti.static(track.step_coefficients)
    c = coefficient_slot(j)
    load_r = modal[z + MODAL_STATE.shape_re * col] * forces[0]
    load_i = modal[z + MODAL_STATE.shape_im * col] * forces[0]
    for k in ti.static(range(1, k_wheels)):
        load_r += modal[z + ti.static(shape_column(k)) * col] * forces[k]
        load_i += modal[z + ti.static(shape_column(k) + 1) * col] * forces[k]
    zr, zi = modal[z + MODAL_STATE.zeta_re * col], modal[z + MODAL_STATE.zeta_im * col]
    er, ei = coef[c + MODE_COEF.e_re], coef[c + MODE_COEF.e_im]
    cr, ci = coef[c + MODE_COEF.c2_re], coef[c + MODE_COEF.c2_im]
    modal[z + MODAL_STATE.zeta_re * col] = er * zr - ei * zi + cr * load_r - ci * load_i
    modal[z + MODAL_STATE.zeta_im * col] = er * zi + ei * zr + cr * load_i + ci * load_r


@ti.func
def bogie_advance_modes(
    modal: ti.template(),
    strides: ModalStrides,
    m: ti.i32,
    members: ti.template(),
    track: ti.template(),
    forces,
    next_points: ti.template(),
    k_wheels: ti.template(),
):
    """zeta_j <- e_j zeta_j + c2_j sum_k phi_j(x_k) F_k (ModalBasis.advance of every wheel's force), and in the same
    pass over the modes the next step's bogie_free_response at ``next_points`` (wheel_points), which it returns:
    one pass where two would read every mode's state and coefficients twice (the same arithmetic, in the same
    order)."""
    n_modes = track.step_coefficients.shape[0] // MODE_COEF.count
    w_free = ti.Vector.zero(ti.f64, k_wheels)
    compliance = ti.Matrix.zero(ti.f64, k_wheels, k_wheels)
    for j in range(n_modes):
        z = modal_slot(strides, m, j)
        advance_mode(modal, z, strides.column, j, track, forces, k_wheels)
        w_free, compliance = free_mode(modal, z, strides.column, j, track, next_points, w_free, compliance, k_wheels)
    return w_free, point_compliance(members, track, next_points, compliance, k_wheels)
