"""Convergence of the weld study in the dynamics' time step: the paper's 20-case weld study
(studies/bench_weld_study.py, lambda 10-70 mm x Delta 60-140 HV, Hertz contact, 50 MGT) run at half, once and twice
``numerics.time_step_s``, in one process (the values change, the kernels do not).

    python studies/time_step_convergence.py [--mgt 50] [--time-step 2e-5] [--threads N]

Prints, per variation length lambda, the largest relative difference over the magnitudes Delta of the final
maximum vertical deviation and maximum gradient from the half step's, at the step and at twice it, and the
observed order p of the gradient's convergence, log2((g(2h) - g(h)) / (g(h) - g(h/2))) (Richardson), where the
differences are large enough to read one. The last line reads ``time_step_s=<h> worst_gradient_pct=<at h>
worst_gradient_pct_twice=<at 2h> order=<p>`` (the worst over every variant; p the median over the variants).
"""

import argparse
import dataclasses
import math
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
sys.path.insert(0, str(Path(__file__).resolve().parent))

READABLE_DIFFERENCE = 1e-4
"""The smallest relative difference from the half step's that an observed order is read from (below it the
differences are rounding)."""


def observed_order(coarse, middle, fine):
    """Richardson's observed order of a value computed at steps 2h, h and h/2, or None where the differences are too
    small to read or do not shrink in one direction."""
    upper, lower = coarse - middle, middle - fine
    if abs(lower) < READABLE_DIFFERENCE * abs(fine) or upper * lower <= 0:
        return None
    return math.log2(upper / lower)


def relative_pct(value, reference):
    return 100.0 * (value / reference - 1.0)


def final_metrics(config, time_step_s):
    from diffwear_ti.study.run import run_study

    numerics = dataclasses.replace(config.numerics, time_step_s=time_step_s)
    start = time.perf_counter()
    result = run_study(config.replace(numerics=numerics))
    wall = time.perf_counter() - start
    return result.metrics["vertical_deviation_mm"][-1], result.metrics["max_gradient_mrad"][-1], wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mgt", type=float, default=50.0)
    parser.add_argument("--time-step", type=float, default=None, help="h, s (default: numerics.time_step_s)")
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    from bench_weld_study import DELTAS_HV, LAMBDAS_M, weld_variants

    from diffwear_ti import Study, preset
    from diffwear_ti.engine.backend import init_taichi

    init_taichi("cpu", threads=args.threads)
    config = preset().replace(variants=weld_variants(), study=Study(total_mgt=args.mgt))
    h = args.time_step or config.numerics.time_step_s
    runs = {step: final_metrics(config, step) for step in (0.5 * h, h, 2.0 * h)}
    (dev_fine, grad_fine, _), (dev_h, grad_h, _), (dev_2h, grad_2h, _) = (runs[s] for s in (0.5 * h, h, 2.0 * h))
    print(f"time steps {0.5 * h:g}, {h:g}, {2 * h:g} s: walls " + ", ".join(f"{runs[s][2]:.1f}" for s in runs) + " s")
    print("lambda  deviation at h, 2h (max over Delta, % of h/2's)  gradient at h, 2h  gradient's order")
    per_delta = len(DELTAS_HV)
    orders = []
    for k, lam in enumerate(LAMBDAS_M):
        rows = slice(k * per_delta, (k + 1) * per_delta)
        dev = [max(relative_pct(d[rows], dev_fine[rows]), key=abs) for d in (dev_h, dev_2h)]
        grad = [max(relative_pct(g[rows], grad_fine[rows]), key=abs) for g in (grad_h, grad_2h)]
        found = [observed_order(c, m, f) for c, m, f in zip(grad_2h[rows], grad_h[rows], grad_fine[rows])]
        found = [p for p in found if p is not None]
        orders += found
        order = f"{statistics.median(found):.2f}" if found else "-"
        print(
            f"{lam * 1e3:4.0f} mm  {dev[0]:+7.2f} {dev[1]:+7.2f}                               "
            f"{grad[0]:+7.2f} {grad[1]:+7.2f}   {order}"
        )
    worst_h = max(relative_pct(grad_h, grad_fine), key=abs)
    worst_2h = max(relative_pct(grad_2h, grad_fine), key=abs)
    order = f"{statistics.median(orders):.2f}" if orders else "nan"
    print(f"time_step_s={h:g} worst_gradient_pct={worst_h:+.2f} worst_gradient_pct_twice={worst_2h:+.2f} order={order}")


if __name__ == "__main__":
    main()
