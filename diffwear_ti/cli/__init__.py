"""The ``diffwear`` command line.

    diffwear run [CONFIG.toml] [--out DIR] [--resume | --overwrite] [--allow-runaway] [--arch cpu|cuda|auto]
                 [--threads N] [--memory-limit-gb G] [--workers N | --scheduler ADDRESS] [--unit-variants K]
                 [--figure-workers N]
    diffwear assess CONFIG.toml WELDS... [--envelope ENVELOPE.csv] [--out DIR] [the flags of run]
    diffwear envelope [CONFIG.toml] [--out DIR] [--resume | --overwrite] [--arch ...] [--threads N]
    diffwear plot RESULT.npz [--out DIR]
    diffwear export RESULT.npz --netcdf FILE [--overwrite]
    diffwear info
    diffwear calibrate CONFIG.toml MEASUREMENTS... [--out DIR] [--overwrite] [--arch ...] [--threads N]
    diffwear init [--template weld|envelope|assess|monte_carlo] [--overwrite] FILE
    diffwear passage CONFIG.toml [--vehicle NAME] [--variant NAME] --out DIR [--overwrite] [--arch ...] [--threads N]

Order of a run: the config is read and every combination of every sweep group checked, the flags and the
output folder are checked, then Taichi starts, and only then is anything written. Exit status: 0 done,
2 a bad config, file or flag (the message names the file and the key), 3 when a variant ran
away and was stopped (loss of contact, two-point contact, growth faster than the bound; --allow-runaway: 0), 130
interrupted (the completed wear steps are checkpointed: ``--resume`` continues).
"""

import argparse
import dataclasses
import inspect
import os
import sys

from ..commands.exit_codes import EXIT_BAD_INPUT, EXIT_INTERRUPTED
from ..commands.init import cmd_init
from ..commands.options import RunOptions
from ..commands.start import figure_workers, start_up
from ..config.templates import TEMPLATE_NAMES
from ..core.errors import ParameterError
from ..core.files import os_reason

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")  # the command's own lines say what runs (info: versions)

MAX_SCHEDULER_TIMEOUT_S = 600.0
"""The longest --scheduler-timeout: a scheduler that has not answered in ten minutes is not coming."""
THREADS_PER_CORE = 4
"""The most threads (--threads) or worker processes (--workers) a core: more only share it."""


def integer_at_least(lowest, what):
    """An argparse type: an integer of at least ``lowest``, refused as "must be ``what``"."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if value < lowest:
            raise argparse.ArgumentTypeError(f"must be {what}, got {value}")
        return value

    return parse


positive_int = integer_at_least(1, "a positive integer")
count = integer_at_least(0, "a count, 0 or more")


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def scheduler_timeout(text):
    value = positive_float(text)
    if value > MAX_SCHEDULER_TIMEOUT_S:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_SCHEDULER_TIMEOUT_S:g} s, got {text!r}")
    return value


def per_core_count(what, beyond=""):
    """An argparse type: a positive count of ``what`` (threads, processes), at most THREADS_PER_CORE a core of this
    machine; ``beyond``: what to do for more."""

    def parse(text):
        value = positive_int(text)
        most = THREADS_PER_CORE * (os.cpu_count() or 1)
        if value > most:
            raise argparse.ArgumentTypeError(
                f"{value} {what} on a machine of {os.cpu_count()} cores: at most {most} "
                f"({THREADS_PER_CORE} a core){beyond}"
            )
        return value

    return parse


def add_output_flags(
    command, default_out, what="run", resume_help="continue (or extend) the run", too_big="a run that needs"
):
    """--out, --resume/--overwrite and --memory-limit-gb: the flags of every command that runs studies."""
    command.add_argument("--out", default=default_out, help=f"output folder (default: ./{default_out})")
    again = command.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help=f"{resume_help} whose checkpoint is in --out")
    again.add_argument("--overwrite", action="store_true", help=f"replace the {what} already in --out")
    command.add_argument(
        "--memory-limit-gb",
        type=positive_float,
        default=None,
        help=f"refuse {too_big} more memory (default: the memory available)",
    )


def add_calibration_flag(
    command,
    what="every variant runs once per parameter set drawn from its fit "
    "([calibrate] draws, seed), and the MGT to each limit is reported as median "
    "and 5-95 %% (life_intervals.csv)",
):
    command.add_argument(
        "--calibration",
        default=None,
        metavar="CALIBRATION.csv",
        help=f"a calibration.csv of 'diffwear calibrate': {what}",
    )


def add_run_flags(command, default_out="diffwear_out"):
    """The flags of a command that runs a study and writes its outputs (run, assess)."""
    add_output_flags(command, default_out)
    add_calibration_flag(command)
    command.add_argument(
        "--allow-runaway",
        action="store_true",
        help="exit 0 even when a variant ran away and was stopped (default: exit 3; see the summary)",
    )
    command.add_argument("--strict", action="store_true", help=argparse.SUPPRESS)  # the default now; old scripts
    cluster = command.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers",
        type=per_core_count("worker processes", "; a larger cluster is reached with --scheduler"),
        default=None,
        help="run the variants as work units on a local Dask cluster of N worker processes "
        "(--threads: threads per worker, default cores / N)",
    )
    cluster.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the variants as work units on the Dask cluster of this scheduler (e.g. tcp://10.0.0.5:8786)",
    )
    command.add_argument(
        "--scheduler-timeout",
        type=scheduler_timeout,
        default=30.0,
        metavar="S",
        help=f"seconds to wait for the scheduler's handshake (default 30, at most {MAX_SCHEDULER_TIMEOUT_S:g})",
    )
    command.add_argument(
        "--unit-variants",
        type=positive_int,
        default=None,
        help="variants per work unit on a cluster (default: enough passages to keep a worker busy)",
    )
    command.add_argument(
        "--figure-workers",
        type=count,
        default=None,
        metavar="N",
        help="processes that start with the run and draw its figures after the study, at once (0: "
        "in this process; default: $DIFFWEAR_FIGURE_WORKERS, else 2 where there are 2 cores)",
    )


def add_passage_parser(sub):
    """``diffwear passage`` and its flags (but --arch and --threads, which every command that runs has)."""
    passage = sub.add_parser(
        "passage",
        help="the dynamics of one passage: each wheel's force, creepage and contact "
        "point from the weld, and the dipped-weld forces P1 and P2",
    )
    passage.add_argument("config", help="config (TOML): the track, the vehicles, the variants")
    passage.add_argument("--vehicle", default=None, metavar="NAME", help="the [[vehicle]] (default: the first)")
    passage.add_argument(
        "--variant",
        default=None,
        metavar="NAME",
        help="the [[variant]], or a sweep combination by its name (default: the first)",
    )
    passage.add_argument("--out", required=True, metavar="DIR", help="output folder")
    passage.add_argument("--overwrite", action="store_true", help="replace the passage already in --out")
    return passage


def add_run_parser(sub):
    """diffwear run: a study's config (or the built-in study) and the run flags."""
    run = sub.add_parser("run", help="run a study (default: the built-in Figure 14 case) and write its outputs")
    run.add_argument("config", nargs="?", help="study config (TOML); omitted: the built-in default study")
    add_run_flags(run)
    return run


def add_plot_parser(sub):
    """diffwear plot: a saved result's figures and tables again."""
    plot = sub.add_parser("plot", help="the figures and tables again from a saved result")
    plot.add_argument("result", help="result.npz written by 'diffwear run'")
    plot.add_argument("--out", default=None, help="output folder (default: the result's folder, redrawn in place)")
    plot.add_argument("--overwrite", action="store_true", help="replace another run's outputs in --out")
    return plot


def add_assess_parser(sub):
    """diffwear assess: a config and measured welds, the run flags."""
    assess = sub.add_parser("assess", help="weld life from measured hardness traverses: every weld one variant")
    assess.add_argument("config", help="config (TOML): track, traffic, service life (study.total_mgt), limits")
    assess.add_argument(
        "welds",
        nargs="+",
        metavar="WELDS",
        help="hardness CSVs (position mm from the weld centre, HV), or folders of them; a "
        "NAME_geometry.csv beside NAME.csv is that weld's measured profile",
    )
    assess.add_argument(
        "--envelope",
        default=None,
        metavar="ENVELOPE.csv",
        help="an envelope.csv of 'diffwear envelope': say where each weld's fitted lambda and Delta sit on it",
    )
    add_run_flags(assess, default_out="diffwear_assess")
    return assess


def add_envelope_parser(sub):
    """diffwear envelope: a config with an [envelope] table, its output flags."""
    envelope = sub.add_parser(
        "envelope",
        help="the acceptance envelope: per Delta, the longest lambda within every "
        "limit through the service life ([envelope] table)",
    )
    envelope.add_argument(
        "config",
        nargs="?",
        help="config (TOML) with one weld-repair [[variant]] and an "
        "[envelope] table; omitted: the built-in default study",
    )
    add_output_flags(
        envelope,
        "diffwear_envelope",
        what="envelope",
        resume_help="continue the envelope",
        too_big="a search whose scan needs",
    )
    add_calibration_flag(
        envelope,
        "each candidate's realisations draw their parameters from its fit (one a "
        "realisation; [calibrate] draws of them), and the envelope is found for their mean "
        "and 95th percentile",
    )
    return envelope


def add_export_parser(sub):
    """diffwear export: a saved result as NetCDF."""
    export = sub.add_parser("export", help="a saved result as NetCDF (labelled: step, variant, x; units; config)")
    export.add_argument("result", help="result.npz written by 'diffwear run'")
    export.add_argument("--netcdf", required=True, metavar="FILE", help="the NetCDF file to write (a new file)")
    export.add_argument("--overwrite", action="store_true", help="replace FILE if it is a file there already")
    return export


def add_calibrate_parser(sub):
    """diffwear calibrate: a config with a [calibrate] table and the measurements."""
    calibrate = sub.add_parser(
        "calibrate", help="fit the [calibrate] parameters (the wear law's) to profiles measured at welds after some MGT"
    )
    calibrate.add_argument("config", help="config (TOML): track, traffic, limits, and a [calibrate] table")
    calibrate.add_argument(
        "measurements",
        nargs="+",
        metavar="MEASUREMENTS",
        help="per weld NAME: NAME.csv (hardness traverse), NAME_geometry.csv (profile at 0 MGT; "
        "optional), two or more NAME_mgt_<T>.csv (profile after T MGT); or folders of them",
    )
    calibrate.add_argument(
        "--out", default="diffwear_calibration", help="output folder (default: ./diffwear_calibration)"
    )
    calibrate.add_argument("--overwrite", action="store_true", help="replace the calibration already in --out")
    return calibrate


def add_init_parser(sub):
    """diffwear init: a commented config of a case."""
    init = sub.add_parser("init", help="write a commented config of a case that runs as written (a new file)")
    init.add_argument(
        "--template",
        default=TEMPLATE_NAMES[0],
        choices=TEMPLATE_NAMES,
        help="weld: the paper's Figure 14 weld repair (default); envelope: a weld repair and its "
        "[envelope] table; assess: the track, traffic and limits for 'diffwear assess'; "
        "monte_carlo: traffic drawn per passage, a sweep over traffic.seed",
    )
    init.add_argument("--overwrite", action="store_true", help="replace FILE if it exists")
    init.add_argument("file", metavar="FILE", help="the config to write (TOML); must not exist")
    return init


def parser():
    top = argparse.ArgumentParser(prog="diffwear", description="Differential rail wear along the running surface.")
    sub = top.add_subparsers(dest="command", required=True)
    run, _, assess = add_run_parser(sub), add_plot_parser(sub), add_assess_parser(sub)
    envelope, _, calibrate = add_envelope_parser(sub), add_export_parser(sub), add_calibrate_parser(sub)
    passage = add_passage_parser(sub)
    info = sub.add_parser("info", help="backend, threads, versions, whether a GPU is used")
    add_init_parser(sub)
    for p in (run, assess, envelope, calibrate, passage, info):
        p.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
        p.add_argument(
            "--threads",
            type=per_core_count("threads"),
            default=None,
            help=f"CPU threads (default: the cores; at most {THREADS_PER_CORE} a core)",
        )
    return top


def call(command, args, figure_pool=None):
    """``command`` (a function of the commands layer) called with the parsed values: each of its parameters by
    the flag of its name, and ``options`` (run, assess) as the RunOptions of the flags of :func:`add_run_flags`."""
    parameters = inspect.signature(command).parameters
    values = {name: getattr(args, name) for name in parameters if hasattr(args, name)}
    if "options" in parameters:
        flags = {f.name: getattr(args, f.name) for f in dataclasses.fields(RunOptions) if hasattr(args, f.name)}
        values["options"] = RunOptions(**flags, figure_pool=figure_pool)
    return command(**values)


def main(argv=None):
    """The command line; every bad input ends here with exit 2 and one message, Ctrl-C with exit 130."""
    try:
        args = parser().parse_args(argv)
        if args.command == "init":  # writes a file: no Taichi, no engine
            return call(cmd_init, args)
        with figure_workers(args.command, getattr(args, "figure_workers", None)) as pool:  # forked before Taichi
            return call(start_up()[args.command], args, pool)
    except ParameterError as err:
        print(f"diffwear: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("\ndiffwear: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as stop:  # argparse: a bad flag (its message is printed) or --help
        return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT
    except OSError as err:  # a file the checks could not foresee (the disk filled, a folder removed meanwhile)
        where = f"{err.filename}: " if err.filename else ""
        print(f"diffwear: error: {where}{os_reason(err)}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
