"""The key tables of docs/keys.md, rendered from the declarations (a test keeps them equal)."""

from __future__ import annotations

from .calibration import PARAMETERS_DOC, Calibration
from .envelope import Envelope
from .groups import Contact, Fatigue, Numerics, Plasticity, Rail, Section, Study, Track, Traffic, WearLaw
from .study_config import toml_value
from .variant import Variant
from .vehicle import Vehicle

KEY_GROUPS = [
    ("rail", Rail),
    ("track", Track),
    ("section", Section),
    ("[vehicle]", Vehicle),
    ("contact", Contact),
    ("wear", WearLaw),
    ("numerics", Numerics),
    ("study", Study),
    ("traffic", Traffic),
    ("plasticity", Plasticity),
    ("fatigue", Fatigue),
    ("[variant]", Variant),
    ("envelope", Envelope),
    ("calibrate", Calibration),
]
"""The tables of the config, (title in the docs, group), in the docs' order."""
UNITS = (
    "kg/m^3",
    "Pa",
    "m^2",
    "m^4",
    "HV",
    "m",
    "N/m",
    "kg",
    "km/h",
    "tonnes",
    "N m",
    "kg m^2",
    "m/s",
    "s",
    "Hz",
    "MGT",
    "mm",
    "mrad",
    "mm per MGT",
    "MPa",
    "MPa per HV",
    "N",
    "rad",
    "GB",
    "N s/m",
)
"""The units a key's meaning declares (its last words after a comma, before any parenthesis)."""


def declared_unit(key: str):
    """The unit a key's documentation declares (``track.pad_stiffness_n_m``: N/m), None where it declares none (a
    ratio, a count, a name) or the key is no key of the tables; ``vehicle[1].speed_km_h`` is ``vehicle.speed_km_h``."""
    section, _, name = key.partition(".")
    section = section.split("[")[0]
    for _, group in KEY_GROUPS:
        for found, meaning, _ in group.describe():
            if found == f"{section}.{name}":
                for part in reversed(meaning.split(", ")):
                    word = part.split(" (")[0].strip()
                    if word in UNITS:
                        return word
                return None
    return None


def key_tables_markdown() -> str:
    """Markdown tables of every key of every group, with its meaning and unit and its default (the README's
    block between the ``keys`` markers is this text; a test keeps them equal)."""
    out = []
    for title, group in KEY_GROUPS:
        doc = " ".join((group.__doc__ or "").split())
        out += [f"**`[{title}]`** — {doc}", "", "| key | meaning and unit | default |", "|---|---|---|"]
        for key, meaning, default in group.describe():
            shown = "required" if default is None else toml_value(default)
            out.append(f"| `{key.split('.', 1)[1]}` | {meaning} | {shown} |")
        if group is Calibration:
            out.append(f"| `parameters` | {PARAMETERS_DOC.split(': ', 1)[1]} | required for `diffwear calibrate` |")
        out.append("")
    return "\n".join(out)
