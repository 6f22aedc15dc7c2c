"""``diffwear init``: a commented config of one of the templates, written to a new file. It needs neither
Taichi nor the engine, so the command line runs it before they are imported."""

import sys
from pathlib import Path

from ..config.templates import TEMPLATE_NAMES, template_text
from ..core.atomic import atomic_write_text
from ..core.errors import ParameterError
from ..runs.outputs import check_output_file

NEXT_STEP = {
    "weld": "diffwear run {file}",
    "envelope": "diffwear envelope {file}",
    "monte_carlo": "diffwear run {file}",
    "assess": "diffwear assess {file} WELDS... (hardness CSVs, or folders of them)",
}


def cmd_init(file, template=TEMPLATE_NAMES[0], overwrite=False) -> int:
    """Write ``template`` (one of config.templates.TEMPLATE_NAMES) to ``file``: a file that is there already is
    refused unless ``overwrite``, and so is a folder, or a file whose folder is missing or not writable."""
    path = Path(file)
    check_output_file(path, "FILE")
    if path.exists() and not overwrite:
        raise ParameterError("FILE", "already exists (--overwrite replaces it)", str(path))
    atomic_write_text(path, template_text(template, path))
    print(
        f"diffwear: wrote {path} (template {template}); run it with: {NEXT_STEP[template].format(file=path)}",
        file=sys.stderr,
    )
    return 0
