"""The [calibrate] table: which config keys a calibration from measured profiles fits, their bounds and priors,
and how its fitted uncertainty is carried into a run (``posterior``, ``draws``).

    [calibrate]
    parameters = { "wear.coefficient_scale" = [0.1, 10.0], "wear.hardness_exponent" = [0.0, 2.0] }
    # or, with a log-normal prior (median and the standard deviation of its logarithm):
    # parameters = { "wear.coefficient_scale" = { bounds = [0.1, 10.0], prior = "lognormal", median = 1.0,
    #                                             sigma_log = 1.0 } }
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..core.errors import ParameterError
from .data import DOTTED_KEY
from .spec import ParameterGroup, check_value, param
from .study_config import GROUP_CLASSES

DRAWS_TABLE = "calibration_draws"
"""Config data may carry parameter sets drawn from a calibration (answers.posterior): each variant then runs
once per set (runs.sweep), the swept key DRAW_KEY numbering them."""
DRAW_KEY = "calibration.draw"


@dataclass(frozen=True)
class FittedParameter:
    """One parameter a calibration fits: its config key, its bounds, and its log-normal prior (median, standard
    deviation of the logarithm) or none."""

    key: str
    lower: float
    upper: float
    prior_median: float = math.nan
    prior_sigma_log: float = math.nan

    @property
    def has_prior(self) -> bool:
        return not math.isnan(self.prior_median)


@dataclass(frozen=True)
class Calibration(ParameterGroup):
    """How a calibration is fitted (``diffwear calibrate``) and how its result is carried into a run."""

    SECTION = "calibrate"
    max_iterations: int = param("Levenberg-Marquardt iterations at most", "range", default=30, lo=1, hi=1000)
    relative_tolerance: float = param(
        "the fit stops when no parameter moves by more than this fraction of its "
        "value (as step_fraction) in an iteration, -",
        "positive",
        default=1e-8,
    )
    step_fraction: float = param(
        "the finite-difference step of the Jacobian, as a fraction of each parameter's "
        "value (near 0: of 1e-3 of its bounds' smaller nonzero size), -",
        "range",
        default=1e-4,
        lo=1e-9,
        hi=0.1,
    )
    draws: int = param(
        "with a posterior: parameter sets drawn from it per variant (each its own variant)",
        "range",
        default=20,
        lo=2,
        hi=10000,
    )
    seed: int = param("with a posterior: the seed of the draws", "nonnegative", default=0)
    posterior: str = param(
        "a calibration.csv whose fitted parameters are drawn in a run ('': none; the command "
        "line's --calibration gives it too)",
        "text",
        default="",
    )


PARAMETERS_DOC = (
    "`parameters`: config key = [lower, upper] bounds, or { bounds = [lower, upper], prior = "
    "'lognormal', median = m, sigma_log = s }, within the values the key may take; any real-valued "
    "key of the model (`wear.coefficient_scale`, `wear.hardness_exponent`, `variant.weld_wear_factor`, "
    "...), not the grid's or the run's (`numerics`, `study`, `section`) nor an integer or a text"
)


RUN_GROUPS = ("numerics", "study", "section")
"""Groups whose keys set the grid, the wear section or how far and in what steps the study runs: a calibration
compares profiles on that grid at the measured MGT, so they are the run's, not the model's to fit."""


def check_fitted_key(key, where, source=None):
    """The declaration (dataclass field) of a key a calibration can fit; refused: not a config key, one of
    RUN_GROUPS', or not real-valued (an integer count or seed, a text or a choice: the fit moves it by fractions)."""
    match = DOTTED_KEY.match(str(key))
    if not match:
        raise ParameterError(where, "keys look like 'group.key' or 'vehicle[i].key'", source)
    groups = GROUP_CLASSES
    group, name = match["group"], match["key"]
    if group not in groups or (match["index"] is not None and group != "vehicle"):
        raise ParameterError(
            where,
            f"{group}{'[' + match['index'] + ']' if match['index'] else ''} is no config "
            f"group (known: {', '.join(groups)}; vehicle[i] picks one vehicle)",
            source,
        )
    if group in RUN_GROUPS:
        raise ParameterError(
            where,
            f"a {group} key sets the grid or the run (how far and in what steps), not the "
            f"model: fix it in the config and fit the model's keys",
            source,
        )
    fields = {f.name: f for f in dataclasses.fields(groups[group])}
    if name not in fields:
        raise ParameterError(where, f"unknown key of [{group}] (known: {', '.join(fields)})", source)
    kind = fields[name].type if isinstance(fields[name].type, str) else fields[name].type.__name__
    if kind != "float":
        what = {"int": "an integer", "str": "a text or a choice", "bool": "a yes/no", "tuple": "a list"}.get(kind, kind)
        raise ParameterError(where, f"is {what} key: a calibration fits real-valued keys only", source)
    return fields[name]


def fitted_parameter(key, spec, source=None) -> FittedParameter:
    where = f"calibrate.parameters.{key}"
    declared = check_fitted_key(key, where, source)
    prior = {}
    if isinstance(spec, dict):
        unknown = set(spec) - {"bounds", "prior", "median", "sigma_log"}
        if unknown:
            raise ParameterError(where, f"unknown entries {sorted(unknown)} (bounds, prior, median, sigma_log)", source)
        if spec.get("prior", "lognormal") != "lognormal":
            raise ParameterError(where, f"prior must be 'lognormal', got {spec.get('prior')!r}", source)
        if "prior" in spec or "median" in spec or "sigma_log" in spec:
            prior = {"median": spec.get("median"), "sigma_log": spec.get("sigma_log")}
        bounds = spec.get("bounds")
    else:
        bounds = spec
    if (
        not isinstance(bounds, list)
        or len(bounds) != 2
        or not all(isinstance(b, (int, float)) and not isinstance(b, bool) and math.isfinite(b) for b in bounds)
    ):
        raise ParameterError(where, f"needs bounds [lower, upper] of two finite numbers, got {bounds!r}", source)
    lower, upper = float(bounds[0]), float(bounds[1])
    if not lower < upper:
        raise ParameterError(where, f"the lower bound must be below the upper, got [{lower:g}, {upper:g}]", source)
    for bound in (lower, upper):
        try:
            check_value(str(key), bound, float, declared.metadata)
        except ParameterError as err:  # the fit would try the bound: it must be a value the key may take
            raise ParameterError(where, f"bounds [{lower:g}, {upper:g}]: {err.reason}", source) from None
    if not prior:
        return FittedParameter(str(key), lower, upper)
    median, sigma = prior["median"], prior["sigma_log"]
    for name, value in (("median", median), ("sigma_log", sigma)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ParameterError(
                f"{where}.{name}", f"a log-normal prior needs a positive {name}, got {value!r}", source
            )
    if lower <= 0:
        raise ParameterError(where, "a log-normal prior needs positive bounds", source)
    return FittedParameter(str(key), lower, upper, float(median), float(sigma))


def read_calibration(data: dict, source=None, required=True):
    """(config data without the ``[calibrate]`` table, its Calibration, its fitted parameters); a calibration
    needs its table and at least one parameter."""
    data = dict(data)
    for table in ("sweep", "case") if required else ():
        if data.get(table):
            raise ParameterError(
                table,
                "a calibration runs the measured welds as its variants, so a sweep or cases "
                "would be ignored: remove it (a run of its calibration.toml can sweep)",
                source,
            )
    if required and "calibrate" not in data:
        raise ParameterError(
            "calibrate",
            "missing: a calibration needs a [calibrate] table naming the parameters "
            'it fits (parameters = { "wear.coefficient_scale" = [0.1, 10.0] })',
            source,
        )
    table = data.pop("calibrate", {})
    if not isinstance(table, dict):
        raise ParameterError("calibrate", f"must be a table, got {type(table).__name__}", source)
    parameters = table.get("parameters", {})
    if not isinstance(parameters, dict):
        raise ParameterError("calibrate.parameters", "must be a table of key = [lower, upper]", source)
    calibration = Calibration.from_dict({k: v for k, v in table.items() if k != "parameters"}, source=source)
    fitted = [fitted_parameter(key, spec, source) for key, spec in parameters.items()]
    vehicles = data.get("vehicle") if isinstance(data.get("vehicle"), list) else []
    for p in fitted:
        index = DOTTED_KEY.match(p.key)["index"]
        if index is not None and int(index) >= len(vehicles):
            raise ParameterError(
                f"calibrate.parameters.{p.key}",
                f"there is no vehicle[{index}] (the config has {len(vehicles)})",
                source,
            )
    if required and not fitted:
        raise ParameterError("calibrate.parameters", "names no parameter to fit", source)
    return data, calibration, fitted
