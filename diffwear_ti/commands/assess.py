"""``diffwear assess CONFIG WELDS...``: weld life from measured hardness traverses, every weld one variant of the
config's track, traffic and limits; each weld's answer written beside the study's outputs (report.assessment)."""

from ..answers.assess import assessment_data, weld_files
from ..answers.envelope import read_envelope_csv
from ..config.calibration import DRAWS_TABLE
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..core.files import csv_files_of
from ..report.assessment import write_welds
from ..report.envelope import TERMS_COLUMNS, read_envelope_terms, terms_cells
from ..results.limits import acceptance_limits
from .configs import read_study, with_calibration
from .inputs import optional_input
from .options import RunOptions
from .run import run_and_write


def check_envelope_terms(envelope_csv, config):
    """Refuses an envelope.csv found for another service life or other limits than the assessment's: a weld's
    answer placed on it would mix two acceptance rules."""
    found = read_envelope_terms(envelope_csv)
    wanted = terms_cells(config.study.total_mgt, acceptance_limits(config))
    if found != wanted:
        differ = [f"{key} {found[key]} (here {wanted[key]})" for key in TERMS_COLUMNS if found[key] != wanted[key]]
        raise ParameterError(
            "--envelope",
            f"was found for other terms than this assessment's: {', '.join(differ)}; assess with the envelope's "
            f"service life and limits in [study], or find the envelope for this assessment's",
            str(envelope_csv),
        )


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
    if envelope_csv:
        config_data = {k: v for k, v in data.items() if k != DRAWS_TABLE}  # the draws vary the model, not the terms
        check_envelope_terms(envelope_csv, Config.from_dict(config_data, source=source))
    return run_and_write(
        "assess",
        config,
        options,
        data,
        source,
        inputs=[*given, envelope_csv],
        after=lambda result, out: write_welds(result, weld_csvs, out, envelope_rows),
    )
