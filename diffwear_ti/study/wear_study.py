"""The wear loop (docs/model.md sections 6-8): many rail variants advanced together, one wear step at a time.

Per step, for every variant and every vehicle of the traffic, one passage runs
in a single kernel launch per axle count (dynamics and wear together); each passage's wear is
weighted by its vehicle's axles per MGT times the step's MGT, summed per
variant in a fixed order, passed through the contact filter and taken off the
profile. Python touches only whole arrays between steps. After every step its
results are written to the checkpoint folder (write, then rename), so a run
stopped at any point resumes from its last completed step with the same
result, bit for bit on the CPU.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..config.sharing import check_same_engine
from ..config.study_config import Config
from ..engine import member_rows
from ..engine.contact_rows import ContactRowBuilder
from ..engine.fatigue_stage import NOT_REACHED
from ..engine.host import DynamicsEngine
from ..engine.layouts import MEMBER
from ..physics import metrics, static_contact
from ..physics.filters import contact_filter
from ..results.limits import acceptance_limits
from ..results.schema import DIAGNOSTIC_NAMES, PLASTIC_DIAGNOSTICS
from .axle_launches import run_wear_step
from .traffic import filter_cutoff_m, sampled_traffic, step_passages
from .variants import variant_geometry, variant_hardness, variant_wear_scale

# ---------------------------------------------------------------- variants on the grid


# ---------------------------------------------------------------- the result


# ---------------------------------------------------------------- the loop


@dataclass
class WearGroup:
    """The passages of one variant's vehicle type in a wear step: they share its nominal wheel's contact row and
    contact filter, and their wear rows are summed, each times its axle passages per MGT, before the filter."""

    variant: int
    cutoff_m: float
    """The contact filter's cut-off (:func:`~diffwear_ti.study.traffic.filter_cutoff_m`)."""
    members: list = field(default_factory=list)
    """Each passage's row in the step's member table."""
    passages_per_mgt: list = field(default_factory=list)
    """Each passage's axle passages per MGT."""


class WearStudy:
    """A study being run: the engine, the variants on the grid, the state and the records so far."""

    def __init__(self, config: Config, engine=None, variant_configs=None):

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
        self.wear_scale = np.array(
            [variant_wear_scale(v, cfg, self.x_section_m, h) for (v, cfg), h in zip(pairs, self.hardness_hv)]
        )
        self.initial_profile_m = np.array([variant_geometry(v, cfg, self.x_section_m) for v, cfg in pairs])
        for cfg in self.variant_configs:
            for vehicle in cfg.vehicles:
                static_contact.steady_creepage(cfg, vehicle)  # refuses a torque beyond adhesion
            self.engine.check_time_step(cfg.vehicles)
        self.gradient_limits_mrad = np.array([acceptance_limits(cfg).gradient_mrad for cfg in self.variant_configs])
        self.rows = ContactRowBuilder(config, self.section)
        self._fixed_traffic = {}  # the members of a step, by the variants still running, where no draw changes them
        self.timings = {"rows_s": 0.0}

    def launch_timings(self):
        """Seconds in the kernel launches so far (backend.LaunchClock: the first launch of each kernel is its
        compile): compile_s, kernel_s (all later launches) and the kernel time of the contact rows
        (rows_kernel_s) and of the shared run-ins (run_in_s)."""
        engine, rows = self.engine.clock, self.rows.clock
        return {
            "compile_s": engine.compile_s + rows.compile_s,
            "kernel_s": engine.total_kernel_s + rows.total_kernel_s,
            "rows_kernel_s": rows.kernel_s.get("rows", 0.0),
            "run_in_s": engine.kernel_s.get("run_in", 0.0),
        }

    def record_timings(self, wall_s):
        """The run's wall time, its launches' times, and the rest (python_s: members, filter, metrics,
        checkpoints, bookkeeping)."""
        self.timings["wall_s"] = wall_s
        self.timings.update(self.launch_timings())
        self.timings["python_s"] = wall_s - self.timings["kernel_s"] - self.timings["compile_s"]

    # ---- one step
    def step_members(self, profile_m, step=0, active=None):
        """The members of one wear step and their wear groups.

        Returns (members, contact rows, groups): one :class:`WearGroup` per (variant, vehicle type), in that
        order. A contact row depends on the profile and the nominal wheel, not on the sample, so a group's
        members share its row.
        """
        active = tuple(np.ones(len(self.variant_configs), bool) if active is None else np.asarray(active, bool))
        if active in self._fixed_traffic:  # the same passages every step: only the rows change
            members, pairs, groups = self._fixed_traffic[active]
            return members, self.rows.build(profile_m, pairs), groups
        members, pairs, groups, drawn = [], [], [], {}
        passages_of, parameters_of = {}, {}  # the variants of a realisation draw the same passages
        for v, config in enumerate(self.variant_configs):
            if not active[v]:
                continue
            traffic_key = (config.traffic, config.vehicles, config.contact.friction_coefficient)
            if traffic_key not in passages_of:
                passages_of[traffic_key] = step_passages(step, config)
            traffic = passages_of[traffic_key]
            group_of = {}
            for passage in traffic:
                f = passage.vehicle_type
                if f not in group_of:
                    group_of[f] = len(groups)
                    nominal = config.vehicles[f]
                    pairs.append(self.rows.pair_row(config, nominal, v))
                    groups.append(WearGroup(variant=v, cutoff_m=filter_cutoff_m(config, nominal)))
                g = group_of[f]
                groups[g].members.append(len(members))
                groups[g].passages_per_mgt.append(passage.passages_per_mgt)
                members.append(self.member_row(parameters_of, config, passage, g, v))
            if len(traffic) > len(group_of):
                drawn.update(dict.fromkeys(p.vehicle for p in traffic))
        # the engine's check of the rotational step depends on the vehicle alone, and the variants of one
        # realisation draw the same passages: each drawn vehicle is checked once a step, in the order drawn
        self.engine.check_time_step(list(drawn))
        members, pairs = np.array(members), np.array(pairs)
        if not any(sampled_traffic(cfg.traffic) for cfg in self.variant_configs):
            self._fixed_traffic[active] = (members, pairs, groups)
        return members, self.rows.build(profile_m, pairs), groups

    def member_row(self, parameters_of, config, passage, group, variant):
        """The ``MEMBER`` row of a passage in wear group ``group`` of variant ``variant``: the same numbers for every
        variant that runs the passage on the same rail (member_rows.member_parameters reads the config's rail
        alone), so computed once a step (``parameters_of``) and given each variant's indices."""
        key = (config.rail, passage.vehicle, passage.friction_coefficient)
        if key not in parameters_of:
            parameters_of[key] = member_rows.member_parameters(
                config, passage.vehicle, self.section, self.engine.dt_s, 0, passage.friction_coefficient
            )
        row = parameters_of[key].copy()
        row[MEMBER.row], row[MEMBER.variant] = group, variant
        return row

    def wear_per_mgt(self, profile_m, step=0, active=None):
        """Filtered wear (m per MGT) of every variant on its current profile, the diagnostics, and with the
        fatigue on its damage and fatigue index (:meth:`fatigue_per_mgt`; None without).

        Each vehicle type's wear is filtered with its own cut-off, then the types are summed in order. active:
        the variants that run (default all); the others get no wear and zero diagnostics."""
        t0 = time.perf_counter()
        members, rows, groups = self.step_members(profile_m, step, active)
        t1 = time.perf_counter()
        width = max(len(g.members) for g in groups)
        index = np.full((len(groups), width), -1, dtype=np.int32)
        weight = np.zeros((len(groups), width))
        for g, group in enumerate(groups):
            index[g, : len(group.members)] = group.members
            weight[g, : len(group.members)] = group.passages_per_mgt
        result = run_wear_step(
            self.engine, members, rows, index, weight, hardness_hv=self.hardness_hv, wear_scale=self.wear_scale
        )
        totals = result.wear
        self.timings["rows_s"] += t1 - t0
        if self.config.wear.contact_filter:
            cutoffs = np.array([g.cutoff_m for g in groups])
            for cutoff in np.unique(cutoffs):
                same = cutoffs == cutoff
                totals[same] = contact_filter(totals[same], self.dx_m, cutoff)
        per_mgt = np.zeros((len(self.variant_configs), self.section.n_points))
        for g, group in enumerate(groups):
            per_mgt[group.variant] += totals[g]
        members_of = [
            [m for g in groups if g.variant == v for m in g.members] for v in range(len(self.variant_configs))
        ]
        fatigue = None
        if result.damage is not None:
            fatigue = self.fatigue_per_mgt(result, groups, members_of)
        return per_mgt, self.diagnostics(result.summary, members_of), fatigue

    def fatigue_per_mgt(self, result, groups, members_of):
        """With the fatigue on, per variant and section point (variants x points): ``damage_per_mgt``, the T-gamma
        damage per MGT (the members' damage of one passage times their axle passages per MGT, summed as the wear
        is, not filtered), and ``fi_surface_max``, per yield law (laws x variants x points; YIELD_LAWS order), the
        largest surface fatigue index of its passages (NaN where no contact centre passed, and for a variant that
        does not run)."""
        totals = result.damage
        damage = np.zeros((len(self.variant_configs), self.section.n_points))
        for g, group in enumerate(groups):
            damage[group.variant] += totals[g]
        fi_rows = result.fi_surface
        fi_max = np.full((fi_rows.shape[1],) + damage.shape, np.nan)
        for v, idx in enumerate(members_of):
            if idx:
                fi_max[:, v] = fi_rows[idx].max(axis=0)
        return {"damage_per_mgt": damage, "fi_surface_max": np.where(fi_max > NOT_REACHED, fi_max, np.nan)}

    def diagnostics(self, summary, members_of):
        """Per variant, over its members (``members_of[v]``, member indices), the worst of each diagnostic; zeros
        for a variant without members (one that no longer runs). All variants at once: each summary column is
        read as a variants x members table, padded where a variant has fewer members."""
        width = max(1, max(len(idx) for idx in members_of))
        index = np.zeros((len(members_of), width), dtype=int)
        runs = np.zeros((len(members_of), width), dtype=bool)
        for v, idx in enumerate(members_of):
            index[v, : len(idx)], runs[v, : len(idx)] = idx, True
        has = runs.any(axis=1)

        def table(column, padding):
            return np.where(runs, summary[column][index], padding)

        def count_over_zero(column):
            return np.where(has, np.any(table(column, 0.0) > 0, axis=1), 0.0).astype(np.float64)

        out = {}
        for margin, name in PLASTIC_DIAGNOSTICS:
            ratio = table(f"{margin}_max_ratio", -np.inf)
            k = np.argmax(ratio, axis=1)[:, None]  # the first largest, in the members' order
            out[name] = count_over_zero(f"{margin}_steps")
            out[f"{name}_ratio"] = np.where(has, np.take_along_axis(ratio, k, axis=1)[:, 0], 0.0)
            x_m = np.take_along_axis(table(f"{margin}_x_m", 0.0), k, axis=1)[:, 0] - self.section.start_m
            out[f"{name}_x_m"] = np.where(has, x_m, 0.0)
        out["two_point_contact"] = count_over_zero("two_point_steps")
        out["loss_of_contact"] = count_over_zero("loss_of_contact_steps")
        out["peak_p0_mpa"] = np.where(has, np.max(table("max_p0_pa", -np.inf), axis=1) / 1e6, 0.0)
        out["min_creepage"] = np.where(has, np.min(table("min_creepage", np.inf), axis=1), 0.0)
        out["max_creepage"] = np.where(has, np.max(table("max_creepage", -np.inf), axis=1), 0.0)
        return {name: out.get(name, np.zeros(len(members_of))) for name in DIAGNOSTIC_NAMES}

    def profile_metrics(self, profile_m, initial_m):
        """Every metric of every variant's profile (variants x points), one value per variant."""
        z = np.atleast_2d(profile_m)
        gradient = metrics.dutch_gradient_mrad(z, self.dx_m)
        gradient_limit = self.gradient_limits_mrad
        return {
            "vertical_deviation_mm": metrics.vertical_deviation_mm(z, self.dx_m),
            "versine_mm": metrics.versine_mm(z, self.dx_m, base_m=min(1.0, self.section.length_m)),
            "max_gradient_mrad": gradient,
            "ramp_angle_change_mrad": metrics.ramp_angle_change_mrad(z, self.dx_m),
            "quality_index": gradient / gradient_limit,
            "mean_wear_mm": 1e3 * np.mean(initial_m - z, axis=1),
        }

    def next_step_mgt(self, per_mgt, done_mgt):
        total, step = self.config.study.total_mgt, self.config.numerics.wear_step_mgt
        remaining = total - done_mgt
        if self.config.study.step_mode == "max_depth":
            peak = float(np.max(np.abs(per_mgt)))
            if peak > 0:
                step = min(step, self.config.study.max_step_depth_m / peak)
        return min(step, remaining)
