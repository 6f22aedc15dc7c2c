"""The ``diffwear`` command line.

    diffwear run [CONFIG.toml] [--out DIR] [--resume | --overwrite] [--strict] [--arch cpu|cuda|auto]
                 [--threads N] [--memory-limit-gb G] [--workers N | --scheduler ADDRESS] [--unit-variants K]
    diffwear assess CONFIG.toml WELDS... [--out DIR] [the flags of run]
    diffwear envelope [CONFIG.toml] [--out DIR] [--resume | --overwrite] [--arch ...] [--threads N]
    diffwear plot RESULT.npz [--out DIR]
    diffwear export RESULT.npz --netcdf FILE
    diffwear info

Order of a run: the config is read and every combination of every sweep group checked, the flags and the
output folder are checked, then Taichi starts, and only then is anything written. Exit status: 0 done,
2 a bad config, file or flag (the message names the file and the key), 3 with --strict when a variant ran
away (loss of contact, two-point contact, surface plastic flow, growth faster than the bound), 130
interrupted (the completed wear steps are checkpointed: ``--resume`` continues).
"""

import argparse
import copy
import os
import sys
from pathlib import Path

from .config.parameters import ParameterError, read_toml

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

EXIT_BAD_INPUT, EXIT_RUNAWAY, EXIT_INTERRUPTED = 2, 3, 130


def default_study_data():
    """The built-in default study: the paper's Figure 14 case, lambda = 70 mm, Delta = 140 HV, mixed
    passenger and freight loco traffic, 50 MGT."""
    from .config.parameters import preset

    data = preset().to_dict()
    data["variant"] = [dict(name="weld_repair_lambda70_delta140", hardness_model="weld_repair",
                            variation_length_m=0.07, magnitude_hv=140.0, repair_length_m=0.03)]
    data["study"] = dict(total_mgt=50.0)
    return data


def read_study(path):
    """(data, source) of a config file (CSV paths made relative to its folder), or of the default study."""
    from .runs.preflight import resolve_paths

    if not path:
        return default_study_data(), "built-in default study"
    data = read_toml(path)
    return resolve_paths(data, Path(path).resolve().parent), str(path)


def run_text(data):
    """The config.toml of a run: every key of the base config with its defaults filled in, then the sweep (or
    the envelope's table)."""
    from .config.parameters import Config, toml_text

    extra = ("case", "sweep", "envelope")
    base = {k: v for k, v in copy.deepcopy(data).items() if k not in extra}
    text = Config.from_dict(base).to_dict()
    for table in extra:
        if data.get(table):
            text[table] = data[table]
    return toml_text(text)


def start_taichi(arch, threads):
    from .engine.backend import init_taichi

    try:
        return init_taichi(arch, threads=threads)
    except (RuntimeError, ValueError) as err:
        raise ParameterError("--arch", f"{arch}: Taichi could not start on it ({str(err).splitlines()[0]})") from None


def cmd_run(args):
    data, source = read_study(args.config)
    return run_and_write(args, data, source)


def cmd_assess(args):
    from .answers.assess import assessment_data, weld_files, write_assessment

    data, source = read_study(args.config)
    welds = weld_files(args.welds)
    data = assessment_data(data, welds, source)
    return run_and_write(args, data, source, after=lambda result, out: write_assessment(result, welds, out))


def run_and_write(args, data, source, after=None):
    """A study from its config data through the checks, the run and every output; ``after(result, out)`` writes
    a command's own outputs and returns their paths."""
    from .study.checkpoint import atomic_write_text
    from .report.figures import plot_all
    from .results.outputs import check_out_folder, clear_run_outputs
    from .report.summary import runaway, summary_lines
    from .runs.sweep import plan, run_configs
    from .runs.preflight import preflight

    run_plan = plan(data, source)
    on_cluster = check_cluster_flags(args)
    limit = None if args.memory_limit_gb is None else 1e9 * args.memory_limit_gb
    estimate = preflight(run_plan.checks(), source, memory_limit_bytes=limit)
    out = Path(args.out)
    check_out_folder(out, resume=args.resume, overwrite=args.overwrite)
    checkpoint = out / "checkpoint"
    if args.resume:
        check_resumable(run_plan, checkpoint, on_cluster=on_cluster)
    client = open_cluster(args) if on_cluster else None
    try:
        if client is None:
            backend = start_taichi(args.arch, args.threads)
            where = f"backend {backend}, {args.threads or os.cpu_count()} thread(s)"
        else:
            where = f"{len(client.nthreads())} worker(s) on {args.arch}, dashboard {client.dashboard_link}"
        if args.overwrite and not args.resume:
            clear_run_outputs(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "config.toml", run_text(data))
        print(f"diffwear: {source}: {run_plan.n_variants} variant(s) in {len(run_plan.groups)} group(s), "
              f"{run_plan.configs[0].study.total_mgt:g} MGT, {estimate.passages} passages, about "
              f"{estimate.memory_bytes / 1e9:.2g} GB; {where}", file=sys.stderr)
        try:
            result = run_configs(data, source, run_plan=run_plan, checkpoint_dir=checkpoint, resume=args.resume,
                                 progress=True, checked=True, client=client, unit_variants=args.unit_variants,
                                 arch=args.arch, log=lambda message: print(f"diffwear: {message}", file=sys.stderr))
        except KeyboardInterrupt:
            return interrupted(checkpoint)
    finally:
        if client is not None:
            from .runs.distributed import close

            close(client)
    result.save(out / "result.npz")
    paths = plot_all(result, out) + (after(result, out) if after else [])
    t = result.timings
    print(f"diffwear: done in {t.get('wall_s', 0):.1f} s (kernels {t.get('kernel_s', 0):.1f} s); wrote "
          f"{out / 'result.npz'}, " + ", ".join(p.name for p in paths), file=sys.stderr)
    for line in summary_lines(result):
        print(line, file=sys.stderr)
    if args.strict and runaway(result):
        print("diffwear: --strict: a variant ran away (above)", file=sys.stderr)
        return EXIT_RUNAWAY
    return 0


def cmd_envelope(args):
    from .study.checkpoint import atomic_write_text
    from .answers.envelope import read_envelope, scan_configs, search, summary_lines, write_envelope_csv
    from .report.figures import plot_envelope
    from .results.outputs import check_out_folder, clear_run_outputs
    from .config.parameters import Config
    from .study.wear_loop import run_study
    from .runs.preflight import preflight

    data, source = read_study(args.config)
    data, env = read_envelope(data, source)
    config = Config.from_dict(data, source=source)
    _, base, members, _ = scan_configs(config, env)
    limit = None if args.memory_limit_gb is None else 1e9 * args.memory_limit_gb
    estimate = preflight([(base, members)], source, memory_limit_bytes=limit)
    out = Path(args.out)
    check_out_folder(out, resume=args.resume, overwrite=args.overwrite)
    if args.resume:
        check_resumable_rounds(out / "checkpoint", base, members)
    backend = start_taichi(args.arch, args.threads)
    if args.overwrite and not args.resume:
        clear_run_outputs(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config.toml", run_text({**data, "envelope": env.to_dict()}))
    print(f"diffwear: {source}: envelope over {len(env.magnitudes_hv)} Delta, lambda "
          f"{1e3 * env.min_variation_length_m:g}-{1e3 * env.max_variation_length_m:g} mm to "
          f"{1e3 * env.length_tolerance_m:g} mm, {env.service_life_mgt:g} MGT; scan of {estimate.passages} passages; "
          f"backend {backend}", file=sys.stderr)

    def run_round(k, round_base, round_members, freeze):
        return run_study(round_base, variant_configs=round_members, checkpoint_dir=out / "checkpoint" / f"round_{k:03d}",
                         resume=args.resume, freeze=freeze, progress=True, checked=k == 0,
                         memory_limit_bytes=limit)

    try:
        lines, scan_result, _, stats = search(config, env, run_round,
                                              log=lambda message: print(f"diffwear: {message}", file=sys.stderr))
    except KeyboardInterrupt:
        return interrupted(out / "checkpoint")
    scan_result.save(out / "scan_result.npz")
    paths = [write_envelope_csv(lines, env, out / "envelope.csv")] + plot_envelope(lines, env, stats, out)
    print("diffwear: wrote " + ", ".join(p.name for p in paths) + ", scan_result.npz", file=sys.stderr)
    for line in summary_lines(lines, env):
        print(line, file=sys.stderr)
    return 0


def interrupted(checkpoint):
    """Ctrl-C during a run: one line that says where the completed steps are; exit 130."""
    print(f"\ndiffwear: interrupted; the completed wear steps are in {checkpoint}: run again with --resume to "
          f"continue", file=sys.stderr)
    return EXIT_INTERRUPTED


def check_resumable_rounds(checkpoint, base, members):
    """Refuse a --resume of an envelope whose scan was run with other configs, before anything is written."""
    from .study.checkpoint import Checkpoint

    Checkpoint(checkpoint / "round_000", [c.to_dict() for c in members]).check_configs()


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
    from .runs.distributed import require_dask

    require_dask("--workers" if args.workers is not None else "--scheduler")
    return True


def open_cluster(args):
    from .runs.distributed import local_cluster, scheduler_client

    if args.workers is not None:
        return local_cluster(args.workers, threads_per_worker=args.threads)
    return scheduler_client(args.scheduler)


def check_resumable(run_plan, checkpoint, on_cluster=False):
    """Refuse a --resume whose checkpoint was made with other configs or by the other kind of run (in one
    process, on a cluster), before anything is written."""
    from .study.checkpoint import Checkpoint
    from .runs.distributed import check_resumable_on_cluster, recorded_unit_sizes

    if on_cluster:
        return check_resumable_on_cluster(run_plan, checkpoint)
    if recorded_unit_sizes(checkpoint) is not None:
        raise ParameterError("--resume", "the checkpoint was written by a run on a cluster: resume it with "
                             "--workers or --scheduler", str(checkpoint))
    for g, (_, members, _) in enumerate(run_plan.groups):
        folder = checkpoint / f"group_{g:03d}" if len(run_plan.groups) > 1 else checkpoint
        Checkpoint(folder, [c.to_dict() for c in members]).check_configs()


def cmd_plot(args):
    from .report.figures import plot_all
    from .results.outputs import check_out_folder
    from .study.wear_loop import StudyResult

    result = StudyResult.load(args.result)
    out = Path(args.out) if args.out else Path(args.result).parent
    check_out_folder(out, overwrite=True)
    paths = plot_all(result, out)
    print("diffwear: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    return 0


def cmd_export(args):
    from .results.labelled import write_netcdf
    from .results.outputs import check_out_folder
    from .study.wear_loop import StudyResult

    result = StudyResult.load(args.result)
    target = Path(args.netcdf)
    check_out_folder(target.parent if str(target.parent) else Path("."), overwrite=True)
    write_netcdf(result, target)
    print(f"diffwear: wrote {target} ({len(result.variant_names)} variant(s), {result.mgt.size} step(s))",
          file=sys.stderr)
    return 0


def cmd_info(args):
    import platform

    import numpy
    import taichi as ti

    from . import __version__
    from .engine.backend import nvidia_driver_present

    backend = start_taichi(args.arch, args.threads)
    driver = nvidia_driver_present()
    try:
        built_with_cuda = bool(ti._lib.core.with_cuda())
    except Exception:  # pragma: no cover - private API moved
        built_with_cuda = False
    print(f"diffwear_ti {__version__}")
    print(f"python {platform.python_version()}, numpy {numpy.__version__}, taichi {ti.__version__}")
    print(f"backend in use: {backend} (asked for {args.arch}), cpu threads: {args.threads or os.cpu_count()}")
    print(f"gpu: NVIDIA driver {'found' if driver else 'not found'}; taichi built with CUDA: "
          f"{'yes' if built_with_cuda else 'no'}; in use: {'yes' if backend == 'cuda' else 'no'}")
    return 0


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def add_output_flags(command, default_out, what="run", resume_help="continue (or extend) the run",
                     too_big="a run that needs"):
    """--out, --resume/--overwrite and --memory-limit-gb: the flags of every command that runs studies."""
    command.add_argument("--out", default=default_out, help=f"output folder (default: ./{default_out})")
    again = command.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help=f"{resume_help} whose checkpoint is in --out")
    again.add_argument("--overwrite", action="store_true", help=f"replace the {what} already in --out")
    command.add_argument("--memory-limit-gb", type=positive_float, default=None,
                         help=f"refuse {too_big} more memory (default: the memory available)")


def add_run_flags(command, default_out="diffwear_out"):
    """The flags of a command that runs a study and writes its outputs (run, assess)."""
    add_output_flags(command, default_out)
    command.add_argument("--strict", action="store_true", help="exit 3 when a variant runs away (see the summary)")
    cluster = command.add_mutually_exclusive_group()
    cluster.add_argument("--workers", type=positive_int, default=None,
                         help="run the variants as work units on a local Dask cluster of N worker processes "
                              "(--threads: threads per worker, default cores / N)")
    cluster.add_argument("--scheduler", default=None, metavar="ADDRESS",
                         help="run the variants as work units on the Dask cluster of this scheduler "
                              "(e.g. tcp://10.0.0.5:8786)")
    command.add_argument("--unit-variants", type=positive_int, default=None,
                         help="variants per work unit on a cluster (default: enough passages to keep a worker busy)")


def parser():
    top = argparse.ArgumentParser(prog="diffwear", description="Differential rail wear along the running surface.")
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a study (default: the built-in Figure 14 case) and write its outputs")
    run.add_argument("config", nargs="?", help="study config (TOML); omitted: the built-in default study")
    add_run_flags(run)
    plot = sub.add_parser("plot", help="the figures and tables again from a saved result")
    plot.add_argument("result", help="result.npz written by 'diffwear run'")
    plot.add_argument("--out", default=None, help="output folder (default: the result's folder)")
    assess = sub.add_parser("assess", help="weld life from measured hardness traverses: every weld one variant")
    assess.add_argument("config", help="config (TOML): track, traffic, service life (study.total_mgt), limits")
    assess.add_argument("welds", nargs="+", metavar="WELDS",
                        help="hardness CSVs (position mm from the weld centre, HV), or folders of them; a "
                             "NAME_geometry.csv beside NAME.csv is that weld's measured profile")
    add_run_flags(assess, default_out="diffwear_assess")
    envelope = sub.add_parser("envelope", help="the acceptance envelope: per Delta, the longest lambda within every "
                                                "limit through the service life ([envelope] table)")
    envelope.add_argument("config", nargs="?", help="config (TOML) with one weld-repair [[variant]] and an "
                                                    "[envelope] table; omitted: the built-in default study")
    add_output_flags(envelope, "diffwear_envelope", what="envelope", resume_help="continue the envelope",
                     too_big="a search whose scan needs")
    export = sub.add_parser("export", help="a saved result as NetCDF (labelled: step, variant, x; units; config)")
    export.add_argument("result", help="result.npz written by 'diffwear run'")
    export.add_argument("--netcdf", required=True, metavar="FILE", help="the NetCDF file to write")
    info = sub.add_parser("info", help="backend, threads, versions, whether a GPU is used")
    for p in (run, assess, envelope, info):
        p.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
        p.add_argument("--threads", type=positive_int, default=None)
    return top


def import_engine():
    """Import Taichi and the engine's kernel modules with Ctrl-C held back (backend.held_interrupts): an
    interrupt inside Taichi's extension module's initialisation turns into an ImportError ("initialization
    failed"), and one while a ``ti.func`` is being defined is swallowed by Taichi; held back, it arrives just
    after, as a KeyboardInterrupt. ``taichi.lang.matrix_ops`` is a module of Taichi's own functions that
    Taichi would otherwise import in the middle of the first compile."""
    from .engine.backend import held_interrupts

    with held_interrupts():
        import taichi  # noqa: F401
        import taichi.lang.matrix_ops  # noqa: F401

        from .engine import dynamics  # noqa: F401
        from .study import wear_loop  # noqa: F401


def main(argv=None):
    """The command line; every bad input ends here with exit 2 and one message, Ctrl-C with exit 130."""
    try:
        args = parser().parse_args(argv)
        import_engine()
        commands = {"run": cmd_run, "assess": cmd_assess, "envelope": cmd_envelope, "plot": cmd_plot,
                    "export": cmd_export, "info": cmd_info}
        return commands[args.command](args)
    except ParameterError as err:
        print(f"diffwear: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("\ndiffwear: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as stop:  # argparse: a bad flag (its message is printed) or --help
        return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
