"""diffwear assess: measured traverses as variants; a traverse equal to a weld-repair variant gives that
variant's life; the weld files a folder holds, and the refusals."""

import csv
from pathlib import Path

import numpy as np
import pytest

from diffwear_ti.answers.assess import weld_files
from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import Config, toml_text
from diffwear_ti.core.errors import ParameterError


def short_life_data():
    """The default weld repair (lambda 50 mm, Delta 140 HV) for 5 MGT, against a 0.3 mrad gradient limit it
    passes after about 3 MGT."""
    data = default_study_data()
    data["variant"][0]["variation_length_m"] = 0.05
    data["study"] = {"total_mgt": 5.0, "gradient_limit_mrad": 0.3}
    return data


ENVELOPE_CSV = """magnitude_hv,max_variation_length_mm,limiting_metric,mgt_at_limit_just_beyond,statistic,\
monotone,passing_intervals_mm,service_life_mgt,flatness_limit_mm,gradient_limit_mrad,ramp_limit_mrad
100,90,gradient,4,mean,yes,10-90,5,0.2,0.3,not applied
160,60,gradient,4,mean,yes,10-60,5,0.2,0.3,not applied
100,80,gradient,4,p95,yes,10-80,5,0.2,0.3,not applied
160,40,gradient,4,p95,yes,10-40,5,0.2,0.3,not applied
"""
"""An envelope.csv found for short_life_data's terms: 5 MGT, the 0.2 mm flatness, 0.3 mrad, no ramp limit."""


def test_traverse_equal_to_a_variant_gives_its_exceedance(run_cli, tmp_path, capsys):
    """The weld-repair variant's hardness, written as a traverse (mm from the weld centre, HV, at every grid
    point), assessed: the first MGT over each limit is the variant's own, and so is its profile (to the last
    bits the positions' mm-to-m round trip leaves)."""
    from diffwear_ti.results.limits import exceedance_mgt
    from diffwear_ti.results.result import StudyResult
    from diffwear_ti.study.run import run_study
    from diffwear_ti.study.wear_study import WearStudy

    data = short_life_data()
    config = Config.from_dict(data)
    variant = run_study(config)
    over = exceedance_mgt(variant)
    assert np.isfinite(over["gradient"][0])  # the case breaks a limit within its life
    study = WearStudy(config)
    traverse = tmp_path / "weld_same.csv"
    rows = [
        f"{float(1e3 * (x - config.section.weld_position_m))!r},{float(h)!r}"
        for x, h in zip(study.x_section_m, study.hardness_hv[0])
    ]
    traverse.write_text("position_mm,hardness_hv\n" + "\n".join(rows) + "\n")
    cfg = tmp_path / "traffic.toml"
    cfg.write_text(toml_text({k: v for k, v in data.items() if k != "variant"}))
    out = tmp_path / "out"
    envelope = tmp_path / "envelope.csv"
    envelope.write_text(ENVELOPE_CSV)
    assert run_cli("assess", cfg, traverse, "--out", out, "--envelope", envelope) == 0
    err = capsys.readouterr().err
    with open(out / "assessment.csv", newline="") as fh:
        row = next(csv.DictReader(fh))
    assert row["weld"] == "weld_same" and row["limiting_metric"] == "gradient"
    # the traverse is the variant's own lambda 50 mm, Delta 140 HV, 30 mm repair: the fit reads them back
    assert (row["fitted_lambda_mm"], row["fitted_delta_hv"], row["fitted_repair_length_mm"]) == ("50.0", "140", "30.0")
    assert float(row["fit_rms_hv"]) < 1e-6
    # judged at the first Delta at or above 140 HV: at 160 HV the mean passes up to 60 mm, the p95 up to 40 mm
    assert row["envelope_mean_delta_hv"] == "160" and row["envelope_p95_delta_hv"] == "160"
    assert row["envelope_mean_verdict"] == "inside (lambda 50 mm at Delta = 160 HV: <= 60 mm passes)"
    assert "  weld_same: fitted lambda 50.0 mm, Delta 140 HV, repair 30.0 mm" in err
    assert "    envelope (p95): outside (lambda 50 mm at Delta = 160 HV: <= 40 mm passes)" in err
    assert float(row["first_mgt_over_gradient_limit"]) == over["gradient"][0]
    assert row["first_mgt_over_flatness_limit"] == "beyond 5"
    assessed = StudyResult.load(out / "result.npz")
    np.testing.assert_allclose(assessed.profiles_m[:, 0], variant.profiles_m[:, 0], rtol=0, atol=1e-15)
    assert (out / "weld__weld_same.png").is_file()


def test_weld_files_of_a_folder(tmp_path):
    """A folder: every *.csv a weld, a NAME_geometry.csv beside NAME.csv its geometry (not a weld itself)."""
    for name in ("a.csv", "b.csv", "b_geometry.csv", "notes.txt"):
        (tmp_path / name).write_text("0,1\n1,1\n")
    welds = weld_files([tmp_path])
    assert [(w.name, w.geometry_csv.name if w.geometry_csv else None) for w in welds] == [
        ("a", None),
        ("b", "b_geometry.csv"),
    ]


@pytest.mark.parametrize(
    "case, expected", [("empty", "holds no hardness CSV"), ("missing", "no such file"), ("twice", "same name")]
)
def test_weld_files_refused(tmp_path, case, expected):
    (tmp_path / "empty").mkdir()
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "w.csv").write_text("0,1\n1,1\n")
    (tmp_path / "w.csv").write_text("0,1\n1,1\n")
    paths = {
        "empty": [tmp_path / "empty"],
        "missing": [tmp_path / "nope.csv"],
        "twice": [tmp_path / "w.csv", tmp_path / "x"],
    }[case]
    with pytest.raises(ParameterError, match=expected):
        weld_files(paths)


def test_the_example_traverses_read(tmp_path):
    """The three synthetic traverses under studies/welds/ are what the README says: 2 mm spacing over +-100 mm,
    weld_C with its geometry."""
    from diffwear_ti.physics.profiles import read_profile_points

    folder = Path(__file__).resolve().parents[1] / "studies" / "welds"
    welds = weld_files([folder])
    assert [w.name for w in welds] == ["weld_A", "weld_B", "weld_C"]
    assert [w.geometry_csv is not None for w in welds] == [False, False, True]
    x, hv = read_profile_points(welds[1].hardness_csv, column_scale=1.0)
    assert x[0] == pytest.approx(-0.1) and x[-1] == pytest.approx(0.1) and np.allclose(np.diff(x), 0.002)
    assert 150 < hv.min() < hv.max() < 400


@pytest.mark.parametrize(
    "text, named",
    [
        (None, "cannot be read"),
        ("a,b\n1,2\n", "not an envelope.csv"),
        (
            "magnitude_hv,max_variation_length_mm,statistic,monotone,passing_intervals_mm\nx,40,mean,yes,10-40\n",
            "line 2",
        ),
        (
            "magnitude_hv,max_variation_length_mm,statistic,monotone,passing_intervals_mm\n160,40,mean,no,10-40-50\n",
            "line 2",
        ),
    ],
)
def test_a_bad_envelope_is_refused_before_the_run(tmp_path, capsys, text, named):
    envelope = tmp_path / "envelope.csv"
    if text is not None:
        envelope.write_text(text)
    cfg = tmp_path / "traffic.toml"
    cfg.write_text(toml_text({k: v for k, v in short_life_data().items() if k != "variant"}))
    out = tmp_path / "out"
    weld = Path(__file__).resolve().parents[1] / "studies" / "welds" / "weld_A.csv"
    assert main(["assess", str(cfg), str(weld), "--out", str(out), "--envelope", str(envelope)]) == 2
    err = capsys.readouterr().err
    assert "--envelope" in err and named in err and "Traceback" not in err and not out.exists()


def test_a_measured_profile_without_its_traverse_is_refused(tmp_path):
    """The audit's case: weldC_geometry.csv beside weld_C.csv was skipped, and weld_C ran flat with exit 0."""
    welds = Path(__file__).resolve().parents[1] / "studies" / "welds"
    folder = tmp_path / "welds"
    folder.mkdir()
    for name in ("weld_A.csv", "weld_C.csv"):
        (folder / name).write_bytes((welds / name).read_bytes())
    (folder / "weldC_geometry.csv").write_bytes((welds / "weld_C_geometry.csv").read_bytes())
    with pytest.raises(ParameterError, match="weldC_geometry.csv is a weld's measured profile, but no traverse"):
        weld_files([folder])
    (folder / "weldC_geometry.csv").rename(folder / "weld_C_geometry.csv")
    found = {w.name: w.geometry_csv for w in weld_files([folder])}
    assert found == {"weld_A": None, "weld_C": (folder / "weld_C_geometry.csv").resolve()}
