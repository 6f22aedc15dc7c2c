"""diffwear init: every template is written, parses, is accepted by its command's reader and runs (cut down to a
short life); every key it writes sits under its declared documentation; the file is refused where it exists, where
its folder is missing, for an unknown template; and init starts no Taichi."""

import csv
import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from diffwear_ti.answers.assess import assessment_data, weld_files
from diffwear_ti.answers.envelope import scan_configs
from diffwear_ti.cli import main
from diffwear_ti.commands.configs import default_study_data, read_study
from diffwear_ti.config import groups, variant, vehicle
from diffwear_ti.config.envelope import Envelope, read_envelope
from diffwear_ti.config.study_config import Config, load_config, toml_text
from diffwear_ti.results.result import StudyResult
from diffwear_ti.runs.sweep import plan

TEMPLATES = ("weld", "envelope", "assess", "monte_carlo")
WELDS = Path(__file__).parent.parent / "studies" / "welds"
DECLARED = (
    groups.Rail,
    groups.Track,
    groups.Section,
    vehicle.Vehicle,
    groups.Contact,
    groups.WearLaw,
    groups.Numerics,
    groups.Study,
    groups.Traffic,
    groups.Plasticity,
    variant.Variant,
    Envelope,
)


def written(tmp_path, template, name="case.toml"):
    """The path of a config ``diffwear init`` wrote from ``template`` (its exit status checked)."""
    path = tmp_path / name
    assert main(["init", "--template", template, str(path)]) == 0
    return path


def uncommented_sweep(text):
    """The text with its commented-out [sweep] block (the file's last) switched on, as a user would."""
    if "\n# [sweep]\n" not in text:
        return text
    before, after = text.split("\n# [sweep]\n", 1)
    return before + "\n[sweep]\n" + "\n".join(line[2:] for line in after.splitlines()) + "\n"


def key_comments(text):
    """(table, key, comment) of every key line: the comment is the '#' lines right above it, joined by spaces."""
    table, notes, out = None, [], []
    for line in text.splitlines():
        if line.startswith("["):
            table, notes = line.strip("[]"), []
        elif line.startswith("#"):
            notes.append(line[1:].strip())
        elif "=" in line:
            out.append((table, line.split("=", 1)[0].strip().strip('"'), " ".join(notes)))
            notes = []
        else:
            notes = []
    return out


def count_keys(data):
    return sum(len(t) for v in data.values() for t in (v if isinstance(v, list) else [v]))


@pytest.mark.parametrize("template", TEMPLATES)
def test_every_key_sits_under_its_declared_documentation(tmp_path, capsys, template):
    """The comment above every key (those of the commented-out sweep too) is the key's declared documentation, a
    choice's allowed values included; every key of the parsed file is one of those lines."""
    text = uncommented_sweep(written(tmp_path, template).read_text())
    capsys.readouterr()
    declared = {f"{group.SECTION}.{f.name}": f.metadata for group in DECLARED for f in dataclasses.fields(group)}
    keys = key_comments(text)
    assert len(keys) == count_keys(tomllib.loads(text))
    for table, key, note in keys:
        meta = declared[key if table == "sweep" else f"{table}.{key}"]
        assert note == meta["doc"], (table, key)
        shown = [c for c in meta.get("choices", ()) if c != "" and not isinstance(c, bool)]
        assert all(repr(c) in note for c in shown), (table, key)
    assert "docs/keys.md" in text.split("\n\n", 1)[0]  # the opening says where every other key is


@pytest.mark.parametrize("template", TEMPLATES)
def test_templates_are_accepted_by_their_command(tmp_path, capsys, template):
    """Parsed by tomllib and read by the command's own reader into the plan it would run."""
    path = written(tmp_path, template)
    capsys.readouterr()
    tomllib.loads(path.read_text())
    data, source = read_study(path)
    if template == "envelope":
        data, env = read_envelope(data, source)
        scan, _, variant_configs, _ = scan_configs(Config.from_dict(data, source=source), env)
        assert len(variant_configs) == len(scan) == len(env.magnitudes_hv) * env.scan_points
        return
    if template == "assess":
        data = assessment_data(data, weld_files([WELDS]), source)
    run_plan = plan(data, source)
    expected = {"weld": 1, "assess": len(weld_files([WELDS])), "monte_carlo": 8}[template]
    assert run_plan.n_variants == expected


def test_weld_template_is_the_default_study(tmp_path, capsys):
    """The keys the weld template leaves out take the values of the paper's full parameter set: its config is the
    built-in default study's (but for the vehicles' informative profile names); its sweep, switched on, runs
    lambda = 10 and 70 mm."""
    text = written(tmp_path, "weld").read_text()
    capsys.readouterr()
    ours = Config.from_dict(tomllib.loads(text))
    default = Config.from_dict(default_study_data())
    unnamed = tuple(dataclasses.replace(v, profile="") for v in default.vehicles)
    assert ours == default.replace(vehicles=unnamed)
    swept = plan(tomllib.loads(uncommented_sweep(text)))
    assert [c.variants[0].variation_length_m for c in swept.configs] == [0.01, 0.07]


def cut_down(path, template, tmp_path):
    """A copy of the written config with a 1 MGT life (the envelope: one Delta, a 3-point scan, one round; the
    Monte Carlo sweep: its first 2 seeds), and the command that runs it."""
    data = tomllib.loads(path.read_text())
    if template == "envelope":
        data["envelope"].update(service_life_mgt=1.0, magnitudes_hv=[140.0], scan_points=3, length_tolerance_m=0.09)
    else:
        data["study"]["total_mgt"] = 1.0
    if template == "monte_carlo":
        data["sweep"]["traffic.seed"] = data["sweep"]["traffic.seed"][:2]
    copy = tmp_path / "short.toml"
    copy.write_text(toml_text(data))
    command = {"envelope": ["envelope", str(copy)], "assess": ["assess", str(copy), str(WELDS / "weld_A.csv")]}
    return command.get(template, ["run", str(copy)])


@pytest.mark.parametrize("template", TEMPLATES)
def test_templates_run(run_cli, tmp_path, capsys, template):
    """Each template, cut to a short life, runs to its outputs (exit 0): the weld repair's profile has worn
    unevenly, the Monte Carlo seeds drew different traffic, the assessed weld has its row, the envelope its
    Delta."""
    path = written(tmp_path, template)
    out = tmp_path / "out"
    assert run_cli(*cut_down(path, template, tmp_path), "--out", out) == 0, capsys.readouterr().err
    capsys.readouterr()
    if template == "envelope":
        with open(out / "envelope.csv", newline="") as fh:
            rows = [r for r in csv.DictReader(fh)]
        assert [float(r["magnitude_hv"]) for r in rows] == [140.0]
        return
    result = StudyResult.load(out / "result.npz")
    assert result.mgt[-1] == 1.0
    assert np.all(np.ptp(result.profiles_m[-1], axis=-1) > 0)  # the hardness varies along the rail: it wore unevenly
    if template == "monte_carlo":
        assert not np.array_equal(result.profiles_m[-1, 0], result.profiles_m[-1, 1])
    if template == "assess":  # its rail is given by its grade: the run's config.toml reads back to its config
        with open(out / "assessment.csv", newline="") as fh:
            assert [r["weld"] for r in csv.DictReader(fh)] == ["weld_A"]
        assert result.config.rail.grade == "R260" and load_config(out / "config.toml") == result.config


def test_an_existing_file_is_refused_unless_overwrite(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text("# my own config\n")
    assert main(["init", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "FILE" in err and "already exists" in err and "Traceback" not in err
    assert path.read_text() == "# my own config\n"
    assert main(["init", "--template", "assess", "--overwrite", str(path)]) == 0
    assert "grade" in tomllib.loads(path.read_text())["rail"]


@pytest.mark.parametrize(
    "case, reason",
    [("missing_folder", "does not exist"), ("folder", "is a folder"), ("unwritable_folder", "not writable")],
)
def test_a_file_that_cannot_be_written_is_refused(tmp_path, capsys, case, reason):
    """A missing folder, a folder given as FILE, a folder no file can be made in (/proc: whatever the user, root
    too), even with --overwrite."""
    if case == "unwritable_folder" and not Path("/proc/self").is_dir():
        pytest.skip("needs Linux's /proc")
    path = {
        "missing_folder": tmp_path / "nowhere" / "case.toml",
        "folder": tmp_path,
        "unwritable_folder": Path("/proc/case.toml"),
    }[case]
    assert main(["init", "--overwrite", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and reason in err and "Traceback" not in err
    assert not (tmp_path / "nowhere").exists()


def test_an_unknown_template_is_refused(tmp_path, capsys):
    path = tmp_path / "case.toml"
    assert main(["init", "--template", "welds", str(path)]) == 2
    err = capsys.readouterr().err
    assert "--template" in err and "invalid choice" in err and "monte_carlo" in err
    assert not path.exists()


def test_init_starts_no_taichi(tmp_path):
    """A fresh process writes a template without importing Taichi (nor anything that starts a kernel)."""
    path = tmp_path / "case.toml"
    code = (
        "import sys; from diffwear_ti.cli import main; status = main(['init', sys.argv[1]]); "
        "print(status, 'taichi' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.stdout.split() == ["0", "False"], done.stderr
    assert path.is_file()
