"""The commands beside ``run`` fuzzed: ``envelope``, ``assess``, ``export`` and ``plot``. Every bad input exits 2
with one ``diffwear: error:`` line naming the file, flag or key, no traceback, and nothing written (the --out
folder not created, the --netcdf target not written, the input unchanged); a valid one exits 0 with its outputs.

Only what is refused before a kernel runs is fuzzed, so that hundreds of examples take seconds: where an
``envelope`` or ``assess`` input passes every check, the command would start Taichi and run the study; here
``start_taichi`` raises :class:`Started` instead, and reaching it means the input was accepted.
"""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_figures import swept_result
from test_inputs import MUTATIONS, apply, invalid_values

from diffwear_ti.cli import main
from diffwear_ti.commands import plot as plot_command
from diffwear_ti.config.envelope import Envelope
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.report import tables
from diffwear_ti.results.result import StudyResult
from diffwear_ti.runs import workflow

FUZZ = settings(
    max_examples=250,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
PROC = Path("/proc/diffwear_fuzz")
"""A path no file can be made at (/proc refuses a new file whatever the permission bits say)."""


class Started(Exception):
    """A command passed every check and would start Taichi now."""


@pytest.fixture
def no_start(monkeypatch):
    def started(arch, threads):
        raise Started

    monkeypatch.setattr(workflow, "start_taichi", started)


def outcome(capsys, args):
    """(exit status, or "started" where the command passed every check; its stderr)."""
    try:
        status = main([str(a) for a in args])
    except Started:
        status = "started"
    return status, capsys.readouterr().err


def assert_refused(status, err, names):
    """Exit 2, one line, ``diffwear: error:`` naming one of ``names``, no traceback."""
    assert status == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("diffwear: error: "), err
    assert any(str(name) in lines[0] for name in names), (names, err)


# ---------------------------------------------------------------- envelope


def envelope_study(data):
    """``data`` with a small [envelope] table."""
    data["envelope"] = {
        "magnitudes_hv": [100.0, 140.0],
        "min_variation_length_m": 0.01,
        "max_variation_length_m": 0.09,
        "scan_points": 3,
        "length_tolerance_m": 0.01,
        "service_life_mgt": 1.0,
    }
    return data


def envelope_mutations():
    """(description, key the message names, change: the [envelope] keys to set, or a function that changes the
    config data) of every invalid envelope the declarations and the search's own checks allow."""
    out = []
    for f in dataclasses.fields(Envelope):
        values = (
            [[], "x", 100.0, [0.0], [-10.0], [math.nan], [math.inf], [100.0, 100.0], ["x"], [True], [100.0, -1.0]]
            if f.name == "magnitudes_hv"
            else invalid_values(f)
        )
        out += [(f"envelope.{f.name} = {v!r}", f"envelope.{f.name}", {f.name: v}) for v in values]
    out += [
        ("Delta beyond twice the parent hardness", "magnitude_hv", {"magnitudes_hv": [600.0]}),
        ("min = max", "envelope.max_variation_length_m", {"min_variation_length_m": 0.09}),
        ("min > max", "envelope.max_variation_length_m", {"min_variation_length_m": 0.2}),
        ("lambda beyond the section", "envelope.max_variation_length_m", {"max_variation_length_m": 1.5}),
        (
            "the whole range beyond the section",
            "envelope.max_variation_length_m",
            {"min_variation_length_m": 2.0, "max_variation_length_m": 3.0},
        ),
        ("tolerance = the scan's spacing", "envelope.length_tolerance_m", {"length_tolerance_m": 0.04}),
        ("tolerance > the scan's spacing", "envelope.length_tolerance_m", {"length_tolerance_m": 0.5}),
        ("realisations without drawn traffic", "envelope.realisations", {"realisations": 3}),
        ("unknown key", "envelope.bogus", {"bogus": 1.0}),
        ("no [envelope] table", "envelope", lambda data: data.pop("envelope")),
        ("[envelope] not a table", "envelope", lambda data: data.update(envelope=3.0)),
        ("[envelope] a list", "envelope", lambda data: data.update(envelope=[1.0, 2.0])),
        ("a sweep", "sweep", lambda data: data.update(sweep={"variant.magnitude_hv": [60.0, 100.0]})),
        ("a case", "case", lambda data: data.update(case=[{"name": "c", "wear.geometric_shift": False}])),
        ("not a weld repair", "variant", lambda data: data["variant"][0].update(hardness_model="homogeneous")),
        ("two variants", "variant", lambda data: data["variant"].append(dict(data["variant"][0], name="b"))),
    ]
    return out


ENVELOPE_MUTATIONS = envelope_mutations()


def changed_envelope(data, change):
    """``data`` with a small [envelope] table, changed by ``change``."""
    data = envelope_study(data)
    if callable(change):
        change(data)
    else:
        data["envelope"].update(change)
    return data


def base_mutation(data, mutation):
    """An envelope config on ``data`` whose base (the study) is broken as tests/test_inputs.py breaks a run's; the
    message names the key (``vehicle[0].speed_km_h`` for ``vehicle.speed_km_h``) or the missing table."""
    text, group, key, value = mutation
    data = apply(envelope_study(data), group, key, value)
    return text, group if key is None else key, data


@FUZZ
@given(
    st.one_of(
        st.sampled_from(ENVELOPE_MUTATIONS).map(lambda m: ("envelope", m)),
        st.sampled_from(MUTATIONS).map(lambda m: ("base", m)),
    ),
    st.sampled_from(["toml", "toml", "toml", "non_utf8", "broken_toml", "folder", "missing"]),
)
def test_fuzzed_envelopes_are_refused_cleanly(short_study, tmp_path_factory, capsys, no_start, mutation, damage):
    """At least 200 broken envelope configs: an [envelope] key of the wrong type, out of range or non-finite, a
    lambda range upside down or beyond the section, a tolerance no finer than the scan, the table missing or
    not a table, and the base config broken as a run's is; on some draws the file itself broken."""
    tmp = tmp_path_factory.mktemp("envelope")
    broken, change = mutation
    if broken == "envelope":
        description, named, data = change[0], change[1], changed_envelope(short_study(), change[2])
    else:
        description, named, data = base_mutation(short_study(), change)
    path, out = tmp / "envelope.toml", tmp / "out"
    if damage == "non_utf8":
        path.write_bytes(toml_text(data).encode() + b"\n# \xff\xfe\n")
    elif damage == "broken_toml":
        path.write_text(toml_text(data) + "\n[rail\n")
    elif damage == "folder":
        path.mkdir()
    elif damage == "toml":
        path.write_text(toml_text(data))
    status, err = outcome(capsys, ["envelope", path, "--out", out])
    assert_refused(status, err, [named] if damage == "toml" else [path])
    assert not out.exists(), description


def test_every_envelope_mutation_is_refused(short_study, tmp_path, capsys, no_start):
    """Each mutation the fuzz draws from, once: Monte Carlo realisations without drawn traffic were refused only
    when the search started, after --out and its config.toml had been written."""
    for description, named, change in ENVELOPE_MUTATIONS:
        path, out = tmp_path / "envelope.toml", tmp_path / "out"
        path.write_text(toml_text(changed_envelope(short_study(), change)))
        assert_refused(*outcome(capsys, ["envelope", path, "--out", out]), [named])
        assert not out.exists(), description


# ---------------------------------------------------------------- assess

HEADERS = {
    # name: (header fields or None, column order (position, value, others), position to m, value to HV)
    "none": (None, ("p", "v"), 1e-3, 1.0),
    "position_mm,hardness_hv": (["position_mm", "hardness_hv"], ("p", "v"), 1e-3, 1.0),
    "x (m),HV": (["x (m)", "HV"], ("p", "v"), 1.0, 1.0),
    "distance [mm],HB": (["distance [mm]", "HB"], ("p", "v"), 1e-3, 1.0 / 0.95),
    "sample,Position (mm),HV10": (["sample", "Position (mm)", "HV10"], ("s", "p", "v"), 1e-3, 1.0),
    "hardness_hv,position_m": (["hardness_hv", "position_m"], ("v", "p"), 1.0, 1.0),
    "pos,hardness": (["pos", "hardness"], ("p", "v"), 1e-3, 1.0),
    "a,b": (["a", "b"], ("p", "v"), 1e-3, 1.0),
    "a,b,c": (["a", "b", "c"], ("p", "v", "s"), None, None),
}
"""The header lines a traverse is fuzzed with, and how the reader takes them (docs/workflows.md: named columns
in any order with their units; two unnamed columns are position mm and HV; three unnamed ones are refused)."""
REFUSED_DAMAGES = (
    "nul",
    "one_row",
    "header_only",
    "empty",
    "non_numeric",
    "non_finite",
    "missing_column",
    "unsorted",
    "duplicate",
)
"""What makes any traverse unreadable (a Latin-1 comment is read, with a note: tests/test_readers.py)."""
SECTION_M, CELL_M, MIN_CELLS, HARDNESS_HV = 1.0, 2.0e-4, 5, (150.0, 600.0)
"""The default study's section and grid, and the plausibility bounds of a traverse (docs/workflows.md)."""


@st.composite
def traverse_text(draw):
    """(file bytes, expected: True valid, False refused, None either, the damage): a traverse of ``n`` readings
    ``spacing`` mm apart in a fuzzed layout (header, delimiter, decimal comma, units, comments, line ends),
    perhaps damaged."""
    n = draw(st.integers(1, 30))
    spacing_mm = draw(st.sampled_from([0.01, 0.05, 0.25, 1.0, 2.0, 5.0, 20.0, 40.0, 70.0]))
    start_mm = draw(st.integers(-700, 100))
    readings = st.integers(150, 600) if draw(st.booleans()) else st.integers(100, 700)
    hardness = draw(st.lists(readings, min_size=n, max_size=n))
    header_name = draw(st.sampled_from(sorted(HEADERS)))
    header, order, position_factor, value_factor = HEADERS[header_name]
    delimiter = draw(st.sampled_from([",", ";", "\t", " "]))
    decimal_comma = delimiter != "," and draw(st.booleans())
    written_m = header is not None and position_factor == 1.0
    positions = [(start_mm + spacing_mm * i) / (1e3 if written_m else 1.0) for i in range(n)]
    cells = {"p": [repr(p) for p in positions], "v": [str(h) for h in hardness], "s": [f"S{i}" for i in range(n)]}
    if decimal_comma:
        cells["p"] = [c.replace(".", ",") for c in cells["p"]]
    rows = [[cells[c][i] for c in order] for i in range(n)]
    damage = draw(st.sampled_from(("none",) * 12 + REFUSED_DAMAGES + ("latin1", "random_text", "random_bytes")))
    rows = damaged_rows(draw, rows, order, damage)
    lines = ([delimiter.join(header)] if header and damage != "empty" else []) + [delimiter.join(r) for r in rows]
    if draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), draw(st.sampled_from(["# HV10 every 2 mm", "", "   "])))
    text = draw(st.sampled_from(["\n", "\r\n"])).join(lines) + "\n"
    raw = (b"\xef\xbb\xbf" if draw(st.booleans()) else b"") + text.encode()
    raw = damaged_bytes(draw, raw, damage)
    if damage in REFUSED_DAMAGES or header_name == "a,b,c" or n < 2:
        return raw, False, damage
    if damage != "none" or (delimiter == " " and (decimal_comma or any(" " in f for f in header or []))):
        return raw, None, damage  # spaces split the header's own words, a decimal comma reads as a delimiter
    read_m = [float(c.replace(",", ".")) * position_factor for c in cells["p"]]
    span, hv = read_m[-1] - read_m[0], [h * value_factor for h in hardness]
    plausible = MIN_CELLS * CELL_M <= span <= SECTION_M and all(HARDNESS_HV[0] <= h <= HARDNESS_HV[1] for h in hv)
    return raw, plausible, damage


def damaged_rows(draw, rows, order, damage):
    """The rows with a reading broken, a column dropped, two rows swapped or one written twice."""
    read = [order.index("p"), order.index("v")]
    if damage == "one_row":
        return rows[:1]
    if damage in ("header_only", "empty"):
        return []
    if damage in ("non_numeric", "non_finite"):
        i, j = draw(st.integers(0, len(rows) - 1)), draw(st.sampled_from(read))
        bad = ["abc", "1.2.3", "--5", "0x10"] if damage == "non_numeric" else ["inf", "-inf"]
        rows[i][j] = draw(st.sampled_from(bad))
    elif damage == "missing_column":
        rows = [[c for k, c in enumerate(r) if k != read[1]] for r in rows]
    elif damage == "unsorted" and len(rows) > 1:
        i = draw(st.integers(0, len(rows) - 2))
        rows[i], rows[i + 1] = rows[i + 1], rows[i]
        if len(rows) == 2:  # two rows swapped descend throughout, which is read
            rows.append(list(rows[0]))
    elif damage == "duplicate":
        i = draw(st.integers(0, len(rows) - 1))
        rows.insert(i, list(rows[i]))
    return rows


def damaged_bytes(draw, raw, damage):
    if damage == "nul":
        k = draw(st.integers(0, len(raw)))
        return raw[:k] + b"\0" + raw[k:]
    if damage == "latin1":
        return raw + "# température\n".encode("latin-1")
    if damage == "empty":
        return b""
    if damage == "random_text":
        return draw(st.text(max_size=300)).encode("utf-8", "surrogatepass")
    if damage == "random_bytes":
        return draw(st.binary(max_size=300))
    return raw


GEOMETRIES = {
    "absent": (None, True),
    "flat": ("position_mm,height_mm\n-100,0\n0,-0.01\n100,0\n", True),
    "one_row": ("position_mm,height_mm\n0,0\n", False),
    "unsorted": ("position_mm,height_mm\n0,0\n-100,0\n100,0\n", False),
    "non_numeric": ("position_mm,height_mm\n-100,0\n0,deep\n100,0\n", False),
    "nul": ("position_mm,height_mm\n-100,0\x00\n100,0\n", False),
    "a cliff": ("position_mm,height_mm\n-100,0\n0,0\n0.2,50\n100,50\n", False),
}
"""A NAME_geometry.csv beside the traverse: none, a plausible one, or one refused (a cliff no wheel follows)."""


@FUZZ
@given(
    traverse_text(),
    st.sampled_from(["absent"] * 5 + sorted(GEOMETRIES)),
    st.sampled_from(["file"] * 5 + ["folder"] * 2 + ["missing", "empty_folder", "twice"]),
)
def test_fuzzed_traverses_are_refused_cleanly_or_accepted(
    short_study, tmp_path_factory, capsys, no_start, traverse, geometry, welds
):
    """At least 200 traverses: random delimiters, decimal commas, headers in any order and unit (mm or m,
    HV or HB), missing columns, NUL bytes, non-UTF-8, one row, non-numeric or non-finite cells, unsorted or
    duplicate positions, spans of a few um to 2 m, hardness of 100-700 HV, random text and bytes; a measured
    geometry beside it or not; the welds given as the file, its folder, a missing path, an empty folder or the
    same traverse twice. A plausible traverse (5 grid cells to the section, 150-600 HV) passes every check
    (where Taichi would start); any other is refused naming the file, and --out is never created."""
    raw, expected, damage = traverse
    tmp = tmp_path_factory.mktemp("assess")
    config, out, hardness = tmp / "traffic.toml", tmp / "out", tmp / "welds" / "t.csv"
    data = short_study()
    del data["variant"]
    config.write_text(toml_text(data))
    hardness.parent.mkdir()
    hardness.write_bytes(raw)
    geometry_text, geometry_ok = GEOMETRIES[geometry]
    if geometry_text is not None:
        hardness.with_name("t_geometry.csv").write_text(geometry_text)
    if welds == "empty_folder":
        (tmp / "none").mkdir()
    args = {
        "file": [hardness],
        "folder": [hardness.parent],
        "missing": [tmp / "nope.csv"],
        "empty_folder": [tmp / "none"],
        "twice": [hardness, hardness.parent],
    }[welds]
    status, err = outcome(capsys, ["assess", config, *args, "--out", out])
    event(f"{welds}: expected {expected}, got {status}")
    assert not out.exists()
    if welds not in ("file", "folder"):
        assert_refused(status, err, ["WELDS"])
    elif status == "started":
        assert expected is not False and geometry_ok, (damage, raw[:200])
    else:
        assert expected is not True or not geometry_ok, (damage, raw[:200], err)
        assert_refused(
            status,
            err,
            [hardness.resolve(), hardness.resolve().with_name("t_geometry.csv"), "variant[0].geometry_csv: t: "],
        )


def test_assess_refuses_a_sweep_and_a_missing_config(short_study, tmp_path, capsys):
    traverse = tmp_path / "w.csv"
    traverse.write_text("position_mm,hardness_hv\n-10,274\n0,300\n10,274\n")
    data = short_study()
    data["sweep"] = {"traffic.seed": [1, 2]}
    config = tmp_path / "traffic.toml"
    config.write_text(toml_text(data))
    out = tmp_path / "out"
    assert_refused(*outcome(capsys, ["assess", config, traverse, "--out", out]), ["sweep"])
    assert_refused(*outcome(capsys, ["assess", tmp_path / "none.toml", traverse, "--out", out]), ["none.toml"])
    assert not out.exists()


# ---------------------------------------------------------------- export and plot


class Good(tuple):
    """(bytes, arrays, meta data) of the good result.npz, named in one word where hypothesis shows an example."""

    def __repr__(self):
        return "<the good result.npz>"


@pytest.fixture(scope="module")
def good_result(tmp_path_factory):
    """A small result.npz (2 x 2 variants, 3 steps, 11 grid points; its values made up, no engine): (its bytes,
    its arrays, its meta data)."""
    result = swept_result({"variant.variation_length_m": [0.03, 0.07], "variant.magnitude_hv": [80.0, 140.0]})
    path = tmp_path_factory.mktemp("good") / "result.npz"
    result.save(path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    return Good((path.read_bytes(), arrays, json.loads(str(arrays.pop("meta_json")))))


ARRAY_NAMES = (
    "x_m",
    "hardness_hv",
    "initial_profile_m",
    "mgt",
    "profiles_m",
    "wear_m",
    "metric__vertical_deviation_mm",
    "metric__max_gradient_mrad",
    "diagnostic__peak_p0_mpa",
    "diagnostic__runaway_cause",
    "diagnostic__surface_plastic_flow_x_m",
)
META_DAMAGES = (
    "not_json",
    "a_list",
    "version_99",
    "version_text",
    "no_version",
    "no_config",
    "bad_config_value",
    "unknown_config_key",
    "swept_short",
    "swept_not_a_table",
    "variant_configs_short",
    "timings_a_list",
)


@st.composite
def damages(draw):
    """What is done to the good result.npz: (kind, details)."""
    kind = draw(
        st.sampled_from(
            [
                "intact",
                "drop",
                "truncate",
                "dtype",
                "shape",
                "non_finite",
                "meta",
                "cut",
                "flip",
                "random",
                "text",
                "empty",
                "folder",
                "missing",
                "foreign",
            ]
        )
    )
    if kind in ("drop", "truncate", "dtype", "shape", "non_finite"):
        details = (
            draw(st.sampled_from(ARRAY_NAMES + (("meta_json",) if kind == "drop" else ()))),
            draw(
                st.sampled_from(
                    {
                        "truncate": [0, 1, 2],
                        "shape": ["scalar", "flat", "extra_axis", "swap"],
                        "dtype": ["U8", "S8", "complex128", "object", "bool", "int64", "float32"],
                        "non_finite": [math.nan, math.inf, -math.inf],
                    }.get(kind, [None])
                )
            ),
            draw(st.booleans()),
        )
    elif kind == "meta":
        details = draw(st.sampled_from(META_DAMAGES))
    elif kind in ("cut", "flip"):
        details = (draw(st.floats(0.0, 1.0, exclude_max=True)), draw(st.integers(0, 7)))
    elif kind == "random":
        details = draw(st.binary(max_size=2000))
    else:
        details = None
    return kind, details


def damaged_meta(meta, which):
    """The meta data (JSON text) of a result.npz broken one way."""
    meta = json.loads(json.dumps(meta))
    if which == "not_json":
        return "{not json"
    if which == "a_list":
        return "[1, 2]"
    edits = {
        "version_99": lambda m: m.update(format_version=99),
        "version_text": lambda m: m.update(format_version="1"),
        "no_version": lambda m: m.pop("format_version"),
        "no_config": lambda m: m.pop("config"),
        "bad_config_value": lambda m: m["config"]["contact"].update(friction_coefficient=-1.0),
        "unknown_config_key": lambda m: m["config"]["rail"].update(bogus=1.0),
        "swept_short": lambda m: m["swept"].update({"variant.magnitude_hv": [80.0]}),
        "swept_not_a_table": lambda m: m.update(swept=[1, 2]),
        "variant_configs_short": lambda m: m.update(variant_configs=m["variant_configs"][:1]),
        "timings_a_list": lambda m: m.update(timings=[1.0]),
    }
    edits[which](meta)
    return json.dumps(meta)


def reshaped(array, how):
    if how == "scalar":
        return np.asarray(array.flat[0] if array.size else 0.0)
    if how == "flat":
        return array.reshape(-1)
    if how == "extra_axis":
        return array[None]
    return np.swapaxes(array, 0, -1)


def write_damaged(folder, good, kind, details):
    """The damaged input in ``folder``: its path; whether it must be refused on reading (None: where it may still
    read, a harmless flip or a damage reading cannot tell from a value)."""
    raw, arrays, meta = good
    path = folder / "result.npz"
    if kind in ("cut", "flip"):
        k = int(details[0] * len(raw))
        data = raw[:k] if kind == "cut" else raw[:k] + bytes([raw[k] ^ (1 << details[1])]) + raw[k + 1 :]
        path.write_bytes(data)
        return path, True if kind == "cut" else None
    simple = {"random": details, "text": b"not a result\n", "empty": b""}
    if kind in simple:
        path.write_bytes(simple[kind])
        return path, True
    if kind in ("folder", "missing"):
        if kind == "folder":
            path.mkdir()
        return path, True
    arrays, text = dict(arrays), json.dumps(meta)
    refused = kind != "intact"
    if kind == "foreign":
        arrays, text = {"a": np.arange(3.0)}, None
    elif kind == "meta":
        text = damaged_meta(meta, details)
        refused = details != "timings_a_list" or None
    elif kind != "intact":
        name, how, everywhere = details
        refused = damage_array(arrays, kind, name, how, everywhere)
        if name == "meta_json":
            text = None
    np.savez(path, **arrays, **({} if text is None else {"meta_json": np.array(text)}))
    return path, refused


def damage_array(arrays, kind, name, how, everywhere):
    """Break ``arrays[name]`` in place; whether the result must then be refused on reading."""
    if name not in arrays:
        return True
    array = arrays[name]
    if kind == "drop":
        del arrays[name]
        return name != "diagnostic__runaway_cause" or None  # a result from before runaways were recorded
    if kind == "truncate":
        axis = min(how, array.ndim - 1)
        arrays[name] = np.delete(array, -1, axis=axis)
        return True
    if kind == "shape":
        arrays[name] = reshaped(array, how)
        return arrays[name].shape != array.shape or None
    if kind == "dtype":
        arrays[name] = array.astype(how)
        return how in ("U8", "S8", "complex128", "object") or None
    broken = np.array(array, dtype=np.float64)
    if everywhere:
        broken[...] = how
    else:
        broken.flat[0] = how
    arrays[name] = broken
    return None if name != "diagnostic__runaway_cause" else True  # a value, but no runaway cause


def read_damaged(path, refused, damage, good):
    """StudyResult.load (what plot and export read with) reads it or refuses it with a ParameterError naming the
    file, as the damage says it must; a result read after a bit flip holds the good one's every array (the zip's
    checksums catch a flip in the data)."""
    try:
        result = StudyResult.load(path)
    except ParameterError as err:
        assert refused is not False and str(path) in str(err)
        return None
    assert refused is not True, f"{damage}: read back"
    if damage[0] == "flip":
        _, arrays, meta = good
        for name, array in arrays.items():
            kind, _, key = name.partition("__")
            held = (
                {"metric": result.metrics, "diagnostic": result.diagnostics}[kind][key]
                if key
                else getattr(result, name)
            )
            assert np.array_equal(held, array), name
        assert result.config.to_dict() == meta["config"] and result.swept == meta["swept"]
    return result


EXPORT_TARGETS = ("fresh", "fresh", "existing", "overwrite", "self", "self_dotted", "folder", "missing_parent", "proc")


@FUZZ
@given(damages(), st.sampled_from(EXPORT_TARGETS))
def test_fuzzed_exports_are_refused_cleanly_or_written(tmp_path_factory, capsys, good_result, damage, target_kind):
    """At least 200 exports of a result.npz damaged (an array dropped, truncated, of another dtype or shape, NaN
    or inf in it, its meta data broken, the file cut at a random byte, a bit flipped, random bytes, not a zip,
    empty, a folder, missing) to a NetCDF target that is fresh, an existing file (with and without --overwrite),
    the input itself, a folder, under a missing folder or under /proc. A target that cannot be written (or is there,
    without --overwrite) is refused first (naming --netcdf), then an unreadable input (naming it); the input is
    never changed, a refused target never written, and a readable input is exported and reads back."""
    tmp = tmp_path_factory.mktemp("export")
    path, refused = write_damaged(tmp, good_result, *damage)
    loaded = read_damaged(path, refused, damage, good_result)
    before = path.read_bytes() if path.is_file() else None
    target = {
        "fresh": tmp / "r.nc",
        "existing": tmp / "old.nc",
        "self": path,
        "self_dotted": tmp / "." / path.name,
        "overwrite": tmp / "old.nc",
        "folder": tmp,
        "missing_parent": tmp / "none" / "r.nc",
        "proc": PROC / "r.nc",
    }[target_kind]
    if target_kind in ("existing", "overwrite"):
        target.write_bytes(b"an older file")
    status, err = outcome(
        capsys, ["export", path, "--netcdf", target] + (["--overwrite"] if target_kind == "overwrite" else [])
    )
    event(f"{damage[0]}: read {loaded is not None}, exit {status}")
    assert (path.read_bytes() if path.is_file() else None) == before
    assert not list(tmp.glob(".*partial*"))
    if target_kind in ("self", "self_dotted", "folder", "missing_parent", "proc", "existing"):
        assert_refused(status, err, ["--netcdf"])
        assert not (tmp / "none").exists() and not PROC.exists()
        assert target_kind != "existing" or target.read_bytes() == b"an older file"
    elif loaded is None:
        assert_refused(status, err, [path])
        if target_kind == "fresh":
            assert not target.exists()
        else:
            assert target.read_bytes() == b"an older file"
    else:
        assert status == 0, err
        back = StudyResult.from_netcdf(target)
        assert np.array_equal(back.profiles_m, loaded.profiles_m, equal_nan=True)
        assert all(np.array_equal(back.metrics[k], v, equal_nan=True) for k, v in loaded.metrics.items())
        assert all(np.array_equal(back.diagnostics[k], v, equal_nan=True) for k, v in loaded.diagnostics.items())


def central_directory_field(offset, change):
    """The good file with a field of its first central-directory entry changed (``offset`` bytes into it)."""

    def damage(raw, arrays, meta):
        at = raw.index(b"PK\x01\x02") + offset
        return raw[:at] + change(raw[at : at + 2]) + raw[at + 2 :]

    return damage


def meta_header(shape):
    """The good file with the .npy header of its meta_json member (the one 0-d array) claiming ``shape``."""

    def damage(raw, arrays, meta):
        old = b"'shape': (), }"
        return raw.replace(old + b" " * (len(shape) - len(old)), shape, 1)

    return damage


def with_array(name, value):
    def damage(raw, arrays, meta):
        return {**arrays, name: value}, meta

    return damage


def with_meta(change):
    def damage(raw, arrays, meta):
        return arrays, change(json.loads(json.dumps(meta)))

    return damage


FOUND = {
    "an unknown compression method": central_directory_field(10, lambda field: (99).to_bytes(2, "little")),
    "a member flagged as encrypted": central_directory_field(8, lambda field: bytes([field[0] | 1, field[1]])),
    "a .npy header cut short": meta_header(b"'shape': ((, }"),
    "a .npy header claiming 71 GB": meta_header(b"'shape': (1000000,), }"),
    "meta data that is a list": with_meta(lambda meta: [meta]),
    "a swept key with one value for four variants": with_meta(lambda meta: {**meta, "swept": {"a": [1.0]}}),
    "the swept values not a table": with_meta(lambda meta: {**meta, "swept": [1.0]}),
    "one variant config for four variants": with_meta(
        lambda meta: {**meta, "variant_configs": meta["variant_configs"][:1]}
    ),
    "x as a 1 x 11 array": with_array("x_m", np.linspace(0.0, 1.0, 11)[None]),
    "a metric of text": with_array("metric__vertical_deviation_mm", np.full((3, 4), "0.1")),
    "a complex metric": with_array("metric__max_gradient_mrad", np.zeros((3, 4), dtype=complex)),
    "a runaway cause of inf": with_array("diagnostic__runaway_cause", np.full((2, 4), np.inf)),
    "a runaway cause beyond the causes": with_array("diagnostic__runaway_cause", np.full((2, 4), 7.0)),
}
"""Damaged results each of which raised a traceback from export or plot before reading refused them: from
reading the zip, MemoryError, tokenize.TokenError, RuntimeError and NotImplementedError; from the tables and the
NetCDF, IndexError (swept values or variant configs not one per variant, a runaway cause beyond the causes),
AttributeError and TypeError (meta data or swept values of the wrong kind), OverflowError (a runaway cause of
inf), TypeError and ValueError (text and complex metrics, a 2-D x)."""


@pytest.mark.parametrize("found", sorted(FOUND))
def test_the_damages_the_fuzz_found_are_refused(tmp_path, capsys, good_result, found):
    raw, arrays, meta = good_result
    path = tmp_path / "result.npz"
    made = FOUND[found](raw, arrays, meta)
    if isinstance(made, bytes):
        path.write_bytes(made)
    else:
        arrays, meta = made
        np.savez(path, meta_json=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(ParameterError, match="diffwear result"):
        StudyResult.load(path)
    for args, written in (
        (["export", path, "--netcdf", tmp_path / "r.nc"], tmp_path / "r.nc"),
        (["plot", path, "--out", tmp_path / "figs"], tmp_path / "figs"),
    ):
        assert_refused(*outcome(capsys, args), [path])
        assert not written.exists()


def tables_only(result, out_dir):
    """plot_all without its figures: the tables a readable result gives (the fuzz keeps to the refusals)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        tables.write_metrics_csv(result, out_dir / "metrics.csv"),
        tables.write_exceedance_csv(result, out_dir / "exceedance.csv"),
    ]


PLOT_OUTS = ("own", "fresh", "nested", "file", "proc", "other_run", "other_run_overwrite")


def snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()} if folder.is_dir() else None


@FUZZ
@given(damages(), st.sampled_from(PLOT_OUTS))
def test_fuzzed_plots_refuse_before_drawing(tmp_path_factory, capsys, monkeypatch, good_result, damage, out_kind):
    """At least 200 plots of a result.npz damaged as for export, into its own folder, a fresh or nested one, a
    file, /proc, or another run's folder (with and without --overwrite). An unreadable input is refused before
    anything is drawn or written, naming it; then an --out that is a file, unwritable or another run's (without
    --overwrite), naming --out, that run untouched. Where the damage still reads (NaN values, a harmless flip),
    the figures are not drawn: plot_all is replaced by the tables it writes, for that case only, and they must
    be written."""
    tmp = tmp_path_factory.mktemp("plot")
    path, refused = write_damaged(tmp, good_result, *damage)
    loaded = read_damaged(path, refused, damage, good_result)
    other = tmp / "other"
    other.mkdir()
    (other / "written_by.txt").write_text("run\n")
    (other / "metrics.csv").write_text("another run's table\n")
    out = {
        "own": None,
        "fresh": tmp / "figs",
        "nested": tmp / "a" / "b",
        "file": tmp / "figs.txt",
        "proc": PROC,
        "other_run": other,
        "other_run_overwrite": other,
    }[out_kind]
    if out_kind == "file":
        out.write_text("a file")
    before_own, before_other = snapshot(tmp), snapshot(other)
    before = path.read_bytes() if path.is_file() else None
    args = (
        ["plot", path] + ([] if out is None else ["--out", out]) + (["--overwrite"] if "overwrite" in out_kind else [])
    )
    if loaded is not None:
        monkeypatch.setattr(plot_command, "plot_all", tables_only)
    status, err = outcome(capsys, args)
    monkeypatch.undo()
    assert (path.read_bytes() if path.is_file() else None) == before
    if loaded is None or out_kind in ("file", "proc", "other_run"):
        assert_refused(status, err, [path] if loaded is None else ["--out"])
        assert snapshot(tmp) == before_own and snapshot(other) == before_other
        assert not (tmp / "figs").exists() and not (tmp / "a").exists() and not PROC.exists()
    else:
        assert status == 0, err
        written = Path(path).parent if out is None else out
        assert (written / "metrics.csv").is_file() and (written / "exceedance.csv").is_file()
        assert out is None or (written / "written_by.txt").read_text() == "plot\n"
