"""Every input file of a command checked before anything reads it (core.files.readable_regular_file: a pipe or a
device would hang the reader), and the list of them that the output folder must never remove or replace."""

from __future__ import annotations

import os

from ..core.errors import ParameterError
from ..core.files import readable_regular_file
from ..results.result import StudyResult

ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
"""The first bytes of a zip archive: an .npz file (an empty one too)."""


def config_csv_files(configs) -> list:
    """The hardness and geometry CSVs of a run's configs (each variant's, where its model is 'csv'), checked."""
    files = {}
    for config in configs:
        for i, variant in enumerate(config.variants):
            for model, key in ((variant.hardness_model, "hardness_csv"), (variant.geometry_model, "geometry_csv")):
                path = getattr(variant, key)
                if model == "csv" and path and path not in files:
                    files[path] = readable_regular_file(path, f"variant[{i}].{key}")
    return list(files.values())


def read_result(path, what="RESULT") -> StudyResult:
    """A result.npz of a command, refused (naming ``what`` and the file) where it is no regular file or no .npz."""
    try:
        os.stat(path)
    except FileNotFoundError:
        raise ParameterError(what, "no such result file", str(path)) from None
    except OSError:
        pass  # said by the check
    path = readable_regular_file(path, what)
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head not in ZIP_MAGIC:
        raise ParameterError(what, "is not a diffwear result (a result.npz written by 'diffwear run')", str(path))
    return StudyResult.load(path)


def optional_input(path, what):
    """A file named by a flag (``--calibration``, ``--envelope``), checked; None where not given."""
    return None if not path else readable_regular_file(path, what)
