"""Every study config runs (at reduced size) through the command line and writes its tables and figures;
bad configs exit with status 2 naming the key; plot redraws from a saved result."""

import copy
import csv
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti import config_to_toml
from diffwear_ti.cli import main
from diffwear_ti.config.bounds import ENGINE_MAX_AXLES
from diffwear_ti.config.study_config import toml_value
from diffwear_ti.results.result import StudyResult

STUDIES = sorted((Path(__file__).parent.parent / "studies").glob("*.toml"))
ENVELOPE_STUDIES = [p for p in STUDIES if "envelope" in tomllib.loads(p.read_text())]


def most_axles(path) -> int:
    """The most axles a vehicle of a study has, in its vehicles, cases or sweep."""
    data = tomllib.loads(path.read_text())
    values = [v.get("axles", 1) for v in data.get("vehicle", [])]
    values += [v for case in data.get("case", []) for k, v in case.items() if k.split(".")[-1] == "axles"]
    values += [v for k, vs in data.get("sweep", {}).items() if k.split(".")[-1] == "axles" for v in vs]
    return max(values, default=1)


BOGIE_STUDIES = [p for p in STUDIES if most_axles(p) > ENGINE_MAX_AXLES]
"""Studies of bogies the engine does not carry yet: checked (tests/test_bogie_config.py), not run."""
RUN_STUDIES = [p for p in STUDIES if p not in ENVELOPE_STUDIES and p not in BOGIE_STUDIES]


def reduced(path, tmp_path, mgt=2.0, keep=2):
    """The study with a few MGT and at most ``keep`` values per swept key."""
    data = tomllib.loads(path.read_text())
    data.setdefault("study", {})["total_mgt"] = mgt
    sweep = data.pop("sweep", {})
    cases = data.pop("case", [])
    from diffwear_ti import Config

    text = config_to_toml(Config.from_dict(copy.deepcopy(data)))
    for case in cases:
        text += "\n[[case]]\n" + "\n".join(
            f'"{k}" = {toml_value(v)}' if "." in k else f"{k} = {toml_value(v)}" for k, v in case.items()) + "\n"
    if sweep:
        text += "\n[sweep]\n" + "\n".join(
            f'"{k}" = [{", ".join(toml_value(x) for x in v[:keep])}]' for k, v in sweep.items()) + "\n"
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
    columns = {"max_vertical_deviation_mm": "vertical_deviation_mm", "versine_1m_mm": "versine_mm",
               "max_abs_gradient_mrad": "max_gradient_mrad", "ramp_angle_change_50mm_mrad": "ramp_angle_change_mrad"}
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


@pytest.mark.parametrize("study", ENVELOPE_STUDIES, ids=lambda p: p.stem)
def test_envelope_study_runs_reduced(run_cli, study, tmp_path):
    """An envelope study at reduced size (its first two Delta, a 3-point scan, 2 MGT) through diffwear envelope."""
    from diffwear_ti.config.study_config import toml_text

    data = tomllib.loads(study.read_text())
    env = data["envelope"]
    env.update(magnitudes_hv=env["magnitudes_hv"][:2], scan_points=3, service_life_mgt=2.0,
               length_tolerance_m=0.4 * (env["max_variation_length_m"] - env["min_variation_length_m"]))
    path = tmp_path / study.name
    path.write_text(toml_text(data))
    out = tmp_path / "out"
    assert run_cli("envelope", path, "--out", out) == 0
    assert len(rows(out / "envelope.csv")) == 2 and (out / "envelope.png").is_file()


@pytest.mark.parametrize("study", RUN_STUDIES, ids=lambda p: p.stem)
def test_study_runs_reduced(run_cli, study, tmp_path):
    path, sweep, cases = reduced(study, tmp_path)
    out = tmp_path / "out"
    assert run_cli("run", path, "--out", out) == 0
    for name in ("result.npz", "metrics.csv", "exceedance.csv", "config.toml", "profiles.png", "profiles.pdf",
                 "metrics.png", "metrics.pdf"):
        assert (out / name).is_file(), name
    n_variants = max(1, len(cases)) * (1 if not sweep else
                                       __import__("math").prod(min(2, len(v)) for v in sweep.values()))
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


def test_bad_config_exits_2_naming_the_key(run_cli, tmp_path, capsys):
    path, _, _ = reduced(RUN_STUDIES[0], tmp_path)
    text = path.read_text().replace("friction_coefficient = 0.3", "friction_coefficient = -1.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    assert run_cli("run", bad, "--out", tmp_path / "o") == 2
    err = capsys.readouterr().err
    assert "contact.friction_coefficient" in err and str(bad) in err
    unknown = tmp_path / "unknown.toml"
    unknown.write_text(path.read_text().replace("[contact]", "[contact]\nfriction = 0.3"))
    assert run_cli("run", unknown, "--out", tmp_path / "o") == 2
    assert "contact.friction: unknown key" in capsys.readouterr().err
    wrong_type = tmp_path / "type.toml"
    wrong_type.write_text(path.read_text().replace("total_mgt = 2.0", 'total_mgt = "two"'))
    assert run_cli("run", wrong_type, "--out", tmp_path / "o") == 2
    assert "study.total_mgt" in capsys.readouterr().err


def test_plot_redraws_from_a_saved_result(run_cli, tmp_path):
    path, _, _ = reduced(Path(__file__).parent.parent / "studies" / "fig14.toml", tmp_path, mgt=1.0)
    out = tmp_path / "out"
    assert run_cli("run", path, "--out", out) == 0
    redraw = tmp_path / "again"
    assert main(["plot", str(out / "result.npz"), "--out", str(redraw)]) == 0
    for name in ("profiles.png", "metrics.png", "metrics.csv"):
        assert (redraw / name).is_file()
    assert (redraw / "metrics.csv").read_text() == (out / "metrics.csv").read_text()


def test_default_study_resumes(run_cli, tmp_path, monkeypatch):
    """The built-in default study, shortened: interrupted, it resumes from its checkpoint."""
    import diffwear_ti.cli.commands as commands
    import diffwear_ti.runs.runner as runner

    base = commands.default_study_data()
    base["study"]["total_mgt"] = 3.0
    monkeypatch.setattr(commands, "default_study_data", lambda: copy.deepcopy(base))
    real = runner.run_study
    calls = {"n": 0}

    def interrupted(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            real(*args, **{**kwargs, "stop_after_steps": 1})
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "run_study", interrupted)
    out = tmp_path / "out"
    assert run_cli("run", "--out", out) == 130
    assert len(list((out / "checkpoint").glob("step_*.npz"))) == 1
    assert run_cli("run", "--out", out, "--resume") == 0
    table = rows(out / "metrics.csv")
    assert [r["mgt"] for r in table] == ["0", "1", "2", "3"]


def test_one_rule_for_the_limits_and_every_variant_drawn(run_cli, tmp_path):
    """study.gradient_limit_mrad means the same in the quality index, exceedance.csv and monte_carlo.csv (the
    figures read the same limits module); the Fig. 13 study's 20 variants are all drawn, on two pages."""
    from diffwear_ti.results.limits import acceptance_limits

    path, _, _ = reduced(Path(__file__).parent.parent / "studies" / "fig13.toml", tmp_path, mgt=1.0, keep=5)
    text = path.read_text()
    assert "gradient_limit_mrad = 0.0\n" in text
    path.write_text(text.replace("gradient_limit_mrad = 0.0\n", "gradient_limit_mrad = 0.05\n"))
    out = tmp_path / "out"
    assert run_cli("run", path, "--out", out) == 0
    result = StudyResult.load(out / "result.npz")
    assert len(result.variant_names) == 20
    assert acceptance_limits(result.variant_configs[0]).gradient_mrad == 0.05
    assert np.allclose(result.metrics["quality_index"], result.metrics["max_gradient_mrad"] / 0.05)
    table = rows(out / "exceedance.csv")
    assert {r["gradient_limit_mrad"] for r in table} == {"0.05"}
    for r, g in zip(table, result.metrics["max_gradient_mrad"][-1]):
        assert (r["first_mgt_over_gradient_limit"] == "never") == (g <= 0.05)
    assert (out / "profiles.png").is_file() and (out / "profiles_p2.png").is_file()
