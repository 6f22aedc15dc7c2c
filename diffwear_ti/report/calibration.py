"""What a calibration writes: calibration.csv (the estimates, their uncertainty and correlation, the fit's
quality), calibration_profiles.csv (per measured profile: the span fitted, its coverage of the wear section, the
residual and the profile's own scatter), calibration.toml (the config at the fitted values, the measured welds its
variants) and calibration.png/.pdf (measured against fitted profiles per weld and MGT, and the residuals)."""

from __future__ import annotations

import math
from pathlib import Path

from ..answers.assess import weld_variant
from ..answers.calibrate import CALIBRATION_COLUMNS, PROFILE_COLUMNS, correlation_column, in_section, profile_misfit
from ..answers.measurements import detrended
from ..config.data import assign_key
from ..config.study_config import Config, toml_text
from ..core.atomic import atomic_write_text, csv_writer
from .figure_base import save_figure, subplots


def number(value, digits=6):
    return "inf" if math.isinf(value) else "nan" if math.isnan(value) else f"{value:.{digits}g}"


def write_calibration_csv(path, fit, parameters):
    """One row per parameter: its estimate, standard error and 95 % interval (empty where the profiles do not
    identify it), bounds, prior, whether the profiles identify it, the bound it ended at ('lower', 'upper' or
    'no'), its correlation with each parameter, and the fit's residual rms (um), points and iterations."""
    keys = [p.key for p in parameters]
    with csv_writer(path) as w:
        w.writerow(list(CALIBRATION_COLUMNS) + [correlation_column(k) for k in keys])
        for k, (p, e) in enumerate(zip(parameters, fit.estimates)):
            prior = f"lognormal(median {p.prior_median:g}, sigma_log {p.prior_sigma_log:g})" if p.has_prior else "none"
            spread = (
                [number(e.standard_error), number(e.lower_95, 9), number(e.upper_95, 9)]
                if e.identifiable
                else ["", "", ""]
            )
            w.writerow(
                [
                    p.key,
                    number(e.value, 9),
                    *spread,
                    f"{p.lower:g}",
                    f"{p.upper:g}",
                    prior,
                    "yes" if e.identifiable else "no",
                    e.at_bound or "no",
                    e.note,
                    f"{1e6 * fit.residual_rms_m:.4g}",
                    fit.points,
                    fit.welds,
                    fit.profiles,
                    fit.iterations,
                    "yes" if fit.converged else "no",
                ]
                + [number(fit.correlation[k, j], 6) for j in range(len(keys))]
            )
    return Path(path)


def write_profiles_csv(path, fits):
    """calibration_profiles.csv: one row per measured profile (answers.calibrate.PROFILE_COLUMNS), positions mm
    from the weld centre, heights um."""
    with csv_writer(path) as w:
        w.writerow(PROFILE_COLUMNS)
        for f in fits:
            w.writerow(
                [
                    f.weld,
                    f"{f.mgt:g}",
                    Path(f.path).name,
                    f"{1e3 * f.from_m:.6g}",
                    f"{1e3 * f.to_m:.6g}",
                    f.points,
                    f"{f.coverage:.4g}",
                    f"{1e6 * f.measured_rms_m:.4g}",
                    f"{1e6 * f.model_rms_m:.4g}",
                    f"{1e6 * f.residual_rms_m:.4g}",
                    f"{1e6 * f.scatter_m:.4g}",
                ]
            )
    return Path(path)


def write_calibration_toml(path, data, welds, parameters, fit):
    """The config at the fitted values with the measured welds as its variants (their traverse and starting
    profile), ready for ``diffwear run``; without the variants, for ``assess`` and ``envelope``. Its head names
    every value that is a bound the fit ended at, or that the profiles did not identify: those are no fitted
    values."""
    out = {k: v for k, v in data.items() if k not in ("variant", "case", "sweep", "calibrate")}
    out["variant"] = [weld_variant(w) for w in welds]
    for p, e in zip(parameters, fit.estimates):
        assign_key(out, p.key, float(e.value))
    text = toml_text(Config.from_dict(out).to_dict())
    head = ["# written by diffwear calibrate: the fitted values (calibration.csv) and the measured welds"]
    for e in fit.estimates:
        if e.at_bound:
            head.append(f"# {e.key} = {e.value:g} is its {e.at_bound} bound, not a fitted value: the fit ended there")
        if not e.identifiable:
            head.append(f"# {e.key} = {e.value:g} is not identified by the profiles ({e.note}): no fitted value")
    if len(head) > 1:
        head.append(
            "# so the values above are not a calibration of those keys: widen the bounds, fix the keys, or measure more"
        )
    atomic_write_text(path, "\n".join(head) + "\n" + text)
    return Path(path)


def plot_calibration(out_dir, result, welds):
    """calibration.png/.pdf: per weld, the measured profiles (dots) with the fitted model drawn over them
    (lines), each less its line, at every measured MGT, and below them the residuals (dots, um)."""
    from matplotlib import cm, colors

    fig, axes = subplots(2, len(welds), figsize=(5.2 * len(welds), 6.4), squeeze=False, sharex="col")
    norm = colors.Normalize(vmin=0.0, vmax=max(p.mgt for w in welds for p in w.profiles))
    for v, weld in enumerate(welds):
        top, bottom = axes[0][v], axes[1][v]
        for profile in weld.profiles:
            colour = cm.viridis(norm(profile.mgt))
            keep = in_section(profile, result.config)
            x = profile.x_from_weld_m[keep]
            measured = detrended(x, profile.height_m[keep])
            misfit = profile_misfit(result, v, profile)
            top.plot(
                1e3 * x,
                1e3 * measured,
                ".",
                ms=2,
                color=colour,
                alpha=0.6,
                zorder=1,
                label=f"measured, {profile.mgt:g} MGT",
            )
            top.plot(1e3 * x, 1e3 * (measured - misfit), "-", lw=1.2, color="black", zorder=3)
            top.plot(1e3 * x, 1e3 * (measured - misfit), "-", lw=0.6, color=colour, zorder=4)
            bottom.plot(1e3 * x, 1e6 * misfit, ".", ms=2, color=colour)
        top.plot([], [], "k-", lw=1.2, label="fitted model")
        bottom.axhline(0.0, color="black", lw=0.6)
        top.set(title=weld.name, ylabel="Height, less its line (mm)")
        bottom.set(xlabel="Distance from weld centre (mm)", ylabel="Measured minus fitted (µm)")
        top.legend(fontsize=7)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    return save_figure(fig, out_dir, "calibration")


SCATTER_WARNING = 3.0
"""A residual beyond this many times the profiles' own scatter is named: the model misses what they show."""


def summary_lines(fit, parameters, profile_fits=()):
    """The terminal's lines of a calibration: the fit, each estimate (or why it is none, or the bound it ended
    at), the pairs correlated beyond 0.9, and the residual against the profiles' own scatter."""
    lines = [
        f"  calibrate: {fit.welds} weld(s), {fit.profiles} profile(s), {fit.points} points; residual "
        f"{1e6 * fit.residual_rms_m:.3g} µm rms; {fit.iterations} iteration(s)"
        + ("" if fit.converged else " (not converged: see calibrate.max_iterations)")
    ]
    scatter = [f.scatter_m for f in profile_fits if math.isfinite(f.scatter_m)]
    if scatter:
        own = math.sqrt(sum(v * v for v in scatter) / len(scatter))
        lines.append(
            f"  the profiles' own point-to-point scatter: {1e6 * own:.3g} µm rms"
            + (
                f"; the residual is {fit.residual_rms_m / max(own, 1e-300):.3g}x it: the model misses what the "
                f"profiles show (calibration.png, calibration_profiles.csv)"
                if fit.residual_rms_m > SCATTER_WARNING * own > 0
                else ""
            )
        )
    short = [f for f in profile_fits if f.coverage < 0.999]
    if short:
        lines.append(
            f"  {len(short)} profile(s) shorter than the wear section, fitted over the span they cover "
            f"(coverage {min(f.coverage for f in short):.0%} at least; calibration_profiles.csv)"
        )
    for p, e in zip(parameters, fit.estimates):
        if e.identifiable:
            lines.append(
                f"  {p.key} = {e.value:.5g} +- {e.standard_error:.2g} (95 %: {e.lower_95:.5g} to "
                f"{e.upper_95:.5g})" + (f"; {e.note}" if e.note else "")
            )
        else:
            lines.append(f"  {p.key}: NOT IDENTIFIED ({e.note}); the fit's value {e.value:.5g} is no estimate")
        if e.at_bound:
            lines.append(
                f"  {p.key} ENDED AT ITS {e.at_bound.upper()} BOUND ({e.value:.5g}): the value is the bound, "
                f"not a fitted value"
            )
    keys = [p.key for p in parameters]
    for i in range(len(keys)):
        for j in range(i + 1, len(keys)):
            if abs(fit.correlation[i, j]) > 0.9:
                lines.append(
                    f"  {keys[i]} and {keys[j]} are correlated ({fit.correlation[i, j]:+.2f}): the "
                    f"profiles fix a combination of them better than either"
                )
    return lines
