"""StudyResult: everything a study produced, its result.npz, and the results derived from it (a selection of
its variants, several put side by side)."""

from __future__ import annotations

import dataclasses
import json
import tokenize
import zipfile
from dataclasses import dataclass, field

import numpy as np

from ..config.study_config import Config
from ..core.atomic import atomic_path
from ..core.errors import ParameterError
from . import labelled
from .schema import DIAGNOSTIC_NAMES, FORMAT_VERSION, METRIC_NAMES, RUNAWAY_CAUSES

FI_SURFACE_ARRAYS = ("rcf_fi_surface_max", "rcf_fi_surface_low_max")
"""The fatigue arrays of the surface fatigue index, one per yield law (core.layout.YIELD_LAWS, in its order)."""
FATIGUE_ARRAYS = ("rcf_damage_index", "rcf_damage_per_mgt") + FI_SURFACE_ARRAYS
"""The arrays present only where ``fatigue.enabled`` (None otherwise; a result.npz without them loads as before):
the crack-initiation index D [step, variant, x] (0 at step 0), the T-gamma damage per MGT of each wear step
[increment, variant, x], and each step's largest surface fatigue index FI_surf over the passages [increment,
variant, x] (NaN where no contact centre passed) at the mean yield law and at the law one standard error lower
(a result written before the lower law's index was kept loads without it)."""
LATER_FATIGUE_ARRAYS = ("rcf_fi_surface_low_max",)
"""Fatigue arrays a result written with ``fatigue.enabled`` may lack only where it was written before they were
kept (its meta lists no arrays); every other fatigue array such a result must hold."""
ARRAY_VARIANT_AXIS = {
    "x_m": None,
    "hardness_hv": 0,
    "initial_profile_m": 0,
    "mgt": None,
    "profiles_m": 1,
    "wear_m": 1,
    **{name: 1 for name in FATIGUE_ARRAYS},
}
"""The result's arrays, by name, and the axis of each that runs over the variants (None: one for all of them);
every metric and diagnostic is [step, variant]."""
UNREADABLE = (
    OSError,
    ValueError,
    KeyError,
    EOFError,
    zipfile.BadZipFile,
    NotImplementedError,
    RuntimeError,
    SyntaxError,
    tokenize.TokenError,
    MemoryError,
)
"""What reading a damaged zip or .npy member raises besides the usual: an unknown compression method
(NotImplementedError), a member flagged as encrypted (RuntimeError), a broken .npy header (SyntaxError,
tokenize.TokenError), a header that claims a huge array (MemoryError)."""


@dataclass
class StudyResult:
    """Everything a study produced. Arrays are indexed [step, variant, ...]; step 0 is the initial state."""

    config: Config
    x_m: np.ndarray
    hardness_hv: np.ndarray
    initial_profile_m: np.ndarray
    mgt: np.ndarray
    profiles_m: np.ndarray
    wear_m: np.ndarray
    metrics: dict
    diagnostics: dict
    timings: dict = field(default_factory=dict)
    variant_configs: list = None
    swept: dict = field(default_factory=dict)
    rcf_damage_index: np.ndarray = None
    rcf_damage_per_mgt: np.ndarray = None
    rcf_fi_surface_max: np.ndarray = None
    rcf_fi_surface_low_max: np.ndarray = None

    def __post_init__(self):
        if self.variant_configs is None:
            self.variant_configs = [self.config] * len(self.config.variants)

    @property
    def variant_names(self):
        return [v.name for v in self.config.variants]

    def from_weld_m(self, x_m):
        """Positions from the section start (m; the grid, the diagnostics' ``_x_m``) from the weld centre instead,
        the repair centre ``section.weld_position_m`` (m, negative before it): every position the outputs give."""
        return np.asarray(x_m) - self.config.section.weld_position_m

    def to_xarray(self):
        """The result as a labelled ``xarray.Dataset`` (:mod:`diffwear_ti.results.labelled`: dimensions step,
        increment, variant, x; the swept keys as coordinates; units and the config as attributes)."""
        return labelled.to_dataset(self)

    @classmethod
    def from_xarray(cls, dataset) -> StudyResult:
        """The result a :meth:`to_xarray` Dataset holds; one that lacks an array, a metric or a diagnostic it
        should hold raises ParameterError."""
        fields, listed = labelled.dataset_fields(dataset)
        result = cls(**fields)
        problem = missing_arrays(listed, result.array_names()) or result.incomplete()
        if problem:
            raise ParameterError("<file>", f"is an incomplete diffwear result dataset ({problem})")
        return result

    @classmethod
    def from_netcdf(cls, path) -> StudyResult:
        """The result a NetCDF file of :func:`diffwear_ti.results.labelled.write_netcdf` holds."""
        return cls.from_xarray(labelled.open_netcdf(path))

    def select(self, index) -> StudyResult:
        """The variants ``index`` (in that order), the swept values kept."""
        index = np.asarray(index)
        take = lambda array, axis: array if axis is None or array is None else np.take(array, index, axis=axis)
        return dataclasses.replace(
            self,
            config=self.config.replace(variants=tuple(self.config.variants[i] for i in index)),
            **{name: take(getattr(self, name), axis) for name, axis in ARRAY_VARIANT_AXIS.items()},
            metrics={k: v[:, index] for k, v in self.metrics.items()},
            diagnostics={k: v[:, index] for k, v in self.diagnostics.items()},
            variant_configs=[self.variant_configs[i] for i in index],
        )

    @classmethod
    def side_by_side(cls, results) -> StudyResult:
        """The variants of results on the same MGT steps, one after another; their timings added up."""
        results = with_fatigue_arrays_alike(results)
        first = results[0]
        join = lambda name, axis: (
            getattr(first, name)
            if axis is None or getattr(first, name) is None
            else np.concatenate([getattr(r, name) for r in results], axis=axis)
        )
        timings = {}
        for r in results:
            for k, v in r.timings.items():
                timings[k] = timings.get(k, 0.0) + v
        return cls(
            config=first.config.replace(variants=tuple(v for r in results for v in r.config.variants)),
            **{name: join(name, axis) for name, axis in ARRAY_VARIANT_AXIS.items()},
            metrics={k: np.concatenate([r.metrics[k] for r in results], axis=1) for k in first.metrics},
            diagnostics={k: np.concatenate([r.diagnostics[k] for r in results], axis=1) for k in first.diagnostics},
            timings=timings,
            variant_configs=[c for r in results for c in r.variant_configs],
        )

    def array_names(self):
        """The names of the arrays the result holds, as result.npz stores them (metrics ``metric__NAME``,
        diagnostics ``diagnostic__NAME``); saved in its meta, so that a file that lost one is refused."""
        return (
            [name for name in ARRAY_VARIANT_AXIS if getattr(self, name) is not None]
            + [f"metric__{k}" for k in self.metrics]
            + [f"diagnostic__{k}" for k in self.diagnostics]
        )

    def save(self, path):
        """One .npz file with the config embedded as JSON, a format version and the names of its arrays."""
        arrays = {name: getattr(self, name) for name in ARRAY_VARIANT_AXIS if getattr(self, name) is not None}
        arrays.update({f"metric__{k}": v for k, v in self.metrics.items()})
        arrays.update({f"diagnostic__{k}": v for k, v in self.diagnostics.items()})
        meta = {
            "format_version": FORMAT_VERSION,
            "config": self.config.to_dict(),
            "timings": self.timings,
            "variant_configs": [c.to_dict() for c in self.variant_configs],
            "swept": self.swept,
            "arrays": self.array_names(),
        }
        # inf (a flat tread) is written as Infinity, which json reads back as inf
        with atomic_path(path) as partial, open(partial, "wb") as fh:
            np.savez(fh, meta_json=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path):
        """Read a result.npz; a missing, damaged, truncated or foreign file raises ParameterError naming it."""
        try:
            with np.load(path, allow_pickle=False) as data:
                if "meta_json" not in data.files:
                    raise ValueError("it holds no diffwear result (no meta_json)")
                meta = json.loads(str(data["meta_json"]))
                get = {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise ParameterError("<file>", "no such result file", str(path)) from None
        except UNREADABLE as err:
            raise ParameterError("<file>", f"is not a readable diffwear result ({err})", str(path)) from None
        if not isinstance(meta, dict):
            raise ParameterError(
                "<file>", "is not a readable diffwear result (its meta_json is not a JSON object)", str(path)
            )
        version = meta.get("format_version")
        if not isinstance(version, int) or version > FORMAT_VERSION:
            raise ParameterError(
                "<file>",
                f"result format version {version!r} is not readable by this release (reads up to {FORMAT_VERSION})",
                str(path),
            )
        problem = missing_arrays(meta.get("arrays"), get)
        if problem:
            raise ParameterError("<file>", f"is an incomplete diffwear result ({problem})", str(path))
        try:
            config = Config.from_dict(meta["config"], source=str(path))
            variant_configs = [Config.from_dict(c, source=str(path)) for c in meta.get("variant_configs", [])] or None
            result = cls(
                config=config,
                **{name: get[name] for name in ARRAY_VARIANT_AXIS if name in get or name not in FATIGUE_ARRAYS},
                metrics={k[8:]: v for k, v in get.items() if k.startswith("metric__")},
                diagnostics={k[12:]: v for k, v in get.items() if k.startswith("diagnostic__")},
                timings=meta.get("timings", {}),
                variant_configs=variant_configs,
                swept=meta.get("swept", {}),
            )
        except KeyError as err:
            raise ParameterError("<file>", f"is an incomplete diffwear result (no {err})", str(path)) from None
        if "runaway_cause" not in result.diagnostics and result.wear_m.shape[:1] == (result.mgt.size - 1,):
            # written before runaways were recorded: none ran away
            result.diagnostics["runaway_cause"] = np.zeros((result.mgt.size - 1, len(config.variants)))
        problem = result.incomplete()
        if problem:
            raise ParameterError("<file>", f"is an incomplete diffwear result ({problem})", str(path))
        return result

    def incomplete(self):
        """What a result lacks or holds in the wrong shape or type (None when whole): every array, metric and
        diagnostic real numbers on its steps, variants and grid, a runaway cause one of RUNAWAY_CAUSES (or 0), the
        swept values and the variant configs one per variant."""
        steps, variants, points = self.mgt.size, len(self.config.variants), self.x_m.size
        expected = {
            "x_m": (points,),
            "mgt": (steps,),
            "hardness_hv": (variants, points),
            "initial_profile_m": (variants, points),
            "profiles_m": (steps, variants, points),
            "wear_m": (steps - 1, variants, points),
        }
        fatigue_shapes = {name: (steps - 1, variants, points) for name in FATIGUE_ARRAYS}
        fatigue_shapes["rcf_damage_index"] = (steps, variants, points)  # after every step, 0 at step 0
        fatigue_on = self.config.fatigue.enabled or any(c.fatigue.enabled for c in self.variant_configs)
        expected.update(
            {
                k: shape
                for k, shape in fatigue_shapes.items()
                if getattr(self, k) is not None or (fatigue_on and k not in LATER_FATIGUE_ARRAYS)
            }
        )
        expected.update({f"metric {k}": (steps, variants) for k in METRIC_NAMES})
        expected.update({f"diagnostic {k}": (steps - 1, variants) for k in DIAGNOSTIC_NAMES})
        for name, shape in expected.items():
            kind, _, key = name.partition(" ")
            array = (self.metrics if kind == "metric" else self.diagnostics).get(key) if key else getattr(self, name)
            if array is None:
                return f"no {name}" + (" (fatigue.enabled is true)" if name in FATIGUE_ARRAYS else "")
            if np.shape(array) != shape:
                return f"{name} has shape {np.shape(array)}, not {shape} (steps, variants, grid points)"
            if np.asarray(array).dtype.kind not in "biuf":
                return f"{name} holds {np.asarray(array).dtype} values, not real numbers"
        if not np.all(np.isin(self.diagnostics["runaway_cause"], np.arange(len(RUNAWAY_CAUSES) + 1))):
            return f"diagnostic runaway_cause holds values other than 0 to {len(RUNAWAY_CAUSES)}"
        if not isinstance(self.swept, dict) or any(
            not isinstance(v, list) or len(v) != variants for v in self.swept.values()
        ):
            return f"swept values that are not one list of {variants} per swept key"
        if len(self.variant_configs) != variants:
            return f"{len(self.variant_configs)} variant configs for {variants} variants"
        return None


def missing_arrays(listed, present):
    """What a stored result lacks of the arrays its meta lists (``listed``: names as result.npz stores them, or
    None for a result written before they were listed; ``present``: the names found), or None."""
    if listed is None:
        return None
    if not isinstance(listed, list):
        return "its list of arrays is not a list"
    found = set(present)
    for name in listed:
        if name not in found:
            return f"no {str(name).replace('__', ' ')}, which it lists"
    return None


def with_fatigue_arrays_alike(results):
    """The results, each with the fatigue arrays where any has them (NaN for the variants of one without: their
    fatigue was not computed), so that they can be put side by side."""
    present = [name for name in FATIGUE_ARRAYS if any(getattr(r, name) is not None for r in results)]
    if not present:
        return results
    out = []
    for r in results:
        missing = {}
        for name in present:
            if getattr(r, name) is None:
                steps = r.mgt.size - (0 if name == "rcf_damage_index" else 1)
                missing[name] = np.full((steps, len(r.config.variants), r.x_m.size), np.nan)
        out.append(dataclasses.replace(r, **missing) if missing else r)
    return out
