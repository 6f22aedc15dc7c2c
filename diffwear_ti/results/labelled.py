"""A study result as a labelled ``xarray.Dataset``, and as NetCDF (``pip install "diffwear_ti[netcdf]"``).

Dimensions: ``step`` (0 = the initial state, then the wear steps; coordinate ``mgt``: ``ds.swap_dims(step="mgt")``
indexes by traffic), ``increment`` (the wear steps, 1 on; coordinate ``increment_mgt``, the MGT at each
one's end), ``variant`` (the variant's name; one coordinate per swept key), ``x`` (m from the section start).
Variables: the profiles, wear increments, hardness and initial geometry, every metric per step
(``group = "metric"``) and every diagnostic per wear step (``group = "diagnostic"``), with ``fatigue.enabled`` the
fatigue arrays (``group = "fatigue"``), each with its ``units``
and a ``long_name``. The full config, the per-variant configs, the timings and the
order of the swept keys travel as JSON attributes, so :func:`dataset_fields` rebuilds the very result.
"""

from __future__ import annotations

import json

import numpy as np

from ..config.study_config import Config
from ..core.atomic import atomic_path
from ..core.errors import ParameterError

EXTRA = 'pip install "diffwear_ti[netcdf]"'

ARRAYS = {
    "profile_m": (("step", "variant", "x"), "m", "rail height, every variant after every step"),
    "wear_m": (("increment", "variant", "x"), "m", "wear depth of each wear step"),
    "hardness_hv": (("variant", "x"), "HV", "hardness along the section"),
    "initial_profile_m": (("variant", "x"), "m", "initial rail height"),
}
FATIGUE_VARIABLES = {
    "rcf_damage_index": (("step", "variant", "x"), "1", "crack-initiation index D after every step"),
    "rcf_damage_per_mgt": (("increment", "variant", "x"), "1/MGT", "T-gamma damage per MGT of each wear step"),
    "rcf_fi_surface_max": (("increment", "variant", "x"), "1", "largest surface fatigue index of each wear step"),
    "rcf_fi_surface_low_max": (("increment", "variant", "x"), "1",
                               "largest surface fatigue index of each wear step, the yield law a standard error low"),
}
"""The fatigue arrays (``fatigue.enabled`` only: results.result.FATIGUE_ARRAYS), ``group = "fatigue"``."""
METRIC_UNITS = {"vertical_deviation_mm": "mm", "versine_mm": "mm", "max_gradient_mrad": "mrad",
                "ramp_angle_change_mrad": "mrad", "quality_index": "1", "mean_wear_mm": "mm"}


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ParameterError("xarray", f"labelled results need xarray, an optional extra: {EXTRA}") from None
    return xarray


def _diagnostic_units(name):
    if name.endswith("_x_m"):
        return "m"
    if name.endswith("_mpa"):
        return "MPa"
    return "1"


def to_dataset(result):
    """The result as an ``xarray.Dataset`` (see the module's text)."""
    xr = _xarray()
    values = dict(profile_m=result.profiles_m, wear_m=result.wear_m, hardness_hv=result.hardness_hv,
                  initial_profile_m=result.initial_profile_m)
    data = {name: xr.Variable(dims, values[name], attrs=dict(units=units, long_name=doc))
            for name, (dims, units, doc) in ARRAYS.items()}
    for name, (dims, units, doc) in FATIGUE_VARIABLES.items():
        if getattr(result, name) is not None:
            data[name] = xr.Variable(dims, getattr(result, name), attrs=dict(units=units, long_name=doc,
                                                                             group="fatigue"))
    for name, array in result.metrics.items():
        data[name] = xr.Variable(("step", "variant"), array, attrs=dict(
            units=METRIC_UNITS.get(name, "1"), long_name=name.replace("_", " "), group="metric"))
    for name, array in result.diagnostics.items():
        data[name] = xr.Variable(("increment", "variant"), array, attrs=dict(
            units=_diagnostic_units(name), long_name=name.replace("_", " "), group="diagnostic"))
    steps = np.arange(result.mgt.size)
    coords = dict(step=("step", steps), mgt=("step", result.mgt, dict(units="MGT")),
                  increment=("increment", steps[1:]),
                  increment_mgt=("increment", result.mgt[1:], dict(units="MGT")),
                  variant=("variant", np.array(result.variant_names, dtype=object)),
                  x=("x", result.x_m, dict(units="m", long_name="position from the section start")))
    for key, swept in result.swept.items():
        # each in its own type (a swept seed stays an integer, a switch a bool), so that it reads back as it was
        coords[key] = ("variant", np.array(swept, dtype=object if any(isinstance(v, str) for v in swept) else None))
    attrs = dict(title="diffwear_ti study result", config_json=json.dumps(result.config.to_dict()),
                 variant_configs_json=json.dumps([c.to_dict() for c in result.variant_configs]),
                 timings_json=json.dumps(result.timings), swept_keys_json=json.dumps(list(result.swept)))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def dataset_fields(ds):
    """The fields of the StudyResult a :func:`to_dataset` Dataset (or its NetCDF) holds
    (``StudyResult.from_xarray`` builds it)."""
    try:
        config = Config.from_dict(json.loads(ds.attrs["config_json"]))
        variant_configs = [Config.from_dict(c) for c in json.loads(ds.attrs["variant_configs_json"])]
        swept_keys = json.loads(ds.attrs["swept_keys_json"])
        timings = json.loads(ds.attrs["timings_json"])
    except (KeyError, ValueError) as err:
        raise ParameterError("<file>", f"is not a diffwear result dataset ({err})") from None
    swept = {k: [v.item() if hasattr(v, "item") else v for v in ds.coords[k].values] for k in swept_keys}
    return dict(
        config=config, x_m=ds["x"].values, hardness_hv=ds["hardness_hv"].values,
        initial_profile_m=ds["initial_profile_m"].values, mgt=ds["mgt"].values, profiles_m=ds["profile_m"].values,
        wear_m=ds["wear_m"].values,
        metrics={k: ds[k].values for k in ds.data_vars if ds[k].attrs.get("group") == "metric"},
        diagnostics={k: ds[k].values for k in ds.data_vars if ds[k].attrs.get("group") == "diagnostic"},
        timings=timings, variant_configs=variant_configs, swept=swept,
        **{k: ds[k].values for k in FATIGUE_VARIABLES if k in ds.data_vars})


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
