"""What ``diffwear assess`` writes: assessment.csv (per weld, its traverse and its fitted lambda/Delta weld
repair, the first MGT over each limit, the final metrics and the plasticity verdicts, and where an envelope.csv
is given the weld's place on it), the weld figures, and the terminal's lines per weld."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from ..answers.assess import fitted_repair
from ..answers.envelope import envelope_verdict
from ..config.calibration import DRAW_KEY
from ..core.atomic import csv_writer
from ..results.intervals import has_draws
from ..results.limits import CRACK_LIMIT, LIMIT_METRICS, beyond_text, exceedance_mgt, exceedances, result_limits
from ..results.schema import PLASTIC_DIAGNOSTICS
from ..results.status import first_mgt_cell, runaways, statuses
from .figures import plot_weld

FIT_COLUMNS = (
    "fitted_lambda_mm",
    "fitted_delta_hv",
    "fitted_lambda_before_mm",
    "fitted_lambda_after_mm",
    "fitted_delta_before_hv",
    "fitted_delta_after_hv",
    "fitted_repair_length_mm",
    "fitted_parent_hv",
    "fitted_weld_hv",
    "fit_rms_hv",
)
"""The traverse read as the paper's lambda/Delta weld repair (physics.hardness_fit): lambda and Delta the larger
of the two sides', each side's own, the repair's length, the parent's and the weld metal's hardness, and the rms
of the readings about the fit (about the measurement scatter where the shape fits)."""

ASSESSMENT_COLUMNS = (
    ("weld", "hardness_csv", "geometry_csv", "traverse_from_mm", "traverse_to_mm", "min_hardness_hv", "max_hardness_hv")
    + FIT_COLUMNS
    + (
        "service_mgt",
        "status",
        "first_mgt_over_flatness_limit",
        "first_mgt_over_gradient_limit",
        "first_mgt_over_ramp_limit",
        "limiting_metric",
        "limiting_x_mm",
        "final_max_vertical_deviation_mm",
        "final_max_abs_gradient_mrad",
        "final_ramp_angle_change_mrad",
        "flatness_limit_mm",
        "gradient_limit_mrad",
        "ramp_limit_mrad",
    )
    + tuple(name for _, name in PLASTIC_DIAGNOSTICS)
    + tuple(f"{name}_x_mm" for _, name in PLASTIC_DIAGNOSTICS)
)


def envelope_columns(statistics):
    """The columns an envelope adds, per statistic: the Delta row the weld is judged at and the verdict."""
    return tuple(c for stat in statistics for c in (f"envelope_{stat}_delta_hv", f"envelope_{stat}_verdict"))


def traverse_columns(weld):
    """The traverse's span, its extremes and its fitted weld repair."""
    points, hardness, fit = fitted_repair(weld)
    row = {
        "traverse_from_mm": f"{1e3 * points[0]:g}",
        "traverse_to_mm": f"{1e3 * points[-1]:g}",
        "min_hardness_hv": f"{hardness.min():g}",
        "max_hardness_hv": f"{hardness.max():g}",
    }
    if fit is None:
        return row | {c: "" for c in FIT_COLUMNS}, None
    weld_hv = (
        np.nanmean([fit.before.weld_hv, fit.after.weld_hv])
        if np.isfinite([fit.before.weld_hv, fit.after.weld_hv]).any()
        else np.nan
    )
    row.update(
        fitted_lambda_mm=f"{1e3 * fit.variation_length_m:.1f}",
        fitted_delta_hv=f"{fit.magnitude_hv:.0f}",
        fitted_lambda_before_mm=f"{1e3 * fit.before.variation_length_m:.1f}",
        fitted_lambda_after_mm=f"{1e3 * fit.after.variation_length_m:.1f}",
        fitted_delta_before_hv=f"{fit.before.magnitude_hv:.0f}",
        fitted_delta_after_hv=f"{fit.after.magnitude_hv:.0f}",
        fitted_repair_length_mm=f"{1e3 * fit.repair_length_m:.1f}",
        fitted_parent_hv=f"{0.5 * (fit.before.parent_hv + fit.after.parent_hv):.0f}",
        fitted_weld_hv="" if np.isnan(weld_hv) else f"{weld_hv:.0f}",
        fit_rms_hv=f"{fit.rms_hv:.2g}",
    )
    return row, fit


NO_VERDICT = "no verdict"
"""The limiting metric of a weld that ran away before any limit was broken (results.status)."""


def limit_columns(result, v, over, limits, broken, stopped=None):
    """The first MGT over each limit, the limiting metric and where (``broken``: the variant's exceedances;
    ``stopped``: its runaway, or None), and the final metrics against the limits. A limit first broken as the
    weld ran away, or after, is no result."""
    life = result.mgt[-1]
    row = {}
    for name in LIMIT_METRICS:
        applied = name in over and not (name == "ramp" and limits[v].ramp_change_mrad <= 0)
        first = over[name][v] if applied else np.inf
        row[f"first_mgt_over_{name}_limit"] = (
            "not applied" if not applied else first_mgt_cell(first, stopped, lambda mgt: beyond_text(mgt, life))
        )
    broken = [e for e in broken if stopped is None or e.mgt < stopped[1]]
    if broken:
        row.update(limiting_metric=broken[0].limit, limiting_x_mm=f"{1e3 * broken[0].x_from_weld_m:.1f}")
    else:
        row.update(limiting_metric="none" if stopped is None else NO_VERDICT, limiting_x_mm="")
    row.update(
        final_max_vertical_deviation_mm=f"{result.metrics['vertical_deviation_mm'][-1, v]:.6g}",
        final_max_abs_gradient_mrad=f"{result.metrics['max_gradient_mrad'][-1, v]:.6g}",
        final_ramp_angle_change_mrad=f"{result.metrics['ramp_angle_change_mrad'][-1, v]:.6g}",
        flatness_limit_mm=f"{limits[v].flatness_mm:g}",
        gradient_limit_mrad=f"{limits[v].gradient_mrad:.6g}",
        ramp_limit_mrad=f"{limits[v].ramp_change_mrad:g}",
    )
    return row


def plastic_columns(result, v):
    """Per plasticity verdict: whether a step reached it, and where its largest p0 over the limit was (mm from
    the weld centre)."""
    row = {}
    for _, name in PLASTIC_DIAGNOSTICS:
        flagged = np.any(result.diagnostics[name][:, v] > 0)
        row[name] = "yes" if flagged else "no"
        k = int(np.argmax(result.diagnostics[f"{name}_ratio"][:, v]))
        x_mm = 1e3 * result.from_weld_m(result.diagnostics[f"{name}_x_m"][k, v])
        row[f"{name}_x_mm"] = f"{x_mm:.1f}" if flagged else ""
    return row


def assessment_rows(result, welds, envelope=None):
    """One dict of ASSESSMENT_COLUMNS per weld (and the envelope's columns where an envelope.csv, read by
    answers.envelope.read_envelope_csv, is given), and the fitted weld repair of each (None: not fitted)."""
    over, limits, broken = exceedance_mgt(result), result_limits(result), exceedances(result)
    stopped, final = runaways(result), statuses(result)[-1]
    rows, fits = [], []
    for v, weld in enumerate(welds):
        row = {"weld": weld.name, "hardness_csv": str(weld.hardness_csv), "geometry_csv": str(weld.geometry_csv or "")}
        traverse, fit = traverse_columns(weld)
        row.update(traverse, service_mgt=f"{result.mgt[-1]:g}", status=final[v])
        row.update(limit_columns(result, v, over, limits, broken[v], stopped[v]))
        row.update(plastic_columns(result, v))
        if CRACK_LIMIT in over:
            row["first_mgt_crack_initiated"] = first_mgt_cell(
                over[CRACK_LIMIT][v], stopped[v], lambda mgt: beyond_text(mgt, result.mgt[-1])
            )
        for stat, envelope_rows in (envelope or {}).items():
            judged, verdict = (
                (None, "no fit of lambda and Delta")
                if fit is None
                else envelope_verdict(envelope_rows, fit.variation_length_m, fit.magnitude_hv)
            )
            row[f"envelope_{stat}_delta_hv"] = "" if judged is None else f"{judged.magnitude_hv:g}"
            row[f"envelope_{stat}_verdict"] = verdict
        rows.append(row)
        fits.append(fit)
    return rows, fits


def relative_to(path, folder) -> str:
    """A file's path relative to ``folder`` (so that the folder and its inputs can move together; absolute where
    no relative path leads there, another drive), '' for none."""
    if not path:
        return ""
    try:
        return os.path.relpath(Path(path).resolve(), Path(folder).resolve())
    except ValueError:
        return str(path)


def write_assessment(rows, out_dir, envelope=None):
    """assessment.csv of :func:`assessment_rows`, the traverses' and profiles' paths relative to its folder;
    returns its path."""
    path = Path(out_dir) / "assessment.csv"
    crack = ("first_mgt_crack_initiated",) if rows and "first_mgt_crack_initiated" in rows[0] else ()
    columns = ASSESSMENT_COLUMNS + crack + envelope_columns(envelope or {})
    with csv_writer(path) as w:
        w.writerow(columns)
        for row in rows:
            stored = row | {k: relative_to(row[k], out_dir) for k in ("hardness_csv", "geometry_csv")}
            w.writerow([stored[c] for c in columns])
    return path


def write_welds(result, welds, out, envelope=None):
    """assessment.csv and one figure per weld (``weld__NAME.png/.pdf``); their paths, and per weld a line of
    its fitted lambda and Delta (and where they sit on the envelope). With a calibration's parameter draws,
    assessment.csv has a row per weld and draw, and the figures and lines are the first draw's."""
    first = [True] * len(welds)
    if has_draws(result):
        by_name = {w.name: w for w in welds}
        welds = [
            dataclasses.replace(by_name[case], name=name)
            for case, name in zip(result.swept["case"], result.variant_names)
        ]
        first = [draw == 0 for draw in result.swept[DRAW_KEY]]
    rows, fits = assessment_rows(result, welds, envelope)
    paths = [write_assessment(rows, out, envelope)]
    lines = []
    for v, (row, fit) in enumerate(zip(rows, fits)):
        if not first[v]:
            continue
        paths += plot_weld(result, v, row, out)
        text = (
            "lambda and Delta not fitted (a side of the weld centre is not measured)"
            if fit is None
            else (
                f"fitted lambda {row['fitted_lambda_mm']} mm, Delta {row['fitted_delta_hv']} HV, repair "
                f"{row['fitted_repair_length_mm']} mm (the readings within {row['fit_rms_hv']} HV rms of the fit)"
            )
        )
        lines.append(f"  {row['weld']}: {text}")
        lines += [f"    envelope ({stat}): {row[f'envelope_{stat}_verdict']}" for stat in envelope or {}]
    return paths, lines
