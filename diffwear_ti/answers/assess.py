"""Weld life from measured hardness traverses (``diffwear assess CONFIG WELDS...``).

Every weld is one variant of one study: its hardness from its traverse (a CSV of position mm from the weld
centre, HV), its initial geometry from a measured profile beside it where there is one (``NAME_geometry.csv``:
position mm from the weld centre, height mm), flat otherwise. The config gives the track, the traffic, the
service life (``study.total_mgt``) and the limits (``study.flatness_limit_mm``, ``gradient_limit_mrad``,
``ramp_limit_mrad``). Outside a traverse the hardness is held at its end values: a traverse should reach the
parent rail on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..core.errors import ParameterError
from ..physics import profiles
from ..physics.hardness_fit import fit_weld_repair

GEOMETRY_SUFFIX = "_geometry"


@dataclass(frozen=True)
class Weld:
    name: str
    hardness_csv: Path
    geometry_csv: Path | None


def check_geometries_have_traverses(folder: Path):
    """Refuses a NAME_geometry.csv without its NAME.csv beside it: that weld would run flat, its measured profile
    never read (a file named for another weld, weldC_geometry.csv beside weld_C.csv)."""
    for geometry in sorted(folder.glob(f"*{GEOMETRY_SUFFIX}.csv")):
        traverse = geometry.with_name(geometry.stem[: -len(GEOMETRY_SUFFIX)] + ".csv")
        if not traverse.is_file():
            raise ParameterError(
                "WELDS",
                f"{geometry.name} is a weld's measured profile, but no traverse {traverse.name} is beside it: name it "
                f"after its weld's traverse (NAME.csv and NAME{GEOMETRY_SUFFIX}.csv), or move it out of the folder",
                str(folder),
            )


def weld_files(paths) -> list:
    """The welds named on the command line: hardness CSVs, or folders of them (every ``*.csv`` but the
    ``*_geometry.csv`` beside them, by name)."""
    welds = []
    for arg in paths:
        path = Path(arg)
        if path.is_dir():
            found = sorted(p for p in path.glob("*.csv") if not p.stem.endswith(GEOMETRY_SUFFIX))
            if not found:
                raise ParameterError("WELDS", "holds no hardness CSV (*.csv)", str(path))
            check_geometries_have_traverses(path)
        elif path.is_file():
            found = [path]
        else:
            raise ParameterError("WELDS", "no such file or folder", str(path))
        for hardness in found:
            geometry = hardness.with_name(hardness.stem + GEOMETRY_SUFFIX + hardness.suffix)
            welds.append(Weld(hardness.stem, hardness.resolve(), geometry.resolve() if geometry.is_file() else None))
    names = [w.name for w in welds]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ParameterError("WELDS", f"two traverses with the same name: {', '.join(twice)}")
    return welds


def weld_variant(weld) -> dict:
    """The [[variant]] table of a measured weld (anything with a name, a hardness_csv and a geometry_csv or None):
    its traverse and, where there is one, its measured starting profile, positions from the weld centre."""
    return {
        "name": weld.name,
        "hardness_model": "csv",
        "hardness_csv": str(weld.hardness_csv),
        "csv_positions": "weld",
        "geometry_model": "csv" if weld.geometry_csv else "flat",
        "geometry_csv": str(weld.geometry_csv or ""),
    }


def assessment_data(data: dict, welds, source=None) -> dict:
    """The config with one variant per weld (a sweep or cases are refused: the welds are the variants)."""
    for table in ("sweep", "case"):
        if data.get(table):
            raise ParameterError(table, "assess runs the welds as the variants: no sweep or case", source)
    data = dict(data)
    data["variant"] = [weld_variant(w) for w in welds]
    return data


def fitted_repair(weld):
    """(positions m from the weld centre, hardness HV, the fitted weld repair or None) of a weld's traverse:
    the traverse read as the paper's lambda/Delta weld repair (physics.hardness_fit); None where a side of the
    weld centre is not measured."""
    points, hardness = profiles.read_profile_points(weld.hardness_csv, column_scale=1.0, value_name="hardness_hv")
    try:
        return points, hardness, fit_weld_repair(points, hardness)
    except ValueError:  # one side not measured: no lambda and Delta
        return points, hardness, None
