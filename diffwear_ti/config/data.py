"""Config data, the dict form of a config (a TOML file's tables), edited in one place: a dotted key set
(``assign_key``, what a [sweep], a [[case]], a draw and :meth:`Config.with_keys` set; ``DOTTED_KEY`` what such a key
looks like, ``same_setting`` whether two of them set one value), the variants' CSV paths made absolute
(``resolve_paths``), and the flat {dotted key: value} view (``flat_keys``)."""

from __future__ import annotations

import re
from pathlib import Path

from ..core.errors import ParameterError

DOTTED_KEY = re.compile(r"^(?P<group>[a-z_]+)(\[(?P<index>\d+)\])?\.(?P<key>[a-z0-9_]+)$")
"""A dotted key: ``group.key``, ``vehicle.key`` (every vehicle's) or ``vehicle[i].key`` (one table's)."""


def same_setting(key, other) -> bool:
    """Whether two dotted keys set one value: the same group and key, at the same table index or where either has
    none (``vehicle.speed_km_h`` sets every vehicle's, ``vehicle[0].speed_km_h`` the first's); a text that is no
    dotted key sets nothing here (assign_key refuses it)."""
    a, b = DOTTED_KEY.match(str(key)), DOTTED_KEY.match(str(other))
    if a is None or b is None or (a["group"], a["key"]) != (b["group"], b["key"]):
        return False
    return a["index"] is None or b["index"] is None or a["index"] == b["index"]


def assign_key(data, dotted, value, source=None, table="sweep"):
    """Set a dotted key (group.key, vehicle.key for every vehicle, vehicle[i].key, variant.key) in config data;
    a fault names the key as ``table.dotted`` (the table that gave it: a [sweep], a [[case]], a draw)."""
    m = DOTTED_KEY.match(dotted)
    if not m:
        raise ParameterError(f"{table}.{dotted}", "keys look like 'group.key' or 'vehicle[i].key'", source)
    group, index, key = m["group"], m["index"], m["key"]
    if group in ("vehicle", "variant"):
        tables = data.setdefault(group, [{}])
        if group == "variant" and len(tables) != 1:
            raise ParameterError(f"{table}.{dotted}", "a sweep over variant keys needs exactly one [[variant]]", source)
        targets = tables if index is None else [tables[int(index)]] if int(index) < len(tables) else None
        if targets is None:
            raise ParameterError(f"{table}.{dotted}", f"there is no {group}[{index}]", source)
        for t in targets:
            t[key] = value
    else:
        data.setdefault(group, {})[key] = value


def resolve_paths(data: dict, base_dir):
    """CSV paths of the variants (and cases and sweeps) relative to the config file's folder, made absolute."""
    base_dir = Path(base_dir)

    def fix(value):
        if isinstance(value, str) and value and not Path(value).is_absolute():
            return str((base_dir / value).resolve())
        return value

    for table in data.get("variant", []) if isinstance(data.get("variant"), list) else []:
        if isinstance(table, dict):
            for key in ("hardness_csv", "geometry_csv"):
                if key in table:
                    table[key] = fix(table[key])
    for case in data.get("case", []) if isinstance(data.get("case"), list) else []:
        if isinstance(case, dict):
            for key in ("variant.hardness_csv", "variant.geometry_csv"):
                if key in case:
                    case[key] = fix(case[key])
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        for key in ("variant.hardness_csv", "variant.geometry_csv"):
            if isinstance(sweep.get(key), list):
                sweep[key] = [fix(v) for v in sweep[key]]
    return data


def flat_keys(data, prefix=""):
    """{dotted key: value} of a nested config dict (lists of tables indexed: vehicle[0].speed_km_h)."""
    out = {}
    if isinstance(data, dict):
        for k, v in data.items():
            out.update(flat_keys(v, f"{prefix}.{k}" if prefix else k))
    elif isinstance(data, list) and data and all(isinstance(v, dict) for v in data):
        for i, v in enumerate(data):
            out.update(flat_keys(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = data
    return out
