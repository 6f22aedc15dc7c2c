"""The co-running track: two masses on springs and dampers, moving with the wheel, tuned to the beam track's
receptance (numerics.track_model 'co_running': faster, no sleeper passing)."""

import numpy as np

from .track import ModalBasis, TrackModel, winkler_beta_1_m


def two_dof_receptance(params, frequency_hz):
    """Receptance (m/N) of the co-running rail mass on a pad, on a sleeper mass on ballast.

    params: (m_rail_kg, k_pad_n_m, c_pad_n_s_m, m_sleeper_kg, k_ballast_n_m, c_ballast_n_s_m).
    """
    mr, kp, cp, ms, kb, cb = params
    iw = 2j * np.pi * np.asarray(frequency_hz, dtype=np.float64)
    zp = kp + iw * cp
    zb = kb + iw * cb
    sleeper = ms * iw**2 + zp + zb
    return (sleeper) / ((mr * iw**2 + zp) * sleeper - zp * zp)


def fit_two_dof(frequency_hz, target, initial, iterations=60):
    """Levenberg-Marquardt fit of the six 2-DOF parameters (in log form, so all stay positive) to a
    complex target receptance, minimising the complex log error (magnitude in nepers and phase)."""
    f = np.asarray(frequency_hz, dtype=np.float64)
    log_target = np.log(target)

    def residual(logp):
        r = np.log(two_dof_receptance(np.exp(logp), f)) - log_target
        return np.concatenate([r.real, r.imag])

    p = np.log(np.asarray(initial, dtype=np.float64))
    r = residual(p)
    damping = 1e-2
    for _ in range(iterations):
        jac = np.empty((r.size, p.size))
        for k in range(p.size):
            dp = np.zeros_like(p)
            dp[k] = 1e-6
            jac[:, k] = (residual(p + dp) - r) / 1e-6
        jtj, jtr = jac.T @ jac, jac.T @ r
        while True:
            step = np.linalg.solve(jtj + damping * np.diag(np.diag(jtj)), -jtr)
            trial = residual(p + step)
            if trial @ trial < r @ r:
                p, r = p + step, trial
                damping = max(damping / 3, 1e-9)
                break
            damping *= 4
            if damping > 1e9:
                return np.exp(p), r
    return np.exp(p), r


class CoRunningTrack:
    """The two-degree-of-freedom track that runs with the wheel: a rail mass on a pad, on a sleeper
    mass on ballast, with parameters tuned to the beam model's point receptance.

    Tuning: a least-squares fit of the complex logarithm of the 2-DOF receptance to the beam's
    mid-span receptance over ``band_hz`` (log-spaced), started from the physical pad and ballast and
    an effective rail length. It has no position dependence, so it misses the sleeper-passing
    variation and the pinned-pinned resonance; :attr:`fit_error_db` is the RMS magnitude error
    of the fit over the band.

    It offers the interface the dynamics engine uses, with its two complex modes given the same
    deflection at every node (and zero rotation), so the same kernel integrates it.
    """

    def __init__(self, beam: TrackModel, band_hz=(20.0, 2000.0), n_frequencies=120):
        self.beam = beam
        self.length_m = beam.length_m
        self.spacing_m = beam.spacing_m
        self.element_length_m = beam.element_length_m
        self.n_elements = beam.n_elements
        self.n_nodes = beam.n_nodes
        self.max_wheel_load_n = beam.max_wheel_load_n
        freq = np.geomspace(band_hz[0], band_hz[1], n_frequencies)
        target = beam.receptance(beam.mid_span_m(), freq)
        rail, track = beam.rail, beam.track
        beta = winkler_beta_1_m(rail.bending_stiffness_n_m2, beam.foundation_modulus_n_m2())
        supports = 1.0 / (beta * self.spacing_m)  # supports sharing the load (Winkler: 2/beta of rail)
        initial = (
            rail.mass_per_length_kg_m / beta,
            track.pad_stiffness_n_m * supports,
            track.pad_damping_n_s_m * supports,
            track.rail_seat_mass_kg * supports,
            track.ballast_stiffness_n_m * supports,
            track.ballast_damping_n_s_m * supports,
        )
        self.parameters, _ = fit_two_dof(freq, target, initial)
        fitted = two_dof_receptance(self.parameters, freq)
        self.fit_error_db = float(np.sqrt(np.mean((20 * np.log10(np.abs(fitted) / np.abs(target))) ** 2)))
        self.band_hz = band_hz
        self._basis = None

    def describe(self):
        names = (
            "rail_mass_kg",
            "pad_stiffness_n_m",
            "pad_damping_n_s_m",
            "sleeper_mass_kg",
            "ballast_stiffness_n_m",
            "ballast_damping_n_s_m",
        )
        return dict(zip(names, (float(v) for v in self.parameters)), fit_error_db=self.fit_error_db)

    def receptance(self, x_m, frequency_hz):
        return two_dof_receptance(self.parameters, frequency_hz)

    def static_compliance_m_n(self):
        _mr, kp, _cp, _ms, kb, _cb = self.parameters
        return 1.0 / kp + 1.0 / kb

    @property
    def M(self):
        return np.diag([self.parameters[0], self.parameters[3]])

    @property
    def K(self):
        kp, kb = self.parameters[1], self.parameters[4]
        return np.array([[kp, -kp], [-kp, kp + kb]])

    @property
    def C(self):
        cp, cb = self.parameters[2], self.parameters[5]
        return np.array([[cp, -cp], [-cp, cp + cb]])

    def load_vector(self, x_m, force_n=1.0):
        """The wheel acts on the co-running rail mass wherever it is."""
        return np.array([force_n, 0.0])

    def static_deflection(self, x_m, force_n):
        return np.linalg.solve(self.K, self.load_vector(x_m, force_n))

    def rail_deflection(self, u, x_m):
        return float(u[0])

    def modes(self, cutoff_hz=None) -> ModalBasis:
        if self._basis is None:
            M, K, C = self.M, self.K, self.C
            minv = np.diag(1.0 / np.diag(M))
            A = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ K, -minv @ C]])
            lam, vecs = np.linalg.eig(A)
            is_real = np.abs(lam.imag) <= 1e-9 * np.abs(lam)
            chosen = (lam.imag > 0) | is_real
            lam, u = lam[chosen], vecs[:2, chosen]
            norm = np.einsum("ij,ij->j", u, 2 * lam[None, :] * (M @ u) + C @ u)
            weight = np.where(is_real[chosen], 1.0, 2.0)
            rail_row = np.repeat(u[0:1, :], self.n_nodes, axis=0)
            self._basis = ModalBasis(
                lam=lam,
                phi_w=rail_row,
                phi_theta=np.zeros_like(rail_row),
                norm=norm,
                weight=weight,
                element_length_m=self.element_length_m,
                cutoff_hz=float(cutoff_hz or self.beam.numerics.modal_cutoff_hz),
            )
        return self._basis

    def residual_compliance_blocks(self, basis):
        return np.zeros((self.n_elements, 4, 4))
