"""How a parameter is declared and checked: a dataclass field carrying its documentation and its check, and the base
of every parameter group (validation, dict and TOML round trip)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field

from ..core.errors import ParameterError


def param(doc: str, check: str = "finite", default=dataclasses.MISSING, **limits):
    """A dataclass field carrying its documentation and its check.

    check: ``positive`` (> 0), ``nonnegative`` (>= 0), ``finite``, ``range``
    (``lo``/``hi``, inclusive unless ``lo_open``/``hi_open``; ``hint``, what a value looks like, said with a
    refusal: a plausible range whose ends lie a factor of ten or more beyond any rail's or vehicle's, so that a
    value in another unit (cm^2 for m^2, mm for m, a percentage for a ratio) is refused, not run), ``choice``
    (``choices``), ``positive_or_inf`` (> 0, inf allowed), ``text``; a ``tuple`` field is a non-empty list of
    numbers, each under the check (``integers``: whole numbers; ``empty_ok``: the empty list too). A choice's
    documentation ends with the values it allows (but a yes/no's, and
    the empty text that stands for none).

    ``used_with`` ({option: allowed values}): the key has an effect only where every named option of its group has
    one of its values; set to anything but its default under another value, it is one of the group's
    :meth:`ParameterGroup.unread_keys` that is set, which a run refuses where no config of its sweep reads it (a
    weld's Delta on a homogeneous rail is never run as if it were read).
    """
    choices = [c for c in limits.get("choices", ()) if c != "" and not isinstance(c, bool)]
    if check == "choice" and choices:
        doc = f"{doc}; one of {', '.join(repr(c) for c in choices)}"
    meta = dict(doc=doc, check=check, **limits)
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def shown_value(value) -> str:
    """An option's value as a refusal shows it: true/false as TOML writes them, text quoted and numbers as Python
    prints them (study_config.toml_value is a value as a config file holds it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def unused_reason(option_key: str, value, values) -> str:
    """Why a key set under option ``option_key`` = ``value`` is refused: it is read only under ``values``."""
    allowed = " or ".join(shown_value(v) for v in values)
    return (
        f"has no effect with {option_key} = {shown_value(value)} (it is read with {option_key} {allowed}): set "
        f"{option_key}, or leave the key out"
    )


def check_value(key: str, value, ftype: type, meta: dict):
    check = meta["check"]
    if ftype is tuple:
        if not isinstance(value, (list, tuple)) or not (value or meta.get("empty_ok")):
            raise ParameterError(
                key, f"must be a {'' if meta.get('empty_ok') else 'non-empty '}list of numbers, got {value!r}"
            )
        element = int if meta.get("integers") else float
        return tuple(check_value(f"{key}[{i}]", v, element, meta) for i, v in enumerate(value))
    if ftype is bool:
        if not isinstance(value, bool):
            raise ParameterError(key, f"must be true or false, got {type(value).__name__} {value!r}")
        return value
    if ftype is str:
        if not isinstance(value, str):
            raise ParameterError(key, f"must be a string, got {type(value).__name__} {value!r}")
        if check == "choice" and value not in meta["choices"]:
            raise ParameterError(key, f"must be one of {list(meta['choices'])}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(key, f"must be a number, got {type(value).__name__} {value!r}")
    if ftype is int:
        if isinstance(value, float):
            if not value.is_integer():
                raise ParameterError(key, f"must be an integer, got {value!r}")
            value = int(value)
    else:
        value = float(value)
    if math.isnan(value):
        raise ParameterError(key, "must be a number, got NaN")
    if math.isinf(value) and check not in ("positive_or_inf", "radius_or_inf"):
        raise ParameterError(key, f"must be finite, got {value!r}")
    if check in ("positive", "positive_or_inf") and not value > 0:
        raise ParameterError(key, f"must be > 0, got {value!r}")
    if check == "radius_or_inf" and (value == 0 or value == -math.inf):
        raise ParameterError(key, f"must be a radius (negative: concave) or inf (flat), got {value!r}")
    if check == "nonnegative" and not value >= 0:
        raise ParameterError(key, f"must be >= 0, got {value!r}")
    if check == "range":
        lo, hi = meta.get("lo", -math.inf), meta.get("hi", math.inf)
        lo_ok = value > lo if meta.get("lo_open") else value >= lo
        hi_ok = value < hi if meta.get("hi_open") else value <= hi
        if not (lo_ok and hi_ok):
            left = "(" if meta.get("lo_open") else "["
            right = ")" if meta.get("hi_open") else "]"
            hint = f" ({meta['hint']})" if "hint" in meta else ""
            raise ParameterError(key, f"must lie in {left}{lo:g}, {hi:g}{right}{hint}, got {value!r}")
    return value


class ParameterGroup:
    """Base of the parameter dataclasses: validation and dict/TOML round trip."""

    SECTION = ""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            key = f"{self.SECTION}.{f.name}"
            ftype = {"float": float, "int": int, "str": str, "bool": bool, "tuple": tuple}[
                f.type if isinstance(f.type, str) else f.type.__name__
            ]
            object.__setattr__(self, f.name, check_value(key, getattr(self, f.name), ftype, f.metadata))
        self._check_consistency()

    def unread_keys(self, prefix: str | None = None) -> list:
        """(key, set, reason) of every key whose options (``used_with``) have values that do not read it, and
        whether it is set away from its default there: ``prefix`` names the table (default the group's section)."""
        prefix = prefix or self.SECTION
        out = []
        for f in dataclasses.fields(self):
            for option, values in f.metadata.get("used_with", {}).items():
                if getattr(self, option) not in values:
                    reason = unused_reason(f"{prefix}.{option}", getattr(self, option), values)
                    out.append((f"{prefix}.{f.name}", getattr(self, f.name) != f.default, reason))
                    break
        return out

    def _check_consistency(self):
        """Checks that involve more than one field (overridden where needed)."""

    @classmethod
    def from_dict(cls, data: dict, section: str | None = None, source: str | None = None):
        section = section or cls.SECTION
        if not isinstance(data, dict):
            raise ParameterError(section, f"must be a table, got {type(data).__name__}", source)
        names = {f.name: f for f in dataclasses.fields(cls)}
        for key in data:
            if key not in names:
                raise ParameterError(f"{section}.{key}", f"unknown key (known: {', '.join(names)})", source)
        for name, f in names.items():
            required = f.default is dataclasses.MISSING
            if required and name not in data:
                raise ParameterError(f"{section}.{name}", f"missing key ({f.metadata['doc']})", source)
        try:
            obj = cls(**data)
        except ParameterError as err:
            raise ParameterError(err.key.replace(cls.SECTION, section, 1), err.reason, source) from None
        return obj

    def to_dict(self) -> dict:
        return {
            f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v for f in dataclasses.fields(self)
        }

    @classmethod
    def describe(cls) -> list[tuple[str, str, object]]:
        """(key, documentation, default or None) for every key, for docs and CLI help."""
        out = []
        for f in dataclasses.fields(cls):
            default = None if f.default is dataclasses.MISSING else f.default
            out.append((f"{cls.SECTION}.{f.name}", f.metadata["doc"], default))
        return out
