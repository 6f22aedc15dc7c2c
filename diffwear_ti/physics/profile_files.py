"""Measured profiles read from CSV files as engineers keep them (docs/traverse.md section 1).

A file holds a position column and a value column (a hardness traverse, a rail height profile), with a header
naming them and their units or without one. What the reader converts or works around (a unit, an encoding,
skipped cells, descending positions, lines above the header) it keeps as a note (:func:`take_notes`, printed
once the run's inputs pass their checks); what it cannot read for sure it refuses with a ValueError naming the
file, the line and the reason (a :class:`ProfileFileError`).
"""

from __future__ import annotations

import codecs
import contextlib
import csv
import hashlib
import math
import os
import re
from pathlib import Path

import numpy as np

from ..core.errors import ParameterError
from ..core.files import os_reason, readable_regular_file
from .profile_columns import (
    DEFAULT_UNITS,
    MISSING_CELLS,
    POSITION_UNITS,
    VALUE_UNITS,
    Column,
    ProfileFileError,
    column,
    conversion_note,
    named_columns,
)

MAX_PROFILE_FILE_BYTES = 50_000_000
"""A measured traverse or profile is a few thousand lines; a larger file is not one (refused before it is read)."""
MAX_PROFILE_LINES = 200_000
"""Lines a profile may have (20 m read every 0.1 mm; a traverse has a few hundred): a longer file is no
measurement, refused before it is parsed (a million rows take seconds to read)."""
MAX_CELL = 1e9
"""The largest number a cell may hold in its unit (1000 km of mm): beyond it no measurement, and differences of
such numbers overflow."""
THOUSANDS = re.compile(r"^[+-]?\d{1,3}(,\d{3})+$")
READ_CACHE_SIZE = 64
MAX_NOTES = 1000

NOTES: list = []
"""The notes of the files read since :func:`take_notes` last took them (``'PATH: what was done'``)."""
READ_CACHE: dict = {}
"""(path, content digest, value_name) -> (positions m, values): a file is parsed, and its notes kept, once."""
HELD: dict = {}
"""(path, value_name) -> (positions m, values) of the files read within :func:`read_once` (empty outside it)."""
HOLDING = []
"""One entry per :func:`read_once` open (they nest)."""


@contextlib.contextmanager
def read_once():
    """Within it, each profile file is read from its disk once, at its first read, and its points kept: a
    calibration runs the same traverses at every evaluation of its fit (each checked, then run), and what runs is
    then what was checked, even where a file changes meanwhile. Outside it, every read reads the file (parsed
    once per content: READ_CACHE)."""
    HOLDING.append(True)
    try:
        yield
    finally:
        HOLDING.pop()
        if not HOLDING:
            HELD.clear()


def take_notes() -> list:
    """The notes kept since the last call (each once), and forget them."""
    notes = list(dict.fromkeys(NOTES))
    NOTES.clear()
    return notes


def read_profile_points(path, column_scale=1.0e-3, value_name="value"):
    """The measured points of a profile file: (positions in m, increasing; values times ``column_scale``).

    '#' comment lines and blank lines are skipped. The delimiter is a comma, semicolon, tab or spaces (found
    from the first data line); with a semicolon, tab or spaces a decimal comma is read too, and a quoted field
    (``"271,2"``) in any. A header line names the columns and their units (``position_mm,hardness_hv``;
    ``x (m); HB``; or a row of units below it: ``mm;HV10``): the position and value columns are chosen by name,
    in any order, and converted to m and to ``value_name``'s unit (``hardness_hv``: HV; ``height_mm``: mm); a
    unit or hardness scale the reader does not know is refused. Lines above a header that names both columns
    are skipped. Without a header the file must have two columns, position in mm and the value in
    ``value_name``'s unit. A row with a blank, NaN or '-' value is skipped; positions that descend throughout
    are reversed. UTF-8, UTF-16 with its byte-order mark and Windows-1252 text are read. Every fault is a
    ValueError naming the file and the line."""
    path = Path(path)
    if HOLDING and (str(path), value_name) in HELD:
        positions, values = HELD[str(path), value_name]
        return positions.copy(), values * column_scale
    raw = file_bytes(path)
    key = (str(path), hashlib.blake2b(raw, digest_size=16).digest(), value_name)
    if key not in READ_CACHE:
        notes = []
        points = parse_profile(path, decoded_lines(path, raw, notes), value_name, notes)
        if len(READ_CACHE) >= READ_CACHE_SIZE:
            READ_CACHE.pop(next(iter(READ_CACHE)))
        READ_CACHE[key] = points
        if len(NOTES) < MAX_NOTES:
            NOTES.extend(f"{path}: {note}" for note in notes)
    positions, values = READ_CACHE[key]
    if HOLDING:
        HELD[str(path), value_name] = READ_CACHE[key]
    return positions.copy(), values * column_scale


def file_bytes(path):
    """The bytes of a regular file of at most MAX_PROFILE_FILE_BYTES and MAX_PROFILE_LINES lines."""
    try:
        readable_regular_file(path, "profile file")
    except ParameterError as err:
        raise ProfileFileError(f"{path}: {err.reason}") from None
    try:
        size = os.stat(path).st_size
        if size > MAX_PROFILE_FILE_BYTES:
            raise ProfileFileError(
                f"{path}: {size / 1e6:.0f} MB is no measured profile (at most {MAX_PROFILE_FILE_BYTES / 1e6:.0f} MB)"
            )
        raw = path.read_bytes()
    except OSError as err:
        raise ProfileFileError(f"{path}: cannot be read: {os_reason(err)}") from None
    lines = max(raw.count(b"\n"), raw.count(b"\r"))
    if lines > MAX_PROFILE_LINES:
        raise ProfileFileError(
            f"{path}: {lines} lines is no measured profile (at most {MAX_PROFILE_LINES}, 20 m read "
            f"every 0.1 mm): thin it out or cut it to the section"
        )
    return raw


def decoded_lines(path, raw, notes):
    """(line number, text) of the file's lines that are neither blank nor '#' comments."""
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        try:
            text = raw.decode("utf-16")
        except UnicodeDecodeError:
            raise ProfileFileError(f"{path}: begins as UTF-16 text but is not") from None
        notes.append("read as UTF-16 text (Excel's 'Unicode text')")
    elif b"\0" in raw:
        line = raw[: raw.index(b"\0")].count(b"\n") + 1
        raise ProfileFileError(f"{path}:{line}: holds NUL bytes: not a text file")
    else:
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as err:
            line = raw[: err.start].count(b"\n") + 1
            encoding = "cp1252" if is_cp1252(raw) else "latin-1"
            text = raw.decode(encoding)
            notes.append(
                f"not UTF-8 (line {line}): read as {encoding} text (a spreadsheet's Western European encoding)"
            )
    return [
        (n, line)
        for n, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]


def is_cp1252(raw):
    try:
        raw.decode("cp1252")
    except UnicodeDecodeError:
        return False
    return True


def parse_profile(path, lines, value_name, notes):
    """(positions in m, values in ``value_name``'s unit) of the file's lines: the header and the columns from the
    lines above the first data row, then the rows."""
    first = next((i for i, (_, text) in enumerate(lines) if is_data_row(text)), None)
    if first is None:
        raise ProfileFileError(f"{path}: needs at least two data rows")
    delimiter = find_delimiter(lines[first][1])
    position, value = choose_columns(path, lines[:first], lines[first : first + 10], delimiter, value_name, notes)
    for read, units, what in ((position, POSITION_UNITS, "position"), (value, VALUE_UNITS.get(value_name), value_name)):
        if units and read.factor != units[DEFAULT_UNITS[what]]:
            notes.append(conversion_note(what, read.unit))
    return ordered_points(path, read_rows(path, lines[first:], delimiter, position, value, value_name, notes), notes)


def is_data_row(text):
    """Two of the line's fields are numbers, or one is and the others are blank, NaN or '-' (a number with a
    thousands separator counts: it is refused as a data row's cell)."""
    fields = split_fields(text, find_delimiter(text))
    numbers = sum(number(f, None) is not None for f in fields)
    return numbers >= 2 or (
        numbers == 1 and len(fields) >= 2 and sum(f.lower() in MISSING_CELLS for f in fields) == len(fields) - 1
    )


def find_delimiter(text):
    """A line's delimiter: a semicolon, a tab or a comma, where it has one; spaces otherwise, and where its
    comma is a decimal comma between space-separated numbers (``-10 270,5``)."""
    for delimiter in (";", "\t", ","):
        if delimiter in text:
            break
    else:
        return None
    if delimiter == ",":
        spaced = [number(f, None) is not None or f.lower() in MISSING_CELLS for f in split_fields(text, None)]
        if len(spaced) > 1 and all(spaced) and not all(number(f, ",") is not None for f in split_fields(text, ",")):
            return None
    return delimiter


def split_fields(text, delimiter):
    """The stripped fields of a line; a quoted field keeps the delimiters within it (``"271,2"``)."""
    if '"' not in text:
        return [f.strip() for f in text.split(delimiter)] if delimiter else text.split()
    if delimiter is None:
        return [f.strip('"') for f in text.split()]
    try:
        fields = next(csv.reader([text], delimiter=delimiter, skipinitialspace=True))
    except csv.Error:  # a field beyond csv's limit: no profile has one
        fields = text.split(delimiter)
    return [f.strip().strip('"').strip() for f in fields]


def number(field, delimiter):
    """The number a cell holds (a decimal comma read as a point), or None."""
    if "," in field:
        if delimiter == "," and THOUSANDS.match(field):
            return None
        field = field.replace(",", ".")
    field = field.replace("\u2212", "-")  # the minus sign of a word processor
    try:
        return float(field) if "_" not in field else None
    except ValueError:
        return None


def choose_columns(path, above, data, delimiter, value_name, notes):
    """The position and value :class:`Column` of a file whose first data rows are ``data``, from its header (the
    last line above the data that names both columns, or the only one), the unit row below it (if any) and
    ``value_name``'s defaults; the lines above the header are skipped with a note."""
    first_row = data[0]
    width = max(data_width(split_fields(text, delimiter)) for _, text in data)
    if not above:
        if width != 2:
            raise ProfileFileError(
                f"{path}:{first_row[0]}: {width} columns and no header line: name the columns in a "
                f"header (e.g. 'position_mm,{value_name}') so that the right two are read"
            )
        return (
            Column(0, "column 1", "mm", POSITION_UNITS["mm"]),
            Column(1, "column 2", DEFAULT_UNITS.get(value_name, ""), 1.0),
        )
    h = header_line(path, above, delimiter, width, value_name, notes)
    lineno, text = above[h]
    names = header_names(text, delimiter, width)
    if width > len(names):
        raise ProfileFileError(
            f"{path}:{first_row[0]}: {width} columns, but the header on line {lineno} names "
            f"{len(names)}: which are the position and {value_name}?"
        )
    units = split_fields(above[h + 1][1], delimiter) if h + 1 < len(above) else []
    if any(number(u, delimiter) is not None for u in units):
        raise ProfileFileError(
            f"{path}:{above[h + 1][0]}: neither data nor the row of units below the header on line "
            f"{lineno}: {above[h + 1][1].strip()!r}"
        )
    position, value = named_columns(with_units(names, units), value_name)
    if position is None or value is None:
        if len(names) != 2:
            raise ProfileFileError(
                f"{path}:{lineno}: cannot tell the position and {value_name} columns from the "
                f"header {text.strip()!r} (name them, e.g. 'position_mm,{value_name}')"
            )
        position, value = 0, 1
    cell = lambda i: units[i] if i < len(units) else ""
    return (
        column(path, lineno, names[position], position, cell(position), "position"),
        column(path, lineno, names[value], value, cell(value), value_name),
    )


def header_line(path, above, delimiter, width, value_name, notes) -> int:
    """The index among the lines ``above`` the data of the header: the last that names the position and value
    columns (with the unit row below it, if any), or the only line; the lines above it are skipped with a note."""
    units_below = [split_fields(text, delimiter) for _, text in above[1:]] + [[]]
    headers = [
        i
        for i, (_, text) in enumerate(above)
        if None
        not in named_columns(
            with_units(header_names(text, delimiter, width), units_below[i] if i == len(above) - 2 else []), value_name
        )
    ]
    if not headers and len(above) > 1:
        raise ProfileFileError(
            f"{path}:{above[0][0]}: cannot tell the header among lines {above[0][0]}-{above[-1][0]} "
            f"above the data: none names the position and {value_name} columns (name them, e.g. "
            f"'position_mm,{value_name}', or mark the other lines with '#')"
        )
    h = headers[-1] if headers else 0
    if h < len(above) - 2:
        raise ProfileFileError(
            f"{path}:{above[h + 2][0]}: neither data nor the row of units below the header on line "
            f"{above[h][0]} (mark it with '#')"
        )
    if h:
        notes.append(f"skipped line(s) {above[0][0]}-{above[h - 1][0]} above the header on line {above[h][0]}")
    return h


def with_units(names, units):
    """A header's names each with its unit row's cell (``Härte`` over ``HV10``: the hardness column)."""
    return [f"{name} {units[i]}" if i < len(units) else name for i, name in enumerate(names)]


def data_width(fields):
    """The number of fields less the empty ones at the end (a spreadsheet's trailing delimiters)."""
    while fields and not fields[-1]:
        fields = fields[:-1]
    return len(fields)


def header_names(text, delimiter, width):
    """The fields of a header line; with spaces between the columns, names that hold spaces are kept together
    where the header is split at runs of spaces (or tabs) into as many fields as the data has."""
    names = split_fields(text, delimiter)
    if delimiter is None and len(names) != width:
        wide = [f.strip() for f in re.split(r"\s{2,}|\t", text.strip())]
        if len(wide) == width:
            return wide
    return names


def read_rows(path, lines, delimiter, position, value, value_name, notes):
    """(line numbers, positions in m, values) of the data rows; a row with no value is skipped."""
    numbers, positions, values, skipped = [], [], [], []
    for lineno, text in lines:
        fields = split_fields(text, delimiter)
        p_cell, v_cell = (fields[c.index] if c.index < len(fields) else "" for c in (position, value))
        v = None if v_cell.lower() in MISSING_CELLS else cell_number(path, lineno, v_cell, value, delimiter)
        if v is None or math.isnan(v):
            skipped.append(lineno)
            continue
        p = None if p_cell.lower() in MISSING_CELLS else cell_number(path, lineno, p_cell, position, delimiter)
        if p is None or math.isnan(p):
            raise ProfileFileError(
                f"{path}:{lineno}: the position column {position.label} holds {p_cell!r} beside the "
                f"{value_name} {v_cell!r}: every reading needs its position"
            )
        numbers.append(lineno)
        positions.append(p * position.factor)
        values.append(v * value.factor)
    if skipped:
        shown = ", ".join(str(n) for n in skipped[:5]) + (", ..." if len(skipped) > 5 else "")
        notes.append(f"skipped {len(skipped)} row(s) with a blank, NaN or '-' {value_name} (line(s) {shown})")
    return numbers, np.asarray(positions, dtype=np.float64), np.asarray(values, dtype=np.float64)


def cell_number(path, lineno, cell, column_of_cell, delimiter):
    """The number in a cell (NaN where it reads NaN); not a number, or infinite: refused naming the column."""
    value = number(cell, delimiter)
    if value is None:
        hint = " (a thousands separator? write the number without one)" if THOUSANDS.match(cell) else ""
        raise ProfileFileError(
            f"{path}:{lineno}: expected numbers in the position and value columns, got {cell!r} in "
            f"the column {column_of_cell.label}{hint}"
        )
    if not abs(value) <= MAX_CELL and not math.isnan(value):
        raise ProfileFileError(
            f"{path}:{lineno}: the column {column_of_cell.label} must be finite (within {MAX_CELL:.0e}), got {cell!r}"
        )
    return value


def ordered_points(path, rows, notes):
    """(positions in m, values), increasing: positions that descend throughout are reversed (with a note); a
    position given twice, or an order neither increasing nor descending, is refused naming the line."""
    numbers, positions, values = rows
    if positions.size < 2:
        raise ProfileFileError(f"{path}: needs at least two data rows")
    steps = np.diff(positions)
    same = np.flatnonzero(steps == 0)
    if same.size:
        k = same[0]
        raise ProfileFileError(
            f"{path}:{numbers[k + 1]}: the position of line {numbers[k]} again: a reading given "
            f"twice (or a position rounded in the export)"
        )
    if np.all(steps < 0):
        notes.append("positions descend: read in increasing order")
        return positions[::-1].copy(), values[::-1].copy()
    back = np.flatnonzero(steps < 0)
    if back.size:
        raise ProfileFileError(
            f"{path}:{numbers[back[0] + 1]}: positions must increase strictly (or descend throughout)"
        )
    return positions, values
