"""The acceptance limits a result is judged against, in one place.

Every consumer (the metrics' quality index, exceedance.csv, monte_carlo.csv, the metrics and contour figures)
takes its limits from :func:`acceptance_limits`, so a limit set in a config means the same everywhere:

- flatness: ``study.flatness_limit_mm`` (EN 14730-2: 0.2 mm; 0.15 and 0.1 for higher track categories);
- gradient: ``study.gradient_limit_mrad``, or where that is 0 the Dutch (ProRail) limit at the line speed, the
  highest speed of the vehicles that carry traffic; the quality index QI is the gradient over it.
"""

from dataclasses import dataclass

from .physics.metrics import ARTC_RAMP_CHANGE_LIMIT_MRAD, EN14730_FLATNESS_LIMITS_MM, dutch_gradient_limit_mrad


@dataclass(frozen=True)
class AcceptanceLimits:
    flatness_mm: float
    gradient_mrad: float
    line_speed_km_h: float
    gradient_from_speed: bool
    ramp_change_mrad: float = ARTC_RAMP_CHANGE_LIMIT_MRAD
    flatness_classes_mm: tuple = EN14730_FLATNESS_LIMITS_MM

    @property
    def gradient_label(self) -> str:
        if self.gradient_from_speed:
            return f"QI = 1: {self.gradient_mrad:.3g} mrad at {self.line_speed_km_h:g} km/h"
        return f"gradient limit {self.gradient_mrad:.3g} mrad"


def acceptance_limits(config) -> AcceptanceLimits:
    """The limits of one variant's config."""
    speed = config.line_speed_km_h
    given = config.study.gradient_limit_mrad
    gradient = given if given > 0 else float(dutch_gradient_limit_mrad(speed))
    return AcceptanceLimits(flatness_mm=config.study.flatness_limit_mm, gradient_mrad=gradient,
                            line_speed_km_h=speed, gradient_from_speed=given <= 0)


def result_limits(result):
    """One :class:`AcceptanceLimits` per variant of a study result (its own traffic's line speed)."""
    return [acceptance_limits(c) for c in result.variant_configs]
