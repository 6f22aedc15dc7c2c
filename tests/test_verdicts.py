"""The verdicts an engineer signs off: a weld repair that does not fit on its section is refused, a result that
lacks what its config promises is refused on reading, a runaway shows in every table (and only a runaway before
the answer withholds it), and every position is given from the weld centre."""

import csv
import dataclasses

import numpy as np
import pytest

from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import toml_text


def config_file(tmp_path, data, name="cfg.toml"):
    path = tmp_path / name
    path.write_text(toml_text(data))
    return path


def refused(capsys, args, *named):
    status = main(args)
    err = capsys.readouterr().err
    assert status == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for text in named:
        assert text in err, err
    return err


# ---------------------------------------------------------------- a weld repair that does not fit


@pytest.mark.parametrize(
    "section, variant, numbers",
    [
        ({"length_m": 1.0, "weld_position_m": 0.5}, {"variation_length_m": 5.0}, ("5015 mm", "500 mm")),
        # lambda is far shorter than the section, but the repair sits 0.2 m from the start: 15 + 190 mm > 200 mm
        ({"length_m": 1.0, "weld_position_m": 0.2}, {"variation_length_m": 0.19}, ("205 mm", "200 mm")),
    ],
)
def test_a_weld_repair_beyond_the_section_ends_is_refused_by_run(
    short_study, tmp_path, capsys, section, variant, numbers
):
    data = short_study(1.0)
    data["section"].update(section)
    data["variant"][0].update(variant)
    out = tmp_path / "out"
    err = refused(
        capsys,
        ["run", str(config_file(tmp_path, data)), "--out", str(out)],
        "variant[0].variation_length_m",
        "repair_length_m / 2 + lambda",
        *numbers,
    )
    assert not out.exists(), err


def test_a_weld_repair_that_just_fits_passes_the_checks(short_study):
    from diffwear_ti.runs import runner
    from diffwear_ti.runs.sweep import plan

    data = short_study(1.0)
    data["section"].update(weld_position_m=0.2)
    data["variant"][0].update(variation_length_m=0.185, repair_length_m=0.03)  # reaches the start exactly
    runner.check(plan(data))


def test_an_envelope_scanning_repairs_beyond_the_section_ends_is_refused(tmp_path, capsys):
    data = default_study_data()
    data["envelope"] = {
        "magnitudes_hv": [140.0],
        "min_variation_length_m": 0.01,
        "max_variation_length_m": 0.6,
        "scan_points": 3,
        "length_tolerance_m": 0.01,
        "service_life_mgt": 1.0,
    }
    out = tmp_path / "out"
    refused(
        capsys,
        ["envelope", str(config_file(tmp_path, data)), "--out", str(out)],
        "envelope.max_variation_length_m",
        "615 mm",
        "500 mm",
    )
    assert not out.exists()


# ---------------------------------------------------------------- results that lack what they promise


@pytest.fixture(scope="module")
def small_result(short_study, taichi_cpu):
    """The default weld repair and a homogeneous rail, 2 MGT."""
    from diffwear_ti.runs.runner import run_configs

    data = short_study(2.0)
    data["variant"].append({"name": "homogeneous"})
    return run_configs(data)


def with_fatigue(result):
    """The result as a fatigue run's (fatigue.enabled and its four arrays, made up: the reading is tested)."""
    steps, variants, points = result.profiles_m.shape
    on = [c.replace(fatigue=dataclasses.replace(c.fatigue, enabled=True)) for c in result.variant_configs]
    rng = np.random.default_rng(1)
    arrays = {
        "rcf_damage_index": np.cumsum(rng.random((steps, variants, points)), axis=0),
        "rcf_damage_per_mgt": rng.random((steps - 1, variants, points)),
        "rcf_fi_surface_max": rng.random((steps - 1, variants, points)),
        "rcf_fi_surface_low_max": rng.random((steps - 1, variants, points)),
    }
    return dataclasses.replace(
        result, config=on[0].replace(variants=result.config.variants), variant_configs=on, **arrays
    )


def rewrite_npz(path, drop=(), meta_edit=None):
    """result.npz again without the members ``drop`` (and its meta edited)."""
    import json

    with np.load(path) as data:
        members = {k: data[k] for k in data.files if k not in drop}
    meta = json.loads(str(members["meta_json"]))
    if meta_edit:
        meta_edit(meta)
    members["meta_json"] = np.array(json.dumps(meta))
    np.savez(path, **members)


@pytest.mark.parametrize(
    "array", ["rcf_damage_index", "rcf_damage_per_mgt", "rcf_fi_surface_max", "rcf_fi_surface_low_max"]
)
def test_a_fatigue_result_without_a_fatigue_array_is_refused(small_result, tmp_path, capsys, array):
    from diffwear_ti.core.errors import ParameterError
    from diffwear_ti.results.result import StudyResult

    path = tmp_path / "result.npz"
    with_fatigue(small_result).save(path)
    assert StudyResult.load(path).rcf_damage_index is not None
    rewrite_npz(path, drop=[array])
    with pytest.raises(ParameterError, match=f"incomplete diffwear result.*{array}"):
        StudyResult.load(path)
    refused(capsys, ["plot", str(path), "--out", str(tmp_path / "plots")], array, str(path))


def test_a_fatigue_result_written_before_the_arrays_were_listed(small_result, tmp_path):
    """Written before the meta listed its arrays: the lower law's index may be missing (it was kept later), the
    crack-initiation index may not; a result without fatigue loads as before."""
    from diffwear_ti.core.errors import ParameterError
    from diffwear_ti.results.result import StudyResult

    path = tmp_path / "result.npz"
    with_fatigue(small_result).save(path)
    rewrite_npz(path, drop=["rcf_fi_surface_low_max"], meta_edit=lambda meta: meta.pop("arrays"))
    assert StudyResult.load(path).rcf_fi_surface_low_max is None
    rewrite_npz(path, drop=["rcf_damage_index"])
    with pytest.raises(ParameterError, match="no rcf_damage_index .fatigue.enabled is true"):
        StudyResult.load(path)
    small_result.save(path)
    rewrite_npz(path, meta_edit=lambda meta: meta.pop("arrays"))
    assert StudyResult.load(path).rcf_damage_index is None


def test_a_dataset_without_an_array_it_lists_is_refused(small_result):
    pytest.importorskip("xarray")
    from diffwear_ti.core.errors import ParameterError
    from diffwear_ti.results.result import StudyResult

    ds = with_fatigue(small_result).to_xarray()
    for name in ("rcf_damage_index", "rcf_fi_surface_low_max", "above_shakedown"):
        with pytest.raises(ParameterError, match=f"incomplete diffwear result dataset .no .*{name}"):
            StudyResult.from_xarray(ds.drop_vars(name))


# ---------------------------------------------------------------- the NetCDF after the CF conventions


def test_the_netcdf_follows_the_cf_conventions_and_reads_back(small_result, tmp_path):
    """CF-1.10: a long_name and UDUNITS units on every variable (not the name spelt out), the verdicts integer
    flags, the version and the config global attributes, x_from_weld the position from the weld centre; read
    back, every array is the result's, bit for bit."""
    pytest.importorskip("xarray")
    import json

    from diffwear_ti import __version__
    from diffwear_ti.results.labelled import write_netcdf
    from diffwear_ti.results.result import StudyResult

    result = with_fatigue(small_result)
    result.diagnostics = {k: v.copy() for k, v in result.diagnostics.items()}
    result.diagnostics["runaway_cause"][1, 1] = 2.0  # two-point contact stopped the homogeneous rail
    path = write_netcdf(result, tmp_path / "result.nc")
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(path, decode_cf=False) as ds:
        assert ds.attrs["Conventions"] == "CF-1.10" and __version__ in ds.attrs["source"]
        assert ds.attrs["diffwear_ti_version"] == __version__
        assert json.loads(ds.attrs["config_json"]) == result.config.to_dict()
        for name in list(ds.data_vars) + ["mgt", "x", "x_from_weld"]:
            attrs = ds[name].attrs
            assert "units" in attrs and attrs["long_name"] and attrs["long_name"] != name.replace("_", " "), name
        assert ds["mgt"].attrs["units"] == "Mt" and ds["hardness_hv"].attrs["units"] == "kgf mm-2"
        for name in ("loss_of_contact", "surface_plastic_flow", "above_shakedown_low_yield", "runaway_cause"):
            assert ds[name].dtype.kind == "i", name
            assert len(ds[name].attrs["flag_values"]) == len(ds[name].attrs["flag_meanings"].split()), name
        assert ds["runaway_cause"].attrs["flag_meanings"] == "none loss_of_contact two_point_contact growth"
        assert ds["runaway_cause"].values[1, 1] == 2
        weld = result.config.section.weld_position_m
        assert np.array_equal(ds["x_from_weld"].values, result.x_m - weld)
        assert ds["x_from_weld"].values[np.argmin(np.abs(result.x_m - weld))] == 0.0
    back = StudyResult.from_netcdf(path)
    assert back.diagnostics["runaway_cause"].dtype == np.float64
    for name in ("profiles_m", "wear_m", "hardness_hv", "rcf_damage_index", "rcf_fi_surface_low_max"):
        assert np.array_equal(getattr(back, name), getattr(result, name)), name
    for group in ("metrics", "diagnostics"):
        a, b = getattr(back, group), getattr(result, group)
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a), group


# ---------------------------------------------------------------- runaways in every table


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def runaway_after_gradient(runaway_step=2):
    """test_summary's three variants: "ramped" breaks the gradient limit at 2 MGT, "flat" passes, "lost" breaks
    the gradient limit at 1 MGT and loses contact in the step to ``runaway_step`` MGT."""
    from test_summary import ramp_result

    gradient = [[0.5, 0.1, 0.1], [1.0, 0.1, 3.0], [3.0, 0.1, 3.0], [3.0, 0.1, 3.0]]
    return ramp_result(gradient, np.full((4, 3), 0.01), runaway_step=runaway_step)


def test_a_runaway_after_the_life_keeps_its_answer():
    from test_summary import variant_block

    from diffwear_ti.report.summary import runaway, summary_lines
    from diffwear_ti.results.status import statuses

    result = runaway_after_gradient(runaway_step=2)
    table = statuses(result)
    assert [row[2] for row in table] == [
        "ok",
        "over_limit",
        "runaway_after_limit: loss_of_contact at 2 MGT",
        "runaway_after_limit: loss_of_contact at 2 MGT",
    ]
    assert not runaway(result)  # exit 0
    lines = summary_lines(result)
    assert lines[0].startswith("  RUNAWAY AFTER ITS LIFE lost: loss_of_contact at 2 MGT")
    lost = variant_block(lines, "lost")
    assert lost[0].startswith("  lost: FAIL gradient: QI = 1 (2.08 mrad at 120 km/h) first exceeded at 1 MGT")
    assert lost[1].startswith("    note: ran away (loss_of_contact) at 2 MGT, after its life: the FAIL stands")
    assert not any("NO VERDICT" in line for line in lost)


def test_a_runaway_before_the_answer_withholds_it():
    """Broken only in the step it ran away in: no result, the run exits 3."""
    from diffwear_ti.report.summary import runaway
    from diffwear_ti.results.status import statuses

    result = runaway_after_gradient(runaway_step=1)
    assert runaway(result)
    assert statuses(result)[1][2] == "runaway: loss_of_contact at 1 MGT"


def traverse_welds(tmp_path, names):
    from diffwear_ti.answers.assess import Weld

    folder = tmp_path / "welds"
    folder.mkdir()
    welds = []
    for name in names:
        path = folder / f"{name}.csv"
        path.write_text("position_mm,hardness_hv\n-100,274\n0,300\n100,274\n")
        welds.append(Weld(name, path.resolve(), None))
    return welds


@pytest.mark.parametrize("runaway_step", [1, 2])
def test_assessment_csv_has_the_status_and_relative_paths(tmp_path, runaway_step):
    """assessment.csv: the status metrics.csv has; a weld that ran away before any limit has no verdict and no
    first MGT past its runaway (not 'beyond' the service life); one that ran away after its life keeps it; the
    traverses relative to the table's folder."""
    from diffwear_ti.report.assessment import assessment_rows, write_assessment
    from diffwear_ti.results.status import statuses

    result = runaway_after_gradient(runaway_step)
    welds = traverse_welds(tmp_path, result.variant_names)
    out = tmp_path / "out"
    out.mkdir()
    rows = read_csv(write_assessment(assessment_rows(result, welds)[0], out))
    assert [r["status"] for r in rows] == statuses(result)[-1]
    ramped, flat, lost = rows
    assert (ramped["limiting_metric"], ramped["first_mgt_over_gradient_limit"]) == ("gradient", "2")
    assert (flat["status"], flat["limiting_metric"], flat["first_mgt_over_gradient_limit"]) == (
        "ok",
        "none",
        "beyond 3",
    )
    if runaway_step == 1:
        assert lost["status"] == "runaway: loss_of_contact at 1 MGT"
        assert lost["limiting_metric"] == "no verdict" and lost["limiting_x_mm"] == ""
        assert lost["first_mgt_over_gradient_limit"] == "unknown: ran away at 1 MGT"
    else:
        assert lost["status"] == "runaway_after_limit: loss_of_contact at 2 MGT"
        assert (lost["limiting_metric"], lost["first_mgt_over_gradient_limit"]) == ("gradient", "1")
    assert lost["first_mgt_over_flatness_limit"] == f"unknown: ran away at {runaway_step} MGT"
    for row, weld in zip(rows, welds):
        assert row["hardness_csv"] == f"../welds/{weld.name}.csv"
        assert (out / row["hardness_csv"]).resolve() == weld.hardness_csv and row["geometry_csv"] == ""


# ---------------------------------------------------------------- one position reference: the weld centre


def test_every_position_is_from_the_weld(tmp_path):
    """A surface plastic flow 67 mm after the weld: the summary, metrics.csv and assessment.csv say +67 mm from
    the weld (not 567 mm from the section start), as the FAIL line beside it does."""
    from test_summary import variant_block

    from diffwear_ti.report.assessment import assessment_rows
    from diffwear_ti.report.summary import summary_lines
    from diffwear_ti.report.tables import write_metrics_csv

    result = runaway_after_gradient(runaway_step=None)
    weld = result.config.section.weld_position_m
    assert weld == 0.5
    d = result.diagnostics
    d["surface_plastic_flow"][1, 0], d["surface_plastic_flow_ratio"][1, 0] = 1.0, 1.25
    d["surface_plastic_flow_x_m"][1, 0] = weld + 0.067
    block = variant_block(summary_lines(result), "ramped")
    assert block[0].endswith("x = +12 mm from the weld")
    assert "    surface plastic flow from 2 MGT, p0 up to 1.25 x the limit at x = +67 mm from the weld" in block
    rows = read_csv(write_metrics_csv(result, tmp_path / "metrics.csv"))
    assert float(rows[2]["surface_plastic_flow_x_mm"]) == pytest.approx(67.0, abs=1e-9)
    assessed = assessment_rows(result, traverse_welds(tmp_path, result.variant_names))[0]
    assert assessed[0]["surface_plastic_flow_x_mm"] == "67.0"
    assert abs(float(assessed[0]["limiting_x_mm"]) - 12.0) <= 2.5  # the gradient's 5 mm samples


# ---------------------------------------------------------------- Monte Carlo and calibrated runs


def test_monte_carlo_summary_counts_and_lists_the_runaways(tmp_path):
    """A Monte Carlo run: 'N of M variants pass; worst: ...', the RUNAWAY lines one count naming runaways.csv,
    which lists them (read back here)."""
    from diffwear_ti.report.summary import summary_lines
    from diffwear_ti.report.tables import RUNAWAY_FILE, write_realisation_tables

    result = runaway_after_gradient(runaway_step=1)
    result.swept = {"traffic.seed": [1, 2, 3]}
    lines = summary_lines(result)
    assert (
        "  1 of 3 variants pass; worst: ramped (the gradient limit at 2 MGT); 1 without a verdict (ran away)" in lines
    )
    runaway_lines = [line for line in lines if "RUNAWAY" in line]
    assert runaway_lines == [
        (
            f"  RUNAWAY: 1 of 3 variants ran away and were stopped (1 before their answer, 0 only "
            f"after a limit); listed in {RUNAWAY_FILE}"
        )
    ]
    assert not any(line.startswith(("  flat:", "  lost:")) for line in lines)  # the worst realisation's alone
    assert [line for line in lines if line.startswith("  ramped: FAIL gradient")]
    assert "  every realisation's verdict: exceedance.csv (its status and first MGT over each limit)" in lines
    paths = write_realisation_tables(result, tmp_path)
    assert [p.name for p in paths] == ["monte_carlo.csv", RUNAWAY_FILE]
    assert read_csv(tmp_path / RUNAWAY_FILE) == [
        {"variant_id": "2", "variant": "lost", "cause": "loss_of_contact", "mgt": "1", "after_limit": "no"}
    ]
    result.swept = {}
    assert "runaways.csv" not in " ".join(summary_lines(result))
    assert write_realisation_tables(result, tmp_path / "none") == []


def test_a_swept_axle_load_or_torque_says_what_is_fixed():
    from diffwear_ti.report.summary import summary_lines

    result = runaway_after_gradient(runaway_step=None)
    assert not any("note:" in line for line in summary_lines(result))
    heavier = result.config.replace(
        vehicles=tuple(dataclasses.replace(v, axle_load_t=v.axle_load_t + 5) for v in result.config.vehicles)
    )
    result.variant_configs = [result.config, heavier, result.config]
    notes = [line for line in summary_lines(result) if "note:" in line]
    assert len(notes) == 1 and "fixed tonnage" in notes[0] and "fewer axles per MGT" in notes[0]
    torque = result.config.replace(
        vehicles=tuple(dataclasses.replace(v, tractive_torque_n_m=0.0) for v in result.config.vehicles)
    )
    result.variant_configs = [result.config, result.config, torque]
    notes = [line for line in summary_lines(result) if "note:" in line]
    assert len(notes) == 1 and "torque per wheel" in notes[0]


# ---------------------------------------------------------------- the disk a run writes


def test_the_disk_estimate_bounds_what_a_growing_defect_writes(short_study, run_cli, tmp_path, capsys):
    """study.step_mode = 'max_depth' on a dipped weld that passes its flatness limit: the printed estimate bounds
    the steps the run takes and every byte it writes (result.npz, the checkpoint, the tables, the figures)."""
    from diffwear_ti.runs import runner
    from diffwear_ti.runs.sweep import plan

    data = short_study(0.5, step_mode="max_depth", max_step_depth_m=1e-6)
    data["variant"][0].update(geometry_model="dipped_weld", dip_angle_rad=0.004)
    est = runner.check(plan(data))
    out = tmp_path / "out"
    assert run_cli("run", config_file(tmp_path, data), "--out", out) == 0
    assert f"{est.disk_bytes / 1e9:.2g} GB of disk" in capsys.readouterr().err
    steps = len(list((out / "checkpoint").glob("step_*.npz")))
    written = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    assert steps <= est.wear_steps and written <= est.disk_bytes, (steps, est.wear_steps, written, est.disk_bytes)


def test_exceedance_csv_gives_no_first_mgt_past_a_runaway(tmp_path):
    from diffwear_ti.report.tables import write_exceedance_csv

    rows = read_csv(write_exceedance_csv(runaway_after_gradient(runaway_step=2), tmp_path / "exceedance.csv"))
    lost = rows[2]
    assert lost["status"] == "runaway_after_limit: loss_of_contact at 2 MGT"
    assert lost["first_mgt_over_gradient_limit"] == "1"
    assert lost["first_mgt_over_flatness_limit"] == "unknown: ran away at 2 MGT"
    assert rows[1]["first_mgt_over_flatness_limit"] == "never"
