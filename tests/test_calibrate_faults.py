"""diffwear calibrate's faults: what it must refuse before anything runs (keys no fit can move, a sweep it would
ignore, measurement names that do not parse, an MGT too large for a run), what ``--calibration`` must refuse (a
parameter twice, a correlation of +-1, keys no calibration fits), and the figure's drawing; and the fuzz of the
calibrate command's inputs. None of these runs a kernel: the measurements are written by hand."""

import csv
import math

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from test_calibrate import short_data, write_traverses
from test_fuzz_commands import FUZZ, assert_refused, no_start, outcome  # noqa: F401  # no_start: a fixture

from diffwear_ti.answers.calibrate import CALIBRATION_COLUMNS, correlation_column
from diffwear_ti.config.study_config import toml_text

pytestmark = pytest.mark.usefixtures("no_start")
"""Where a command passes every check it raises test_fuzz_commands.Started instead of starting Taichi."""
MGT = (10.0, 20.0)


def profile_text(mgt, half_span_mm=150.0, spacing_mm=1.0):
    """A plausible measured profile: a 20 um x MGT/10 dip at the weld on a slope, positions mm from the weld."""
    x = np.arange(-half_span_mm, half_span_mm + 1e-9, spacing_mm)
    z = -0.02 * mgt / 10.0 * np.exp(-((x / 30.0) ** 2)) + 1e-4 * x
    return "position_mm,height_mm\n" + "\n".join(f"{a:g},{b:.6f}" for a, b in zip(x, z)) + "\n"


def measurements(folder, names=None):
    """Three welds' traverses (tests/test_calibrate.py's) and each weld's profiles at MGT, or the ``names``
    given ({file name: text}) instead of the profiles."""
    folder.mkdir(exist_ok=True)
    welds = write_traverses(folder)
    if names is None:
        names = {f"{w.name}_mgt_{t:g}.csv": profile_text(t) for w in welds for t in MGT}
    for name, text in names.items():
        (folder / name).write_text(text)
    return folder


def calibrate_config(tmp_path, parameters=None, **tables):
    data = short_data()
    if parameters is not None:
        data["calibrate"] = {"parameters": parameters}
    data.update(tables)
    path = tmp_path / "calibrate.toml"
    path.write_text(toml_text(data))
    return path


def refused(capsys, args, names):
    status, err = outcome(capsys, args)
    assert_refused(status, err, names)
    return err


@pytest.mark.parametrize(
    "key, named",
    [
        ("numerics.grid_spacing_m", "sets the grid or the run"),
        ("numerics.wear_step_mgt", "sets the grid or the run"),
        ("study.total_mgt", "sets the grid or the run"),
        ("section.length_m", "sets the grid or the run"),
        ("traffic.seed", "is an integer key"),
        ("numerics.model_bays", "sets the grid or the run"),
        ("traffic.samples_per_vehicle", "is an integer key"),
        ("wear.law", "is a text or a choice key"),
        ("wear.bogus", "unknown key of [wear]"),
        ("vehicle[5].speed_km_h", "there is no vehicle[5]"),
    ],
)
def test_keys_no_fit_can_move_are_refused_before_anything_is_written(tmp_path, capsys, key, named):
    """A fit moves its keys by fractions of their value on the grid and to the MGT the measurements fix: the grid's,
    the run's and integer or text keys are refused, naming the key, before the folder is made (on 6ff195d they
    reached the engine or Taichi with a traceback)."""
    config = calibrate_config(tmp_path, {"wear.coefficient_scale": [0.1, 10.0], key: [1.0, 2.0]})
    out = tmp_path / "out"
    err = refused(capsys, ["calibrate", config, measurements(tmp_path / "m"), "--out", out], [key])
    assert named in err and not out.exists()


@pytest.mark.parametrize("table", ["sweep", "case"])
def test_a_sweep_or_cases_in_a_calibrate_config_are_refused(tmp_path, capsys, table):
    """The measured welds are a calibration's variants: a [sweep] or [[case]] would be dropped unseen."""
    extra = (
        {"sweep": {"contact.friction_coefficient": [0.2, 0.3]}}
        if table == "sweep"
        else {"case": [{"name": "c", "wear.geometric_shift": False}]}
    )
    config = calibrate_config(tmp_path, **extra)
    out = tmp_path / "out"
    err = refused(capsys, ["calibrate", config, measurements(tmp_path / "m"), "--out", out], [table])
    assert "would be ignored" in err and not out.exists()


def test_valid_hand_written_measurements_pass_every_check(tmp_path, capsys):
    """The measurements these tests break are themselves valid: the command gets as far as starting Taichi."""
    status, err = outcome(
        capsys, ["calibrate", calibrate_config(tmp_path), measurements(tmp_path / "m"), "--out", tmp_path / "out"]
    )
    assert status == "started", err


@pytest.mark.parametrize("name", ["w1_mgt_abc.csv", "w1_mgt_-4.csv", "w1_mgt_.csv", "w1_mgt_1e3.csv"])
def test_measurement_names_that_do_not_parse_are_refused_naming_them(tmp_path, capsys, name):
    """On 6ff195d such a file was taken for a weld's traverse and silently left out."""
    folder = measurements(tmp_path / "m")
    (folder / name).write_text(profile_text(30.0))
    out = tmp_path / "out"
    err = refused(capsys, ["calibrate", calibrate_config(tmp_path), folder, "--out", out], [name])
    assert "NAME_mgt_<T>.csv" in err and not out.exists()


def test_too_large_an_mgt_names_the_file(tmp_path, capsys):
    """The last MGT measured is how far the calibration runs: beyond the run's wear steps the message names the
    measurement, not study.total_mgt (which the user never set)."""
    folder = measurements(tmp_path / "m")
    (folder / "w2_mgt_2000000.csv").write_text(profile_text(30.0))
    err = refused(
        capsys, ["calibrate", calibrate_config(tmp_path), folder, "--out", tmp_path / "out"], ["w2_mgt_2000000.csv"]
    )
    assert "MEASUREMENTS" in err and "wear steps" in err


@pytest.mark.parametrize("half_span_mm, accepted", [(50.0, True), (10.0, True), (1.0, False)])
def test_profiles_shorter_than_the_section_are_accepted_where_they_cover_the_weld(
    tmp_path, capsys, half_span_mm, accepted
):
    """A 1 m straightedge or a +-50 mm survey is a profile over part of the 300 mm section: accepted (6ff195d refused
    it); a +-1 mm one holds 3 points, too few for its line."""
    names = {f"{w}_mgt_{t:g}.csv": profile_text(t, half_span_mm) for w in ("w1", "w2", "w3") for t in MGT}
    folder = measurements(tmp_path / "m", names)
    status, err = outcome(capsys, ["calibrate", calibrate_config(tmp_path), folder, "--out", tmp_path / "out"])
    if accepted:
        assert status == "started", err
    else:
        assert_refused(status, err, ["w1_mgt_10.csv"])
        assert "point(s) within the wear section" in err


def test_a_profile_beside_its_traverse_is_refused(tmp_path, capsys):
    """Within the section but wholly beside the weld's traverse (the weld zone), a profile shows none of its wear."""
    names = {
        f"w2_mgt_{t:g}.csv": "position_mm,height_mm\n" + "\n".join(f"{x},{1e-5 * x * x:.6f}" for x in range(150)) + "\n"
        for t in MGT
    }
    folder = measurements(tmp_path / "m", names)
    (folder / "w2.csv").write_text(
        "position_mm,hardness_hv\n" + "\n".join(f"{x},{274.0 + x % 3}" for x in range(-150, -100, 2)) + "\n"
    )
    err = refused(
        capsys, ["calibrate", calibrate_config(tmp_path), folder, "--out", tmp_path / "out"], ["w2_mgt_10.csv"]
    )
    assert "misses the hardness traverse w2.csv" in err


def test_a_folder_with_outputs_asks_for_overwrite_not_resume(tmp_path, capsys):
    """calibrate has no --resume: its message offers what works (6ff195d said 'give --resume')."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "calibration.csv").write_text("x\n")
    args = ["calibrate", calibrate_config(tmp_path), measurements(tmp_path / "m"), "--out", out]
    err = refused(capsys, args, ["--out"])
    assert "--overwrite" in err and "--resume" not in err
    status, err = outcome(capsys, args + ["--overwrite"])
    assert status == "started", err


# ---------------------------------------------------------------- --calibration


def calibration_rows(rows):
    """calibration.csv text of {key: (estimate, standard error, lower, upper)} with the given correlations
    (``rows[key][4]``: {other key: correlation}; 0 where not given, 1 on the diagonal)."""
    keys = list(rows)
    lines = [list(CALIBRATION_COLUMNS) + [correlation_column(k) for k in keys]]
    for key, (value, se, lower, upper, correlated) in rows.items():
        row = {c: "" for c in CALIBRATION_COLUMNS}
        row.update(
            parameter=key,
            estimate=value,
            standard_error=se,
            lower_95=value - 2 * se,
            upper_95=value + 2 * se,
            lower_bound=lower,
            upper_bound=upper,
            prior="none",
            identifiable="yes",
            at_bound="no",
            residual_rms_um=3,
            points=900,
            welds=3,
            profiles=9,
            iterations=5,
            converged="yes",
        )
        lines.append(
            [row[c] for c in CALIBRATION_COLUMNS] + [1.0 if k == key else correlated.get(k, 0.0) for k in keys]
        )
    return "\n".join(",".join(str(c) for c in line) for line in lines) + "\n"


GOOD = {"wear.coefficient_scale": (2.7, 0.01, 0.1, 10.0, {}), "wear.hardness_exponent": (0.5, 0.01, 0.0, 2.0, {})}


@pytest.mark.parametrize(
    "change, named",
    [
        (
            {
                "wear.coefficient_scale": (2.7, 0.01, 0.1, 10.0, {"wear.k_mild": 1.0}),
                "wear.k_mild": (1e-4, 1e-6, 1e-5, 1e-3, {"wear.coefficient_scale": 1.0}),
            },
            "are tied",
        ),
        (
            {
                "wear.coefficient_scale": (2.7, 0.01, 0.1, 10.0, {"wear.k_mild": -1.0}),
                "wear.k_mild": (1e-4, 1e-6, 1e-5, 1e-3, {"wear.coefficient_scale": -1.0}),
            },
            "are tied",
        ),
        ({"wear.bogus": (1.0, 0.1, 0.1, 10.0, {})}, "unknown key of [wear]"),
        ({"wear.law": (1.0, 0.1, 0.1, 10.0, {})}, "is a text or a choice key"),
        ({"traffic.seed": (1.0, 0.1, 0.1, 10.0, {})}, "is an integer key"),
        ({"numerics.grid_spacing_m": (1e-3, 1e-5, 1e-4, 1e-2, {})}, "sets the grid or the run"),
    ],
)
def test_a_calibration_no_draw_can_honour_is_one_line(tmp_path, capsys, change, named):
    """run --calibration with parameters tied by +-1 (6ff195d: LinAlgError from the Cholesky factor), or keys no
    calibration fits (a traceback from the sweep, or a string key set to a number): exit 2, one line."""
    path = tmp_path / "calibration.csv"
    path.write_text(calibration_rows(change))
    err = refused(
        capsys, ["run", calibrate_config(tmp_path), "--out", tmp_path / "out", "--calibration", path], ["--calibration"]
    )
    assert named in err


def test_a_parameter_given_twice_is_refused(tmp_path, capsys):
    path = tmp_path / "calibration.csv"
    text = calibration_rows(GOOD)
    lines = text.splitlines()
    path.write_text("\n".join(lines + [lines[1]]) + "\n")
    err = refused(
        capsys, ["run", calibrate_config(tmp_path), "--out", tmp_path / "out", "--calibration", path], ["--calibration"]
    )
    assert "given twice" in err and "line 4" in err


def test_a_good_calibration_is_drawn_and_one_at_a_bound_is_refused(tmp_path, capsys):
    """The hand-written posterior these tests break is itself valid (its draws reach the run); the same with
    at_bound 'upper' is refused: the value is a bound, not an estimate to draw around."""
    path = tmp_path / "calibration.csv"
    path.write_text(calibration_rows(GOOD))
    args = ["run", calibrate_config(tmp_path), "--out", tmp_path / "out", "--calibration", path]
    status, err = outcome(capsys, args)
    assert status == "started", err
    rows = list(csv.reader(path.read_text().splitlines()))
    rows[1][CALIBRATION_COLUMNS.index("at_bound")] = "upper"
    path.write_text("\n".join(",".join(r) for r in rows) + "\n")
    err = refused(capsys, args, ["--calibration"])
    assert "ended at its upper bound" in err


def test_draws_with_a_zero_standard_error_keep_the_value():
    """A parameter known exactly (standard error 0) is drawn at its estimate; the others spread (the Cholesky
    factor of the covariance itself failed on a zero variance)."""
    from diffwear_ti.answers.posterior import Posterior

    covariance = np.diag([0.0, 0.01**2])
    posterior = Posterior(
        ("a.b", "c.d"), np.array([1.0, 2.0]), covariance, np.array([0.0, 0.0]), np.array([5.0, 5.0]), "test"
    )
    draws = posterior.draws(50, 0)
    assert all(d["a.b"] == 1.0 for d in draws)
    assert 0.005 < np.std([d["c.d"] for d in draws]) < 0.02


# ---------------------------------------------------------------- the figure


def test_the_figure_draws_the_model_over_the_dots_and_the_residuals_as_dots(tmp_path, monkeypatch):
    """calibration.png: per weld, the measured dots below the fitted lines, the residuals as dots in µm, plain
    axis labels."""
    import dataclasses

    from diffwear_ti.answers.measurements import MeasuredProfile, MeasuredWeld
    from diffwear_ti.report import calibration as report

    drawn = {}
    monkeypatch.setattr(report, "save_figure", lambda fig, out, name: drawn.setdefault("fig", fig) and [])
    x = np.linspace(-0.15, 0.15, 61)
    profiles = tuple(MeasuredProfile(t, tmp_path / f"w_mgt_{t:g}.csv", x, 1e-5 * np.cos(20 * x) * t) for t in MGT)

    @dataclasses.dataclass
    class Fitted:  # a result's fields the figure reads: the model 0.9x the measurement
        mgt = np.array([0.0, 10.0, 20.0])
        x_m = x + 0.15
        profiles_m = np.stack([0.9 * 1e-5 * np.cos(20 * x)[None, :] * t for t in (0.0, 10.0, 20.0)])
        config = short_data_config()

    report.plot_calibration(tmp_path, Fitted(), [MeasuredWeld("w", tmp_path / "w.csv", None, profiles)])
    top, bottom = drawn["fig"].axes[:2]
    dots = [line for line in top.lines if line.get_marker() == "." and len(line.get_xdata())]
    fitted = [line for line in top.lines if line.get_linestyle() == "-" and len(line.get_xdata())]
    assert len(dots) == len(MGT) and fitted and min(f.get_zorder() for f in fitted) > max(d.get_zorder() for d in dots)
    residuals = [line for line in bottom.lines if len(line.get_xdata()) > 2]
    assert len(residuals) == len(MGT) and all(r.get_marker() == "." and r.get_linestyle() == "None" for r in residuals)
    assert "µm" in bottom.get_ylabel() and "um" not in bottom.get_ylabel().replace("µm", "")
    assert np.allclose(
        residuals[1].get_ydata(),
        1e6 * 0.1e-5 * (np.cos(20 * x) * 20 - np.polyval(np.polyfit(x, np.cos(20 * x) * 20, 1), x)),
        atol=1e-6,
    )


def short_data_config():
    from diffwear_ti.config.study_config import Config

    data = short_data()
    data.pop("calibrate")
    return Config.from_dict(data)


# ---------------------------------------------------------------- the fuzz

KEYS = (
    "wear.coefficient_scale",
    "wear.hardness_exponent",
    "wear.k_mild",
    "contact.friction_coefficient",
    "vehicle.speed_km_h",
    "vehicle[0].axle_load_t",
    "numerics.grid_spacing_m",
    "study.total_mgt",
    "traffic.seed",
    "wear.law",
    "wear.geometric_shift",
    "bogus",
    "wear.bogus",
    "rail[0].hardness_hv",
)
"""Keys a calibrate table is fuzzed with: the first two are fitted with any good bounds (both may be 0 to 10), the
next four with some (their own ranges), the rest never."""
NAMES = ("{w}_mgt_{t:g}.csv",) * 20 + ("{w}_mgt_abc.csv", "{w}_mgt_-{t:g}.csv", "{w}_mgt_0.csv")
"""How a profile is named: well, or in a way that is refused (no number, a negative or zero MGT)."""


def combined(outcomes):
    """False where any is refused, True where all are accepted, else None (either)."""
    return False if False in outcomes else True if all(o is True for o in outcomes) else None


@st.composite
def calibrate_table(draw):
    """([calibrate] parameters, expected: True accepted, False refused, None either)."""
    if draw(st.booleans()):
        return {"wear.coefficient_scale": [0.1, 10.0], "wear.hardness_exponent": [0.0, 2.0]}, True
    keys = draw(st.lists(st.sampled_from(KEYS), min_size=0, max_size=3, unique=True))
    table, outcomes = {}, [bool(keys)]
    for key in keys:
        lower = draw(st.sampled_from([0.0, 0.1, 1.0, -1.0, math.inf]))
        upper = draw(st.sampled_from([2.0, 10.0, 0.05, 1e6]))
        table[key] = draw(
            st.sampled_from(
                [
                    [lower, upper],
                    [lower, upper],
                    [lower],
                    "x",
                    {"bounds": [lower, upper], "median": 1.0, "sigma_log": 0.5},
                ]
            )
        )
        spec = table[key]
        bounds = spec["bounds"] if isinstance(spec, dict) else spec
        well_formed = (
            isinstance(bounds, list)
            and len(bounds) == 2
            and math.isfinite(bounds[0])
            and bounds[0] < bounds[1]
            and (not isinstance(spec, dict) or bounds[0] > 0)
        )
        if not well_formed or key in KEYS[6:]:
            outcomes.append(False)
        elif key in KEYS[:2] and bounds[0] >= (0.0 if key == "wear.hardness_exponent" else 0.1) and bounds[1] <= 10:
            outcomes.append(True)
        else:
            outcomes.append(None)
    return table, combined(outcomes)


@st.composite
def measured_files(draw):
    """({file name: text} of three welds' profiles, expected: True accepted, False refused, None either)."""
    names, outcomes = {}, []
    for weld in ("w1", "w2", "w3"):
        count = 0
        for mgt in draw(st.sampled_from([(10.0, 20.0)] * 6 + [(5.0, 20.0, 35.5), (10.0,), ()])):
            pattern = draw(st.sampled_from(NAMES))
            half_span = draw(st.sampled_from([150.0] * 10 + [60.0, 0.5]))
            text = profile_text(mgt, half_span)
            damage = draw(st.sampled_from(["none"] * 40 + ["um", "m", "empty", "header_only"]))
            if damage in ("um", "m"):
                text = text.replace("height_mm", f"height_{damage}")
            elif damage == "empty":
                text = ""
            elif damage == "header_only":
                text = text.splitlines()[0] + "\n"
            names[pattern.format(w=weld, t=mgt)] = text
            count += 1
            outcomes.append(
                False
                if pattern != NAMES[0] or half_span < 1.0 or damage in ("empty", "header_only")
                else True
                if damage == "none"
                else None
            )
        outcomes.append(count != 1)  # a traverse without profiles is no measured weld
    outcomes.append(bool(names))
    return names, combined(outcomes)


def assert_refused_at_last(status, err, names):
    """Exit 2, no traceback, one ``diffwear: error:`` line naming one of ``names``, the last (notes on what the
    readers converted may come before it)."""
    assert status == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("diffwear: error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], err
    assert any(str(name) in errors[0] for name in names), (names, err)


@FUZZ
@given(calibrate_table(), measured_files())
def test_fuzzed_calibrations_are_refused_cleanly_or_accepted(tmp_path_factory, capsys, table, files):
    """At least 200 calibrations: a [calibrate] table of fittable and unfittable keys (the grid's, the run's,
    integers, texts, yes/no, unknown) with good and broken bounds and priors; profiles named well or not (no number,
    a negative or zero MGT), over the section, a part of it or 1 mm, in mm, um or m, empty or a header alone;
    welds with one profile or none. Each is refused with one error line and no traceback, or passes every
    check (where Taichi would start); --out is never created before that."""
    (parameters, table_ok), (names, files_ok) = table, files
    expected = combined([table_ok, files_ok])
    tmp = tmp_path_factory.mktemp("calibrate")
    config = calibrate_config(tmp, parameters)
    out = tmp / "out"
    status, err = outcome(capsys, ["calibrate", config, measurements(tmp / "m", names), "--out", out])
    event(f"expected {expected}, got {status}")
    assert not out.exists()
    if status == "started":
        assert expected is not False, (parameters, sorted(names), err)
    else:
        assert expected is not True, (parameters, sorted(names), err)
        assert_refused_at_last(status, err, ["calibrate", "MEASUREMENTS"])


@pytest.mark.parametrize("input_name", ["calibration.csv", "config.toml"])
def test_an_input_under_an_outputs_name_in_the_folder_is_refused(tmp_path, capsys, input_name):
    """A traverse named calibration.csv (or the config as config.toml) in the --out folder: --overwrite would
    delete it before the fit (6ff195d deleted the measurement; the config's copy then failed with a traceback)."""
    folder = measurements(tmp_path / "m")
    if input_name == "calibration.csv":
        (folder / "calibration.csv").write_text((folder / "w1.csv").read_text())
        for t in MGT:
            (folder / f"calibration_mgt_{t:g}.csv").write_text(profile_text(t))
        config = calibrate_config(tmp_path)
    else:
        config = folder / "config.toml"
        config.write_text(calibrate_config(tmp_path).read_text())
    err = refused(capsys, ["calibrate", config, folder, "--out", folder, "--overwrite"], ["--out"])
    assert f"holds {input_name}, an input of this command" in err and (folder / input_name).is_file()
