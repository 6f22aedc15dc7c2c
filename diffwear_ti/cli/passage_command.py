"""``diffwear passage``: the dynamics of one passage (one vehicle over one variant's rail), its records, figure and
dipped-weld forces; the config checked as a run's, then the output folder, then Taichi, then the files."""

from __future__ import annotations

import sys

from ..config.calibration import read_calibration
from ..core.errors import ParameterError
from ..report.passage import plot_passage, summary_lines, write_passage_csv, write_passage_summary_csv
from ..runs.passage_run import check_passage, passage_config, run_passage
from ..runs.outputs import COMMAND_FILES
from ..runs.sweep import plan
from ..runs.workflow import Workflow
from .inputs import config_csv_files

OUTPUTS = COMMAND_FILES["passage"]


def passage_of(args, read_study):
    """(the passage's config, its source): the config file's [[variant]] (or sweep combination) named by
    ``--variant`` and its vehicle named by ``--vehicle`` (each: the first where not given)."""
    data, source = read_study(args.config)
    data = {k: v for k, v in read_calibration(data, source, required=False)[0].items() if k != "envelope"}
    cases = [(config, variant) for config in plan(data, source).configs for variant in config.variants]
    names = [variant.name for _, variant in cases]
    if args.variant is not None and args.variant not in names:
        raise ParameterError("--variant", f"no variant named {args.variant!r} (the config's: {', '.join(names)})",
                             source)
    config, variant = cases[names.index(args.variant) if args.variant is not None else 0]
    try:
        return passage_config(config, args.vehicle, variant), source
    except ParameterError as err:
        raise ParameterError(err.key, err.reason, source) from None


def cmd_passage(args, read_study):
    config, source = passage_of(args, read_study)
    check_passage(config, source)
    flow = Workflow.of(args, config_csv_files([config]), command="passage")
    flow.check_folder()
    backend = flow.start_taichi()
    vehicle, variant = config.vehicles[0], config.variants[0]
    print(f"diffwear: {source}: one passage of {vehicle.name} over {variant.name}; backend {backend}",
          file=sys.stderr)
    wheels = run_passage(config)
    flow.open(planned=OUTPUTS)
    out = flow.out
    paths = [write_passage_csv(wheels, out / "passage.csv"), write_passage_summary_csv(wheels, out / OUTPUTS[1]),
             *plot_passage(wheels, out, f"{vehicle.name} over {variant.name}, {vehicle.speed_km_h:g} km/h")]
    print("diffwear: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    for line in summary_lines(wheels):
        print(line, file=sys.stderr)
    return 0
