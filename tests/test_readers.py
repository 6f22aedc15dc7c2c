"""Every CSV the project reads is read right (docs/traverse.md section 1): traverses, geometry, measurements and
calibration profiles all go through diffwear_ti.physics.profile_files.read_profile_points. A unit or hardness
scale the reader does not know is refused naming the file and the unit; what it converts or works around is a
note, printed once the run's inputs pass their checks; spreadsheets as engineers keep them (blank cells,
descending positions, Windows-1252, quoted decimal commas, a unit row, lines above the header) are read; and a
fuzz holds that no bytes raise anything but a ValueError naming the file, and that a valid table reads back as
the numbers written."""

import os
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_inputs import refused, run

from diffwear_ti.commands.configs import read_study
from diffwear_ti.config.study_config import toml_text
from diffwear_ti.core.constants import HB_PER_HV
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.physics import profile_files, profiles
from diffwear_ti.runs.preflight import preflight
from diffwear_ti.runs.sweep import plan

HARDNESS_MM = [(-10, 270.5), (0, 330.0), (10, 271.0)]
"""A three-reading traverse, mm and HV."""


def write(tmp_path, name, text, encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode(encoding))
    return path


def read(path, value_name="hardness_hv", scale=1.0):
    """(positions m, values, the notes of this read)."""
    profile_files.take_notes()
    x, v = profile_files.read_profile_points(path, column_scale=scale, value_name=value_name)
    return x, v, profile_files.take_notes()


def traverse_text(header, delimiter=",", rows=HARDNESS_MM, position_scale=1.0, value_scale=1.0):
    lines = [header] + [f"{p * position_scale:g}{delimiter}{h * value_scale:g}" for p, h in rows]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- units (issue 29 section 1)


@pytest.mark.parametrize(
    "header, unit, scale_to_mm",
    [
        ("Position (cm),HV", "cm", 10.0),
        ("position_cm,hardness_hv", "cm", 10.0),
        ("x (m),HV", "m", 1e3),
        ("position (µm),HV", "µm", 1e-3),
        ("position_um,HV", "um", 1e-3),
        ("Position [mm],HV", "mm", 1.0),
        ("Distance from weld,HV", "mm", 1.0),
        ("Distance to end,HV", "mm", 1.0),
        ("cm,HV", "cm", 10.0),
    ],
)
def test_position_units_are_converted_with_a_note(tmp_path, header, unit, scale_to_mm):
    """Position (cm) was read as mm: a weld's 10 mm heat-affected zone became 1 mm."""
    path = write(tmp_path, "t.csv", traverse_text(header, position_scale=1.0 / scale_to_mm))
    x, hv, notes = read(path)
    assert np.allclose(1e3 * x, [p for p, _ in HARDNESS_MM], rtol=1e-12)
    assert np.array_equal(hv, [h for _, h in HARDNESS_MM])
    assert notes == ([] if unit == "mm" else [f"{path}: read positions in {unit}, converted to mm"])


@pytest.mark.parametrize(
    "header, unit",
    [
        ("Position (inch),HV", "inch"),
        ("position_ft,hardness_hv", "ft"),
        ("Position (mm from weld),HV", "mm from weld"),
        ("x dm,HV", "dm"),
        ("Position (km),HV", "km"),
        ("in,HV", "in"),
    ],
)
def test_an_unknown_position_unit_is_refused_naming_the_file_and_the_unit(tmp_path, header, unit):
    path = write(tmp_path, "t.csv", traverse_text(header))
    with pytest.raises(
        ValueError,
        match=rf"t\.csv:1: the position column .* is in '{unit}', a unit the reader does "
        rf"not know \(it reads mm, cm, m, µm, um\)",
    ):
        read(path)


@pytest.mark.parametrize(
    "header",
    [
        "Position (mm);Hardness (HBW)",
        "position_mm;HBW 2.5/187.5",
        "position_mm;HBW10/3000",
        "x (mm);HB",
        "pos;Brinell hardness",
        "position_mm;hardness (HBS)",
    ],
)
def test_brinell_is_converted_to_vickers_with_a_note(tmp_path, header):
    """HBW was read as HV: 5 % too soft a weld."""
    path = write(tmp_path, "t.csv", traverse_text(header, ";"))
    _, hv, notes = read(path)
    assert np.allclose(hv, [h / HB_PER_HV for _, h in HARDNESS_MM], rtol=1e-15)
    scale = next(w for w in ("HBW", "HBS", "HB", "Brinell") if w.lower() in header.lower())
    assert notes == [f"{path}: read {scale}, converted to HV by HV = HB/0.95"]


@pytest.mark.parametrize(
    "header, scale",
    [
        ("position_mm,HRC", "HRC"),
        ("position_mm;Hardness (HRB)", "HRB"),
        ("position_mm,HK0.1", "HK"),
        ("position_mm,Rockwell C", "ROCKWELL"),
        ("position_mm,Shore D", "SHORE"),
        ("position_mm,HLD", "HLD"),
    ],
)
def test_other_hardness_scales_are_refused_naming_the_file_and_the_scale(tmp_path, header, scale):
    path = write(tmp_path, "t.csv", traverse_text(header, ";" if ";" in header else ","))
    with pytest.raises(
        ValueError,
        match=rf"t\.csv:1: the hardness_hv column .* is in {scale}, a hardness scale "
        rf"that is not converted",
    ):
        read(path)


@pytest.mark.parametrize(
    "header", ["position_mm,Hardness (MPa)", "position_mm,hardness (kgf/mm2)", "position_mm,HV (from HB)"]
)
def test_a_hardness_in_no_known_unit_is_refused(tmp_path, header):
    path = write(tmp_path, "t.csv", traverse_text(header))
    with pytest.raises(ValueError, match=r"t\.csv:1: the hardness_hv column"):
        read(path)


@pytest.mark.parametrize(
    "header, to_mm, note",
    [
        ("position_mm,height_mm", 1.0, None),
        ("position_mm,height (µm)", 1e-3, "µm"),
        ("position_mm,height_um", 1e-3, "um"),
        ("x (m),z (m)", 1e3, "m"),
    ],
)
def test_geometry_heights_in_mm_um_and_m(tmp_path, header, to_mm, note):
    written = [(0, 0.0), (50, -0.25), (100, 0.0)]
    position_scale = 1e-3 if header.startswith("x (m)") else 1.0
    path = write(
        tmp_path, "z.csv", traverse_text(header, rows=written, position_scale=position_scale, value_scale=1.0 / to_mm)
    )
    x, z, notes = read(path, "height_mm", 1e-3)
    assert np.allclose(x, [0.0, 0.05, 0.1], rtol=1e-12) and np.allclose(z, [0.0, -2.5e-4, 0.0], rtol=1e-12)
    assert (note is None) == all("heights" not in n for n in notes)
    for bad, unit in (
        ("position_mm,height (cm)", "cm"),
        ("position_mm,height_in", "in"),
        ("position_mm,deviation (mrad)", "mrad"),
    ):
        path = write(tmp_path, "bad.csv", traverse_text(bad, rows=written))
        with pytest.raises(ValueError, match=rf"bad\.csv:1: the height_mm column .* is in '{unit}'"):
            read(path, "height_mm", 1e-3)


@pytest.mark.parametrize("step_mode", ["fixed_mgt", "max_depth"])
def test_an_hrc_traverse_is_refused_naming_the_file_not_the_yield_law(short_study, tmp_path, capsys, step_mode):
    """A traverse in HRC reached the yield-law check, which blamed plasticity.yield_standard_error_mpa (with
    'max_depth' steps, the steps' estimate read it first: a traceback); with no header, Rockwell numbers (25-35)
    are refused as outside the HV of rail steels, by the traverse's own check."""
    rows = np.arange(-100, 101, 10)
    for text, reason in (
        (
            "position_mm,HRC\n" + "".join(f"{x},{30 + (x == 0) * 5}\n" for x in rows),
            "is in HRC, a hardness scale that is not converted",
        ),
        ("".join(f"{x},{30 + (x == 0) * 5}\n" for x in rows), "outside 150-600 HV"),
    ):
        traverse = write(tmp_path, "t.csv", text)
        data = short_study()
        data["study"]["step_mode"] = step_mode
        data["variant"] = [
            {"name": "measured", "hardness_model": "csv", "hardness_csv": str(traverse), "csv_positions": "weld"}
        ]
        path, out = run(tmp_path, data)
        err = refused(capsys, ["run", str(path), "--out", str(out)], out, reason)
        assert "t.csv" in err and "yield_standard_error" not in err


# ---------------------------------------------------------------- spreadsheets (issue 29 sections 5 and 6)


def test_blank_nan_and_dash_cells_are_skipped_with_a_count(tmp_path):
    path = write(tmp_path, "t.csv", "position_mm;hardness_hv\n-10;270\n-5;\n0;NaN\n2;-\n5;#N/A\n10;271\n;\n")
    x, hv, notes = read(path)
    assert np.allclose(x, [-0.01, 0.01]) and np.array_equal(hv, [270.0, 271.0])
    assert notes == [f"{path}: skipped 5 row(s) with a blank, NaN or '-' hardness_hv (line(s) 3, 4, 5, 6, 8)"]
    path = write(tmp_path, "u.csv", "-10,\n-9,270\n" + "".join(f"{x}, \n" for x in range(-8, 0)) + "10,271\n")
    x, hv, notes = read(path)
    assert np.allclose(x, [-0.009, 0.01]) and np.array_equal(hv, [270.0, 271.0])
    assert notes == [f"{path}: skipped 9 row(s) with a blank, NaN or '-' hardness_hv (line(s) 1, 3, 4, 5, 6, ...)"]


@pytest.mark.parametrize("cell", ["NaN", "", "-"])
def test_a_reading_without_its_position_names_the_position_column(tmp_path, cell):
    path = write(tmp_path, "t.csv", f"Position (mm);HV10\n-10;270\n{cell};300\n10;271\n")
    with pytest.raises(
        ValueError,
        match=rf"t\.csv:3: the position column 'Position \(mm\)' \(column 1\) holds "
        rf"'{cell}' beside the hardness_hv '300'",
    ):
        read(path)
    for huge in ("inf", "-1e308"):
        path = write(tmp_path, "inf.csv", f"Position (mm);HV10\n-10;270\n{huge};300\n10;271\n")
        with pytest.raises(
            ValueError,
            match=r"inf\.csv:3: the column 'Position \(mm\)' \(column 1\) must be "
            r"finite \(within 1e\+09\)",
        ):
            read(path)


def test_descending_positions_are_sorted_with_a_note_and_a_repeated_one_refused(tmp_path):
    path = write(tmp_path, "t.csv", "position_mm,hardness_hv\n10,271\n0,330\n-10,270.5\n")
    x, hv, notes = read(path)
    assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.array_equal(hv, [270.5, 330.0, 271.0])
    assert notes == [f"{path}: positions descend: read in increasing order"]
    for text, line in (
        ("position_mm,hardness_hv\n-10,270\n0,300\n0,301\n10,271\n", 4),
        ("position_mm,hardness_hv\n10,270\n0,300\n0,301\n-10,271\n", 4),
    ):
        with pytest.raises(ValueError, match=rf"t\.csv:{line}: the position of line {line - 1} again"):
            read(write(tmp_path, "t.csv", text))
    with pytest.raises(ValueError, match=r"t\.csv:4: positions must increase strictly \(or descend throughout\)"):
        read(write(tmp_path, "t.csv", "position_mm,hardness_hv\n0,270\n5,280\n4,290\n"))


def test_windows_1252_latin_1_and_utf_16_files_are_read_with_a_note(tmp_path):
    """Excel in Europe saves a CSV in Windows-1252 (the µ of a unit, the ä of a German header); its 'Unicode
    text' is UTF-16 with tabs. They were refused as 'not UTF-8' or as holding NUL bytes."""
    text = "# Härteverlauf, Schweißnaht 17\nPosition (µm);Härte HV10\n-10000;270,5\n0;330\n10000;271\n"
    for encoding, said in (("cp1252", "read as cp1252 text"), ("latin-1", "read as cp1252 text")):
        x, hv, notes = read(write(tmp_path, f"{encoding}.csv", text, encoding))
        assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.array_equal(hv, [270.5, 330.0, 271.0])
        assert notes[0].endswith(f"not UTF-8 (line 1): {said} (a spreadsheet's Western European encoding)")
        assert notes[1].endswith("read positions in µm, converted to mm")
    path = write(tmp_path, "undefined.csv", b"# \x81\x8d\nposition_mm,hardness_hv\n-10,270\n10,271\n")
    said = f"{path}: not UTF-8 (line 1): read as latin-1 text (a spreadsheet's Western European encoding)"
    assert read(path)[2] == [said]
    x, hv, notes = read(write(tmp_path, "unicode.txt", text.replace(";", "\t"), "utf-16"))
    assert np.array_equal(hv, [270.5, 330.0, 271.0]) and "read as UTF-16 text" in notes[0]


def test_quoted_decimal_commas_and_a_unit_row_are_read(tmp_path):
    """Excel quotes a cell holding the delimiter; a unit row below the header gives the units."""
    path = write(tmp_path, "t.csv", 'Position;Hardness\nmm;HV10\n"-10";"270,5"\n"0";"330"\n"10";"271"\n')
    x, hv, notes = read(path)
    assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.array_equal(hv, [270.5, 330.0, 271.0]) and notes == []
    x, hv, notes = read(write(tmp_path, "u.csv", "Position;Hardness\n(cm);(HBW 2.5/187.5)\n-1;257\n0;300\n1;257\n"))
    assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.allclose(hv, np.array([257.0, 300.0, 257.0]) / HB_PER_HV)
    assert [n.split(": ", 1)[1] for n in notes] == [
        "read positions in cm, converted to mm",
        "read HBW, converted to HV by HV = HB/0.95",
    ]
    x, hv, _ = read(write(tmp_path, "de.csv", "Probe;Abstand;Messwert\n-;mm;HV10\n1;-10;270,5\n2;10;271\n"))
    assert np.allclose(x, [-0.01, 0.01]) and np.array_equal(hv, [270.5, 271.0])  # the columns named by their units
    x, hv, _ = read(write(tmp_path, "c.csv", 'position_mm,hardness_hv\n"-10","270,5"\n"10","271"\n'))
    assert np.array_equal(hv, [270.5, 271.0])
    with pytest.raises(ValueError, match=r"k\.csv:2: .*'1,234'.*a thousands separator"):
        read(write(tmp_path, "k.csv", 'position_mm,hardness_hv\n"1,234",270\n1300,280\n'))
    with pytest.raises(ValueError, match=r"two\.csv:1: the position column .* names cm and mm"):
        read(write(tmp_path, "two.csv", "Position (mm);HV\ncm;HV\n-1;270\n1;271\n"))


def test_lines_above_an_unambiguous_header_are_skipped_with_a_note(tmp_path):
    path = write(
        tmp_path,
        "t.csv",
        "Weld 17 survey\nDate: 2026-03-01\nOperator;J. Smith\nPosition (mm);HV10\n-10;270,5\n0;330\n10;271\n",
    )
    x, hv, notes = read(path)
    assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.array_equal(hv, [270.5, 330.0, 271.0])
    assert notes == [f"{path}: skipped line(s) 1-3 above the header on line 4"]
    with pytest.raises(ValueError, match=r"t\.csv:1: cannot tell the header among lines 1-2 above the data"):
        read(write(tmp_path, "t.csv", "Weld 17 survey\na;b\n-10;270\n10;271\n"))
    with pytest.raises(ValueError, match=r"t\.csv:3: neither data nor the row of units below the header on line 1"):
        read(write(tmp_path, "t.csv", "Position (mm);HV10\nmm;HV\nmeasured 2026\n-10;270\n10;271\n"))


def test_more_data_columns_than_the_header_names_are_refused(tmp_path):
    """A header of two names over three columns read the sample numbers as positions."""
    with pytest.raises(ValueError, match=r"t\.csv:2: 3 columns, but the header on line 1 names 2"):
        read(write(tmp_path, "t.csv", "position_mm;hardness_hv\n1;-10;270\n2;0;330\n3;10;271\n"))
    x, _, _ = read(write(tmp_path, "t.csv", "position_mm;hardness_hv;;\n-10;270;;\n10;271;;\n"))  # Excel's ';;'
    assert np.allclose(x, [-0.01, 0.01])


def test_space_delimited_data_with_decimal_commas_and_a_header_with_spaces(tmp_path):
    """A header whose names hold spaces over space-delimited data was split into four names; decimal commas
    between spaces were read as the delimiter; a word processor's minus sign was not a number."""
    for text in (
        "Position (mm)   Hardness (HV)\n-10 270.5\n0 330\n10 271\n",
        "position_mm hardness_hv\n-10 270,5\n0 330\n10 271\n",
        "-10 270,5\n0 330\n10 271,0\n",
        "position_mm;hardness_hv\n\u221210;270,5\n0;330\n10;271\n",
    ):
        x, hv, _ = read(write(tmp_path, "t.txt", text))
        assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.array_equal(hv, [270.5, 330.0, 271.0]), text


def test_files_far_larger_than_a_traverse_are_refused_before_they_are_parsed(tmp_path):
    """Two million rows (24 MB, under the byte limit) took a minute to read, three times over; a FIFO hung."""
    path = write(tmp_path, "big.csv", "position_mm,hardness_hv\n" + "0,270\n" * 2_000_000)
    with pytest.raises(ValueError, match=r"big\.csv: 2000001 lines is no measured profile \(at most 200000"):
        profile_files.read_profile_points(path, 1.0, "hardness_hv")
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    outcome = []

    def read_fifo():
        try:
            profile_files.read_profile_points(fifo, 1.0, "hardness_hv")
        except ValueError as err:
            outcome.append(str(err))

    reader = threading.Thread(target=read_fifo, daemon=True)
    reader.start()
    reader.join(timeout=10)
    if reader.is_alive():  # let the hung read end
        with open(fifo, "w"):
            pass
    assert outcome and "fifo.csv: is not a regular file" in outcome[0]


# ---------------------------------------------------------------- the checks before the run


def traverse_study(data, tmp_path, text, name="t.csv", **variant):
    traverse = write(tmp_path, name, text)
    data["variant"] = [
        {"name": "measured", "hardness_model": "csv", "hardness_csv": str(traverse), "csv_positions": "weld"} | variant
    ]
    path, out = run(tmp_path, data)
    return path, out, traverse


def test_notes_are_printed_once_when_the_inputs_pass_and_not_with_a_refusal(short_study, tmp_path, capsys):
    rows = "".join(f"{x / 10:g};{(274 + (x == 0) * 40) * HB_PER_HV:.6g}\n" for x in range(-100, 101, 10))
    path, out, traverse = traverse_study(short_study(), tmp_path, "Position (cm);Hardness (HBW)\n" + rows)
    loaded, source = read_study(str(path))
    profile_files.take_notes()
    preflight(plan(loaded, source).groups, source)
    err = capsys.readouterr().err
    assert err.splitlines() == [
        f"diffwear: note: {traverse}: read positions in cm, converted to mm",
        f"diffwear: note: {traverse}: read HBW, converted to HV by HV = HB/0.95",
    ]
    geometry = write(tmp_path, "z.csv", "position_mm,height_mm\n-100,0\n0,abc\n100,0\n")
    path, out, _ = traverse_study(
        short_study(),
        tmp_path,
        "Position (cm);Hardness (HBW)\n" + rows,
        name="t2.csv",
        geometry_model="csv",
        geometry_csv=str(geometry),
    )
    err = refused(capsys, ["run", str(path), "--out", str(out)], out, "variant[0].geometry_csv")
    assert len(err.strip().splitlines()) == 1 and "diffwear: note" not in err


def test_a_traverse_on_one_side_of_the_weld_is_a_warning_before_the_run(short_study, tmp_path, capsys):
    """A traverse that does not straddle the weld centre was told only after the run, by assess's 'lambda and
    Delta not fitted'; now preflight warns before anything runs."""
    rows = "".join(f"{x},{274 + (x == 40) * 40}\n" for x in range(0, 201, 10))
    path, _, traverse = traverse_study(short_study(), tmp_path, "position_mm,hardness_hv\n" + rows)
    loaded, source = read_study(str(path))
    warnings = preflight(plan(loaded, source).groups, source).warnings
    said = (
        f"{traverse}: reads 0 to 200 mm from the weld centre, one side of it only: the other side is held at "
        f"the end value, 274 HV, and assess fits no lambda and Delta"
    )
    assert warnings == [said]
    both = "".join(f"{x},{274 + (x == 0) * 40}\n" for x in range(-100, 101, 10))
    path = traverse_study(short_study(), tmp_path, "position_mm,hardness_hv\n" + both, name="both.csv")[0]
    loaded, source = read_study(str(path))
    assert preflight(plan(loaded, source).groups, source).warnings == []
    # from the section start (the default study's weld at 500 mm): 0-400 mm is one side
    path, _, traverse = traverse_study(
        short_study(),
        tmp_path,
        "position_mm,hardness_hv\n" + "".join(f"{x},274\n" for x in range(0, 401, 20)),
        name="start.csv",
        csv_positions="section_start",
    )
    loaded, source = read_study(str(path))
    assert (
        "reads -500 to -100 mm from the weld centre, one side of it only"
        in preflight(plan(loaded, source).groups, source).warnings[0]
    )


def test_the_readers_on_the_grid_inherit_the_checks(tmp_path):
    """read_hardness_csv and read_geometry_csv (the engine's) refuse what read_profile_points refuses."""
    x = np.linspace(-0.1, 0.1, 201)
    with pytest.raises(ValueError, match=r"t\.csv:1: the position column"):
        profiles.read_hardness_csv(write(tmp_path, "t.csv", traverse_text("Position (in),HV")), x)
    with pytest.raises(ValueError, match=r"z\.csv:1: the height_mm column"):
        profiles.read_geometry_csv(write(tmp_path, "z.csv", traverse_text("position_mm,height (cm)")), x)
    h = profiles.read_hardness_csv(write(tmp_path, "c.csv", traverse_text("Position (cm),HB", position_scale=0.1)), x)
    assert h[100] == pytest.approx(330.0 / HB_PER_HV, rel=1e-12)


# ---------------------------------------------------------------- the fuzz

FUZZ = settings(
    max_examples=200,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
VALUE_NAMES = ("hardness_hv", "height_mm", "value")
GRID_M = np.linspace(-0.1, 0.1, 41)


@FUZZ
@given(
    st.one_of(
        st.binary(max_size=600),
        st.text(max_size=400).map(lambda t: t.encode("utf-8", "surrogatepass")),
        st.lists(
            st.sampled_from(
                [
                    "position_mm",
                    "Position (cm)",
                    "HV10",
                    "HBW",
                    "HRC",
                    "x (in)",
                    ";",
                    ",",
                    "\t",
                    " ",
                    "\n",
                    "\r\n",
                    '"',
                    "1",
                    "-2,5",
                    "3.25",
                    "nan",
                    "-",
                    "#",
                    "",
                    "Weld 17",
                    "mm",
                    "µm",
                    "\ufeff",
                    "inf",
                    "1e999",
                    "(",
                    "_",
                ]
            ),
            max_size=60,
        ).map(lambda parts: "".join(parts).encode("utf-8")),
    )
)
def test_no_bytes_raise_anything_but_a_value_error_naming_the_file(tmp_path_factory, raw):
    """read_profile_points (traverses, geometry, measurements) and the engine's readers on the grid."""
    path = tmp_path_factory.mktemp("fuzz") / "profile.csv"
    path.write_bytes(raw)
    for value_name in VALUE_NAMES:
        try:
            x, v = profile_files.read_profile_points(path, 1.0, value_name)
        except ValueError as err:
            assert str(path) in str(err), err
            continue
        assert x.size == v.size >= 2 and np.all(np.diff(x) > 0) and np.all(np.isfinite(x)) and np.all(np.isfinite(v))
    for on_grid in (profiles.read_hardness_csv, profiles.read_geometry_csv):
        try:
            assert np.all(np.isfinite(on_grid(path, GRID_M)))
        except ValueError as err:
            assert str(path) in str(err), err
    profile_files.take_notes()


POSITION_WRITTEN = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "µm": 1e-6}
HARDNESS_WRITTEN = {"HV": 1.0, "HV10": 1.0, "HB": 1.0 / HB_PER_HV, "HBW 2.5/187.5": 1.0 / HB_PER_HV}


@st.composite
def table(draw):
    """(file bytes, positions m, values HV) of a valid traverse in a drawn layout: header or none, units in the
    header or a unit row, delimiter (spaces too), decimal comma, quotes, lines above the header, comments, blank cells,
    descending order, encoding and line ends."""
    n = draw(st.integers(2, 25))
    written = sorted(draw(st.lists(st.integers(-(10**6), 10**6), min_size=n, max_size=n, unique=True)))
    positions = [w / 100 for w in written]  # two decimals in the written unit
    hardness = draw(st.lists(st.integers(15000, 60000).map(lambda h: h / 100), min_size=n, max_size=n))
    layout = draw(st.sampled_from(["none", "header", "unit_row"]))
    p_unit = "mm" if layout == "none" else draw(st.sampled_from(sorted(POSITION_WRITTEN)))
    h_unit = "HV" if layout == "none" else draw(st.sampled_from(sorted(HARDNESS_WRITTEN)))
    delimiter = draw(st.sampled_from([",", ";", "\t", " "]))
    comma = delimiter != "," and draw(st.booleans())
    quote = draw(st.booleans())

    def cell(x):
        text = repr(x).replace(".", ",") if comma else repr(x)
        return f'"{text}"' if quote else text

    rows = [[cell(p), cell(h)] for p, h in zip(positions, hardness)]
    blanks = draw(st.lists(st.integers(0, n), max_size=3))
    for k in sorted(blanks, reverse=True):
        no_reading = ["NaN", "-"] if delimiter == " " else ["", "NaN", "-"]
        rows.insert(k, [cell(draw(st.integers(-9, 9)) + 0.5), draw(st.sampled_from(no_reading))])
    if draw(st.booleans()):
        rows.reverse()
    between = "   " if delimiter == " " else delimiter  # names that hold spaces, set apart
    header = {
        "none": [],
        "header": [f"Position ({p_unit}){between}Hardness ({h_unit})"],
        "unit_row": [f"Position{between}Hardness", f"{p_unit}{between}{h_unit}"],
    }[layout]
    above = draw(st.sampled_from([[], ["Weld 17 survey"], ["Weld 17 survey", "Date: 2026-03-01"]]))
    lines = (above if layout != "none" else []) + header + [delimiter.join(r) for r in rows]
    if draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), "# HV10 every 2 mm")
    text = draw(st.sampled_from(["\n", "\r\n"])).join(lines) + "\n"
    encoding = draw(st.sampled_from(["utf-8", "utf-8-sig", "cp1252", "utf-16"]))
    expected_m = np.array(positions) * POSITION_WRITTEN[p_unit]
    return text.encode(encoding), expected_m, np.array(hardness) * HARDNESS_WRITTEN[h_unit]


@FUZZ
@given(table())
def test_valid_tables_read_back_as_the_numbers_written(tmp_path_factory, drawn):
    """The written numbers times their unit's factor, to the bit."""
    raw, positions_m, hardness_hv = drawn
    path = tmp_path_factory.mktemp("table") / "traverse.csv"
    path.write_bytes(raw)
    x, hv = profile_files.read_profile_points(path, 1.0, "hardness_hv")
    assert np.array_equal(x, positions_m) and np.array_equal(hv, hardness_hv)
    profile_files.take_notes()


def test_calibrate_refuses_a_traverse_it_cannot_read_in_one_line(short_study, tmp_path, capsys):
    """The measurements' check read the traverse unguarded: an HRC traverse (now refused by the reader) would end
    in a traceback; every reader's fault is a ParameterError, one line wherever it surfaces."""
    data = short_study()
    data.pop("variant")
    data["calibrate"] = {"parameters": {"wear.coefficient_scale": [0.1, 10.0]}}
    config = tmp_path / "cal.toml"
    config.write_text(toml_text(data))
    folder = tmp_path / "measured"
    folder.mkdir()
    write(folder, "w.csv", "position_mm,HRC\n" + "".join(f"{x},30\n" for x in range(-100, 101, 10)))
    for mgt in (1, 2):
        write(
            folder,
            f"w_mgt_{mgt}.csv",
            "position_mm,height_mm\n" + "".join(f"{x},{1e-3 * ((x * 7) % 11)}\n" for x in range(-600, 601, 5)),
        )
    out = tmp_path / "out"
    err = refused(
        capsys,
        ["calibrate", str(config), str(folder), "--out", str(out)],
        out,
        "is in HRC, a hardness scale that is not converted",
    )
    assert len(err.strip().splitlines()) == 1 and "w.csv" in err
    assert isinstance(profile_files.ProfileFileError("x.csv:1: bad"), ParameterError)


def test_within_read_once_a_file_is_read_from_its_disk_once(tmp_path, monkeypatch):
    """Inside read_once a profile is read at its first read and kept (a change meanwhile is not seen: what runs is
    what was checked); outside it every read reads the file."""
    path = tmp_path / "traverse.csv"
    path.write_text("position_mm,hardness_hv\n-10,300\n10,280\n")
    reads = []
    read = profile_files.file_bytes
    monkeypatch.setattr(profile_files, "file_bytes", lambda p: reads.append(p) or read(p))
    with profile_files.read_once():
        first = profile_files.read_profile_points(path, column_scale=1.0, value_name="hardness_hv")
        path.write_text("position_mm,hardness_hv\n-10,310\n10,290\n")
        again = profile_files.read_profile_points(path, column_scale=1.0, value_name="hardness_hv")
    assert len(reads) == 1 and list(again[1]) == list(first[1]) == [300.0, 280.0]
    assert list(profile_files.read_profile_points(path, column_scale=1.0, value_name="hardness_hv")[1]) == [310, 290]
    assert len(reads) == 2 and not profile_files.HELD
