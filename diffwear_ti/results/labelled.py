"""A study result as a labelled ``xarray.Dataset``, and as NetCDF (the optional extra ``netcdf``: ``pip install
xarray netCDF4``), after the CF conventions (CF-1.10).

Dimensions: ``step`` (0 = the initial state, then the wear steps; coordinate ``mgt``: ``ds.swap_dims(step="mgt")``
indexes by traffic), ``increment`` (the wear steps, 1 on; coordinate ``increment_mgt``, the MGT at each
one's end), ``variant`` (the variant's name; one coordinate per swept key), ``x`` (m from the section start; the
coordinate ``x_from_weld``, m from the weld centre, ``section.weld_position_m``, negative before it).
Variables: the profiles, wear increments, hardness and initial geometry, every metric per step
(``group = "metric"``) and every diagnostic per wear step (``group = "diagnostic"``), with ``fatigue.enabled`` the
fatigue arrays (``group = "fatigue"``), each with its ``units`` (UDUNITS: MGT is ``Mt``, million tonnes) and a
``long_name``; the yes/no verdicts and the runaway cause are integer flags (``flag_values``, ``flag_meanings``).
The global attributes: ``Conventions``, the package's version, the full config (JSON), the per-variant configs,
the timings, the order of the swept keys and the names of the arrays, so :func:`dataset_fields` rebuilds the very
result.
"""

from __future__ import annotations

import json

import numpy as np

from ..config.study_config import Config
from ..core.atomic import atomic_path
from ..core.errors import ParameterError, install_hint
from ..core.version import VERSION
from .schema import RUNAWAY_CAUSES

EXTRA = install_hint("netcdf", "xarray netCDF4")
CONVENTIONS = "CF-1.10"

ARRAYS = {
    "profile_m": (("step", "variant", "x"), "m", "rail height, every variant after every step"),
    "wear_m": (("increment", "variant", "x"), "m", "wear depth of each wear step"),
    "hardness_hv": (("variant", "x"), "kgf mm-2", "Vickers hardness (HV) along the section"),
    "initial_profile_m": (("variant", "x"), "m", "initial rail height"),
}
FATIGUE_VARIABLES = {
    "rcf_damage_index": (("step", "variant", "x"), "1", "crack-initiation index D after every step"),
    "rcf_damage_per_mgt": (("increment", "variant", "x"), "Mt-1", "T-gamma damage per MGT of each wear step"),
    "rcf_fi_surface_max": (("increment", "variant", "x"), "1", "largest surface fatigue index of each wear step"),
    "rcf_fi_surface_low_max": (
        ("increment", "variant", "x"),
        "1",
        "largest surface fatigue index of each wear step, the yield law a standard error low",
    ),
}
"""The fatigue arrays (``fatigue.enabled`` only: results.result.FATIGUE_ARRAYS), ``group = "fatigue"``."""
METRICS = {
    "vertical_deviation_mm": ("mm", "vertical deviation from the least-squares line, peak to valley"),
    "versine_mm": ("mm", "largest versine under a 1 m chord"),
    "max_gradient_mrad": ("mrad", "largest absolute gradient (Dutch method)"),
    "ramp_angle_change_mrad": ("mrad", "largest ramp-angle change over 50 mm"),
    "quality_index": ("1", "quality index QI, the gradient over its limit"),
    "mean_wear_mm": ("mm", "mean wear depth over the section"),
}
"""Each metric's units and long name."""
DIAGNOSTICS = {
    "two_point_contact": ("1", "two-point contact in the step"),
    "loss_of_contact": ("1", "loss of contact in the step"),
    "peak_p0_mpa": ("MPa", "largest peak contact pressure p0 of the step"),
    "min_creepage": ("1", "smallest longitudinal creepage of the step"),
    "max_creepage": ("1", "largest longitudinal creepage of the step"),
    "runaway_cause": ("1", "why the variant was stopped from this step on"),
}
"""The diagnostics' units and long names but the plasticity verdicts' (:func:`diagnostic_label`)."""
YES_NO = {"flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "no yes"}
RUNAWAY_FLAGS = {
    "flag_values": np.arange(len(RUNAWAY_CAUSES) + 1, dtype=np.int8),
    "flag_meanings": " ".join(("none",) + RUNAWAY_CAUSES),
}
"""The integer flags of the verdicts (yes/no) and of the runaway cause (0: none, then results.schema's causes)."""


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ParameterError("xarray", f"labelled results need xarray, an optional extra: {EXTRA}") from None
    return xarray


def diagnostic_label(name):
    """(units, long name, flag attributes or {}) of a diagnostic."""
    if name in DIAGNOSTICS:
        units, text = DIAGNOSTICS[name]
        flags = RUNAWAY_FLAGS if name == "runaway_cause" else YES_NO if name.endswith("contact") else {}
        return units, text, flags
    base = name.removesuffix("_ratio").removesuffix("_x_m")
    law = "the yield law a standard error low" if base.endswith("_low_yield") else "the mean yield law"
    verdict = base.removesuffix("_low_yield").replace("_", " ")
    if name.endswith("_ratio"):
        return "1", f"largest p0 of the step over its {verdict} limit ({law})", {}
    if name.endswith("_x_m"):
        return "m", f"where p0 is largest over its {verdict} limit, from the section start ({law})", {}
    return "1", f"{verdict} reached in the step ({law})", YES_NO


def flagged(array, flags):
    """A verdict's values as integer flags where they are the flags' values (NaN, or another value, keeps the
    array as it is and the variable without its flags)."""
    values = np.asarray(array)
    if flags and np.all(np.isin(values, flags["flag_values"])):
        return values.astype(np.int8), flags
    return values, {}


def to_dataset(result):
    """The result as an ``xarray.Dataset`` (see the module's text)."""
    xr = _xarray()
    attrs = {
        "Conventions": CONVENTIONS,
        "title": "diffwear_ti study result",
        "source": f"diffwear_ti {VERSION}",
        "diffwear_ti_version": VERSION,
        "config_json": json.dumps(result.config.to_dict()),
        "variant_configs_json": json.dumps([c.to_dict() for c in result.variant_configs]),
        "timings_json": json.dumps(result.timings),
        "swept_keys_json": json.dumps(list(result.swept)),
        "arrays_json": json.dumps(result.array_names()),
    }
    return xr.Dataset(data_variables(xr, result), coords=coordinates(result), attrs=attrs)


def data_variables(xr, result) -> dict:
    """The result's arrays, fatigue arrays, metrics and diagnostics as labelled variables."""
    values = {
        "profile_m": result.profiles_m,
        "wear_m": result.wear_m,
        "hardness_hv": result.hardness_hv,
        "initial_profile_m": result.initial_profile_m,
    }
    data = {
        name: xr.Variable(dims, values[name], attrs={"units": units, "long_name": doc})
        for name, (dims, units, doc) in ARRAYS.items()
    }
    for name, (dims, units, doc) in FATIGUE_VARIABLES.items():
        if getattr(result, name) is not None:
            data[name] = xr.Variable(
                dims, getattr(result, name), attrs={"units": units, "long_name": doc, "group": "fatigue"}
            )
    for name, array in result.metrics.items():
        units, doc = METRICS.get(name, ("1", name))
        data[name] = xr.Variable(
            ("step", "variant"), array, attrs={"units": units, "long_name": doc, "group": "metric"}
        )
    for name, array in result.diagnostics.items():
        units, doc, flags = diagnostic_label(name)
        array, flags = flagged(array, flags)
        data[name] = xr.Variable(
            ("increment", "variant"), array, attrs=dict(units=units, long_name=doc, group="diagnostic", **flags)
        )
    return data


def coordinates(result) -> dict:
    """The steps, traffic, variants, positions and swept keys the variables are labelled by."""
    steps = np.arange(result.mgt.size)
    traffic = {"units": "Mt", "long_name": "traffic carried, million gross tonnes (MGT)"}
    coords = {
        "step": ("step", steps, {"long_name": "step (0: the initial rail)"}),
        "mgt": ("step", result.mgt, traffic),
        "increment": ("increment", steps[1:], {"long_name": "wear step"}),
        "increment_mgt": ("increment", result.mgt[1:], traffic | {"long_name": "traffic at the wear step's end, MGT"}),
        "variant": ("variant", np.array(result.variant_names, dtype=object), {"long_name": "variant name"}),
        "x": ("x", result.x_m, {"units": "m", "long_name": "position from the section start"}),
        "x_from_weld": (
            "x",
            result.from_weld_m(result.x_m),
            {"units": "m", "long_name": "position from the weld centre (negative before it)"},
        ),
    }
    for key, swept in result.swept.items():
        # each in its own type (a swept seed stays an integer, a switch a bool), so that it reads back as it was
        coords[key] = (
            "variant",
            np.array(swept, dtype=object if any(isinstance(v, str) for v in swept) else None),
            {"long_name": f"swept key {key}"},
        )
    return coords


def _values(variable):
    """A variable's values as the result holds them: integer flags back to the floats they were."""
    values = variable.values
    return values.astype(np.float64) if "flag_values" in variable.attrs else values


def dataset_fields(ds):
    """The fields of the StudyResult a :func:`to_dataset` Dataset (or its NetCDF) holds, and the names of the
    arrays it lists (None where it lists none): ``StudyResult.from_xarray`` builds and checks it."""
    try:
        config = Config.from_dict(json.loads(ds.attrs["config_json"]))
        variant_configs = [Config.from_dict(c) for c in json.loads(ds.attrs["variant_configs_json"])]
        swept_keys = json.loads(ds.attrs["swept_keys_json"])
        timings = json.loads(ds.attrs["timings_json"])
        listed = json.loads(ds.attrs["arrays_json"]) if "arrays_json" in ds.attrs else None
        swept = {k: [v.item() if hasattr(v, "item") else v for v in ds.coords[k].values] for k in swept_keys}
        fields = dict(
            config=config,
            x_m=ds["x"].values,
            hardness_hv=ds["hardness_hv"].values,
            initial_profile_m=ds["initial_profile_m"].values,
            mgt=ds["mgt"].values,
            profiles_m=ds["profile_m"].values,
            wear_m=ds["wear_m"].values,
            metrics={k: _values(ds[k]) for k in ds.data_vars if ds[k].attrs.get("group") == "metric"},
            diagnostics={k: _values(ds[k]) for k in ds.data_vars if ds[k].attrs.get("group") == "diagnostic"},
            timings=timings,
            variant_configs=variant_configs,
            swept=swept,
            **{k: ds[k].values for k in FATIGUE_VARIABLES if k in ds.data_vars},
        )
    except (KeyError, ValueError) as err:
        raise ParameterError("<file>", f"is not a diffwear result dataset ({err})") from None
    return fields, listed


def netcdf_engine():
    """The NetCDF-4 writer present: netCDF4, else h5netcdf."""
    for engine, module in (("netcdf4", "netCDF4"), ("h5netcdf", "h5netcdf")):
        try:
            __import__(module)
            return engine
        except ImportError:
            continue
    raise ParameterError("--netcdf", f"writing NetCDF needs netCDF4 or h5netcdf, an optional extra: {EXTRA}")


def write_netcdf(result, path):
    """The result's Dataset as a NetCDF-4 file (readable from MATLAB's ncread, R's ncdf4, Python's xarray)."""
    ds = to_dataset(result)
    engine = netcdf_engine()
    with atomic_path(path) as partial:
        ds.to_netcdf(partial, engine=engine)
    return path


def open_netcdf(path):
    """The Dataset of a NetCDF file, loaded into memory (the file closed)."""
    xr = _xarray()
    with xr.open_dataset(path, engine=netcdf_engine()) as ds:
        return ds.load()
