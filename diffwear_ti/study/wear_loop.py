"""The wear loop (MODEL.md sections 6-8): many rail variants advanced together, one wear step at a time.

Per step, for every variant and every vehicle of the traffic, one passage runs
in a single kernel launch (dynamics and wear together); each passage's wear is
weighted by its vehicle's axles per MGT times the step's MGT, summed per
variant in a fixed order, passed through the contact filter and taken off the
profile. Python touches only whole arrays between steps. After every step its
results are written to the checkpoint folder (write, then rename), so a run
stopped at any point resumes from its last completed step with the same
result, bit for bit on the CPU.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..engine import passage as ps
from ..engine.backend import init_taichi, taichi_settings
from ..config.parameters import Config, ParameterError, Variant, load_config
from ..physics import metrics
from ..physics import profiles
from ..engine.contact_rows import ContactRowBuilder
from ..results.limits import acceptance_limits
from ..physics.filters import contact_filter
from ..physics.plasticity import PLASTIC_MARGINS, PLASTIC_VERDICTS, YIELD_LAWS

FORMAT_VERSION = 1
METRIC_NAMES = ("vertical_deviation_mm", "versine_mm", "max_gradient_mrad", "ramp_angle_change_mrad",
                "quality_index", "mean_wear_mm")
def _verdict_name(verdict, law):
    return verdict if law == "mean" else f"{verdict}_low_yield"


PLASTIC_DIAGNOSTICS = tuple((margin, _verdict_name(verdict, law)) for margin, (verdict, law) in zip(
    PLASTIC_MARGINS, [(v, law) for v in PLASTIC_VERDICTS for law in YIELD_LAWS]))
"""(kernel margin, diagnostic name): the verdict at the mean yield law keeps the plain name (surface_plastic_flow,
subsurface_yield, above_shakedown); at mean - 1 standard error it is suffixed _low_yield."""
DIAGNOSTIC_NAMES = tuple(n for _, name in PLASTIC_DIAGNOSTICS for n in (name, f"{name}_ratio", f"{name}_x_m")) + (
    "two_point_contact", "loss_of_contact", "peak_p0_mpa", "min_creepage", "max_creepage")


# ---------------------------------------------------------------- variants on the grid

def variant_hardness(variant: Variant, config: Config, x_section_m):
    """Hardness (HV) of one variant at section positions x_section_m (m from the section start)."""
    h0 = config.rail.hardness_hv
    if variant.hardness_model == "homogeneous":
        return np.full(x_section_m.shape, h0)
    if variant.hardness_model == "weld_repair":
        return profiles.weld_repair_hardness(x_section_m, h0, variant.variation_length_m, variant.magnitude_hv,
                                             config.section.weld_position_m, variant.repair_length_m,
                                             weld_hv=variant.weld_hardness_hv or None)
    return profiles.read_hardness_csv(variant.hardness_csv, csv_positions_m(variant, config, x_section_m))


def csv_positions_m(variant: Variant, config: Config, x_section_m):
    """The section's positions in the frame of the variant's CSV files (from the section start or the weld)."""
    return x_section_m - config.section.weld_position_m if variant.csv_positions == "weld" else x_section_m


def variant_wear_scale(variant: Variant, config: Config, x_section_m, hardness_hv):
    """The factor on the wear coefficient along the section: the weld metal's ``weld_wear_factor`` inside a
    weld repair, times (H / H0)^-n of the hardness-dependent law (``wear.hardness_exponent``), H0 the parent's."""
    scale = np.ones(x_section_m.shape)
    if variant.hardness_model == "weld_repair":
        inside = np.abs(x_section_m - config.section.weld_position_m) < 0.5 * variant.repair_length_m
        scale = np.where(inside, variant.weld_wear_factor, 1.0)
    n = config.wear.hardness_exponent
    if n != 0.0:
        scale = scale * (np.asarray(hardness_hv) / config.rail.hardness_hv) ** (-n)
    return scale


def variant_geometry(variant: Variant, config: Config, x_section_m):
    """Initial rail height (m) of one variant at section positions x_section_m."""
    weld = config.section.weld_position_m
    if variant.geometry_model == "flat":
        return np.zeros(x_section_m.shape)
    if variant.geometry_model == "cosine":
        return profiles.cosine_irregularity(x_section_m, weld, variant.irregularity_length_m,
                                            variant.irregularity_height_m)
    if variant.geometry_model == "dipped_weld":
        return profiles.dipped_weld(x_section_m, weld, variant.dip_angle_rad, variant.irregularity_length_m)
    return profiles.read_geometry_csv(variant.geometry_csv, csv_positions_m(variant, config, x_section_m))


ENGINE_GROUPS = ("track", "section", "wear", "numerics", "study", "plasticity")
RAIL_KEYS_PER_VARIANT = ("hardness_hv", "crown_radius_m")
CONTACT_KEYS_PER_ENGINE = ("model",)
"""The contact key the kernel is compiled for (friction and c_x travel per passage and per contact row)."""


def engine_keys(config: Config):
    """{(group, key): value} of everything the variants of one kernel launch must share."""
    d = config.to_dict()
    out = {(g, k): v for g in ENGINE_GROUPS for k, v in d[g].items()}
    out.update({("rail", k): v for k, v in d["rail"].items() if k not in RAIL_KEYS_PER_VARIANT})
    out.update({("contact", k): d["contact"][k] for k in CONTACT_KEYS_PER_ENGINE})
    return out


def check_same_engine(config: Config, other: Config):
    """Variants run in one kernel launch share the track, section, wear law, numerics, the rail's elastic data
    and the contact model; this refuses a per-variant config that differs there, naming the key."""
    if other is config:
        return
    a, b = engine_keys(config), engine_keys(other)
    for (group, key), value in a.items():
        if b[(group, key)] != value:
            raise ValueError(f"{group}.{key}: differs between variants run together "
                             f"({value!r} and {b[(group, key)]!r}); these keys are shared by one run")


def filter_cutoff_m(config: Config, vehicle) -> float:
    """The contact filter's cut-off for one vehicle type's wear: ``wear.filter_cutoff_m`` where given, else
    ``wear.filter_cutoff_scale`` times the nominal contact length 2 a0 of that vehicle's static patch (the
    patch that wore the rail is the one that smooths it, so no other vehicle of the traffic can move it)."""
    if config.wear.filter_cutoff_m > 0:
        return config.wear.filter_cutoff_m
    return config.wear.filter_cutoff_scale * 2.0 * ps.static_patch(config, vehicle)["a_m"]


def sampled_traffic(traffic) -> bool:
    """Whether a ``[traffic]`` table draws its passages (Monte Carlo) rather than running the nominal vehicles."""
    return bool(traffic.samples_per_vehicle > 1 or traffic.speed_cv or traffic.axle_load_cv or traffic.torque_cv
                or traffic.friction_cv)


@dataclass(frozen=True)
class Passage:
    """One simulated passage of a wear step: the vehicle as it runs (a Monte Carlo sample or the nominal
    vehicle), its friction, the axle passages per MGT it stands for, and its vehicle type (the index of its
    nominal vehicle in ``config.vehicles``)."""

    vehicle: object
    friction: float
    passages_per_mgt: float
    vehicle_type: int


# ---------------------------------------------------------------- the result

@dataclass
class StudyResult:
    """Everything a study produced. Arrays are indexed [step, variant, ...]; step 0 is the initial state."""

    config: Config
    x_m: np.ndarray
    hardness_hv: np.ndarray
    initial_profile_m: np.ndarray
    mgt: np.ndarray
    profiles_m: np.ndarray
    wear_m: np.ndarray
    metrics: dict
    diagnostics: dict
    timings: dict = field(default_factory=dict)
    variant_configs: list = None
    swept: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.variant_configs is None:
            self.variant_configs = [self.config] * len(self.config.variants)

    @property
    def variant_names(self):
        return [v.name for v in self.config.variants]

    def to_xarray(self):
        """The result as a labelled ``xarray.Dataset`` (:mod:`diffwear_ti.labelled`: dimensions step, increment,
        variant, x; the swept keys as coordinates; units and the config as attributes)."""
        from ..results.labelled import to_dataset

        return to_dataset(self)

    @classmethod
    def from_xarray(cls, dataset) -> "StudyResult":
        from ..results.labelled import from_dataset

        return from_dataset(dataset)

    def save(self, path):
        """One .npz file with the config embedded as JSON and a format version."""
        path = Path(path)
        arrays = dict(x_m=self.x_m, hardness_hv=self.hardness_hv, initial_profile_m=self.initial_profile_m,
                      mgt=self.mgt, profiles_m=self.profiles_m, wear_m=self.wear_m)
        arrays.update({f"metric__{k}": v for k, v in self.metrics.items()})
        arrays.update({f"diagnostic__{k}": v for k, v in self.diagnostics.items()})
        meta = dict(format_version=FORMAT_VERSION, config=self.config.to_dict(), timings=self.timings,
                    variant_configs=[c.to_dict() for c in self.variant_configs], swept=self.swept)
        tmp = path.with_name(path.name + ".tmp.npz")
        # inf (a flat tread) is written as Infinity, which json reads back as inf
        np.savez(tmp, meta_json=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path):
        """Read a result.npz; a missing, damaged, truncated or foreign file raises ParameterError naming it."""
        import zipfile

        try:
            with np.load(path, allow_pickle=False) as data:
                if "meta_json" not in data.files:
                    raise ValueError("it holds no diffwear result (no meta_json)")
                meta = json.loads(str(data["meta_json"]))
                get = {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise ParameterError("<file>", "no such result file", str(path)) from None
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            raise ParameterError("<file>", f"is not a readable diffwear result ({err})", str(path)) from None
        version = meta.get("format_version")
        if not isinstance(version, int) or version > FORMAT_VERSION:
            raise ParameterError("<file>", f"result format version {version!r} is not readable by this release "
                                 f"(reads up to {FORMAT_VERSION})", str(path))
        try:
            config = Config.from_dict(meta["config"], source=str(path))
            variant_configs = [Config.from_dict(c, source=str(path)) for c in meta.get("variant_configs", [])] or None
            return cls(config=config, x_m=get["x_m"], hardness_hv=get["hardness_hv"],
                       initial_profile_m=get["initial_profile_m"], mgt=get["mgt"], profiles_m=get["profiles_m"],
                       wear_m=get["wear_m"],
                       metrics={k[8:]: v for k, v in get.items() if k.startswith("metric__")},
                       diagnostics={k[12:]: v for k, v in get.items() if k.startswith("diagnostic__")},
                       timings=meta.get("timings", {}), variant_configs=variant_configs, swept=meta.get("swept", {}))
        except KeyError as err:
            raise ParameterError("<file>", f"is an incomplete diffwear result (no {err})", str(path)) from None


# ---------------------------------------------------------------- the loop

class WearStudy:
    """A study being run: the engine, the variants on the grid, the state and the records so far."""

    def __init__(self, config: Config, engine=None, variant_configs=None):
        from ..engine.dynamics import DynamicsEngine

        self.config = config
        self.variant_configs = list(variant_configs) if variant_configs else [config] * len(config.variants)
        if len(self.variant_configs) != len(config.variants):
            raise ValueError("variant_configs: one config per variant is needed")
        for cfg in self.variant_configs:
            check_same_engine(config, cfg)
        self.engine = engine or DynamicsEngine(config)
        self.section = self.engine.section
        self.x_section_m = self.section.section_x() - self.section.start_m
        self.dx_m = self.section.grid_spacing_m
        pairs = list(zip(config.variants, self.variant_configs))
        self.hardness_hv = np.array([variant_hardness(v, cfg, self.x_section_m) for v, cfg in pairs])
        if np.any(self.hardness_hv <= 0) or not np.all(np.isfinite(self.hardness_hv)):
            raise ValueError("variant: hardness must be finite and > 0 everywhere on the section")
        self.wear_scale = np.array([variant_wear_scale(v, cfg, self.x_section_m, h)
                                    for (v, cfg), h in zip(pairs, self.hardness_hv)])
        self.initial_profile_m = np.array([variant_geometry(v, cfg, self.x_section_m) for v, cfg in pairs])
        for cfg in self.variant_configs:
            for vehicle in cfg.vehicles:
                ps.steady_creepage(cfg, vehicle)  # refuses a torque beyond adhesion
            self.engine.check_time_step(cfg.vehicles)
        self.gradient_limits_mrad = np.array([acceptance_limits(cfg).gradient_mrad for cfg in self.variant_configs])
        self.rows = ContactRowBuilder(config, self.section)
        self._fixed_traffic = {}  # the members of a step, by the variants still running, where no draw changes them
        self.timings = dict(rows_s=0.0)

    def launch_timings(self):
        """Seconds in the kernel launches so far (backend.LaunchClock: the first launch of each kernel is its
        compile): compile_s, kernel_s (all later launches) and the kernel time of the contact rows
        (rows_kernel_s) and of the shared run-ins (run_in_s)."""
        engine, rows = self.engine.clock, self.rows.clock
        return dict(compile_s=engine.compile_s + rows.compile_s,
                    kernel_s=engine.total_kernel_s + rows.total_kernel_s,
                    rows_kernel_s=rows.kernel_s.get("rows", 0.0), run_in_s=engine.kernel_s.get("run_in", 0.0))

    # ---- one step
    @staticmethod
    def step_traffic(step, config):
        """The passages of one wear step (:class:`Passage`). Vehicle types of zero tonnage share carry no
        traffic and run nothing (they draw no random numbers either), so they change no result."""
        traffic = config.traffic
        n = traffic.samples_per_vehicle
        sampled = sampled_traffic(traffic)
        rng = np.random.default_rng([traffic.seed, step])
        out = []
        for f, vehicle in enumerate(config.vehicles):
            if vehicle.tonnage_share == 0.0:
                continue
            for _ in range(n):
                draw = np.clip(rng.standard_normal(4), -3.0, 3.0)
                sample = vehicle
                mu = config.contact.friction_coefficient
                if sampled:
                    sample = dataclasses.replace(
                        vehicle, speed_km_h=vehicle.speed_km_h * (1 + traffic.speed_cv * draw[0]),
                        axle_load_t=vehicle.axle_load_t * (1 + traffic.axle_load_cv * draw[1]),
                        tractive_torque_n_m=vehicle.tractive_torque_n_m * (1 + traffic.torque_cv * draw[2]))
                    mu = mu * (1 + traffic.friction_cv * draw[3])
                out.append(Passage(sample, mu, sample.axles_per_mgt() / n, f))
        return out

    def step_members(self, profile_m, step=0, active=None):
        """The members of one wear step and their wear groups.

        Returns (members, contact rows, groups): one group per (variant, vehicle type), in that order,
        each a dict with ``variant``, ``cutoff_m`` (its contact filter) and ``members``, a list of
        (member index, axle passages per MGT). A contact row depends on the profile and the nominal wheel,
        not on the sample, so a group's members share its row.
        """
        active = tuple(np.ones(len(self.variant_configs), bool) if active is None else np.asarray(active, bool))
        if active in self._fixed_traffic:  # the same passages every step: only the rows change
            members, pairs, groups = self._fixed_traffic[active]
            return members, self.rows.build(profile_m, pairs), groups
        members, pairs, groups = [], [], []
        for v, config in enumerate(self.variant_configs):
            if not active[v]:
                continue
            traffic = self.step_traffic(step, config)
            group_of = {}
            for passage in traffic:
                f = passage.vehicle_type
                if f not in group_of:
                    group_of[f] = len(groups)
                    nominal = config.vehicles[f]
                    pairs.append(self.rows.pair_row(config, nominal, v))
                    groups.append(dict(variant=v, cutoff_m=filter_cutoff_m(config, nominal), members=[]))
                g = group_of[f]
                groups[g]["members"].append((len(members), passage.passages_per_mgt))
                members.append(ps.member_parameters(config, passage.vehicle, self.section, self.engine.dt_s, g,
                                                    passage.friction, variant_index=v))
            if len(traffic) > len(group_of):
                self.engine.check_time_step([p.vehicle for p in traffic])
        members, pairs = np.array(members), np.array(pairs)
        if not any(sampled_traffic(cfg.traffic) for cfg in self.variant_configs):
            self._fixed_traffic[active] = (members, pairs, groups)
        return members, self.rows.build(profile_m, pairs), groups

    def wear_per_mgt(self, profile_m, step=0, active=None):
        """Filtered wear (m per MGT) of every variant on its current profile, and the diagnostics.

        Each vehicle type's wear is filtered with its own cut-off, then the types are summed in order. active:
        the variants that run (default all); the others get no wear and zero diagnostics."""
        t0 = time.perf_counter()
        members, rows, groups = self.step_members(profile_m, step, active)
        t1 = time.perf_counter()
        result = self.engine.run(members, rows, record=False, hardness_hv=self.hardness_hv, wear_scale=self.wear_scale)
        width = max(len(g["members"]) for g in groups)
        index = np.full((len(groups), width), -1, dtype=np.int32)
        weight = np.zeros((len(groups), width))
        for g, group in enumerate(groups):
            for k, (member, passages) in enumerate(group["members"]):
                index[g, k], weight[g, k] = member, passages
        totals = self.engine.sum_wear(result, index, weight)
        self.timings["rows_s"] += t1 - t0
        if self.config.wear.contact_filter:
            cutoffs = np.array([g["cutoff_m"] for g in groups])
            for cutoff in np.unique(cutoffs):
                same = cutoffs == cutoff
                totals[same] = contact_filter(totals[same], self.dx_m, cutoff)
        per_mgt = np.zeros((len(self.variant_configs), self.section.n_points))
        for g, group in enumerate(groups):
            per_mgt[group["variant"]] += totals[g]
        members_of = [[m for g in groups if g["variant"] == v for m, _ in g["members"]]
                      for v in range(len(self.variant_configs))]
        return per_mgt, self.diagnostics(result.summary, members_of)

    def diagnostics(self, summary, members_of):
        """Per variant, over its members (``members_of[v]``, member indices), the worst of each diagnostic."""
        out = {}
        for name in DIAGNOSTIC_NAMES:
            out[name] = np.zeros(len(members_of))
        for v, idx in enumerate(members_of):
            idx = np.asarray(idx, dtype=int)
            if idx.size == 0:  # a variant that no longer runs
                continue
            for margin, name in PLASTIC_DIAGNOSTICS:
                ratio = summary[f"{margin}_max_ratio"][idx]
                k = int(np.argmax(ratio))
                out[name][v] = float(np.any(summary[f"{margin}_steps"][idx] > 0))
                out[f"{name}_ratio"][v] = ratio[k]
                out[f"{name}_x_m"][v] = summary[f"{margin}_x_m"][idx][k] - self.section.start_m
            out["two_point_contact"][v] = float(np.any(summary["two_point_steps"][idx] > 0))
            out["loss_of_contact"][v] = float(np.any(summary["loss_of_contact_steps"][idx] > 0))
            out["peak_p0_mpa"][v] = np.max(summary["max_p0_pa"][idx]) / 1e6
            out["min_creepage"][v] = np.min(summary["min_creepage"][idx])
            out["max_creepage"][v] = np.max(summary["max_creepage"][idx])
        return out

    def profile_metrics(self, profile_m, initial_m):
        """Every metric of every variant's profile (variants x points), one value per variant."""
        z = np.atleast_2d(profile_m)
        gradient = metrics.dutch_gradient_mrad(z, self.dx_m)
        gradient_limit = self.gradient_limits_mrad
        return dict(vertical_deviation_mm=metrics.vertical_deviation_mm(z, self.dx_m),
                    versine_mm=metrics.versine_mm(z, self.dx_m, base_m=min(1.0, self.section.length_m)),
                    max_gradient_mrad=gradient, ramp_angle_change_mrad=metrics.ramp_angle_change_mrad(z, self.dx_m),
                    quality_index=gradient / gradient_limit, mean_wear_mm=1e3 * np.mean(initial_m - z, axis=1))

    def next_step_mgt(self, per_mgt, done_mgt):
        total, step = self.config.study.total_mgt, self.config.numerics.wear_step_mgt
        remaining = total - done_mgt
        if self.config.study.step_mode == "max_depth":
            peak = float(np.max(np.abs(per_mgt)))
            if peak > 0:
                step = min(step, self.config.study.max_step_depth_m / peak)
        return min(step, remaining)


class ProgressBar:
    """One progress bar (tqdm: a terminal line, a notebook widget, or plain lines into a log) over the MGT of
    every part of a run; ``part(offset)`` is the ``progress`` callback of a part that starts at that offset."""

    def __init__(self, total_mgt, desc="diffwear"):
        import sys

        from tqdm import tqdm

        self.bar = tqdm(total=total_mgt, unit="MGT", desc=desc, file=sys.stderr, dynamic_ncols=True,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:g} MGT [{elapsed}<{remaining}]")

    def part(self, offset=0.0):
        def update(step, mgt, total, elapsed_s):
            self.bar.update(offset + mgt - self.bar.n)
        return update

    def __call__(self, step, mgt, total, elapsed_s):
        self.part()(step, mgt, total, elapsed_s)

    def close(self):
        self.bar.close()


@dataclass
class History:
    """The run so far: step 0 is the initial state; per completed step its MGT, profile, wear increment,
    metrics and diagnostics."""

    mgt: list
    profiles: list
    wear: list
    metric_rows: list
    diag_rows: list

    @classmethod
    def initial(cls, study):
        profile = study.initial_profile_m.copy()
        return cls([0.0], [profile], [], [study.profile_metrics(profile, study.initial_profile_m)], [])

    @property
    def steps(self) -> int:
        return len(self.wear)

    def append(self, mgt, profile, increment, metrics_row, diag):
        self.mgt.append(mgt)
        self.profiles.append(profile)
        self.wear.append(increment)
        self.metric_rows.append(metrics_row)
        self.diag_rows.append(diag)

    def metric_arrays(self):
        """Metric name -> [step, variant], step 0 the initial state."""
        return {k: np.array([row[k] for row in self.metric_rows]) for k in METRIC_NAMES}

    def step_arrays(self, k):
        """Step k's arrays, as a checkpoint stores them (k from 1)."""
        return dict(mgt=np.array(self.mgt[k]), profile_m=self.profiles[k], wear_m=self.wear[k - 1],
                    **{f"metric__{n}": v for n, v in self.metric_rows[k].items()},
                    **{f"diagnostic__{n}": v for n, v in self.diag_rows[k - 1].items()})

    def append_arrays(self, d):
        self.append(float(d["mgt"]), d["profile_m"].copy(), d["wear_m"].copy(),
                    {n: d[f"metric__{n}"] for n in METRIC_NAMES}, {n: d[f"diagnostic__{n}"] for n in DIAGNOSTIC_NAMES})

    def result(self, study, config) -> "StudyResult":
        nv, n = len(config.variants), study.section.n_points
        return StudyResult(
            config=config, x_m=study.x_section_m, hardness_hv=study.hardness_hv,
            initial_profile_m=study.initial_profile_m, mgt=np.array(self.mgt), profiles_m=np.array(self.profiles),
            wear_m=np.array(self.wear) if self.wear else np.zeros((0, nv, n)),
            metrics=self.metric_arrays(),
            diagnostics={k: np.array([row[k] for row in self.diag_rows]) if self.diag_rows else np.zeros((0, nv))
                         for k in DIAGNOSTIC_NAMES},
            timings=dict(study.timings), variant_configs=study.variant_configs)


def _say(message):
    import sys

    sys.stderr.write(f"diffwear: {message}\n")


def run_study(config, checkpoint_dir=None, resume=False, progress=None, arch="cpu", threads=None,
              stop_after_steps=None, variant_configs=None, memory_limit_bytes=None, checked=False,
              log=_say, client=None, unit_variants=None, freeze=None) -> StudyResult:
    """Run a study from a :class:`Config` or a TOML path; returns a :class:`StudyResult`.

    Every input is checked first (:func:`diffwear_ti.validate.preflight`, skipped with ``checked`` when the
    caller did it), before Taichi starts. checkpoint_dir: every completed step is saved there
    (:mod:`diffwear_ti.checkpoint`); with ``resume`` the verified steps found there are loaded and the run goes
    on after the last good one (the configs must agree, but for a larger total_mgt). progress: a
    callable(step, mgt, total_mgt, elapsed_s), or True for a progress bar on stderr. stop_after_steps: stop
    (as an interrupt would) after that many new steps. Taichi is initialised here if it is not yet (``arch``,
    ``threads``). log: where messages go (a callable of one string). client: a Dask client: the variants run
    as work units on its cluster (:mod:`diffwear_ti.distributed`), with the same result. freeze: a
    callable(mgt, metrics) of the run so far (MGT per step from 0; metric name -> [step, variant]) returning the
    variants to stop: from then on they carry no traffic and their profiles stay as they are (the others' bits
    do not change); the run ends early when every variant is stopped. Only with ``study.step_mode`` 'fixed_mgt'.
    """
    from .checkpoint import Checkpoint
    from ..runs.preflight import preflight

    if not isinstance(config, Config):
        config = load_config(config)
    variant_configs = list(variant_configs) if variant_configs else [config] * len(config.variants)
    if not checked:
        preflight([(config, variant_configs)], memory_limit_bytes=memory_limit_bytes)
    if freeze is not None and config.study.step_mode != "fixed_mgt":
        raise ParameterError("study.step_mode", "stopping variants early needs 'fixed_mgt' steps (a 'max_depth' "
                             "step is taken from all variants together)")
    if client is not None:
        from ..runs.distributed import run_on_cluster
        from ..runs.sweep import Plan

        n = len(config.variants)
        return run_on_cluster(Plan(configs=[config], swept={}, groups=[(config, variant_configs, list(range(n)))]),
                              client, checkpoint_dir=checkpoint_dir, resume=resume, unit_variants=unit_variants,
                              progress=progress is True, log=log, arch=arch)
    if taichi_settings() is None:
        init_taichi(arch, threads=threads)
    start = time.perf_counter()
    study = WearStudy(config, variant_configs=variant_configs)
    history = History.initial(study)
    ckpt = Checkpoint(checkpoint_dir, [c.to_dict() for c in study.variant_configs]) if checkpoint_dir else None
    if ckpt is not None:
        for step in ckpt.load() if resume else []:
            history.append_arrays(step)
        for message in ckpt.messages:
            log(message)
        ckpt.start(resume)
    total = config.study.total_mgt
    own_bar = progress is True
    if own_bar:
        progress = ProgressBar(total)
    new_steps = 0
    while history.mgt[-1] < total - 1e-9 * total:
        if stop_after_steps is not None and new_steps >= stop_after_steps:
            break
        profile = history.profiles[-1]
        active = None
        if freeze is not None:
            active = ~np.asarray(freeze(np.array(history.mgt), history.metric_arrays()), dtype=bool)
            if not active.any():
                break
        per_mgt, diag = study.wear_per_mgt(profile, history.steps, active)
        step_mgt = study.next_step_mgt(per_mgt, history.mgt[-1])
        increment = per_mgt * step_mgt
        profile = profile - increment
        history.append(history.mgt[-1] + step_mgt, profile, increment,
                       study.profile_metrics(profile, study.initial_profile_m), diag)
        if ckpt is not None:
            ckpt.write_step(history.steps, history.step_arrays(history.steps))
        new_steps += 1
        if progress:
            progress(history.steps, history.mgt[-1], total, time.perf_counter() - start)
    if own_bar:
        progress.close()
    study.timings["wall_s"] = time.perf_counter() - start
    study.timings.update(study.launch_timings())
    # everything that is not a kernel: members, filter, metrics, checkpoints, bookkeeping
    study.timings["python_s"] = study.timings["wall_s"] - study.timings["kernel_s"] - study.timings["compile_s"]
    return history.result(study, config)
