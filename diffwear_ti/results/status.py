"""Where each variant stands: still within the model (``ok``), beyond an acceptance limit (``over_limit``), or
stopped because it ran away from the model's validity (``runaway: loss_of_contact at 13 MGT``). A variant that
ran away only after its life, a limit broken in a step before the one it ran away in, keeps its answer: from the
runaway on its status is ``runaway_after_limit: loss_of_contact at 13 MGT``, its life stands and the run exits 0
with a note; only a runaway before the answer withholds the verdict (``NO VERDICT``, exit 3). The CSV tables, the
terminal summary and the exit status all read it from here."""

from __future__ import annotations

import numpy as np

from .limits import life_mgt, result_limits
from .rcf import CRACK_INITIATED, has_fatigue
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


RUNAWAY = "runaway"
RUNAWAY_AFTER_LIMIT = "runaway_after_limit"


def after_the_answer(result, stopped=None):
    """Per variant, whether it ran away only after its life (the first MGT beyond a limit, in a step before the
    one it ran away in): its answer stands. False for a variant that did not run away, or did before."""
    stopped = runaways(result) if stopped is None else stopped
    life = life_mgt(result)[0]
    return [r is not None and life[v] < r[1] for v, r in enumerate(stopped)]


def first_mgt_cell(first, stopped, text) -> str:
    """A first MGT over a limit as a table gives it: ``text(first)`` (the number, or how the table says never),
    or 'unknown: ran away at N MGT' where the variant ran away (``stopped``, from :func:`runaways`) before it
    reached the limit: a limit first broken as it ran away, or later, is no result."""
    if stopped is not None and not first < stopped[1]:
        return f"unknown: ran away at {stopped[1]:g} MGT"
    return text(first)


def runaway_text(runaway, after_limit=False) -> str:
    cause, mgt = runaway
    return f"{RUNAWAY_AFTER_LIMIT if after_limit else RUNAWAY}: {cause} at {mgt:g} MGT"


def statuses(result):
    """[step][variant] status (step 0: the initial rail): runaway from the step a variant ran away in on, else
    over_limit where a metric is beyond its limit (or, with fatigue on, a crack is initiated), else ok."""
    stopped, limits = runaways(result), result_limits(result)
    answered = after_the_answer(result, stopped)
    cracked = (
        np.max(result.rcf_damage_index, axis=2) >= CRACK_INITIATED
        if has_fatigue(result)
        else np.zeros((result.mgt.size, len(limits)), dtype=bool)
    )
    out = []
    for step in range(result.mgt.size):
        row = []
        for v, (runaway, limit) in enumerate(zip(stopped, limits)):
            if runaway is not None and result.mgt[step] >= runaway[1]:
                row.append(runaway_text(runaway, answered[v]))
            elif cracked[step, v] or any(
                result.metrics[metric][step, v] > value for _, metric, value in limit.checked()
            ):
                row.append("over_limit")
            else:
                row.append("ok")
        out.append(row)
    return out


def any_runaway(result) -> bool:
    return any(r is not None for r in runaways(result))


def runaway_before_answer(result) -> bool:
    """Whether a variant ran away before its answer (the run's exit status is then 3)."""
    stopped = runaways(result)
    return any(r is not None and not after for r, after in zip(stopped, after_the_answer(result, stopped)))
