"""The life of a weld as a number with an interval: over the parameter draws of a calibration (the swept
``calibration.draw``), per point of the other swept keys, the MGT to each limit as median and 5th and 95th
percentile, and the share of draws that break it within the study. A draw that never breaks a limit counts as
lasting beyond the study (its MGT is inf: the percentiles are taken without interpolation, so they are MGT the
draws reached, or 'beyond')."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.calibration import DRAW_KEY
from .limits import exceedance_mgt

QUANTILES = (("median", 0.5), ("p05", 0.05), ("p95", 0.95))


@dataclass(frozen=True)
class LifeInterval:
    """One point (its swept values but the draw) and one limit: the quantiles of the MGT to it over the draws."""

    point: tuple
    limit: str
    draws: int
    quantiles: dict
    share_over: float


def quantile(values, q):
    """The q-quantile of a sample that may hold inf, without interpolation (a value the sample holds)."""
    values = np.asarray(values, dtype=float)
    return float(np.quantile(values, q, method="inverted_cdf")) if values.size else math.nan


def point_keys(result):
    return [k for k in result.swept if k != DRAW_KEY]


def life_intervals(result):
    """Every point's :class:`LifeInterval` per limit, points in the order of their first variant."""
    keys = point_keys(result)
    points = []
    for v in range(len(result.variant_names)):
        point = tuple(result.swept[k][v] for k in keys)
        if point not in points:
            points.append(point)
    out = []
    for name, first in exceedance_mgt(result).items():
        for point in points:
            sel = [v for v in range(len(result.variant_names)) if tuple(result.swept[k][v] for k in keys) == point]
            values = first[sel]
            out.append(
                LifeInterval(
                    point,
                    name,
                    len(sel),
                    {q: quantile(values, p) for q, p in QUANTILES},
                    float(np.mean(np.isfinite(values))),
                )
            )
    return out


def has_draws(result) -> bool:
    return DRAW_KEY in result.swept
