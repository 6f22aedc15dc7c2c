"""Synthetic measurements: what a survey of welds would measure if the model held at known parameters.

Each weld (its hardness traverse and, optionally, its profile at 0 MGT) is run by the engine at the true
parameter values; its profile at each survey MGT is sampled at the survey's positions and given Gaussian
measurement noise, and written in the measurements' format (``NAME_mgt_<T>.csv``: position mm from the weld
centre, height mm). They prove a calibration (it must find the truth within its interval), and they tell an
engineer before a survey whether its tonnages and spacing would identify the parameters at all.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.atomic import atomic_write_text
from .calibrate import calibration_base, model_heights, run_requests
from .measurements import MeasuredProfile, MeasuredWeld, read_profile


def survey_positions_m(config, spacing_m):
    """Positions from the weld centre over the whole wear section, every ``spacing_m``."""
    start = -config.section.weld_position_m
    n = round(config.section.length_m / spacing_m)
    return start + spacing_m * np.arange(n + 1)


def write_profile(path, x_m, height_m, header):
    lines = [f"# {header}", "position_mm,height_mm"] + [f"{1e3 * x:.6g},{1e3 * z:.9g}" for x, z in zip(x_m, height_m)]
    atomic_write_text(path, "\n".join(lines) + "\n")


def synthetic_measurements(data, welds, truth, mgts, noise_m, seed, folder, spacing_m=1e-3):
    """Write each weld's profile at each MGT of ``mgts`` (the engine at ``truth``, {key: value}, plus Gaussian
    noise of standard deviation ``noise_m``, seeded) into ``folder``; the welds (:class:`MeasuredWeld` with no
    profiles yet) come back with their profiles (the written heights, as a calibration reads them)."""
    folder = Path(folder)
    rng = np.random.default_rng(seed)
    base = calibration_base(data, welds, total_mgt=max(mgts))
    result = run_requests(base, welds, [dict(truth)])
    x = survey_positions_m(result.config, spacing_m)
    out = []
    for v, weld in enumerate(welds):
        measured = []
        for mgt in mgts:
            probe = MeasuredProfile(mgt, Path(), x, np.zeros_like(x))
            heights = model_heights(result, v, probe) + rng.normal(0.0, noise_m, x.size)
            path = folder / f"{weld.name}_mgt_{mgt:g}.csv"
            truth_text = ", ".join(f"{k} = {val:g}" for k, val in truth.items())
            write_profile(
                path,
                x,
                heights,
                f"synthetic: the engine at {truth_text}, {mgt:g} MGT, noise {1e6 * noise_m:g} um (seed {seed})",
            )
            measured.append(read_profile(path, mgt))
        out.append(MeasuredWeld(weld.name, weld.hardness_csv, weld.geometry_csv, tuple(measured)))
    return out
