"""The CSV tables of a study result, each written atomically (a partial file, then a rename):

- ``metrics.csv``: one row per variant and wear step, its metrics, status and plasticity verdicts;
- ``exceedance.csv``: per variant, its final metrics, its limits and the first MGT beyond each (unknown past a
  runaway);
- ``monte_carlo.csv``: with a swept ``traffic.seed``, statistics over the realisations per point of the other
  swept keys;
- ``life_intervals.csv``: with a calibration's parameter draws, the MGT to each limit as median and 5-95 %;
- ``runaways.csv``: a Monte Carlo or calibrated run's runaways, one row each (the summary counts them).

Every limit comes from :mod:`diffwear_ti.results.limits`, the same rule as the figures'.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config.calibration import DRAW_KEY
from ..core.atomic import csv_writer
from ..results import rcf
from ..results.intervals import life_intervals, point_keys
from ..results.limits import beyond_text, exceedance_mgt, result_limits
from ..results.schema import PLASTIC_DIAGNOSTICS
from ..results.status import after_the_answer, any_runaway, first_mgt_cell, runaways, statuses

RUNAWAY_FILE = "runaways.csv"
RUNAWAY_COLUMNS = ("variant_id", "variant", "cause", "mgt", "after_limit")


def many_realisations(result) -> bool:
    """A Monte Carlo or calibrated run: its variants are realisations (a swept traffic.seed or parameter draw)."""
    return "traffic.seed" in result.swept or DRAW_KEY in result.swept


CSV_COLUMNS = (
    "mgt",
    "status",
    "max_vertical_deviation_mm",
    "versine_1m_mm",
    "max_abs_gradient_mrad",
    "ramp_angle_change_50mm_mrad",
    "peak_p0_mpa",
    "loss_of_contact",
)


def plastic_columns():
    """metrics.csv's plasticity columns: per verdict (and its mean - 1 standard error twin) yes/no, the largest
    p0 over the limit, and where (mm from the weld centre)."""
    return [c for _, name in PLASTIC_DIAGNOSTICS for c in (name, f"{name}_ratio", f"{name}_x_mm")]


def step_diagnostics(result, s, v):
    """metrics.csv's diagnostic columns of variant v at step s: empty at step 0 (diagnostics exist for the wear
    steps 1..n, row s - 1)."""
    if s == 0:
        return ["", ""] + ["", "", ""] * len(PLASTIC_DIAGNOSTICS)

    def diag(key):
        return result.diagnostics[key][s - 1, v]

    row = [f"{diag('peak_p0_mpa'):.6g}", "yes" if diag("loss_of_contact") > 0 else "no"]
    for _, verdict in PLASTIC_DIAGNOSTICS:
        row += [
            "yes" if diag(verdict) > 0 else "no",
            f"{diag(verdict + '_ratio'):.6g}",
            f"{1e3 * result.from_weld_m(diag(verdict + '_x_m')):.6g}",
        ]
    return row


RCF_COLUMNS = ("rcf_fi_surface_max", "rcf_fi_surface_low_max", "rcf_damage_max", "rcf_x_mm")
"""metrics.csv's fatigue columns, with ``fatigue.enabled`` only: the step's largest surface fatigue index at the
mean yield law and at the law a standard error lower, the largest crack-initiation index after it, and where (mm
from the weld centre)."""


def rcf_cells(fatigue, s, v):
    """Variant v's fatigue columns at step s ([] without the fatigue; empty cells for a value that is NaN)."""
    if fatigue is None:
        return []
    return ["" if np.isnan(values[s, v]) else f"{values[s, v]:.6g}" for values in fatigue]


def write_metrics_csv(result, path):
    """metrics.csv: variant id and name, every swept parameter, then the metrics per wear step."""
    swept = list(result.swept)
    fatigue = None
    if rcf.has_fatigue(result):
        fatigue = (rcf.fi_surface_max(result), rcf.fi_surface_max(result, "low"), *rcf.damage_index_max(result))
    with csv_writer(path) as w:
        w.writerow(
            ["variant_id", "variant"]
            + swept
            + list(CSV_COLUMNS)
            + plastic_columns()
            + (list(RCF_COLUMNS) if fatigue else [])
        )
        status = statuses(result)
        for v, name in enumerate(result.variant_names):
            for s in range(result.mgt.size):
                w.writerow(
                    [v, name]
                    + [result.swept[k][v] for k in swept]
                    + [
                        f"{result.mgt[s]:.6g}",
                        status[s][v],
                        f"{result.metrics['vertical_deviation_mm'][s, v]:.6g}",
                        f"{result.metrics['versine_mm'][s, v]:.6g}",
                        f"{result.metrics['max_gradient_mrad'][s, v]:.6g}",
                        f"{result.metrics['ramp_angle_change_mrad'][s, v]:.6g}",
                    ]
                    + step_diagnostics(result, s, v)
                    + rcf_cells(fatigue, s, v)
                )
    return Path(path)


def _mgt_text(mgt):
    return "never" if np.isinf(mgt) else f"{mgt:.6g}"


def write_exceedance_csv(result, path):
    """exceedance.csv: per variant, the final metrics, its limits and the first MGT beyond each ('unknown: ran
    away at N MGT' where it ran away before reaching a limit)."""
    limits, cells = result_limits(result), first_over_cells(result)
    ramp, crack = "ramp" in cells, "crack" in cells
    swept = list(result.swept)
    with csv_writer(path) as w:
        w.writerow(
            ["variant_id", "variant"]
            + swept
            + [
                "status",
                "final_mgt",
                "final_max_vertical_deviation_mm",
                "final_max_abs_gradient_mrad",
                "flatness_limit_mm",
                "gradient_limit_mrad",
                "first_mgt_over_flatness_limit",
                "first_mgt_over_gradient_limit",
            ]
            + (["final_ramp_angle_change_mrad", "ramp_limit_mrad", "first_mgt_over_ramp_limit"] if ramp else [])
            + (["first_mgt_damage_index_1"] if crack else [])
        )
        final = statuses(result)[-1]
        for v, name in enumerate(result.variant_names):
            w.writerow(
                [v, name]
                + [result.swept[k][v] for k in swept]
                + [
                    final[v],
                    f"{result.mgt[-1]:.6g}",
                    f"{result.metrics['vertical_deviation_mm'][-1, v]:.6g}",
                    f"{result.metrics['max_gradient_mrad'][-1, v]:.6g}",
                    f"{limits[v].flatness_mm:g}",
                    f"{limits[v].gradient_mrad:.6g}",
                    cells["flatness"][v],
                    cells["gradient"][v],
                ]
                + (
                    [
                        f"{result.metrics['ramp_angle_change_mrad'][-1, v]:.6g}",
                        f"{limits[v].ramp_change_mrad:g}",
                        cells["ramp"][v],
                    ]
                    if ramp
                    else []
                )
                + ([cells["crack"][v]] if crack else [])
            )
    return Path(path)


def first_over_cells(result) -> dict:
    """Per limit (flatness, gradient, and ramp and crack initiation where the result has them), each variant's
    exceedance.csv cell: the first MGT over it, or what stopped the variant before it."""
    over = exceedance_mgt(result)
    initiated = rcf.first_mgt_initiated(result) if rcf.has_fatigue(result) else None
    stopped = runaways(result)
    firsts = dict(
        flatness=over["flatness"],
        gradient=over["gradient"],
        **({"ramp": over["ramp"]} if "ramp" in over else {}),
        **({"crack": initiated} if initiated is not None else {}),
    )
    return {
        name: [first_mgt_cell(mgt, stopped[v], _mgt_text) for v, mgt in enumerate(values)]
        for name, values in firsts.items()
    }


def write_monte_carlo_csv(result, path):
    """monte_carlo.csv: per point of the other swept keys, statistics over the Monte Carlo realisations
    (the swept ``traffic.seed``): mean, 5th and 95th percentile of the final metrics, and the share of
    realisations over each one's flatness and gradient limits with the median MGT at which they go over."""
    keys = [k for k in result.swept if k != "traffic.seed"]
    points = sorted(
        {tuple(result.swept[k][v] for k in keys) for v in range(len(result.variant_names))},
        key=lambda t: tuple(map(str, t)),
    )
    over = exceedance_mgt(result)
    first_flat, first_grad = over["flatness"], over["gradient"]
    with csv_writer(path) as w:
        w.writerow(
            keys
            + ["realisations"]
            + [
                f"{m}_{s}"
                for m in ("max_vertical_deviation_mm", "max_abs_gradient_mrad")
                for s in ("mean", "p05", "p95")
            ]
            + [
                "share_over_flatness_limit",
                "median_first_mgt_over_flatness_limit",
                "share_over_gradient_limit",
                "median_first_mgt_over_gradient_limit",
            ]
        )
        for point in points:
            sel = [v for v in range(len(result.variant_names)) if tuple(result.swept[k][v] for k in keys) == point]
            row = list(point) + [len(sel)]
            for metric in ("vertical_deviation_mm", "max_gradient_mrad"):
                vals = result.metrics[metric][-1, sel]
                row += [f"{np.mean(vals):.6g}", f"{np.percentile(vals, 5):.6g}", f"{np.percentile(vals, 95):.6g}"]
            for first in (first_flat, first_grad):
                exceed = first[sel]
                finite = exceed[np.isfinite(exceed)]
                row += [f"{finite.size / len(sel):.3g}", f"{np.median(finite):.6g}" if finite.size else "never"]
            w.writerow(row)
    return Path(path)


def write_life_intervals_csv(result, path):
    """life_intervals.csv, with parameter draws of a calibration: per point of the other swept keys and per
    limit, the number of draws, the median and the 5th and 95th percentile of the MGT to the limit ('beyond N':
    within it for the whole study), and the share of draws that break it."""
    keys = point_keys(result)
    end = float(result.mgt[-1])
    with csv_writer(path) as w:
        w.writerow(
            keys
            + [
                "limit",
                "draws",
                "median_mgt_to_limit",
                "p05_mgt_to_limit",
                "p95_mgt_to_limit",
                "share_of_draws_over_limit",
            ]
        )
        for item in life_intervals(result):
            w.writerow(
                list(item.point)
                + [item.limit, item.draws]
                + [beyond_text(item.quantiles[q], end) for q in ("median", "p05", "p95")]
                + [f"{item.share_over:.3g}"]
            )
    return Path(path)


def write_runaways_csv(result, path):
    """RUNAWAY_FILE: every variant that ran away, its cause, the MGT of the step it ran away in and whether that
    came after a limit was broken (its life stands)."""
    stopped = runaways(result)
    with csv_writer(path) as w:
        w.writerow(RUNAWAY_COLUMNS)
        for v, (name, r, after) in enumerate(zip(result.variant_names, stopped, after_the_answer(result, stopped))):
            if r is not None:
                w.writerow([v, name, r[0], f"{r[1]:.6g}", "yes" if after else "no"])
    return path


def write_realisation_tables(result, out_dir):
    """The tables of a Monte Carlo or calibrated run beside metrics.csv: monte_carlo.csv with a swept
    traffic.seed, life_intervals.csv with parameter draws, runaways.csv where a realisation ran away."""
    out_dir = Path(out_dir)
    paths = []
    if "traffic.seed" in result.swept:
        paths.append(write_monte_carlo_csv(result, out_dir / "monte_carlo.csv"))
    if DRAW_KEY in result.swept:
        paths.append(write_life_intervals_csv(result, out_dir / "life_intervals.csv"))
    if many_realisations(result) and any_runaway(result):
        paths.append(write_runaways_csv(result, out_dir / RUNAWAY_FILE))
    return paths
