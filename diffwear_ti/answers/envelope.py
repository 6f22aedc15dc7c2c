"""The acceptance envelope: per hardness magnitude Delta, the longest variation length lambda over which a
weld repair's hardness may vary and the rail stay within every limit through its service life.

The search, per Delta (and, with Monte Carlo traffic, per statistic: the mean and the 95th percentile over
the realisations):

1. a scan: ``scan_points`` lambda values evenly over the range, every (Delta, lambda) one variant of one
   study, run through the whole service life (it gives the contour map, and the pass/fail pattern);
2. the pattern is read: *monotone* when the lambdas that pass are all shorter than those that fail (the
   paper's conclusion, "limit the length over which the hardness varies"); every change between pass and
   fail is a bracket;
3. bisection: each round puts the midpoint of every bracket wider than ``length_tolerance_m``, of every
   Delta and statistic, into one study (one kernel launch per wear step), and stops a candidate's wear as
   soon as it has broken a limit for every statistic it serves (its verdict is then known).

Where the pattern is not monotone the envelope has no single lambda: the passing intervals are reported
(each end bisected to the tolerance). The monotonicity is checked on the scan's grid: a failing interval
narrower than the scan's spacing can go unseen.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..config.envelope import Envelope
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..results.limits import CRACK_LIMIT, acceptance_limits, first_mgt_over
from ..results.rcf import CRACK_INITIATED, damage_index_max
from ..runs.variant_checks import repair_misfit
from ..study.traffic import sampled_traffic

STATISTICS_DETERMINISTIC = ("value",)
STATISTICS_MONTE_CARLO = ("mean", "p95")


# ---------------------------------------------------------------- the candidates of a round


@dataclass
class Verdict:
    """One candidate (Delta, lambda) for one statistic: whether it passed, and if not which limit it broke
    first and after how many MGT; its utilisation (the largest metric over its limit) at the end."""

    passes: bool
    limiting: str
    first_mgt: float
    utilisation: float


def realisations(env: Envelope, draws=()) -> int:
    """Realisations per candidate: ``envelope.realisations``, or with a calibration's parameter draws and one
    realisation asked for, one per draw."""
    return len(draws) if draws and env.realisations == 1 else env.realisations


def statistics_of(config: Config, env: Envelope, draws=()):
    """The statistics an envelope is found for: the value, or over realisations (drawn traffic, or a
    calibration's parameter draws) the mean and the 95th percentile."""
    if realisations(env, draws) > 1:
        if not sampled_traffic(config.traffic) and not draws:
            raise ParameterError(
                "envelope.realisations",
                "Monte Carlo realisations need drawn traffic ([traffic] "
                "samples_per_vehicle > 1 or a coefficient of variation)",
            )
        return STATISTICS_MONTE_CARLO
    return STATISTICS_DETERMINISTIC


def statistic(values, name):
    """The statistic over the realisations (columns), per step (rows)."""
    if name == "p95":
        return np.percentile(values, 95, axis=1)
    return np.mean(values, axis=1)


def candidate_configs(config: Config, env: Envelope, candidates, draws=()):
    """(base config, one config per variant, the candidate of each variant): every candidate's realisations
    (realisation r: traffic.seed + r, and the parameter draw r of a calibration's, where given)."""
    template = config.variants[0]
    study = dataclasses.replace(
        config.study,
        total_mgt=env.service_life_mgt,
        flatness_limit_mm=env.flatness_limit_mm,
        gradient_limit_mrad=env.gradient_limit_mrad,
        ramp_limit_mrad=env.ramp_limit_mrad,
    )
    n = realisations(env, draws)
    drawn = [config.with_keys(draws[r % len(draws)], table="draw") if draws else config for r in range(n)]
    variant_configs, owner = [], []
    for c, (magnitude, length) in enumerate(candidates):
        for r in range(n):
            suffix = f"_draw{r}" if draws else f"_seed{config.traffic.seed + r}"
            name = f"delta{magnitude:g}hv_lambda{1e3 * length:.6g}mm" + (suffix if n > 1 else "")
            variant = dataclasses.replace(
                template, name=name, variation_length_m=float(length), magnitude_hv=float(magnitude)
            )
            traffic = dataclasses.replace(config.traffic, seed=config.traffic.seed + r)
            variant_configs.append(drawn[r].replace(variants=(variant,), traffic=traffic, study=study))
            owner.append(c)
    base = variant_configs[0].replace(variants=tuple(c.variants[0] for c in variant_configs))
    return base, variant_configs, np.array(owner)


def scan_configs(config: Config, env: Envelope, draws=(), source=None):
    """The scan's candidates (every Delta with every scanned lambda) and :func:`candidate_configs` of them; refuses
    Monte Carlo realisations without drawn traffic, and a longest repair that does not fit on the section, here,
    before anything is written, not when the search starts (``source``: the config file the refusal names)."""
    statistics_of(config, env, draws)
    if env.crack_limit and not config.fatigue.enabled:
        raise ParameterError(
            "envelope.crack_limit", "crack initiation as a limit needs the fatigue model: set fatigue.enabled = true"
        )
    misfit = repair_misfit(config, env.max_variation_length_m, config.variants[0].repair_length_m)
    if misfit:
        raise ParameterError("envelope.max_variation_length_m", misfit, source)
    scan = [(d, float(length)) for d in env.magnitudes_hv for length in env.scan_lengths_m]
    return (scan,) + candidate_configs(config, env, scan, draws)


def judged_series(result, crack_limit):
    """(limit name, [step, variant] values, limit) of everything a candidate is judged on: the metrics against
    their limits, and with ``crack_limit`` the largest crack-initiation index against 1."""
    out = [
        (name, result.metrics[metric], limit)
        for name, metric, limit in acceptance_limits(result.variant_configs[0]).checked()
    ]
    if crack_limit:
        out.append((CRACK_LIMIT, damage_index_max(result)[0], CRACK_INITIATED))
    return out


def verdicts(result, owner, n_candidates, stats, crack_limit=False):
    """verdicts[c][stat] for every candidate of a round's result."""
    judged = judged_series(result, crack_limit)
    reached_life = result.mgt[-1] >= result.config.study.total_mgt * (1 - 1e-9)
    out = []
    for c in range(n_candidates):
        cols = np.flatnonzero(owner == c)
        per_stat = {}
        for stat in stats:
            firsts, util = [], 0.0
            for name, values, limit in judged:
                series = statistic(values[:, cols], stat)
                firsts.append((first_mgt_over(result.mgt, series[:, None], [limit])[0], name))
                util = max(util, float(series[-1] / limit))
            first, limiting = min(firsts)
            passes = bool(np.isinf(first)) and reached_life
            per_stat[stat] = Verdict(passes, "" if passes else limiting, float(first), util)
        out.append(per_stat)
    return out


def freeze_when_decided(owner, stats, limits):
    """The ``freeze`` of run_study for a bisection round: a candidate's variants stop once its statistics have
    all broken a limit (each one's verdict is then "fails")."""

    def freeze(mgt, metrics):
        frozen = np.zeros(owner.size, dtype=bool)
        for c in np.unique(owner):
            cols = np.flatnonzero(owner == c)
            broken = [
                any(np.any(statistic(metrics[metric][:, cols], stat) > limit) for _, metric, limit in limits)
                for stat in stats
            ]
            frozen[cols] = all(broken)
        return frozen

    return freeze


# ---------------------------------------------------------------- the search


@dataclass
class Bracket:
    """A change between pass and fail between two lambdas; ``low_passes``: which side passes."""

    low_m: float
    high_m: float
    low_passes: bool
    fail_verdict: Verdict
    scan_index: int

    @property
    def pass_side_m(self):
        return self.low_m if self.low_passes else self.high_m

    def narrow(self, mid_m, verdict: Verdict):
        if verdict.passes == self.low_passes:
            self.low_m = mid_m
        else:
            self.high_m = mid_m
        if not verdict.passes:
            self.fail_verdict = verdict


@dataclass
class EnvelopeLine:
    """The envelope at one Delta for one statistic."""

    magnitude_hv: float
    statistic: str
    scan_passes: list
    brackets: list
    scan_verdicts: list
    lengths_m: np.ndarray = field(repr=False, default=None)

    @property
    def monotone(self) -> bool:
        passes = self.scan_passes
        return all(not (b and not a) for a, b in itertools.pairwise(passes))

    def passing_intervals_m(self, env: Envelope):
        """The lambda intervals that pass, each end bisected to the tolerance."""
        intervals, start = [], None
        for i, ok in enumerate(self.scan_passes):
            if ok and start is None:
                start = env.min_variation_length_m if i == 0 else self._bracket_at(i - 1).pass_side_m
            if start is not None and (not ok or i == len(self.scan_passes) - 1):
                end = env.max_variation_length_m if ok else self._bracket_at(i - 1).pass_side_m
                intervals.append((start, end))
                start = None
        return intervals

    def _bracket_at(self, i):
        return next(b for b in self.brackets if b.scan_index == i)

    @property
    def max_length_m(self):
        """The longest lambda that passes where the pattern is monotone (nan: none, or not monotone)."""
        if not self.monotone or not self.scan_passes[0]:
            return math.nan
        return self.brackets[0].pass_side_m if self.brackets else float(self.lengths_m[-1])

    @property
    def just_beyond(self) -> Verdict | None:
        """The verdict of the shortest failing lambda found beyond the envelope (monotone lines)."""
        if not self.monotone:
            return None
        if self.brackets:
            return self.brackets[0].fail_verdict
        return None if self.scan_passes[0] else self.scan_verdicts[0]


def search(config: Config, env: Envelope, run, log=lambda message: None, draws=()):
    """Find the envelope. run(round_index, base, variant_configs, freeze) runs one round's study and returns its
    StudyResult; draws: a calibration's parameter sets, one a realisation. Returns (lines, scan_result,
    scan_owner, stats): lines[(Delta, statistic)]."""
    stats = statistics_of(config, env, draws)
    lengths = env.scan_lengths_m
    scan, base, variant_configs, scan_owner = scan_configs(config, env, draws)
    log(f"envelope: scan of {len(env.magnitudes_hv)} Delta x {len(lengths)} lambda, {len(variant_configs)} variant(s)")
    scan_result = run(0, base, variant_configs, None)
    found = verdicts(scan_result, scan_owner, len(scan), stats, env.crack_limit)
    lines = {}
    for d_index, magnitude in enumerate(env.magnitudes_hv):
        for stat in stats:
            row = [found[d_index * len(lengths) + i][stat] for i in range(len(lengths))]
            passes = [v.passes for v in row]
            brackets = []
            for i in range(len(lengths) - 1):
                if passes[i] != passes[i + 1]:
                    brackets.append(
                        Bracket(
                            float(lengths[i]), float(lengths[i + 1]), passes[i], row[i + 1] if passes[i] else row[i], i
                        )
                    )
            lines[(magnitude, stat)] = EnvelopeLine(magnitude, stat, passes, brackets, row, lengths)
    limits = acceptance_limits(variant_configs[0]).checked()
    round_index = 0
    while True:
        open_brackets = [
            (key, b)
            for key, line in lines.items()
            for b in line.brackets
            if b.high_m - b.low_m > env.length_tolerance_m
        ]
        if not open_brackets:
            break
        round_index += 1
        candidates = sorted({(key[0], 0.5 * (b.low_m + b.high_m)) for key, b in open_brackets})
        base, variant_configs, owner = candidate_configs(config, env, candidates, draws)
        log(f"envelope: bisection round {round_index}, {len(candidates)} candidate(s)")
        # the freeze sees the metrics alone: with crack initiation a limit too, the candidates run their life
        freeze = None if env.crack_limit else freeze_when_decided(owner, stats, limits)
        result = run(round_index, base, variant_configs, freeze)
        found = verdicts(result, owner, len(candidates), stats, env.crack_limit)
        for key, bracket in open_brackets:
            mid = 0.5 * (bracket.low_m + bracket.high_m)
            bracket.narrow(mid, found[candidates.index((key[0], mid))][key[1]])
    return lines, scan_result, scan_owner, stats


# ---------------------------------------------------------------- an envelope.csv read back


@dataclass(frozen=True)
class EnvelopeRow:
    """One row of an envelope.csv: at ``magnitude_hv``, the lambdas that pass (m; monotone: every lambda up to
    ``max_length_m``, which is nan where none passes)."""

    magnitude_hv: float
    monotone: bool
    max_length_m: float
    passing_intervals_m: tuple

    def passes(self, length_m) -> bool:
        if self.monotone:
            return bool(length_m <= self.max_length_m)  # nan: none passes
        return any(a <= length_m <= b for a, b in self.passing_intervals_m)


def read_envelope_csv(path) -> dict:
    """An envelope.csv as {statistic: [EnvelopeRow, by Delta]}; refused naming the file and the line."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            table = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ParameterError("--envelope", f"cannot be read ({err})", str(path)) from None
    needed = {"magnitude_hv", "max_variation_length_mm", "statistic", "monotone", "passing_intervals_mm"}
    if not table or not needed <= set(table[0]):
        raise ParameterError(
            "--envelope",
            f"is not an envelope.csv of 'diffwear envelope' (it needs the columns "
            f"{', '.join(sorted(needed))} and a row)",
            str(path),
        )
    out = {}
    for line, row in enumerate(table, start=2):
        try:
            intervals = tuple(
                tuple(1e-3 * float(v) for v in part.split("-"))
                for part in row["passing_intervals_mm"].split("; ")
                if part != "none"
            )
            longest = 1e-3 * float(row["max_variation_length_mm"]) if row["max_variation_length_mm"] else math.nan
            parsed = EnvelopeRow(float(row["magnitude_hv"]), row["monotone"] == "yes", longest, intervals)
        except (TypeError, ValueError):
            raise ParameterError(
                "--envelope",
                f"line {line}: magnitude_hv, max_variation_length_mm and passing_intervals_mm must be numbers (mm, HV)",
                str(path),
            ) from None
        if any(len(pair) != 2 for pair in intervals):
            raise ParameterError("--envelope", f"line {line}: passing_intervals_mm must read 'a-b; c-d'", str(path))
        out.setdefault(row["statistic"], []).append(parsed)
    return {stat: sorted(rows, key=lambda r: r.magnitude_hv) for stat, rows in out.items()}


def envelope_verdict(rows, length_m, magnitude_hv) -> tuple:
    """(row used, verdict text) of a weld of ``length_m`` and ``magnitude_hv`` against one statistic's rows:
    judged at the smallest Delta of the envelope at or above the weld's (a larger Delta is the stricter)."""
    at_or_above = [r for r in rows if r.magnitude_hv >= magnitude_hv - 1e-9]
    if not at_or_above:
        return None, (
            f"beyond the envelope: Delta {magnitude_hv:.0f} HV is above its largest, {rows[-1].magnitude_hv:g} HV"
        )
    row = at_or_above[0]
    where = f"lambda {1e3 * length_m:.0f} mm at Delta = {row.magnitude_hv:g} HV"
    if row.monotone:
        allowed = "none passes" if math.isnan(row.max_length_m) else f"<= {1e3 * row.max_length_m:g} mm passes"
    else:
        allowed = "passing " + "; ".join(f"{1e3 * a:g}-{1e3 * b:g}" for a, b in row.passing_intervals_m) + " mm"
    return row, f"{'inside' if row.passes(length_m) else 'outside'} ({where}: {allowed})"
