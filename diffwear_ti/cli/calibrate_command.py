"""``diffwear calibrate CONFIG MEASUREMENTS... --out DIR``: the config's [calibrate] parameters fitted to
measured profiles at welds (answers.calibrate), and what it writes (report.calibration)."""

import sys
from pathlib import Path

from ..answers.calibrate import calibrate, calibration_base, implausible_relief, profile_fits, run_plan_of, start_values
from ..answers.measurements import check_measurements, measured_welds
from ..config.calibration import read_calibration
from ..config.study_config import Config, read_toml
from ..core.atomic import atomic_write_text
from ..core.errors import ParameterError
from ..report.calibration import (
    plot_calibration,
    summary_lines,
    write_calibration_csv,
    write_calibration_toml,
    write_profiles_csv,
)
from ..physics.profile_files import read_once
from ..report.figures import plot_all
from ..results.outputs import check_out_folder, open_out_folder, record_outputs, writes_config
from ..runs import runner
from ..config.data import resolve_paths
from ..runs.preflight import check_free_disk
from ..core.log import say
from .exit_codes import EXIT_RUNAWAY


def read_calibration_inputs(args):
    """(config data, options, parameters, welds, base data, source), every input checked before anything runs:
    the table, the measurements against the section and their traverses, and the first round's variants."""
    data = resolve_paths(read_toml(args.config), Path(args.config).resolve().parent)
    source = str(args.config)
    data, options, parameters = read_calibration(data, source)
    welds = measured_welds(args.measurements)
    base = calibration_base(data, welds)
    check_measurements(welds, Config.from_dict(base, source=source))
    first_round = run_plan_of(base, welds, start_values(base, parameters, source), source)
    try:
        estimate = runner.check(first_round, source)
    except ParameterError as err:
        if err.key != "study.total_mgt":
            raise
        latest = max((p for w in welds for p in w.profiles), key=lambda p: p.mgt)
        raise ParameterError("MEASUREMENTS", f"its {latest.mgt:g} MGT, the last measured, is how far a calibration "
                             f"runs: {err.reason}", str(latest.path)) from None
    return data, options, parameters, welds, base, source, estimate


def cmd_calibrate(args, start_taichi):
    with read_once():  # the traverses and profiles checked are those the fit runs: each file read once
        return calibrate_and_write(args, start_taichi)


def calibrate_and_write(args, start_taichi):
    data, options, parameters, welds, _, source, estimate = read_calibration_inputs(args)
    for warning in estimate.warnings:
        say(f"warning: {warning}")
    out = Path(args.out)
    inputs = [args.config] + [path for w in welds for path in (w.hardness_csv, w.geometry_csv) if path] + [
        p.path for w in welds for p in w.profiles]
    check_out_folder(out, overwrite=args.overwrite, command="calibrate", inputs=inputs)
    check_free_disk(estimate, out)
    backend = start_taichi(args.arch, args.threads)
    print(f"diffwear: {source}: calibrating {', '.join(p.key for p in parameters)} on {len(welds)} weld(s); "
          f"{len(welds) * (len(parameters) + 1)} variant(s) a round; backend {backend}", file=sys.stderr)
    fit, fitted = calibrate(data, welds, parameters, options, source, log=say)
    fits = profile_fits(fitted, welds)
    implausible = implausible_relief(fits, welds, fit.estimates)
    if implausible:
        raise ParameterError("MEASUREMENTS", implausible[1], str(implausible[0]))
    open_out_folder(out, "calibrate", clear=args.overwrite, inputs=inputs)
    if writes_config(out, args.config):
        atomic_write_text(out / "config.toml", Path(args.config).read_text(encoding="utf-8"))
    fitted.save(out / "result.npz")
    paths = [write_calibration_csv(out / "calibration.csv", fit, parameters),
             write_profiles_csv(out / "calibration_profiles.csv", fits),
             write_calibration_toml(out / "calibration.toml", data, welds, parameters, fit)]
    paths += plot_calibration(out, fitted, welds) + plot_all(fitted, out)
    record_outputs(out, paths)
    print("diffwear: wrote " + ", ".join(p.name for p in paths), file=sys.stderr)
    for line in summary_lines(fit, parameters, fits):
        print(line, file=sys.stderr)
    stopped = [n for n, cause in zip(fitted.variant_names, fitted.diagnostics["runaway_cause"][-1]) if cause > 0]
    if stopped:
        print(f"diffwear: at the fitted values {', '.join(stopped)} ran away from the model's validity: the fit is "
              f"no result (exit 3)", file=sys.stderr)
        return EXIT_RUNAWAY
    return 0
