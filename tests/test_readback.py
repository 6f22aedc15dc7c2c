"""Every file a run writes, read back against the result it came from.

Four small runs through the command line, each once for the whole module: a 2 x 2 sweep over lambda x Delta,
a Monte Carlo case (3 seeds), an assessment of two of ``studies/welds`` and a tiny envelope. Their limits are
set where some variants break them and others do not, so that both the numbers and ``never`` are read. Every
column of every CSV is checked: the header against the writer's declared columns (or the columns
docs/outputs.md and docs/workflows.md name), each column's unit suffix against the unit of the value it
holds, and every cell against the result (StudyResult.load of result.npz, the envelope's scan_result.npz and
the search's lines) to the writer's printed precision. ``diffwear export`` is read back with xarray, every
array bit for bit.
"""

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from test_studies import check_metrics_csv

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti.answers import envelope as envelope_search
from diffwear_ti.answers.envelope import verdicts
from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.physics.metrics import worst_position_m
from diffwear_ti.report.assessment import ASSESSMENT_COLUMNS
from diffwear_ti.report.envelope import ENVELOPE_COLUMNS, tolerance_decimals
from diffwear_ti.report.tables import CSV_COLUMNS, plastic_columns
from diffwear_ti.results.limits import LIMIT_METRICS, acceptance_limits, exceedance_mgt, result_limits
from diffwear_ti.results.result import StudyResult
from diffwear_ti.results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES, PLASTIC_DIAGNOSTICS
from diffwear_ti.results.status import statuses

ROOT = Path(__file__).resolve().parent.parent
PRINTED = 1e-5
"""Relative tolerance of a value printed with %.6g (half a unit in the sixth digit is at most 5e-6 of it)."""
UNITS = ("mm", "m", "mrad", "mpa", "hv", "mgt")
CONVERSION = {("m", "mm"): 1e3}
"""The unit changes a writer makes (a position in m written in mm); every other column holds its value's unit."""


# ---------------------------------------------------------------- the runs


def sweep_data():
    """The built-in study for 2 MGT over lambda x Delta (4 variants), against limits between its variants'
    values: 0.1 mrad (one variant over after 1 MGT, two after 2, one never), 4.5 um and a ramp limit."""
    data = default_study_data()
    data["study"] = {"total_mgt": 2.0, "flatness_limit_mm": 0.0045, "gradient_limit_mrad": 0.1, "ramp_limit_mrad": 0.1}
    data["sweep"] = {"variant.variation_length_m": [0.03, 0.07], "variant.magnitude_hv": [80.0, 140.0]}
    return data


def monte_carlo_data():
    """studies/monte_carlo.toml for 2 MGT at two lambda, one Delta, three seeds; limits between the seeds' values
    at lambda = 70 mm (one realisation of three over each), never reached at 10 mm."""
    data = tomllib.loads((ROOT / "studies" / "monte_carlo.toml").read_text())
    data["study"].update(total_mgt=2.0, flatness_limit_mm=0.0065, gradient_limit_mrad=0.23)
    data["sweep"] = {
        "variant.variation_length_m": [0.01, 0.07],
        "variant.magnitude_hv": [140.0],
        "traffic.seed": [1, 2, 3],
    }
    return data


def assess_data():
    """studies/welds/traffic.toml for 2 MGT, its limits set so that weld_C (with its measured dip) goes over the
    gradient limit after 1 MGT and the flatness and ramp limits after 2, and weld_A stays within them all."""
    data = tomllib.loads((ROOT / "studies" / "welds" / "traffic.toml").read_text())
    data["study"].update(total_mgt=2.0, flatness_limit_mm=0.0515, gradient_limit_mrad=0.8, ramp_limit_mrad=1.05)
    return data


def envelope_data():
    """Two Delta, a 3-point scan of 10-90 mm, 2 MGT, a 5 um flatness limit: 100 HV passes the whole range, 140 HV
    breaks the limit beyond lambda = 10 mm, bisected twice to the 15 mm tolerance."""
    data = default_study_data()
    data["envelope"] = {
        "magnitudes_hv": [100.0, 140.0],
        "min_variation_length_m": 0.01,
        "max_variation_length_m": 0.09,
        "scan_points": 3,
        "length_tolerance_m": 0.015,
        "service_life_mgt": 2.0,
        "flatness_limit_mm": 0.005,
    }
    return data


def written(tmp_path_factory, name, data):
    folder = tmp_path_factory.mktemp(name)
    path = folder / f"{name}.toml"
    path.write_text(toml_text(data))
    return path, folder / "out"


@pytest.fixture(scope="module")
def sweep_run(run_cli, tmp_path_factory):
    config, out = written(tmp_path_factory, "sweep", sweep_data())
    assert run_cli("run", config, "--out", out) == 0
    return out


@pytest.fixture(scope="module")
def monte_carlo_run(run_cli, tmp_path_factory):
    config, out = written(tmp_path_factory, "monte_carlo", monte_carlo_data())
    assert run_cli("run", config, "--out", out) == 0
    return out


@pytest.fixture(scope="module")
def assess_run(run_cli, tmp_path_factory):
    config, out = written(tmp_path_factory, "welds", assess_data())
    welds = ROOT / "studies" / "welds"
    assert run_cli("assess", config, welds / "weld_A.csv", welds / "weld_C.csv", "--out", out) == 0
    return out


@pytest.fixture(scope="module")
def envelope_run(run_cli, tmp_path_factory):
    """(out folder, the search's lines, its Envelope): the lines recorded as the command's search returns them."""
    config, out = written(tmp_path_factory, "envelope", envelope_data())
    found = {}

    def recorded(config, env, run, log, draws=()):
        found.update(env=env, answer=envelope_search.search(config, env, run, log, draws=draws))
        return found["answer"]

    from diffwear_ti.commands import envelope as envelope_command

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(envelope_command, "search", recorded)
        assert run_cli("envelope", config, "--out", out) == 0
    return out, found["answer"][0], found["env"]


# ---------------------------------------------------------------- reading a table back


def read_table(path):
    """(header, rows as dicts) of a CSV, its column names unique."""
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [dict(zip(header, row, strict=True)) for row in reader]
    assert len(set(header)) == len(header), f"{path.name}: a column named twice"
    return header, rows


def unit_of(name):
    """The unit a column or array name declares: its last token that is a unit (``first_mgt_over_flatness_limit``:
    MGT, ``ramp_angle_change_50mm_mrad``: mrad), None for a dimensionless one."""
    tokens = [t for t in re.split(r"[_.]", name.lower()) if t in UNITS]
    return tokens[-1] if tokens else None


def in_column_unit(column, value, source):
    """``value`` (named ``source``) in the unit ``column`` declares; a column whose unit is not its value's (or
    one the writers convert to) fails here."""
    have, want = unit_of(source), unit_of(column)
    if have == want:
        return value
    assert (have, want) in CONVERSION, f"column {column} ({want}) holds {source} ({have})"
    return value * CONVERSION[(have, want)]


def check_number(row, column, value, source, rel=PRINTED, abs_tol=0.0):
    """The cell holds ``value`` (named ``source``, in its unit) in the column's unit, to the printed precision."""
    expected = in_column_unit(column, float(value), source)
    cell = float(row[column])
    assert cell == expected or math.isclose(cell, expected, rel_tol=rel, abs_tol=abs_tol), (column, cell, expected)


def check_mgt_or(row, column, mgt, otherwise):
    """A first MGT over a limit: the number where it is finite, ``otherwise`` where it is not."""
    if np.isfinite(mgt):
        check_number(row, column, mgt, "mgt")
    else:
        assert row[column] == otherwise, (column, row[column])


def yes_no(flag):
    return "yes" if flag else "no"


def check_swept(row, result, v):
    for key, values in result.swept.items():
        value = values[v]
        if isinstance(value, str):
            assert row[key] == value
        else:
            check_number(row, key, value, key, rel=1e-12)


def first_over(mgt, series, limit):
    """The first MGT of ``series`` beyond ``limit`` straight from its definition (inf: never)."""
    over = np.flatnonzero(np.asarray(series) > limit)
    return float(mgt[over[0]]) if over.size else math.inf


# ---------------------------------------------------------------- the tables of every run

METRIC_COLUMNS = {
    "max_vertical_deviation_mm": "vertical_deviation_mm",
    "versine_1m_mm": "versine_mm",
    "max_abs_gradient_mrad": "max_gradient_mrad",
    "ramp_angle_change_50mm_mrad": "ramp_angle_change_mrad",
}


def check_metrics_table(path, result):
    """metrics.csv: variant, swept values, MGT, status, every metric, peak p0, loss of contact and every
    plasticity verdict, per variant and step."""
    header, rows = read_table(path)
    assert header == ["variant_id", "variant", *result.swept, *CSV_COLUMNS, *plastic_columns()]
    assert set(METRIC_COLUMNS) | {"mgt", "status", "peak_p0_mpa", "loss_of_contact"} == set(CSV_COLUMNS)
    check_metrics_csv(rows, result)
    status, steps = statuses(result), result.mgt.size
    for i, row in enumerate(rows):
        v, s = divmod(i, steps)
        check_swept(row, result, v)
        check_number(row, "mgt", result.mgt[s], "mgt")
        assert row["status"] == status[s][v]
        for column, metric in METRIC_COLUMNS.items():
            check_number(row, column, result.metrics[metric][s, v], metric)
        if s == 0:  # the initial rail: no passage yet, no diagnostic
            assert all(row[c] == "" for c in ["peak_p0_mpa", "loss_of_contact", *plastic_columns()]), row
            continue
        d = result.diagnostics
        check_number(row, "peak_p0_mpa", d["peak_p0_mpa"][s - 1, v], "peak_p0_mpa")
        assert row["loss_of_contact"] == yes_no(d["loss_of_contact"][s - 1, v] > 0)
        for _, name in PLASTIC_DIAGNOSTICS:
            assert row[name] == yes_no(d[name][s - 1, v] > 0)
            check_number(row, f"{name}_ratio", d[f"{name}_ratio"][s - 1, v], f"{name}_ratio")
            # from the weld centre, as every position the outputs give
            check_number(
                row, f"{name}_x_mm", d[f"{name}_x_m"][s - 1, v] - result.config.section.weld_position_m, f"{name}_x_m"
            )
    return rows


def check_statuses_follow_the_limits(result):
    """No variant ran away here: a step is over_limit exactly where a metric is beyond its variant's limit."""
    for s, row in enumerate(statuses(result)):
        for v, status in enumerate(row):
            beyond = any(result.metrics[m][s, v] > value for _, m, value in result_limits(result)[v].checked())
            assert status == ("over_limit" if beyond else "ok"), (s, v, status)


def check_exceedance_table(path, result):
    """exceedance.csv: per variant its final status and metrics, its limits and the first MGT beyond each."""
    header, rows = read_table(path)
    over, limits = exceedance_mgt(result), result_limits(result)
    ramp = ["final_ramp_angle_change_mrad", "ramp_limit_mrad", "first_mgt_over_ramp_limit"] if "ramp" in over else []
    assert header == [
        "variant_id",
        "variant",
        *result.swept,
        "status",
        "final_mgt",
        "final_max_vertical_deviation_mm",
        "final_max_abs_gradient_mrad",
        "flatness_limit_mm",
        "gradient_limit_mrad",
        "first_mgt_over_flatness_limit",
        "first_mgt_over_gradient_limit",
        *ramp,
    ]
    assert len(rows) == len(result.variant_names)
    final = statuses(result)[-1]
    for v, row in enumerate(rows):
        assert int(row["variant_id"]) == v and row["variant"] == result.variant_names[v]
        check_swept(row, result, v)
        assert row["status"] == final[v]
        check_number(row, "final_mgt", result.mgt[-1], "mgt")
        for column, metric in (
            ("final_max_vertical_deviation_mm", "vertical_deviation_mm"),
            ("final_max_abs_gradient_mrad", "max_gradient_mrad"),
        ):
            check_number(row, column, result.metrics[metric][-1, v], metric)
        check_number(row, "flatness_limit_mm", limits[v].flatness_mm, "flatness_limit_mm")
        check_number(row, "gradient_limit_mrad", limits[v].gradient_mrad, "gradient_limit_mrad")
        if ramp:
            check_number(
                row,
                "final_ramp_angle_change_mrad",
                result.metrics["ramp_angle_change_mrad"][-1, v],
                "ramp_angle_change_mrad",
            )
            check_number(row, "ramp_limit_mrad", limits[v].ramp_change_mrad, "ramp_limit_mrad")
        for name, metric, limit in limits[v].checked():
            assert over[name][v] == first_over(result.mgt, result.metrics[metric][:, v], limit)
            check_mgt_or(row, f"first_mgt_over_{name}_limit", over[name][v], "never")
    return rows


def check_monte_carlo_table(path, result):
    """monte_carlo.csv: per (lambda, Delta) point the realisations (the seeds), mean / p05 / p95 of the final
    metrics, and per limit the share of realisations over it and their median first MGT."""
    keys = [k for k in result.swept if k != "traffic.seed"]
    stats = [f"{m}_{s}" for m in ("max_vertical_deviation_mm", "max_abs_gradient_mrad") for s in ("mean", "p05", "p95")]
    header, rows = read_table(path)
    assert header == [
        *keys,
        "realisations",
        *stats,
        "share_over_flatness_limit",
        "median_first_mgt_over_flatness_limit",
        "share_over_gradient_limit",
        "median_first_mgt_over_gradient_limit",
    ]
    points = {tuple(result.swept[k][v] for k in keys) for v in range(len(result.variant_names))}
    assert len(rows) == len(points)
    over = exceedance_mgt(result)
    for row in rows:
        point = tuple(float(row[k]) for k in keys)
        assert point in points
        chosen = [v for v in range(len(result.variant_names)) if tuple(result.swept[k][v] for k in keys) == point]
        assert int(row["realisations"]) == len(chosen) == len(set(result.swept["traffic.seed"]))
        for metric, column in (
            ("vertical_deviation_mm", "max_vertical_deviation_mm"),
            ("max_gradient_mrad", "max_abs_gradient_mrad"),
        ):
            final = result.metrics[metric][-1, chosen]
            for stat, value in (
                ("mean", final.mean()),
                ("p05", np.percentile(final, 5)),
                ("p95", np.percentile(final, 95)),
            ):
                check_number(row, f"{column}_{stat}", value, metric)
        for name in ("flatness", "gradient"):
            firsts = over[name][chosen]
            finite = firsts[np.isfinite(firsts)]
            # %.3g: half a unit in the third digit
            check_number(row, f"share_over_{name}_limit", finite.size / len(chosen), "share", rel=5e-3)
            check_mgt_or(
                row, f"median_first_mgt_over_{name}_limit", np.median(finite) if finite.size else math.inf, "never"
            )
    return rows


def traverse_points_mm(path):
    """(positions, hardness) of a studies/welds traverse, read here on its own: '#' comments, one header line,
    then position mm, HV."""
    lines = [line for line in Path(path).read_text().splitlines() if line.strip() and not line.startswith("#")]
    assert lines[0] == "position_mm,hardness_hv"
    table = np.array([[float(f) for f in line.split(",")] for line in lines[1:]])
    return table[:, 0], table[:, 1]


def check_assessment_table(path, result, welds):
    """assessment.csv: per weld its files, the traverse's range and hardness, the first MGT over each limit (or
    ``beyond`` the service life, ``not applied``), the limiting metric and where, the final metrics, the limits
    and the plasticity verdicts with their positions (mm from the weld centre)."""
    header, rows = read_table(path)
    assert tuple(header) == ASSESSMENT_COLUMNS and len(rows) == len(welds)
    over, limits = exceedance_mgt(result), result_limits(result)
    weld_x_m, life = result.config.section.weld_position_m, result.mgt[-1]
    for v, (row, weld) in enumerate(zip(rows, welds)):
        assert row["weld"] == weld.stem == result.variant_names[v]
        # relative to the table's own folder
        assert (path.parent / row["hardness_csv"]).resolve() == weld.resolve()
        geometry = weld.with_name(weld.stem + "_geometry.csv")
        assert (
            (path.parent / row["geometry_csv"]).resolve() == geometry.resolve()
            if geometry.is_file()
            else row["geometry_csv"] == ""
        )
        assert row["status"] == statuses(result)[-1][v]
        positions_mm, hardness_hv = traverse_points_mm(weld)
        check_number(row, "traverse_from_mm", positions_mm[0], "position_mm")
        check_number(row, "traverse_to_mm", positions_mm[-1], "position_mm")
        check_number(row, "min_hardness_hv", hardness_hv.min(), "hardness_hv")
        check_number(row, "max_hardness_hv", hardness_hv.max(), "hardness_hv")
        check_number(row, "service_mgt", life, "mgt")
        firsts = {}
        for name, metric, limit in limits[v].checked():
            assert over[name][v] == first_over(result.mgt, result.metrics[metric][:, v], limit)
            check_mgt_or(row, f"first_mgt_over_{name}_limit", over[name][v], f"beyond {life:g}")
            if np.isfinite(over[name][v]):
                firsts[name] = over[name][v]
        for name in set(LIMIT_METRICS) - {n for n, _, _ in limits[v].checked()}:
            assert row[f"first_mgt_over_{name}_limit"] == "not applied"
        check_limiting(row, result, v, firsts)
        for column, metric in (
            ("final_max_vertical_deviation_mm", "vertical_deviation_mm"),
            ("final_max_abs_gradient_mrad", "max_gradient_mrad"),
            ("final_ramp_angle_change_mrad", "ramp_angle_change_mrad"),
        ):
            check_number(row, column, result.metrics[metric][-1, v], metric)
        check_number(row, "flatness_limit_mm", limits[v].flatness_mm, "flatness_limit_mm")
        check_number(row, "gradient_limit_mrad", limits[v].gradient_mrad, "gradient_limit_mrad")
        check_number(row, "ramp_limit_mrad", limits[v].ramp_change_mrad, "ramp_limit_mrad")
        for _, name in PLASTIC_DIAGNOSTICS:
            flagged = bool(np.any(result.diagnostics[name][:, v] > 0))
            assert row[name] == yes_no(flagged)
            if not flagged:
                assert row[f"{name}_x_mm"] == ""
                continue
            worst = int(np.argmax(result.diagnostics[f"{name}_ratio"][:, v]))
            # printed to 0.1 mm
            check_number(
                row,
                f"{name}_x_mm",
                result.diagnostics[f"{name}_x_m"][worst, v] - weld_x_m,
                "x_m",
                rel=0,
                abs_tol=0.05 + 1e-9,
            )
    return rows


def check_limiting(row, result, v, firsts):
    """The limit broken first (the earlier name on a tie) and where its metric is worst on that step's profile,
    mm from the weld centre to 0.1 mm; ``none`` and no position where none is broken."""
    if not firsts:
        assert row["limiting_metric"] == "none" and row["limiting_x_mm"] == ""
        return
    limiting = min(firsts, key=lambda n: (firsts[n], n))
    assert row["limiting_metric"] == limiting
    step = int(np.flatnonzero(result.mgt == firsts[limiting])[0])
    x = result.x_m
    worst_m = worst_position_m(LIMIT_METRICS[limiting], result.profiles_m[step, v], x[1] - x[0]) + x[0]
    check_number(
        row, "limiting_x_mm", worst_m - result.config.section.weld_position_m, "x_m", rel=0, abs_tol=0.05 + 1e-9
    )
    assert x[0] <= worst_m <= x[-1]


def check_run_tables(out, result):
    """metrics.csv and exceedance.csv of any run, and monte_carlo.csv where traffic.seed is swept."""
    metrics_rows = check_metrics_table(out / "metrics.csv", result)
    exceedance_rows = check_exceedance_table(out / "exceedance.csv", result)
    check_statuses_follow_the_limits(result)
    if "traffic.seed" in result.swept:
        check_monte_carlo_table(out / "monte_carlo.csv", result)
    return metrics_rows, exceedance_rows


def csv_files(out):
    return sorted(p.name for p in out.glob("*.csv"))


# ---------------------------------------------------------------- the tests


def test_sweep_tables_read_back(sweep_run):
    result = StudyResult.load(sweep_run / "result.npz")
    assert len(result.variant_names) == 4 and list(result.swept) == [
        "variant.variation_length_m",
        "variant.magnitude_hv",
    ]
    assert csv_files(sweep_run) == ["exceedance.csv", "metrics.csv"]
    metrics_rows, exceedance_rows = check_run_tables(sweep_run, result)
    statuses_seen = {r["status"] for r in metrics_rows}
    firsts = {r[c] for r in exceedance_rows for c in r if c.startswith("first_mgt_over")}
    assert statuses_seen == {"ok", "over_limit"} and "never" in firsts and firsts - {"never"}  # both kinds read


def test_monte_carlo_tables_read_back(monte_carlo_run):
    result = StudyResult.load(monte_carlo_run / "result.npz")
    assert result.swept["traffic.seed"] == [1, 2, 3, 1, 2, 3]
    assert csv_files(monte_carlo_run) == ["exceedance.csv", "metrics.csv", "monte_carlo.csv"]
    check_run_tables(monte_carlo_run, result)
    _, rows = read_table(monte_carlo_run / "monte_carlo.csv")
    shares = {r[c] for r in rows for c in r if c.startswith("share_over")}
    assert len(shares) > 1 and "never" in {r["median_first_mgt_over_gradient_limit"] for r in rows}


def test_assessment_tables_read_back(assess_run):
    welds = [ROOT / "studies" / "welds" / "weld_A.csv", ROOT / "studies" / "welds" / "weld_C.csv"]
    result = StudyResult.load(assess_run / "result.npz")
    assert csv_files(assess_run) == ["assessment.csv", "exceedance.csv", "metrics.csv"]
    check_run_tables(assess_run, result)
    rows = check_assessment_table(assess_run / "assessment.csv", result, welds)
    assert [r["limiting_metric"] for r in rows] == ["none", "gradient"]
    for weld in ("weld_A", "weld_C"):
        assert (assess_run / f"weld__{weld}.png").is_file() and (assess_run / f"weld__{weld}.pdf").is_file()


def test_envelope_table_read_back(envelope_run):
    """envelope.csv against the search's lines (every Delta and statistic), and scan_result.npz against them:
    the scan's verdicts judged again from the saved result are the search's."""
    out, lines, env = envelope_run
    scan = StudyResult.load(out / "scan_result.npz")
    assert csv_files(out) == ["envelope.csv"]
    stats = sorted({stat for _, stat in lines})
    n_scan = len(env.magnitudes_hv) * env.scan_points
    assert len(scan.variant_names) == n_scan and scan.mgt[-1] == env.service_life_mgt
    again = verdicts(scan, np.arange(n_scan), n_scan, stats)
    for (magnitude, stat), line in lines.items():
        d = list(env.magnitudes_hv).index(magnitude)
        assert line.scan_verdicts == [again[d * env.scan_points + i][stat] for i in range(env.scan_points)]
    header, rows = read_table(out / "envelope.csv")
    assert tuple(header) == ENVELOPE_COLUMNS and len(rows) == len(lines)
    assert [(float(r["magnitude_hv"]), r["statistic"]) for r in rows] == sorted(lines, key=lambda k: (k[1], k[0]))
    limits = acceptance_limits(scan.variant_configs[0])
    for row in rows:
        check_envelope_row(row, lines[(float(row["magnitude_hv"]), row["statistic"])], env, limits)
    assert {r["limiting_metric"] for r in rows} == {"none in the range", "flatness"}


def check_envelope_row(row, line, env, limits):
    """One envelope.csv row: lengths in mm to the tolerance's decimals, the first MGT just beyond the envelope,
    the passing intervals, the life, the tolerance and the limits every candidate was judged against."""
    length_mm = 0.5 * 10.0 ** -tolerance_decimals(env) + 1e-9  # printed to the tolerance's decimals
    if math.isnan(line.max_length_m):
        assert row["max_variation_length_mm"] == ""
    else:
        check_number(row, "max_variation_length_mm", line.max_length_m, "length_m", rel=0, abs_tol=length_mm)
    beyond = line.just_beyond
    if beyond is None:
        assert row["mgt_at_limit_just_beyond"] == ""
        assert row["limiting_metric"] == ("none in the range" if all(line.scan_passes) else "")
    else:
        assert row["limiting_metric"] == beyond.limiting
        check_number(row, "mgt_at_limit_just_beyond", beyond.first_mgt, "mgt")
    assert row["monotone"] == yes_no(line.monotone)
    intervals = line.passing_intervals_m(env)
    cells = [] if row["passing_intervals_mm"] == "none" else row["passing_intervals_mm"].split("; ")
    assert len(cells) == len(intervals)
    for cell, ends_m in zip(cells, intervals):
        for text, end_m in zip(cell.split("-"), ends_m):
            assert abs(float(text) - 1e3 * end_m) <= length_mm, (cell, ends_m)
    check_number(row, "service_life_mgt", env.service_life_mgt, "service_life_mgt")
    check_number(row, "length_tolerance_mm", env.length_tolerance_m, "length_tolerance_m")
    check_number(row, "flatness_limit_mm", limits.flatness_mm, "flatness_limit_mm")
    check_number(row, "gradient_limit_mrad", limits.gradient_mrad, "gradient_limit_mrad", rel=5e-4)  # %.4g
    if limits.ramp_change_mrad > 0:
        check_number(row, "ramp_limit_mrad", limits.ramp_change_mrad, "ramp_limit_mrad")
    else:
        assert row["ramp_limit_mrad"] == "not applied"


def documented_names(text, file_name):
    """The `names` the docs give for a file's columns: its row of the table in docs/outputs.md."""
    row = next(line for line in text.splitlines() if line.startswith(f"| `{file_name}` |"))
    return re.findall(r"`([a-z_0-9]+)`", row.split("|")[2]), row


def test_the_documented_columns_are_written(sweep_run, monte_carlo_run):
    """docs/outputs.md names metrics.csv's columns in words with their units, the plasticity columns by name, and
    docs/workflows.md the first columns of envelope.csv: the headers written hold them, in the units (and, for
    metrics.csv, the order) the docs give."""
    outputs = (ROOT / "docs" / "outputs.md").read_text()
    names, row = documented_names(outputs, "metrics.csv")
    header, _ = read_table(sweep_run / "metrics.csv")
    for name in names:
        if name.startswith("_"):  # a suffix: _ratio, _x_mm, _low_yield
            assert any(c.endswith(name) or name + "_" in c for c in header), name
        elif name not in ("ok", "over_limit", "yes"):
            assert name in header, name
    documented_units = re.findall(r"\((mm|mrad|MPa)\)", row)
    written_units = [
        unit_of(c)
        for c in header
        if unit_of(c) in ("mm", "mrad", "mpa") and "plastic" not in c and "shakedown" not in c and "yield" not in c
    ]
    assert [u.lower() for u in documented_units] == written_units
    mc_header, _ = read_table(monte_carlo_run / "monte_carlo.csv")
    assert "realisations" in mc_header and any("p05" in c for c in mc_header) and any("p95" in c for c in mc_header)
    workflows = (ROOT / "docs" / "workflows.md").read_text()
    paragraph = workflows[workflows.index("Outputs: `envelope.csv`") :]
    paragraph = paragraph[: paragraph.index("\n\n")]
    first = re.search(r"\(`([^`]+)`", paragraph).group(1)
    assert re.split(r",\s*", first) == list(ENVELOPE_COLUMNS[:4])
    assert re.findall(r"`([a-z_]+_limit_(?:mm|mrad))`", paragraph) == list(ENVELOPE_COLUMNS[-3:])


# ---------------------------------------------------------------- export


@pytest.fixture(scope="module")
def xarray():
    return pytest.importorskip("xarray")


@pytest.mark.parametrize("which", ["sweep", "monte_carlo", "assess", "envelope"])
def test_export_through_the_command_line_keeps_every_array(which, request, xarray, tmp_path):
    """diffwear export, opened with xarray: every array of the result (profiles, wear, hardness, initial
    profile, every metric and diagnostic, x, MGT, the swept values, the variant names) bit for bit and in its
    dtype, each with its unit, and the config, the per-variant configs, the timings and the swept keys as the
    result holds them."""
    run = request.getfixturevalue(f"{which}_run")
    out = run[0] if which == "envelope" else run
    npz = out / ("scan_result.npz" if which == "envelope" else "result.npz")
    result = StudyResult.load(npz)
    nc = tmp_path / "result.nc"
    before = npz.read_bytes()
    assert main(["export", str(npz), "--netcdf", str(nc)]) == 0
    assert npz.read_bytes() == before
    with xarray.open_dataset(nc) as opened:
        ds = opened.load()
    arrays = dict(
        profile_m=result.profiles_m,
        wear_m=result.wear_m,
        hardness_hv=result.hardness_hv,
        initial_profile_m=result.initial_profile_m,
        **result.metrics,
        **result.diagnostics,
    )
    assert set(ds.data_vars) == set(arrays) and set(result.metrics) == set(METRIC_NAMES)
    assert set(result.diagnostics) == set(DIAGNOSTIC_NAMES)
    for name, array in arrays.items():
        # the yes/no verdicts and the runaway cause are CF integer flags (read back as the floats they were)
        dtype = np.int8 if "flag_values" in ds[name].attrs else array.dtype
        assert ds[name].dtype == dtype and np.array_equal(ds[name].values, array), name
        # UDUNITS: HV is kgf/mm2
        assert ds[name].attrs["units"] == (unit_of(name) or "1").replace("mpa", "MPa").replace("hv", "kgf mm-2"), name
    coordinates = {"x": result.x_m, "mgt": result.mgt, "increment_mgt": result.mgt[1:]}
    for name, array in coordinates.items():
        assert ds[name].dtype == array.dtype and np.array_equal(ds[name].values, array), name
    assert list(ds["variant"].values) == result.variant_names
    for key, values in result.swept.items():
        assert ds[key].values.tolist() == values, key
        assert [type(v) for v in ds[key].values.tolist()] == [type(v) for v in values], key
    assert json.loads(ds.attrs["config_json"]) == result.config.to_dict()
    assert json.loads(ds.attrs["variant_configs_json"]) == [c.to_dict() for c in result.variant_configs]
    assert json.loads(ds.attrs["timings_json"]) == result.timings
    assert json.loads(ds.attrs["swept_keys_json"]) == list(result.swept)
