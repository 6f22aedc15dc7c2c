"""The one runner: a plan's inputs checked once, then its groups run in this process (one after another) or
on a Dask cluster, and the parts put together in the order of the combinations.

The command line, :func:`run_configs` and the envelope all run through here: :func:`check` before anything
is written, :func:`run` after. The wear loop itself (:func:`diffwear_ti.study.run.run_study`) never checks
or dispatches.
"""

from __future__ import annotations

from pathlib import Path

from ..config.study_config import Config
from ..core.log import say
from ..results.combine import in_study_order
from ..results.result import StudyResult
from ..study.progress import ProgressBar
from ..study.run import run_study
from .distributed import run_on_cluster
from .preflight import RunEstimate, preflight
from .sweep import Plan, plan, single_group


def check(run_plan: Plan, source=None, memory_limit_bytes=None) -> RunEstimate:
    """Every group of the plan checked (:func:`diffwear_ti.runs.preflight.preflight`); its estimate."""
    return preflight(run_plan.groups, source, memory_limit_bytes=memory_limit_bytes)


def group_folder(checkpoint_dir, run_plan: Plan, group: int):
    """Where a group's steps are checkpointed: the folder itself for a one-group plan."""
    if checkpoint_dir is None:
        return None
    return Path(checkpoint_dir) / f"group_{group:03d}" if len(run_plan.groups) > 1 else Path(checkpoint_dir)


def run(
    run_plan: Plan,
    checkpoint_dir=None,
    resume=False,
    progress=None,
    client=None,
    unit_variants=None,
    arch="cpu",
    threads=None,
    log=say,
    stop_after_steps=None,
    freeze=None,
) -> StudyResult:
    """Run a checked plan: every group in turn in this process, or as work units on the cluster of ``client``
    (:mod:`diffwear_ti.runs.distributed`; ``unit_variants`` variants a unit), with the same result.

    progress: True for one progress bar over all groups, or a callable(step, mgt, total_mgt, elapsed_s) per
    group. stop_after_steps and freeze: as :func:`diffwear_ti.study.run.run_study` (in this process only)."""
    if client is not None:
        return run_on_cluster(
            run_plan,
            client,
            checkpoint_dir=checkpoint_dir,
            resume=resume,
            unit_variants=unit_variants,
            progress=progress is True,
            log=log,
            arch=arch,
        )
    bar = ProgressBar(run_plan.total_mgt) if progress is True else None
    parts, order, offset = [], [], 0.0
    try:
        for g, group in enumerate(run_plan.groups):
            folder = group_folder(checkpoint_dir, run_plan, g)
            parts.append(
                run_study(
                    group.base,
                    variant_configs=group.variant_configs,
                    checkpoint_dir=folder,
                    resume=resume,
                    progress=bar.part(offset) if bar is not None else progress,
                    arch=arch,
                    threads=threads,
                    log=log,
                    stop_after_steps=stop_after_steps,
                    freeze=freeze,
                )
            )
            offset += group.total_mgt
            order += group.indices
    finally:
        if bar is not None:
            bar.close()
    return in_study_order(parts, order, run_plan.swept)


def run_configs(data, source=None, memory_limit_bytes=None, **run_kwargs) -> StudyResult:
    """Check and run a config: a dict of TOML tables (its sweep and cases expanded; variants that can share
    kernel launches grouped) or a :class:`Config`. Keywords as :func:`run`; memory_limit_bytes: refuse a run
    estimated to need more (default: the memory available)."""
    run_plan = single_group(data) if isinstance(data, Config) else plan(data, source)
    check(run_plan, source, memory_limit_bytes)
    return run(run_plan, **run_kwargs)
