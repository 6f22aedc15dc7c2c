"""The whole config of a study (Config: every parameter group, the vehicles and the variants) and its TOML
form: read, written, and the parameter sets shipped with the package."""

from __future__ import annotations

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import tomli_w

from ..core.errors import ParameterError
from .data import assign_key
from .fatigue_defaults import FATIGUE_FILE
from .grades import GRADES_FILE
from .groups import Contact, Fatigue, Numerics, Plasticity, Rail, Section, Study, Track, Traffic, WearLaw
from .rail_sections import SECTIONS_FILE
from .spec import unused_reason
from .variant import Variant
from .vehicle import Vehicle

_GROUPS = {
    "rail": Rail,
    "track": Track,
    "section": Section,
    "contact": Contact,
    "wear": WearLaw,
    "numerics": Numerics,
    "study": Study,
    "traffic": Traffic,
    "plasticity": Plasticity,
    "fatigue": Fatigue,
}


_OPTIONAL_GROUPS = ("section", "wear", "numerics", "study", "traffic", "plasticity", "fatigue")
GROUP_CLASSES = {**_GROUPS, "vehicle": Vehicle, "variant": Variant}
"""Every table's parameter group by its TOML name (``vehicle`` and ``variant`` are arrays of them)."""
TABLE_FILES = (GRADES_FILE, SECTIONS_FILE, FATIGUE_FILE)
"""The tables among the parameter sets that are no config (:func:`preset` refuses them)."""


@dataclass(frozen=True)
class Config:
    """Everything a computation needs; ``vehicles`` is the traffic (tonnage shares sum to 1)."""

    rail: Rail
    track: Track
    contact: Contact
    vehicles: tuple
    section: Section = field(default_factory=Section)
    wear: WearLaw = field(default_factory=WearLaw)
    numerics: Numerics = field(default_factory=Numerics)
    study: Study = field(default_factory=Study)
    traffic: Traffic = field(default_factory=Traffic)
    plasticity: Plasticity = field(default_factory=Plasticity)
    fatigue: Fatigue = field(default_factory=Fatigue)
    variants: tuple = (Variant(),)

    def __post_init__(self):
        vehicles = tuple(self.vehicles)
        object.__setattr__(self, "vehicles", vehicles)
        variants = tuple(self.variants)
        object.__setattr__(self, "variants", variants)
        if not variants:
            raise ParameterError("variant", "at least one [[variant]] is needed")
        vnames = [v.name for v in variants]
        if len(set(vnames)) != len(vnames):
            raise ParameterError("variant.name", f"variant names must be unique, got {vnames}")
        if not vehicles:
            raise ParameterError("vehicle", "at least one [[vehicle]] is needed")
        names = [v.name for v in vehicles]
        if len(set(names)) != len(names):
            raise ParameterError("vehicle.name", f"vehicle names must be unique, got {names}")
        for i, v in enumerate(vehicles):
            radius = v.wheel_transverse_radius_m
            if radius < 0 and -radius <= self.rail.crown_radius_m:
                raise ParameterError(
                    f"vehicle[{i}].wheel_transverse_radius_m",
                    f"a hollow tread must be flatter across than the rail crown (|R| > rail.crown_radius_m = "
                    f"{self.rail.crown_radius_m} m), else the relative transverse curvature is not positive and "
                    f"there is no single Hertz contact; got {radius} m",
                )
        total = sum(v.tonnage_share for v in vehicles)
        if abs(total - 1.0) > 1e-9:
            raise ParameterError("vehicle.tonnage_share", f"shares must sum to 1, got {total!r}")

    def unread_keys(self) -> dict:
        """{key: (set, reason)} of every key this config's options do not read (the groups'
        :meth:`~diffwear_ti.config.spec.ParameterGroup.unread_keys`; ``vehicle[i].key``, ``variant[j].key``), and
        whether it is set away from its default; the rail's shear coefficient is read by a Timoshenko rail only."""
        out = []
        for name in _GROUPS:
            out += getattr(self, name).unread_keys()
        for kind, items in (("vehicle", self.vehicles), ("variant", self.variants)):
            for i, item in enumerate(items):
                out += item.unread_keys(f"{kind}[{i}]")
        if self.track.rail_beam != "timoshenko":
            shear_set = self.rail.shear_coefficient != Rail.__dataclass_fields__["shear_coefficient"].default
            reason = unused_reason("track.rail_beam", self.track.rail_beam, ("timoshenko",))
            out.append(("rail.shear_coefficient", shear_set, reason))
        return {key: (is_set, reason) for key, is_set, reason in out}

    def unused_settings(self) -> dict:
        """{key: reason} of every setting away from its default that this config's options do not read."""
        return {key: reason for key, (is_set, reason) in self.unread_keys().items() if is_set}

    @property
    def traffic_vehicles(self) -> tuple:
        """The vehicle types that carry traffic (tonnage share > 0)."""
        return tuple(v for v in self.vehicles if v.tonnage_share > 0)

    @property
    def line_speed_km_h(self) -> float:
        """The highest speed of the vehicles that carry traffic, km/h (the Dutch gradient limit's speed)."""
        return max(v.speed_km_h for v in self.traffic_vehicles)

    def vehicle(self, name: str) -> Vehicle:
        for v in self.vehicles:
            if v.name == name:
                return v
        raise KeyError(f"no vehicle named {name!r}; have {[v.name for v in self.vehicles]}")

    def replace(self, **changes) -> Config:
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> Config:
        if not isinstance(data, dict):
            raise ParameterError("<config>", "must be a table", source)
        known = set(_GROUPS) | {"vehicle", "variant"}
        for key in data:
            if key not in known:
                raise ParameterError(key, f"unknown section (known: {', '.join(sorted(known))})", source)
        groups = {}
        for name, group in _GROUPS.items():
            if name in data:
                groups[name] = group.from_dict(data[name], source=source)
            elif name not in _OPTIONAL_GROUPS:
                raise ParameterError(name, "missing section", source)
        raw_vehicles = data.get("vehicle")
        if raw_vehicles is None:
            raise ParameterError("vehicle", "missing: at least one [[vehicle]] table is needed", source)
        if not isinstance(raw_vehicles, list):
            raise ParameterError("vehicle", "must be an array of tables ([[vehicle]])", source)
        vehicles = tuple(
            Vehicle.from_dict(v, section=f"vehicle[{i}]", source=source) for i, v in enumerate(raw_vehicles)
        )
        raw_variants = data.get("variant", [{}])
        if not isinstance(raw_variants, list):
            raise ParameterError("variant", "must be an array of tables ([[variant]])", source)
        variants = tuple(
            Variant.from_dict(v, section=f"variant[{i}]", source=source) for i, v in enumerate(raw_variants)
        )
        try:
            return cls(vehicles=vehicles, variants=variants, **groups)
        except ParameterError as err:
            raise ParameterError(err.key, err.reason, source) from None

    def to_dict(self) -> dict:
        """The config as its TOML tables; ``[fatigue]`` only where it differs from its defaults (off by default, so
        configs and checkpoints written before it read and resume as before)."""
        out = {name: getattr(self, name).to_dict() for name in _GROUPS}
        if self.fatigue == Fatigue():
            del out["fatigue"]
        out["vehicle"] = [v.to_dict() for v in self.vehicles]
        out["variant"] = [v.to_dict() for v in self.variants]
        return out

    def with_keys(self, keys: dict, source: str | None = None, table: str = "keys") -> Config:
        """The config with dotted keys set (``{"wear.coefficient_scale": 2.7, "vehicle[0].speed_km_h": 80.0}``, as a
        [sweep] names them: :func:`.data.assign_key`), checked as a whole again; a fault names ``table.key``."""
        data = self.to_dict()
        for key, value in keys.items():
            assign_key(data, key, value, source, table)
        return Config.from_dict(data, source=source)

    @property
    def shear_modulus_pa(self) -> float:
        return self.rail.shear_modulus_pa


def read_toml(path) -> dict:
    """The tables of a TOML file; a missing, unreadable, non-UTF-8 or malformed file raises ParameterError
    naming it (and the line, for a TOML error)."""
    path = Path(path)
    if path.exists() and not path.is_dir() and not path.is_file():
        raise ParameterError(
            "<file>", "is not a regular file (a pipe or a device?): a config is a TOML text file", str(path)
        )
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ParameterError("<file>", "no such file", str(path)) from None
    except IsADirectoryError:
        raise ParameterError("<file>", "is a folder, not a config file", str(path)) from None
    except OSError as err:
        raise ParameterError("<file>", f"cannot be read ({err.strerror})", str(path)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ParameterError(
            "<file>", f"is not UTF-8 text (line {line}); a config is a TOML text file", str(path)
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("<toml>", f"not valid TOML: {err}", str(path)) from None


def load_config(path) -> Config:
    """Read a Config from a TOML file; errors name the file and the key."""
    return Config.from_dict(read_toml(path), source=str(path))


def preset(name: str = "sichani_bezin_2019") -> Config:
    """A parameter set shipped with the package (``parameter_sets/<name>.toml``)."""
    ref = resources.files("diffwear_ti.config").joinpath("parameter_sets", f"{name}.toml")
    if not ref.is_file() or ref.name in TABLE_FILES:
        available = sorted(
            p.name[:-5]
            for p in resources.files("diffwear_ti.config").joinpath("parameter_sets").iterdir()
            if p.name.endswith(".toml") and p.name not in TABLE_FILES
        )
        raise ParameterError("preset", f"unknown parameter set {name!r} (available: {available})")
    data = tomllib.loads(ref.read_text(encoding="utf-8"))
    return Config.from_dict(data, source=f"parameter set {name}")


def toml_text(data: dict) -> str:
    """TOML text of a dict of tables (tomli-w; inf written as inf)."""
    return tomli_w.dumps(data)


def toml_value(value) -> str:
    """One TOML value, as it stands in a table (for the README's key tables)."""
    return toml_text({"v": value}).split("=", 1)[1].strip()


def config_to_toml(config: Config) -> str:
    """The TOML text of a config (every key written, defaults included, but a ``[fatigue]`` at its defaults)."""
    return toml_text(config.to_dict())


def save_config(config: Config, path) -> None:
    Path(path).write_text(config_to_toml(config), encoding="utf-8")
