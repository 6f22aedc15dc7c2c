"""The Levenberg-Marquardt fit of a calibration and its linearised uncertainty (:mod:`.calibrate` makes the
misfits: the engine's profiles against the measured ones).

The fit minimises the sum of squares of the misfits (with the log-normal priors as extra terms) in the parameters
scaled to their bounds, ``u`` in [0, 1]; several independent fits (:func:`fit_all`) advance together, each
evaluation of all of them one batch of the simulator.

The uncertainty is the linearised one at the optimum: covariance (J^T J / s^2 + prior precision)^-1, s^2 the
residual variance (RSS over the points less the parameters), the 95 % interval estimate +- 1.96 standard errors
(the points are hundreds: the t and normal quantiles agree to 1 %). A parameter is reported as not identifiable,
with no standard error, where the profiles do not depend on it, where they depend on it only together with the
others (its variance inflation 1 / (1 - R^2) beyond VIF_LIMIT: R, the multiple correlation of its effect on the
profiles with the others', beyond 0.99; two parameters correlated beyond +-0.99 are such a pair), or where its
interval is wider than its bounds. A fit that ends at a bound says so: the value is the bound, not an estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

Z_95 = 1.959963984540054
"""The two-sided 95 % quantile of the normal distribution."""
NOT_IDENTIFIABLE_WIDTH = 1.0
"""A parameter whose 95 % interval is wider than its bounds is not identified by the profiles."""
IDENTIFIED_CORRELATION = 0.99
VIF_LIMIT = 1.0 / (1.0 - IDENTIFIED_CORRELATION**2)
"""The variance inflation of a parameter (the diagonal of the inverse of the Fisher matrix scaled to a unit
diagonal: 1 / (1 - R^2), R the multiple correlation of its Jacobian column, weighted by the precision, with the
others') beyond which the profiles tell it apart from the others no more: R > 0.99, 50x the variance it would have
were the others known. Two parameters whose estimates are correlated by +-0.99 have this inflation each."""
EIGEN_FLOOR = 1e-12
"""Eigenvalues of the scaled Fisher matrix below this fraction of its largest are taken as this fraction: a
combination the profiles do not fix gets a finite, huge variance (its correlations then read +-1), not a
pseudo-inverse's zero."""
MAX_LAMBDA = 1e12
COST_STALL = 1e-6
"""A step that changes the misfit (or is predicted to) by less than this fraction of it ends the fit: the
engine's misfit is smooth in the parameters to about 1e-7 of itself (the contact search's grid), and with n
points a parameter moved by k standard errors changes it by k^2 / n (1e-6 of 2700 points: 0.05 of one)."""


@dataclass
class FitState:
    """One fit under way: the iterate u (the parameters scaled to their bounds, 0..1), its misfit and
    Jacobian, the damping, and how it ended."""

    u: np.ndarray
    damping: float = 1e-2
    residual: np.ndarray = None
    jacobian: np.ndarray = None
    cost: float = math.inf
    iterations: int = 0
    converged: bool = False
    trial: np.ndarray = None
    history: list = field(default_factory=list)


def to_values(parameters, u):
    return np.array([p.lower + ui * (p.upper - p.lower) for p, ui in zip(parameters, u)])


def start_point(parameters, config_values):
    """The config's own value where it lies inside the bounds, else the prior's median, else the middle."""
    u = []
    for p, value in zip(parameters, config_values):
        v = (
            value
            if value is not None and p.lower <= value <= p.upper
            else (p.prior_median if p.has_prior and p.lower <= p.prior_median <= p.upper else 0.5 * (p.lower + p.upper))
        )
        u.append((v - p.lower) / (p.upper - p.lower))
    return np.array(u)


def magnitude(parameter, value) -> float:
    """The scale of a parameter's value: its size, or where it is near 0, 1e-3 of its bounds' smaller nonzero
    size (a hardness exponent fitted from 0 within [0, 2]: 0.002), which a value far inside wide bounds outgrows."""
    nonzero = [abs(b) for b in (parameter.lower, parameter.upper) if b != 0]
    return max(abs(value), 1e-3 * min(nonzero))


def steps_in_u(parameters, u, fraction):
    """The finite-difference step of each parameter, ``fraction`` of its :func:`magnitude`, in u (the bounds'
    width): the Jacobian, and so the uncertainty, does not depend on how wide the bounds are."""
    values = to_values(parameters, u)
    return np.array([fraction * magnitude(p, v) / (p.upper - p.lower) for p, v in zip(parameters, values)])


def perturbed(u, steps):
    """The iterate and its forward (backward at the upper bound) perturbation in each parameter by its step (in
    u): rows of u."""
    steps = np.broadcast_to(np.asarray(steps, dtype=float), u.shape)
    rows = [u.copy()]
    for k in range(u.size):
        e = u.copy()
        e[k] += steps[k] if u[k] + steps[k] <= 1.0 else -steps[k]
        rows.append(e)
    return np.array(rows)


def prior_terms(parameters, values, noise_sd):
    """The log-normal priors as misfit terms in the profiles' unit: noise_sd x (ln v - ln median) / sigma_log."""
    return np.array(
        [
            noise_sd * (math.log(v) - math.log(p.prior_median)) / p.prior_sigma_log
            for p, v in zip(parameters, values)
            if p.has_prior
        ]
    )


def full_misfit(parameters, misfits, u_rows, n_points):
    """Misfits of the iterate and its perturbations with the prior terms appended, and the Jacobian in u."""
    base = misfits[0]
    dof = max(n_points - len(parameters), 1)
    noise_sd = math.sqrt(float(base @ base) / dof)
    with_prior = [
        np.concatenate([m, prior_terms(parameters, to_values(parameters, u), noise_sd)])
        for m, u in zip(misfits, u_rows)
    ]
    steps = np.array([u_rows[k + 1][k] - u_rows[0][k] for k in range(len(parameters))])
    jacobian = np.stack([(with_prior[k + 1] - with_prior[0]) / steps[k] for k in range(len(parameters))], axis=1)
    return with_prior[0], jacobian


def lm_step(state: FitState):
    """The Levenberg-Marquardt step from the state's iterate, kept inside the bounds (a parameter at a bound that
    the step would push out of it is held there and the step solved for the others), and the decrease of the
    misfit the linearised model predicts for it."""
    j, r = state.jacobian, state.residual
    free = np.ones(state.u.size, dtype=bool)
    for _ in range(state.u.size + 1):
        jf = j[:, free]
        jtj = jf.T @ jf
        damped = jtj + state.damping * np.diag(np.maximum(np.diag(jtj), 1e-300))
        delta = np.zeros(state.u.size)
        delta[free] = np.linalg.lstsq(damped, -jf.T @ r, rcond=None)[0]
        blocked = free & (((state.u <= 0.0) & (delta < 0)) | ((state.u >= 1.0) & (delta > 0)))
        if not blocked.any():
            break
        free &= ~blocked
    trial = np.clip(state.u + delta, 0.0, 1.0)
    predicted = r + j @ (trial - state.u)
    return trial, state.cost - float(predicted @ predicted)


def advance(state: FitState, trial_residual, trial_jacobian, tolerance):
    """Accept or reject the trial point: a lower cost moves the iterate (less damping), a higher one raises the
    damping and keeps it; the fit has converged when an accepted step moves no parameter by its ``tolerance`` (in
    u: one number or one per parameter) or lowers the misfit by less than COST_STALL of it."""
    cost = float(trial_residual @ trial_residual)
    first = state.residual is None
    state.iterations += 1
    if first:  # the start: nothing to compare with
        state.residual, state.jacobian, state.cost = trial_residual, trial_jacobian, cost
    elif cost <= state.cost:
        moved = np.abs(state.trial - state.u)
        gain = state.cost - cost
        state.u, state.residual, state.jacobian, state.cost = state.trial, trial_residual, trial_jacobian, cost
        state.damping = max(state.damping / 3.0, 1e-12)
        state.converged = bool(np.all(moved <= tolerance)) or gain <= COST_STALL * cost
    else:
        state.damping *= 10.0
        state.converged = state.damping > MAX_LAMBDA or cost - state.cost <= COST_STALL * state.cost
    state.history.append(cost)


def fit_all(parameters, evaluate, starts, options, log=None):
    """Fit several independent problems together. ``evaluate(requests)`` takes [(problem, parameter values)]
    and returns, per request, the misfit vector of that problem's profiles (m); every round's requests (each
    problem's trial point and its perturbations) go in one call, so one set of kernel launches serves them all.
    Returns the final FitState of each problem."""
    states = [FitState(u=np.asarray(u, dtype=float)) for u in starts]
    for s in states:
        s.trial = s.u
    active = list(range(len(states)))
    while active:
        rows = {
            b: perturbed(states[b].trial, steps_in_u(parameters, states[b].trial, options.step_fraction))
            for b in active
        }
        requests = [(b, to_values(parameters, u)) for b in active for u in rows[b]]
        misfits = evaluate(requests)
        at = 0
        for b in active:
            block = misfits[at : at + len(rows[b])]
            at += len(rows[b])
            residual, jacobian = full_misfit(parameters, block, rows[b], block[0].size)
            tolerance = steps_in_u(parameters, states[b].u, options.relative_tolerance)  # of each value
            advance(states[b], residual, jacobian, tolerance)
        active = [b for b in active if not states[b].converged and states[b].iterations < options.max_iterations]
        for b in active:
            states[b].trial, predicted = lm_step(states[b])
            if 0.0 <= predicted <= COST_STALL * states[b].cost:  # at the minimum: no step would gain anything
                states[b].converged = True
        active = [b for b in active if not states[b].converged]
        if log is not None:
            log(f"calibrate: round {max(s.iterations for s in states)}, {len(active)} fit(s) still moving")
    return states


@dataclass(frozen=True)
class ParameterEstimate:
    """A fitted parameter: its value, standard error, 95 % interval, whether the profiles identify it (where not,
    the error and interval are NaN), and the bound it ended at ('lower', 'upper' or '')."""

    key: str
    value: float
    standard_error: float
    lower_95: float
    upper_95: float
    identifiable: bool
    note: str
    at_bound: str = ""


def scaled_inverse(fisher):
    """(covariance, variance inflations) of a Fisher matrix, through its scaling to a unit diagonal and the
    eigenvalues of that floored at EIGEN_FLOOR of the largest."""
    scale = np.sqrt(np.diag(fisher))
    unit = fisher / np.outer(scale, scale)
    eigenvalues, vectors = np.linalg.eigh(unit)
    floored = np.maximum(eigenvalues, EIGEN_FLOOR * max(float(eigenvalues[-1]), 1e-300))
    inverse = (vectors / floored) @ vectors.T
    return inverse / np.outer(scale, scale), np.diag(inverse)


def tangled_note(parameters, k, correlation, inflation) -> str:
    """Why parameter k is not identified where the profiles fix it only together with another: its most correlated
    partner, the correlation and the multiple correlation R of its variance inflation."""
    others = np.where(np.arange(len(parameters)) == k, 0.0, np.nan_to_num(np.abs(correlation[k])))
    partner = int(np.argmax(others))
    return (
        f"the profiles depend on it only together with {parameters[partner].key} (correlation "
        f"{correlation[k, partner]:+.2f}; R = {math.sqrt(max(1 - 1 / inflation, 0.0)):.4f} "
        f"> {IDENTIFIED_CORRELATION:g}): they fix a combination, not each; fix one in the config"
    )


def estimates(parameters, state: FitState, n_points):
    """The estimates (:class:`ParameterEstimate`) and their correlation matrix from a finished fit (the linearised
    uncertainty)."""
    widths = np.array([p.upper - p.lower for p in parameters])
    values = to_values(parameters, state.u)
    j = state.jacobian[:n_points] / widths[None, :]  # per unit of each parameter
    dof = max(n_points - len(parameters), 1)
    s2 = float(state.residual[:n_points] @ state.residual[:n_points]) / dof
    data_fisher = j.T @ j / max(s2, 1e-300)
    prior = np.array([1.0 / (v * p.prior_sigma_log) ** 2 if p.has_prior else 0.0 for p, v in zip(parameters, values)])
    fisher = data_fisher + np.diag(prior)
    typical = np.array([magnitude(p, v) for p, v in zip(parameters, values)])
    relative = np.sqrt(np.diag(data_fisher)) * typical  # what the profiles say of each, relative to its value
    flat = relative <= 1e-9 * max(float(np.max(relative)), 1e-300)
    covariance = np.full(fisher.shape, np.nan)
    inflation = np.full(len(parameters), np.inf)
    keep = ~flat
    if keep.any():
        covariance[np.ix_(keep, keep)], inflation[keep] = scaled_inverse(fisher[np.ix_(keep, keep)])
    se = np.sqrt(np.abs(np.diag(covariance)))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(se, se)
    out = []
    for k, p in enumerate(parameters):
        tangled = not flat[k] and inflation[k] > VIF_LIMIT
        wide = not flat[k] and 2 * Z_95 * se[k] > NOT_IDENTIFIABLE_WIDTH * widths[k]
        at_bound = "lower" if state.u[k] <= 1e-9 else "upper" if state.u[k] >= 1 - 1e-9 else ""
        if tangled:
            note = tangled_note(parameters, k, correlation, inflation[k])
        elif flat[k]:
            note = "the measured profiles do not depend on it"
        elif wide:
            note = "its 95 % interval is wider than its bounds: the profiles do not identify it"
        elif at_bound:
            note = (
                f"at its {at_bound} bound {p.lower if at_bound == 'lower' else p.upper:g}: the value is the bound, "
                f"not a fitted value (the profiles want it beyond: widen the bounds or check the measurements)"
            )
        elif prior[k] > data_fisher[k, k]:
            note = "its interval is mostly its prior's: the profiles add little"
        else:
            note = ""
        identified = not (flat[k] or tangled or wide)
        error = se[k] if identified else math.nan
        value = float(values[k])
        out.append(
            ParameterEstimate(
                p.key, value, float(error), value - Z_95 * error, value + Z_95 * error, identified, note, at_bound
            )
        )
    return out, correlation
