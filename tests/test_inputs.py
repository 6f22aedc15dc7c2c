"""Every bad input is refused before anything runs: exit 2, one message naming the file and the key, no
traceback, the output folder untouched. A property-based fuzz over the preset's keys, then the cases a user
met, then the output folder's rules."""

import copy
import csv
import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from diffwear_ti.cli import main
from diffwear_ti.config import groups, variant, vehicle
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core import errors
from diffwear_ti.results.result import StudyResult
from diffwear_ti.runs.outputs import record_outputs


def run(tmp_path, data=None, text=None, extra=(), name="cfg.toml"):
    """main() on a config written from ``data`` (or raw ``text``/bytes); returns (status, stderr, out)."""
    path = tmp_path / name
    if text is not None:
        (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    elif data is not None:
        path.write_text(toml_text(data))
    out = tmp_path / "out"
    return path, out


def refused(capsys, args, out, key=None):
    """main(args) exits 2 with one message (naming ``key``), no traceback, and ``out`` not created."""
    status = main(args)
    err = capsys.readouterr().err
    assert status == 2, err
    assert "Traceback" not in err
    assert "diffwear: error:" in err or "usage:" in err
    if key:
        assert key in err, err
    assert not out.exists()
    return err


# ---------------------------------------------------------------- the fuzz

GROUPS = {
    "rail": groups.Rail,
    "track": groups.Track,
    "section": groups.Section,
    "contact": groups.Contact,
    "wear": groups.WearLaw,
    "numerics": groups.Numerics,
    "study": groups.Study,
    "traffic": groups.Traffic,
    "plasticity": groups.Plasticity,
    "fatigue": groups.Fatigue,
    "vehicle": vehicle.Vehicle,
    "variant": variant.Variant,
}


def invalid_values(field):
    """Values the field's declared check must refuse."""
    meta, kind = field.metadata, field.type if isinstance(field.type, str) else field.type.__name__
    if kind == "bool":
        return [1, "yes", 0.5]
    if kind == "str":
        return [1.0, True] + (["bogus-choice"] if meta["check"] == "choice" else [])
    if kind == "tuple":  # a list of numbers: each element under the check
        element_values = [[v] for v in invalid_values_of_number(meta, "int" if meta.get("integers") else "float")]
        return ["x", True, 1.0, *([] if meta.get("empty_ok") else [[]]), *element_values]
    return [[1.0]] + invalid_values_of_number(meta, kind)


def invalid_values_of_number(meta, kind):
    """Values a number's declared check must refuse (``kind``: 'int' or 'float')."""
    wrong_type = ["x", True]
    check = meta["check"]
    values = {
        "positive": [0.0, -1.0],
        "nonnegative": [-1.0, -1e-12],
        "finite": [],
        "positive_or_inf": [0.0, -1.0, -math.inf],
        "radius_or_inf": [0.0, -math.inf, -0.1],
    }.get(check, [])
    if check == "range":
        lo, hi = meta.get("lo", -math.inf), meta.get("hi", math.inf)
        if math.isfinite(lo):
            values += [lo - 1.0] + ([lo] if meta.get("lo_open") else [])
        if math.isfinite(hi):
            values += [hi + 1.0] + ([hi] if meta.get("hi_open") else [])
    if kind == "int":
        values += [2.5]
    non_finite = [math.nan] + ([] if check in ("positive_or_inf", "radius_or_inf") else [math.inf, -math.inf])
    return wrong_type + values + non_finite


def mutations():
    """(description, function of the config dict) of every invalid change the declarations allow."""
    out = []
    for group, cls in GROUPS.items():
        for f in dataclasses.fields(cls):
            for value in invalid_values(f):
                out.append((f"{group}.{f.name} = {value!r}", group, f.name, value))
            if f.default is dataclasses.MISSING:
                out.append((f"{group}.{f.name} missing", group, f.name, KeyError))
        out.append((f"{group}.bogus_key", group, "bogus_key", 1.0))
    for section in ("rail", "track", "contact", "vehicle"):
        out.append((f"[{section}] missing", section, None, KeyError))
    return out


MUTATIONS = mutations()


def apply(data, group, key, value):
    data = copy.deepcopy(data)
    if key is None:
        del data[group]
        return data
    table = data[group][0] if group in ("vehicle", "variant") else data.setdefault(group, {})
    if value is KeyError:
        table.pop(key, None)
    else:
        table[key] = value
    return data


def test_the_fuzz_covers_every_key():
    described = {m[0].split(" ")[0] for m in MUTATIONS}
    assert len(MUTATIONS) >= 200
    assert {"numerics.time_step_s", "vehicle.wheel_transverse_radius_m", "variant.hardness_model"} <= described


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.sampled_from(MUTATIONS),
    st.sampled_from(["toml", "non_utf8", "broken_toml", "folder", "missing"]),
    st.integers(0, 9),
)
def test_fuzzed_bad_configs_are_refused_cleanly(short_study, tmp_path_factory, capsys, mutation, damage, seed):
    """At least 200 bad configs from the valid preset: a declared check broken (wrong type, out of range,
    non-finite, missing, unknown), and on some draws the file itself broken. Each exits 2, no traceback, --out
    untouched."""
    tmp = tmp_path_factory.mktemp("fuzz")
    _text, group, key, value = mutation
    data = apply(short_study(), group, key, value)
    path, out = tmp / "bad.toml", tmp / "out"
    body = toml_text(data)
    if damage == "toml" or seed > 4:
        path.write_text(body)
    elif damage == "non_utf8":
        path.write_bytes(body.encode() + b"\n# \xff\xfe\n")
    elif damage == "broken_toml":
        path.write_text(body + "\n[rail\n")
    elif damage == "folder":
        path.mkdir()
    refused(capsys, ["run", str(path), "--out", str(out), "--threads", "2"], out)


# ---------------------------------------------------------------- what a user met


@pytest.mark.parametrize(
    "group,key,value,named",
    [
        ("numerics", "time_step_s", 1e-12, "numerics.time_step_s"),  # int32 overflow of the step count
        ("wear", "filter_cutoff_m", 10.0, "wear.filter_cutoff_m"),  # erases every differential wear
        ("numerics", "grid_spacing_m", 1e-9, "numerics.grid_spacing_m"),  # memory
        ("numerics", "elements_per_bay", 100000, "numerics.model_bays"),  # memory: the track model
        ("numerics", "model_bays", 10000000, "numerics.model_bays"),
        ("traffic", "samples_per_vehicle", 1000000000, "traffic.samples_per_vehicle"),
        ("study", "total_mgt", 1e12, "study.total_mgt"),  # unbounded wear steps
        ("contact", "friction_coefficient", 0.9, "contact.friction_coefficient"),  # beyond the limit tables
    ],
)
def test_runs_that_cannot_work_are_refused_with_the_key(short_study, tmp_path, capsys, group, key, value, named):
    data = apply(short_study(), group, key, value)
    path, out = run(tmp_path, data)
    refused(capsys, ["run", str(path), "--out", str(out), "--threads", "2"], out, named)


def test_passages_beyond_the_kernels_32_bit_tables_are_counted_out_exactly(short_study):
    """The wear rows of one launch are one flat table counted in 32 bits: one passage more than fits is refused
    by the count (whatever the memory), the largest number that fits is not."""
    from diffwear_ti.config import bounds
    from diffwear_ti.engine import section_grid
    from diffwear_ti.runs.preflight import preflight
    from diffwear_ti.runs.sweep import plan

    data = short_study()
    base = plan(data).groups[0].base
    n_points = section_grid.SectionGeometry.from_config(
        base, base.numerics.model_bays * base.track.sleeper_spacing_m
    ).n_points
    n_vehicles = len(base.traffic_vehicles)
    fits = (bounds.INT32_MAX // n_points) // n_vehicles
    for samples, ok in ((fits, True), (fits + 1, False)):
        data["traffic"] = {"samples_per_vehicle": samples}
        if ok:
            preflight(plan(data).groups, memory_limit_bytes=math.inf)
            continue
        with pytest.raises(errors.ParameterError, match="traffic.samples_per_vehicle.*32 bits"):
            preflight(plan(data).groups, memory_limit_bytes=math.inf)


def test_an_irregularity_no_wheel_can_follow_is_refused(short_study, tmp_path, capsys):
    data = short_study()
    data["variant"][0].update(geometry_model="cosine", irregularity_height_m=-0.1)
    path, out = run(tmp_path, data)
    err = refused(capsys, ["run", str(path), "--out", str(out)], out, "variant[0].irregularity_height_m")
    assert "contact search" in err


def test_monte_carlo_corners_are_checked_up_front(short_study, tmp_path, capsys):
    """A torque within adhesion at the nominal traffic but not at the corner of its Monte Carlo range."""
    data = short_study()
    data["traffic"] = {"samples_per_vehicle": 2, "torque_cv": 0.5, "friction_cv": 0.3, "axle_load_cv": 0.3}
    path, out = run(tmp_path, data)
    err = refused(capsys, ["run", str(path), "--out", str(out)], out, "tractive_torque_n_m")
    assert "Monte Carlo" in err


def test_csv_files_are_checked_and_read_relative_to_the_config(short_study, tmp_path, capsys):
    data = short_study()
    data["variant"][0] = {"name": "measured", "hardness_model": "csv", "hardness_csv": "missing.csv"}
    path, out = run(tmp_path, data)
    refused(capsys, ["run", str(path), "--out", str(out)], out, "variant[0].hardness_csv")
    (tmp_path / "binary.csv").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    data["variant"][0]["hardness_csv"] = "binary.csv"
    path, out = run(tmp_path, data)
    refused(capsys, ["run", str(path), "--out", str(out)], out, "variant[0].hardness_csv")
    (tmp_path / "folder.csv").mkdir()
    data["variant"][0]["hardness_csv"] = "folder.csv"
    path, out = run(tmp_path, data)
    refused(capsys, ["run", str(path), "--out", str(out)], out, "variant[0].hardness_csv")
    # a good file next to the config is found from another working directory
    (tmp_path / "sub").mkdir()
    x = np.arange(0.0, 1000.1, 50.0)
    (tmp_path / "sub" / "h.csv").write_text("position_mm,hv\n" + "\n".join(f"{a},{274 - 20 * (a == 500)}" for a in x))
    data["variant"][0]["hardness_csv"] = "h.csv"
    config = tmp_path / "sub" / "cfg.toml"
    config.write_text(toml_text(data))
    from diffwear_ti.commands.configs import read_study
    from diffwear_ti.runs.preflight import preflight
    from diffwear_ti.runs.sweep import plan

    cwd = os.getcwd()
    try:
        os.chdir("/")
        loaded, source = read_study(str(config))
        preflight(plan(loaded, source).groups, source)
    finally:
        os.chdir(cwd)
    assert loaded["variant"][0]["hardness_csv"] == str(tmp_path / "sub" / "h.csv")


def test_bad_files_and_flags(short_study, tmp_path, capsys):
    out = tmp_path / "out"
    refused(capsys, ["run", str(tmp_path / "nope.toml"), "--out", str(out)], out, "no such file")
    refused(capsys, ["run", str(tmp_path), "--out", str(out)], out, "is a folder")
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(toml_text(short_study()).encode() + "# \u00e9t\u00e9".encode("latin-1"))
    refused(capsys, ["run", str(bad), "--out", str(out)], out, "not UTF-8")
    good = tmp_path / "good.toml"
    good.write_text(toml_text(short_study()))
    refused(capsys, ["run", str(good), "--out", str(out), "--threads", "0"], out, "--threads")
    refused(capsys, ["run", str(good), "--out", str(out), "--memory-limit-gb", "-1"], out, "--memory-limit-gb")
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    refused(capsys, ["run", str(good), "--out", str(blocker / "out")], blocker / "out", "--out")
    refused(capsys, ["run", str(good), "--out", str(blocker)], tmp_path / "never", "is a file")
    refused(capsys, ["run", str(good), "--out", str(out), "--memory-limit-gb", "0.001"], out, "GB")


def test_max_depth_steps_are_estimated_and_a_full_disk_refused(short_study, taichi_cpu, tmp_path, capsys, monkeypatch):
    """With study.step_mode = 'max_depth' the step count follows the wear rate: the estimate (twice the flat rail's
    wear at the softest hardness) bounds the steps the run takes, by at most 2.5 times, the disk it needs bounds
    the result and its checkpoint (2 x 8 bytes a point a step a variant, twice), and a run that would not fit is
    refused before anything is written (tests/test_verdicts.py holds the bound against a run's files)."""
    from diffwear_ti.runs import preflight as checks
    from diffwear_ti.runs import runner
    from diffwear_ti.runs.sweep import plan

    data = short_study()
    data["study"].update(total_mgt=2.0, step_mode="max_depth", max_step_depth_m=5e-7)
    run_plan = plan(data)
    est = runner.check(run_plan)
    steps = runner.run(run_plan).mgt.size - 1
    assert steps <= est.wear_steps <= 2.5 * steps and steps > 4 * 2.0  # more than fixed steps
    points = round(1.0 / run_plan.configs[0].numerics.grid_spacing_m) + 1
    assert est.disk_bytes > 2 * 2 * 8 * (est.wear_steps + 1) * points
    path, out = run(tmp_path, data)
    monkeypatch.setattr(checks, "free_disk_bytes", lambda folder: 0.5 * est.disk_bytes)
    err = refused(capsys, ["run", str(path), "--out", str(out), "--threads", "2"], out, "--out")
    assert f"{est.wear_steps} wear steps" in err and "study.max_step_depth_m" in err


def test_cuda_without_a_gpu_is_a_clean_refusal(short_study, tmp_path):
    from diffwear_ti.engine.backend import cuda_usable

    if cuda_usable():
        pytest.skip("a CUDA device is present")
    good = tmp_path / "good.toml"
    good.write_text(toml_text(short_study()))
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "diffwear_ti.cli", "run", str(good), "--out", str(out), "--arch", "cuda"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr and "--arch" in done.stderr
    assert not out.exists()


def test_damaged_results_are_refused_by_plot(tmp_path, capsys):
    out = tmp_path / "again"
    for name, content in (("truncated.npz", b"PK\x03\x04 not a zip"), ("foreign.npz", None), ("empty.npz", b"")):
        path = tmp_path / name
        if content is None:
            np.savez(path, a=np.arange(3))
        else:
            path.write_bytes(content)
        refused(capsys, ["plot", str(path), "--out", str(out)], out, str(path))


def test_a_late_group_is_refused_before_the_first_runs(short_study, tmp_path, capsys):
    """A sweep whose second engine group is invalid is refused before the first group computes anything."""
    data = short_study()
    data["sweep"] = {"numerics.wear_step_mgt": [1.0, 1e-9]}
    path, out = run(tmp_path, data)
    refused(capsys, ["run", str(path), "--out", str(out)], out, "study.total_mgt")


# ---------------------------------------------------------------- the output folder


def test_out_folder_is_guarded_and_overwrite_clears_it(short_study, run_cli, tmp_path, capsys):
    data = short_study()
    data["variant"] = [{"name": "a"}, {"name": "b", "hardness_model": "weld_repair", "magnitude_hv": 100.0}]
    path, out = run(tmp_path, data)
    assert run_cli("run", path, "--out", out) == 0
    err = capsys.readouterr().err
    assert "2 variant(s)" in err  # several [[variant]] tables without a sweep all run
    assert {p.name for p in (out / "checkpoint").glob("step_*.npz")} == {"step_00001.npz"}
    before = (out / "metrics.csv").read_text()
    # a second run into the same folder is refused, nothing touched
    stale = out / "contours.png"  # a figure an earlier run wrote (recorded), which this one does not write
    stale.write_bytes(b"stale figure")
    record_outputs(out, [stale])
    own = out / "notes.txt"  # the user's own file, never recorded
    own.write_text("mine")
    assert run_cli("run", path, "--out", out) == 2
    assert "holds the outputs of this same command" in capsys.readouterr().err
    assert stale.exists() and (out / "metrics.csv").read_text() == before
    # --overwrite replaces the run and removes what it recorded but no longer writes; the user's file stays
    assert run_cli("run", path, "--out", out, "--overwrite") == 0
    capsys.readouterr()
    assert not stale.exists() and (out / "metrics.csv").read_text() == before and own.read_text() == "mine"
    assert not list(out.glob(".*partial*"))


def test_a_runaway_variant_is_stopped_marked_and_exits_3(short_study, run_cli, tmp_path, capsys):
    """A deep dipped weld loses contact in its first step: it is stopped there (its profile stays as that step
    left it, the flat rail beside it runs on), every later row of metrics.csv and its exceedance.csv row say
    so, the summary names it first, and the run exits 3 (0 with --allow-runaway). Limits it is within as laid:
    the runaway comes before its answer. Under the default limits it is beyond them as laid: its FAIL stands,
    its status is runaway_after_limit and the run exits 0 with a note."""
    data = short_study()
    data["study"].update(total_mgt=3.0, flatness_limit_mm=50.0, gradient_limit_mrad=1000.0)
    data["variant"] = [
        {"name": "deep_dip", "geometry_model": "dipped_weld", "dip_angle_rad": 0.04, "irregularity_length_m": 0.3},
        {"name": "flat"},
    ]
    path, out = run(tmp_path, data)
    assert run_cli("run", path, "--out", out) == 3
    lines = capsys.readouterr().err.splitlines()
    summary = [line for line in lines if line.startswith("  ")]
    assert summary[0].startswith("  RUNAWAY deep_dip: loss_of_contact at 1 MGT")
    assert not any(line.startswith("  RUNAWAY flat") for line in summary)
    deep = next(i for i, line in enumerate(lines) if line.strip().startswith("deep_dip:"))
    block = lines[deep : deep + 5]
    assert block[0] == "  deep_dip: NO VERDICT from 1 MGT: ran away (loss_of_contact), outside the model's validity"
    assert any(line.startswith("    when stopped at 1 MGT: ") for line in block)
    assert "    runaway: loss of contact from 1 MGT" in block
    result = StudyResult.load(out / "result.npz")
    assert result.mgt.tolist() == [0.0, 1.0, 2.0, 3.0]
    cause = result.diagnostics["runaway_cause"]
    assert cause[:, 0].tolist() == [1.0, 1.0, 1.0] and cause[:, 1].tolist() == [0.0, 0.0, 0.0]
    assert np.array_equal(result.profiles_m[2, 0], result.profiles_m[1, 0])  # stopped: no more wear
    assert np.array_equal(result.profiles_m[3, 0], result.profiles_m[1, 0])
    assert not np.array_equal(result.profiles_m[3, 1], result.profiles_m[1, 1])  # the flat rail wears on
    with open(out / "metrics.csv") as fh:
        table = list(csv.DictReader(fh))
    deep_rows = [r["status"] for r in table if r["variant"] == "deep_dip"]
    assert deep_rows[0] in ("ok", "over_limit") and deep_rows[1:] == ["runaway: loss_of_contact at 1 MGT"] * 3
    assert {r["status"] for r in table if r["variant"] == "flat"} <= {"ok", "over_limit"}
    with open(out / "exceedance.csv") as fh:
        final = {r["variant"]: r["status"] for r in csv.DictReader(fh)}
    assert final["deep_dip"] == "runaway: loss_of_contact at 1 MGT" and final["flat"] in ("ok", "over_limit")
    assert run_cli("run", path, "--out", out, "--overwrite", "--allow-runaway") == 0
    capsys.readouterr()
    data["study"] = {"total_mgt": 1.0}
    path.write_text(toml_text(data))
    assert run_cli("run", path, "--out", out, "--overwrite") == 0
    summary = [line for line in capsys.readouterr().err.splitlines() if line.startswith("  ")]
    assert summary[0].startswith("  RUNAWAY AFTER ITS LIFE deep_dip: loss_of_contact at 1 MGT")
    assert any(line.startswith("  deep_dip: FAIL flatness: 0.2 mm first exceeded at 0 MGT") for line in summary)
    assert any(line.startswith("    note: ran away (loss_of_contact) at 1 MGT, after its life") for line in summary)
    with open(out / "exceedance.csv") as fh:
        assert next(csv.DictReader(fh))["status"] == "runaway_after_limit: loss_of_contact at 1 MGT"


def test_more_faults_refused_before_anything_runs(short_study, taichi_cpu, tmp_path, capsys):
    """A pipe given as the config, an output folder under /proc, more worker processes than the machine can
    hold, an envelope config without its [envelope] table or with a lambda longer than the section: each exits 2
    with one line naming the flag, file or key, no traceback, nothing written."""
    out = tmp_path / "out"
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    refused(capsys, ["run", str(fifo), "--out", str(out)], out, "is not a regular file")
    good, _ = run(tmp_path, short_study())
    if Path("/proc/self").is_dir():
        refused(capsys, ["run", str(good), "--out", "/proc/diffwear_out"], Path("/proc/diffwear_out"), "--out")
    workers = str(4 * (os.cpu_count() or 1) + 1)
    refused(capsys, ["run", str(good), "--out", str(out), "--workers", workers], out, "--workers")
    no_table, _ = run(tmp_path, short_study(), name="no_envelope.toml")
    data = short_study()
    data["variant"] = [
        {"name": "repair", "hardness_model": "weld_repair", "variation_length_m": 0.07, "magnitude_hv": 140.0}
    ]
    no_table.write_text(toml_text(data))
    refused(capsys, ["envelope", str(no_table), "--out", str(out)], out, "envelope: missing")
    data["envelope"] = {"max_variation_length_m": 5.0}
    too_long, _ = run(tmp_path, data, name="too_long.toml")
    refused(capsys, ["envelope", str(too_long), "--out", str(out)], out, "envelope.max_variation_length_m")


def test_export_target_checked_before_writing(short_study, run_cli, tmp_path, capsys):
    """--netcdf that is a folder, or in a folder that does not exist, is refused (exit 2, no traceback)."""
    path, out = run(tmp_path, short_study())
    assert run_cli("run", path, "--out", out) == 0
    capsys.readouterr()
    npz = str(out / "result.npz")
    for target, reason in ((tmp_path, "is a folder"), (tmp_path / "missing" / "r.nc", "does not exist")):
        assert main(["export", npz, "--netcdf", str(target)]) == 2
        err = capsys.readouterr().err
        assert "--netcdf" in err and reason in err and "Traceback" not in err


def test_implausible_traverses_refused_naming_the_file(short_study, run_cli, tmp_path, capsys):
    """A traverse in metres (a 0.2 mm span), hardness x 3, a traverse longer than the section: refused, naming
    the file (never a key the user did not write); ends held far from rail.hardness_hv: a warning, and it runs."""

    def study(text):
        path = tmp_path / "t.csv"
        path.write_text(text)
        data = short_study()
        data["variant"] = [
            {"name": "measured", "hardness_model": "csv", "hardness_csv": str(path), "csv_positions": "weld"}
        ]
        return run(tmp_path, data)

    out = tmp_path / "out"
    rows = np.arange(-100, 101, 10)
    for text, reason in (
        ("position_mm,hardness_hv\n" + "".join(f"{x / 1e3},{274 + (x == 0) * 60}\n" for x in rows), "spans 0.2 mm"),
        ("position_mm,hardness_hv\n" + "".join(f"{x},{3 * 274}\n" for x in rows), "outside 150-600 HV"),
        ("position_mm,hardness_hv\n-700,274\n0,330\n700,274\n", "longer than the 1000 mm wear section"),
    ):
        path, _ = study(text)
        err = refused(capsys, ["run", str(path), "--out", str(out)], out, reason)
        assert "t.csv: hardness traverse:" in err and "variant[0]" not in err
    path, _ = study("position_mm,hardness_hv\n" + "".join(f"{x},{320}\n" for x in rows))
    assert run_cli("run", path, "--out", out) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "17% away from rail.hardness_hv = 274 HV" in err


def test_output_folders_know_their_command(short_study, run_cli, tmp_path, capsys):
    """Every output folder records the command that wrote it: resuming it with another command is refused, and
    plot into another run's folder is refused unless --overwrite (its own folder it redraws in place)."""
    path, out = run(tmp_path, short_study())
    assert run_cli("run", path, "--out", out) == 0
    assert (out / "written_by.txt").read_text() == "run\n"
    other = tmp_path / "other"
    assert run_cli("run", path, "--out", other) == 0
    capsys.readouterr()
    before = (other / "metrics.csv").read_text()
    assert main(["envelope", "--out", str(out), "--resume"]) == 2
    assert "holds the outputs of 'diffwear run'" in capsys.readouterr().err
    assert main(["plot", str(out / "result.npz"), "--out", str(other)]) == 2
    assert "holds another run's outputs" in capsys.readouterr().err
    assert (other / "metrics.csv").read_text() == before and (other / "written_by.txt").read_text() == "run\n"
    assert main(["plot", str(out / "result.npz")]) == 0
    assert main(["plot", str(out / "result.npz"), "--out", str(other), "--overwrite"]) == 0
    assert (other / "written_by.txt").read_text() == "plot\n"
    assert (other / "metrics.csv").read_text() == (out / "metrics.csv").read_text()
    assert not (other / "result.npz").exists()  # the other run's result went with --overwrite


def test_commands_print_no_taichi_banner(tmp_path):
    """The command line's own lines say what runs: Taichi's version banner is not printed (diffwear info names
    the versions)."""
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "diffwear_ti.cli",
            "export",
            str(tmp_path / "none.npz"),
            "--netcdf",
            str(tmp_path / "r.nc"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={k: v for k, v in os.environ.items() if k != "ENABLE_TAICHI_HEADER_PRINT"},
    )
    assert done.returncode == 2 and "no such result file" in done.stderr
    assert "[Taichi]" not in done.stdout + done.stderr
    info = subprocess.run(
        [sys.executable, "-m", "diffwear_ti.cli", "info"], capture_output=True, text=True, timeout=120
    )
    assert info.returncode == 0 and "diffwear_ti " in info.stdout and "Taichi starts on CUDA" in info.stdout
    if not Path("/proc/driver/nvidia").exists():
        assert "libcuda" not in info.stdout + info.stderr


def test_configs_share_a_vehicle_check_only_where_their_vehicles_are_checked_alike(paper):
    """A sweep's configs that differ in their variants or their traffic's seed alone have their vehicles checked
    once (every corner of a Monte Carlo's range, each a static Hertz patch and a creepage); any other difference
    checks them again."""
    from diffwear_ti.runs.preflight import vehicles_key

    key = vehicles_key(paper)
    other_variant = dataclasses.replace(
        paper.variants[0], name="other", hardness_model="weld_repair", magnitude_hv=40.0
    )
    assert vehicles_key(paper.replace(variants=(other_variant,))) == key
    assert vehicles_key(paper.replace(traffic=dataclasses.replace(paper.traffic, seed=9))) == key
    heavier = dataclasses.replace(paper.vehicles[0], axle_load_t=paper.vehicles[0].axle_load_t + 1.0)
    for changed in (
        paper.replace(traffic=dataclasses.replace(paper.traffic, torque_cv=0.2)),
        paper.replace(vehicles=(heavier, *paper.vehicles[1:])),
        paper.replace(contact=dataclasses.replace(paper.contact, friction_coefficient=0.25)),
        paper.replace(numerics=dataclasses.replace(paper.numerics, time_step_s=1e-5)),
    ):
        assert vehicles_key(changed) != key
