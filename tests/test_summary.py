"""The terminal verdict of a run, per variant: ``FAIL <limit>: <limit as set> first exceeded at <MGT>, x = <mm>
from the weld`` for each limit broken (the first first), ``PASS`` when none is, ``NO VERDICT`` once a variant ran
away. The limits are the published ones (EN 14730-2 flatness, ProRail's gradient at the line speed), the MGT
and the place come from the result itself: nothing here is a number the code chose."""

import numpy as np

from diffwear_ti import Variant, preset
from diffwear_ti.physics.metrics import dutch_gradient_limit_mrad
from diffwear_ti.report.summary import summary_lines
from diffwear_ti.results.result import StudyResult
from diffwear_ti.results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES, RUNAWAY_CAUSES

N_STEPS = 4
STEP_AT_MM = 12.0  # where the ramp of the failing variant is steepest, from the weld centre


def ramp_result(gradient_mrad, deviation_mm, runaway_step=None):
    """Three variants' made-up metrics (steps x variants) over profiles with a tanh ramp centred STEP_AT_MM from
    the weld (the steepest gradient there); ``runaway_step`` marks variant 2 as losing contact in that step."""
    config = preset().replace(variants=tuple(Variant(name=n) for n in ("ramped", "flat", "lost")))
    x = np.linspace(0.0, 1.0, 1001)
    weld = config.section.weld_position_m
    ramp = 1e-4 * np.tanh((x - weld - 1e-3 * STEP_AT_MM) / 0.01)
    profiles = np.zeros((N_STEPS, 3, x.size))
    profiles[:, 0] = ramp
    metrics = {k: np.zeros((N_STEPS, 3)) for k in METRIC_NAMES}
    metrics["max_gradient_mrad"][:] = np.asarray(gradient_mrad)
    metrics["vertical_deviation_mm"][:] = np.asarray(deviation_mm)
    diagnostics = {k: np.zeros((N_STEPS - 1, 3)) for k in DIAGNOSTIC_NAMES}
    if runaway_step is not None:
        diagnostics["runaway_cause"][runaway_step - 1 :, 2] = 1 + RUNAWAY_CAUSES.index("loss_of_contact")
    return StudyResult(
        config=config,
        x_m=x,
        hardness_hv=np.full((3, x.size), 274.0),
        initial_profile_m=profiles[0].copy(),
        mgt=np.arange(N_STEPS, dtype=float),
        profiles_m=profiles,
        wear_m=np.zeros((N_STEPS - 1, 3, x.size)),
        metrics=metrics,
        diagnostics=diagnostics,
        swept={},
    )


def variant_block(lines, name):
    start = lines.index(next(line for line in lines if line.startswith(f"  {name}: ")))
    block = [lines[start]]
    for line in lines[start + 1 :]:
        if not line.startswith("    "):
            break
        block.append(line)
    return block


def test_fail_names_the_limit_the_first_mgt_and_the_place():
    limit = float(dutch_gradient_limit_mrad(120.0))  # ProRail: 3.2 mrad at 40 km/h to 1.8 at 140, linear
    assert preset().line_speed_km_h == 120.0 and abs(limit - 2.08) < 1e-12
    gradient = [[0.5, 0.1, 0.1], [1.0, 0.1, 0.1], [limit * 1.01, 0.1, 0.1], [3.0, 0.1, 0.1]]
    deviation = [[0.05, 0.01, 0.01], [0.1, 0.01, 0.01], [0.15, 0.01, 0.01], [0.25, 0.01, 0.01]]
    block = variant_block(summary_lines(ramp_result(gradient, deviation)), "ramped")
    assert block[0] == (
        f"  ramped: FAIL gradient: QI = 1 (2.08 mrad at 120 km/h) first exceeded at 2 MGT, "
        f"x = +{STEP_AT_MM:.0f} mm from the weld"
    )
    assert block[1].startswith("    FAIL flatness: 0.2 mm first exceeded at 3 MGT, x = ")
    assert block[2] == "    after 3 MGT: 0.2500 mm, 3.000 mrad"


def test_pass_and_no_verdict_after_a_runaway():
    gradient = [[0.1, 0.1, 0.1], [0.1, 0.1, 0.1], [0.1, 0.1, 50.0], [0.1, 0.1, 50.0]]
    lines = summary_lines(ramp_result(gradient, np.full((N_STEPS, 3), 0.01), runaway_step=2))
    assert lines[0].startswith("  RUNAWAY lost: loss_of_contact at 2 MGT")
    flat = variant_block(lines, "flat")
    assert flat[0] == (
        "  flat: PASS: within every limit for the whole 3 MGT (flatness 0.2 mm, gradient QI = 1 "
        "(2.08 mrad at 120 km/h))"
    )
    lost = variant_block(lines, "lost")
    assert lost[0] == "  lost: NO VERDICT from 2 MGT: ran away (loss_of_contact), outside the model's validity"
    assert not any("FAIL" in line for line in lost)  # broken only as it ran away: not a result
