"""A vehicle type of the traffic, per rail (the 2D model): its unsprung mass, its driven wheel and, where it is a
bogie, its axles, their spacing and the half frame on its primary suspension (docs/model.md section 2a).

Its table is ``[[vehicle]]``; checked when built, as every group of :mod:`.groups` is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.constants import GRAVITY_M_S2, KM_H_TO_M_S, TONNE_KG
from ..core.errors import ParameterError
from .options import option_field
from .spec import ParameterGroup, param

BOGIE_AXLES = (2, 3)
BOGIE = {"axles": BOGIE_AXLES}
FRAMED_BOGIE = {"axles": BOGIE_AXLES, "suspension": ("bogie",)}


@dataclass(frozen=True)
class Vehicle(ParameterGroup):
    """One vehicle type of the traffic: its unsprung mass and driven wheel, per rail (2D model)."""

    SECTION = "vehicle"
    name: str = param("vehicle name", "text")
    speed_km_h: float = param("running speed, km/h", "positive")
    axle_load_t: float = param("static axle load, tonnes", "positive")
    unsprung_mass_kg: float = param(
        "unsprung mass per axle, kg (one wheel gets half)",
        "range",
        lo=50.0,
        hi=1.0e4,
        hint="a wheelset: 1800 kg, not t",
    )
    tractive_torque_n_m: float = param("tractive torque per wheel, N m (negative: braking)", "finite")
    wheel_inertia_kg_m2: float = param("rotational inertia per wheel, kg m^2", "positive")
    wheel_radius_m: float = param("wheel rolling radius R, m", "range", lo=0.2, hi=1.5, hint="0.46 m, not mm")
    wheel_transverse_radius_m: float = param(
        "transverse radius of the wheel tread, m (inf: flat/conical tread; negative: a hollow, worn tread, concave "
        "across, which must be flatter than the rail crown)",
        "radius_or_inf",
        default=math.inf,
    )
    traction_mode: str = option_field("vehicle.traction_mode")
    creepage: float = param(
        "longitudinal creepage for constant_creepage and free_wheel modes (positive: driving), -; for "
        "constant_creepage, 0 means the steady creepage of the tractive torque at the static load (the paper's "
        "'constant equivalent creepage', Figure 11b)",
        "finite",
        default=0.0,
        used_with={"traction_mode": ("constant_creepage", "free_wheel")},
    )
    tonnage_share: float = param(
        "share of the traffic tonnage carried by this vehicle type, -", "range", default=1.0, lo=0.0, hi=1.0
    )
    profile: str = param("wheel profile name (informative)", "text", default="")
    axles: int = param(
        "axles of one bogie, each a wheel on this rail, leading first (1: the single wheel of the paper's model)",
        "range",
        default=1,
        lo=1,
        hi=max(BOGIE_AXLES),
    )
    axle_spacing_m: float = param(
        "distance between neighbouring axles of the bogie, m (axles > 1)", "positive", default=2.5, used_with=BOGIE
    )
    suspension: str = option_field("vehicle.suspension")
    bogie_frame_mass_kg: float = param(
        "half the bogie frame's mass, the part over this rail, kg (suspension 'bogie')",
        "positive",
        default=2600.0,
        used_with=FRAMED_BOGIE,
    )
    bogie_pitch_inertia_kg_m2: float = param(
        "half the bogie frame's pitch inertia about its centre, kg m^2 (suspension 'bogie')",
        "positive",
        default=1400.0,
        used_with=FRAMED_BOGIE,
    )
    primary_stiffness_n_m: float = param(
        "vertical primary suspension stiffness per wheel, N/m (suspension 'bogie')",
        "positive",
        default=1.2e6,
        used_with=FRAMED_BOGIE,
    )
    primary_damping_n_s_m: float = param(
        "vertical primary suspension damping per wheel, N s/m (suspension 'bogie')",
        "nonnegative",
        default=1.0e4,
        used_with=FRAMED_BOGIE,
    )
    driven_axles: tuple = param(
        "the axles that run in traction_mode, numbered from 1 at the leading axle; the "
        "others roll free (empty: every axle)",
        "range",
        default=(),
        lo=1,
        hi=3,
        integers=True,
        empty_ok=True,
    )

    def _check_consistency(self):
        beyond = [a for a in self.driven_axles if a > self.axles]
        if beyond:
            raise ParameterError(
                "vehicle.driven_axles",
                f"names axle {beyond[0]}, but the vehicle has "
                f"{self.axles} axle{'s' if self.axles > 1 else ''} (its axles)",
            )
        if len(set(self.driven_axles)) != len(self.driven_axles):
            raise ParameterError("vehicle.driven_axles", f"names an axle twice: {list(self.driven_axles)}")
        if self.unsprung_mass_kg >= self.axle_load_t * TONNE_KG:
            raise ParameterError(
                "vehicle.unsprung_mass_kg",
                f"must be less than the axle load ({self.axle_load_t} t = {self.axle_load_t * TONNE_KG} kg), "
                f"got {self.unsprung_mass_kg} kg",
            )
        if abs(self.creepage) >= 1.0:
            raise ParameterError("vehicle.creepage", f"must satisfy |creepage| < 1, got {self.creepage}")

    def to_dict(self) -> dict:
        """The table as a config writes it: a single wheel with the bogie keys at their defaults without them (as
        before bogies)."""
        out = super().to_dict()
        if self.axles == 1 and all(getattr(self, k) == getattr(Vehicle, k) for k in BOGIE_KEYS):
            for key in ("axles", *BOGIE_KEYS):
                del out[key]
        return out

    @property
    def driven_axle_numbers(self) -> tuple:
        """The driven axles, numbered from 1 at the leading axle (``driven_axles``, or every axle)."""
        return self.driven_axles or tuple(range(1, self.axles + 1))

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
        """Axle passages per million gross tonnes carried by this vehicle type (docs/model.md section 7)."""
        return self.tonnage_share * 1.0e6 / self.axle_load_t


BOGIE_KEYS = (
    "axle_spacing_m",
    "suspension",
    "bogie_frame_mass_kg",
    "bogie_pitch_inertia_kg_m2",
    "primary_stiffness_n_m",
    "primary_damping_n_s_m",
    "driven_axles",
)
"""The keys of a vehicle's bogie besides ``axles``."""
