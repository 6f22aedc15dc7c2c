"""What ``diffwear envelope`` writes: envelope.csv (per statistic and Delta, the longest lambda within every
limit, the limit just beyond it, or the passing intervals where the pattern is not monotone) and the terminal's
lines of it, and envelope.png (the search is answers.envelope)."""

from __future__ import annotations

import csv
import math

import numpy as np

from ..config.envelope import Envelope
from ..core.atomic import csv_writer
from ..core.errors import ParameterError
from .figure_base import save_figure, subplots

ENVELOPE_COLUMNS = (
    "magnitude_hv",
    "max_variation_length_mm",
    "limiting_metric",
    "mgt_at_limit_just_beyond",
    "statistic",
    "monotone",
    "passing_intervals_mm",
    "service_life_mgt",
    "length_tolerance_mm",
    "flatness_limit_mm",
    "gradient_limit_mrad",
    "ramp_limit_mrad",
)


def tolerance_decimals(env: Envelope) -> int:
    """Decimals of a length in mm that the search's tolerance resolves (1 mm: none, 0.5 mm: one)."""
    return max(0, math.ceil(-math.log10(1e3 * env.length_tolerance_m) - 1e-9))


TERMS_COLUMNS = ("service_life_mgt", "flatness_limit_mm", "gradient_limit_mrad", "ramp_limit_mrad")
"""The columns of envelope.csv that say what it was found for: an assessment placed on it must run the same."""


def terms_cells(service_life_mgt, limits) -> dict:
    """envelope.csv's TERMS_COLUMNS cells of a service life (MGT) and the limits (an AcceptanceLimits)."""
    return {
        "service_life_mgt": f"{service_life_mgt:g}",
        "flatness_limit_mm": f"{limits.flatness_mm:g}",
        "gradient_limit_mrad": f"{limits.gradient_mrad:.4g}",
        "ramp_limit_mrad": f"{limits.ramp_change_mrad:g}" if limits.ramp_change_mrad > 0 else "not applied",
    }


def read_envelope_terms(path) -> dict:
    """What an envelope.csv was found for: the cells of its TERMS_COLUMNS (every row holds the same); refused naming
    the file where a column is missing or the rows differ."""
    with open(path, newline="", encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    if not table or not set(TERMS_COLUMNS) <= set(table[0]):
        reason = f"needs the columns {', '.join(TERMS_COLUMNS)} (what it was found for)"
        raise ParameterError("--envelope", reason, str(path))
    terms = [{c: row[c] for c in TERMS_COLUMNS} for row in table]
    if any(t != terms[0] for t in terms):
        raise ParameterError("--envelope", "its rows differ in the service life or the limits", str(path))
    return terms[0]


def envelope_rows(lines, env: Envelope, limits):
    """The rows of envelope.csv (dicts of ENVELOPE_COLUMNS), by statistic then Delta: lengths in mm to the
    search's tolerance, and the limits every candidate was judged against (``limits``, an AcceptanceLimits)."""
    mm = lambda length_m: f"{1e3 * length_m:.{tolerance_decimals(env)}f}"
    rows = []
    for (magnitude, stat), line in sorted(lines.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        beyond = line.just_beyond
        longest = line.max_length_m
        intervals = line.passing_intervals_m(env)
        rows.append(
            {
                "magnitude_hv": f"{magnitude:g}",
                "max_variation_length_mm": "" if math.isnan(longest) else mm(longest),
                "limiting_metric": (
                    beyond.limiting
                    if beyond
                    else ("none in the range" if line.monotone and all(line.scan_passes) else "")
                ),
                "mgt_at_limit_just_beyond": f"{beyond.first_mgt:.6g}" if beyond else "",
                "statistic": stat,
                "monotone": "yes" if line.monotone else "no",
                "passing_intervals_mm": "; ".join(f"{mm(a)}-{mm(b)}" for a, b in intervals) or "none",
                "length_tolerance_mm": f"{1e3 * env.length_tolerance_m:g}",
                **terms_cells(env.service_life_mgt, limits),
            }
        )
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
            what = (
                f"no lambda in the range passes ({row['limiting_metric']} after {row['mgt_at_limit_just_beyond']} MGT)"
            )
        else:
            what = f"not monotone in lambda: passing intervals {row['passing_intervals_mm']} mm"
        out.append(f"  Delta = {row['magnitude_hv']} HV, {row['statistic']}: {what}")
    return out


def plot_envelope(lines, env, stats, out_dir):
    """envelope.png/.pdf: per statistic, the utilisation at the end of the service life (the largest metric over
    its limit, 1 = at the limit) over lambda x Delta from the scan, the envelope (the longest passing lambda per
    Delta) on it, and the accepted region shaded; the passing intervals where lambda is not monotone."""
    magnitudes = np.array(sorted(env.magnitudes_hv))
    lengths_mm = 1e3 * env.scan_lengths_m
    fig, axes = subplots(1, len(stats), figsize=(6.4 * len(stats), 4.6), squeeze=False)
    for ax, stat in zip(axes[0], stats):
        util = np.array([[v.utilisation for v in lines[(d, stat)].scan_verdicts] for d in magnitudes])
        if len(magnitudes) > 1:
            X, Y = np.meshgrid(lengths_mm, magnitudes)
            filled = ax.contourf(X, Y, util, levels=12, cmap="magma_r")
            fig.colorbar(filled, ax=ax, label="utilisation at end of life (metric / limit)")
            if np.nanmin(util) < 1.0 < np.nanmax(util):
                ax.contour(X, Y, util, levels=[1.0], colors="tab:blue", linewidths=1.0, linestyles="--")
                ax.plot([], [], "--", color="tab:blue", lw=1.0, label="utilisation 1 between the scan's points")
            ax.scatter(X, Y, s=6, color="k")
            ax.set_ylabel("hardness variation Delta (HV)")
        else:
            ax.plot(lengths_mm, util[0], "k.-")
            ax.axhline(1.0, color="tab:blue", ls="--")
            ax.set_ylabel(f"utilisation at Delta = {magnitudes[0]:g} HV")
        half = 0.5 * (np.min(np.diff(magnitudes)) if len(magnitudes) > 1 else 1.0)
        boundary = []
        for d in magnitudes:
            line = lines[(d, stat)]
            for a, b in line.passing_intervals_m(env):
                y = (d - 0.4 * half, d + 0.4 * half) if len(magnitudes) > 1 else ax.get_ylim()
                ax.fill_betweenx(y, 1e3 * a, 1e3 * b, color="tab:green", alpha=0.35, lw=0)
            if not np.isnan(line.max_length_m):
                boundary.append((1e3 * line.max_length_m, d))
        if boundary:
            bx, by = zip(*boundary)
            ax.plot(bx, by, "o:", color="tab:green", lw=1.2, ms=7, label="envelope: longest lambda within every limit")
        if len(magnitudes) > 1:
            ax.set_ylim(magnitudes[0] - half, magnitudes[-1] + half)
        ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel("variation length lambda (mm)")
        ax.set_title(f"{stat}: within the limits for {env.service_life_mgt:g} MGT (shaded)", fontsize=9)
        ax.grid(alpha=0.3)
    return save_figure(fig, out_dir, "envelope")
