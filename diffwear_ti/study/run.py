"""run_study: the in-process wear loop, and nothing else.

Per step: the variants still running wear on their current profiles (one kernel launch for all their passages),
the step's MGT is chosen, the wear is taken off, the metrics are computed, and the step goes to the checkpoint.
The configs are taken as checked: :mod:`diffwear_ti.runs.runner` checks them (once) before anything runs, and
chooses between this loop and a cluster.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..config.study_config import Config
from ..core.errors import ParameterError
from ..core.log import say
from ..engine.backend import init_taichi, taichi_settings
from ..results.result import StudyResult
from ..results.schema import RUNAWAY_CAUSES
from .checkpoint import Checkpoint
from .history import History
from .progress import ProgressBar
from .wear_study import WearStudy


def run_study(
    config: Config,
    variant_configs=None,
    checkpoint_dir=None,
    resume=False,
    progress=None,
    arch="cpu",
    threads=None,
    stop_after_steps=None,
    log=say,
    freeze=None,
) -> StudyResult:
    """Run the wear loop of one group of variants that share kernel launches; returns a :class:`StudyResult`.

    variant_configs: one config per variant (default: ``config`` for each). checkpoint_dir: every completed step
    is saved there (:mod:`diffwear_ti.study.checkpoint`); with ``resume`` the verified steps found there are
    loaded and the run goes on after the last good one (the configs must agree, but for a larger total_mgt).
    progress: a callable(step, mgt, total_mgt, elapsed_s), or True for a progress bar on stderr.
    stop_after_steps: stop (as an interrupt would) after that many new steps. Taichi is initialised here if it
    is not yet (``arch``, ``threads``). log: where messages go (a callable of one string). freeze: a
    callable(mgt, metrics) of the run so far (MGT per step from 0; metric name -> [step, variant]) returning the
    variants to stop: from then on they carry no traffic and their profiles stay as they are (the others' bits
    do not change); the run ends early when every variant is stopped. Only with ``study.step_mode`` 'fixed_mgt'.
    """
    if freeze is not None and config.study.step_mode != "fixed_mgt":
        raise ParameterError(
            "study.step_mode",
            "stopping variants early needs 'fixed_mgt' steps (a 'max_depth' step is taken from all variants together)",
        )
    if taichi_settings() is None:
        init_taichi(arch, threads=threads)
    start = time.perf_counter()
    study = WearStudy(config, variant_configs=variant_configs)
    history = History.initial(study)
    checkpoint = open_checkpoint(study, history, checkpoint_dir, resume, log)
    bar = ProgressBar(config.study.total_mgt) if progress is True else None
    try:
        new_steps = 0
        while not finished(history, config, new_steps, stop_after_steps):
            if not wear_step(study, history, freeze):
                break
            if checkpoint is not None:
                checkpoint.write_step(history.steps, history.step_arrays(history.steps))
            new_steps += 1
            if bar or progress:
                (bar or progress)(history.steps, history.mgt[-1], config.study.total_mgt, time.perf_counter() - start)
    finally:
        if bar is not None:
            bar.close()
    study.record_timings(time.perf_counter() - start)
    return history.result(study, config)


def open_checkpoint(study, history, checkpoint_dir, resume, log):
    """The run's checkpoint (None without a folder); on ``resume`` its verified steps are in ``history``."""
    if not checkpoint_dir:
        return None
    checkpoint = Checkpoint(checkpoint_dir, [c.to_dict() for c in study.variant_configs])
    for step in checkpoint.load() if resume else []:
        history.append_arrays(step)
    for message in checkpoint.messages:
        log(message)
    if history.steps:
        study_table = study.config.study
        planned = (
            f" of {math.ceil(study_table.total_mgt / study.config.numerics.wear_step_mgt - 1e-9)}"
            if study_table.step_mode == "fixed_mgt"
            else ""
        )
        log(f"resuming from step {history.steps}{planned} ({history.mgt[-1]:g} of {study_table.total_mgt:g} MGT)")
    checkpoint.start(resume)
    return checkpoint


def finished(history, config, new_steps, stop_after_steps) -> bool:
    total = config.study.total_mgt
    return history.mgt[-1] >= total - 1e-9 * total or (stop_after_steps is not None and new_steps >= stop_after_steps)


def wear_step(study, history, freeze) -> bool:
    """One wear step of the variants still running, appended to ``history``; False when none is running. A
    variant that ran away (:func:`runaway_causes`) runs no more: its profile stays as that step left it."""
    stopped = history.runaway_causes(len(study.variant_configs))
    active = None
    if freeze is not None:
        active = ~np.asarray(freeze(np.array(history.mgt), history.metric_arrays()), dtype=bool)
    if stopped.any():
        active = (stopped == 0) if active is None else active & (stopped == 0)
    if active is not None and not active.any():
        return False
    profile = history.profiles[-1]
    per_mgt, diagnostics, fatigue = study.wear_per_mgt(profile, history.steps, active)
    step_mgt = study.next_step_mgt(per_mgt, history.mgt[-1])
    increment = per_mgt * step_mgt
    profile = profile - increment
    metrics = study.profile_metrics(profile, study.initial_profile_m)
    growth = (metrics["vertical_deviation_mm"] - history.metric_rows[-1]["vertical_deviation_mm"]) / step_mgt
    diagnostics["runaway_cause"] = runaway_causes(stopped, diagnostics, growth, study.variant_configs)
    history.append(history.mgt[-1] + step_mgt, profile, increment, metrics, diagnostics)
    if fatigue is not None:
        history.append_fatigue(fatigue, step_mgt, increment, study.config.fatigue.initiation_depth_m)
    return True


def runaway_causes(stopped, diagnostics, growth_mm_per_mgt, variant_configs):
    """Per variant, its runaway cause after a step (results.schema.RUNAWAY_CAUSES; 0: still valid): a variant
    stopped before keeps its cause; one that lost contact, touched at two points or grew faster than its
    ``study.max_growth_mm_per_mgt`` in the step stops now, with the first of these causes."""
    bound = np.array([c.study.max_growth_mm_per_mgt for c in variant_configs])
    found = {
        "loss_of_contact": diagnostics["loss_of_contact"] > 0,
        "two_point_contact": diagnostics["two_point_contact"] > 0,
        "growth": growth_mm_per_mgt > bound,
    }
    causes = np.zeros(len(variant_configs))
    for code, cause in reversed(list(enumerate(RUNAWAY_CAUSES, start=1))):
        causes = np.where(found[cause], code, causes)
    return np.where(stopped > 0, stopped, causes).astype(np.float64)
