"""``diffwear assess CONFIG WELDS...``: weld life from measured hardness traverses, every weld one variant of the
config's track, traffic and limits; each weld's answer written beside the study's outputs (report.assessment)."""

from ..answers.assess import assessment_data, weld_files
from ..answers.envelope import read_envelope_csv
from ..core.files import csv_files_of
from ..report.assessment import write_welds
from .configs import read_study, with_calibration
from .inputs import optional_input
from .options import RunOptions
from .run import run_and_write


def cmd_assess(config, welds, options: RunOptions | None = None, envelope=None) -> int:
    """``diffwear assess``: ``welds``, hardness CSVs or folders of them, assessed on ``config`` (a TOML file) with
    ``options`` (None: the defaults of ``diffwear assess``); ``envelope``: an envelope.csv of ``diffwear envelope``
    that each weld's answer is placed on; the exit status."""
    options = options or RunOptions(out="diffwear_assess")
    data, source = read_study(config)
    given = csv_files_of(welds, "WELDS")  # every traverse checked before any is read
    weld_csvs = weld_files(welds)
    data = with_calibration(assessment_data(data, weld_csvs, source), source, options.calibration, config)
    envelope_csv = optional_input(envelope, "--envelope")
    envelope_rows = read_envelope_csv(envelope_csv) if envelope_csv else None
    return run_and_write(
        "assess",
        config,
        options,
        data,
        source,
        inputs=[*given, envelope_csv],
        after=lambda result, out: write_welds(result, weld_csvs, out, envelope_rows),
    )
