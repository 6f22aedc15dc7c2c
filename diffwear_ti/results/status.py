"""Where each variant stands: still within the model (``ok``), beyond an acceptance limit (``over_limit``), or
stopped because it ran away from the model's validity (``runaway: loss_of_contact at 13 MGT``). The CSV tables,
the terminal summary and the exit status all read it from here."""

from __future__ import annotations

import numpy as np

from .limits import result_limits
from .schema import RUNAWAY_CAUSES


def runaways(result):
    """Per variant, (cause, MGT at the end of the step it ran away in), or None for a variant that did not."""
    causes = result.diagnostics.get("runaway_cause")
    out = [None] * len(result.variant_names)
    if causes is None or causes.shape[0] == 0:
        return out
    for v in range(causes.shape[1]):
        hit = np.flatnonzero(causes[:, v] > 0)
        if hit.size:
            out[v] = (RUNAWAY_CAUSES[int(causes[hit[0], v]) - 1], float(result.mgt[hit[0] + 1]))
    return out


def runaway_text(runaway) -> str:
    cause, mgt = runaway
    return f"runaway: {cause} at {mgt:g} MGT"


def step_status(result, step: int):
    """Per variant, its status at ``step`` (0: the initial rail): runaway from the step it ran away in on, else
    over_limit where a metric is beyond its limit, else ok."""
    out = []
    for v, (runaway, limits) in enumerate(zip(runaways(result), result_limits(result))):
        if runaway is not None and result.mgt[step] >= runaway[1]:
            out.append(runaway_text(runaway))
        elif any(result.metrics[metric][step, v] > limit for _, metric, limit in limits.checked()):
            out.append("over_limit")
        else:
            out.append("ok")
    return out


def any_runaway(result) -> bool:
    return any(r is not None for r in runaways(result))
