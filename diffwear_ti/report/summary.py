"""What a finished run says on the terminal: first the variants that ran away from the model's validity and
were stopped (loss of contact, two-point contact, growth faster than a bound: results.status), then per variant
its verdict (``FAIL gradient: QI = 1 (2.08 mrad at 120 km/h) first exceeded at 21 MGT, x = +12 mm from the
weld``, or ``PASS``), its final state and its findings (those, surface plastic flow, the shakedown limit
passed), every position from the weld centre. A run with a runaway before its answer exits 3 unless
``--allow-runaway``; one that ran away only after its life keeps it (results.status). A Monte Carlo or calibrated
run (a swept ``traffic.seed`` or ``calibration.draw``) says how many of its variants pass and which is worst, and
counts its runaways, listed in RUNAWAY_FILE. Where the axle load or the torque differs between the variants, it
says that the tonnage is fixed (a heavier axle: fewer axles per MGT) and the torque is per wheel."""

import numpy as np

from ..results.intervals import has_draws, life_intervals, point_keys
from ..results.limits import beyond_text, exceedances, life_mgt, result_limits
from ..results.rcf import damage_index_max, has_fatigue
from ..results.status import after_the_answer, runaway_before_answer, runaways
from .tables import RUNAWAY_FILE, many_realisations


def _first(result, flags):
    """The first MGT at which a per-step flag (steps x variants, diagnostics of steps 1..n) is set, per variant."""
    out = []
    for v in range(flags.shape[1]):
        hit = np.flatnonzero(flags[:, v] > 0)
        out.append(float(result.mgt[hit[0] + 1]) if hit.size else None)
    return out


def findings(result):
    """Per variant: a list of (kind, text, runaway) findings, in the order of the checks."""
    d, m = result.diagnostics, result.metrics
    out = [[] for _ in result.variant_names]
    if result.wear_m.shape[0] == 0:
        return out
    checks = (
        ("loss_of_contact", "loss of contact", None, True),
        ("two_point_contact", "two-point contact", None, True),
        ("surface_plastic_flow", "surface plastic flow", "surface_plastic_flow", False),
        ("above_shakedown", "above the shakedown limit", "above_shakedown", False),
    )
    for key, text, where, runaway in checks:
        for v, first in enumerate(_first(result, d[key])):
            if first is None:
                continue
            detail = ""
            if where:
                k = int(np.argmax(d[f"{where}_ratio"][:, v]))
                x_mm = 1e3 * result.from_weld_m(d[f"{where}_x_m"][k, v])
                detail = (
                    f", p0 up to {d[f'{where}_ratio'][k, v]:.2f} x the limit at x = {round(x_mm):+d} mm from the weld"
                )
            out[v].append((key, f"{text} from {first:g} MGT{detail}", runaway))
    growth = np.diff(m["vertical_deviation_mm"], axis=0) / np.maximum(np.diff(result.mgt)[:, None], 1e-12)
    for v, cfg in enumerate(result.variant_configs):
        bound = cfg.study.max_growth_mm_per_mgt
        fast = np.flatnonzero(growth[:, v] > bound)
        if fast.size:
            out[v].append(
                (
                    "growth",
                    (
                        f"the deviation grows faster than {bound:g} mm/MGT from "
                        f"{result.mgt[fast[0] + 1]:g} MGT ({growth[fast[0], v]:.3g} mm/MGT)"
                    ),
                    True,
                )
            )
    return out


def verdict_lines(result, v, stopped, broken, limit, crack_index):
    """A variant's verdict from its Exceedance list ``broken`` and its limits: one ``FAIL`` line per limit
    broken (the first first; with fatigue on, crack initiation is one), ``PASS`` when none is, and ``NO
    VERDICT`` from a runaway on (a limit broken only when it ran away is not a result); a variant that ran away
    only after a limit keeps its FAIL, with a note. crack_index: the largest crack-initiation index per step and
    variant, or None without fatigue."""
    broken = [e for e in broken if stopped is None or e.mgt < stopped[1]]
    lines = [
        f"FAIL {e.limit}: {e.label} first exceeded at {e.mgt:g} MGT, x = {round(1e3 * e.x_from_weld_m):+d} mm "
        f"from the weld"
        for e in broken
    ]
    if stopped is not None and broken:
        lines.append(
            f"note: ran away ({stopped[0]}) at {stopped[1]:g} MGT, after its life: the FAIL stands; the "
            f"limits not broken before then, and its numbers from then on, are no result"
        )
    elif stopped is not None:
        lines.append(f"NO VERDICT from {stopped[1]:g} MGT: ran away ({stopped[0]}), outside the model's validity")
    elif not broken:
        within = ", ".join(f"{name} {limit.label(name)}" for name, _, _ in limit.checked())
        if crack_index is not None:
            within += f"; no crack initiated, its index up to {crack_index[-1, v]:.2g}"
        lines.append(f"PASS: within every limit for the whole {result.mgt[-1]:g} MGT ({within})")
    return lines


def interval_lines(result):
    """With a calibration's parameter draws: per point, the MGT to each limit as median and 5-95 %."""
    end = float(result.mgt[-1])
    lines = []
    for item in life_intervals(result):
        name = ", ".join(f"{k.split('.')[-1]} = {v}" for k, v in zip(point_keys(result), item.point)) or "the study"
        q = {k: beyond_text(v, end) for k, v in item.quantiles.items()}
        lines.append(
            f"  {name}: MGT to the {item.limit} limit over {item.draws} parameter draws: median {q['median']}"
            f" (5-95 %: {q['p05']} to {q['p95']}); {item.share_over:.0%} of the draws break it"
        )
    return lines


def runaway_lines(result, stopped, answered):
    """The runaways, one line each; for a Monte Carlo or calibrated run their count and RUNAWAY_FILE."""
    count = sum(r is not None for r in stopped)
    if many_realisations(result):
        if not count:
            return []
        after = sum(answered)
        return [
            (
                f"  RUNAWAY: {count} of {len(stopped)} variants ran away and were stopped ({count - after} before "
                f"their answer, {after} only after a limit); listed in {RUNAWAY_FILE}"
            )
        ]
    return [
        f"  RUNAWAY{' AFTER ITS LIFE' if after else ''} {name}: {r[0]} at {r[1]:g} MGT; stopped there: outside "
        f"the model's validity, its numbers from then on are not a result"
        for name, r, after in zip(result.variant_names, stopped, answered)
        if r is not None
    ]


def worst_variant(result, stopped, answered):
    """The variant with the shortest life (of those with an answer), or None where none broke a limit."""
    life = life_mgt(result)[0]
    answered_life = [t if r is None or after else np.inf for t, r, after in zip(life, stopped, answered)]
    return int(np.argmin(answered_life)) if np.isfinite(min(answered_life)) else None


def pass_count_line(result, stopped, answered):
    """``N of M variants pass; worst: NAME (the LIMIT limit at X MGT)``: a variant passes where it stays within
    every limit for the whole study and did not run away; the worst is the shortest life."""
    life, limiting = life_mgt(result)
    passing = sum(r is None and not np.isfinite(t) for r, t in zip(stopped, life))
    line = f"  {passing} of {len(stopped)} variants pass"
    v = worst_variant(result, stopped, answered)
    if v is not None:
        line += f"; worst: {result.variant_names[v]} (the {limiting[v]} limit at {life[v]:g} MGT)"
    no_verdict = sum(r is not None and not after for r, after in zip(stopped, answered))
    return line + (f"; {no_verdict} without a verdict (ran away)" if no_verdict else "")


def traffic_notes(result):
    """Where the variants' axle loads or torques differ: what is held fixed (the tonnage; the torque per wheel)."""

    def differs(key):
        values = {tuple(getattr(vehicle, key) for vehicle in c.vehicles) for c in result.variant_configs}
        return len(values) > 1

    notes = []
    if differs("axle_load_t"):
        notes.append(
            "  note: the axle load differs between the variants at a fixed tonnage: a heavier axle load "
            "means fewer axles per MGT (and a heavier axle's wear per MGT need not be larger)"
        )
    if differs("tractive_torque_n_m"):
        notes.append("  note: the tractive torque differs between the variants; it is the torque per wheel (N m)")
    return notes


def summary_lines(result):
    """The terminal summary: the runaways first, then per variant its verdict (its first line beside the name),
    its final state and one indented line per finding; with a calibration's parameter draws, per point the
    life's interval instead of every draw's verdict; a Monte Carlo run's pass count, then the worst realisation's
    verdict alone (every one's is in exceedance.csv)."""
    stopped = runaways(result)
    answered = after_the_answer(result, stopped)
    lines = traffic_notes(result)
    if many_realisations(result):
        lines.append(pass_count_line(result, stopped, answered))
    lines += runaway_lines(result, stopped, answered)
    if has_draws(result):
        return lines + interval_lines(result)
    broken, limits = exceedances(result), result_limits(result)
    crack_index = damage_index_max(result)[0] if has_fatigue(result) else None
    shown = range(len(stopped))
    if many_realisations(result):
        worst = worst_variant(result, stopped, answered)
        shown = [] if worst is None else [worst]
        lines.append("  every realisation's verdict: exceedance.csv (its status and first MGT over each limit)")
    every = findings(result)
    for v in shown:
        name, found = result.variant_names[v], every[v]
        verdict = verdict_lines(result, v, stopped[v], broken[v], limits[v], crack_index)
        dev = result.metrics["vertical_deviation_mm"][-1, v]
        grad = result.metrics["max_gradient_mrad"][-1, v]
        when = f"after {result.mgt[-1]:g} MGT" if stopped[v] is None else f"when stopped at {stopped[v][1]:g} MGT"
        lines.append(f"  {name}: {verdict[0]}")
        lines += [f"    {line}" for line in verdict[1:]]
        lines.append(f"    {when}: {dev:.4f} mm, {grad:.3f} mrad")
        lines += [f"    {'runaway: ' if runaway else ''}{text}" for _, text, runaway in found]
    return lines


def runaway(result) -> bool:
    """Whether a variant ran away before its answer (the run's exit status is then 3; one that ran away only
    after its life keeps it, and the run exits 0 with a note)."""
    return runaway_before_answer(result)
