"""Measured welds for a calibration (``diffwear calibrate CONFIG MEASUREMENTS...``), in ``assess``'s conventions.

Per weld ``NAME``: ``NAME.csv``, its hardness traverse; ``NAME_geometry.csv``, its profile at 0 MGT (without one
the rail starts flat); and two or more ``NAME_mgt_<T>.csv``, its profile measured after T MGT (position mm from
the weld centre, height mm, the geometry's format), over the wear section or a part of it that overlaps the
traverse. MEASUREMENTS are such files or folders of them. Every fault is refused before anything runs, naming the
file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import ParameterError
from ..physics import profiles
from ..runs.variant_checks import height_rms_refusal
from .assess import GEOMETRY_SUFFIX

PROFILE_NAME = re.compile(r"^(?P<weld>.+)_mgt_(?P<mgt>[0-9]+(\.[0-9]+)?)$")
PROFILE_MARK = "_mgt_"
"""A file whose name holds this is a measured profile: where the rest does not parse, it is refused, not read as a
weld's traverse."""
MIN_FITTED_POINTS = 5
"""A profile's points within the wear section the fit needs at least (its line takes two)."""


@dataclass(frozen=True)
class MeasuredProfile:
    mgt: float
    path: Path
    x_from_weld_m: np.ndarray
    height_m: np.ndarray


@dataclass(frozen=True)
class MeasuredWeld:
    name: str
    hardness_csv: Path
    geometry_csv: Path | None
    profiles: tuple  # MeasuredProfile, by MGT


def measurement_files(paths) -> list:
    """Every CSV named, or in a folder named, as resolved paths (sorted within a folder)."""
    files = []
    for arg in paths:
        path = Path(arg)
        if path.is_dir():
            found = sorted(path.glob("*.csv"))
            if not found:
                raise ParameterError("MEASUREMENTS", "holds no CSV", str(path))
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise ParameterError("MEASUREMENTS", "no such file or folder", str(path))
    return [f.resolve() for f in files]


def read_profile(path, mgt) -> MeasuredProfile:
    try:
        x, z = profiles.read_profile_points(path, column_scale=1e-3, value_name="height_mm")
    except (OSError, ValueError, UnicodeDecodeError) as err:
        raise ParameterError("MEASUREMENTS", str(err), str(path)) from None
    return MeasuredProfile(mgt, Path(path), x, z)


def detrended(x_m, height_m):
    """Heights less their least-squares line (the mean and the linear trend a measurement cannot fix)."""
    design = np.stack([np.ones_like(x_m), x_m - x_m.mean()], axis=1)
    coefficients, *_ = np.linalg.lstsq(design, height_m, rcond=None)
    return height_m - design @ coefficients


def measured_welds(paths) -> list:
    """The welds of the measurement files, each with its profiles by MGT; refused: a weld without its
    traverse, with fewer than two measured MGT, or an MGT given twice."""
    files = measurement_files(paths)
    hardness, geometry, measured = {}, {}, {}
    for f in files:
        match = PROFILE_NAME.match(f.stem)
        if match:
            measured.setdefault(match["weld"], []).append((float(match["mgt"]), f))
        elif PROFILE_MARK in f.stem:
            raise ParameterError(
                "MEASUREMENTS",
                f"{f.name}: a measured profile is named NAME_mgt_<T>.csv, T the MGT "
                f"after which it was measured (a number > 0: weld_A_mgt_12.5.csv); "
                f"'{f.stem.rsplit(PROFILE_MARK, 1)[1]}' is none",
                str(f),
            )
        elif f.stem.endswith(GEOMETRY_SUFFIX):
            geometry[f.stem[: -len(GEOMETRY_SUFFIX)]] = f
        else:
            hardness[f.stem] = f
    if not measured:
        raise ParameterError("MEASUREMENTS", "no measured profile (NAME_mgt_<T>.csv) among the files")
    welds = []
    for name in sorted(measured):
        if name not in hardness:
            raise ParameterError(
                "MEASUREMENTS",
                f"weld {name}: its hardness traverse {name}.csv is missing",
                str(measured[name][0][1].parent),
            )
        taken = sorted(measured[name])
        mgts = [t for t, _ in taken]
        if len(mgts) < 2:
            raise ParameterError(
                "MEASUREMENTS",
                f"weld {name}: needs profiles at two or more MGT, has {len(mgts)} ({taken[0][1].name})",
                str(taken[0][1]),
            )
        if len(set(mgts)) != len(mgts) or mgts[0] <= 0:
            raise ParameterError(
                "MEASUREMENTS",
                f"weld {name}: the MGT of its profiles must increase from above "
                f"0, each once; got {', '.join(f'{t:g}' for t in mgts)}",
                str(taken[0][1]),
            )
        welds.append(
            MeasuredWeld(name, hardness[name], geometry.get(name), tuple(read_profile(f, t) for t, f in taken))
        )
    return welds


def check_measurements(welds, config):
    """Each profile against the config's section and the weld's traverse: the part of it within the wear section
    (the span the fit uses: a profile shorter than the section is fitted where it is) must hold MIN_FITTED_POINTS
    points and overlap the traverse, and have heights of a rail (its rms about its line between 0.1 um and 5 mm)."""
    start = -config.section.weld_position_m
    end = config.section.length_m + start
    tolerance = 1e-12
    for weld in welds:
        traverse, _ = profiles.read_profile_points(weld.hardness_csv, column_scale=1.0, value_name="hardness_hv")
        for p in weld.profiles:
            x, where = p.x_from_weld_m, str(p.path)
            inside = (x >= start - tolerance) & (x <= end + tolerance)
            if np.count_nonzero(inside) < MIN_FITTED_POINTS:
                raise ParameterError(
                    "MEASUREMENTS",
                    f"spans {1e3 * x[0]:g} to {1e3 * x[-1]:g} mm from the weld, "
                    f"{np.count_nonzero(inside)} point(s) within the wear section ({1e3 * start:g} "
                    f"to {1e3 * end:g} mm): a fit needs {MIN_FITTED_POINTS}",
                    where,
                )
            x, height = x[inside], p.height_m[inside]
            if x[-1] < traverse[0] or x[0] > traverse[-1]:
                raise ParameterError(
                    "MEASUREMENTS",
                    f"its span in the wear section ({1e3 * x[0]:g} to "
                    f"{1e3 * x[-1]:g} mm) misses the hardness traverse {weld.hardness_csv.name} "
                    f"({1e3 * traverse[0]:g} to {1e3 * traverse[-1]:g} mm): it shows no wear of "
                    f"the weld zone",
                    where,
                )
            refusal = height_rms_refusal(float(np.sqrt(np.mean(detrended(x, height) ** 2))))
            if refusal:
                raise ParameterError("MEASUREMENTS", refusal, where)
