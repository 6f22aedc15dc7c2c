"""Every study config runs (at reduced size) through the command line and writes its tables and figures
(tests/test_study_commands.py has the envelope study and the commands around the configs)."""

import copy
import csv
import math
from collections import Counter
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import config_to_toml
from diffwear_ti.config.study_config import toml_value
from diffwear_ti.results.result import StudyResult

STUDIES = sorted((Path(__file__).parent.parent / "studies").glob("*.toml"))
ENVELOPE_STUDIES = [p for p in STUDIES if "envelope" in tomllib.loads(p.read_text())]


RUN_STUDIES = [p for p in STUDIES if p not in ENVELOPE_STUDIES]


def fewer_cases(cases, keep):
    """The first ``keep`` cases of each set of keys the cases set (contact_models.toml's five Hertz cut-offs are
    two), in their order."""
    seen = Counter()
    out = []
    for case in cases:
        keys = frozenset(case) - {"name"}
        seen[keys] += 1
        if seen[keys] <= keep:
            out.append(case)
    return out


KEEP_ONE_VALUE = {
    "bogie": ("variant.variation_length_m", "variant.magnitude_hv"),
    "contact_models": ("variant.variation_length_m", "variant.magnitude_hv"),
}
"""Swept keys a study runs at one value here, not two, and why: bogie.toml's question is the second wheel (its
cases) on two pads, and contact_models.toml's the contact model and the filter (its cases); their lambda x Delta
grids are fig13.toml's sweep, whose two values each this test runs (and the contours they draw)."""


def reduced(path, tmp_path, mgt=2.0, keep=2):
    """The study with a few MGT, at most ``keep`` values per swept key (one for the keys KEEP_ONE_VALUE names)
    and ``keep`` cases per set of case keys: the written file, the sweep it runs and its cases."""
    data = tomllib.loads(path.read_text())
    data.setdefault("study", {})["total_mgt"] = mgt
    one_value = KEEP_ONE_VALUE.get(path.stem, ())
    sweep = {k: v[: 1 if k in one_value else keep] for k, v in data.pop("sweep", {}).items()}
    cases = fewer_cases(data.pop("case", []), keep)
    from diffwear_ti import Config

    text = config_to_toml(Config.from_dict(copy.deepcopy(data)))
    for case in cases:
        text += (
            "\n[[case]]\n"
            + "\n".join(f'"{k}" = {toml_value(v)}' if "." in k else f"{k} = {toml_value(v)}" for k, v in case.items())
            + "\n"
        )
    if sweep:
        text += (
            "\n[sweep]\n"
            + "\n".join(f'"{k}" = [{", ".join(toml_value(x) for x in v)}]' for k, v in sweep.items())
            + "\n"
        )
    out = tmp_path / path.name
    out.write_text(text)
    return out, sweep, cases


def rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def check_metrics_csv(table, result):
    """metrics.csv read back against the result it came from: one row per variant and step, in order, each naming
    its own variant and swept values, with the step's MGT and metrics (written to 6 significant digits)."""
    n_steps = result.mgt.size
    assert len(table) == len(result.variant_names) * n_steps
    columns = {
        "max_vertical_deviation_mm": "vertical_deviation_mm",
        "versine_1m_mm": "versine_mm",
        "max_abs_gradient_mrad": "max_gradient_mrad",
        "ramp_angle_change_50mm_mrad": "ramp_angle_change_mrad",
    }
    for i, row in enumerate(table):
        v, s = divmod(i, n_steps)
        assert int(row["variant_id"]) == v and row["variant"] == result.variant_names[v], (i, row["variant"])
        for key, values in result.swept.items():
            assert row[key] == str(values[v]) or float(row[key]) == pytest.approx(float(values[v]), rel=1e-12)
        assert float(row["mgt"]) == pytest.approx(result.mgt[s], rel=1e-6, abs=1e-12)
        for column, metric in columns.items():
            assert float(row[column]) == pytest.approx(result.metrics[metric][s, v], rel=1e-5, abs=1e-12), column
        if s > 0:
            assert float(row["peak_p0_mpa"]) == pytest.approx(result.diagnostics["peak_p0_mpa"][s - 1, v], rel=1e-5)


def test_every_study_has_a_config():
    names = {p.stem for p in STUDIES}
    assert {"fig11", "fig13", "fig13_fine", "fig14", "fig14_long", "mgt_convergence", "monte_carlo"} <= names


@pytest.mark.parametrize("study", RUN_STUDIES, ids=lambda p: p.stem)
def test_study_runs_reduced(run_cli, study, tmp_path):
    path, sweep, cases = reduced(study, tmp_path)
    out = tmp_path / "out"
    assert run_cli("run", path, "--out", out) == 0
    for name in (
        "result.npz",
        "metrics.csv",
        "exceedance.csv",
        "config.toml",
        "profiles.png",
        "profiles.pdf",
        "metrics.png",
        "metrics.pdf",
    ):
        assert (out / name).is_file(), name
    n_variants = max(1, len(cases)) * math.prod(len(v) for v in sweep.values())
    table = rows(out / "metrics.csv")
    steps = {r["mgt"] for r in table}
    assert len(table) == n_variants * len(steps)
    check_metrics_csv(table, StudyResult.load(out / "result.npz"))
    assert len({r["variant_id"] for r in table}) == n_variants
    for key in sweep:
        assert key in table[0]
    numeric = [k for k, v in sweep.items() if k != "traffic.seed" and len(v) > 1]
    if len(numeric) >= 2:
        assert (out / "contours.png").is_file() and (out / "contours.pdf").is_file()
        fatigue = StudyResult.load(out / "result.npz").rcf_damage_index is not None
        assert (out / "rcf.png").is_file() == fatigue and (out / "rcf.pdf").is_file() == fatigue
    if "traffic.seed" in sweep:
        assert (out / "monte_carlo.csv").is_file()
