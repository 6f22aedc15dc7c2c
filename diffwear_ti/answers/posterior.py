"""A calibration's result carried into a run (``--calibration calibration.csv``, or ``[calibrate] posterior``):
the fitted parameters drawn from their joint normal (the estimates, standard errors and correlations of
calibration.csv), kept within their bounds, each draw its own variant (the swept key ``calibration.draw``), so
that the life of a weld comes out as a number with an interval."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.calibration import DRAW_KEY, DRAWS_TABLE, check_fitted_key
from ..core.errors import ParameterError
from .calibrate import CALIBRATION_COLUMNS, correlation_column

MAX_REDRAWS = 1000
SINGULAR_CORRELATION = 1e-9
"""A correlation matrix whose smallest eigenvalue is below this (of 1: its largest is at least 1) is singular:
two parameters correlated +-1, a combination the calibration did not fix, which no draw can honour."""


@dataclass(frozen=True)
class Posterior:
    """The fitted parameters of a calibration.csv: their keys, estimates, covariance and bounds."""

    keys: tuple
    mean: np.ndarray
    covariance: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    source: str

    def draws(self, n, seed) -> list:
        """``n`` parameter sets ({key: value}) from the joint normal, each within the bounds (a draw outside is
        drawn again), reproducible from ``seed``."""
        rng = np.random.default_rng(seed)
        se = np.sqrt(np.diag(self.covariance))
        unit = np.where(
            np.outer(se, se) > 0,
            self.covariance / np.where(np.outer(se, se) > 0, np.outer(se, se), 1.0),
            np.eye(len(self.keys)),
        )
        factor = se[:, None] * np.linalg.cholesky(unit)  # the correlations are positive definite (read_posterior)
        out = []
        while len(out) < n:
            for _ in range(MAX_REDRAWS):
                value = self.mean + factor @ rng.standard_normal(len(self.keys))
                if np.all(value >= self.lower) and np.all(value <= self.upper):
                    break
            else:
                raise ParameterError(
                    "--calibration",
                    f"the fitted distribution lies mostly outside the parameters' "
                    f"bounds: no draw within them in {MAX_REDRAWS}",
                    self.source,
                )
            out.append({k: float(v) for k, v in zip(self.keys, value)})
        return out


def number(row, column, path, line):
    try:
        value = float(row[column])
    except (TypeError, ValueError):
        raise ParameterError(
            "--calibration", f"line {line}: {column} must be a number, got {row[column]!r}", str(path)
        ) from None
    return value


def read_posterior(path) -> Posterior:
    """A calibration.csv of 'diffwear calibrate'; refused where it cannot be read, lacks its columns, or holds a
    parameter the calibration did not identify or that ended at a bound (its value is no estimate to draw around),
    a parameter twice, a key no calibration fits (unknown, a text, an integer, the grid's or the run's), or
    correlations that are no covariance (not positive definite: a correlation of +-1)."""
    path = Path(path)
    rows = calibration_rows(path)
    keys = tuple(r["parameter"] for r in rows)
    for line, row in enumerate(rows, start=2):
        check_posterior_row(path, keys, line, row)

    def column(name):
        return np.array([number(r, name, path, k) for k, r in enumerate(rows, start=2)])

    se = column("standard_error")
    correlation = np.array(
        [[number(r, correlation_column(key), path, k) for key in keys] for k, r in enumerate(rows, start=2)]
    )
    check_correlation(path, keys, se, correlation)
    covariance = correlation * np.outer(se, se)
    return Posterior(keys, column("estimate"), covariance, column("lower_bound"), column("upper_bound"), str(path))


def calibration_rows(path: Path) -> list:
    """The rows of a calibration.csv (dicts by column), refused where the file cannot be read or lacks its
    columns."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ParameterError("--calibration", f"cannot be read ({err})", str(path)) from None
    if not rows or not set(CALIBRATION_COLUMNS) <= set(rows[0]):
        raise ParameterError(
            "--calibration",
            "is not a calibration.csv of 'diffwear calibrate' (its columns: "
            + ", ".join(CALIBRATION_COLUMNS[:5])
            + ", ...)",
            str(path),
        )
    return rows


def check_posterior_row(path: Path, keys: tuple, line: int, row: dict):
    """A parameter's row is a fitted key, given once, identified, and not at a bound."""
    check_fitted_key(row["parameter"], f"--calibration: line {line}: {row['parameter']}", str(path))
    if keys.index(row["parameter"]) != line - 2:
        raise ParameterError(
            "--calibration",
            f"line {line}: {row['parameter']} is given twice (line "
            f"{keys.index(row['parameter']) + 2} too): one row per fitted parameter",
            str(path),
        )
    if row["identifiable"] != "yes":
        raise ParameterError(
            "--calibration",
            f"line {line}: {row['parameter']} was not identified by the "
            f"calibration ({row['note']}): fix it in the config, or calibrate it with more "
            f"data",
            str(path),
        )
    if row.get("at_bound") in ("lower", "upper"):
        raise ParameterError(
            "--calibration",
            f"line {line}: {row['parameter']} ended at its {row['at_bound']} "
            f"bound: the value is the bound, not a fitted value; widen its bounds and calibrate "
            f"again, or fix it in the config",
            str(path),
        )


def check_correlation(path: Path, keys: tuple, se: np.ndarray, correlation: np.ndarray):
    """Standard errors finite and >= 0, and correlations a symmetric positive definite matrix within [-1, 1]."""
    if not (
        np.all(np.isfinite(se))
        and np.all(se >= 0)
        and np.all(np.isfinite(correlation))
        and np.allclose(correlation, correlation.T, atol=1e-6)
        and np.all(np.abs(correlation) <= 1 + 1e-9)
    ):
        raise ParameterError(
            "--calibration",
            "its standard errors must be finite and >= 0 and its correlations a symmetric matrix within [-1, 1]",
            str(path),
        )
    eigenvalues, vectors = np.linalg.eigh(correlation)
    if eigenvalues[0] < SINGULAR_CORRELATION:
        weights = np.abs(vectors[:, 0])
        tied = [keys[k] for k in np.flatnonzero(weights > 0.1 * weights.max())]
        raise ParameterError(
            "--calibration",
            f"its correlations are no covariance: {' and '.join(tied)} are tied "
            f"(a correlation of +-1, or not positive definite), a combination the calibration did "
            f"not fix; calibrate again with one of them fixed in the config",
            str(path),
        )


def with_draws(data: dict, posterior: Posterior, n, seed) -> dict:
    """Config data whose every variant runs once per parameter draw (the swept key ``calibration.draw``)."""
    if DRAW_KEY in (data.get("sweep") or {}):
        raise ParameterError(f"sweep.{DRAW_KEY}", "is set by --calibration, not by a sweep")
    out = dict(data)
    out[DRAWS_TABLE] = posterior.draws(n, seed)
    return out
