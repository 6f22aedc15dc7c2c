"""The [envelope] table of an acceptance-envelope config: its parameters, declared like every group."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from .spec import ParameterGroup, param


@dataclass(frozen=True)
class Envelope(ParameterGroup):
    """The acceptance envelope (`diffwear envelope`): the Delta values, the lambda range searched, the service
    life and the limits; the variant of the config is the weld repair whose lambda and Delta are varied."""

    SECTION = "envelope"
    magnitudes_hv: tuple = param(
        "hardness magnitudes Delta searched (peak to peak), HV", "positive", default=(60.0, 100.0, 140.0, 180.0)
    )
    min_variation_length_m: float = param("shortest variation length lambda searched, m", "positive", default=0.005)
    max_variation_length_m: float = param("longest variation length lambda searched, m", "positive", default=0.2)
    scan_points: int = param(
        "lambda values of the first round, evenly over the range (they check the "
        "monotonicity and give the contour map)",
        "range",
        default=9,
        lo=3,
        hi=200,
    )
    length_tolerance_m: float = param("the bisection stops when a bracket is this narrow, m", "positive", default=0.001)
    service_life_mgt: float = param("traffic the weld must carry within every limit, MGT", "positive", default=50.0)
    flatness_limit_mm: float = param("flatness limit, mm (EN 14730-2 classes: 0.2, 0.15, 0.1)", "positive", default=0.2)
    gradient_limit_mrad: float = param(
        "gradient limit, mrad (0: QI = 1, the Dutch limit at the line speed)", "nonnegative", default=0.0
    )
    ramp_limit_mrad: float = param(
        "limit on the ramp-angle change over 50 mm, mrad (0: not applied; ARTC: 7)", "nonnegative", default=0.0
    )
    crack_limit: bool = param(
        "crack initiation (the fatigue's crack-initiation index reaching 1) a limit too; "
        "needs fatigue.enabled (off: the wear limits alone)",
        "choice",
        default=False,
        choices=(False, True),
    )
    realisations: int = param(
        "Monte Carlo traffic: realisations per point (traffic.seed, seed + 1, ...); the "
        "envelope is found for their mean and their 95th percentile",
        "range",
        default=1,
        lo=1,
        hi=10000,
    )

    def _check_consistency(self):
        if not self.min_variation_length_m < self.max_variation_length_m:
            raise ParameterError("envelope.max_variation_length_m", "must be longer than min_variation_length_m")
        spacing = (self.max_variation_length_m - self.min_variation_length_m) / (self.scan_points - 1)
        if self.length_tolerance_m >= spacing:
            raise ParameterError(
                "envelope.length_tolerance_m", f"must be finer than the scan's spacing ({spacing:.4g} m)"
            )
        if len(set(self.magnitudes_hv)) != len(self.magnitudes_hv):
            raise ParameterError("envelope.magnitudes_hv", "lists a value twice")

    @property
    def scan_lengths_m(self):
        return np.linspace(self.min_variation_length_m, self.max_variation_length_m, self.scan_points)


STUDY_LIMITS = {
    "flatness_limit_mm": "flatness_limit_mm",
    "gradient_limit_mrad": "gradient_limit_mrad",
    "ramp_limit_mrad": "ramp_limit_mrad",
}
"""The [study] limits whose part [envelope]'s play in an envelope: given in [study] too, they must agree."""


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def unread_service_life(data: dict, env: Envelope):
    """The line that says [study]'s total_mgt is not the envelope's service life, where it differs (None else): a
    study's config with an [envelope] added keeps its [study] table, and the envelope runs its own life."""
    study = data.get("study") if isinstance(data.get("study"), dict) else {}
    if is_number(study.get("total_mgt")) and study["total_mgt"] != env.service_life_mgt:
        return (
            f"study.total_mgt = {study['total_mgt']:g} MGT is not read by diffwear envelope: the service life is "
            f"envelope.service_life_mgt = {env.service_life_mgt:g} MGT"
        )
    return None


def read_envelope(data: dict, source=None, required=True):
    """(config data without the ``[envelope]`` table, its Envelope); refuses a config without the table (unless
    not ``required``: the built-in default study takes the table's defaults), a sweep (the envelope builds its own
    variants) and a variant that is not a weld repair."""
    if required and "envelope" not in data:
        raise ParameterError(
            "envelope",
            "missing: an envelope config needs an [envelope] table (its keys in "
            "docs/keys.md; every one has a default, so '[envelope]' alone takes them)",
            source,
        )
    data = dict(data)
    env = Envelope.from_dict(data.pop("envelope", {}), source=source)
    for table in ("sweep", "case"):
        if data.get(table):
            raise ParameterError(
                table, "the envelope builds its own (lambda, Delta) variants: no sweep or case", source
            )
    study = data.get("study") if isinstance(data.get("study"), dict) else {}
    for key, envelope_key in STUDY_LIMITS.items():  # a value that is no number is [study]'s own check's to refuse
        if is_number(study.get(key)) and study[key] != getattr(env, envelope_key):
            raise ParameterError(
                f"study.{key}",
                f"is {study[key]!r}, but the envelope is judged by envelope.{envelope_key} = "
                f"{getattr(env, envelope_key)!r} (diffwear envelope reads the limits of [envelope], not of "
                f"[study]): set them in [envelope], or leave them out of [study]",
                source,
            )
    variants = data.get("variant", [{}])
    if len(variants) != 1 or variants[0].get("hardness_model") != "weld_repair":
        raise ParameterError(
            "variant",
            "the envelope varies a weld repair's lambda and Delta: give one [[variant]] "
            "with hardness_model = 'weld_repair'",
            source,
        )
    return data, env
