"""Checkpoints that a kill, a damaged file or a gap cannot turn into a wrong result; resume and extension."""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from interrupts import python_sigint_handler, sigint_as_a_terminal_has_it

from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.config.study_config import Config, toml_text
from diffwear_ti.study.checkpoint import FAULT_KILL_ENV, Checkpoint


def study_data(mgt):
    data = default_study_data()
    data["study"] = {"total_mgt": mgt}
    data["variant"][0]["variation_length_m"] = 0.05
    return data


@pytest.fixture(scope="module")
def straight(taichi_cpu):
    """The uninterrupted 5 MGT run, the reference every resumed run must equal bit for bit."""
    from diffwear_ti.study.run import run_study

    return run_study(Config.from_dict(study_data(5.0)))


def cli_run(config, out, *extra, env=None):
    return subprocess.run(
        [sys.executable, "-m", "diffwear_ti.cli", "run", str(config), "--out", str(out), "--threads", "2", *extra],
        capture_output=True,
        text=True,
        env=env,
    )


def test_kill_while_writing_a_step_then_resume(tmp_path, straight):
    """The process kills itself (SIGKILL) in the middle of writing step 3: the partial file matches no step,
    and --resume continues from step 2 to the same result as the run that was never interrupted."""
    from diffwear_ti.results.result import StudyResult

    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(study_data(5.0)))
    out = tmp_path / "out"
    killed = cli_run(config, out, env=dict(os.environ, **{FAULT_KILL_ENV: "3"}))
    assert killed.returncode == -signal.SIGKILL
    ckpt = out / "checkpoint"
    assert sorted(p.name for p in ckpt.glob("step_*.npz")) == ["step_00001.npz", "step_00002.npz"]
    assert list(ckpt.glob(".step_00003.*.partial.npz"))  # the torn write, outside the pattern
    resumed = cli_run(config, out, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    result = StudyResult.load(out / "result.npz")
    assert np.array_equal(result.profiles_m, straight.profiles_m)
    assert np.array_equal(result.metrics["vertical_deviation_mm"], straight.metrics["vertical_deviation_mm"])


def test_random_kills_then_resume(taichi_cpu, tmp_path):
    """SIGKILL three times at a random moment a few steps into the run (mid-run, wherever it is: computing,
    writing, between steps), resuming each time, then once more to the end: the same result, bit for bit."""
    import time

    from diffwear_ti.results.result import StudyResult
    from diffwear_ti.study.run import run_study

    straight20 = run_study(Config.from_dict(study_data(20.0)))  # 3 kills of at most 5 steps leave 5 to run
    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(study_data(20.0)))
    out = tmp_path / "out"
    rng = np.random.default_rng(5)
    kills = 0
    for attempt in range(3):
        before = len(list((out / "checkpoint").glob("step_*.npz"))) if out.exists() else 0
        proc = subprocess.Popen(
            [sys.executable, "-m", "diffwear_ti.cli", "run", str(config), "--out", str(out), "--threads", "2"]
            + (["--resume"] if attempt else []),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        target = before + int(rng.integers(1, 6))
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if len(list((out / "checkpoint").glob("step_*.npz"))) >= target:
                time.sleep(float(rng.uniform(0.0, 0.03)))
                break
            time.sleep(0.002)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
    assert kills == 3
    assert cli_run(config, out, "--resume").returncode == 0
    assert np.array_equal(StudyResult.load(out / "result.npz").profiles_m, straight20.profiles_m)


def checkpointed(tmp_path, steps):
    from diffwear_ti.study.run import run_study

    folder = tmp_path / "ckpt"
    run_study(Config.from_dict(study_data(5.0)), checkpoint_dir=folder, stop_after_steps=steps, log=lambda m: None)
    return folder


@pytest.mark.parametrize("damage", ["truncated", "deleted", "foreign"])
def test_a_damaged_or_missing_middle_step_is_not_spliced(tmp_path, straight, damage):
    """Step 2 of 4 truncated, deleted or replaced by a foreign file: resume says so, sets the later steps aside
    and recomputes from step 1, never joining step 1 to step 3."""
    from diffwear_ti.study.run import run_study

    folder = checkpointed(tmp_path, 4)
    step2 = folder / "step_00002.npz"
    if damage == "truncated":
        step2.write_bytes(step2.read_bytes()[:300])
    elif damage == "deleted":
        step2.unlink()
    else:
        np.savez(step2, mgt=np.array(2.0))
    messages = []
    resumed = run_study(Config.from_dict(study_data(5.0)), checkpoint_dir=folder, resume=True, log=messages.append)
    if damage != "deleted":
        assert any("step_00002.npz" in m and "continuing from step 1" in m for m in messages), messages
    assert messages[-1] == "resuming from step 1 of 5 (1 of 5 MGT)", messages
    assert np.array_equal(resumed.profiles_m, straight.profiles_m)
    assert [p.name for p in sorted(folder.glob("step_*.npz"))] == [f"step_0000{k}.npz" for k in range(1, 6)]


def test_resume_names_the_keys_that_differ_and_leaves_the_folder(run_cli, tmp_path, capsys):
    """A refused --resume names what differs and writes nothing: config.toml is the original run's."""
    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(study_data(2.0)))
    out = tmp_path / "out"
    assert run_cli("run", config, "--out", out) == 0
    original = (out / "config.toml").read_text()
    other = study_data(2.0)
    other["variant"][0]["magnitude_hv"] = 120.0
    config.write_text(toml_text(other))
    capsys.readouterr()
    assert run_cli("run", config, "--out", out, "--resume") == 2
    err = capsys.readouterr().err
    assert "magnitude_hv (140.0 in the checkpoint, 120.0 now" in err
    assert (out / "config.toml").read_text() == original


def test_a_run_is_extended_to_more_mgt(run_cli, tmp_path, straight, capsys):
    """--resume with a larger study.total_mgt continues the run: 3 MGT, then extended to 5, equals 5 straight."""
    from diffwear_ti.results.result import StudyResult

    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(study_data(3.0)))
    out = tmp_path / "out"
    assert run_cli("run", config, "--out", out) == 0
    config.write_text(toml_text(study_data(5.0)))
    capsys.readouterr()
    assert run_cli("run", config, "--out", out, "--resume") == 0
    assert "the run is extended" in capsys.readouterr().err
    assert np.array_equal(StudyResult.load(out / "result.npz").profiles_m, straight.profiles_m)


def test_step_files_carry_their_number_and_checksum(tmp_path):
    folder = checkpointed(tmp_path, 2)
    with np.load(folder / "step_00002.npz") as d:
        assert int(d["step"]) == 2 and len(str(d["checksum"])) == 64
    loaded = Checkpoint(folder, [Config.from_dict(study_data(5.0)).to_dict()]).load()
    assert len(loaded) == 2 and "checksum" not in loaded[0]


@pytest.mark.parametrize("after_s", [0.3, 1.0, 2.0, 3.5])
def test_ctrl_c_at_any_moment_exits_130_with_one_line(taichi_cpu, tmp_path, straight, after_s):
    """SIGINT to the run's process group, as a terminal's Ctrl-C sends it, during start-up (imports, Taichi, the
    track model), the checks or the run: exit 130, one line, no traceback, from the run or its figure workers."""
    import time

    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(study_data(300.0)))  # long enough that no machine finishes before the signal
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "diffwear_ti.cli",
            "run",
            str(config),
            "--out",
            str(tmp_path / "out"),
            "--threads",
            "2",
            "--figure-workers",
            "2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=sigint_as_a_terminal_has_it,  # noqa: PLW1509  # the test is one thread
    )
    time.sleep(after_s)
    if proc.poll() is not None:
        pytest.skip("the run finished before the interrupt")
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if "_get_module_details" in err:  # a loaded machine: it came while Python itself imported the package
        pytest.skip("the interrupt came before the command line's first line ran")
    # 0: the interrupt was lost and the run went on. -SIGINT: CPython ends a process by SIGINT (a shell's 130
    # too) when a KeyboardInterrupt passed through code it ran from a string (a dataclass's generated
    # methods, while a module imports), even one caught later
    assert proc.returncode in (130, -signal.SIGINT), err
    assert "Traceback" not in err and "interrupted" in err


def test_held_interrupts_raise_after_the_block():
    """Ctrl-C inside a held block (imports of kernel modules, compiles, where Taichi's bare excepts would
    swallow it) is raised as the block ends, not inside it and not lost; outside the block SIGINT is back
    to Python's handler. The test installs that handler itself: a suite started in the background inherits
    SIGINT ignored."""
    with python_sigint_handler():
        held_interrupts_raise_after_the_block()


def held_interrupts_raise_after_the_block():
    import time

    from diffwear_ti.engine.backend import held_interrupts

    reached_end = False
    with pytest.raises(KeyboardInterrupt), held_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)  # the handler has run by now
        reached_end = True
    assert reached_end
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with held_interrupts():  # no interrupt: nothing raised
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a process that ignores SIGINT goes on ignoring it
    with held_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


def test_a_key_that_differs_in_every_variant_is_named_once():
    """A resume refusal over a sweep names each differing key once, with the first variant and how many more."""
    from diffwear_ti.config.compare import config_differences

    saved = [
        {"rail": {"hardness_hv": 274.0}, "variant": [{"name": f"v{i}", "magnitude_hv": float(i)}]} for i in range(5)
    ]
    now = [
        {"rail": {"hardness_hv": 300.0}, "variant": [{"name": f"v{i}", "magnitude_hv": float(i) + (i == 3)}]}
        for i in range(5)
    ]
    refused, extended = config_differences(saved, now)
    assert refused == [
        "rail.hardness_hv (274.0 in the checkpoint, 300.0 now; variant v0 and 4 more)",
        "variant[0].magnitude_hv (3.0 in the checkpoint, 4.0 now; variant v3)",
    ]
    assert not extended


def test_a_checkpoint_from_before_a_key_existed_resumes():
    """A checkpoint written before a key was added (wear.coefficient_scale) holds that key's default: no
    difference; the key set to another value now is one."""
    from diffwear_ti.commands.configs import default_study_data
    from diffwear_ti.config.compare import config_differences
    from diffwear_ti.config.study_config import Config

    now = Config.from_dict(default_study_data()).to_dict()
    old = {k: dict(v) if isinstance(v, dict) else v for k, v in now.items()}
    del old["wear"]["coefficient_scale"]
    assert config_differences([old], [now]) == ([], False)
    changed = {**now, "wear": {**now["wear"], "coefficient_scale": 2.0}}
    refused, _ = config_differences([old], [changed])
    assert refused == ["wear.coefficient_scale (1.0 in the checkpoint, 2.0 now; variant weld_repair_lambda70_delta140)"]


def test_a_resume_after_an_input_file_was_edited_is_refused(run_cli, tmp_path, capsys):
    """The audit's case: a traverse's header changed between the runs (hardness_hv to hardness_hbw) and the resumed
    result mixed steps from two hardness profiles, exit 0. inputs.json holds each file's SHA-256 (read back here):
    an edited file is refused naming it, and the run resumes once the file is restored."""
    traverse = tmp_path / "weld_A.csv"
    shutil.copy(Path(__file__).resolve().parents[1] / "studies" / "welds" / "weld_A.csv", traverse)
    data = study_data(1.0)
    data["variant"] = [
        {"name": "weld_A", "hardness_model": "csv", "hardness_csv": "weld_A.csv", "csv_positions": "weld"}
    ]
    config = tmp_path / "cfg.toml"
    config.write_text(toml_text(data))
    out = tmp_path / "out"
    assert run_cli("run", config, "--out", out) == 0
    recorded = json.loads((out / "checkpoint" / "inputs.json").read_text())
    assert recorded == {str(traverse.resolve()): hashlib.sha256(traverse.read_bytes()).hexdigest()}
    original = traverse.read_text()
    traverse.write_text(original.replace("hardness_hv", "hardness_hbw"))
    capsys.readouterr()
    assert run_cli("run", config, "--out", out, "--resume") == 2
    err = capsys.readouterr().err
    assert "weld_A.csv has changed since the checkpoint's steps were computed from it" in err
    traverse.write_text(original)
    assert run_cli("run", config, "--out", out, "--resume") == 0


def test_a_checkpoint_without_inputs_json_resumes(tmp_path):
    """A checkpoint written before the input files were recorded is resumed as before: nothing to compare."""
    configs = [Config.from_dict(study_data(1.0)).to_dict()]
    checkpoint = Checkpoint(tmp_path, configs)
    checkpoint.start(resume=False)
    (tmp_path / "inputs.json").unlink()
    assert Checkpoint(tmp_path, configs).check_configs()
