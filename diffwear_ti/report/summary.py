"""What a finished run says on the terminal: first the variants that ran away from the model's validity and
were stopped (loss of contact, two-point contact, growth faster than a bound: results.status), then per variant
its final state and its findings (those, surface plastic flow, the shakedown limit passed). A run with a
runaway exits 3 unless ``--allow-runaway``."""

import numpy as np

from ..results.limits import result_limits
from ..results.status import any_runaway, runaway_text, runaways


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
    checks = (("loss_of_contact", "loss of contact", None, True),
              ("two_point_contact", "two-point contact", None, True),
              ("surface_plastic_flow", "surface plastic flow", "surface_plastic_flow", False),
              ("above_shakedown", "above the shakedown limit", "above_shakedown", False))
    for key, text, where, runaway in checks:
        for v, first in enumerate(_first(result, d[key])):
            if first is None:
                continue
            detail = ""
            if where:
                k = int(np.argmax(d[f"{where}_ratio"][:, v]))
                detail = (f", p0 up to {d[f'{where}_ratio'][k, v]:.2f} x the limit at "
                          f"{1e3 * d[f'{where}_x_m'][k, v]:.0f} mm")
            out[v].append((key, f"{text} from {first:g} MGT{detail}", runaway))
    growth = np.diff(m["vertical_deviation_mm"], axis=0) / np.maximum(np.diff(result.mgt)[:, None], 1e-12)
    for v, cfg in enumerate(result.variant_configs):
        bound = cfg.study.max_growth_mm_per_mgt
        fast = np.flatnonzero(growth[:, v] > bound)
        if fast.size:
            out[v].append(("growth", f"the deviation grows faster than {bound:g} mm/MGT from "
                                     f"{result.mgt[fast[0] + 1]:g} MGT ({growth[fast[0], v]:.3g} mm/MGT)", True))
    return out


def summary_lines(result):
    """The terminal summary: the runaways first, then one line per variant and one indented line per finding."""
    stopped = runaways(result)
    lines = [f"  RUNAWAY {name}: {r[0]} at {r[1]:g} MGT; stopped there: outside the model's validity, its "
             f"numbers from then on are not a result"
             for name, r in zip(result.variant_names, stopped) if r is not None]
    for v, (name, found, lim) in enumerate(zip(result.variant_names, findings(result), result_limits(result))):
        dev = result.metrics["vertical_deviation_mm"][-1, v]
        grad = result.metrics["max_gradient_mrad"][-1, v]
        flags = [] if dev <= lim.flatness_mm else [f"over {lim.flatness_mm:g} mm"]
        flags += [] if grad <= lim.gradient_mrad else [f"over {lim.gradient_mrad:.3g} mrad"]
        when = (f"after {result.mgt[-1]:g} MGT" if stopped[v] is None
                else f"when stopped at {stopped[v][1]:g} MGT ({runaway_text(stopped[v])})")
        lines.append(f"  {name}: {dev:.4f} mm, {grad:.3f} mrad {when}" + (f" ({', '.join(flags)})" if flags else ""))
        lines += [f"    {'runaway: ' if runaway else ''}{text}" for _, text, runaway in found]
    return lines


def runaway(result) -> bool:
    """Whether a variant ran away and was stopped (the run's exit status is then 3)."""
    return any_runaway(result)
