"""``diffwear run [CONFIG]``: a study (the config's, or the built-in default study) through the checks, the run and
every output; :func:`run_and_write` is the way of every command that runs a study (run, assess)."""

import gc
import os
import sys

from ..core.errors import ParameterError
from ..core.log import say
from ..report.figure_workers import FigureWorkers
from ..report.summary import runaway, summary_lines
from ..runs import runner
from ..runs.distributed import close, local_cluster, require_dask, scheduler_client
from ..runs.sweep import plan
from ..runs.workflow import Workflow, check_resumable, config_text
from .configs import memory_limit_bytes, read_study, with_calibration
from .exit_codes import EXIT_INTERRUPTED, EXIT_RUNAWAY
from .inputs import config_csv_files
from .options import RunOptions


def cmd_run(config=None, options: RunOptions | None = None) -> int:
    """``diffwear run``: the study of ``config`` (a TOML file; None: the built-in default study) with ``options``
    (None: the defaults of ``diffwear run``); the exit status."""
    options = options or RunOptions()
    data, source = read_study(config)
    if "envelope" in data:
        raise ParameterError(
            "[envelope]",
            f"is the table of 'diffwear envelope': run this config with 'diffwear envelope {config}'",
            source,
        )
    data = with_calibration(data, source, options.calibration, config)
    return run_and_write("run", config, options, data, source)


def run_and_write(command, config, options: RunOptions, data, source, after=None, inputs=()):
    """A study from its config data through the checks, the run and every output; ``after(result, out)`` writes
    a command's own outputs and returns their paths and its lines for the summary. ``inputs``: the command's input
    files besides the config and the variants' CSVs, which the outputs never replace."""
    run_plan = plan(data, source)
    flow = Workflow(
        command,
        options.out,
        config,
        [*inputs, options.calibration, *config_csv_files(run_plan.configs)],
        options.resume,
        options.overwrite,
        options.arch,
        options.threads,
    )
    on_cluster = check_cluster_flags(options)
    estimate = runner.check(run_plan, source, memory_limit_bytes=memory_limit_bytes(options.memory_limit_gb))
    text = config_text(data)
    flow.check(estimate, text)
    if options.resume:
        check_resumable(run_plan, flow.checkpoint, on_cluster=on_cluster)
    try:
        result = run_study_of(options, flow, run_plan, estimate, text, source, on_cluster)
        if result is None:
            return interrupted(flow.checkpoint)
        paths, own_lines = write_outputs(options, flow, result, after)
    except OSError as err:
        raise flow.write_error(err) from None
    t = result.timings
    say(
        f"done in {t.get('wall_s', 0):.1f} s (kernels {t.get('kernel_s', 0):.1f} s); wrote "
        f"{flow.out / 'result.npz'}, " + ", ".join(p.name for p in paths)
    )
    for line in summary_lines(result) + own_lines:
        print(line, file=sys.stderr)
    if runaway(result) and not options.allow_runaway:
        say("a variant ran away and was stopped (above): exit 3 (--allow-runaway: exit 0)")
        return EXIT_RUNAWAY
    return 0


def write_outputs(options: RunOptions, flow, result, after):
    """result.npz, the command's own outputs and the figures and tables, each name recorded in the folder's
    manifest; (their paths but result.npz's, the command's own summary lines)."""
    flow.write("result.npz", result.save)
    own_paths, own_lines = after(result, flow.out) if after else ([], [])
    flow.record(own_paths)
    paths = flow.record((options.figure_pool or FigureWorkers(0)).plot_all(result, flow.out)) + own_paths
    return paths, own_lines


def run_study_of(options: RunOptions, flow, run_plan, estimate, text, source, on_cluster):
    """Start Taichi (or the cluster), open the output folder with the run's config.toml (``text``), and run the
    study; its result, or None when Ctrl-C stopped it (the completed steps are checkpointed)."""
    client = open_cluster(options) if on_cluster else None
    try:
        if client is None:
            backend = flow.start_taichi()
            where = f"backend {backend}, {options.threads or os.cpu_count()} thread(s)"
        else:
            where = f"{len(client.nthreads())} worker(s) on {options.arch}, dashboard {client.dashboard_link}"
        flow.open(text, planned=["checkpoint"])
        say(
            f"{source}: {run_plan.n_variants} variant(s) in {len(run_plan.groups)} group(s), "
            f"{run_plan.configs[0].study.total_mgt:g} MGT, {estimate.passages} passages, about "
            f"{estimate.memory_bytes / 1e9:.2g} GB of memory and up to {estimate.disk_bytes / 1e9:.2g} GB of disk; "
            f"{where}"
        )
        try:
            return runner.run(
                run_plan,
                checkpoint_dir=flow.checkpoint,
                resume=options.resume,
                progress=True,
                client=client,
                unit_variants=options.unit_variants,
                arch=options.arch,
                log=say,
            )
        except KeyboardInterrupt:
            return None
    finally:
        if client is not None:
            close(client)


def interrupted(checkpoint):
    """Ctrl-C during a run: one line that says where the completed steps are; exit 130. The interrupted launch's
    Taichi argument packs sit in reference cycles with its frames: collected now, while Taichi runs, not at exit
    after Taichi's own teardown, where each one's __del__ prints a traceback."""
    gc.collect()
    print(
        f"\ndiffwear: interrupted; the completed wear steps are in {checkpoint}: run again with --resume to continue",
        file=sys.stderr,
    )
    return EXIT_INTERRUPTED


def check_cluster_flags(options: RunOptions) -> bool:
    """Whether the run goes to a Dask cluster (--workers, --scheduler); refuses flags that need one without it,
    and a cluster without the optional extra installed. Dask is imported only for a cluster run."""
    if options.workers is None and options.scheduler is None:
        if options.unit_variants is not None:
            raise ParameterError(
                "--unit-variants", "splits a run into units for a cluster: give --workers or --scheduler with it"
            )
        return False
    if options.scheduler is not None and options.threads is not None:
        raise ParameterError(
            "--threads", "a scheduler's workers have the threads they were started with (dask worker --nthreads)"
        )
    require_dask("--workers" if options.workers is not None else "--scheduler")
    return True


def open_cluster(options: RunOptions):
    if options.workers is not None:
        return local_cluster(options.workers, threads_per_worker=options.threads)
    return scheduler_client(options.scheduler, timeout_s=options.scheduler_timeout)
