"""The acceptance limits a result is judged against, in one place.

Every consumer (the metrics' quality index, exceedance.csv, monte_carlo.csv, the metrics and contour figures)
takes its limits from :func:`acceptance_limits`, so a limit set in a config means the same everywhere:

- flatness: ``study.flatness_limit_mm`` (EN 14730-2: 0.2 mm; 0.15 and 0.1 for higher track categories);
- gradient: ``study.gradient_limit_mrad``, or where that is 0 the Dutch (ProRail) limit at the line speed, the
  highest speed of the vehicles that carry traffic; the quality index QI is the gradient over it;
- ramp: ``study.ramp_limit_mrad`` on the ramp-angle change over 50 mm (ARTC: 7 mrad), where it is > 0.

A variant's *life* is the MGT at the end of the first wear step after which a metric is beyond its limit.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..physics.metrics import (
    ARTC_RAMP_CHANGE_LIMIT_MRAD,
    EN14730_FLATNESS_LIMITS_MM,
    dutch_gradient_limit_mrad,
    worst_position_m,
)
from .rcf import damage_index_max, first_mgt_initiated, has_fatigue

CRACK_LIMIT = "crack"
CRACK_LABEL = "crack-initiation index 1 (T-gamma damage, truncated by wear)"
"""With fatigue on, crack initiation is a limit too: the index of results.rcf reaching 1."""

LIMIT_METRICS = {"flatness": "vertical_deviation_mm", "gradient": "max_gradient_mrad", "ramp": "ramp_angle_change_mrad"}
"""Each limit and the metric it bounds (the ramp limit applies only where it is set)."""


@dataclass(frozen=True)
class AcceptanceLimits:
    flatness_mm: float
    gradient_mrad: float
    line_speed_km_h: float
    gradient_from_speed: bool
    ramp_change_mrad: float = 0.0
    flatness_classes_mm: tuple = EN14730_FLATNESS_LIMITS_MM
    artc_ramp_change_mrad: float = ARTC_RAMP_CHANGE_LIMIT_MRAD

    def checked(self):
        """(limit name, metric, limit value) of every limit that applies."""
        values = {"flatness": self.flatness_mm, "gradient": self.gradient_mrad, "ramp": self.ramp_change_mrad}
        return [
            (name, metric, values[name])
            for name, metric in LIMIT_METRICS.items()
            if name != "ramp" or self.ramp_change_mrad > 0
        ]

    def label(self, name) -> str:
        """A limit as a verdict names it: ``flatness 0.2 mm``, ``QI = 1 (2.08 mrad at 120 km/h)``."""
        if name == "flatness":
            return f"{self.flatness_mm:g} mm"
        if name == "ramp":
            return f"{self.ramp_change_mrad:g} mrad ramp-angle change over 50 mm"
        if self.gradient_from_speed:
            return f"QI = 1 ({self.gradient_mrad:.3g} mrad at {self.line_speed_km_h:g} km/h)"
        return f"{self.gradient_mrad:.3g} mrad"

    @property
    def gradient_label(self) -> str:
        if self.gradient_from_speed:
            return f"QI = 1: {self.gradient_mrad:.3g} mrad at {self.line_speed_km_h:g} km/h"
        return f"gradient limit {self.gradient_mrad:.3g} mrad"


def acceptance_limits(config) -> AcceptanceLimits:
    """The limits of one variant's config."""
    speed = config.line_speed_km_h
    given = config.study.gradient_limit_mrad
    gradient = given if given > 0 else float(dutch_gradient_limit_mrad(speed))
    return AcceptanceLimits(
        flatness_mm=config.study.flatness_limit_mm,
        gradient_mrad=gradient,
        line_speed_km_h=speed,
        gradient_from_speed=given <= 0,
        ramp_change_mrad=config.study.ramp_limit_mrad,
    )


def result_limits(result):
    """One :class:`AcceptanceLimits` per variant of a study result (its own traffic's line speed)."""
    return [acceptance_limits(c) for c in result.variant_configs]


def first_mgt_over(mgt, values, limit):
    """Per variant (columns of ``values``, one row per entry of ``mgt``), the first MGT at which the value is
    beyond ``limit`` (one per variant), inf where it never is."""
    over = np.asarray(values) > np.asarray(limit)[None, :]
    first = np.argmax(over, axis=0)
    return np.where(over.any(axis=0), np.asarray(mgt)[first], np.inf)


def exceedance_mgt(result, crack=True):
    """Per limit name (flatness, gradient, and ramp where any variant applies it; crack, the crack-initiation
    index reaching 1, where the study ran with fatigue on), every variant's first MGT beyond its limit (inf:
    never, or the limit not applied to that variant); ``crack=False``: the wear limits alone."""
    limits = result_limits(result)
    out = {}
    for name, metric, _ in [c for lim in limits for c in lim.checked()]:
        if name in out:
            continue
        values = np.array([{n: v for n, _, v in lim.checked()}.get(name, np.inf) for lim in limits])
        out[name] = first_mgt_over(result.mgt, result.metrics[metric], values)
    if crack and has_fatigue(result):
        out[CRACK_LIMIT] = first_mgt_initiated(result)
    return out


def beyond_text(mgt, end) -> str:
    """An MGT to a limit as the tables print it: the number, or 'beyond END' where the study never reached it."""
    return f"beyond {end:g}" if math.isinf(mgt) else f"{mgt:.6g}"


def life_mgt(result, crack=True):
    """(first MGT beyond any limit, the limit broken first) per variant; inf and "" where none is broken."""
    over = exceedance_mgt(result, crack)
    names = list(over)
    stack = np.array([over[n] for n in names])
    first = stack.min(axis=0)
    limiting = [names[int(np.argmin(stack[:, v]))] if np.isfinite(first[v]) else "" for v in range(stack.shape[1])]
    return first, limiting


@dataclass(frozen=True)
class Exceedance:
    """A limit broken: which, its label, the MGT of the first step beyond it, and where the metric is set on the
    profile of that step (m from the weld centre)."""

    limit: str
    label: str
    mgt: float
    x_from_weld_m: float


def exceedances(result):
    """Per variant, every limit it breaks, the first broken first (ties by name)."""
    over, limits = exceedance_mgt(result), result_limits(result)
    crack_x_mm = damage_index_max(result)[1] if CRACK_LIMIT in over else None
    return [variant_exceedances(result, v, over, limit, crack_x_mm) for v, limit in enumerate(limits)]


def variant_exceedances(result, v, over, limit, crack_x_mm):
    """Variant ``v``'s :class:`Exceedance` list, from the result's first MGT over each limit (``over``: the
    exceedance_mgt), its limits and, with fatigue on, where the crack index is largest per step (mm)."""
    dx = result.x_m[1] - result.x_m[0]
    out = []
    for name, metric, _ in limit.checked():
        mgt = over[name][v]
        if not np.isfinite(mgt):
            continue
        step = int(np.searchsorted(result.mgt, mgt))
        x = worst_position_m(metric, result.profiles_m[step, v], dx) + result.x_m[0]
        out.append(Exceedance(name, limit.label(name), float(mgt), float(result.from_weld_m(x))))
    if crack_x_mm is not None and np.isfinite(over[CRACK_LIMIT][v]):
        mgt = float(over[CRACK_LIMIT][v])
        x_mm = crack_x_mm[int(np.searchsorted(result.mgt, mgt)), v]
        out.append(Exceedance(CRACK_LIMIT, CRACK_LABEL, mgt, 1e-3 * x_mm))
    return sorted(out, key=lambda e: (e.mgt, e.limit))
