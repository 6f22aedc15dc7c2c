"""The discretely supported track (docs/model.md section 2): finite elements, analytic references, modes.

Euler-Bernoulli rail of Hermite cubic elements (deflection w and rotation per
node, downward positive), a support at every sleeper: pad (k_p, c_p) from the
rail node to a rigid rail-seat mass m_s, ballast (k_b, c_b) from it to ground.
Sleepers sit at X = j * spacing, j = 0 .. bays; the beam ends (free) lie on
the first and last sleeper.

Degrees of freedom are numbered node by node (w, theta, then the sleeper mass
where the node carries one), which keeps the matrices banded.

Analytic references beside the numerics: the Winkler deflection of a beam on
a continuous foundation and the pinned-pinned frequency of a rail bay.
"""

import math
from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..config.bounds import MAX_WHEEL_LOAD_N
from ..config.groups import Numerics, Rail, Track
from ..core.layout import Layout
from . import beam, track_modes

# ---------------------------------------------------------------- analytic references


def winkler_beta_1_m(bending_stiffness_n_m2, foundation_modulus_n_m2):
    """beta = (k / (4 EI))^(1/4), 1/m, k the foundation modulus (N/m per m)."""
    return (foundation_modulus_n_m2 / (4.0 * bending_stiffness_n_m2)) ** 0.25


def winkler_deflection_m(load_n, bending_stiffness_n_m2, foundation_modulus_n_m2):
    """Static deflection under a point load on an infinite Winkler beam, P beta / (2 k), m."""
    beta = winkler_beta_1_m(bending_stiffness_n_m2, foundation_modulus_n_m2)
    return load_n * beta / (2.0 * foundation_modulus_n_m2)


def pinned_pinned_frequency_hz(
    bending_stiffness_n_m2, mass_per_length_kg_m, span_m, shear_stiffness_n=math.inf, rotary_inertia_kg_m=0.0
):
    """First bending frequency of a simply supported span (the rail's pinned-pinned mode), Hz: Euler-Bernoulli,
    or Timoshenko with a finite shear stiffness kappa G A and rotary inertia rho I."""
    return float(
        beam.simply_supported_frequencies_hz(
            span_m, bending_stiffness_n_m2, mass_per_length_kg_m, shear_stiffness_n, rotary_inertia_kg_m, modes=1
        )[0]
    )


@ti.func
def quadratic_form_ti(blocks: ti.template(), e: ti.i32, shape) -> ti.f64:
    """N^T B_e N for the 4x4 block of element e stored row by row (twin of ``shape @ block @ shape``)."""
    result = 0.0
    for k in ti.static(range(4)):
        for l in ti.static(range(4)):
            result += shape[k] * blocks[e, 4 * k + l] * shape[l]
    return result


# per-mode coefficients of the exact step for a force linear over the step
MODE_COEF = Layout(
    "mode coefficients",
    [
        ("e_re", "-", "Re exp(lam h)"),
        ("e_im", "-", "Im exp(lam h)"),
        ("c2_re", "m/N", "Re c2: the step's force into the modal state"),
        ("c2_im", "m/N", "Im c2"),
        ("static_re", "s/kg", "Re -1/(a lam): static modal response per unit force"),
        ("static_im", "s/kg", "Im"),
        ("start_re", "s/kg", "Re (c2 - e c1): completes the static start state"),
        ("start_im", "s/kg", "Im"),
        ("weight", "-", "2 for one of a conjugate pair, 1 for a real mode"),
        ("c1_re", "m/N", "Re c1: the step's end force into the deflection (the wheels' cross compliance)"),
        ("c1_im", "m/N", "Im c1"),
    ],
)


@ti.func
def coefficient_slot(j: ti.i32) -> ti.i64:
    """Where mode j's ``MODE_COEF`` row starts in the flat coefficient table (64-bit, as modal_slot)."""
    return ti.cast(j, ti.i64) * MODE_COEF.count


# per node and mode: the complex deflection and rotation of the mode (kernel data, flat: node, mode, column)
NODAL_SHAPE = Layout(
    "nodal mode shape",
    [
        ("w_re", "m/m", "Re of the mode's deflection at the node"),
        ("w_im", "m/m", "Im"),
        ("theta_re", "rad/m", "Re of the mode's rotation at the node"),
        ("theta_im", "rad/m", "Im"),
    ],
)


def nodal_shape_table(basis):
    """The (node x mode, ``NODAL_SHAPE``) table of a :class:`ModalBasis`: node i's mode j in row i n_modes + j, which
    the kernel reads as one vector."""
    shapes = np.stack([basis.phi_w.real, basis.phi_w.imag, basis.phi_theta.real, basis.phi_theta.imag], axis=2)
    return shapes.reshape(-1, NODAL_SHAPE.count)


@ti.func
def mode_shape_ti(phi: ti.template(), node: ti.i32, n_modes: ti.i32, j: ti.i32, shape):
    """Mode j's complex deflection (re, im) in the element starting at ``node``, from the ``NODAL_SHAPE`` vectors of
    its two nodes: the twin of :meth:`ModalBasis.shape_at`."""
    a = node * n_modes + j
    b = a + n_modes
    here, there = phi[a], phi[b]
    re = (
        shape[0] * here[NODAL_SHAPE.w_re]
        + shape[1] * here[NODAL_SHAPE.theta_re]
        + shape[2] * there[NODAL_SHAPE.w_re]
        + shape[3] * there[NODAL_SHAPE.theta_re]
    )
    im = (
        shape[0] * here[NODAL_SHAPE.w_im]
        + shape[1] * here[NODAL_SHAPE.theta_im]
        + shape[2] * there[NODAL_SHAPE.w_im]
        + shape[3] * there[NODAL_SHAPE.theta_im]
    )
    return re, im


# ---------------------------------------------------------------- the finite-element track


@dataclass
class ModalBasis:
    """Complex modes of the damped track, truncated at a cut-off.

    Each retained mode j has eigenvalue ``lam[j]``, the rail's nodal deflection and
    rotation in ``phi_w[:, j]``, ``phi_theta[:, j]`` (complex), the normalisation
    ``norm[j]`` = phi^T (2 lam M + C) phi, and ``weight[j]`` = 2 for one of a conjugate
    pair (its twin is dropped and accounted for by taking 2 Re) or 1 for a real mode.
    The physical response is u = sum_j weight_j Re(phi_j eta_j), eta_j' = lam_j eta_j + phi_j^T f / norm_j.
    """

    lam: np.ndarray
    phi_w: np.ndarray
    phi_theta: np.ndarray
    norm: np.ndarray
    weight: np.ndarray
    element_length_m: float
    cutoff_hz: float
    shear_parameter: float = 0.0

    @property
    def n_modes(self) -> int:
        return self.lam.size

    def shape_at(self, x_m):
        """Complex mode deflections at the rail position x_m (one per mode)."""
        n_el = self.phi_w.shape[0] - 1
        e = min(max(int(x_m // self.element_length_m), 0), n_el - 1)
        s = x_m / self.element_length_m - e
        n = beam.deflection_shape(s, self.element_length_m, self.shear_parameter)
        return n[0] * self.phi_w[e] + n[1] * self.phi_theta[e] + n[2] * self.phi_w[e + 1] + n[3] * self.phi_theta[e + 1]

    def step_coefficients(self, dt_s):
        """Exact per-step coefficients for a force linear over the step (first-order hold).

        Returns (e, c1, c2): eta_{n+1} = zeta_n + c1 * phi(x_{n+1}) F_{n+1} ... see dynamics.
        e = exp(lam h); gamma0 = (e - 1)/lam; gamma1 = (e - 1 - lam h)/(lam^2 h);
        c1 = gamma1 / norm; c2 = (e gamma1 + gamma0 - gamma1) / norm.
        """
        lam = self.lam
        h = dt_s
        e = np.exp(lam * h)
        z = lam * h
        small = np.abs(z) < 1e-4
        gamma0 = np.where(small, h * (1 + z / 2 + z * z / 6), (e - 1.0) / np.where(small, 1.0, lam))
        gamma1 = np.where(small, h * (0.5 + z / 6 + z * z / 24), (e - 1.0 - z) / np.where(small, 1.0, lam * lam * h))
        c1 = gamma1 / self.norm
        c2 = (e * gamma1 + gamma0 - gamma1) / self.norm
        return e, c1, c2

    def receptance(self, x_m, frequency_hz, residual_m_n=0.0):
        """Point receptance (m/N) at x_m of the truncated modal model (plus a residual compliance)."""
        phi = self.shape_at(x_m)
        iw = 2j * np.pi * np.atleast_1d(frequency_hz)[:, None]
        pair = self.weight == 2.0
        terms = phi**2 / (self.norm * (iw - self.lam))
        conj_terms = np.conj(phi) ** 2 / (np.conj(self.norm) * (iw - np.conj(self.lam)))
        return np.sum(np.where(pair, terms + conj_terms, terms), axis=1) + residual_m_n

    def kernel_coefficients(self, dt_s):
        """The ``MODE_COEF`` table (modes x columns) of the exact step of length dt_s (the kernel takes it flat)."""
        e, c1, c2 = self.step_coefficients(dt_s)
        static = -1.0 / (self.norm * self.lam)
        start = c2 - e * c1
        return np.stack(
            [
                e.real,
                e.imag,
                c2.real,
                c2.imag,
                static.real,
                static.imag,
                start.real,
                start.imag,
                self.weight,
                c1.real,
                c1.imag,
            ],
            axis=1,
        )

    def step_compliance_blocks(self, dt_s):
        """Per element, the 4x4 block G_e = Re sum_j weight_j c1_j Phi_j Phi_j^T over its nodal (w, theta)
        values: the deflection per unit force of the step's end force at x in element e is N^T G_e N
        (the modal part of the step compliance g)."""
        _, c1, _ = self.step_coefficients(dt_s)
        n_el = self.phi_w.shape[0] - 1
        nodal = np.stack([self.phi_w[:n_el], self.phi_theta[:n_el], self.phi_w[1:], self.phi_theta[1:]], axis=1)
        return np.real(np.einsum("eim,ejm,m->eij", nodal, nodal, self.weight * c1))

    # ---- one member's modal state, in the kernel's recursion (twins of the kernel's stages)
    def start_state(self, x_m, force_n, dt_s):
        """(zeta_0, rail deflection of the modes) of the static equilibrium under force_n at x_m."""
        e, c1, c2 = self.step_coefficients(dt_s)
        phi = self.shape_at(x_m)
        eta = phi * (-1.0 / (self.norm * self.lam)) * force_n
        deflection = float(np.sum(self.weight * np.real(phi * eta)))
        return e * eta + (c2 - e * c1) * phi * force_n, deflection

    def free_deflection(self, zeta, x_m):
        """Rail deflection at x_m at the step's end if the step's end force were zero: sum weight Re(phi zeta)."""
        return float(np.sum(self.weight * np.real(self.shape_at(x_m) * zeta)))

    def step_compliance(self, x_m, dt_s):
        """The deflection at x_m per unit force at the step's end, from the modes: sum weight Re(c1 phi^2)."""
        _, c1, _ = self.step_coefficients(dt_s)
        return float(np.sum(self.weight * np.real(c1 * self.shape_at(x_m) ** 2)))

    def advance(self, zeta, x_m, force_n, dt_s):
        """The modal state after the step whose end force at x_m is force_n: e zeta + c2 phi F."""
        e, _, c2 = self.step_coefficients(dt_s)
        return e * zeta + c2 * self.shape_at(x_m) * force_n

    def static_state(self, x_m, force_n):
        """Modal coordinates of the static equilibrium of the truncated model under force_n at x_m."""
        return -self.shape_at(x_m) * force_n / (self.norm * self.lam)

    def deflection(self, x_m, eta):
        """Rail deflection (m, down positive) at x_m for modal state eta."""
        return float(np.sum(self.weight * np.real(self.shape_at(x_m) * eta)))


class TrackModel:
    """The finite-element track built from the parameter objects.

    length: ``numerics.model_bays`` bays; ``numerics.elements_per_bay`` rail elements per bay.
    ``max_wheel_load_n`` bounds the loads the linear track is used for (member checks).
    """

    def __init__(self, rail: Rail, track: Track, numerics: Numerics, max_wheel_load_n: float = MAX_WHEEL_LOAD_N):
        self.rail, self.track, self.numerics = rail, track, numerics
        self.bays = numerics.model_bays
        self.elements_per_bay = numerics.elements_per_bay
        if self.bays < 4:
            raise ValueError(f"numerics.model_bays: at least 4 bays are needed, got {self.bays}")
        self.spacing_m = track.sleeper_spacing_m
        self.n_elements = self.bays * self.elements_per_bay
        self.n_nodes = self.n_elements + 1
        self.element_length_m = self.spacing_m / self.elements_per_bay
        self.length_m = self.bays * self.spacing_m
        self.timoshenko = track.rail_beam == "timoshenko"
        self.shear_stiffness_n = rail.shear_stiffness_n if self.timoshenko else math.inf
        self.rotary_inertia_kg_m = rail.rotary_inertia_kg_m if self.timoshenko else 0.0
        self.shear_parameter = beam.shear_parameter(
            rail.bending_stiffness_n_m2, self.shear_stiffness_n, self.element_length_m
        )
        self.max_wheel_load_n = max_wheel_load_n
        self._number_dofs()
        self._assemble()
        self._modes = {}
        self._static_inverse = None

    # ---- numbering and assembly
    def _number_dofs(self):
        w, th, sl = [], [], []
        dof = 0
        for node in range(self.n_nodes):
            w.append(dof)
            th.append(dof + 1)
            dof += 2
            if node % self.elements_per_bay == 0:
                sl.append(dof)
                dof += 1
        self.dof_w = np.array(w)
        self.dof_theta = np.array(th)
        self.dof_sleeper = np.array(sl)
        self.sleeper_nodes = np.arange(0, self.n_nodes, self.elements_per_bay)
        self.n_dofs = dof

    def _assemble(self):
        n = self.n_dofs
        ke, me = beam.element_matrices(
            self.rail.bending_stiffness_n_m2,
            self.rail.mass_per_length_kg_m,
            self.element_length_m,
            self.shear_stiffness_n,
            self.rotary_inertia_kg_m,
        )
        K = np.zeros((n, n))
        M = np.zeros((n, n))
        C = np.zeros((n, n))
        for e in range(self.n_elements):
            idx = [self.dof_w[e], self.dof_theta[e], self.dof_w[e + 1], self.dof_theta[e + 1]]
            K[np.ix_(idx, idx)] += ke
            M[np.ix_(idx, idx)] += me
        t = self.track
        kp, cp = t.pad_stiffness_n_m, t.pad_damping_n_s_m
        kb, cb = t.ballast_stiffness_n_m, t.ballast_damping_n_s_m
        for node, s in zip(self.sleeper_nodes, self.dof_sleeper):
            r = self.dof_w[node]
            for mat, val in ((K, kp), (C, cp)):
                mat[r, r] += val
                mat[s, s] += val
                mat[r, s] -= val
                mat[s, r] -= val
            K[s, s] += kb
            C[s, s] += cb
            M[s, s] += t.rail_seat_mass_kg
        self.K, self.M, self.C = K, M, C

    # ---- loads and shapes
    def load_vector(self, x_m, force_n=1.0):
        """Consistent nodal load of a point force at rail position x_m (down positive)."""
        f = np.zeros(self.n_dofs)
        e, s = self.element_at(x_m)
        n = beam.deflection_shape(s, self.element_length_m, self.shear_parameter)
        idx = [self.dof_w[e], self.dof_theta[e], self.dof_w[e + 1], self.dof_theta[e + 1]]
        f[idx] = n * force_n
        return f

    def element_at(self, x_m):
        if not (0.0 <= x_m <= self.length_m):
            raise ValueError(f"x_m: {x_m} m lies outside the {self.length_m} m track model")
        e = min(int(x_m // self.element_length_m), self.n_elements - 1)
        return e, x_m / self.element_length_m - e

    def rail_deflection(self, u, x_m):
        """Rail deflection at x_m from the nodal displacement vector u."""
        return float(self.load_vector(x_m) @ u)

    def static_deflection(self, x_m, force_n):
        """Full FE static displacement vector under a point force at x_m."""
        return np.linalg.solve(self.K, self.load_vector(x_m, force_n))

    def receptance(self, x_m, frequency_hz):
        """Point receptance (m/N, complex) at x_m, by direct solution of (K + i w C - w^2 M) u = f.

        Uses SciPy's sparse LU where SciPy is installed (the reference side), dense NumPy otherwise.
        """
        f = self.load_vector(x_m).astype(complex)
        try:
            from scipy.sparse import csc_matrix
            from scipy.sparse.linalg import spsolve
        except ImportError:  # pragma: no cover - the engine itself runs without SciPy
            K, C, M, solve = self.K, self.C, self.M, np.linalg.solve
        else:
            K, C, M = csc_matrix(self.K), csc_matrix(self.C), csc_matrix(self.M)

            def solve(a, b):
                return spsolve(csc_matrix(a), b)

        out = []
        for freq in np.atleast_1d(frequency_hz):
            w = 2 * np.pi * freq
            out.append(f @ solve(K + 1j * w * C - w * w * M, f))
        return np.array(out)

    def residual_compliance_at(self, basis: "ModalBasis", x_m):
        """Static compliance (m/N) at x_m that the truncated modes miss."""
        e, s = self.element_at(x_m)
        n = beam.deflection_shape(s, self.element_length_m, self.shear_parameter)
        return float(n @ self.residual_compliance_blocks(basis)[e] @ n)

    def mid_span_m(self):
        """A mid-span position near the model's middle."""
        return (self.bays // 2 + 0.5) * self.spacing_m

    def above_sleeper_m(self):
        return (self.bays // 2) * self.spacing_m

    def foundation_modulus_n_m2(self):
        """Support stiffness smeared over the bay (pad and ballast in series), N/m per m."""
        return self.track.support_stiffness_n_m / self.spacing_m

    def static_compliance_blocks(self):
        """Per element, the 4x4 block of K^-1 over the element's (w, theta, w, theta): the static
        point compliance at x in element e is N(x)^T B_e N(x)."""
        dofs = self.element_dofs()
        return self.static_inverse()[dofs[:, :, None], dofs[:, None, :]]

    def static_inverse(self):
        """K^-1, computed once."""
        if self._static_inverse is None:
            self._static_inverse = np.linalg.inv(self.K)
        return self._static_inverse

    def element_dofs(self):
        """Per element, its (w, theta, w, theta) degrees of freedom (n_elements x 4)."""
        n_el = self.n_elements
        return np.stack([self.dof_w[:n_el], self.dof_theta[:n_el], self.dof_w[1:], self.dof_theta[1:]], axis=1)

    def residual_cross_blocks(self, basis: "ModalBasis", first_offset: int, last_offset: int):
        """The residual's cross term between two points D elements apart, D from first_offset to last_offset: per
        D and element e, the 4x4 block of (K^-1 minus the modes' static part) between element e's (w, theta, w,
        theta) and element e - D's (zeros where e < D). The point compliance's residual (D = 0) is
        residual_compliance_blocks. Flat: ((D - first_offset) n_elements + e, 16)."""
        n_el = self.n_elements
        dofs = self.element_dofs()
        pw, pt = basis.phi_w, basis.phi_theta
        nodal = np.stack([pw[:n_el], pt[:n_el], pw[1 : n_el + 1], pt[1 : n_el + 1]], axis=1)  # (el, 4, modes)
        coeff = basis.weight / (-basis.norm * basis.lam)
        out = np.zeros((last_offset - first_offset + 1, n_el, 4, 4))
        for i, offset in enumerate(range(first_offset, last_offset + 1)):
            e = np.arange(offset, n_el)
            full = self.static_inverse()[dofs[e][:, :, None], dofs[e - offset][:, None, :]]
            out[i, e] = full - np.real(np.einsum("eim,ejm,m->eij", nodal[e], nodal[e - offset], coeff))
        return out.reshape(-1, 16)

    def residual_compliance_blocks(self, basis: "ModalBasis"):
        """Per element, the 4x4 block of the static compliance that the truncated modes miss
        (full K^-1 minus the modes' static part): the residual-flexibility (static) correction."""
        full = self.static_compliance_blocks()
        n_el = self.n_elements
        pw, pt = basis.phi_w, basis.phi_theta
        nodal = np.stack([pw[:n_el], pt[:n_el], pw[1 : n_el + 1], pt[1 : n_el + 1]], axis=1)  # (el, 4, modes)
        coeff = basis.weight / (-basis.norm * basis.lam)
        modal = np.real(np.einsum("eim,ejm,m->eij", nodal, nodal, coeff))
        return full - modal

    # ---- modes
    def modes(self, cutoff_hz=None) -> ModalBasis:
        """Complex modes below ``cutoff_hz`` (default ``numerics.modal_cutoff_hz``; track_modes.solve_modes), kept by
        this track and, between processes, in the cache folder (track_modes.kept_modes)."""
        cutoff_hz = float(cutoff_hz or self.numerics.modal_cutoff_hz)
        if cutoff_hz not in self._modes:
            modes = track_modes.kept_modes(self.M, self.K, self.C, self.dof_w, self.dof_theta, cutoff_hz)
            self._modes[cutoff_hz] = ModalBasis(
                **modes,
                element_length_m=self.element_length_m,
                cutoff_hz=cutoff_hz,
                shear_parameter=self.shear_parameter,
            )
        return self._modes[cutoff_hz]


# ---------------------------------------------------------------- the simplified, co-running track
