"""``diffwear passage``: the dynamics of one passage (one vehicle over one variant's rail), its records, figure and
dipped-weld forces; the config checked as a run's, then the output folder, then Taichi, then the files."""

from __future__ import annotations

import sys

from ..config.calibration import read_calibration
from ..core.errors import ParameterError
from ..report.passage import plot_passage, summary_lines, write_passage_csv, write_passage_summary_csv
from ..runs.outputs import COMMAND_FILES
from ..runs.passage_run import check_passage, passage_config, run_passage
from ..runs.sweep import plan
from ..runs.workflow import Workflow
from .configs import read_study
from .inputs import config_csv_files

OUTPUTS = COMMAND_FILES["passage"]


def passage_of(config, vehicle=None, variant=None):
    """(the passage's config, its source): the config file's [[variant]] (or sweep combination) named by
    ``variant`` and its vehicle named by ``vehicle`` (each: the first where None); the config read as a run's."""
    data, source = read_study(config)
    data = {k: v for k, v in read_calibration(data, source, required=False)[0].items() if k != "envelope"}
    cases = [(study, case) for study in plan(data, source).configs for case in study.variants]
    names = [case.name for _, case in cases]
    if variant is not None and variant not in names:
        raise ParameterError("--variant", f"no variant named {variant!r} (the config's: {', '.join(names)})", source)
    case_config, case = cases[names.index(variant) if variant is not None else 0]
    try:
        return passage_config(case_config, vehicle, case), source
    except ParameterError as err:
        raise ParameterError(err.key, err.reason, source) from None


def cmd_passage(config, out, vehicle=None, variant=None, overwrite=False, arch="cpu", threads=None) -> int:
    """``diffwear passage``: one passage of ``vehicle`` over ``variant`` of ``config`` (a TOML file), its records,
    figure and dipped-weld forces written to ``out``; the exit status."""
    passage, source = passage_of(config, vehicle, variant)
    check_passage(passage, source)
    flow = Workflow(
        "passage", out, config, config_csv_files([passage]), overwrite=overwrite, arch=arch, threads=threads
    )
    flow.check_folder()
    backend = flow.start_taichi()
    vehicle_config, variant_config = passage.vehicles[0], passage.variants[0]
    print(
        f"diffwear: {source}: one passage of {vehicle_config.name} over {variant_config.name}; backend {backend}",
        file=sys.stderr,
    )
    wheels = run_passage(passage)
    flow.open(planned=OUTPUTS)
    out = flow.out
    title = f"{vehicle_config.name} over {variant_config.name}, {vehicle_config.speed_km_h:g} km/h"
    paths = [
        write_passage_csv(wheels, out / "passage.csv"),
        write_passage_summary_csv(wheels, out / OUTPUTS[1]),
        *plot_passage(wheels, out, title),
    ]
    print("diffwear: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    for line in summary_lines(wheels):
        print(line, file=sys.stderr)
    return 0
