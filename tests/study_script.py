"""A script of studies/ loaded as a module, for the tests of its own arithmetic (the scripts are run, not
installed)."""

import importlib.util
from pathlib import Path

STUDIES = Path(__file__).resolve().parent.parent / "studies"


def load_study_script(name):
    """studies/<name>.py as a module."""
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
