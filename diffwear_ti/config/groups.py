"""The parameter groups of a config, one dataclass per TOML table: typed, documented, checked when built.

Parameter sets are data (``parameter_sets/*.toml``), kept apart from the physics; the model's options (which
beam theory, contact model, wear law...) are declared in :mod:`diffwear_ti.config.options` and stand here as
fields of their groups. Every value is checked when the object is built: a bad value raises
:class:`ParameterError` naming the key (``group.key``) and the reason, before anything is computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.constants import YIELD_INTERCEPT_MPA, YIELD_SLOPE_MPA_PER_HV, YIELD_STANDARD_ERROR_MPA, shear_modulus_pa
from ..core.errors import ParameterError
from .bounds import FRICTION_COEFFICIENT_MAX, HARDNESS_RANGE_HV
from .fatigue_defaults import FATIGUE_DEFAULTS
from .grades import GRADE_NAMES, grade_hardness_hv
from .options import option_field
from .rail_sections import SECTION_NAMES, is_the_sections, with_section
from .spec import ParameterGroup, param

# the options under which a key is read (a key's ``used_with``): set under others it is refused
ARCHARD = {"law": ("archard",)}
CONTACT_FILTER = {"contact_filter": (True,)}

# ---------------------------------------------------------------- the groups


@dataclass(frozen=True)
class Rail(ParameterGroup):
    """Rail section and material."""

    SECTION = "rail"
    density_kg_m3: float = param(
        "rail steel density, kg/m^3", "range", lo=1.0e3, hi=3.0e4, hint="rail steel: 7850 kg/m^3"
    )
    youngs_modulus_pa: float = param(
        "Young's modulus E, Pa", "range", lo=1.0e9, hi=1.0e13, hint="rail steel: 210e9 Pa, not GPa"
    )
    poisson_ratio: float = param("Poisson's ratio nu (also used for the wheel)", "range", lo=0.0, hi=0.5, hi_open=True)
    area_m2: float = param(
        "cross-section area A, m^2 (omitted: rail.section's)",
        "range",
        lo=1.0e-4,
        hi=0.1,
        hint="60E1: 76.7e-4 m^2; cm^2 are 1e-4 m^2",
    )
    second_moment_m4: float = param(
        "second moment of area I about the horizontal axis, m^4 (omitted: rail.section's)",
        "range",
        lo=1.0e-7,
        hi=1.0e-3,
        hint="60E1: 3.038e-5 m^4; cm^4 are 1e-8 m^4",
    )
    hardness_hv: float = param(
        "parent rail Vickers hardness, HV (omitted: the hardness of rail.grade)",
        "range",
        lo=HARDNESS_RANGE_HV[0],
        hi=HARDNESS_RANGE_HV[1],
        hint="Vickers, as a traverse reads: R260 274 HV",
    )
    crown_radius_m: float = param(
        "transverse radius of the rail head crown, m", "range", lo=0.02, hi=10.0, hint="60E1: 0.3 m, not mm"
    )
    shear_coefficient: float = param(
        "Timoshenko shear coefficient kappa of the rail section, - (track.rail_beam 'timoshenko')",
        "range",
        default=0.4,
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    grade: str = param(
        "rail steel grade of EN 13674-1 ('': none); without hardness_hv, the hardness is the middle "
        "of the grade's Brinell range as HV, HBW / 0.95 (parameter_sets/rail_grades_en13674_1.toml)",
        "choice",
        default="",
        choices=("",) + GRADE_NAMES,
    )
    section: str = param(
        "rail section of EN 13674-1:2011 ('': none); it sets area_m2 and second_moment_m4, which may "
        "be given too only where they agree with it to 0.1 % "
        "(parameter_sets/rail_sections_en13674_1.toml)",
        "choice",
        default="",
        choices=("",) + SECTION_NAMES,
    )

    @classmethod
    def from_dict(cls, data: dict, section: str | None = None, source: str | None = None):
        """The rail of a config's ``[rail]`` table; a grade without a hardness_hv gives the grade's hardness, a
        section its area and second moment."""
        try:
            if isinstance(data, dict) and data.get("grade", "") != "":
                data = {"hardness_hv": grade_hardness_hv(data["grade"]), **data}
            if isinstance(data, dict) and data.get("section", "") != "":
                data = with_section(data)
        except ParameterError as err:
            raise ParameterError(err.key, err.reason, source) from None
        return super().from_dict(data, section, source)

    def to_dict(self) -> dict:
        """The table as a config writes it: no grade where there is none (as before grades), and the grade alone
        where the hardness is the grade's, so that a sweep over rail.grade of a written config still sets the
        hardness."""
        out = super().to_dict()
        if not self.grade:
            del out["grade"]
        elif self.hardness_hv == grade_hardness_hv(self.grade):
            del out["hardness_hv"]
        if not self.section:
            del out["section"]
        elif is_the_sections(out):
            del out["area_m2"], out["second_moment_m4"]
        return out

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
    sleeper_spacing_m: float = param(
        "sleeper spacing (bay length), m", "range", lo=0.3, hi=2.0, hint="0.6 to 0.65 m, not mm"
    )
    pad_stiffness_n_m: float = param(
        "rail pad stiffness per rail seat, N/m", "range", lo=1.0e6, hi=1.0e11, hint="a stiff pad: 195e6 N/m, not MN/m"
    )
    pad_damping_ratio: float = param(
        "rail pad damping ratio zeta, c = 2 zeta sqrt(k m), m the rail-seat sleeper mass",
        "range",
        lo=0.0,
        hi=2.0,
        hint="a ratio of critical damping: 10 % is 0.1",
    )
    sleeper_mass_kg: float = param(
        "mass of one whole sleeper, kg", "range", lo=10.0, hi=2000.0, hint="a concrete monoblock: 325 kg, not t"
    )
    ballast_stiffness_n_m: float = param(
        "ballast stiffness per rail seat, N/m", "range", lo=1.0e6, hi=1.0e11, hint="65e6 N/m, not MN/m"
    )
    ballast_damping_ratio: float = param(
        "ballast damping ratio zeta, c = 2 zeta sqrt(k m)",
        "range",
        lo=0.0,
        hi=2.0,
        hint="a ratio of critical damping: 50 % is 0.5",
    )
    rail_seat_sleeper_fraction: float = param(
        "fraction of the sleeper mass carried by one rail seat (2D model: one rail, half the sleeper)",
        "range",
        default=0.5,
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    rail_beam: str = option_field("track.rail_beam")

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
    length_m: float = param("length of the wear section, m", "positive", default=1.0)
    weld_position_m: float = param(
        "weld (repair centre) position from the section start, m", "nonnegative", default=0.5
    )
    weld_offset_from_sleeper_m: float = param(
        "distance of the weld from the sleeper before it, m (half the spacing: mid-span)", "nonnegative", default=0.325
    )

    def _check_consistency(self):
        if self.weld_position_m > self.length_m:
            raise ParameterError(
                "section.weld_position_m",
                f"must lie inside the section (<= {self.length_m} m), got {self.weld_position_m}",
            )


@dataclass(frozen=True)
class Contact(ParameterGroup):
    """Wheel-rail contact."""

    SECTION = "contact"
    friction_coefficient: float = param("coefficient of friction mu, -", "positive")
    cx_mode: str = option_field("contact.cx_mode")
    model: str = option_field("contact.model")
    pressure: str = option_field("contact.pressure")

    def _check_consistency(self):
        if self.pressure == "resolved" and self.model != "non_hertzian":
            raise ParameterError(
                "contact.pressure",
                "'resolved' needs contact.model = 'non_hertzian' (that model "
                f"reads the profile under the patch at every step), got contact.model = '{self.model}'",
            )
        if self.friction_coefficient > FRICTION_COEFFICIENT_MAX:
            raise ParameterError(
                "contact.friction_coefficient",
                f"must be <= {FRICTION_COEFFICIENT_MAX} (dry steel "
                f"contact; the range of the plasticity limit tables), got {self.friction_coefficient}",
            )


@dataclass(frozen=True)
class WearLaw(ParameterGroup):
    """Local wear law: Archard with Jendel's map, or a frictional-work law."""

    SECTION = "wear"
    law: str = option_field("wear.law")
    k_mild: float = param(
        "Archard coefficient K1, slip velocity below the mild limit, -", "positive", default=1.0e-4, used_with=ARCHARD
    )
    k_severe: float = param(
        "Archard coefficient K2, slip velocity between the limits, -", "positive", default=30.0e-4, used_with=ARCHARD
    )
    k_fast: float = param(
        "Archard coefficient K3, slip velocity above the severe limit, -", "positive", default=1.0e-4, used_with=ARCHARD
    )
    k_catastrophic: float = param(
        "Archard coefficient K4, pressure above the pressure limit, -", "positive", default=300.0e-4, used_with=ARCHARD
    )
    slip_velocity_mild_limit_m_s: float = param(
        "slip velocity where K1 gives way to K2, m/s", "positive", default=0.2, used_with=ARCHARD
    )
    slip_velocity_severe_limit_m_s: float = param(
        "slip velocity where K2 gives way to K3, m/s", "positive", default=0.7, used_with=ARCHARD
    )
    pressure_hardness_limit: float = param(
        "pressure / hardness ratio from which K4 applies, -", "positive", default=0.8, used_with=ARCHARD
    )
    frictional_work_rate_m2_n: float = param(
        "frictional-work law: worn depth per frictional energy per area, m^3/J (= m^2/N); "
        "default K1 / (0.3 * 274 HV), the Archard mild rate at mu = 0.3 on R260",
        "positive",
        default=1.24e-13,
        used_with={"law": ("frictional_work",)},
    )
    hardness_exponent: float = param(
        "n of the hardness-dependent wear coefficient k(H) = k (H / H0)^-n, H0 the parent rail's hardness, on top of "
        "Archard's 1/H (0: k independent of H, the paper's law)",
        "range",
        default=0.0,
        lo=0.0,
        hi=10.0,
    )
    coefficient_scale: float = param(
        "factor on every wear coefficient together (K1-K4, or the frictional-work rate): what a calibration from "
        "measured profiles fits (1: the law as given), -",
        "positive",
        default=1.0,
    )
    placement: str = option_field("wear.placement")
    geometric_shift: bool = option_field("wear.geometric_shift")
    contact_filter: bool = option_field("wear.contact_filter")
    filter_cutoff_m: float = param(
        "wavelength below which the contact filter removes everything, m, for every "
        "vehicle type (0: each type's own nominal contact length 2 a0)",
        "nonnegative",
        default=0.0,
        used_with=CONTACT_FILTER,
    )
    filter_cutoff_scale: float = param(
        "where filter_cutoff_m is 0, the cut-off as a multiple of each type's 2 a0, -",
        "range",
        default=1.0,
        used_with=CONTACT_FILTER,
        lo=0.1,
        hi=10.0,
    )

    def _check_consistency(self):
        if not self.slip_velocity_mild_limit_m_s < self.slip_velocity_severe_limit_m_s:
            raise ParameterError(
                "wear.slip_velocity_severe_limit_m_s",
                f"must exceed slip_velocity_mild_limit_m_s ({self.slip_velocity_mild_limit_m_s}), "
                f"got {self.slip_velocity_severe_limit_m_s}",
            )


@dataclass(frozen=True)
class Numerics(ParameterGroup):
    """Discretisation choices; defaults are the converged ones shown by the tests."""

    SECTION = "numerics"
    time_step_s: float = param("time step of the dynamics, s", "positive", default=2.0e-5)
    grid_spacing_m: float = param(
        "spacing of the rail grid that carries profile, hardness and wear, m", "positive", default=2.0e-4
    )
    elements_per_bay: int = param("rail beam elements per sleeper bay", "positive", default=8)
    model_bays: int = param("sleeper bays in the track model", "positive", default=40)
    modal_cutoff_hz: float = param("highest track mode kept, Hz", "positive", default=5000.0)
    run_in_length_m: float = param(
        "run-in distance before the wear section, m (4.5 m: the contact force over "
        "the section within 1e-4 P0 of a 6 m run-in across the Monte Carlo range)",
        "nonnegative",
        default=4.5,
    )
    wear_step_mgt: float = param("traffic per wear step, MGT", "positive", default=1.0)
    track_model: str = option_field("numerics.track_model")


@dataclass(frozen=True)
class Traffic(ParameterGroup):
    """Monte Carlo over the traffic: per wear step, each vehicle type runs ``samples_per_vehicle`` passages
    with speed, axle load, torque and friction drawn from normal distributions around the nominal
    values (coefficients of variation below; truncated at +-3 standard deviations). One sample and zero
    variation is the deterministic load collective. Draws depend only on (seed, step), so a resumed run
    draws the same traffic."""

    SECTION = "traffic"
    samples_per_vehicle: int = param("passages per vehicle type per wear step", "positive", default=1)
    speed_cv: float = param("coefficient of variation of the speed, -", "range", default=0.0, lo=0.0, hi=0.3)
    axle_load_cv: float = param("coefficient of variation of the axle load, -", "range", default=0.0, lo=0.0, hi=0.3)
    torque_cv: float = param("coefficient of variation of the tractive torque, -", "range", default=0.0, lo=0.0, hi=0.5)
    friction_cv: float = param(
        "coefficient of variation of the friction coefficient, -", "range", default=0.0, lo=0.0, hi=0.3
    )
    seed: int = param("random seed of the traffic draws", "nonnegative", default=0)


@dataclass(frozen=True)
class Plasticity(ParameterGroup):
    """The yield law of the plasticity checks, Y = intercept + slope HV, and its scatter (the paper's law for
    rail steels; the margins are reported at the mean law and at mean - 1 standard error)."""

    SECTION = "plasticity"
    yield_intercept_mpa: float = param("intercept of the yield law Y(HV), MPa", "finite", default=YIELD_INTERCEPT_MPA)
    yield_slope_mpa_per_hv: float = param(
        "slope of the yield law, MPa per HV", "positive", default=YIELD_SLOPE_MPA_PER_HV
    )
    yield_standard_error_mpa: float = param(
        "standard error of the yield law, MPa", "nonnegative", default=YIELD_STANDARD_ERROR_MPA
    )


@dataclass(frozen=True)
class Fatigue(ParameterGroup):
    """Rolling contact fatigue beside wear: the rail's T-gamma damage per axle (Burstow 2004, Whole Life Rail Model)
    and the depth over which wear removes the initiating damage (docs/model.md; the defaults and their sources:
    parameter_sets/rcf_damage_burstow_2004.toml). The surface fatigue index takes its shear yield from
    [plasticity]."""

    SECTION = "fatigue"
    enabled: bool = option_field("fatigue.enabled")
    tgamma_threshold_n: float = param(
        "wear number T gamma up to which an axle does no RCF damage, N",
        "nonnegative",
        default=FATIGUE_DEFAULTS["tgamma_threshold_n"],
    )
    tgamma_peak_n: float = param(
        "T gamma of the largest damage per axle, N", "positive", default=FATIGUE_DEFAULTS["tgamma_peak_n"]
    )
    tgamma_zero_n: float = param(
        "T gamma from which an axle does no RCF damage again (wear removes the cracks as they start), N",
        "positive",
        default=FATIGUE_DEFAULTS["tgamma_zero_n"],
    )
    peak_damage_per_axle: float = param(
        "damage per axle passage at tgamma_peak_n, - (a crack starts at a summed damage of 1)",
        "range",
        default=FATIGUE_DEFAULTS["peak_damage_per_axle"],
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    initiation_depth_m: float = param(
        "depth at which a crack counts as initiated: wear of depth dw takes the damage "
        "index D to D exp(-dw / initiation_depth_m), m",
        "positive",
        default=FATIGUE_DEFAULTS["initiation_depth_m"],
    )

    def _check_consistency(self):
        if not self.tgamma_threshold_n < self.tgamma_peak_n:
            raise ParameterError(
                "fatigue.tgamma_peak_n",
                f"must exceed tgamma_threshold_n ({self.tgamma_threshold_n} N), got {self.tgamma_peak_n} N",
            )
        if not self.tgamma_peak_n < self.tgamma_zero_n:
            raise ParameterError(
                "fatigue.tgamma_zero_n",
                f"must exceed tgamma_peak_n ({self.tgamma_peak_n} N), got {self.tgamma_zero_n} N",
            )


@dataclass(frozen=True)
class Study(ParameterGroup):
    """How far a study runs and how it steps."""

    SECTION = "study"
    total_mgt: float = param("traffic to run, MGT", "positive", default=50.0)
    flatness_limit_mm: float = param(
        "flatness limit for the first-exceedance report, mm (EN 14730-2: 0.2)", "positive", default=0.2
    )
    gradient_limit_mrad: float = param(
        "gradient limit for the first-exceedance report, mrad (0: the Dutch limit at the traffic's highest speed)",
        "nonnegative",
        default=0.0,
    )
    ramp_limit_mrad: float = param(
        "limit on the ramp-angle change over 50 mm for the first-exceedance report, mrad (0: not applied; ARTC: 7)",
        "nonnegative",
        default=0.0,
    )
    step_mode: str = option_field("study.step_mode")
    max_step_depth_m: float = param(
        "step_mode 'max_depth': largest wear depth per step, m",
        "positive",
        default=1e-4,
        used_with={"step_mode": ("max_depth",)},
    )
    max_growth_mm_per_mgt: float = param(
        "growth of the vertical deviation beyond which a variant runs away: it is stopped and marked, and the run "
        "exits 3, mm per MGT (10 times the paper's fastest weld repair)",
        "positive",
        default=0.05,
    )


# ---------------------------------------------------------------- the whole config


# ---------------------------------------------------------------- TOML writing (tomli-w)


# ---------------------------------------------------------------- the key tables of the README
