"""The finite-element track's complex modes below a cut-off, solved from its mass, damping and stiffness matrices
(:func:`solve_modes`) and kept between processes (:func:`kept_modes`, core.array_cache): a study's start reads
them back, the same bits, instead of solving them again (the dense eigensolutions took about 0.2 s of every
process's start)."""

from pathlib import Path

import numpy as np

from ..core.array_cache import cache_folder, cached_arrays, code_key, content_key, linear_algebra_key

MODE_ARRAYS = ("lam", "phi_w", "phi_theta", "norm", "weight")
"""The arrays of a ``ModalBasis`` (engine.track) that the eigensolution gives."""


def solve_modes(M, K, C, dof_w, dof_theta, cutoff_hz: float) -> dict:
    """The ``MODE_ARRAYS`` of the track's complex modes below ``cutoff_hz``: undamped real modes up to three times
    the cut-off form a reduced basis in which the damped (non-proportional) system is solved exactly as a
    first-order eigenproblem; one of each conjugate pair (weight 2) and the real modes (weight 1), by |lambda|."""
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)
    omega2, vec = np.linalg.eigh(Linv @ K @ Linv.T)
    keep = np.sqrt(np.clip(omega2, 0, None)) / (2 * np.pi) < 3.0 * cutoff_hz
    phi = Linv.T @ vec[:, keep]  # mass-normalised real modes
    om2 = omega2[keep]
    cr = phi.T @ C @ phi
    nr = om2.size
    A = np.block([[np.zeros((nr, nr)), np.eye(nr)], [-np.diag(om2), -cr]])
    lam, vecs = np.linalg.eig(A)
    # keep one of each conjugate pair (Im > 0) and the real modes, below the cut-off
    is_real = np.abs(lam.imag) <= 1e-9 * np.abs(lam)
    chosen = ((lam.imag > 0) | is_real) & (np.abs(lam) / (2 * np.pi) < cutoff_hz)
    lam = lam[chosen]
    q = vecs[:nr, chosen]  # displacement part in the reduced coordinates
    u = phi @ q
    norm = np.einsum("ij,ij->j", u, (2 * lam[None, :] * (M @ u) + C @ u))
    weight = np.where(is_real[chosen], 1.0, 2.0)
    order = np.argsort(np.abs(lam))
    return {
        "lam": lam[order],
        "phi_w": u[dof_w][:, order],
        "phi_theta": u[dof_theta][:, order],
        "norm": norm[order],
        "weight": weight[order],
    }


def modes_cache_file(M, K, C, dof_w, dof_theta, cutoff_hz: float) -> Path:
    """Where the modes are kept: named by the matrices, the degrees of freedom read, the cut-off, this module's
    code and the linear algebra that solves them (core.array_cache.linear_algebra_key)."""
    key = content_key(M, K, C, dof_w, dof_theta, float(cutoff_hz), code_key(__file__), linear_algebra_key())
    return cache_folder() / f"track_modes_{key}.npz"


def kept_modes(M, K, C, dof_w, dof_theta, cutoff_hz: float) -> dict:
    """:func:`solve_modes`'s arrays, read from the cache folder where an earlier process kept them."""
    path = modes_cache_file(M, K, C, dof_w, dof_theta, cutoff_hz)
    modes = cached_arrays(path, lambda: solve_modes(M, K, C, dof_w, dof_theta, cutoff_hz), MODE_ARRAYS)
    return {name: modes[name] for name in MODE_ARRAYS}
