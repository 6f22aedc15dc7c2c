"""The command line loses nothing, never hangs, prints no traceback and says what is true: --overwrite and export
never replace an input or a file they were not asked to; a pipe as any input is refused, not read; a name too long,
an unreadable input, an unwritable folder or a full file-size limit is one message (exit 2), the checkpoint kept."""

import os
import resource
import shutil
import socket
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from diffwear_ti.cli import main, parser
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.physics.profiles import weld_repair_hardness
from diffwear_ti.results.result import StudyResult

ROOT = Path(__file__).resolve().parent.parent
QUICK = ["--threads", "2", "--figure-workers", "0"]
TOO_LONG = "x" * 300
"""A path component longer than any file system's 255 bytes."""


def short_study(mgt=1.0):
    data = default_study_data()
    data["study"] = {"total_mgt": mgt}
    data["variant"][0]["variation_length_m"] = 0.05
    return data


def write_config(path, data=None, comment="# the user's own notes\n"):
    path.write_text(comment + toml_text(data or short_study()))
    return path


def write_traverse(path):
    x_mm = np.arange(-150.0, 151.0, 5.0)
    hardness = weld_repair_hardness(1e-3 * x_mm, 274.0, 0.05, 60.0, 0.0, 0.025)
    path.write_text("position_mm,hardness_hv\n" + "".join(f"{x:g},{h:.3f}\n" for x, h in zip(x_mm, hardness)))
    return path


def assess_config(path):
    data = short_study()
    data.pop("variant")
    return write_config(path, data)


def outcome(capsys, args):
    status = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return status, err


def snapshot(folder):
    return {p.name: p.read_bytes() for p in Path(folder).iterdir() if p.is_file()}


@pytest.fixture(scope="module")
def finished(run_cli, tmp_path_factory):
    """A short run's folder (read only: a test that changes it works on a copy)."""
    folder = tmp_path_factory.mktemp("finished")
    config = write_config(folder / "cfg.toml")
    assert run_cli("run", config, "--out", folder / "out") == 0
    return folder / "out"


# ---------------------------------------------------------------- nothing lost


def test_export_replaces_only_a_file_and_only_with_overwrite(finished, tmp_path, capsys):
    """--netcdf onto another run's result.npz: refused without --overwrite (the file untouched), written with it
    (and read back); onto a pipe, a device or a symbolic link: refused even with --overwrite, nothing replaced."""
    result = finished / "result.npz"
    other = tmp_path / "result.npz"
    shutil.copy(result, other)
    before = other.read_bytes()
    status, err = outcome(capsys, ["export", result, "--netcdf", other])
    assert status == 2 and "already exists" in err and "--overwrite" in err and other.read_bytes() == before
    target = tmp_path / "r.nc"
    target.write_text("an older export")
    assert outcome(capsys, ["export", result, "--netcdf", target, "--overwrite"])[0] == 0
    back, saved = StudyResult.from_netcdf(target), StudyResult.load(result)
    assert np.array_equal(back.profiles_m, saved.profiles_m) and back.variant_names == saved.variant_names
    fifo = tmp_path / "pipe.nc"
    os.mkfifo(fifo)
    link = tmp_path / "link.nc"
    link.symlink_to(other)
    for refused_target, reason in (
        (fifo, "not a regular file"),
        (link, "symbolic link"),
        (Path(os.devnull), "not a regular file"),
    ):
        status, err = outcome(capsys, ["export", result, "--netcdf", refused_target, "--overwrite"])
        assert status == 2 and "--netcdf" in err and reason in err, err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and link.is_symlink() and other.read_bytes() == before


def test_a_folder_of_the_users_own_config_runs_and_keeps_it(taichi_cpu, tmp_path, capsys):
    """A folder holding only the user's config.toml is no run's outputs: the run goes there and keeps the config as
    the user wrote it. Run again plainly, it is named the same command (--overwrite or --resume); with --overwrite
    the outputs are replaced and the config, an input, is neither removed nor rewritten."""
    folder = tmp_path / "X"
    folder.mkdir()
    config = write_config(folder / "config.toml")
    text = config.read_bytes()
    status, err = outcome(capsys, ["run", config, "--out", folder, *QUICK])
    assert status == 0, err
    assert config.read_bytes() == text and (folder / "result.npz").is_file()
    status, err = outcome(capsys, ["run", config, "--out", folder, *QUICK])
    assert status == 2 and "this same command" in err and "--overwrite" in err and "--resume" in err, err
    assert "another run" not in err
    status, err = outcome(capsys, ["run", config, "--out", folder, "--overwrite", *QUICK])
    assert status == 0, err
    assert config.read_bytes() == text and (folder / "result.npz").is_file()
    assert "config.toml" not in (folder / "written_files.txt").read_text().split()


def test_overwrite_never_removes_an_assess_traverse_named_as_an_output(tmp_path, capsys):
    """An assess folder that is also --out, holding a traverse named metrics.csv: refused, with --overwrite too,
    before anything runs; the traverse is untouched."""
    welds = tmp_path / "welds"
    welds.mkdir()
    traverse = write_traverse(welds / "metrics.csv")
    before = traverse.read_bytes()
    config = assess_config(tmp_path / "assess.toml")
    status, err = outcome(capsys, ["assess", config, welds, "--out", welds, "--overwrite", *QUICK])
    assert status == 2 and "metrics.csv, an input of this command" in err, err
    assert traverse.read_bytes() == before and sorted(p.name for p in welds.iterdir()) == ["metrics.csv"]


def test_overwrite_never_removes_a_measurement_named_as_an_output(tmp_path, capsys):
    """A calibrate folder that is also --out, holding a weld's traverse named calibration.csv: refused before
    anything is read or removed."""
    folder = tmp_path / "measured"
    folder.mkdir()
    traverse = write_traverse(folder / "calibration.csv")
    for mgt in (10, 20):
        x_mm = np.arange(-150.0, 151.0, 1.0)
        heights = -1e-3 * mgt * np.exp(-((x_mm / 30.0) ** 2))
        (folder / f"calibration_mgt_{mgt}.csv").write_text(
            "position_mm,height_mm\n" + "".join(f"{x:g},{z:.6f}\n" for x, z in zip(x_mm, heights))
        )
    data = short_study()
    data.pop("variant")
    data["calibrate"] = {"parameters": {"wear.coefficient_scale": [0.1, 10.0]}}
    config = write_config(tmp_path / "calibrate.toml", data)
    before = snapshot(folder)
    status, err = outcome(capsys, ["calibrate", config, folder, "--out", folder, "--overwrite", *QUICK[:2]])
    assert status == 2 and "calibration.csv, an input of this command" in err, err
    assert snapshot(folder) == before and traverse.exists()


# ---------------------------------------------------------------- no hangs


def unblock_readers(fifo, stop):
    """Open ``fifo`` for writing, and close it at once, whenever a reader waits on it: a reader that should never
    have opened it then reads an empty file instead of hanging the test."""
    while not stop.is_set():
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass
        time.sleep(0.2)


def fifo_case(kind, tmp_path, finished):
    """(args, the flag or key the refusal names) with a pipe where ``kind`` is read."""
    fifo = tmp_path / ("pipe.npz" if kind in ("plot", "export") else "pipe.csv")
    os.mkfifo(fifo)
    out = tmp_path / "out"
    welds = tmp_path / "welds"
    welds.mkdir()
    weld = write_traverse(welds / "w1.csv")
    if kind in ("hardness_csv", "geometry_csv"):
        data = short_study()
        data["variant"] = [
            {
                "name": "m",
                "hardness_model": "csv",
                "hardness_csv": str(weld if kind != "hardness_csv" else fifo),
                "csv_positions": "weld",
            }
        ]
        if kind == "geometry_csv":
            data["variant"][0].update(geometry_model="csv", geometry_csv=str(fifo))
        return ["run", write_config(tmp_path / "cfg.toml", data), "--out", out, *QUICK], f"variant[0].{kind}"
    config = assess_config(tmp_path / "assess.toml")
    if kind == "assess_folder":
        os.replace(fifo, welds / "w2.csv")
        return ["assess", config, welds, "--out", out, *QUICK], "WELDS"
    return {
        "assess_file": (["assess", config, fifo, "--out", out, *QUICK], "WELDS"),
        "envelope": (["assess", config, weld, "--envelope", fifo, "--out", out, *QUICK], "--envelope"),
        "calibration": (
            ["run", write_config(tmp_path / "cfg.toml"), "--calibration", fifo, "--out", out, *QUICK],
            "--calibration",
        ),
        "measurements": (["calibrate", config, weld, fifo, "--out", out, *QUICK[:2]], "MEASUREMENTS"),
        "plot": (["plot", fifo, "--out", out], "RESULT"),
        "export": (["export", fifo, "--netcdf", tmp_path / "r.nc"], "RESULT"),
    }[kind]


@pytest.mark.parametrize(
    "kind",
    [
        "hardness_csv",
        "geometry_csv",
        "assess_folder",
        "assess_file",
        "envelope",
        "calibration",
        "measurements",
        "plot",
        "export",
    ],
)
def test_a_pipe_as_any_input_is_refused_not_read(finished, tmp_path, capsys, kind):
    args, named = fifo_case(kind, tmp_path, finished)
    pipe = next(p for p in [*tmp_path.iterdir(), *(tmp_path / "welds").iterdir()] if stat.S_ISFIFO(os.lstat(p).st_mode))
    stop = threading.Event()
    threading.Thread(target=unblock_readers, args=(pipe, stop), daemon=True).start()
    try:
        status, err = outcome(capsys, args)
    finally:
        stop.set()
    assert status == 2 and named in err and "is not a regular file but a pipe (FIFO)" in err, err
    assert not (tmp_path / "out").exists()


def test_the_scheduler_timeout_is_bounded(capsys):
    with pytest.raises(SystemExit):
        parser().parse_args(["run", "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "601"])
    assert "--scheduler-timeout" in capsys.readouterr().err
    assert parser().parse_args(["run", "--scheduler-timeout", "600"]).scheduler_timeout == 600.0


def test_a_refused_connection_to_a_scheduler_fails_at_once(tmp_path, capsys):
    pytest.importorskip("distributed")
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()  # nothing listens there now: a connection is refused
    start = time.perf_counter()
    status, err = outcome(
        capsys,
        [
            "run",
            write_config(tmp_path / "cfg.toml"),
            "--out",
            tmp_path / "out",
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
            "--scheduler-timeout",
            "20",
        ],
    )
    assert status == 2 and "--scheduler" in err and "refused" in err, err
    assert time.perf_counter() - start < 10 and not (tmp_path / "out").exists()


# ---------------------------------------------------------------- no tracebacks


def too_long_cases(tmp_path, finished):
    config, result, long = write_config(tmp_path / "cfg.toml"), finished / "result.npz", tmp_path / TOO_LONG
    return [
        ["run", f"{long}.toml"],
        ["run", config, "--out", long],
        ["assess", config, f"{long}.csv"],
        ["assess", config, write_traverse(tmp_path / "w.csv"), "--envelope", f"{long}.csv"],
        ["envelope", f"{long}.toml"],
        ["envelope", "--out", long],
        ["plot", f"{long}.npz"],
        ["plot", result, "--out", long],
        ["export", f"{long}.npz", "--netcdf", tmp_path / "r.nc"],
        ["export", result, "--netcdf", f"{long}.nc"],
        ["calibrate", f"{long}.toml", tmp_path],
        ["calibrate", config, long],
        ["calibrate", config, tmp_path, "--out", long],
        ["init", f"{long}.toml"],
        ["run", config, "--calibration", f"{long}.csv"],
    ]


def test_a_name_too_long_is_one_message_in_every_command(finished, tmp_path, capsys):
    for args in too_long_cases(tmp_path, finished):
        status, err = outcome(capsys, args)
        assert status == 2 and "longer than the file system allows" in err, (args[:2], err)
        assert len(err.strip().splitlines()) == 1, err


def test_a_file_size_limit_is_one_message_and_the_run_resumes(run_cli, tmp_path, capsys):
    """ulimit -f below result.npz's size, above a checkpoint step's: exit 2, one message that says the steps are
    kept, no traceback; --resume (the limit lifted) finishes from them to the uninterrupted run's result."""
    config, out = write_config(tmp_path / "cfg.toml", short_study(2.0)), tmp_path / "out"
    limit = 200_000  # bytes: a step of this study is 90 kB, its result.npz 290 kB

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    done = subprocess.run(
        [sys.executable, "-m", "diffwear_ti.cli", "run", str(config), "--out", str(out), *QUICK],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=limited,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert "file-size limit" in done.stderr and "--resume" in done.stderr and str(out / "checkpoint") in done.stderr
    assert [p.name for p in sorted((out / "checkpoint").glob("step_*.npz"))] == ["step_00001.npz", "step_00002.npz"]
    status, err = outcome(capsys, ["run", config, "--out", out, "--resume", *QUICK])
    assert status == 0, err
    straight = tmp_path / "straight"
    assert run_cli("run", config, "--out", straight) == 0
    assert np.array_equal(
        StudyResult.load(out / "result.npz").profiles_m, StudyResult.load(straight / "result.npz").profiles_m
    )


def as_nobody(args, cwd):
    """The command line run as the unprivileged user nobody (root reads and writes everything): (status, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLCONFIGDIR=str(cwd), HOME=str(cwd), TI_SKIP_VERSION_CHECK="ON")
    done = subprocess.run(
        [
            "setpriv",
            "--reuid=65534",
            "--regid=65534",
            "--clear-groups",
            sys.executable,
            "-m",
            "diffwear_ti.cli",
            *map(str, args),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        env=env,
    )
    return done.returncode, done.stderr


@pytest.mark.skipif(
    os.geteuid() != 0 or not shutil.which("setpriv"), reason="needs root and setpriv to start a process as another user"
)
def test_what_a_user_may_not_read_or_write_is_one_message(finished):
    """As a user who may not: a config or a traverse that cannot be read, a result whose folder cannot be written
    (plot draws in place): exit 2 with one message each, no traceback, nothing written."""
    work = Path(tempfile.mkdtemp(prefix="diffwear-nobody-"))
    try:
        work.chmod(0o777)
        locked = work / "locked"
        locked.mkdir()
        shutil.copy(finished / "result.npz", locked / "result.npz")
        locked.chmod(0o755)  # root's: readable, not writable by nobody
        config = write_config(work / "cfg.toml")
        config.chmod(0o600)
        traverse = write_traverse(work / "w.csv")
        traverse.chmod(0o600)
        assess = assess_config(work / "assess.toml")
        assess.chmod(0o644)
        for args, said in (
            (["run", config, "--out", work / "o1"], "permission denied"),
            (["assess", assess, traverse, "--out", work / "o2"], "permission denied"),
            (["plot", locked / "result.npz"], "is not writable"),
        ):
            status, err = as_nobody(args, work)
            assert status == 2 and "Traceback" not in err and said in err, (args[0], err)
            assert len(err.strip().splitlines()) == 1, err
        assert sorted(p.name for p in locked.iterdir()) == ["result.npz"]
    finally:
        shutil.rmtree(work)


# ---------------------------------------------------------------- messages that are true


def test_plot_offers_only_what_it_has(finished, tmp_path, capsys):
    """plot into a folder of another run's outputs names --overwrite, not --resume (plot has none), and that works."""
    other = tmp_path / "other"
    other.mkdir()
    for name in ("written_by.txt", "metrics.csv"):
        shutil.copy(finished / name, other / name)
    status, err = outcome(capsys, ["plot", finished / "result.npz", "--out", other])
    assert status == 2 and "--overwrite" in err and "--resume" not in err, err
    assert outcome(capsys, ["plot", finished / "result.npz", "--out", other, "--overwrite"])[0] == 0
    assert (other / "metrics.csv").read_text() == (finished / "metrics.csv").read_text()


def test_a_file_that_is_no_npz_is_no_diffwear_result(tmp_path, capsys):
    text = tmp_path / "result.npz"
    text.write_text("position_mm,hardness_hv\n0,274\n")
    for args in (["plot", text], ["export", text, "--netcdf", tmp_path / "r.nc"]):
        status, err = outcome(capsys, args)
        assert status == 2 and "is not a diffwear result" in err and "pickle" not in err, err


def test_run_on_an_envelope_config_names_diffwear_envelope(tmp_path, capsys):
    config = tmp_path / "envelope.toml"
    assert main(["init", "--template", "envelope", str(config)]) == 0
    capsys.readouterr()  # init's own line names the command too
    status, err = outcome(capsys, ["run", config, "--out", tmp_path / "out"])
    assert status == 2 and f"diffwear envelope {config}" in err and not (tmp_path / "out").exists(), err


def test_an_empty_figure_workers_variable_is_the_default(monkeypatch):
    from diffwear_ti.report.figure_workers import WORKERS_ENV, worker_count

    monkeypatch.delenv(WORKERS_ENV, raising=False)
    default = worker_count(None)
    for empty in ("", "  "):
        monkeypatch.setenv(WORKERS_ENV, empty)
        assert worker_count(None) == default


def test_threads_are_bounded_as_workers_are(capsys):
    too_many = str(4 * (os.cpu_count() or 1) + 1)
    for flag in ("--threads", "--workers"):
        with pytest.raises(SystemExit):
            parser().parse_args(["run", flag, too_many])
        assert "4 a core" in capsys.readouterr().err
    assert parser().parse_args(["run", "--threads", str(4 * (os.cpu_count() or 1))]).threads == 4 * os.cpu_count()


def test_an_axis_takes_the_unit_its_key_declares():
    """A stiffness per rail seat (_n_m) is N/m, a torque (_n_m) N m: the key's declared unit, not its name's end."""
    from diffwear_ti.report.grids import key_axis

    assert key_axis("track.pad_stiffness_n_m") == ("pad stiffness (N/m)", 1.0)
    assert key_axis("track.ballast_stiffness_n_m") == ("ballast stiffness (N/m)", 1.0)
    assert key_axis("vehicle[0].tractive_torque_n_m") == ("tractive torque (N m)", 1.0)
    assert key_axis("variant.variation_length_m") == ("variation length lambda (mm)", 1e3)


def test_the_checkpoint_kept_after_a_finished_run_is_documented(finished):
    """The checkpoint stays after a run that finished (a --resume extends the run from it), and docs/outputs.md
    says so, and how to be rid of it."""
    assert sorted(p.name for p in (finished / "checkpoint").glob("step_*.npz")) == ["step_00001.npz"]
    row = next(
        line for line in (ROOT / "docs" / "outputs.md").read_text().splitlines() if line.startswith("| `checkpoint/` |")
    )
    assert "kept after a run that finished" in row and "remove the folder" in row


def test_the_manifest_lists_what_the_run_wrote(finished):
    """written_files.txt names every file and folder the run wrote (what --overwrite removes), and nothing else."""
    listed = set((finished / "written_files.txt").read_text().split())
    assert listed == {p.name for p in finished.iterdir()}
