"""Typed, validated parameter objects, and their TOML form.

Parameter sets are data (``parameter_sets/*.toml``), kept apart from the physics.
Every value is checked when the object is built: a bad value raises
:class:`ParameterError` naming the key (``section.key``) and the reason, before
anything is computed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..core.constants import GRAVITY_M_S2, KM_H_TO_M_S, TONNE_KG, shear_modulus_pa

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


class ParameterError(ValueError):
    """A parameter is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, reason: str, source: str | None = None):
        self.key = key
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {reason}")


# ---------------------------------------------------------------- field specs

def _param(doc: str, check: str = "finite", default=dataclasses.MISSING, **limits):
    """A dataclass field carrying its documentation and its check.

    check: ``positive`` (> 0), ``nonnegative`` (>= 0), ``finite``, ``range``
    (``lo``/``hi``, inclusive unless ``lo_open``/``hi_open``), ``choice``
    (``choices``), ``positive_or_inf`` (> 0, inf allowed), ``text``; a ``tuple`` field is a non-empty list of
    numbers, each under the check.
    """
    meta = dict(doc=doc, check=check, **limits)
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def _check_value(key: str, value, ftype: type, meta: dict):
    check = meta["check"]
    if ftype is tuple:
        if not isinstance(value, (list, tuple)) or not value:
            raise ParameterError(key, f"must be a non-empty list of numbers, got {value!r}")
        return tuple(_check_value(f"{key}[{i}]", v, float, meta) for i, v in enumerate(value))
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
            raise ParameterError(key, f"must lie in {left}{lo}, {hi}{right}, got {value!r}")
    return value


class ParameterGroup:
    """Base of the parameter dataclasses: validation and dict/TOML round trip."""

    SECTION = ""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            key = f"{self.SECTION}.{f.name}"
            ftype = {"float": float, "int": int, "str": str, "bool": bool, "tuple": tuple}[f.type if isinstance(f.type, str) else f.type.__name__]
            object.__setattr__(self, f.name, _check_value(key, getattr(self, f.name), ftype, f.metadata))
        self._check_consistency()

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
        return {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
                for f in dataclasses.fields(self)}

    @classmethod
    def describe(cls) -> list[tuple[str, str, object]]:
        """(key, documentation, default or None) for every key, for docs and CLI help."""
        out = []
        for f in dataclasses.fields(cls):
            default = None if f.default is dataclasses.MISSING else f.default
            out.append((f"{cls.SECTION}.{f.name}", f.metadata["doc"], default))
        return out


# ---------------------------------------------------------------- the groups

@dataclass(frozen=True)
class Rail(ParameterGroup):
    """Rail section and material."""

    SECTION = "rail"
    density_kg_m3: float = _param("rail steel density, kg/m^3", "positive")
    youngs_modulus_pa: float = _param("Young's modulus E, Pa", "positive")
    poisson_ratio: float = _param("Poisson's ratio nu (also used for the wheel)", "range", lo=0.0, hi=0.5, hi_open=True)
    area_m2: float = _param("cross-section area A, m^2", "positive")
    second_moment_m4: float = _param("second moment of area I about the horizontal axis, m^4", "positive")
    hardness_hv: float = _param("parent rail Vickers hardness, HV", "positive")
    crown_radius_m: float = _param("transverse radius of the rail head crown, m", "positive")
    shear_coefficient: float = _param("Timoshenko shear coefficient kappa of the rail section, - (track.rail_beam "
                                      "'timoshenko')", "range", default=0.4, lo=0.0, hi=1.0, lo_open=True)

    @property
    def shear_modulus_pa(self) -> float:
        return shear_modulus_pa(self.youngs_modulus_pa, self.poisson_ratio)

    @property
    def bending_stiffness_n_m2(self) -> float:
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def mass_per_length_kg_m(self) -> float:
        return self.density_kg_m3 * self.area_m2

    @property
    def shear_stiffness_n(self) -> float:
        """kappa G A, N."""
        return self.shear_coefficient * self.shear_modulus_pa * self.area_m2

    @property
    def rotary_inertia_kg_m(self) -> float:
        """rho I, kg m."""
        return self.density_kg_m3 * self.second_moment_m4


@dataclass(frozen=True)
class Track(ParameterGroup):
    """Discrete supports: pad, sleeper, ballast. Damping is given as a ratio of the support mass."""

    SECTION = "track"
    sleeper_spacing_m: float = _param("sleeper spacing (bay length), m", "positive")
    pad_stiffness_n_m: float = _param("rail pad stiffness per rail seat, N/m", "positive")
    pad_damping_ratio: float = _param("rail pad damping ratio zeta, c = 2 zeta sqrt(k m), m the rail-seat sleeper mass", "nonnegative")
    sleeper_mass_kg: float = _param("mass of one whole sleeper, kg", "positive")
    ballast_stiffness_n_m: float = _param("ballast stiffness per rail seat, N/m", "positive")
    ballast_damping_ratio: float = _param("ballast damping ratio zeta, c = 2 zeta sqrt(k m)", "nonnegative")
    rail_seat_sleeper_fraction: float = _param(
        "fraction of the sleeper mass carried by one rail seat (2D model: one rail, half the sleeper)",
        "range", default=0.5, lo=0.0, hi=1.0, lo_open=True)
    rail_beam: str = _param("beam theory of the rail: 'euler_bernoulli' (the paper's) or 'timoshenko' (shear and "
                            "rotary inertia, rail.shear_coefficient)", "choice", default="euler_bernoulli",
                            choices=("euler_bernoulli", "timoshenko"))

    @property
    def rail_seat_mass_kg(self) -> float:
        return self.sleeper_mass_kg * self.rail_seat_sleeper_fraction

    @property
    def pad_damping_n_s_m(self) -> float:
        return 2.0 * self.pad_damping_ratio * math.sqrt(self.pad_stiffness_n_m * self.rail_seat_mass_kg)

    @property
    def ballast_damping_n_s_m(self) -> float:
        return 2.0 * self.ballast_damping_ratio * math.sqrt(self.ballast_stiffness_n_m * self.rail_seat_mass_kg)

    @property
    def support_stiffness_n_m(self) -> float:
        """Static stiffness of one support: pad and ballast in series, N/m."""
        kp, kb = self.pad_stiffness_n_m, self.ballast_stiffness_n_m
        return kp * kb / (kp + kb)


@dataclass(frozen=True)
class Section(ParameterGroup):
    """The wear section: where wear is computed, and where the weld sits in it."""

    SECTION = "section"
    length_m: float = _param("length of the wear section, m", "positive", default=1.0)
    weld_position_m: float = _param("weld (repair centre) position from the section start, m", "nonnegative", default=0.5)
    weld_offset_from_sleeper_m: float = _param(
        "distance of the weld from the sleeper before it, m (half the spacing: mid-span)", "nonnegative", default=0.325)

    def _check_consistency(self):
        if self.weld_position_m > self.length_m:
            raise ParameterError("section.weld_position_m", f"must lie inside the section (<= {self.length_m} m), got {self.weld_position_m}")


TRACTION_MODES = ("constant_torque", "constant_power", "constant_creepage", "free_wheel")


@dataclass(frozen=True)
class Vehicle(ParameterGroup):
    """One vehicle type of the traffic: its unsprung mass and driven wheel, per rail (2D model)."""

    SECTION = "vehicle"
    name: str = _param("vehicle name", "text")
    speed_km_h: float = _param("running speed, km/h", "positive")
    axle_load_t: float = _param("static axle load, tonnes", "positive")
    unsprung_mass_kg: float = _param("unsprung mass per axle, kg (one wheel gets half)", "positive")
    tractive_torque_n_m: float = _param("tractive torque per wheel, N m (negative: braking)", "finite")
    wheel_inertia_kg_m2: float = _param("rotational inertia per wheel, kg m^2", "positive")
    wheel_radius_m: float = _param("wheel rolling radius R, m", "positive")
    wheel_transverse_radius_m: float = _param(
        "transverse radius of the wheel tread, m (inf: flat/conical tread; negative: a hollow, worn tread, concave "
        "across, which must be flatter than the rail crown)", "radius_or_inf", default=math.inf)
    traction_mode: str = _param("traction mode", "choice", default="constant_torque", choices=TRACTION_MODES)
    creepage: float = _param(
        "longitudinal creepage for constant_creepage and free_wheel modes (positive: driving), -; for "
        "constant_creepage, 0 means the steady creepage of the tractive torque at the static load (the paper's "
        "'constant equivalent creepage', Figure 11b)", "finite", default=0.0)
    tonnage_share: float = _param("share of the traffic tonnage carried by this vehicle type, -", "range",
                                  default=1.0, lo=0.0, hi=1.0)
    profile: str = _param("wheel profile name (informative)", "text", default="")

    def _check_consistency(self):
        if self.unsprung_mass_kg >= self.axle_load_t * TONNE_KG:
            raise ParameterError(
                "vehicle.unsprung_mass_kg",
                f"must be less than the axle load ({self.axle_load_t} t = {self.axle_load_t * TONNE_KG} kg), "
                f"got {self.unsprung_mass_kg} kg")
        if abs(self.creepage) >= 1.0:
            raise ParameterError("vehicle.creepage", f"must satisfy |creepage| < 1, got {self.creepage}")

    @property
    def speed_m_s(self) -> float:
        return self.speed_km_h * KM_H_TO_M_S

    @property
    def wheel_mass_kg(self) -> float:
        return 0.5 * self.unsprung_mass_kg

    @property
    def static_wheel_load_n(self) -> float:
        return 0.5 * self.axle_load_t * TONNE_KG * GRAVITY_M_S2

    @property
    def tractive_force_n(self) -> float:
        return self.tractive_torque_n_m / self.wheel_radius_m

    def axles_per_mgt(self) -> float:
        """Axle passages per million gross tonnes carried by this vehicle type (MODEL.md section 7)."""
        return self.tonnage_share * 1.0e6 / self.axle_load_t


CX_MODES = ("kalker", "carter")


@dataclass(frozen=True)
class Contact(ParameterGroup):
    """Wheel-rail contact."""

    SECTION = "contact"
    friction_coefficient: float = _param("coefficient of friction mu, -", "positive")
    cx_mode: str = _param("slip-zone coefficient c_x: 'kalker' (strip theory matched to C11) or 'carter' (c_x = 1)",
                          "choice", default="kalker", choices=CX_MODES)
    model: str = _param("normal contact: 'hertz' (the paper's: a Hertz spring at the rigid wheel's envelope, the "
                        "rail's curvature over the contact length) or 'non_hertzian' (the equivalent ellipse of "
                        "Barber's maximum-load theorem on the actual profile at every step: roughness averaged "
                        "over the patch as the elastic half-space does)", "choice", default="hertz",
                        choices=("hertz", "non_hertzian"))

    def _check_consistency(self):
        if self.friction_coefficient > 2.0:
            raise ParameterError("contact.friction_coefficient", f"must be <= 2 for dry steel contact, got {self.friction_coefficient}")


WEAR_LAWS = ("archard", "frictional_work")
WEAR_PLACEMENTS = ("distributed", "contact_point")


@dataclass(frozen=True)
class WearLaw(ParameterGroup):
    """Local wear law: Archard with Jendel's map, or a frictional-work law."""

    SECTION = "wear"
    law: str = _param("wear law", "choice", default="archard", choices=WEAR_LAWS)
    k_mild: float = _param("Archard coefficient K1, slip velocity below the mild limit, -", "positive", default=1.0e-4)
    k_severe: float = _param("Archard coefficient K2, slip velocity between the limits, -", "positive", default=30.0e-4)
    k_fast: float = _param("Archard coefficient K3, slip velocity above the severe limit, -", "positive", default=1.0e-4)
    k_catastrophic: float = _param("Archard coefficient K4, pressure above the pressure limit, -", "positive", default=300.0e-4)
    slip_velocity_mild_limit_m_s: float = _param("slip velocity where K1 gives way to K2, m/s", "positive", default=0.2)
    slip_velocity_severe_limit_m_s: float = _param("slip velocity where K2 gives way to K3, m/s", "positive", default=0.7)
    pressure_hardness_limit: float = _param("pressure / hardness ratio from which K4 applies, -", "positive", default=0.8)
    frictional_work_rate_m2_n: float = _param(
        "frictional-work law: worn depth per frictional energy per area, m^3/J (= m^2/N); "
        "default K1 / (0.3 * 274 HV), the Archard mild rate at mu = 0.3 on R260", "positive", default=1.24e-13)
    hardness_exponent: float = _param(
        "n of the hardness-dependent wear coefficient k(H) = k (H / H0)^-n, H0 the parent rail's hardness, on top of "
        "Archard's 1/H (0: k independent of H, the paper's law)", "range", default=0.0, lo=0.0, hi=10.0)
    placement: str = _param("where a step's wear lands: 'distributed' over the slip zone, or 'contact_point' "
                            "(the paper's Figure 11d)", "choice", default="distributed", choices=WEAR_PLACEMENTS)
    geometric_shift: bool = _param("place wear at the shifted contact point X + S (false: under the wheel "
                                   "centre, the paper's Figure 11c)", "bool", default=True)
    contact_filter: bool = _param("low-pass each vehicle type's wear increment below its nominal contact length",
                                  "bool", default=True)
    filter_cutoff_m: float = _param("wavelength below which the contact filter removes everything, m, for every "
                                    "vehicle type (0: each type's own nominal contact length 2 a0)",
                                    "nonnegative", default=0.0)
    filter_cutoff_scale: float = _param("where filter_cutoff_m is 0, the cut-off as a multiple of each type's 2 a0, "
                                        "-", "range", default=1.0, lo=0.1, hi=10.0)

    def _check_consistency(self):
        if not self.slip_velocity_mild_limit_m_s < self.slip_velocity_severe_limit_m_s:
            raise ParameterError("wear.slip_velocity_severe_limit_m_s",
                                 f"must exceed slip_velocity_mild_limit_m_s ({self.slip_velocity_mild_limit_m_s}), "
                                 f"got {self.slip_velocity_severe_limit_m_s}")


TRACK_MODELS = ("beam", "co_running")


@dataclass(frozen=True)
class Numerics(ParameterGroup):
    """Discretisation choices; defaults are the converged ones shown by the tests."""

    SECTION = "numerics"
    time_step_s: float = _param("time step of the dynamics, s", "positive", default=2.0e-5)
    grid_spacing_m: float = _param("spacing of the rail grid that carries profile, hardness and wear, m", "positive", default=2.0e-4)
    elements_per_bay: int = _param("rail beam elements per sleeper bay", "positive", default=8)
    model_bays: int = _param("sleeper bays in the track model", "positive", default=40)
    modal_cutoff_hz: float = _param("highest track mode kept, Hz", "positive", default=5000.0)
    run_in_length_m: float = _param("run-in distance before the wear section, m (4.5 m: the contact force over "
                                    "the section within 1e-4 P0 of a 6 m run-in across the Monte Carlo range)",
                                    "nonnegative", default=4.5)
    wear_step_mgt: float = _param("traffic per wear step, MGT", "positive", default=1.0)
    track_model: str = _param("track model: 'beam' (discretely supported rail, modal) or 'co_running' "
                              "(two masses tuned to the beam's receptance, faster, no sleeper passing)",
                              "choice", default="beam", choices=TRACK_MODELS)


HARDNESS_MODELS = ("homogeneous", "weld_repair", "csv")
GEOMETRY_MODELS = ("flat", "cosine", "dipped_weld", "csv")


@dataclass(frozen=True)
class Variant(ParameterGroup):
    """One rail case of a study: its hardness and initial geometry over the wear section.

    Positions are measured in the section (weld at ``section.weld_position_m``); CSV files hold
    (position mm from the section start, or from the weld with ``csv_positions = 'weld'``, value).
    """

    SECTION = "variant"
    name: str = _param("variant name", "text", default="base")
    hardness_model: str = _param("hardness along the section", "choice", default="homogeneous",
                                 choices=HARDNESS_MODELS)
    variation_length_m: float = _param("weld repair: variation length lambda of the HAZ hardness, m",
                                       "positive", default=0.07)
    magnitude_hv: float = _param("weld repair: peak-to-peak hardness variation Delta, HV", "nonnegative",
                                 default=0.0)
    repair_length_m: float = _param("weld repair: length of the repair (weld metal), m", "positive", default=0.03)
    weld_hardness_hv: float = _param("weld repair: hardness of the weld metal, HV (0: the parent rail's)",
                                     "nonnegative", default=0.0)
    weld_wear_factor: float = _param("weld repair: factor on the wear coefficient in the weld metal, -", "positive",
                                     default=1.0)
    hardness_csv: str = _param("hardness_model 'csv': file of (position mm, HV)", "text", default="")
    geometry_model: str = _param("initial rail geometry", "choice", default="flat", choices=GEOMETRY_MODELS)
    irregularity_length_m: float = _param("geometry 'cosine' or 'dipped_weld': length, m", "positive", default=0.2)
    irregularity_height_m: float = _param("geometry 'cosine': height (negative: a dip), m", "finite", default=1e-4)
    dip_angle_rad: float = _param("geometry 'dipped_weld': total dip angle, rad", "nonnegative", default=0.0)
    geometry_csv: str = _param("geometry_model 'csv': file of (position mm, height mm)", "text", default="")
    csv_positions: str = _param("what the positions of hardness_csv and geometry_csv are measured from: "
                                "'section_start', or 'weld' (the weld centre, section.weld_position_m; negative "
                                "before it)", "choice", default="section_start", choices=("section_start", "weld"))

    def _check_consistency(self):
        if self.hardness_model == "csv" and not self.hardness_csv:
            raise ParameterError("variant.hardness_csv", "needs a file for hardness_model 'csv'")
        if self.geometry_model == "csv" and not self.geometry_csv:
            raise ParameterError("variant.geometry_csv", "needs a file for geometry_model 'csv'")
        if self.geometry_model == "dipped_weld" and self.dip_angle_rad <= 0:
            raise ParameterError("variant.dip_angle_rad", "must be > 0 for geometry_model 'dipped_weld'")


@dataclass(frozen=True)
class Traffic(ParameterGroup):
    """Monte Carlo over the traffic: per wear step, each vehicle type runs ``samples_per_vehicle`` passages
    with speed, axle load, torque and friction drawn from normal distributions around the nominal
    values (coefficients of variation below; truncated at +-3 standard deviations). One sample and zero
    variation is the deterministic load collective. Draws depend only on (seed, step), so a resumed run
    draws the same traffic."""

    SECTION = "traffic"
    samples_per_vehicle: int = _param("passages per vehicle type per wear step", "positive", default=1)
    speed_cv: float = _param("coefficient of variation of the speed, -", "range", default=0.0, lo=0.0, hi=0.3)
    axle_load_cv: float = _param("coefficient of variation of the axle load, -", "range", default=0.0, lo=0.0, hi=0.3)
    torque_cv: float = _param("coefficient of variation of the tractive torque, -", "range", default=0.0,
                              lo=0.0, hi=0.5)
    friction_cv: float = _param("coefficient of variation of the friction coefficient, -", "range", default=0.0,
                                lo=0.0, hi=0.3)
    seed: int = _param("random seed of the traffic draws", "nonnegative", default=0)


@dataclass(frozen=True)
class Plasticity(ParameterGroup):
    """The yield law of the plasticity checks, Y = intercept + slope HV, and its scatter (the paper's law for
    rail steels; the margins are reported at the mean law and at mean - 1 standard error)."""

    SECTION = "plasticity"
    yield_intercept_mpa: float = _param("intercept of the yield law Y(HV), MPa", "finite", default=-90.7)
    yield_slope_mpa_per_hv: float = _param("slope of the yield law, MPa per HV", "positive", default=2.876)
    yield_standard_error_mpa: float = _param("standard error of the yield law, MPa", "nonnegative", default=102.0)


STEP_MODES = ("fixed_mgt", "max_depth")


@dataclass(frozen=True)
class Study(ParameterGroup):
    """How far a study runs and how it steps."""

    SECTION = "study"
    total_mgt: float = _param("traffic to run, MGT", "positive", default=50.0)
    flatness_limit_mm: float = _param("flatness limit for the first-exceedance report, mm (EN 14730-2: 0.2)",
                                      "positive", default=0.2)
    gradient_limit_mrad: float = _param("gradient limit for the first-exceedance report, mrad (0: the Dutch "
                                        "limit at the traffic's highest speed)", "nonnegative", default=0.0)
    ramp_limit_mrad: float = _param("limit on the ramp-angle change over 50 mm for the first-exceedance report, "
                                    "mrad (0: not applied; ARTC: 7)", "nonnegative", default=0.0)
    step_mode: str = _param("wear step: 'fixed_mgt' (numerics.wear_step_mgt) or 'max_depth' (the step whose "
                            "largest wear depth is max_step_depth_m, at most numerics.wear_step_mgt)", "choice",
                            default="fixed_mgt", choices=STEP_MODES)
    max_step_depth_m: float = _param("step_mode 'max_depth': largest wear depth per step, m", "positive",
                                     default=1e-4)
    max_growth_mm_per_mgt: float = _param(
        "growth of the vertical deviation beyond which a variant is reported as running away (and --strict "
        "exits 3), mm per MGT (10 times the paper's fastest weld repair)", "positive", default=0.05)


# ---------------------------------------------------------------- the whole config

_GROUPS = {"rail": Rail, "track": Track, "section": Section, "contact": Contact, "wear": WearLaw, "numerics": Numerics,
           "study": Study, "traffic": Traffic, "plasticity": Plasticity}
_OPTIONAL_GROUPS = ("section", "wear", "numerics", "study", "traffic", "plasticity")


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
                    f"there is no single Hertz contact; got {radius} m")
        total = sum(v.tonnage_share for v in vehicles)
        if abs(total - 1.0) > 1e-9:
            raise ParameterError("vehicle.tonnage_share", f"shares must sum to 1, got {total!r}")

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

    def replace(self, **changes) -> "Config":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> "Config":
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
            Vehicle.from_dict(v, section=f"vehicle[{i}]", source=source) for i, v in enumerate(raw_vehicles))
        raw_variants = data.get("variant", [{}])
        if not isinstance(raw_variants, list):
            raise ParameterError("variant", "must be an array of tables ([[variant]])", source)
        variants = tuple(
            Variant.from_dict(v, section=f"variant[{i}]", source=source) for i, v in enumerate(raw_variants))
        try:
            return cls(vehicles=vehicles, variants=variants, **groups)
        except ParameterError as err:
            raise ParameterError(err.key, err.reason, source) from None

    def to_dict(self) -> dict:
        out = {name: getattr(self, name).to_dict() for name in _GROUPS}
        out["vehicle"] = [v.to_dict() for v in self.vehicles]
        out["variant"] = [v.to_dict() for v in self.variants]
        return out

    @property
    def shear_modulus_pa(self) -> float:
        return self.rail.shear_modulus_pa


def read_toml(path) -> dict:
    """The tables of a TOML file; a missing, unreadable, non-UTF-8 or malformed file raises ParameterError
    naming it (and the line, for a TOML error)."""
    path = Path(path)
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
        line = raw[:err.start].count(b"\n") + 1
        raise ParameterError("<file>", f"is not UTF-8 text (line {line}); a config is a TOML text file",
                             str(path)) from None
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
    if not ref.is_file():
        available = sorted(p.name[:-5] for p in resources.files("diffwear_ti.config").joinpath("parameter_sets").iterdir()
                           if p.name.endswith(".toml"))
        raise ParameterError("preset", f"unknown parameter set {name!r} (available: {available})")
    data = tomllib.loads(ref.read_text(encoding="utf-8"))
    return Config.from_dict(data, source=f"parameter set {name}")


# ---------------------------------------------------------------- TOML writing (tomli-w)

def toml_text(data: dict) -> str:
    """TOML text of a dict of tables (tomli-w; inf written as inf)."""
    import tomli_w

    return tomli_w.dumps(data)


def _toml_value(value) -> str:
    """One TOML value, as it stands in a table (for the README's key tables)."""
    return toml_text({"v": value}).split("=", 1)[1].strip()


def config_to_toml(config: Config) -> str:
    """The TOML text of a config (every key written, defaults included)."""
    return toml_text(config.to_dict())


def save_config(config: Config, path) -> None:
    Path(path).write_text(config_to_toml(config), encoding="utf-8")


# ---------------------------------------------------------------- the key tables of the README

def key_tables_markdown() -> str:
    """Markdown tables of every key of every group, with its meaning and unit and its default (the README's
    block between the ``keys`` markers is this text; a test keeps them equal)."""
    from ..answers.envelope import Envelope

    out = []
    groups = [("rail", Rail), ("track", Track), ("section", Section), ("[vehicle]", Vehicle), ("contact", Contact),
              ("wear", WearLaw), ("numerics", Numerics), ("study", Study), ("traffic", Traffic),
              ("plasticity", Plasticity), ("[variant]", Variant), ("envelope", Envelope)]
    for title, group in groups:
        doc = " ".join((group.__doc__ or "").split())
        out += [f"**`[{title}]`** — {doc}", "", "| key | meaning and unit | default |", "|---|---|---|"]
        for key, meaning, default in group.describe():
            shown = "required" if default is None else _toml_value(default)
            out.append(f"| `{key.split('.', 1)[1]}` | {meaning} | {shown} |")
        out.append("")
    return "\n".join(out)
