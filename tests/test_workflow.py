"""runs.workflow.Workflow, the order every command that writes files keeps, on its own (no engine): the folder
checked before anything is written, opened with its config.toml, each output recorded in the manifest before it
is written, and a folder of another command's outputs refused, then cleared of them on --overwrite."""

import pytest

from diffwear_ti.core.errors import ParameterError
from diffwear_ti.runs.workflow import Workflow


def manifest(out):
    return (out / "written_files.txt").read_text().split()


def test_each_output_is_recorded_before_it_is_written(tmp_path):
    out = tmp_path / "out"
    flow = Workflow("run", out)
    flow.check_folder("x = 1\n")
    assert not out.exists()
    flow.open("x = 1\n", planned=["checkpoint"])
    assert (out / "config.toml").read_text() == "x = 1\n" and (out / "written_by.txt").read_text() == "run\n"

    def fails(path):
        raise OSError(28, "No space left on device", str(path))

    with pytest.raises(OSError):
        flow.write("result.npz", fails)
    assert manifest(out) == ["written_by.txt", "written_files.txt", "config.toml", "checkpoint", "result.npz"]
    assert flow.write("metrics.csv", lambda path: path.write_text("a\n")) == out / "metrics.csv"
    assert manifest(out)[-1] == "metrics.csv" and (out / "metrics.csv").read_text() == "a\n"


def test_another_commands_folder_is_refused_then_cleared_on_overwrite(tmp_path):
    out = tmp_path / "out"
    first = Workflow("run", out)
    first.open("x = 1\n")
    first.write("metrics.csv", lambda path: path.write_text("a\n"))
    with pytest.raises(ParameterError) as refused:
        Workflow("envelope", out).check_folder("y = 2\n")
    assert refused.value.key == "--out" and "diffwear run" in str(refused.value)
    again = Workflow("envelope", out, overwrite=True)
    again.check_folder("y = 2\n")
    again.open("y = 2\n")
    assert sorted(p.name for p in out.iterdir()) == ["config.toml", "written_by.txt", "written_files.txt"]
    assert (out / "config.toml").read_text() == "y = 2\n"


def test_a_disk_error_says_what_is_kept(tmp_path):
    flow = Workflow("run", tmp_path / "out")
    err = flow.write_error(OSError(28, "No space left on device", "result.npz"))
    assert isinstance(err, ParameterError) and err.key == "--out" and str(flow.checkpoint) in str(err)
    other = OSError(2, "No such file or directory")
    assert flow.write_error(other) is other
