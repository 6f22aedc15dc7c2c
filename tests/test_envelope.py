"""The acceptance envelope: the lambda it gives passes when run directly and lambda + tolerance fails; a
pattern that is not monotone in lambda is reported as intervals; stopped variants leave the others alone."""

import numpy as np
import pytest

from diffwear_ti.answers.envelope import Bracket, EnvelopeLine, Verdict, search
from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.envelope import read_envelope
from diffwear_ti.config.study_config import Config, toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.results.limits import acceptance_limits


def envelope_data(**envelope):
    data = default_study_data()
    data["envelope"] = {
        "magnitudes_hv": [100.0, 140.0],
        "min_variation_length_m": 0.01,
        "max_variation_length_m": 0.09,
        "scan_points": 5,
        "length_tolerance_m": 0.002,
        "service_life_mgt": 3.0,
        "flatness_limit_mm": 0.008,
    }
    data["envelope"].update(envelope)
    return data


def run_round(k, base, variant_configs, freeze):
    from diffwear_ti.study.run import run_study

    return run_study(base, variant_configs=variant_configs, freeze=freeze)


def direct(config, env, magnitude_hv, length_m):
    """One weld repair run on its own through the service life: does every metric stay within its limit?"""
    from diffwear_ti.answers.envelope import candidate_configs
    from diffwear_ti.study.run import run_study

    base, variant_configs, _ = candidate_configs(config, env, [(magnitude_hv, length_m)])
    result = run_study(base, variant_configs=variant_configs)
    return all(
        np.all(result.metrics[metric][:, 0] <= limit)
        for _, metric, limit in acceptance_limits(variant_configs[0]).checked()
    )


def find(data):
    raw, env = read_envelope(data)
    config = Config.from_dict(raw)
    lines, _, _, stats = search(config, env, run_round)
    return config, env, lines, stats


def test_stopped_variants_leave_the_others_bit_identical(taichi_cpu):
    """freeze stops the second of three variants after its first step: its profile stays as it was, the other
    two are the bits of the run without freeze; a run whose variants are all stopped ends early."""
    from diffwear_ti import Study, Variant, preset
    from diffwear_ti.study.run import run_study

    variants = tuple(
        Variant(name=f"l{l}", hardness_model="weld_repair", variation_length_m=l / 1000, magnitude_hv=140.0)
        for l in (20, 40, 60)
    )
    config = preset().replace(variants=variants, study=Study(total_mgt=3.0))
    full = run_study(config)
    stopped = run_study(config, freeze=lambda mgt, metrics: np.array([False, len(mgt) > 1, False]))
    assert np.array_equal(stopped.profiles_m[:, [0, 2]], full.profiles_m[:, [0, 2]])
    assert np.array_equal(stopped.profiles_m[1, 1], full.profiles_m[1, 1])
    assert np.array_equal(stopped.profiles_m[3, 1], stopped.profiles_m[1, 1])
    assert run_study(config, freeze=lambda mgt, metrics: np.full(3, len(mgt) > 2)).mgt.tolist() == [0.0, 1.0, 2.0]


def test_envelope_passes_and_one_tolerance_beyond_fails(taichi_cpu):
    """Two Delta on a reduced grid (3 MGT, a tight flatness limit): where the envelope is inside the range, a
    weld repair at its lambda passes every limit when run on its own and one at lambda + tolerance breaks one;
    where the whole range passes, the envelope is the range's end and that end passes."""
    config, env, lines, _ = find(envelope_data())
    inside = lines[(140.0, "value")]
    assert inside.monotone and not np.isnan(inside.max_length_m)
    assert env.min_variation_length_m < inside.max_length_m < env.max_variation_length_m
    assert direct(config, env, 140.0, inside.max_length_m)
    assert not direct(config, env, 140.0, inside.max_length_m + env.length_tolerance_m)
    assert inside.just_beyond.limiting == "flatness"
    whole = lines[(100.0, "value")]
    assert whole.max_length_m == env.max_variation_length_m and direct(config, env, 100.0, whole.max_length_m)


def test_not_monotone_in_lambda_gives_intervals(taichi_cpu):
    """The gradient peaks at mid lambda (Delta = 140 HV after 3 MGT: 0.20, 0.33, 0.32, 0.28 mrad at 30, 50, 70,
    90 mm): with a 0.3 mrad limit short and long repairs pass and mid ones fail. The envelope says so: not
    monotone, no single lambda, two passing intervals whose bisected ends pass when run directly."""
    config, env, lines, _ = find(
        envelope_data(magnitudes_hv=[140.0], flatness_limit_mm=1.0, gradient_limit_mrad=0.3, length_tolerance_m=0.004)
    )
    line = lines[(140.0, "value")]
    assert not line.monotone and np.isnan(line.max_length_m)
    intervals = line.passing_intervals_m(env)
    assert len(intervals) == 2
    (a0, a1), (b0, b1) = intervals
    assert a0 == env.min_variation_length_m and b1 == env.max_variation_length_m and a1 < b0
    assert direct(config, env, 140.0, a1) and direct(config, env, 140.0, b0)
    assert not direct(config, env, 140.0, 0.5 * (a1 + b0))


def test_intervals_from_a_pattern():
    """The interval bookkeeping on its own: scan pass/fail T F T T F over 0..4, brackets bisected to given ends."""
    env = read_envelope(
        envelope_data(min_variation_length_m=0.001, max_variation_length_m=4.0, length_tolerance_m=0.1)
    )[1]
    fail = Verdict(False, "gradient", 2.0, 1.2)
    brackets = [Bracket(0.4, 0.5, True, fail, 0), Bracket(1.6, 1.7, False, fail, 1), Bracket(3.3, 3.4, True, fail, 3)]
    line = EnvelopeLine(140.0, "value", [True, False, True, True, False], brackets, [], np.arange(5.0))
    assert not line.monotone
    assert line.passing_intervals_m(env) == [(0.001, 0.4), (1.7, 3.3)]


def test_monte_carlo_p95_envelope_no_longer_than_the_mean(taichi_cpu):
    """Drawn traffic, 3 realisations: the envelope is found for the mean and for the 95th percentile, and the
    95th percentile's (a more demanding statistic of the same realisations) is no longer than the mean's."""
    data = envelope_data(magnitudes_hv=[140.0], scan_points=3, length_tolerance_m=0.01, realisations=3)
    data["traffic"] = {"samples_per_vehicle": 2, "speed_cv": 0.1, "axle_load_cv": 0.05, "friction_cv": 0.1}
    _, _, lines, stats = find(data)
    assert stats == ("mean", "p95")
    mean, p95 = lines[(140.0, "mean")], lines[(140.0, "p95")]
    assert mean.monotone and p95.monotone
    assert p95.max_length_m <= mean.max_length_m


def test_cli_envelope_outputs_and_refusals(run_cli, tmp_path, capsys):
    """diffwear envelope writes envelope.csv (its columns first as specified) and envelope.png/pdf; a variant
    that is not a weld repair, and a tolerance coarser than the scan, are refused with exit 2 naming the key."""
    config = tmp_path / "env.toml"
    config.write_text(toml_text(envelope_data(magnitudes_hv=[140.0], scan_points=3, length_tolerance_m=0.01)))
    out = tmp_path / "out"
    assert run_cli("envelope", config, "--out", out) == 0
    header = (out / "envelope.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["magnitude_hv", "max_variation_length_mm", "limiting_metric", "mgt_at_limit_just_beyond"]
    assert (out / "envelope.png").is_file() and (out / "envelope.pdf").is_file()
    bad = envelope_data(length_tolerance_m=0.05)
    config.write_text(toml_text(bad))
    assert main(["envelope", str(config), "--out", str(tmp_path / "b")]) == 2
    assert "envelope.length_tolerance_m" in capsys.readouterr().err
    bad = envelope_data()
    bad["variant"][0]["hardness_model"] = "homogeneous"
    config.write_text(toml_text(bad))
    assert main(["envelope", str(config), "--out", str(tmp_path / "c")]) == 2
    assert "weld repair" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="envelope.realisations"):
        find(envelope_data(realisations=2))


def test_envelope_csv_read_back(taichi_cpu, tmp_path):
    """envelope.csv against the lines it came from: every Delta and statistic, lambda in mm rounded to the
    tolerance (2 mm here: whole mm), the passing intervals, and the limits used."""
    import csv

    from diffwear_ti.answers.envelope import scan_configs
    from diffwear_ti.report.envelope import ENVELOPE_COLUMNS, write_envelope_csv
    from diffwear_ti.results.limits import acceptance_limits

    config, env, lines, _ = find(envelope_data())
    limits = acceptance_limits(scan_configs(config, env)[2][0])
    path = write_envelope_csv(lines, env, limits, tmp_path / "envelope.csv")
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == ENVELOPE_COLUMNS and len(rows) == len(lines)
    for row in rows:
        line = lines[(float(row["magnitude_hv"]), row["statistic"])]
        assert row["max_variation_length_mm"] == f"{1e3 * line.max_length_m:.0f}"
        assert (
            row["passing_intervals_mm"]
            == "; ".join(f"{1e3 * a:.0f}-{1e3 * b:.0f}" for a, b in line.passing_intervals_m(env))
            or "none"
        )
        assert row["length_tolerance_mm"] == "2" and row["flatness_limit_mm"] == "0.008"
        assert float(row["gradient_limit_mrad"]) == pytest.approx(limits.gradient_mrad, rel=1e-3)
        assert row["ramp_limit_mrad"] == "not applied"
