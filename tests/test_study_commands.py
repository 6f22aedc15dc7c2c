"""The commands around the study configs: an envelope study at reduced size through diffwear envelope, a bad config
exits with status 2 naming the key, plot redraws from a saved result, the default study resumes, and one rule for
the limits across the tables (tests/test_studies.py runs every study config)."""

import copy
from pathlib import Path

import numpy as np
import pytest
from test_studies import ENVELOPE_STUDIES, RUN_STUDIES, reduced, rows, tomllib

from diffwear_ti.cli import main
from diffwear_ti.results.result import StudyResult


@pytest.mark.parametrize("study", ENVELOPE_STUDIES, ids=lambda p: p.stem)
def test_envelope_study_runs_reduced(run_cli, study, tmp_path):
    """An envelope study at reduced size (its first two Delta, a 3-point scan, 2 MGT) through diffwear envelope."""
    from diffwear_ti.config.study_config import toml_text

    data = tomllib.loads(study.read_text())
    env = data["envelope"]
    env.update(
        magnitudes_hv=env["magnitudes_hv"][:2],
        scan_points=3,
        service_life_mgt=2.0,
        length_tolerance_m=0.4 * (env["max_variation_length_m"] - env["min_variation_length_m"]),
    )
    path = tmp_path / study.name
    path.write_text(toml_text(data))
    out = tmp_path / "out"
    assert run_cli("envelope", path, "--out", out) == 0
    assert len(rows(out / "envelope.csv")) == 2 and (out / "envelope.png").is_file()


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
    from diffwear_ti.commands import configs
    from diffwear_ti.runs import runner

    base = configs.default_study_data()
    base["study"]["total_mgt"] = 3.0
    monkeypatch.setattr(configs, "default_study_data", lambda: copy.deepcopy(base))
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
