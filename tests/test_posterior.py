"""A calibration carried forward: calibration.csv's fit drawn as parameter sets (their mean and covariance the
fit's, within the bounds), each its own variant (the swept calibration.draw), and the MGT to each limit reported
as median and 5-95 % over the draws; an envelope's realisations take one draw each."""

import csv
import math

import numpy as np
import pytest

from diffwear_ti.answers.calibrate import CALIBRATION_COLUMNS, correlation_column
from diffwear_ti.answers.envelope import candidate_configs, statistics_of
from diffwear_ti.answers.posterior import read_posterior, with_draws
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.calibration import DRAW_KEY
from diffwear_ti.config.envelope import Envelope
from diffwear_ti.config.study_config import Config, toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.results.intervals import quantile
from diffwear_ti.results.limits import exceedance_mgt
from diffwear_ti.results.result import StudyResult
from diffwear_ti.runs.sweep import expand

FIT = {"wear.coefficient_scale": (2.7, 0.1, 0.1, 10.0), "wear.hardness_exponent": (0.5, 0.05, 0.0, 2.0)}
CORRELATION = -0.9


def write_calibration(path, fit=FIT, correlation=CORRELATION, identifiable="yes"):
    keys = list(fit)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(CALIBRATION_COLUMNS) + [correlation_column(k) for k in keys])
        for i, (key, (value, se, lo, hi)) in enumerate(fit.items()):
            w.writerow(
                [
                    key,
                    value,
                    se,
                    value - 1.96 * se,
                    value + 1.96 * se,
                    lo,
                    hi,
                    "none",
                    identifiable,
                    "no",
                    "",
                    3.0,
                    900,
                    3,
                    9,
                    6,
                    "yes",
                ]
                + [1.0 if i == j else correlation for j in range(len(keys))]
            )
    return path


def test_the_draws_have_the_fit_s_mean_and_covariance(tmp_path):
    """4000 draws: the sample mean within 4 standard errors of the mean (se / sqrt(n)), the standard deviations
    and the correlation within their sampling error, every draw inside its bounds; the same seed, the same
    draws."""
    posterior = read_posterior(write_calibration(tmp_path / "calibration.csv"))
    n = 4000
    draws = posterior.draws(n, seed=3)
    values = np.array([[d[k] for k in FIT] for d in draws])
    for j, (key, (mean, se, lo, hi)) in enumerate(FIT.items()):
        assert abs(values[:, j].mean() - mean) < 4 * se / math.sqrt(n)
        assert abs(values[:, j].std() - se) < 4 * se / math.sqrt(2 * n)
        assert values[:, j].min() >= lo and values[:, j].max() <= hi
    assert abs(np.corrcoef(values.T)[0, 1] - CORRELATION) < 4 * (1 - CORRELATION**2) / math.sqrt(n)
    assert posterior.draws(5, seed=3) == draws[:5]


def test_draws_stay_inside_narrow_bounds(tmp_path):
    fit = {"wear.coefficient_scale": (2.7, 0.5, 2.5, 3.0)}
    posterior = read_posterior(write_calibration(tmp_path / "calibration.csv", fit))
    values = [d["wear.coefficient_scale"] for d in posterior.draws(200, seed=1)]
    assert min(values) >= 2.5 and max(values) <= 3.0


@pytest.mark.parametrize(
    "damage, named",
    [
        ("not identified", "was not identified"),
        ("columns", "is not a calibration.csv"),
        ("asymmetric", "symmetric"),
        ("missing", "cannot be read"),
    ],
)
def test_a_calibration_that_cannot_be_drawn_is_refused(tmp_path, damage, named):
    path = tmp_path / "calibration.csv"
    if damage == "not identified":
        write_calibration(path, identifiable="no")
    elif damage == "columns":
        path.write_text("parameter,estimate\nwear.coefficient_scale,2.7\n")
    elif damage == "asymmetric":
        write_calibration(path)
        lines = path.read_text().splitlines()
        lines[1] = lines[1].rsplit(",", 1)[0] + ",0.3"
        path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ParameterError, match=named) as err:
        read_posterior(path)
    assert err.value.key == "--calibration"


def test_every_variant_runs_once_per_draw(tmp_path):
    """A config of two variants: each runs once per draw (named VARIANT__draw=k, the draw's keys set); a sweep
    keeps its own keys beside calibration.draw."""
    posterior = read_posterior(write_calibration(tmp_path / "calibration.csv"))
    data = default_study_data()
    data["variant"] = [
        {"name": "flat"},
        {"name": "weld", "hardness_model": "weld_repair", "variation_length_m": 0.05, "magnitude_hv": 100.0},
    ]
    drawn = with_draws(data, posterior, 3, seed=0)
    configs, _, swept = expand(drawn)
    assert [c.variants[0].name for c in configs] == [f"{v}__draw={k}" for v in ("flat", "weld") for k in range(3)]
    assert swept[DRAW_KEY] == [0, 1, 2, 0, 1, 2] and swept["case"] == ["flat"] * 3 + ["weld"] * 3
    draws = posterior.draws(3, seed=0)
    assert [c.wear.coefficient_scale for c in configs] == [d["wear.coefficient_scale"] for d in draws] * 2
    assert configs[3].variants[0].magnitude_hv == 100.0 and configs[0].variants[0].hardness_model == "homogeneous"


def short_weld_data(total_mgt=30.0):
    data = default_study_data()
    data["section"] = {"length_m": 0.3, "weld_position_m": 0.15}
    data["vehicle"] = [dict(data["vehicle"][0], tonnage_share=1.0)]
    data["numerics"] = {"wear_step_mgt": 10.0, "run_in_length_m": 1.0, "grid_spacing_m": 5e-4}
    data["variant"][0].update(variation_length_m=0.05, magnitude_hv=80.0)
    data["study"] = {"total_mgt": total_mgt, "gradient_limit_mrad": 0.5}
    return data


def test_run_reports_the_life_as_an_interval(run_cli, tmp_path, capsys):
    """diffwear run --calibration: life_intervals.csv holds, per limit, the median and 5-95 % of the MGT to it
    over the draws (without interpolation: MGT the draws reached, or 'beyond'), recomputed here from the result;
    the summary says the same."""
    data = short_weld_data()
    data["calibrate"] = {"draws": 8, "seed": 4}
    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(data))
    calibration = write_calibration(tmp_path / "calibration.csv")
    out = tmp_path / "out"
    assert run_cli("run", config, "--out", out, "--calibration", calibration) == 0
    err = capsys.readouterr().err
    result = StudyResult.load(out / "result.npz")
    assert result.swept[DRAW_KEY] == list(range(8))
    with open(out / "life_intervals.csv", newline="") as fh:
        rows = {r["limit"]: r for r in csv.DictReader(fh)}
    for limit, first in exceedance_mgt(result).items():
        row = rows[limit]
        assert int(row["draws"]) == 8
        for column, q in (("median_mgt_to_limit", 0.5), ("p05_mgt_to_limit", 0.05), ("p95_mgt_to_limit", 0.95)):
            value = quantile(first, q)
            assert row[column] == ("beyond 30" if math.isinf(value) else f"{value:.6g}")
        assert float(row["share_of_draws_over_limit"]) == pytest.approx(np.mean(np.isfinite(first)), abs=1e-3)
    assert rows["gradient"]["median_mgt_to_limit"] != "beyond 30"  # the limit is set so that the weld breaks it
    assert "MGT to the gradient limit over 8 parameter draws: median" in err


def test_an_envelope_draws_one_parameter_set_per_realisation(tmp_path):
    posterior = read_posterior(write_calibration(tmp_path / "calibration.csv"))
    draws = posterior.draws(4, seed=0)
    config = Config.from_dict(short_weld_data())
    env = Envelope(
        magnitudes_hv=(80.0,),
        min_variation_length_m=0.01,
        max_variation_length_m=0.05,
        scan_points=3,
        service_life_mgt=30.0,
    )
    assert statistics_of(config, env, draws) == ("mean", "p95")
    _, variant_configs, owner = candidate_configs(config, env, [(80.0, 0.03), (80.0, 0.05)], draws)
    assert owner.tolist() == [0, 0, 0, 0, 1, 1, 1, 1]
    assert [c.wear.coefficient_scale for c in variant_configs] == [d["wear.coefficient_scale"] for d in draws] * 2
    assert [c.variants[0].name for c in variant_configs[:2]] == [
        "delta80hv_lambda30mm_draw0",
        "delta80hv_lambda30mm_draw1",
    ]
