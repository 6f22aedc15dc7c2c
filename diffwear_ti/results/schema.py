"""The names of a result's arrays: its metrics (one value per variant and step) and diagnostics (the worst over a
step's passages), and the format version of result.npz."""

from __future__ import annotations

from ..core.layout import PLASTIC_MARGINS, PLASTIC_VERDICTS, YIELD_LAWS

FORMAT_VERSION = 1


METRIC_NAMES = (
    "vertical_deviation_mm",
    "versine_mm",
    "max_gradient_mrad",
    "ramp_angle_change_mrad",
    "quality_index",
    "mean_wear_mm",
)


def _verdict_name(verdict, law):
    return verdict if law == "mean" else f"{verdict}_low_yield"


PLASTIC_DIAGNOSTICS = tuple(
    (margin, _verdict_name(verdict, law))
    for margin, (verdict, law) in zip(PLASTIC_MARGINS, [(v, law) for v in PLASTIC_VERDICTS for law in YIELD_LAWS])
)
"""(kernel margin, diagnostic name): the verdict at the mean yield law keeps the plain name (surface_plastic_flow,
subsurface_yield, above_shakedown); at mean - 1 standard error it is suffixed _low_yield."""


DIAGNOSTIC_NAMES = tuple(n for _, name in PLASTIC_DIAGNOSTICS for n in (name, f"{name}_ratio", f"{name}_x_m")) + (
    "two_point_contact",
    "loss_of_contact",
    "peak_p0_mpa",
    "min_creepage",
    "max_creepage",
    "runaway_cause",
)

RUNAWAY_CAUSES = ("loss_of_contact", "two_point_contact", "growth")
"""Why a variant is stopped: the wheel left the rail, touched it at two points, or the deviation grew faster than
``study.max_growth_mm_per_mgt``. The diagnostic ``runaway_cause`` is 0 while a variant runs and 1 + the index
of its cause here from the step it ran away on; it carries no more traffic after that step."""
