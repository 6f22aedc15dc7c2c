"""The single wheel against the bogie, from the outputs of studies/bogie.toml (and, optionally, of the two envelope
studies beside it): per swept point, the final flatness and gradient, the bogie's relative difference, the largest
difference between the two profiles (each less its mean wear) and where it is, and the MGT at which each metric first
crosses its limit; then the envelopes' lambda_max per Delta.

    diffwear run studies/bogie.toml --out out/bogie
    diffwear envelope studies/bogie_envelope_single_wheel.toml --out out/bogie_envelope_single_wheel
    diffwear envelope studies/bogie_envelope.toml --out out/bogie_envelope
    python studies/bogie_compare.py out/bogie --envelopes out/bogie_envelope_single_wheel out/bogie_envelope
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from diffwear_ti.answers.envelope import read_envelope_csv
from diffwear_ti.results.result import StudyResult

METRICS = {"flatness_mm": "vertical_deviation_mm", "gradient_mrad": "max_gradient_mrad"}
LIMITS = {"flatness_mm": "flatness_limit_mm", "gradient_mrad": "gradient_limit_mrad"}


def axle_count(config):
    counts = {v.axles for v in config.vehicles}
    return counts.pop() if len(counts) == 1 else max(counts)


def crossing_mgt(mgt, values, limit):
    """The MGT at which ``values`` first exceeds ``limit``, linear between the recorded steps (nan: never)."""
    over = np.nonzero(values > limit)[0]
    if over.size == 0:
        return float("nan")
    i = over[0]
    if i == 0:
        return float(mgt[0])
    return float(mgt[i - 1] + (limit - values[i - 1]) / (values[i] - values[i - 1]) * (mgt[i] - mgt[i - 1]))


def swept_point(result, v):
    return tuple((key, values[v]) for key, values in result.swept.items() if key != "case")


def pairs(result):
    """(swept point, single-wheel variant index, bogie variant index) for every point both ran."""
    singles, bogies = {}, {}
    for v, config in enumerate(result.variant_configs):
        (singles if axle_count(config) == 1 else bogies)[swept_point(result, v)] = v
    return [(point, singles[point], bogies[point]) for point in singles if point in bogies]


def limits_from_exceedance(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return {int(row["variant_id"]): {k: float(row[c]) for k, c in LIMITS.items()} for row in csv.DictReader(fh)}


def label(point):
    names = {"variant.variation_length_m": ("lambda", 1e3, "mm"), "variant.magnitude_hv": ("Delta", 1.0, "HV")}
    names["track.pad_stiffness_n_m"] = ("pads", 1e-6, "MN/m")
    parts = []
    for key, value in point:
        name, scale, unit = names.get(key, (key, 1.0, ""))
        parts.append(f"{name} {float(value) * scale:g} {unit}".strip())
    return ", ".join(parts)


def relative(single, bogie):
    return float("nan") if single == 0 or np.isnan(single) else 100.0 * (bogie - single) / single


def window_ptp_m(result, profile_m, window_mm):
    """Peak to peak of a profile over ``window_mm`` (from, to; mm from the weld centre): its waves there."""
    x_mm = 1e3 * result.from_weld_m(result.x_m)
    inside = (x_mm >= window_mm[0]) & (x_mm <= window_mm[1])
    return float(np.ptp(profile_m[inside]))


def print_row(cells):
    """One row of a Markdown table."""
    print("| " + " | ".join(cells) + " |")


def study_table(result, out_dir, windows_mm, at_mgt=None):
    """The table after the whole traffic, or at the recorded step nearest ``at_mgt``."""
    step = -1 if at_mgt is None else int(np.argmin(np.abs(result.mgt - at_mgt)))
    limits = limits_from_exceedance(Path(out_dir) / "exceedance.csv")
    print(f"{out_dir}: values after {result.mgt[step]:g} MGT and the MGT each limit is first crossed at")
    print("(interpolated between steps; - never), single wheel | bogie | bogie against single (%)")
    header = ["point"]
    for name in METRICS:
        header += [f"{name} single", f"{name} bogie", "diff %"]
    header += ["largest profile difference, um", "% of single's deviation", "at x from weld, mm"]
    for a, b in windows_mm:
        header += [f"peak to peak at {a:g} to {b:g} mm single, um", "bogie, um", "diff %"]
    for name in METRICS:
        header += [f"MGT over {name} single", "bogie"]
    print_row(header)
    print_row(["---"] * len(header))
    for point, s, b in pairs(result):
        row = [label(point)]
        for metric in METRICS.values():
            a, c = result.metrics[metric][step, s], result.metrics[metric][step, b]
            row += [f"{a:.4f}", f"{c:.4f}", f"{relative(a, c):+.2f}"]
        single, bogie = (result.profiles_m[step, v] - np.mean(result.profiles_m[step, v]) for v in (s, b))
        at = int(np.argmax(np.abs(bogie - single)))
        difference_m = abs(bogie[at] - single[at])
        x_mm = 1e3 * result.from_weld_m(result.x_m[at])
        row += [f"{1e6 * difference_m:.2f}", f"{100.0 * difference_m / np.max(np.abs(single)):.1f}", f"{x_mm:.0f}"]
        for window_mm in windows_mm:
            waves = [window_ptp_m(result, profile, window_mm) for profile in (single, bogie)]
            row += [f"{1e6 * waves[0]:.2f}", f"{1e6 * waves[1]:.2f}", f"{relative(*waves):+.0f}"]
        for name, metric in METRICS.items():
            for v in (s, b):
                t = crossing_mgt(result.mgt, result.metrics[metric][:, v], limits[v][name])
                row.append("-" if np.isnan(t) else f"{t:.2f}")
        print_row(row)


def envelope_table(out_dirs):
    print()
    print("envelope: lambda_max (mm) per Delta (HV)" + "".join(f" | {d}" for d in out_dirs))
    tables = [read_envelope_csv(Path(d) / "envelope.csv") for d in out_dirs]
    for statistic in tables[0]:
        for i, row in enumerate(tables[0][statistic]):
            cells = []
            for table in tables:
                other = table[statistic][i]
                text = (
                    f"{1e3 * other.max_length_m:.1f}" if other.monotone else f"not monotone {other.passing_intervals_m}"
                )
                cells.append(text)
            print(f"{statistic}: Delta {row.magnitude_hv:g} | " + " | ".join(cells))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study_out", help="output folder of diffwear run studies/bogie.toml")
    parser.add_argument("--envelopes", nargs="*", default=[], help="output folders of diffwear envelope")
    parser.add_argument(
        "--window-mm",
        nargs=2,
        type=float,
        action="append",
        metavar=("FROM", "TO"),
        help="a stretch (mm from the weld centre) whose waves are compared; repeatable (default: -500 to -200, "
        "away from the weld, and 120 to 300, after it beyond the repair)",
    )
    parser.add_argument(
        "--at-mgt", nargs="*", type=float, default=[], help="also the tables at these MGT (the nearest recorded step)"
    )
    args = parser.parse_args(argv)
    result = StudyResult.load(Path(args.study_out) / "result.npz")
    windows_mm = args.window_mm or [(-500.0, -200.0), (120.0, 300.0)]
    for at_mgt in args.at_mgt:
        study_table(result, args.study_out, windows_mm, at_mgt)
        print()
    study_table(result, args.study_out, windows_mm)
    if args.envelopes:
        envelope_table(args.envelopes)


if __name__ == "__main__":
    main()
