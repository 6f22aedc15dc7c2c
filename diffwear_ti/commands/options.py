"""The options of a command that runs a study and writes its outputs (run, assess): the flags of ``diffwear run``
as one value, which Python callers build alike."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..report.figure_workers import FigureWorkers


@dataclass(frozen=True)
class RunOptions:
    """``out``: the output folder; ``resume`` / ``overwrite``: continue the run whose checkpoint is in ``out`` /
    replace the run there; ``memory_limit_gb``: refuse a run that needs more (None: the memory available);
    ``calibration``: a calibration.csv whose fit every variant draws its parameters from; ``allow_runaway``: status
    0, not 3, when a variant ran away and was stopped; ``workers`` / ``scheduler`` (with ``scheduler_timeout`` in s,
    ``unit_variants``): the variants as work units on a local Dask cluster of that many processes / on the cluster
    of that scheduler's address; ``arch`` and ``threads``: Taichi's backend and CPU threads; ``figure_pool``: the
    processes that draw the figures (None: drawn in this process)."""

    out: str | Path = "diffwear_out"
    resume: bool = False
    overwrite: bool = False
    memory_limit_gb: float | None = None
    calibration: str | Path | None = None
    allow_runaway: bool = False
    workers: int | None = None
    scheduler: str | None = None
    scheduler_timeout: float = 30.0
    unit_variants: int | None = None
    arch: str = "cpu"
    threads: int | None = None
    figure_pool: FigureWorkers | None = None
