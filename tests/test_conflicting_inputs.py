"""Two inputs that say different things of one setting are refused, naming the one that would be dropped: a case's
value the sweep overwrites, [study] limits an envelope does not read, an envelope.csv found for other terms than
the assessment placed on it (each ran with exit 0 on the value the user did not mean); [study]'s life, which an
envelope does not run, is said."""

import csv
from pathlib import Path

import pytest

from diffwear_ti.cli import main
from diffwear_ti.commands.assess import check_envelope_terms
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.envelope import read_envelope, unread_service_life
from diffwear_ti.config.study_config import Config, read_toml
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.report.envelope import ENVELOPE_COLUMNS, TERMS_COLUMNS, read_envelope_terms, terms_cells
from diffwear_ti.results.limits import acceptance_limits
from diffwear_ti.runs.sweep import expand

WELDS = Path(__file__).resolve().parents[1] / "studies" / "welds"


def test_a_key_both_a_case_and_the_sweep_set_is_refused():
    data = default_study_data()
    data["sweep"] = {"contact.friction_coefficient": [0.3, 0.4]}
    data["case"] = [{"name": "dry", "contact.friction_coefficient": 0.45}, {"name": "wet", "wear.k_mild": 2e-4}]
    with pytest.raises(ParameterError, match="is swept too") as refusal:
        expand(data, "cfg.toml")
    assert refusal.value.key == "case[0].contact.friction_coefficient" and "0.45" in refusal.value.reason
    data["case"][0] = {"name": "dry", "wear.k_severe": 40e-4}
    configs, _, _ = expand(data, "cfg.toml")
    assert [c.contact.friction_coefficient for c in configs] == [0.3, 0.4, 0.3, 0.4]


def test_a_case_key_the_sweep_sets_is_refused_however_spelt():
    """vehicle[0].speed_km_h in a case and vehicle.speed_km_h (every vehicle's) in the sweep set one value; a case of
    the second vehicle's beside a sweep of the first's does not."""
    data = default_study_data()
    data["sweep"] = {"vehicle.speed_km_h": [80.0, 100.0]}
    data["case"] = [{"name": "slow", "vehicle[0].speed_km_h": 40.0}]
    with pytest.raises(ParameterError, match="is swept too") as refusal:
        expand(data, "cfg.toml")
    assert refusal.value.key == "case[0].vehicle[0].speed_km_h"
    data["sweep"] = {"vehicle[0].speed_km_h": [80.0, 100.0]}
    data["case"] = [{"name": "slow", "vehicle[1].speed_km_h": 40.0}]
    configs, _, _ = expand(data, "cfg.toml")
    assert [(c.vehicles[0].speed_km_h, c.vehicles[1].speed_km_h) for c in configs] == [(80.0, 40.0), (100.0, 40.0)]


@pytest.mark.parametrize(
    "study,named",
    [
        ({"flatness_limit_mm": 0.1}, "study.flatness_limit_mm"),
        ({"gradient_limit_mrad": 0.3}, "study.gradient_limit_mrad"),
        ({"ramp_limit_mrad": 7.0}, "study.ramp_limit_mrad"),
    ],
)
def test_study_limits_an_envelope_does_not_read_are_refused(study, named):
    """The audit's case: [study] at 0.1 mm and 7 mrad, the envelope judged by [envelope]'s defaults, 0.2 mm and no
    ramp limit."""
    data = default_study_data()
    data["study"] = study
    data["envelope"] = {}
    with pytest.raises(ParameterError, match=r"reads the limits of \[envelope\]") as refusal:
        read_envelope(data, "envelope.toml")
    assert refusal.value.key == named


def test_a_study_life_the_envelope_does_not_run_is_said():
    """A study's config with an [envelope] added keeps its [study] total_mgt; the envelope runs its own service life
    and says so (its outputs name the life they were found for)."""
    data = default_study_data()
    data["study"], data["envelope"] = {"total_mgt": 100.0}, {"service_life_mgt": 60.0}
    data, env = read_envelope(data, "envelope.toml")
    assert unread_service_life(data, env) == (
        "study.total_mgt = 100 MGT is not read by diffwear envelope: the service life is "
        "envelope.service_life_mgt = 60 MGT"
    )
    data["study"]["total_mgt"] = 60.0
    assert unread_service_life(data, env) is None


def test_study_limits_that_agree_with_the_envelope_are_kept():
    data = default_study_data()
    data["study"] = {"total_mgt": 100.0, "flatness_limit_mm": 0.1}
    data["envelope"] = {"service_life_mgt": 100.0, "flatness_limit_mm": 0.1}
    _, env = read_envelope(data, "envelope.toml")
    assert env.service_life_mgt == 100.0


def write_envelope(path, **terms):
    """An envelope.csv of two rows (the mean's and the p95's at 140 HV) whose terms columns hold ``terms``."""
    rows = []
    for stat in ("mean", "p95"):
        row = dict.fromkeys(ENVELOPE_COLUMNS, "")
        row.update(magnitude_hv="140", max_variation_length_mm="60", statistic=stat, monotone="yes")
        row.update(passing_intervals_mm="5-60", length_tolerance_mm="1", **terms)
        rows.append(row)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, ENVELOPE_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def welds_config():
    return Config.from_dict(read_toml(WELDS / "traffic.toml"))


def test_an_envelope_found_for_the_assessments_terms_is_read_back(tmp_path):
    config = welds_config()
    terms = terms_cells(config.study.total_mgt, acceptance_limits(config))
    envelope = write_envelope(tmp_path / "envelope.csv", **terms)
    assert read_envelope_terms(envelope) == terms and list(terms) == list(TERMS_COLUMNS)
    check_envelope_terms(envelope, config)


def test_an_envelope_found_for_other_terms_is_refused_by_assess(tmp_path, capsys):
    """The audit's case: an envelope built for 100 MGT and 0.1 mm judged a 50 MGT, 0.2 mm assessment 'inside'."""
    config = welds_config()
    terms = terms_cells(config.study.total_mgt, acceptance_limits(config))
    envelope = write_envelope(
        tmp_path / "envelope.csv", **{**terms, "service_life_mgt": "100", "flatness_limit_mm": "0.1"}
    )
    with pytest.raises(ParameterError, match="other terms than this assessment's") as refusal:
        check_envelope_terms(envelope, config)
    assert (
        "service_life_mgt 100 (here 50)" in refusal.value.reason
        and "flatness_limit_mm 0.1 (here" in refusal.value.reason
    )
    out = tmp_path / "out"
    status = main(["assess", str(WELDS / "traffic.toml"), str(WELDS), "--envelope", str(envelope), "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and "--envelope: was found for other terms" in err and not out.exists(), err


def test_an_envelope_without_its_terms_or_with_rows_that_differ_is_refused(tmp_path):
    bare = tmp_path / "bare.csv"
    bare.write_text(
        "magnitude_hv,max_variation_length_mm,statistic,monotone,passing_intervals_mm\n140,60,mean,yes,5-60\n"
    )
    with pytest.raises(ParameterError, match="needs the columns service_life_mgt"):
        read_envelope_terms(bare)
    mixed = write_envelope(tmp_path / "mixed.csv", service_life_mgt="50")
    text = mixed.read_text().splitlines()
    text[-1] = text[-1].replace(",50,", ",100,")
    mixed.write_text("\n".join(text) + "\n")
    with pytest.raises(ParameterError, match="rows differ"):
        read_envelope_terms(mixed)


def test_the_shipped_envelope_studies_read():
    for name in ("envelope.toml", "bogie_envelope.toml", "bogie_envelope_single_wheel.toml"):
        data = read_toml(WELDS.parent / name)
        _, env = read_envelope(data, name)
        assert env.service_life_mgt == 100.0


def test_the_documented_envelope_and_assessment_share_their_terms():
    """docs/traverse.md places studies/welds on studies/envelope.toml's envelope with envelope_terms.toml: the terms
    the envelope writes (its [envelope] life and limits, at its traffic's line speed) are the assessment's."""
    data, env = read_envelope(read_toml(WELDS.parent / "envelope.toml"), "envelope.toml")
    found_for = Config.from_dict(data).study.__class__(
        total_mgt=env.service_life_mgt,
        flatness_limit_mm=env.flatness_limit_mm,
        gradient_limit_mrad=env.gradient_limit_mrad,
        ramp_limit_mrad=env.ramp_limit_mrad,
    )
    envelope_config = Config.from_dict(data).replace(study=found_for)
    written = terms_cells(env.service_life_mgt, acceptance_limits(envelope_config))
    assessment = Config.from_dict(read_toml(WELDS / "envelope_terms.toml"))
    assert terms_cells(assessment.study.total_mgt, acceptance_limits(assessment)) == written
    assert written["service_life_mgt"] == "100" and written["flatness_limit_mm"] == "0.1"
