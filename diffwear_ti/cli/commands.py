"""The commands of ``diffwear``, each from its arguments to its outputs and its exit status (the parser and
the start-up are in the package's ``__init__``)."""

import gc
import os
import platform
import sys
from pathlib import Path

import numpy
import taichi as ti

from ..answers.assess import assessment_data, weld_files
from ..answers.envelope import read_envelope_csv, scan_configs, search
from ..answers.posterior import read_posterior, with_draws
from ..config.calibration import DRAWS_TABLE, read_calibration
from ..config.envelope import read_envelope
from ..config.study_config import Config, preset, read_toml
from ..config.templates import FIGURE_14_VARIANT
from ..core.errors import ParameterError
from ..core.files import csv_files_of, readable_regular_file
from ..core.version import VERSION
from ..engine.backend import cuda_usable, nvidia_driver_present
from ..report.assessment import write_welds
from ..report.envelope import summary_lines as envelope_summary_lines
from ..report.envelope import plot_envelope, write_envelope_csv
from ..report.figure_workers import FigureWorkers
from ..report.figures import plot_all
from ..report.summary import runaway, summary_lines
from ..results.labelled import write_netcdf
from ..results.limits import acceptance_limits
from ..runs import runner
from ..runs.distributed import close, local_cluster, require_dask, scheduler_client
from ..config.data import resolve_paths
from ..runs.outputs import check_output_file, check_writable_folder
from ..runs.sweep import plan, single_group
from ..runs.workflow import Workflow, check_resumable, check_resumable_rounds, config_text, start_taichi
from ..core.log import say
from .calibrate_command import cmd_calibrate
from .passage_command import cmd_passage
from .exit_codes import EXIT_INTERRUPTED, EXIT_RUNAWAY
from .inputs import config_csv_files, optional_input, read_result



def default_study_data():
    """The built-in default study: the paper's Figure 14 case, lambda = 70 mm, Delta = 140 HV, mixed
    passenger and freight loco traffic, 50 MGT."""
    data = preset().to_dict()
    data["variant"] = [dict(FIGURE_14_VARIANT)]
    data["study"] = dict(total_mgt=50.0)
    return data


def read_study(path):
    """(data, source) of a config file (CSV paths made relative to its folder), or of the default study."""
    if not path:
        return default_study_data(), "built-in default study"
    data = read_toml(readable_regular_file(path, "<file>"))
    return resolve_paths(data, Path(path).resolve().parent), str(path)


def cmd_run(args):
    data, source = read_study(args.config)
    if "envelope" in data:
        raise ParameterError("[envelope]", f"is the table of 'diffwear envelope': run this config with 'diffwear "
                             f"envelope {args.config}'", source)
    return run_and_write(args, with_calibration(args, data, source), source)


def with_calibration(args, data, source):
    """The config data without its [calibrate] table, and where a posterior is given (``--calibration``, or the
    table's ``posterior``, relative to the config's folder) every variant once per parameter set drawn from it."""
    data, options, _ = read_calibration(data, source, required=False)
    posterior = args.calibration or options.posterior
    if not posterior:
        return data
    if not args.calibration and args.config:
        posterior = str(Path(args.config).resolve().parent / posterior)
    posterior = optional_input(posterior, "--calibration" if args.calibration else "calibrate.posterior")
    return with_draws(data, read_posterior(posterior), options.draws, options.seed)


def cmd_assess(args):
    data, source = read_study(args.config)
    given = csv_files_of(args.welds, "WELDS")  # every traverse checked before any is read
    welds = weld_files(args.welds)
    data = with_calibration(args, assessment_data(data, welds, source), source)
    envelope_csv = optional_input(args.envelope, "--envelope")
    envelope = read_envelope_csv(envelope_csv) if envelope_csv else None
    return run_and_write(args, data, source, after=lambda result, out: write_welds(result, welds, out, envelope),
                         inputs=[*given, envelope_csv])


def run_and_write(args, data, source, after=None, inputs=()):
    """A study from its config data through the checks, the run and every output; ``after(result, out)`` writes
    a command's own outputs and returns their paths and its lines for the summary. ``inputs``: the command's input
    files besides the config and the variants' CSVs, which the outputs never replace."""
    run_plan = plan(data, source)
    flow = Workflow.of(args, [*inputs, args.calibration, *config_csv_files(run_plan.configs)])
    on_cluster = check_cluster_flags(args)
    limit = None if args.memory_limit_gb is None else 1e9 * args.memory_limit_gb
    estimate = runner.check(run_plan, source, memory_limit_bytes=limit)
    text = config_text(data)
    flow.check(estimate, text)
    if args.resume:
        check_resumable(run_plan, flow.checkpoint, on_cluster=on_cluster)
    try:
        result = run_study_of(args, flow, run_plan, estimate, text, source, on_cluster)
        if result is None:
            return interrupted(flow.checkpoint)
        paths, own_lines = write_outputs(args, flow, result, after)
    except OSError as err:
        raise flow.write_error(err) from None
    t = result.timings
    say(f"done in {t.get('wall_s', 0):.1f} s (kernels {t.get('kernel_s', 0):.1f} s); wrote "
        f"{flow.out / 'result.npz'}, " + ", ".join(p.name for p in paths))
    for line in summary_lines(result) + own_lines:
        print(line, file=sys.stderr)
    if runaway(result) and not args.allow_runaway:
        say("a variant ran away and was stopped (above): exit 3 (--allow-runaway: exit 0)")
        return EXIT_RUNAWAY
    return 0


def write_outputs(args, flow, result, after):
    """result.npz, the command's own outputs and the figures and tables, each name recorded in the folder's
    manifest; (their paths but result.npz's, the command's own summary lines)."""
    flow.write("result.npz", result.save)
    own_paths, own_lines = after(result, flow.out) if after else ([], [])
    flow.record(own_paths)
    paths = flow.record(figure_pool(args).plot_all(result, flow.out)) + own_paths
    return paths, own_lines


def figure_pool(args) -> FigureWorkers:
    """The command's figure workers (started by the command line, ``args.figure_pool``), else none: the figures
    drawn in this process (run_and_write called from Python)."""
    return getattr(args, "figure_pool", None) or FigureWorkers(0)


def run_study_of(args, flow, run_plan, estimate, text, source, on_cluster):
    """Start Taichi (or the cluster), open the output folder with the run's config.toml (``text``), and run the
    study; its result, or None when Ctrl-C stopped it (the completed steps are checkpointed)."""
    client = open_cluster(args) if on_cluster else None
    try:
        if client is None:
            backend = flow.start_taichi()
            where = f"backend {backend}, {args.threads or os.cpu_count()} thread(s)"
        else:
            where = f"{len(client.nthreads())} worker(s) on {args.arch}, dashboard {client.dashboard_link}"
        flow.open(text, planned=["checkpoint"])
        say(f"{source}: {run_plan.n_variants} variant(s) in {len(run_plan.groups)} group(s), "
            f"{run_plan.configs[0].study.total_mgt:g} MGT, {estimate.passages} passages, about "
            f"{estimate.memory_bytes / 1e9:.2g} GB of memory and up to {estimate.disk_bytes / 1e9:.2g} GB of disk; "
            f"{where}")
        try:
            return runner.run(run_plan, checkpoint_dir=flow.checkpoint, resume=args.resume, progress=True,
                              client=client, unit_variants=args.unit_variants, arch=args.arch, log=say)
        except KeyboardInterrupt:
            return None
    finally:
        if client is not None:
            close(client)


def cmd_envelope(args):
    data, source = read_study(args.config)
    data, env = read_envelope(data, source, required=args.config is not None)
    data = with_calibration(args, data, source)
    draws = data.pop(DRAWS_TABLE, ())
    config = Config.from_dict(data, source=source)
    _, base, members, _ = scan_configs(config, env, draws, source=source)
    limit = None if args.memory_limit_gb is None else 1e9 * args.memory_limit_gb
    flow = Workflow.of(args, [args.calibration, *config_csv_files(members)], command="envelope")
    estimate = runner.check(single_group(base, members), source, memory_limit_bytes=limit)
    text = config_text({**data, "envelope": env.to_dict()})
    flow.check(estimate, text)
    if args.resume:
        check_resumable_rounds(flow.checkpoint, members)
    backend = flow.start_taichi()
    flow.open(text, planned=["checkpoint"])
    say(f"{source}: envelope over {len(env.magnitudes_hv)} Delta, lambda {1e3 * env.min_variation_length_m:g}-"
        f"{1e3 * env.max_variation_length_m:g} mm to {1e3 * env.length_tolerance_m:g} mm, {env.service_life_mgt:g} "
        f"MGT; scan of {estimate.passages} passages; backend {backend}")

    def run_round(k, round_base, round_members, freeze):
        round_plan = single_group(round_base, round_members)
        if k > 0:  # the scan (round 0) was checked above; a bisection round runs new candidates
            runner.check(round_plan, source, memory_limit_bytes=limit)
        return runner.run(round_plan, checkpoint_dir=flow.checkpoint / f"round_{k:03d}", resume=args.resume,
                          freeze=freeze, progress=True)

    try:
        lines, scan_result, _, stats = search(config, env, run_round, log=say, draws=draws)
        flow.write("scan_result.npz", scan_result.save)
        limits = acceptance_limits(members[0])
        paths = [flow.write("envelope.csv", lambda path: write_envelope_csv(lines, env, limits, path))]
        paths += flow.record(plot_envelope(lines, env, stats, flow.out))
    except KeyboardInterrupt:
        return interrupted(flow.checkpoint)
    except OSError as err:
        raise flow.write_error(err) from None
    say("wrote " + ", ".join(p.name for p in paths) + ", scan_result.npz")
    for line in envelope_summary_lines(lines, env, limits):
        print(line, file=sys.stderr)
    return 0


def interrupted(checkpoint):
    """Ctrl-C during a run: one line that says where the completed steps are; exit 130. The interrupted launch's
    Taichi argument packs sit in reference cycles with its frames: collected now, while Taichi runs, not at exit
    after Taichi's own teardown, where each one's __del__ prints a traceback."""
    gc.collect()
    print(f"\ndiffwear: interrupted; the completed wear steps are in {checkpoint}: run again with --resume to "
          f"continue", file=sys.stderr)
    return EXIT_INTERRUPTED


def check_cluster_flags(args) -> bool:
    """Whether the run goes to a Dask cluster (--workers, --scheduler); refuses flags that need one without it,
    and a cluster without the optional extra installed. Dask is imported only for a cluster run."""
    if args.workers is None and args.scheduler is None:
        if args.unit_variants is not None:
            raise ParameterError("--unit-variants", "splits a run into units for a cluster: give --workers or "
                                 "--scheduler with it")
        return False
    if args.scheduler is not None and args.threads is not None:
        raise ParameterError("--threads", "a scheduler's workers have the threads they were started with "
                             "(dask worker --nthreads)")
    require_dask("--workers" if args.workers is not None else "--scheduler")
    return True


def open_cluster(args):
    if args.workers is not None:
        return local_cluster(args.workers, threads_per_worker=args.threads)
    return scheduler_client(args.scheduler, timeout_s=args.scheduler_timeout)


def cmd_plot(args):
    result = read_result(args.result)
    own = Path(args.result).resolve().parent
    out = Path(args.out) if args.out else own
    flow = Workflow("plot", out, inputs=[args.result], overwrite=args.overwrite)
    if out.resolve() != own:  # its own folder is redrawn in place; another is checked as a run's would be
        flow.check_folder()
        flow.open()
    else:
        try:
            check_writable_folder(own)
        except ParameterError as err:
            raise ParameterError("--out", f"{err.reason}, and the figures are drawn beside the result unless --out "
                                 f"names another folder", args.result) from None
    paths = flow.record(plot_all(result, out))
    say("wrote " + ", ".join(str(p) for p in paths))
    return 0


def cmd_export(args):
    target = Path(args.netcdf)
    check_output_file(target, "--netcdf", overwrite=args.overwrite, inputs=[args.result])
    result = read_result(args.result)
    write_netcdf(result, target)
    say(f"wrote {target} ({len(result.variant_names)} variant(s), {result.mgt.size} step(s))")
    return 0


def cmd_info(args):
    backend = start_taichi(args.arch, args.threads)
    driver = nvidia_driver_present()
    cuda = backend == "cuda" or cuda_usable()  # no probe without a driver (Taichi's own warns of libcuda)
    print(f"diffwear_ti {VERSION}")
    print(f"python {platform.python_version()}, numpy {numpy.__version__}, taichi {ti.__version__}")
    print(f"backend in use: {backend} (asked for {args.arch}), cpu threads: {args.threads or os.cpu_count()}")
    print(f"gpu: NVIDIA driver {'found' if driver else 'not found'}; Taichi starts on CUDA: "
          f"{'yes' if cuda else 'no'}; in use: {'yes' if backend == 'cuda' else 'no'}")
    return 0


def cmd_calibrate_checked(args):
    """``diffwear calibrate``, its config and measurement files checked first (a pipe among them would hang the
    reader), and refused where --out holds one of them under a name the calibration writes."""
    inputs = [readable_regular_file(args.config, "<file>"), *csv_files_of(args.measurements, "MEASUREMENTS")]
    Workflow("calibrate", args.out, inputs=inputs, overwrite=args.overwrite).check_folder()
    return cmd_calibrate(args)


def cmd_passage_of_study(args):
    """``diffwear passage``: the config read as a run's (:func:`read_study`)."""
    return cmd_passage(args, read_study)


COMMANDS = {"calibrate": cmd_calibrate_checked, "run": cmd_run, "assess": cmd_assess, "envelope": cmd_envelope,
            "plot": cmd_plot, "export": cmd_export, "info": cmd_info, "passage": cmd_passage_of_study}
