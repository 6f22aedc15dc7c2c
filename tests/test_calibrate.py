"""Calibration from measured profiles, proved on synthetic surveys: the engine at known parameters (a wear
coefficient scale of 2.7, a hardness exponent of 0.5), three welds measured at 10, 20 and 30 MGT with 3 um of
Gaussian noise. The fit finds the truth to 1e-6 without noise; over 20 noise seeds its 95 % interval covers
the truth 16 to 20 times (all 21 fits batched in the same kernel launches); a parameter the profiles do not
depend on, or only together with another, is reported as not identified; the standard error does not depend on
the bounds; a fit that ends at a bound says so; profiles shorter than the section are fitted over their span;
heights in another unit than their header fail clearly; bad measurements are refused before anything runs
(tests/test_calibrate_faults.py: the faults refused before anything runs, and the fuzz)."""

import collections
import csv
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import tomllib

from diffwear_ti.answers import calibrate as cal
from diffwear_ti.answers import least_squares
from diffwear_ti.answers.measurements import MeasuredWeld
from diffwear_ti.answers.synthetic import synthetic_measurements
from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.calibration import read_calibration
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.physics import profile_files
from diffwear_ti.physics.profiles import weld_repair_hardness

TRUTH = {"wear.coefficient_scale": 2.7, "wear.hardness_exponent": 0.5}
SURVEY_MGT = (10.0, 20.0, 30.0)
NOISE_M = 3e-6
SEEDS = 20


def short_data():
    """The paper's track under its passenger loco alone, a 0.3 m section on a 0.5 mm grid, 1 m of run-in, 10 MGT
    wear steps: a fast engine (the synthetic truth is made by the same)."""
    data = default_study_data()
    data.pop("variant")
    data["section"] = {"length_m": 0.3, "weld_position_m": 0.15}
    data["vehicle"] = [dict(data["vehicle"][0], tonnage_share=1.0)]
    data["numerics"] = {"wear_step_mgt": 10.0, "run_in_length_m": 1.0, "grid_spacing_m": 5e-4}
    data["calibrate"] = {"parameters": {"wear.coefficient_scale": [0.1, 10.0], "wear.hardness_exponent": [0.0, 2.0]}}
    return data


def write_traverses(folder):
    x = np.arange(-0.15, 0.15 + 1e-9, 0.001)
    welds = []
    for name, lam, delta in (("w1", 0.03, 60.0), ("w2", 0.05, 80.0), ("w3", 0.07, 40.0)):
        h = weld_repair_hardness(x, 274.0, lam, delta, 0.0, 0.025)
        (folder / f"{name}.csv").write_text(
            "position_mm,hardness_hv\n" + "\n".join(f"{1e3 * a:g},{b:.4f}" for a, b in zip(x, h)) + "\n"
        )
        welds.append(MeasuredWeld(name, folder / f"{name}.csv", None, ()))
    return welds


@pytest.fixture(scope="module")
def survey(taichi_cpu, tmp_path_factory):
    """(config data, its options and parameters, the noise-free measured welds, their folder)."""
    folder = tmp_path_factory.mktemp("survey")
    data, options, parameters = read_calibration(short_data())
    welds = synthetic_measurements(data, write_traverses(folder), TRUTH, SURVEY_MGT, 0.0, 0, folder)
    return data, options, parameters, welds, folder


def noisy(welds, seed):
    rng = np.random.default_rng(seed)
    return [
        dataclasses.replace(
            w,
            profiles=tuple(
                dataclasses.replace(p, height_m=p.height_m + rng.normal(0.0, NOISE_M, p.height_m.size))
                for p in w.profiles
            ),
        )
        for w in welds
    ]


@pytest.fixture(scope="module")
def fits(survey):
    """The noise-free fit and the 20 noisy ones, batched: 21 problems x 3 welds x 3 parameter sets a round."""
    data, options, parameters, welds, _ = survey
    problems = [welds] + [noisy(welds, seed) for seed in range(SEEDS)]
    base = cal.calibration_base(data, welds)
    start = least_squares.start_point(parameters, cal.config_values(cal.Config.from_dict(base), parameters))
    states = least_squares.fit_all(
        parameters, cal.simulator(base, problems, parameters), [start] * len(problems), options
    )
    return [cal.finished_fit(parameters, s, p) for s, p in zip(states, problems)]


def test_without_noise_the_truth_to_1e_6(fits):
    exact = fits[0]
    assert exact.converged
    for e in exact.estimates:
        assert e.value == pytest.approx(TRUTH[e.key], rel=1e-6) and e.identifiable
    assert exact.residual_rms_m < 1e-9


def test_the_95_percent_interval_covers_the_truth_16_to_20_times_in_20(fits):
    """With the noise the fit was made for (iid, 3 um), the linearised interval is honest: binomial(20, 0.95)
    gives 16..20 covered with probability 0.997. The residual rms is the noise's."""
    for key, truth in TRUTH.items():
        covered = sum(
            next(e for e in f.estimates if e.key == key).lower_95
            <= truth
            <= next(e for e in f.estimates if e.key == key).upper_95
            for f in fits[1:]
        )
        assert 16 <= covered <= 20, (key, covered)
    assert all(abs(f.residual_rms_m - NOISE_M) < 0.1 * NOISE_M for f in fits[1:])
    assert all(f.converged for f in fits)


def test_a_parameter_the_profiles_do_not_depend_on_is_not_identified(survey):
    """Archard's catastrophic coefficient K4 acts only where the pressure exceeds 0.8 H (wear.pressure_hardness_limit):
    under these wheels it nowhere does, the profiles do not change with it (its Jacobian column is exactly zero), and
    it is reported as not identified, not as a number."""
    data, options, _, welds, _ = survey
    data = {
        **data,
        "calibrate": {"parameters": {"wear.coefficient_scale": [0.1, 10.0], "wear.k_catastrophic": [0.01, 0.05]}},
    }
    data, options, parameters = read_calibration(data)
    base = cal.calibration_base(data, welds)
    evaluate = cal.simulator(base, [welds], parameters)
    u = np.array([(2.7 - 0.1) / 9.9, 0.5])
    rows = least_squares.perturbed(u, least_squares.steps_in_u(parameters, u, options.step_fraction))
    misfits = evaluate([(0, least_squares.to_values(parameters, r)) for r in rows])
    assert np.array_equal(misfits[2], misfits[0])  # the factor changed, nothing else did
    residual, jacobian = least_squares.full_misfit(parameters, misfits, rows, misfits[0].size)
    state = least_squares.FitState(u=u, residual=residual + 1e-6, jacobian=jacobian)
    found, _ = least_squares.estimates(parameters, state, misfits[0].size)
    assert found[0].identifiable and not found[1].identifiable
    assert np.isnan(found[1].standard_error) and "do not depend" in found[1].note


def test_a_parameter_the_welds_model_does_not_read_is_refused_before_the_fit(survey):
    """The weld metal's wear factor acts only inside a weld_repair hardness model's repair, and measured traverses
    have none: the fit is refused before its first round, naming the parameter (it ran, and reported it as not
    identified after a round)."""
    data, _, _, welds, _ = survey
    data = {**data, "calibrate": {"parameters": {"variant.weld_wear_factor": [0.5, 2.0]}}}
    data, _, parameters = read_calibration(data)
    base = cal.calibration_base(data, welds)
    with pytest.raises(ParameterError, match="do not depend on it") as refusal:
        cal.check_parameters_read(base, welds, parameters)
    assert refusal.value.key == "calibrate.parameters.variant.weld_wear_factor"
    assert "variant[0].hardness_model = 'csv'" in refusal.value.reason
    at_default, _, parameters = read_calibration(
        {**data, "calibrate": {"parameters": {"variant.weld_wear_factor": [1.0, 2.0]}}}
    )
    with pytest.raises(ParameterError, match="do not depend on it"):  # a bound at the default is checked inside
        cal.check_parameters_read(cal.calibration_base(at_default, welds), welds, parameters)
    base["vehicle"][0]["creepage"] = 0.002  # the base's own slip is named as such, not blamed on the parameter
    parameters = read_calibration({**data, "calibrate": {"parameters": {"wear.coefficient_scale": [0.1, 10.0]}}})[2]
    with pytest.raises(ParameterError) as refusal:
        cal.check_parameters_read(base, welds, parameters)
    assert refusal.value.key == "vehicle[0].creepage"


def test_the_command_writes_what_it_found(run_cli, survey, tmp_path, capsys):
    """diffwear calibrate on the noisy survey of seed 0 written as files: calibration.csv holds each estimate
    with its interval (covering the truth here), calibration.toml is the config at those values with the welds
    as its variants, and the figure is there."""
    _data, _, _, welds, _folder = survey
    measured = tmp_path / "measured"
    measured.mkdir()
    for w in welds:
        (measured / w.hardness_csv.name).write_text(w.hardness_csv.read_text())
    data_file = tmp_path / "calibrate.toml"
    data_file.write_text(toml_text(short_data()))
    traverses = [MeasuredWeld(w.name, measured / w.hardness_csv.name, None, ()) for w in welds]
    synthetic_measurements(read_calibration(short_data())[0], traverses, TRUTH, SURVEY_MGT, NOISE_M, 0, measured)
    out = tmp_path / "out"
    assert run_cli("calibrate", data_file, measured, "--out", out) == 0
    err = capsys.readouterr().err
    with open(out / "calibration.csv", newline="") as fh:
        rows = {r["parameter"]: r for r in csv.DictReader(fh)}
    assert set(rows) == set(TRUTH)
    written = tomllib.loads((out / "calibration.toml").read_text())
    assert [v["name"] for v in written["variant"]] == ["w1", "w2", "w3"]
    for key, row in rows.items():
        assert float(row["lower_95"]) <= TRUTH[key] <= float(row["upper_95"]) and row["identifiable"] == "yes"
        assert written["wear"][key.split(".")[1]] == pytest.approx(float(row["estimate"]), rel=1e-8)
        assert f"  {key} = " in err
        assert abs(float(row[f"correlation__{key}"]) - 1.0) < 1e-9
    assert float(rows["wear.coefficient_scale"]["residual_rms_um"]) == pytest.approx(1e6 * NOISE_M, rel=0.1)
    assert int(rows["wear.coefficient_scale"]["points"]) == 3 * len(SURVEY_MGT) * 301
    assert (out / "calibration.png").is_file() and (out / "result.npz").is_file()


def measured_folder(tmp_path, survey, drop=(), edit=None):
    """A copy of the noise-free survey's files (less ``drop``; ``edit(name, text)`` may change a file's text)."""
    _, _, _, _welds, folder = survey
    out = tmp_path / "measured"
    out.mkdir()
    for path in sorted(folder.glob("*.csv")):
        if path.name in drop:
            continue
        text = path.read_text()
        (out / path.name).write_text(edit(path.name, text) if edit else text)
    config = tmp_path / "calibrate.toml"
    config.write_text(toml_text(short_data()))
    return config, out


def scaled_heights(factor):
    def edit(name, text):
        if "_mgt_" not in name or not name.startswith("w2"):
            return text
        lines = text.splitlines()
        rows = [line.split(",") for line in lines[2:]]
        return "\n".join(lines[:2] + [f"{x},{float(z) * factor!r}" for x, z in rows]) + "\n"

    return edit


def beyond_the_section(name, text):
    """w1's 20 MGT profile moved 400 mm on: it lies beyond the wear section's end (150 mm from the weld)."""
    if name != "w1_mgt_20.csv":
        return text
    lines = text.splitlines()
    return "\n".join(lines[:2] + [f"{float(x) + 400.0:g},{z}" for x, z in (r.split(",") for r in lines[2:])]) + "\n"


@pytest.mark.parametrize(
    "drop, edit, named",
    [
        (("w1_mgt_20.csv", "w1_mgt_30.csv"), None, "needs profiles at two or more MGT"),
        (("w3.csv",), None, "hardness traverse w3.csv is missing"),
        ((), beyond_the_section, "0 point(s) within the wear section"),
        ((), scaled_heights(1e-3), "heights in m or um where mm were meant"),  # heights in m
        ((), scaled_heights(1e3), "heights in m or um where mm were meant"),  # heights in um
    ],
)
def test_bad_measurements_are_refused_before_anything_runs(survey, tmp_path, capsys, drop, edit, named):
    config, folder = measured_folder(tmp_path, survey, drop, edit)
    out = tmp_path / "out"
    assert main(["calibrate", str(config), str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert named in err and "MEASUREMENTS" in err and "Traceback" not in err and not out.exists()


def test_an_mgt_given_twice_and_a_traverse_the_profile_misses(survey, tmp_path, capsys):
    config, folder = measured_folder(tmp_path, survey)
    (folder / "w1_mgt_10.0.csv").write_text((folder / "w1_mgt_10.csv").read_text())
    out = tmp_path / "out"
    assert main(["calibrate", str(config), str(folder), "--out", str(out)]) == 2
    assert "must increase from above 0, each once" in capsys.readouterr().err
    (folder / "w1_mgt_10.0.csv").unlink()
    far = "position_mm,hardness_hv\n" + "\n".join(f"{x},{274.0 + (x % 3)}" for x in range(400, 600, 2)) + "\n"
    (folder / "w2.csv").write_text(far)
    assert main(["calibrate", str(config), str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "misses the hardness traverse w2.csv" in err and not out.exists()


@pytest.mark.parametrize(
    "table, named",
    [
        ({}, "names no parameter"),
        ({"parameters": {"wear.coefficient_scale": [2.0, 1.0]}}, "lower bound"),
        ({"parameters": {"wear.coefficient_scale": [0.1]}}, "needs bounds"),
        ({"parameters": {"bogus": [0.1, 1.0]}}, "keys look like"),
        (
            {"parameters": {"wear.coefficient_scale": {"bounds": [0.1, 10.0], "median": -1.0, "sigma_log": 1.0}}},
            "positive median",
        ),
        ({"parameters": {"wear.coefficient_scale": [0.1, 10.0]}, "max_iterations": 0}, "calibrate.max_iterations"),
    ],
)
def test_a_bad_calibrate_table_is_refused(survey, tmp_path, capsys, table, named):
    config, folder = measured_folder(tmp_path, survey)
    config.write_text(toml_text({**short_data(), "calibrate": table}))
    out = tmp_path / "out"
    assert main(["calibrate", str(config), str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err and not out.exists()


def test_the_worked_example_is_a_valid_calibration():
    """studies/calibrate: its config and measurements pass every check of the command (the fit itself is the
    study's, about a minute: docs/workflows.md gives what it prints)."""
    from diffwear_ti.answers.measurements import check_measurements, measured_welds
    from diffwear_ti.config.study_config import Config, read_toml

    here = Path(__file__).resolve().parents[1] / "studies" / "calibrate"
    data, _, parameters = read_calibration(read_toml(here / "calibrate.toml"))
    assert [p.key for p in parameters] == list(TRUTH)
    welds = measured_welds([here / "measurements"])
    assert [w.name for w in welds] == ["weld_A", "weld_B", "weld_C"]
    assert all([p.mgt for p in w.profiles] == list(SURVEY_MGT) for w in welds)
    assert welds[2].geometry_csv is not None and welds[0].geometry_csv is None
    check_measurements(welds, Config.from_dict(cal.calibration_base(data, welds)))


def test_a_prior_pulls_the_estimate_and_is_named_where_it_dominates(survey):
    """A log-normal prior far narrower than the data (median 2.0, sigma_log 0.001, where the truth is 2.7) holds
    the estimate near its median, its standard error the prior's (median x sigma_log), and the note says the
    interval is mostly the prior's; the free exponent absorbs what it can."""
    data, options, _, welds, _ = survey
    data = {
        **data,
        "calibrate": {
            "parameters": {
                "wear.coefficient_scale": {
                    "bounds": [0.1, 10.0],
                    "prior": "lognormal",
                    "median": 2.0,
                    "sigma_log": 0.001,
                },
                "wear.hardness_exponent": [0.0, 2.0],
            }
        },
    }
    data, options, parameters = read_calibration(data)
    base = cal.calibration_base(data, welds)
    start = least_squares.start_point(parameters, cal.config_values(cal.Config.from_dict(base), parameters))
    state = least_squares.fit_all(parameters, cal.simulator(base, [welds], parameters), [start], options)[0]
    fit = cal.finished_fit(parameters, state, welds)
    scale = fit.estimates[0]
    assert 2.0 < scale.value < 2.05  # the data pull it a little towards the truth, 2.7
    assert scale.standard_error == pytest.approx(0.002, rel=0.1) and "mostly its prior's" in scale.note
    assert fit.points == 3 * len(SURVEY_MGT) * 301  # the prior's term is not a point


def test_parameters_the_profiles_cannot_tell_apart_are_not_identified(survey, tmp_path, capsys):
    """wear.coefficient_scale and wear.k_mild scale the same wear wherever the contact is mild: their Jacobian
    columns are parallel. Both are reported as not identifiable, with no standard error and a correlation of
    +-1 (6ff195d: +-3.4e-10, identifiable = yes, and run --calibration then died in a LinAlgError); the
    calibration.csv written says so, and run --calibration refuses it in one line."""
    from diffwear_ti.report.calibration import write_calibration_csv

    data, options, _, welds, _ = survey
    data = {**data, "calibrate": {"parameters": {"wear.coefficient_scale": [0.1, 10.0], "wear.k_mild": [1e-5, 1e-3]}}}
    data, options, parameters = read_calibration(data)
    base = cal.calibration_base(data, welds)
    problem = noisy(welds, 0)
    u = np.array([(2.7 - 0.1) / 9.9, (1e-4 - 1e-5) / (1e-3 - 1e-5)])
    rows = least_squares.perturbed(u, least_squares.steps_in_u(parameters, u, options.step_fraction))
    misfits = cal.simulator(base, [problem], parameters)([(0, least_squares.to_values(parameters, r)) for r in rows])
    residual, jacobian = least_squares.full_misfit(parameters, misfits, rows, misfits[0].size)
    state = least_squares.FitState(u=u, residual=residual, jacobian=jacobian, iterations=1, converged=True)
    fit = cal.finished_fit(parameters, state, problem)
    assert not any(e.identifiable for e in fit.estimates)
    assert all(np.isnan(e.standard_error) and "only together with" in e.note for e in fit.estimates)
    assert abs(fit.correlation[0, 1]) > least_squares.IDENTIFIED_CORRELATION
    path = write_calibration_csv(tmp_path / "calibration.csv", fit, parameters)
    with open(path, newline="") as fh:
        written = list(csv.DictReader(fh))
    assert [r["identifiable"] for r in written] == ["no", "no"]
    assert [r["standard_error"] for r in written] == ["", ""] and "wear.k_mild" in written[0]["note"]
    config = tmp_path / "run.toml"
    config.write_text(toml_text(short_data()))
    assert main(["run", str(config), "--out", str(tmp_path / "out"), "--calibration", str(path)]) == 2
    err = capsys.readouterr().err
    assert "was not identified" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_the_standard_error_does_not_depend_on_the_bounds(survey):
    """At the same values, bounds of [0.1, 10] and [0.1, 1e6] on the coefficient scale give the same standard
    errors: the Jacobian's step is a fraction of the value (6ff195d's, a fraction of the bounds' width, gave
    +-0.065 and +-0.21)."""
    data, options, _, welds, _ = survey
    problem = noisy(welds, 0)
    found = []
    for upper in (10.0, 1e6):
        table = {"parameters": {"wear.coefficient_scale": [0.1, upper], "wear.hardness_exponent": [0.0, 2.0]}}
        fitted_data, options, parameters = read_calibration({**data, "calibrate": table})
        base = cal.calibration_base(fitted_data, welds)
        u = np.array([(2.7 - 0.1) / (upper - 0.1), 0.25])
        rows = least_squares.perturbed(u, least_squares.steps_in_u(parameters, u, options.step_fraction))
        misfits = cal.simulator(base, [problem], parameters)(
            [(0, least_squares.to_values(parameters, r)) for r in rows]
        )
        residual, jacobian = least_squares.full_misfit(parameters, misfits, rows, misfits[0].size)
        estimates, _ = least_squares.estimates(
            parameters, least_squares.FitState(u=u, residual=residual, jacobian=jacobian), misfits[0].size
        )
        found.append([e.standard_error for e in estimates])
    assert np.allclose(found[0], found[1], rtol=1e-6), found
    assert 0.005 < found[0][0] < 0.05  # the noisy survey's own: about 0.019 at its optimum


def survey_copy(survey, folder, welds=("w1", "w2", "w3"), half_span_mm=None, factor=1.0, noise_m=NOISE_M):
    """The noise-free survey's files for ``welds`` with Gaussian noise (seeded), the profiles cut to
    +-half_span_mm and their heights times ``factor``."""
    *_, source = survey
    folder.mkdir()
    rng = np.random.default_rng(1)
    for path in sorted(source.glob("*.csv")):
        if path.stem.split("_")[0] not in welds:
            continue
        text = path.read_text()
        if "_mgt_" in path.name:
            lines = text.splitlines()
            rows = [(float(x), float(z)) for x, z in (r.split(",") for r in lines[2:])]
            kept = [(x, z) for x, z in rows if half_span_mm is None or abs(x) <= half_span_mm]
            noise = rng.normal(0.0, 1e3 * noise_m, len(kept))
            text = "\n".join(lines[:2] + [f"{x:g},{factor * (z + e):.9g}" for (x, z), e in zip(kept, noise)]) + "\n"
        (folder / path.name).write_text(text)
    return folder


@pytest.fixture(scope="module")
def bounded_short_fit(run_cli, survey, tmp_path_factory):
    """diffwear calibrate of the coefficient scale alone within [0.1, 2.0] (the truth, 2.7, beyond) on +-50 mm
    profiles of weld w1 of the noisy survey: (exit status, stderr, the output folder)."""
    tmp = tmp_path_factory.mktemp("bounded")
    folder = survey_copy(survey, tmp / "measured", welds=("w1",), half_span_mm=50.0)
    config = tmp / "calibrate.toml"
    config.write_text(toml_text({**short_data(), "calibrate": {"parameters": {"wear.coefficient_scale": [0.1, 2.0]}}}))
    out = tmp / "out"
    import contextlib
    import io

    err, reads = io.StringIO(), collections.Counter()
    read = profile_files.file_bytes
    with contextlib.redirect_stderr(err), pytest.MonkeyPatch.context() as patch:
        patch.setattr(profile_files, "file_bytes", lambda path: reads.update([Path(path).name]) or read(path))
        status = run_cli("calibrate", config, folder, "--out", out)
    return status, err.getvalue(), out, reads


def test_a_calibration_reads_each_traverse_and_profile_once(bounded_short_fit):
    """The fit runs the weld at every evaluation (its trial values and their steps), checked and run each time:
    its traverse is read from the file once for the whole command, as are its measured profiles."""
    *_, reads = bounded_short_fit
    assert set(reads) == {"w1.csv", "w1_mgt_10.csv", "w1_mgt_20.csv", "w1_mgt_30.csv"}
    assert dict(reads) == dict.fromkeys(reads, 1)


def test_the_calibration_manifest_lists_what_it_wrote(bounded_short_fit):
    """written_files.txt names every file the calibration wrote (what --overwrite removes), config.toml and
    result.npz too, and nothing else."""
    *_, out, _ = bounded_short_fit
    assert set((out / "written_files.txt").read_text().split()) == {p.name for p in out.iterdir()}


def test_a_fit_that_ends_at_a_bound_says_so(bounded_short_fit):
    """calibration.csv's at_bound is 'upper' with the bound as its value, the terminal says so in capitals, and
    calibration.toml's head says the value is a bound, not a fitted value (6ff195d: a note after the interval's,
    nothing in the toml)."""
    status, err, out, _ = bounded_short_fit
    assert status == 0, err
    with open(out / "calibration.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["at_bound"] == "upper" and float(row["estimate"]) == pytest.approx(2.0, rel=1e-12)
    assert "not a fitted value" in row["note"]
    assert "wear.coefficient_scale ENDED AT ITS UPPER BOUND (2)" in err
    text = (out / "calibration.toml").read_text()
    assert "# wear.coefficient_scale = 2 is its upper bound, not a fitted value" in text
    assert tomllib.loads(text)["wear"]["coefficient_scale"] == pytest.approx(2.0, rel=1e-12)


def test_profiles_shorter_than_the_section_are_fitted_over_their_span(bounded_short_fit):
    """+-50 mm profiles on the 300 mm section (6ff195d refused them): calibration_profiles.csv gives each one's
    span, points and coverage (a third), its residual and its own scatter (the survey's 3 um noise), and the
    fit's points are the profiles' 101 each."""
    status, err, out, _ = bounded_short_fit
    assert status == 0, err
    with open(out / "calibration_profiles.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["weld"], float(r["mgt"])) for r in rows] == [("w1", t) for t in SURVEY_MGT]
    for r in rows:
        assert (float(r["from_mm"]), float(r["to_mm"]), int(r["points"])) == (-50.0, 50.0, 101)
        assert float(r["coverage"]) == pytest.approx(100.0 / 300.0, rel=1e-3)
        assert float(r["scatter_um"]) == pytest.approx(1e6 * NOISE_M, rel=0.35)
        assert float(r["residual_rms_um"]) >= 0.9 * float(r["scatter_um"]) and r["file"].startswith(r["weld"])
    with open(out / "calibration.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert int(row["points"]) == 3 * 101
    assert "3 profile(s) shorter than the wear section, fitted over the span they cover (coverage 33%" in err
    outputs = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    row = next(line for line in outputs.splitlines() if line.startswith("| `calibration_profiles.csv` |"))
    assert re.findall(r"`([a-z_0-9]+)`", row.split("|")[2]) == list(rows[0])  # the docs name every column


def test_heights_in_another_unit_than_their_header_fail_clearly(run_cli, survey, tmp_path, capsys):
    """One weld's profiles 100x too high (um read as height_mm would be 1000x; 100x stays within the 5 mm a
    rail's profile may vary by, as the issue's 1.7 mm rms did): the fit runs to its bound and the relief the
    model gives there is still 1/30 of the measured. Exit 2, one line naming the file and the ratio, nothing
    written (6ff195d: exit 0 with the bound as the estimate)."""
    folder = survey_copy(survey, tmp_path / "measured", welds=("w1",), factor=100.0)
    config = tmp_path / "calibrate.toml"
    config.write_text(toml_text({**short_data(), "calibrate": {"parameters": {"wear.coefficient_scale": [0.1, 10.0]}}}))
    out = tmp_path / "out"
    assert run_cli("calibrate", config, folder, "--out", out) == 2
    err = capsys.readouterr().err
    error = [line for line in err.splitlines() if line.startswith("diffwear: error: ")]
    assert len(error) == 1 and "w1_mgt_10.csv" in error[0] and "the fitted model's" in error[0], err
    assert "at its upper bound" in error[0] and "Traceback" not in err
    assert not (out / "calibration.csv").exists() and not (out / "calibration.toml").exists()
