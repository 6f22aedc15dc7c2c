"""The command line parses and calls: each command's flags reach its function in the commands layer by name (none
parsed and dropped, none the function needs missing), and a command called from Python does what the same
command line does."""

import dataclasses
import inspect

import pytest

from diffwear_ti.cli import main, parser
from diffwear_ti.commands.configs import default_study_data
from diffwear_ti.commands.init import cmd_init
from diffwear_ti.commands.options import RunOptions
from diffwear_ti.commands.run import cmd_run
from diffwear_ti.commands.start import start_up
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.errors import ParameterError

LEAST_ARGUMENTS = {
    "run": [],
    "assess": ["c.toml", "w.csv"],
    "envelope": [],
    "plot": ["result.npz"],
    "export": ["result.npz", "--netcdf", "r.nc"],
    "info": [],
    "calibrate": ["c.toml", "m.csv"],
    "init": ["c.toml"],
    "passage": ["c.toml", "--out", "o"],
}
"""Each command with its required arguments."""
NOT_PASSED = {"command", "strict", "figure_workers"}
"""Parsed values the command line keeps: the command's name, the retired --strict, and --figure-workers (the figure
processes it forks before Taichi, passed as RunOptions.figure_pool)."""


def commands():
    return {**start_up(), "init": cmd_init}


def test_every_command_of_the_parser_has_its_function():
    assert set(commands()) == set(LEAST_ARGUMENTS)


@pytest.mark.parametrize("name", sorted(LEAST_ARGUMENTS))
def test_every_flag_reaches_its_command(name):
    parameters = inspect.signature(commands()[name]).parameters
    given = set(vars(parser().parse_args([name, *LEAST_ARGUMENTS[name]])))
    taken = set(parameters) - {"options"}
    if "options" in parameters:
        taken |= {field.name for field in dataclasses.fields(RunOptions)} - {"figure_pool"}
    assert given - NOT_PASSED == taken
    assert {n for n, p in parameters.items() if p.default is inspect.Parameter.empty} <= given


def test_init_from_python_writes_what_the_command_line_writes(tmp_path):
    (tmp_path / "cli").mkdir()
    (tmp_path / "python").mkdir()
    assert main(["init", "--template", "envelope", str(tmp_path / "cli" / "study.toml")]) == 0
    assert cmd_init(tmp_path / "python" / "study.toml", "envelope") == 0
    assert (tmp_path / "python" / "study.toml").read_text() == (tmp_path / "cli" / "study.toml").read_text()
    with pytest.raises(ParameterError, match="already exists"):
        cmd_init(tmp_path / "python" / "study.toml", "envelope")


def test_run_options_from_python_are_the_flags(tmp_path, capsys):
    """--unit-variants without a cluster is refused alike from the command line and from RunOptions."""
    config = tmp_path / "study.toml"
    config.write_text(toml_text(default_study_data()))
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--unit-variants", "2"]) == 2
    assert "--unit-variants" in capsys.readouterr().err
    with pytest.raises(ParameterError) as refused:
        cmd_run(config, RunOptions(out=out, unit_variants=2))
    assert refused.value.key == "--unit-variants"
    assert not out.exists()
