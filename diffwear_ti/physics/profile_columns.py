"""The columns of a measured profile file: the words that name a position or a value column, the units and the
hardness scales a header names, and what the reader does with each (docs/traverse.md section 1).

:mod:`.profile_files` reads the file; this module tells, from a header field (and its unit row's cell), which
column it is and what its numbers are in, and refuses a unit or a hardness scale it cannot convert.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..core.constants import HB_PER_HV
from ..core.errors import ParameterError

POSITION_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "µm": 1e-6, "μm": 1e-6, "um": 1e-6}
"""A position column's units (to m), named in its header: ``position_mm``, ``x (m)``, ``distance [cm]``."""
BRINELL = 1.0 / HB_PER_HV
HARDNESS_SCALES = {"hv": 1.0, "vickers": 1.0, "hb": BRINELL, "hbw": BRINELL, "hbs": BRINELL, "brinell": BRINELL}
"""Hardness scales read, to HV: a Brinell hardness (HB, HBW, HBS) by HV = HB / 0.95
(:data:`~diffwear_ti.core.constants.HB_PER_HV`)."""
OTHER_HARDNESS_SCALES = re.compile(r"^(hr[a-z]?|rockwell|hk|knoop|hs|hsd|shore|hl|hld|leeb|ld|hm|martens)$")
"""Hardness scales that have no conversion to HV here (Rockwell, Knoop, Shore, Leeb, Martens): refused."""
VALUE_UNITS = {"hardness_hv": HARDNESS_SCALES, "height_mm": {"mm": 1.0, "µm": 1e-3, "μm": 1e-3, "um": 1e-3, "m": 1e3}}
"""A value column's units, to the unit of ``value_name`` (HV, mm)."""
DEFAULT_UNITS = {"position": "mm", "hardness_hv": "hv", "height_mm": "mm"}
"""The unit of a column whose header names none (and of a file without a header)."""
POSITION_WORDS = ("position", "distance", "pos", "x", "abstand", "distanz", "posición", "posizione")
VALUE_WORDS = {
    "hardness_hv": (
        "hard",
        "hv",
        "hb",
        "hbw",
        "hbs",
        "vickers",
        "brinell",
        "hrc",
        "hrb",
        "hk",
        "härte",
        "haerte",
        "dureté",
        "durete",
        "dureza",
        "durezza",
        "hardheid",
    ),
    "height_mm": ("height", "profile", "deviation", "z", "höhe", "hoehe", "hauteur", "altura"),
}
"""Words that name a column (a word of its header, or its header's first letters for the longer ones), in
English and in the languages of European spreadsheets."""
FOREIGN_UNITS = (
    "in",
    "inch",
    "inches",
    "ft",
    "foot",
    "feet",
    "yd",
    "yard",
    "yards",
    "mil",
    "mils",
    "thou",
    "km",
    "dm",
    "nm",
)
"""Units the reader does not convert, read as units (and refused) where a header names them alone, or as a longer
trailing word (trailing words of up to 3 letters all are read as units but the few of NOT_UNITS)."""
NOT_UNITS = ("the", "of", "at", "to", "on", "by", "re", "end", "top", "no", "nr", "id", "avg", "max", "min")
"""Short trailing words of a header that name no unit (``Distance to end``)."""
MISSING_CELLS = frozenset(("", "nan", "-", "–", "—", "n/a", "na", "#n/a", "null"))
"""What a spreadsheet writes in a cell with no reading: the row is skipped (and counted in a note)."""


class ProfileFileError(ParameterError):
    """A fault of a profile file, its message ``'PATH:LINE: reason'``: a ValueError, and a ParameterError, so that
    wherever it surfaces the command refuses it in one line."""

    def __init__(self, message: str):
        where, _, reason = message.partition(": ")
        super().__init__(where, reason)


@dataclass(frozen=True)
class Column:
    index: int
    label: str
    unit: str
    factor: float


def conversion_note(what, unit):
    """What the reader says of a column it converts."""
    if what == "hardness_hv":
        return f"read {unit.upper() if len(unit) <= 3 else unit.capitalize()}, converted to HV by HV = HB/{HB_PER_HV:g}"
    return f"read {'positions' if what == 'position' else 'heights'} in {unit}, converted to mm"


def words(name):
    """The letter words of a header field, lower case (``'Position (mm)'`` -> position, mm)."""
    return re.findall(r"[^\W\d_]+", name.lower())


def named_column(names, words_of_column):
    for i, name in enumerate(names):
        tokens = words(name)
        if any(w in tokens or (len(w) > 2 and name.lower().startswith(w)) for w in words_of_column):
            return i
    return None


def named_columns(names, value_name):
    """(position, value) indices among a header's names (None where a column is not named)."""
    position = named_column(names, POSITION_WORDS)
    others = [n if i != position else "" for i, n in enumerate(names)]
    return position, named_column(others, VALUE_WORDS.get(value_name, ()))


def unit_word(text, names_column, unit_cell=False):
    """The unit a header field names: its last (bracketed) group, the word after its last '_', a short last word,
    or the whole of a unit row's cell; None where it names none."""
    text = text.lower().strip()
    bracketed = re.findall(r"[(\[{]([^)\]}]*)[)\]}]", text)
    if bracketed:
        return bracketed[-1].strip() or None
    if unit_cell:
        return None if text in MISSING_CELLS else text
    parts = text.rsplit("_", 1) if "_" in text else text.split()
    if len(parts) < 2:  # a name of one word is a unit only where it is one (a column headed 'cm')
        return text if text in POSITION_UNITS or text in VALUE_UNITS["height_mm"] or text in FOREIGN_UNITS else None
    last = parts[-1].strip()
    if (
        not last
        or last in names_column
        or last in NOT_UNITS
        or (len(words(last)) == 1 and len(last) > 3 and last not in FOREIGN_UNITS)
    ):
        return None
    return last


def column(path, lineno, name, index, unit_cell, role):
    """The :class:`Column` of header field ``name`` (and its unit row's cell) for ``role``: 'position' or a
    value_name."""
    label = f"{name!r} (column {index + 1})"
    where = f"{path}:{lineno}: the {'position' if role == 'position' else role} column {label}"
    scale = hardness_scale(where, f"{name} {unit_cell}") if role == "hardness_hv" else None
    if scale:
        return Column(index, label, scale, HARDNESS_SCALES[scale])
    units = POSITION_UNITS if role == "position" else VALUE_UNITS.get(role)
    if units is None:  # a value the reader has no units for: its numbers as written
        return Column(index, label, "", 1.0)
    names_column = POSITION_WORDS if role == "position" else VALUE_WORDS.get(role, ())
    found = {u for u in (unit_word(name, names_column), unit_word(unit_cell, names_column, unit_cell=True)) if u}
    if len(found) > 1:
        raise ProfileFileError(f"{where} names {' and '.join(sorted(found))}: which is its unit?")
    unit = found.pop() if found else DEFAULT_UNITS["position" if role == "position" else role]
    if unit not in units:
        known = ", ".join(dict.fromkeys(k.replace("μ", "µ") for k in units))
        raise ProfileFileError(f"{where} is in {unit!r}, a unit the reader does not know (it reads {known})")
    return Column(index, label, unit, units[unit])


def hardness_scale(where, text):
    """The hardness scale a column's header (and unit row) names, or None; another scale, or two that differ, are
    refused."""
    scales = {w for w in words(text) if w in HARDNESS_SCALES or OTHER_HARDNESS_SCALES.match(w)}
    other = sorted(s for s in scales if s not in HARDNESS_SCALES)
    if len({HARDNESS_SCALES.get(s) for s in scales}) > 1 or len(other) > 1:
        raise ProfileFileError(f"{where} names {len(scales)} hardness scales: {', '.join(sorted(scales))}")
    if other:
        raise ProfileFileError(
            f"{where} is in {other[0].upper()}, a hardness scale that is not converted: give HV "
            f"(Vickers) or HB/HBW (Brinell, converted by HV = HB/{HB_PER_HV:g})"
        )
    return min(scales, key=lambda s: (len(s), s)) if scales else None
