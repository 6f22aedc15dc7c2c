"""A measured hardness traverse read as the paper's lambda/Delta weld repair (the inverse of
:func:`diffwear_ti.physics.profiles.weld_repair_hardness`).

On each side of the weld centre, at u = |x| - a from the fusion line (a: half the repair's length),

    H = H_w                                  inside the repair (u < 0),
    H = H0 + (Delta / 2) sin(2 pi u / lambda)  in the heat-affected zone (0 <= u <= lambda),
    H = H0                                   in the parent rail beyond it.

For given (lambda, a) the model is linear in (H0, Delta / 2, H_w): every pair of a grid is solved by least
squares (its normal equations in closed form), the best pair refined on a finer grid. Each side is fitted on
its own (a repair is often asymmetric), and the traverse's lambda and Delta are the larger of the two sides':
the longer and deeper heat-affected zone is the one the acceptance envelope judges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COARSE_STEP_M = 1e-3
FINE_STEP_M = 1e-4
MIN_VARIATION_LENGTH_M = 2e-3
MAX_VARIATION_LENGTH_M = 0.3
MAX_HALF_REPAIR_LENGTH_M = 0.1
"""The search's range: heat-affected zones up to 300 mm a side and repairs up to 200 mm long (a wide-gap
aluminothermic weld is 75 mm), and no further than the traverse reaches."""
COARSE_READINGS = 400
"""The coarse grid sees at most this many readings a side (every k-th of a denser traverse); the fine one all."""


@dataclass(frozen=True)
class SideFit:
    """One side's fitted weld repair: lengths in m, hardness in HV, the rms residual in HV."""

    variation_length_m: float
    magnitude_hv: float
    half_repair_length_m: float
    parent_hv: float
    weld_hv: float
    rms_hv: float


@dataclass(frozen=True)
class WeldRepairFit:
    before: SideFit
    after: SideFit
    rms_hv: float

    @property
    def variation_length_m(self) -> float:
        return max(self.before.variation_length_m, self.after.variation_length_m)

    @property
    def magnitude_hv(self) -> float:
        return max(self.before.magnitude_hv, self.after.magnitude_hv)

    @property
    def repair_length_m(self) -> float:
        return self.before.half_repair_length_m + self.after.half_repair_length_m


def side_sums(distance_m, hardness_hv, variation_length_m, half_repair_m):
    """For one lambda and every a: the normal equations of the side model in (H0, Delta / 2) over the readings
    outside the repair, and the mean inside it (H_w); returns the coefficients (a x 3) and the squared residual."""
    u = distance_m[None, :] - half_repair_m[:, None]
    inside = u < 0
    sine = np.where((u >= 0) & (u <= variation_length_m), np.sin(2.0 * np.pi * u / variation_length_m), 0.0)
    h = hardness_hv[None, :]
    n_out, n_in = np.sum(~inside, axis=1), np.sum(inside, axis=1)
    s1, s2 = np.sum(sine, axis=1), np.sum(sine**2, axis=1)
    b0, b1 = np.sum(np.where(inside, 0.0, h), axis=1), np.sum(sine * h, axis=1)
    b_in = np.sum(np.where(inside, h, 0.0), axis=1)
    det = n_out * s2 - s1**2
    solvable = det > 1e-12 * np.maximum(n_out * s2, 1e-300)
    parent = np.where(solvable, (s2 * b0 - s1 * b1) / np.where(solvable, det, 1.0), b0 / np.maximum(n_out, 1))
    half_delta = np.where(solvable, (n_out * b1 - s1 * b0) / np.where(solvable, det, 1.0), 0.0)
    weld = b_in / np.maximum(n_in, 1)
    rss = np.sum(hardness_hv**2) - parent * b0 - half_delta * b1 - weld * b_in
    return np.stack([parent, half_delta, weld], axis=1), rss


def best_pair(distance_m, hardness_hv, lengths_m, halves_m):
    """The (lambda, a) pair of the grid with the least squared residual, its coefficients (H0, Delta / 2, H_w)
    and rms."""
    best = (np.inf, None)
    for lam in lengths_m:
        coefficients, rss = side_sums(distance_m, hardness_hv, lam, halves_m)
        k = int(np.argmin(rss))
        if rss[k] < best[0]:
            best = (rss[k], (lam, halves_m[k], coefficients[k]))
    lam, half, coefficients = best[1]
    return lam, half, coefficients, float(np.sqrt(max(best[0], 0.0) / distance_m.size))


def fit_side(distance_m, hardness_hv) -> SideFit:
    """One side's repair from its readings at ``distance_m`` from the weld centre (>= 0)."""
    far = float(distance_m.max())
    mean_hv = float(np.mean(hardness_hv))
    hardness_hv = hardness_hv - mean_hv  # the residual's sums then carry no 274^2 to cancel
    every = max(1, distance_m.size // COARSE_READINGS)
    lengths = np.arange(MIN_VARIATION_LENGTH_M, min(far, MAX_VARIATION_LENGTH_M) + 1e-12, COARSE_STEP_M)
    halves = np.arange(0.0, min(far, MAX_HALF_REPAIR_LENGTH_M) + 1e-12, COARSE_STEP_M)
    lam, half, _, _ = best_pair(distance_m[::every], hardness_hv[::every], lengths, halves)
    fine = np.arange(-COARSE_STEP_M, COARSE_STEP_M + 1e-12, FINE_STEP_M)
    lam, half, (parent, half_delta, weld), _ = best_pair(
        distance_m, hardness_hv, np.clip(lam + fine, MIN_VARIATION_LENGTH_M, None), np.clip(half + fine, 0.0, None)
    )
    u = distance_m - half
    model = np.where(u < 0, weld, parent + half_delta * np.where(u <= lam, np.sin(2.0 * np.pi * u / lam), 0.0))
    rms = float(np.sqrt(np.mean((model - hardness_hv) ** 2)))  # direct: the sums' residual cancels to 1e-7 HV
    if not np.any(distance_m < half):  # no reading inside the repair: its hardness is not measured
        weld = np.nan
    return SideFit(
        float(lam), float(2.0 * half_delta), float(half), mean_hv + float(parent), mean_hv + float(weld), rms
    )


def fit_weld_repair(positions_m, hardness_hv) -> WeldRepairFit:
    """The weld repair of a traverse (positions in m from the weld centre, both sides measured)."""
    x, h = np.asarray(positions_m, dtype=np.float64), np.asarray(hardness_hv, dtype=np.float64)
    sides = []
    for keep in (x <= 0, x >= 0):
        if np.count_nonzero(keep) < 5:
            raise ValueError(
                "the traverse needs at least 5 readings on each side of the weld centre to fit lambda and Delta"
            )
        sides.append(fit_side(np.abs(x[keep]), h[keep]))
    before, after = sides
    n_before, n_after = np.count_nonzero(x <= 0), np.count_nonzero(x >= 0)
    rms = float(np.sqrt((n_before * before.rms_hv**2 + n_after * after.rms_hv**2) / (n_before + n_after)))
    return WeldRepairFit(before, after, rms)
