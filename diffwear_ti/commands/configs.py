"""A command's study config: the file read (its CSV paths made relative to its folder), or the built-in default
study, and a calibration's parameter draws added to it."""

from pathlib import Path

from ..answers.posterior import read_posterior, with_draws
from ..config.calibration import read_calibration
from ..config.data import resolve_paths
from ..config.study_config import preset, read_toml
from ..config.templates import FIGURE_14_VARIANT
from ..core.files import readable_regular_file
from .inputs import optional_input


def default_study_data():
    """The built-in default study: the paper's Figure 14 case, lambda = 70 mm, Delta = 140 HV, mixed
    passenger and freight loco traffic, 50 MGT."""
    data = preset().to_dict()
    data["variant"] = [dict(FIGURE_14_VARIANT)]
    data["study"] = {"total_mgt": 50.0}
    return data


def read_study(path):
    """(data, source) of a config file (CSV paths made relative to its folder), or of the default study."""
    if not path:
        return default_study_data(), "built-in default study"
    data = read_toml(readable_regular_file(path, "<file>"))
    return resolve_paths(data, Path(path).resolve().parent), str(path)


def with_calibration(data, source, calibration=None, config=None):
    """The config data without its [calibrate] table, and where a posterior is given (``calibration``, the
    --calibration flag, or the table's ``posterior``, relative to the folder of ``config``, the config file) every
    variant once per parameter set drawn from it."""
    data, options, _ = read_calibration(data, source, required=False)
    posterior = calibration or options.posterior
    if not posterior:
        return data
    if not calibration and config:
        posterior = str(Path(config).resolve().parent / posterior)
    posterior = optional_input(posterior, "--calibration" if calibration else "calibrate.posterior")
    return with_draws(data, read_posterior(posterior), options.draws, options.seed)


def memory_limit_bytes(memory_limit_gb):
    """--memory-limit-gb in bytes; None (the memory available) where not given."""
    return None if memory_limit_gb is None else 1e9 * memory_limit_gb
