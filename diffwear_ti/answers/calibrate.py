"""Calibrate config parameters (the wear law's, first of all) from measured rail profiles at welds.

The model of a weld is the engine itself: each measured weld is a variant (its traverse, its profile at 0 MGT),
run to the last MGT measured, and its profile at each measured MGT (linear in MGT between wear steps) is read at
the measured positions. The misfit of one profile is the measured heights less the model's, each less its
least-squares line (a measurement fixes neither the mean wear nor the trend), over the wear section; the fit
minimises their sum of squares (with the log-normal priors as extra terms) by Levenberg-Marquardt in the
parameters scaled to their bounds. The Jacobian is the forward difference (a step of ``step_fraction`` of each
parameter's value, so that it and the uncertainty do not depend on the bounds) of perturbed parameter sets run as
extra variants **in the same kernel launches** as the iterate itself: a fit of P parameters over W welds is
W x (P + 1) variants a step. Several independent fits (``fit_all``) are batched the same way.

The fit and its uncertainty: :mod:`.least_squares`.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from ..config.data import flat_keys, same_setting
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..physics.profile_files import read_once
from ..runs import runner
from ..runs.preflight import check_settings_read
from ..runs.sweep import plan
from .assess import weld_variant
from .least_squares import FitState, estimates, fit_all, start_point, to_values
from .measurements import detrended


def config_values(config, parameters):
    """Each parameter's value in the config (``vehicle.key``: the first vehicle's; None where there is none)."""
    flat = flat_keys(config.to_dict())
    out = []
    for p in parameters:
        group, _, key = p.key.partition(".")
        out.append(flat.get(p.key, flat.get(f"{group}[0].{key}")))
    return [v if isinstance(v, (int, float)) and not isinstance(v, bool) else None for v in out]


def weld_cases(welds, requests):
    """The [[case]] tables of a round: per request ({config key: value}) and weld, the weld's files and the
    request's values (named by the weld alone where there is one request)."""
    cases = []
    for r, values in enumerate(requests):
        for weld in welds:
            case = {"name": weld.name if len(requests) == 1 else f"r{r}__{weld.name}"}
            case.update({f"variant.{k}": v for k, v in weld_variant(weld).items() if k != "name"})
            case.update({key: float(v) for key, v in values.items()})
            cases.append(case)
    return cases


def run_plan_of(base_data, welds, requests, source=None):
    """The plan of every request's welds (variant r x len(welds) + w), in as few kernel launches as the keys
    allow: requests that differ only in per-variant keys share them."""
    return plan({**base_data, "case": weld_cases(welds, requests)}, source)


def run_requests(base_data, welds, requests, source=None, log=None):
    """Check and run :func:`run_plan_of`."""
    run_plan = run_plan_of(base_data, welds, requests, source)
    runner.check(run_plan, source)
    return runner.run(run_plan, log=log or (lambda message: None))


def calibration_base(data, welds, total_mgt=None):
    """The config data a calibration runs: one measured-weld variant (the cases set each weld's files), no
    sweep, to ``total_mgt`` (default: the last MGT measured)."""
    base = copy.deepcopy({k: v for k, v in data.items() if k not in ("sweep", "case", "calibrate")})
    base["variant"] = [weld_variant(welds[0])]
    last = max(p.mgt for w in welds for p in w.profiles) if total_mgt is None else total_mgt
    base.setdefault("study", {})["total_mgt"] = last
    return base


def model_heights(result, v, profile):
    """Variant v's model profile at the profile's MGT (linear between wear steps), at its measured positions."""
    mgt = result.mgt
    k = int(np.clip(np.searchsorted(mgt, profile.mgt), 1, mgt.size - 1))
    w = (profile.mgt - mgt[k - 1]) / (mgt[k] - mgt[k - 1])
    z = (1 - w) * result.profiles_m[k - 1, v] + w * result.profiles_m[k, v]
    x = result.x_m - result.config.section.weld_position_m
    return np.interp(profile.x_from_weld_m, x, z)


def in_section(profile, config):
    """Which of the profile's points lie in the wear section (a profile shorter than it is fitted where it is)."""
    start = -config.section.weld_position_m
    x = profile.x_from_weld_m
    return (x >= start - 1e-12) & (x <= start + config.section.length_m + 1e-12)


PROFILE_COLUMNS = (
    "weld",
    "mgt",
    "file",
    "from_mm",
    "to_mm",
    "points",
    "coverage",
    "measured_rms_um",
    "model_rms_um",
    "residual_rms_um",
    "scatter_um",
)
"""calibration_profiles.csv's columns: per measured profile, the span of it the fit used (mm from the weld
centre), its points, the share of the wear section it covers, the rms of the measured and the fitted heights about
their lines, of the residual, and the profile's own point-to-point scatter."""
RELIEF_RATIO_LIMIT = 5.0
"""A weld whose measured heights (about their lines) vary more than this many times as much as the fitted model's,
or less than 1/this, is no fit: the model cannot give such wear (heights in another unit than their header says,
or a starting profile missing)."""


@dataclass(frozen=True)
class ProfileFit:
    """One measured profile against the fitted model (all heights in m, about their lines)."""

    weld: str
    mgt: float
    path: object
    from_m: float
    to_m: float
    points: int
    coverage: float
    measured_rms_m: float
    model_rms_m: float
    residual_rms_m: float
    scatter_m: float


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else math.nan


def point_scatter(height_m) -> float:
    """A profile's own measurement scatter: the rms of its second differences over sqrt(6) (the standard
    deviation of independent noise; a smooth profile's curvature adds little at a survey's spacing)."""
    return rms(np.diff(height_m, 2)) / math.sqrt(6.0) if len(height_m) > 2 else math.nan


def profile_fits(result, welds) -> list:
    """Every measured profile against the run at the fitted values (variant w is weld w)."""
    out = []
    length = result.config.section.length_m
    for v, weld in enumerate(welds):
        for profile in weld.profiles:
            keep = in_section(profile, result.config)
            x = profile.x_from_weld_m[keep]
            measured = detrended(x, profile.height_m[keep])
            misfit = profile_misfit(result, v, profile)
            out.append(
                ProfileFit(
                    weld.name,
                    profile.mgt,
                    profile.path,
                    float(x[0]),
                    float(x[-1]),
                    int(x.size),
                    float(min((x[-1] - x[0]) / length, 1.0)),
                    rms(measured),
                    rms(measured - misfit),
                    rms(misfit),
                    point_scatter(profile.height_m[keep]),
                )
            )
    return out


def implausible_relief(fits, welds, estimates):
    """(the profile to name, why the fit is no result) or None: a weld whose measured heights vary more than
    RELIEF_RATIO_LIMIT times as much as the fitted model's (or less than 1/that): wear no parameter reaches."""
    bounds = [f"{e.key} at its {e.at_bound} bound" for e in estimates if e.at_bound]
    for weld in welds:
        mine = [f for f in fits if f.weld == weld.name]
        measured = math.sqrt(sum(f.measured_rms_m**2 * f.points for f in mine) / sum(f.points for f in mine))
        model = math.sqrt(sum(f.model_rms_m**2 * f.points for f in mine) / sum(f.points for f in mine))
        ratio = measured / model if model > 0 else math.inf
        if not 1.0 / RELIEF_RATIO_LIMIT <= ratio <= RELIEF_RATIO_LIMIT:
            return (
                weld.profiles[0].path,
                f"weld {weld.name}: its measured heights vary by {1e3 * measured:.3g} mm "
                f"rms about their lines, {ratio:.3g}x the fitted model's {1e3 * model:.3g} mm"
                + (f" ({', '.join(bounds)})" if bounds else "")
                + ": no wear the model gives; heights in another "
                f"unit than their header says (um as height_mm?), or a starting profile "
                f"({weld.name}_geometry.csv) missing? Nothing was written",
            )
    return None


def profile_misfit(result, v, profile):
    """Measured less model heights over the wear section, each less its own line (m)."""
    keep = in_section(profile, result.config)
    x = profile.x_from_weld_m[keep]
    return detrended(x, profile.height_m[keep]) - detrended(x, model_heights(result, v, profile)[keep])


def simulator(base_data, problems, parameters, source=None, log=None):
    """The ``evaluate`` of :func:`fit_all` for problems that are each a list of measured welds (sharing the
    welds' files: only their measured heights may differ)."""
    welds = problems[0]

    def evaluate(requests):
        values = [{p.key: v for p, v in zip(parameters, vals)} for _, vals in requests]
        result = run_requests(base_data, welds, values, source, log)
        stopped = int(np.count_nonzero(result.diagnostics["runaway_cause"][-1] > 0))
        if stopped and log is not None:
            log(f"calibrate: {stopped} trial variant(s) ran away (their misfit counts as it stands)")
        return [
            np.concatenate(
                [
                    profile_misfit(result, r * len(welds) + w, profile)
                    for w, weld in enumerate(problems[problem])
                    for profile in weld.profiles
                ]
            )
            for r, (problem, _) in enumerate(requests)
        ]

    return evaluate


CALIBRATION_COLUMNS = (
    "parameter",
    "estimate",
    "standard_error",
    "lower_95",
    "upper_95",
    "lower_bound",
    "upper_bound",
    "prior",
    "identifiable",
    "at_bound",
    "note",
    "residual_rms_um",
    "points",
    "welds",
    "profiles",
    "iterations",
    "converged",
)
"""calibration.csv's columns, then one correlation column per parameter (:func:`correlation_column`)."""


def correlation_column(key) -> str:
    return f"correlation__{key}"


@dataclass(frozen=True)
class CalibrationFit:
    """A finished calibration: the estimates (in the parameters' order), their correlation, and the fit."""

    estimates: list
    correlation: np.ndarray
    residual_rms_m: float
    points: int
    welds: int
    profiles: int
    iterations: int
    converged: bool


def finished_fit(parameters, state: FitState, welds) -> CalibrationFit:
    n_points = state.residual.size - sum(p.has_prior for p in parameters)
    found, correlation = estimates(parameters, state, n_points)
    misfit = state.residual[:n_points]
    return CalibrationFit(
        found,
        correlation,
        float(np.sqrt(misfit @ misfit / n_points)),
        n_points,
        len(welds),
        sum(len(w.profiles) for w in welds),
        state.iterations,
        state.converged,
    )


def start_of(base_data, parameters, source=None):
    """Where a fit of the config data starts, scaled to the bounds (:func:`start_point` of its values)."""
    return start_point(parameters, config_values(Config.from_dict(base_data, source=source), parameters))


def check_parameters_read(base_data, welds, parameters, source=None):
    """Refuses a fitted key the measured welds' model does not read (``variant.weld_wear_factor`` on traverses,
    which have no weld_repair model): at either bound it would change nothing, and the fit would report it only
    after its first round. Checked with each parameter at its bounds, before anything runs."""
    for p in parameters:
        values = [{p.key: v} for v in (p.lower, 0.5 * (p.lower + p.upper), p.upper)]
        try:
            check_settings_read(run_plan_of(base_data, welds, values, source).groups, source)
        except ParameterError as err:
            if not same_setting(err.key, p.key):  # the base's own setting: named as it is
                raise
            reason = f"the measured welds' profiles do not depend on it: {err.key} {err.reason}"
            raise ParameterError(f"calibrate.parameters.{p.key}", reason, source) from None


def start_values(base_data, parameters, source=None):
    """The start of a fit as one request: [{key: value}]."""
    return [{p.key: v for p, v in zip(parameters, to_values(parameters, start_of(base_data, parameters, source)))}]


def calibrate(data, welds, parameters, options, source=None, log=None):
    """Fit ``parameters`` to the measured ``welds`` (config data without its [calibrate] table); returns the
    :class:`CalibrationFit` and the run of the welds at the fitted values (its run at the bounds where the fit
    ended at one)."""
    base = calibration_base(data, welds)
    check_parameters_read(base, welds, parameters, source)
    start = start_of(base, parameters, source)
    with read_once():  # every evaluation checks and runs the same traverses: each file read once
        state = fit_all(parameters, simulator(base, [welds], parameters, source, log), [start], options, log)[0]
        fit = finished_fit(parameters, state, welds)
        fitted = run_requests(base, welds, [{p.key: e.value for p, e in zip(parameters, fit.estimates)}], source, log)
    return fit, fitted
