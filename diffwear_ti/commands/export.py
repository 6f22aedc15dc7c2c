"""``diffwear export RESULT --netcdf FILE``: a saved result as NetCDF (labelled: step, variant, x; units; config)."""

from pathlib import Path

from ..core.log import say
from ..results.labelled import write_netcdf
from ..runs.outputs import check_output_file
from .inputs import read_result


def cmd_export(result, netcdf, overwrite=False) -> int:
    """``diffwear export``: ``result`` (a result.npz) written to the new file ``netcdf`` (replaced where
    ``overwrite`` and a file there already)."""
    target = Path(netcdf)
    check_output_file(target, "--netcdf", overwrite=overwrite, inputs=[result])
    saved = read_result(result)
    write_netcdf(saved, target)
    say(f"wrote {target} ({len(saved.variant_names)} variant(s), {saved.mgt.size} step(s))")
    return 0
