"""Studies past one machine: work units on a Dask cluster (``pip install "diffwear_ti[distributed]"``).

A study splits into *units*: chunks of the variants of one engine group (sweep points, Monte Carlo
realisations, weld variants). The variants of a kernel launch never interact (each member owns its wear row,
each variant its sums, filter and metrics), so a unit gives every variant of it the same result, bit for bit,
as the whole study run in one process; the driver merges the units back into one result in the study's
order. (A study stepping to a maximum wear depth, ``study.step_mode = "max_depth"``, takes its step from all
variants together: each of its groups is one unit.)

Each worker process starts Taichi once (:class:`TaichiWorker`, a worker plugin) and runs one unit at a time,
with as many Taichi threads as the worker has Dask threads; a local cluster gives each of N workers
cores / N. With a checkpoint folder every unit checkpoints each wear step in ``units/<unit>/`` and always
resumes from what its folder holds: a worker lost mid-unit is replaced by Dask and the unit goes on from its
last step on another worker. The driver keeps each finished unit's result (``units/<unit>/result.npz``); a
driver restarted with ``resume`` reads those back instead of running their units again. The folder must be
one the workers reach (on several machines, a shared file system; a unit that cannot see its steps starts
again, to the same result). ``units/split.json`` records the split, so a resumed run cuts the units as the
first did, whatever the cluster now.
"""

import asyncio
import json
import logging
import math
import os
import shutil
import socket
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.compare import config_differences
from ..core.atomic import atomic_write_text
from ..core.errors import ParameterError, install_hint
from ..engine.backend import children_ignore_interrupts, init_taichi
from ..results.combine import in_study_order, merge
from ..results.result import StudyResult
from ..study.checkpoint import Checkpoint
from ..study.progress import ProgressBar
from ..study.run import run_study

EXTRA = install_hint("distributed", '"dask[distributed]"')
UNIT_RETRIES = 3
MEMBERS_PER_THREAD = 4
UNITS_PER_WORKER = 4
"""A unit holds enough variants for this many passages per worker thread and wear step (the launch keeps the
worker's cores busy; the members of a launch start longest first)."""


def require_dask(flag="--workers"):
    try:
        import distributed  # noqa: F401  # imported to learn whether it is installed
    except ImportError:
        raise ParameterError(flag, f"needs Dask's distributed scheduler, an optional extra: {EXTRA}") from None


@dataclass
class Unit:
    """A chunk of one engine group's variants: its base config, one config per variant, their indices among the
    study's combinations, and the group it belongs to."""

    name: str
    group: int
    base: object
    variant_configs: list
    indices: list


def traffic_sets(variant_configs) -> list:
    """A group's variants (their positions in it) in sets whose configs agree but for the variant: they draw
    the same passages, and in one launch each drawn passage's run-in is integrated once for all of them."""
    sets = {}
    for j, config in enumerate(variant_configs):
        d = config.to_dict()
        d.pop("variant", None)
        sets.setdefault(repr(d), []).append(j)
    return list(sets.values())


def default_unit_variants(variant_configs, threads_per_worker, workers):
    """Variants per unit. Where there are at least as many traffic sets as workers, whole sets (no run-in is
    integrated twice), packed up to about UNITS_PER_WORKER units a worker; else the sets cut into one piece
    a worker. Never fewer than MEMBERS_PER_THREAD passages per worker thread in a launch."""
    sets = traffic_sets(variant_configs)
    if len(sets) >= workers:
        size = max(max(len(s) for s in sets), math.ceil(len(variant_configs) / (UNITS_PER_WORKER * workers)))
    else:
        size = math.ceil(len(variant_configs) / workers)
    per_variant = len(variant_configs[0].traffic_vehicles) * variant_configs[0].traffic.samples_per_vehicle
    busy = math.ceil(MEMBERS_PER_THREAD * threads_per_worker / max(per_variant, 1))
    return max(busy, size)


def unit_groups(variant_configs, size) -> list:
    """The variants (positions in the group) of each unit of at most ``size``: whole traffic sets packed in
    order, a set larger than ``size`` cut in even pieces."""
    units, current = [], []
    for same in traffic_sets(variant_configs):
        if len(same) > size:
            pieces = math.ceil(len(same) / size)
            units += [list(piece) for piece in np.array_split(same, pieces)]
            continue
        if len(current) + len(same) > size:
            units.append(current)
            current = []
        current = current + same
    return units + ([current] if current else [])


def split_units(run_plan, sizes):
    """The units of a :class:`~diffwear_ti.runs.sweep.Plan`, at most ``sizes[g]`` variants each in group g
    (:func:`unit_sizes`)."""
    units = []
    for g, group in enumerate(run_plan.groups):
        configs = group.variant_configs
        for positions in unit_groups(configs, sizes[g]):
            names = tuple(
                configs[j].variants[0] if len(configs[j].variants) == 1 else configs[j].variants[j] for j in positions
            )
            units.append(
                Unit(
                    name=f"unit_{len(units):04d}",
                    group=g,
                    base=group.base.replace(variants=names),
                    variant_configs=[configs[j] for j in positions],
                    indices=[group.indices[j] for j in positions],
                )
            )
    return units


# ---------------------------------------------------------------- on the workers

EXECUTOR = "diffwear-taichi"
"""The worker executor the units run on: one thread per worker process, the thread Taichi started on
(Taichi must be called from the thread that initialised it)."""


def taichi_worker(arch="cpu", threads=None):
    """A Dask worker plugin: a one-thread executor for the units, and Taichi started on that thread once per
    worker process (CPU unless told), with the worker's Dask thread count as its thread count. (A class made
    here, so that importing this module does not import Dask.)"""
    from distributed.diagnostics.plugin import WorkerPlugin

    class TaichiWorker(WorkerPlugin):
        name = "diffwear-taichi"

        def __init__(self):
            self.arch, self.threads = arch, threads

        def setup(self, worker):
            threads = self.threads or getattr(getattr(worker, "state", worker), "nthreads", None) or 1
            if EXECUTOR not in worker.executors:
                worker.executors[EXECUTOR] = ThreadPoolExecutor(max_workers=1, thread_name_prefix=EXECUTOR)
            worker.executors[EXECUTOR].submit(init_taichi, self.arch, int(threads)).result()

    return TaichiWorker()


def run_unit(unit: Unit, checkpoint_dir):
    """Run one unit on a worker; returns its StudyResult. With a ``checkpoint_dir`` its steps are checkpointed
    there and it resumes from what the folder holds (the same bits as a run from the start)."""
    return run_study(
        unit.base,
        variant_configs=unit.variant_configs,
        checkpoint_dir=checkpoint_dir,
        resume=checkpoint_dir is not None,
        log=lambda message: None,
    )


# ---------------------------------------------------------------- on the driver


def local_cluster(workers: int, threads_per_worker=None):
    """A client of a new local cluster of ``workers`` processes, each of ``threads_per_worker`` threads
    (default cores / workers). Closing the client with :func:`close` closes the cluster too."""
    require_dask("--workers")
    from distributed import Client, LocalCluster

    threads = threads_per_worker or max(1, (os.cpu_count() or 1) // workers)
    # Dask's own logs are silenced below CRITICAL: a failure inside a unit reaches the driver as its exception,
    # and the rest is the noise of a shutdown (heartbeats to a scheduler already closed, a nanny killing a busy
    # worker).
    with children_ignore_interrupts():
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=threads,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.CRITICAL,
        )
    return Client(cluster)


def refuse_closed_port(address: str, timeout_s: float):
    """Refuse at once a TCP address where nothing listens (the connection refused): Dask's own connect tries again
    and again until its timeout. Anything else (a host that does not answer, an address Dask reads otherwise) is
    left to the handshake."""
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            return
        host, port = parse_host_port(location)
        socket.create_connection((host, port), timeout=timeout_s).close()
    except ConnectionRefusedError:
        raise ParameterError(
            "--scheduler",
            f"nothing listens at {address} (the connection was refused): is the "
            f"Dask scheduler started, and is the port its own?",
        ) from None
    except (OSError, ValueError, TypeError):
        return


def scheduler_identity(address: str, timeout_s: float) -> dict:
    """The identity a Dask scheduler at ``address`` answers with, within ``timeout_s`` for the connection and
    for the answer (a port that accepts and stays silent would hang a Client for minutes)."""
    from distributed.comm import connect

    async def ask():
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        try:
            await asyncio.wait_for(comm.write({"op": "identity"}), timeout_s)
            return await asyncio.wait_for(comm.read(), timeout_s)
        finally:
            comm.abort()

    return asyncio.run(ask())


def scheduler_client(address: str, timeout_s: float = 30.0):
    """A client of the running Dask scheduler at ``address`` (e.g. ``tcp://10.0.0.5:8786``), refused when no
    scheduler answers the handshake within ``timeout_s``."""
    require_dask("--scheduler")
    from distributed import Client

    refuse_closed_port(address, timeout_s)
    try:
        identity = scheduler_identity(address, timeout_s)
    except (asyncio.TimeoutError, TimeoutError):
        raise ParameterError(
            "--scheduler", f"no Dask scheduler answered at {address} within {timeout_s:g} s (--scheduler-timeout)"
        ) from None
    except Exception as err:  # noqa: BLE001  # the comm layer's own errors: refused, closed, a bad address, not Dask's protocol
        raise ParameterError("--scheduler", f"cannot reach a Dask scheduler at {address} ({err})") from None
    if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
        raise ParameterError("--scheduler", f"{address} answers, but not as a Dask scheduler")
    try:
        client = Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ParameterError("--scheduler", f"cannot reach the Dask scheduler at {address} ({err})") from None
    if not client.nthreads():
        client.close()
        raise ParameterError("--scheduler", f"the Dask scheduler at {address} has no workers")
    return client


def close(client):
    """Close a client and, if it started one, its local cluster."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


UNITS_FOLDER = "units"
SPLIT_RECORD = "split.json"
UNIT_RESULT = "result.npz"


def unit_folder(checkpoint_dir, unit: Unit) -> Path:
    """Where a unit checkpoints its steps: ``<checkpoint>/units/<unit>/``."""
    return Path(checkpoint_dir) / UNITS_FOLDER / unit.name


def finished_result(checkpoint_dir, unit: Unit):
    """The result the driver kept of a unit that finished with these very configs, or None (none kept, a
    damaged file, or other configs: a larger total_mgt too, which the unit extends from its steps)."""

    path = unit_folder(checkpoint_dir, unit) / UNIT_RESULT
    if not path.is_file():
        return None
    try:
        result = StudyResult.load(path)
    except ParameterError:
        return None
    refused, extended = config_differences(
        [c.to_dict() for c in result.variant_configs], [c.to_dict() for c in unit.variant_configs]
    )
    return None if refused or extended else result


def recorded_unit_sizes(checkpoint_dir):
    """The variants per unit of each group that a cluster run's checkpoint recorded (None: no record)."""
    record = Path(checkpoint_dir) / UNITS_FOLDER / SPLIT_RECORD
    if not record.is_file():
        return None
    try:
        return [int(n) for n in json.loads(record.read_text(encoding="utf-8"))["unit_variants"]]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ParameterError(
            "--resume", f"the checkpoint's {SPLIT_RECORD} cannot be read ({err})", str(record)
        ) from None


def unit_sizes(run_plan, unit_variants=None, threads_per_worker=1, workers=1):
    """At most how many variants a unit holds, for every group (:func:`default_unit_variants` unless
    ``unit_variants`` is given; a study stepping to a maximum depth: the whole group)."""
    sizes = []
    for group in run_plan.groups:
        configs = group.variant_configs
        size = unit_variants or default_unit_variants(configs, threads_per_worker, workers)
        sizes.append(len(configs) if configs[0].study.step_mode == "max_depth" else size)
    return sizes


def check_resumable_on_cluster(run_plan, checkpoint_dir):
    """Before a cluster starts: refuse (ParameterError) a resume whose checkpoint was written by a run in one
    process, or whose units were run with other configs. Changes nothing."""

    sizes = recorded_unit_sizes(checkpoint_dir)
    if sizes is None:
        if any(Path(checkpoint_dir).glob("**/step_*.npz")):
            raise ParameterError(
                "--resume",
                "the checkpoint was written by a run in one process: resume it without --workers/--scheduler",
                str(checkpoint_dir),
            )
        return
    if len(sizes) != len(run_plan.groups):
        raise ParameterError(
            "--resume",
            f"the checkpoint holds {len(sizes)} group(s) of units, the config makes {len(run_plan.groups)}",
            str(checkpoint_dir),
        )
    for unit in split_units(run_plan, sizes):
        Checkpoint(unit_folder(checkpoint_dir, unit), [c.to_dict() for c in unit.variant_configs]).check_configs()


def _prepare_checkpoint(checkpoint_dir, resume, run_plan, unit_variants, threads, workers):
    """The unit sizes of this run; a resumed run keeps the split its checkpoint recorded, a new one clears the
    units of an earlier run and records its own."""
    if checkpoint_dir is None:
        return unit_sizes(run_plan, unit_variants, threads, workers)
    units_root = Path(checkpoint_dir) / UNITS_FOLDER
    if resume:
        check_resumable_on_cluster(run_plan, checkpoint_dir)
        sizes = recorded_unit_sizes(checkpoint_dir)
        if sizes is not None:
            return sizes
    elif units_root.exists():
        shutil.rmtree(units_root)
    sizes = unit_sizes(run_plan, unit_variants, threads, workers)
    units_root.mkdir(parents=True, exist_ok=True)
    atomic_write_text(units_root / SPLIT_RECORD, json.dumps({"unit_variants": sizes}))
    return sizes


def run_on_cluster(
    run_plan, client, checkpoint_dir=None, resume=False, unit_variants=None, progress=None, log=None, arch="cpu"
):
    """Run every unit of a plan on a Dask cluster and merge them into one result (the study's order).

    checkpoint_dir: every unit checkpoints its steps in ``units/<unit>/`` there; a unit always resumes from
    what its folder holds, so a unit run again (its worker was lost, or the driver was restarted with
    ``resume``) goes on from its last step and a finished one only reads its steps back. progress: True for one
    progress bar over all units. log: where messages go.
    """
    log = log or (lambda message: None)
    start = time.perf_counter()
    threads = max(list(client.nthreads().values()) or [1])
    sizes = _prepare_checkpoint(checkpoint_dir, resume, run_plan, unit_variants, threads, len(client.nthreads()))
    units = split_units(run_plan, sizes)
    client.register_plugin(taichi_worker(arch=arch))
    results = {
        u.name: r for u in units if resume and checkpoint_dir and (r := finished_result(checkpoint_dir, u)) is not None
    }
    log(
        f"{len(units)} unit(s) on {len(client.nthreads())} worker(s) of {threads} thread(s)"
        + (f", {len(results)} finished before" if results else "")
        + f"; dashboard {client.dashboard_link}"
    )
    to_run = [u for u in units if u.name not in results]
    results.update(collected_units(client, units, to_run, checkpoint_dir, progress, done=list(results)))
    per_group, order = [], []
    for g in range(len(run_plan.groups)):
        group_units = [u for u in units if u.group == g]
        per_group.append(merge([results[u.name] for u in group_units]))
        order += [i for u in group_units for i in u.indices]
    merged = in_study_order(per_group, order, run_plan.swept)
    # the units' own times are summed over the workers; the run's wall time is the driver's
    merged.timings = {
        **{f"units_{k}": v for k, v in merged.timings.items()},
        "wall_s": time.perf_counter() - start,
        "units": float(len(units)),
        "kernel_s": merged.timings.get("kernel_s", 0.0),
    }
    return merged


def collected_units(client, units, to_run, checkpoint_dir, progress, done) -> dict:
    """The results of the units ``to_run``, submitted to the cluster and collected as they finish (each saved in
    its checkpoint folder as it comes); the others cancelled where one fails or the driver is interrupted.
    ``done``: the names of the units finished before (counted in the progress bar from its start)."""
    import dask
    from distributed import as_completed

    futures = {}
    for unit in to_run:
        folder = str(unit_folder(checkpoint_dir, unit)) if checkpoint_dir else None
        with dask.annotate(executor=EXECUTOR):
            future = client.submit(
                run_unit,
                unit,
                folder,
                key=f"diffwear-{unit.name}-{uuid.uuid4().hex[:8]}",
                pure=False,
                retries=UNIT_RETRIES,
            )
        futures[future.key] = (future, unit)
    mgt_of = {u.name: u.variant_configs[0].study.total_mgt for u in units}
    bar = ProgressBar(float(sum(mgt_of.values())), desc="units") if progress else None
    results = {}
    try:
        if bar is not None and done:
            bar.bar.update(sum(mgt_of[name] for name in done))
        for future in as_completed([f for f, _ in futures.values()]):
            unit = futures[future.key][1]
            results[unit.name] = future.result()
            if checkpoint_dir is not None:
                unit_folder(checkpoint_dir, unit).mkdir(parents=True, exist_ok=True)
                results[unit.name].save(unit_folder(checkpoint_dir, unit) / UNIT_RESULT)
            if bar is not None:
                bar.bar.update(mgt_of[unit.name])
    finally:
        if bar is not None:
            bar.close()
        for future, _ in futures.values():
            future.cancel()
    return results
