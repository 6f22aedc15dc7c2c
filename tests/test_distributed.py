"""Work units on a Dask cluster: the same bits as one process, through lost workers and restarted drivers."""

import os
import signal
import threading
import time

import pytest
from interrupts import sigint_as_a_terminal_has_it
from same_result import assert_same_result

from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.errors import ParameterError

pytest.importorskip("distributed")


def sweep_data(mgt):
    """Four weld repairs (a sweep over lambda): four variants of one engine group."""
    data = default_study_data()
    data["study"] = {"total_mgt": mgt}
    data["sweep"] = {"variant.variation_length_m": [0.03, 0.05, 0.07, 0.09]}
    return data


@pytest.fixture(scope="module")
def one_process(taichi_cpu):
    """The sweep run in this process, 3 MGT and 4 MGT: the results every cluster run must equal bit for bit."""
    from diffwear_ti.runs.runner import run_configs

    return {mgt: run_configs(sweep_data(mgt)) for mgt in (3.0, 4.0)}


@pytest.fixture(scope="module")
def client():
    """Two one-thread workers, shared by the module's cluster tests (each worker starts Taichi and compiles the
    kernels once; the workers a test kills are replaced by Dask's nannies)."""
    from diffwear_ti.runs.distributed import close, local_cluster

    c = local_cluster(2, threads_per_worker=1)
    yield c
    close(c)


def test_units_on_two_workers_equal_one_process(client, one_process, tmp_path):
    """One variant a unit, four units on two one-thread workers (the test process runs two Taichi threads):
    profiles, wear, metrics and diagnostics equal the single-process run bit for bit, in the sweep's order."""
    from diffwear_ti.runs.runner import run_configs

    result = run_configs(sweep_data(3.0), client=client, unit_variants=1, checkpoint_dir=tmp_path / "ckpt")
    assert_same_result(result, one_process[3.0])
    assert result.swept == one_process[3.0].swept
    assert sorted(p.name for p in (tmp_path / "ckpt" / "units").iterdir()) == [
        "split.json",
        "unit_0000",
        "unit_0001",
        "unit_0002",
        "unit_0003",
    ]


def test_cli_workers_writes_the_one_process_result(one_process, tmp_path):
    """diffwear run --workers 2 --threads 1: exit 0, and its result.npz is the one-process result."""
    from diffwear_ti.results.result import StudyResult

    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(sweep_data(3.0)))
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--workers", "2", "--threads", "1"]) == 0
    assert_same_result(StudyResult.load(out / "result.npz"), one_process[3.0])
    assert (out / "metrics.csv").is_file() and (out / "checkpoint" / "units" / "split.json").is_file()


def test_workers_killed_mid_run_same_result(client, one_process, tmp_path):
    """Both workers are SIGKILLed once a unit has checkpointed its second step: Dask starts new workers, the
    units run again from their checkpoints, and the result is still the one of a run never interrupted."""
    from diffwear_ti.runs.runner import run_configs

    checkpoint = tmp_path / "ckpt"
    pids = list(client.run(os.getpid).values())
    killed = []

    def kill_when_a_unit_is_under_way():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list(checkpoint.glob("units/unit_*/step_00002.npz")):
            time.sleep(0.02)
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        killed.append(time.monotonic() < deadline)

    killer = threading.Thread(target=kill_when_a_unit_is_under_way, daemon=True)
    killer.start()
    result = run_configs(sweep_data(3.0), client=client, unit_variants=2, checkpoint_dir=checkpoint)
    killer.join()
    assert killed == [True]
    assert set(client.run(os.getpid).values()).isdisjoint(pids)  # new worker processes did the rest
    assert_same_result(result, one_process[3.0])


def test_driver_resume_skips_finished_units_and_extends(client, one_process, tmp_path):
    """A cluster run of 3 MGT with one unit's kept result then removed (as if the driver died before it came
    back). Resumed: the three finished units are read back, not run, and the fourth reads its checkpointed
    steps back. Resumed again with total_mgt 4: every unit extends its steps by one MGT. Both results equal the
    one-process runs bit for bit, and the split recorded first is kept though another one is asked for."""
    from diffwear_ti.runs.runner import run_configs

    checkpoint = tmp_path / "ckpt"
    run_configs(sweep_data(3.0), client=client, unit_variants=1, checkpoint_dir=checkpoint)
    (checkpoint / "units" / "unit_0002" / "result.npz").unlink()
    said = []
    again = run_configs(
        sweep_data(3.0), client=client, unit_variants=3, checkpoint_dir=checkpoint, resume=True, log=said.append
    )
    assert_same_result(again, one_process[3.0])
    assert any("4 unit(s)" in line and "3 finished before" in line for line in said), said
    longer = run_configs(sweep_data(4.0), client=client, unit_variants=3, checkpoint_dir=checkpoint, resume=True)
    assert_same_result(longer, one_process[4.0])
    assert len(list(checkpoint.glob("units/unit_*/step_00004.npz"))) == 4


def monte_carlo_plan(seeds, cases):
    from diffwear_ti.runs.sweep import plan

    data = default_study_data()
    data["traffic"] = {"samples_per_vehicle": 2, "speed_cv": 0.1}
    data["sweep"] = {"traffic.seed": list(range(1, seeds + 1))}
    data["case"] = [dict(name=f"l{k}", **{"variant.variation_length_m": 0.03 + 0.01 * k}) for k in range(cases)]
    return plan(data)


@pytest.mark.parametrize("workers, expected", [(1, [3, 3]), (2, [3, 3]), (4, [2, 1, 2, 1])])
def test_units_keep_the_variants_of_a_traffic_draw_together(workers, expected):
    """Three weld variants x two traffic seeds: the variants of one seed draw the same passages (and share
    their run-ins in a launch), so a unit holds whole seeds while there are enough to go round; with more
    workers than seeds each seed is cut in pieces. Every combination lands in exactly one unit."""
    from diffwear_ti.runs.distributed import split_units, unit_sizes

    run_plan = monte_carlo_plan(seeds=2, cases=3)
    units = split_units(run_plan, unit_sizes(run_plan, threads_per_worker=1, workers=workers))
    assert [len(u.variant_configs) for u in units] == expected
    for unit in units:
        assert len({c.traffic.seed for c in unit.variant_configs}) == 1
        assert [v.name for v in unit.base.variants] == [c.variants[0].name for c in unit.variant_configs]
    assert sorted(i for u in units for i in u.indices) == list(range(6))


def test_cli_flags_refused_before_anything_runs(tmp_path, capsys):
    """--unit-variants without a cluster, a cluster resume of a one-process checkpoint and the reverse: exit 2,
    one line naming the flag."""
    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(sweep_data(1.0)))
    assert main(["run", str(config), "--out", str(tmp_path / "a"), "--unit-variants", "2"]) == 2
    assert "--unit-variants" in capsys.readouterr().err
    one = tmp_path / "one" / "checkpoint"
    one.mkdir(parents=True)
    (one / "step_00001.npz").write_bytes(b"")
    (one.parent / "config.toml").write_text("")
    assert main(["run", str(config), "--out", str(one.parent), "--resume", "--workers", "2"]) == 2
    assert "without --workers" in capsys.readouterr().err
    cluster = tmp_path / "cl" / "checkpoint" / "units"
    cluster.mkdir(parents=True)
    (cluster / "split.json").write_text('{"unit_variants": [1]}')
    (cluster.parent.parent / "config.toml").write_text("")
    assert main(["run", str(config), "--out", str(cluster.parent.parent), "--resume"]) == 2
    assert "with --workers or --scheduler" in capsys.readouterr().err


def test_missing_extra_named(monkeypatch):
    """Without Dask installed, --workers is refused with the extra to install."""
    import sys

    from diffwear_ti.runs.distributed import EXTRA, require_dask

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ParameterError, match="--workers") as err:
        require_dask("--workers")
    assert EXTRA in str(err.value) and 'pip install "dask[distributed]"' in EXTRA


def test_a_port_that_is_no_scheduler_is_refused_within_the_timeout(short_study, tmp_path, capsys):
    """--scheduler to a port that accepts and stays silent: exit 2 naming --scheduler after --scheduler-timeout
    seconds, not a hang (a Client waits minutes there); the config is checked first, nothing is written."""
    import socket
    import threading
    import time

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []
    threading.Thread(target=lambda: [held.append(server.accept()) for _ in range(4)], daemon=True).start()
    config = tmp_path / "cfg.toml"
    data = short_study(1.0)
    config.write_text(toml_text(data))
    start = time.perf_counter()
    out = tmp_path / "out"
    status = main(
        [
            "run",
            str(config),
            "--out",
            str(out),
            "--scheduler",
            f"tcp://127.0.0.1:{server.getsockname()[1]}",
            "--scheduler-timeout",
            "2",
        ]
    )
    took = time.perf_counter() - start
    err = capsys.readouterr().err
    server.close()
    assert status == 2 and "--scheduler" in err and "within 2 s" in err and "Traceback" not in err, err
    assert took < 30 and not out.exists()


def test_ctrl_c_on_a_local_cluster_is_one_line(tmp_path):
    """Ctrl-C in a terminal reaches the whole process group, Dask's worker processes too: the driver answers
    with its one line and exit 130; no worker prints a traceback and no nanny a warning as they are closed."""
    import subprocess
    import sys

    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(sweep_data(300.0)))  # long enough that the workers are mid-kernel
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "diffwear_ti.cli",
            "run",
            str(config),
            "--out",
            str(tmp_path / "out"),
            "--workers",
            "2",
            "--threads",
            "1",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=sigint_as_a_terminal_has_it,  # noqa: PLW1509  # the test is one thread
    )
    deadline = time.monotonic() + 60
    while not (tmp_path / "out" / "checkpoint" / "units" / "split.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # the units are running
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "WARNING" not in err and "interrupted" in err, err
