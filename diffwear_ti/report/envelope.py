"""What ``diffwear envelope`` writes: envelope.csv (per statistic and Delta, the longest lambda within every
limit, the limit just beyond it, or the passing intervals where the pattern is not monotone) and the terminal's
lines of it (the search is answers.envelope; its figure report.figures.plot_envelope)."""

from __future__ import annotations

import math

from ..config.envelope import Envelope
from ..core.atomic import csv_writer

ENVELOPE_COLUMNS = ("magnitude_hv", "max_variation_length_mm", "limiting_metric", "mgt_at_limit_just_beyond",
                    "statistic", "monotone", "passing_intervals_mm", "service_life_mgt", "length_tolerance_mm",
                    "flatness_limit_mm", "gradient_limit_mrad", "ramp_limit_mrad")


def tolerance_decimals(env: Envelope) -> int:
    """Decimals of a length in mm that the search's tolerance resolves (1 mm: none, 0.5 mm: one)."""
    return max(0, math.ceil(-math.log10(1e3 * env.length_tolerance_m) - 1e-9))


def envelope_rows(lines, env: Envelope, limits):
    """The rows of envelope.csv (dicts of ENVELOPE_COLUMNS), by statistic then Delta: lengths in mm to the
    search's tolerance, and the limits every candidate was judged against (``limits``, an AcceptanceLimits)."""
    mm = lambda length_m: f"{1e3 * length_m:.{tolerance_decimals(env)}f}"
    rows = []
    for (magnitude, stat), line in sorted(lines.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        beyond = line.just_beyond
        longest = line.max_length_m
        intervals = line.passing_intervals_m(env)
        rows.append({
            "magnitude_hv": f"{magnitude:g}",
            "max_variation_length_mm": "" if math.isnan(longest) else mm(longest),
            "limiting_metric": (beyond.limiting if beyond else ("none in the range" if line.monotone and all(
                line.scan_passes) else "")),
            "mgt_at_limit_just_beyond": f"{beyond.first_mgt:.6g}" if beyond else "",
            "statistic": stat, "monotone": "yes" if line.monotone else "no",
            "passing_intervals_mm": "; ".join(f"{mm(a)}-{mm(b)}" for a, b in intervals) or "none",
            "service_life_mgt": f"{env.service_life_mgt:g}", "length_tolerance_mm": f"{1e3 * env.length_tolerance_m:g}",
            "flatness_limit_mm": f"{limits.flatness_mm:g}", "gradient_limit_mrad": f"{limits.gradient_mrad:.4g}",
            "ramp_limit_mrad": f"{limits.ramp_change_mrad:g}" if limits.ramp_change_mrad > 0 else "not applied"})
    return rows


def write_envelope_csv(lines, env, limits, path):
    with csv_writer(path) as w:
        w.writerow(ENVELOPE_COLUMNS)
        for row in envelope_rows(lines, env, limits):
            w.writerow([row[c] for c in ENVELOPE_COLUMNS])
    return path


def summary_lines(lines, env, limits):
    out = []
    for row in envelope_rows(lines, env, limits):
        if row["max_variation_length_mm"]:
            what = f"lambda <= {row['max_variation_length_mm']} mm"
            if row["mgt_at_limit_just_beyond"]:
                what += f" (beyond: {row['limiting_metric']} after {row['mgt_at_limit_just_beyond']} MGT)"
            else:
                what += " (the whole range passes)"
        elif row["monotone"] == "yes":
            what = (f"no lambda in the range passes ({row['limiting_metric']} after "
                    f"{row['mgt_at_limit_just_beyond']} MGT)")
        else:
            what = f"not monotone in lambda: passing intervals {row['passing_intervals_mm']} mm"
        out.append(f"  Delta = {row['magnitude_hv']} HV, {row['statistic']}: {what}")
    return out
