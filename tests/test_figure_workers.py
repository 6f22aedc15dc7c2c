"""The figures drawn by a run's worker processes (report.figure_workers) are the files plot_all writes in one
process, and the flag and the environment variable that set how many are checked."""

import os
import subprocess
import sys

import pytest

from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.report import figure_workers
from diffwear_ti.report.figure_workers import WORKERS_ENV, FigureWorkers, usable_cores, worker_count
from diffwear_ti.report.figures import plot_all
from diffwear_ti.results.result import StudyResult

RUN_FILES = {"result.npz", "config.toml", "written_by.txt", "written_files.txt"}
"""What a run writes besides its tables and figures."""


def files_of(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name not in RUN_FILES}


def test_figures_drawn_by_workers_are_the_files_drawn_in_one_process(tmp_path, monkeypatch):
    """A 2 x 1 sweep run in a new process with two figure workers, against plot_all of its saved result in this
    one: the same files, byte for byte (the PDFs' creation date fixed by SOURCE_DATE_EPOCH)."""
    data = default_study_data()
    data["study"] = {"total_mgt": 1.0}
    data["sweep"] = {"variant.variation_length_m": [0.03, 0.07]}
    config = tmp_path / "sweep.toml"
    config.write_text(toml_text(data))
    env = {k: v for k, v in os.environ.items() if k != WORKERS_ENV}
    env["SOURCE_DATE_EPOCH"] = "0"
    out = tmp_path / "run"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "diffwear_ti.cli",
            "run",
            str(config),
            "--out",
            str(out),
            "--threads",
            "2",
            "--figure-workers",
            "2",
        ],
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    plot_all(StudyResult.load(out / "result.npz"), tmp_path / "here")
    drawn, here = files_of(out), files_of(tmp_path / "here")
    assert {"profiles.png", "profiles.pdf", "metrics.png", "metrics.pdf", "metrics.csv"} <= set(drawn)
    assert sorted(drawn) == sorted(here)
    assert [name for name in drawn if drawn[name] != here[name]] == []


def test_no_worker_is_forked_where_taichi_runs(taichi_cpu, tmp_path):
    """After Taichi has started in the process (its threads), the figures are drawn in it, not by forks."""
    assert not figure_workers.can_fork()
    with FigureWorkers(2) as workers:
        assert workers.pool is None


def test_the_worker_count_from_the_flag_and_the_environment(monkeypatch):
    monkeypatch.delenv(WORKERS_ENV, raising=False)
    assert worker_count(None) == (2 if usable_cores() >= 2 else 0)
    assert worker_count(0) == 0 and worker_count(1) == 1
    monkeypatch.setenv(WORKERS_ENV, "1")
    assert worker_count(None) == 1
    assert worker_count(0) == 0  # the flag wins
    for text in ("-1", "two", "1.5"):
        monkeypatch.setenv(WORKERS_ENV, text)
        with pytest.raises(ParameterError, match=WORKERS_ENV):
            worker_count(None)
    monkeypatch.setenv(WORKERS_ENV, "")  # set but empty: the default, as unset
    assert worker_count(None) == (2 if usable_cores() >= 2 else 0)
    with pytest.raises(ParameterError, match="--figure-workers.*at most"):
        worker_count(2 * usable_cores() + 1)


def test_a_bad_figure_worker_count_is_refused_before_anything_runs(tmp_path, capsys):
    from diffwear_ti.cli import main

    out = tmp_path / "out"
    assert main(["run", "--out", str(out), "--figure-workers", "many"]) == 2
    assert "--figure-workers" in capsys.readouterr().err
    assert main(["run", "--out", str(out), "--figure-workers", str(2 * usable_cores() + 1)]) == 2
    assert "--figure-workers" in capsys.readouterr().err and not out.exists()
