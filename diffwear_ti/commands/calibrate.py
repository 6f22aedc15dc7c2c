"""``diffwear calibrate CONFIG MEASUREMENTS... --out DIR``: the config's [calibrate] parameters fitted to
measured profiles at welds (answers.calibrate), and what it writes (report.calibration)."""

import sys
from pathlib import Path

from ..answers.calibrate import (
    calibrate,
    calibration_base,
    check_parameters_read,
    implausible_relief,
    profile_fits,
    run_plan_of,
    start_values,
)
from ..answers.measurements import check_measurements, measured_welds
from ..config.calibration import read_calibration
from ..config.data import resolve_paths
from ..config.study_config import Config, read_toml
from ..core.errors import ParameterError
from ..core.files import csv_files_of, readable_regular_file
from ..core.log import say
from ..physics.profile_files import read_once
from ..report.calibration import (
    plot_calibration,
    summary_lines,
    write_calibration_csv,
    write_calibration_toml,
    write_profiles_csv,
)
from ..report.figures import plot_all
from ..runs import runner
from ..runs.workflow import Workflow
from .exit_codes import EXIT_RUNAWAY


def read_calibration_inputs(config, measurements):
    """(config data, options, parameters, welds, base data, source), every input checked before anything runs:
    the table, the measurements against the section and their traverses, and the first round's variants."""
    data = resolve_paths(read_toml(config), Path(config).resolve().parent)
    source = str(config)
    data, options, parameters = read_calibration(data, source)
    welds = measured_welds(measurements)
    base = calibration_base(data, welds)
    check_measurements(welds, Config.from_dict(base, source=source))
    check_parameters_read(base, welds, parameters, source)
    first_round = run_plan_of(base, welds, start_values(base, parameters, source), source)
    try:
        estimate = runner.check(first_round, source)
    except ParameterError as err:
        if err.key != "study.total_mgt":
            raise
        latest = max((p for w in welds for p in w.profiles), key=lambda p: p.mgt)
        raise ParameterError(
            "MEASUREMENTS",
            f"its {latest.mgt:g} MGT, the last measured, is how far a calibration runs: {err.reason}",
            str(latest.path),
        ) from None
    return data, options, parameters, welds, base, source, estimate


def cmd_calibrate(config, measurements, out="diffwear_calibration", overwrite=False, arch="cpu", threads=None) -> int:
    """``diffwear calibrate``: the [calibrate] parameters of ``config`` (a TOML file) fitted to ``measurements``
    (per weld its traverse and profiles, or folders of them), written to ``out``; the exit status. The config and
    the measurement files are checked first (a pipe among them would hang the reader), and refused where ``out``
    holds one of them under a name the calibration writes."""
    inputs = [readable_regular_file(config, "<file>"), *csv_files_of(measurements, "MEASUREMENTS")]
    Workflow("calibrate", out, inputs=inputs, overwrite=overwrite).check_folder()
    with read_once():  # the traverses and profiles checked are those the fit runs: each file read once
        return calibrate_and_write(config, measurements, out, overwrite, arch, threads)


def calibrate_and_write(config, measurements, out, overwrite, arch, threads):
    data, options, parameters, welds, _, source, estimate = read_calibration_inputs(config, measurements)
    inputs = (
        [config]
        + [path for w in welds for path in (w.hardness_csv, w.geometry_csv) if path]
        + [p.path for w in welds for p in w.profiles]
    )
    flow = Workflow("calibrate", Path(out), inputs=inputs, overwrite=overwrite, arch=arch, threads=threads)
    flow.check(estimate)
    backend = flow.start_taichi()
    say(
        f"{source}: calibrating {', '.join(p.key for p in parameters)} on {len(welds)} weld(s); "
        f"{len(welds) * (len(parameters) + 1)} variant(s) a round; backend {backend}"
    )
    fit, fitted = calibrate(data, welds, parameters, options, source, log=say)
    fits = profile_fits(fitted, welds)
    implausible = implausible_relief(fits, welds, fit.estimates)
    if implausible:
        raise ParameterError("MEASUREMENTS", implausible[1], str(implausible[0]))
    flow.open(Path(config).read_text(encoding="utf-8"))  # the config as given, its comments kept
    flow.write("result.npz", fitted.save)
    paths = [
        flow.write("calibration.csv", lambda path: write_calibration_csv(path, fit, parameters)),
        flow.write("calibration_profiles.csv", lambda path: write_profiles_csv(path, fits)),
        flow.write("calibration.toml", lambda path: write_calibration_toml(path, data, welds, parameters, fit)),
    ]
    paths += flow.record(plot_calibration(flow.out, fitted, welds) + plot_all(fitted, flow.out))
    say("wrote " + ", ".join(p.name for p in paths))
    for line in summary_lines(fit, parameters, fits):
        print(line, file=sys.stderr)
    stopped = [n for n, cause in zip(fitted.variant_names, fitted.diagnostics["runaway_cause"][-1]) if cause > 0]
    if stopped:
        say(
            f"at the fitted values {', '.join(stopped)} ran away from the model's validity: the fit is no result "
            f"(exit 3)"
        )
        return EXIT_RUNAWAY
    return 0
