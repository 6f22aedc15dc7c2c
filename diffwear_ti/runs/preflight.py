"""Everything a run is checked against before Taichi starts or the output folder is touched.

``preflight`` takes every group of configs a run will integrate (each sweep group: its base config and one
config per variant) and refuses, with a :class:`ParameterError` naming the file and the key, anything that
would otherwise fail later, silently give a wrong answer, or exhaust the machine:

- the configs of a group must share the engine's keys; the section must fit in the track model;
- hardness and geometry of every variant (CSV files read and checked, paths relative to the config's folder);
  the rail's irregularity must be one a wheel can follow (its contact point within the contact search);
- the yield law at mean - 1 standard error must stay positive over the hardness;
- every vehicle, at the corners of its Monte Carlo range (+-3 standard deviations): a torque within the
  adhesion, the explicit rotation's stable step, a speed the modal cut-off resolves, a load the linear track
  was built for, a friction coefficient the limit tables cover;
- the contact filter's cut-off must leave the section some wavelengths;
- counts that the kernels hold in 32-bit integers, and the number of wear steps;
- the memory the run needs, estimated from its numbers, against a limit (default: the memory available);
- the disk it writes, bounded from above (result.npz, the checkpoint, the tables, the figures).
"""

import dataclasses
import json
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import bounds
from ..config.bounds import (
    CONTACT_HALF_LENGTH_MIN_CELLS,
    FILTER_CUTOFF_MAX_SECTION_FRACTION,
    FRICTION_COEFFICIENT_MAX,
    INT32_MAX,
    MAX_WEAR_STEPS,
    MAX_WHEEL_LOAD_N,
)
from ..config.sharing import check_same_engine
from ..config.study_config import Config
from ..core.errors import ParameterError
from ..core.log import say
from ..engine import member_rows, section_grid
from ..engine.layouts import RECORD, WHEEL_STATE
from ..physics import profile_files, static_contact
from ..results.result import FATIGUE_ARRAYS
from ..results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES, PLASTIC_DIAGNOSTICS
from ..study.traffic import filter_cutoff_m, range_corners
from ..study.variants import variant_hardness, variant_wear_scale
from .variant_checks import check_traverses, check_variant, section_points_m

BYTES_PER_FLOAT = 8
MAX_DEPTH_RATE_MARGIN = 2.0
"""``study.step_mode = 'max_depth'``: the steps are bounded with the deepest point wearing this many times as fast
as the flat rail at the section's softest hardness (with its weld metal's wear factor): a growing defect's dynamic
load wears it faster (a 4 mrad dipped weld past its flatness limit: 1.05 times)."""
NPZ_MEMBER_BYTES = 512
"""A .npz member's bytes besides its data, generously: the .npy header (128), the zip's local and central records
(76 and the name twice), zip64 extras (up to 52)."""
NPZ_FILE_BYTES = 1024
"""A .npz file's bytes besides its members: the end records of its zip (22, zip64: 76)."""
CSV_CELL_BYTES = 16
"""A CSV cell and its comma: a number printed %.6g takes at most 13 characters (-1.23457e-100)."""
FIGURE_FILE_BYTES = 200_000
"""An allowance for one figure file (PNG or PDF at the figures' sizes: 20-90 kB measured)."""
FIGURE_FILES = 12
"""The figure files of a run besides its profile pages (metrics, contours, life, rcf, rcf_damage: PNG and PDF)."""
VARIANTS_A_PAGE = 12
"""The profile figure's variants a page (report.figures)."""


@dataclass
class RunEstimate:
    """What a run needs: bytes of memory (and the (key, description) of the term that dominates), wear steps,
    passages."""

    memory_bytes: float
    dominant: tuple
    wear_steps: int
    passages: int
    warnings: list = dataclasses.field(default_factory=list)
    disk_bytes: float = 0.0
    """An upper bound on what the run writes: result.npz, the checkpoint (one file a step), the CSV tables and
    the figures (:func:`written_bytes`)."""
    steps_key: str = "study.total_mgt"
    """The key that sets the number of wear steps."""


def available_memory_bytes() -> float:
    """MemAvailable of /proc/meminfo (Linux), else physical memory, else 8 GB."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8e9


def check_passage_bounds(config: Config, vehicle, mu, key, where, source, max_wheel_load_n, mu_max):
    """A vehicle at friction mu within the model's bounds (config.bounds.passage_out_of_bounds, the engine's
    too), else refused naming the key (``key``: the vehicle's, ``where``: the vehicle in words)."""
    load = vehicle.static_wheel_load_n
    broken = bounds.passage_out_of_bounds(
        load,
        vehicle.speed_m_s,
        mu,
        config.track.sleeper_spacing_m,
        config.numerics.modal_cutoff_hz,
        max_wheel_load_n,
        mu_max,
    )
    if broken is not None:
        quantity, reason = broken
        name, value = {
            "friction_coefficient": ("contact.friction_coefficient", f"{mu:.3g}"),
            "static_wheel_load": (f"{key}.axle_load_t", f"a wheel load of {load / 1e3:.0f} kN"),
            "speed": (f"{key}.speed_km_h", f"{vehicle.speed_km_h:.0f} km/h"),
        }[quantity]
        raise ParameterError(name, f"{value} for {where} {reason}", source)


def check_several_wheels(config: Config, source):
    """Vehicles of several axles need the contact and track models that run several wheels on the rail
    (member_rows.one_wheel_model), refused naming the model's key before the engine's launch would."""
    axles = max((member_rows.axle_layout(v).axles for v in config.vehicles if v.tonnage_share != 0.0), default=1)
    refusal = member_rows.one_wheel_model(config.contact.model == "non_hertzian", config.numerics.track_model)
    if axles > 1 and refusal is not None:
        raise ParameterError(refusal[0], f"{refusal[1]} (the vehicles have {axles} axles)", source)


def check_settings_read(groups, source):
    """Refuses a setting no config of the run reads: set away from its default in some combination of the sweep,
    and under options that do not read it in every combination that has its table
    (:meth:`~diffwear_ti.config.study_config.Config.unread_keys`). A key that some combination reads (a sweep over
    ``variant.hardness_model`` with ``magnitude_hv`` given) is kept."""
    configs = list({id(c): c for group in groups for c in group.variant_configs}.values())
    tables = [settings_by_table(c) for c in configs]
    for _, unread in tables:
        for identity, (key, is_set, reason) in unread.items():
            having = [u for h, u in tables if identity[0] in h]
            if is_set and all(identity in u for u in having):
                raise ParameterError(key, reason, source)


def settings_by_table(config: Config):
    """(the config's tables, {(table, key): (key as named, set, reason)} of its unread keys, Config.unread_keys). A
    variant's table is named by its variant's name, the part before a sweep's ``__`` label: a config of a sweep holds
    one variant, and with parameter draws each of several [[variant]] tables is a case of its own."""
    variants = {f"variant[{j}]": v.name.split("__")[0] for j, v in enumerate(config.variants)}
    held = {f.name for f in dataclasses.fields(config) if f.name not in ("vehicles", "variants")}
    held |= {f"vehicle[{i}]" for i in range(len(config.vehicles))} | {f"variant {n}" for n in variants.values()}
    unread = {}
    for key, (is_set, reason) in config.unread_keys().items():
        table, name = key.split(".", 1)
        if table in variants:
            table, reason = f"variant {variants[table]}", f"{reason} (variant {variants[table]!r})"
        unread[(table, name)] = (key, is_set, reason)
    return held, unread


def check_configs(groups, source):
    """Every variant config of every engine group, and its vehicles once per :func:`vehicles_key`."""
    for group in groups:
        track_length = group.base.numerics.model_bays * group.base.track.sleeper_spacing_m
        checked = set()
        for i, cfg in enumerate(group.variant_configs):
            check_variant(cfg, i, source)
            key = vehicles_key(cfg)
            if key not in checked:
                check_vehicles(cfg, i, source, track_length)
                checked.add(key)


def vehicles_key(config: Config) -> tuple:
    """What :func:`check_vehicles` reads of a config: all its groups but the variants, and its traffic but the
    seed (the Monte Carlo's range corners do not depend on the draws). The configs of a sweep over variants or
    seeds share one key, and their vehicles are checked once (at every corner of their range: a Monte Carlo's
    16)."""
    groups = tuple(getattr(config, f.name) for f in dataclasses.fields(config) if f.name not in ("variants", "traffic"))
    return groups + (dataclasses.replace(config.traffic, seed=0),)


def check_contact_resolved(config: Config, vehicle, key, source):
    """Refuses a rail grid on which the vehicle's nominal contact half-length spans fewer than
    CONTACT_HALF_LENGTH_MIN_CELLS cells."""
    dx = config.numerics.grid_spacing_m
    a0 = static_contact.static_patch(config, vehicle)["a_m"]
    if a0 < CONTACT_HALF_LENGTH_MIN_CELLS * dx:
        raise ParameterError(
            "numerics.grid_spacing_m",
            f"{dx:g} m is too coarse: {key} ({vehicle.name})'s nominal contact half-length a0 = {1e3 * a0:.3g} mm "
            f"would span {a0 / dx:.2g} grid cells, fewer than {CONTACT_HALF_LENGTH_MIN_CELLS}, and its curvature and "
            f"wear would not be resolved (the default grid is 2e-4 m, 0.2 mm)",
            source,
        )


def check_vehicles(
    config: Config,
    index: int,
    source,
    track_length_m,
    max_wheel_load_n=MAX_WHEEL_LOAD_N,
    mu_max=FRICTION_COEFFICIENT_MAX,
):
    numerics = config.numerics
    section = section_grid.SectionGeometry.from_config(config, track_length_m)
    for f, nominal in enumerate(config.vehicles):
        key = f"vehicle[{f}]"
        check_bogie(config, nominal, key, section, track_length_m, source)
        if nominal.tonnage_share == 0.0:
            continue
        cutoff = filter_cutoff_m(config, nominal)
        if config.wear.contact_filter and cutoff >= FILTER_CUTOFF_MAX_SECTION_FRACTION * config.section.length_m:
            what = "wear.filter_cutoff_m" if config.wear.filter_cutoff_m > 0 else "section.length_m"
            raise ParameterError(
                what,
                f"the contact filter's cut-off {cutoff:g} m is not shorter than half the "
                f"{config.section.length_m:g} m section: it would remove every differential wear "
                f"the section can show",
                source,
            )
        check_contact_resolved(config, nominal, key, source)
        for vehicle, mu in range_corners(config, nominal):
            sampled = vehicle is not nominal
            where = f"{key} ({nominal.name}{', at the corner of its Monte Carlo range' if sampled else ''})"
            load = vehicle.static_wheel_load_n
            check_passage_bounds(config, vehicle, mu, key, where, source, max_wheel_load_n, mu_max)
            try:
                static_contact.steady_creepage(
                    config.replace(contact=dataclasses.replace(config.contact, friction_coefficient=mu)), vehicle
                )
            except ValueError:
                raise ParameterError(
                    f"{key}.tractive_torque_n_m",
                    f"{vehicle.tractive_torque_n_m:g} N m for {where} "
                    f"exceeds the adhesion mu N R ({mu:.3g} x {load / 1e3:.1f} kN x "
                    f"{vehicle.wheel_radius_m} m): the wheel would spin",
                    source,
                ) from None
            member_rows.check_stable_step(config, vehicle, where, source)
            steps = (section.path_end_m - (section.start_m - numerics.run_in_length_m)) / (
                vehicle.speed_m_s * numerics.time_step_s
            )
            if steps > INT32_MAX:
                raise ParameterError(
                    "numerics.time_step_s",
                    f"{numerics.time_step_s:g} s gives {steps:.3g} time "
                    f"steps per passage for {where}, beyond what the kernels count in 32 bits",
                    source,
                )
    check_several_wheels(config, source)


def check_bogie(config: Config, vehicle, key, section, track_length_m, source):
    """A bogie's axle spacing: at least two static contact lengths, and short enough for the track model to hold
    every wheel, its run-in and the decay at both ends (:func:`bounds.longest_axle_spacing_m`, the bound on the
    spacing of the engine's own check, :func:`bounds.track_holds`)."""
    if vehicle.axles == 1:
        return
    spacing = vehicle.axle_spacing_m
    contact_length = 2.0 * static_contact.static_patch(config, vehicle)["a_m"]
    shortest = bounds.MIN_AXLE_SPACING_CONTACT_LENGTHS * contact_length
    if spacing < shortest:
        raise ParameterError(
            f"{key}.axle_spacing_m",
            f"{spacing:g} m is shorter than "
            f"{bounds.MIN_AXLE_SPACING_CONTACT_LENGTHS:g} static contact lengths of "
            f"{vehicle.name} ({1e3 * contact_length:.3g} mm each): the wheels' patches would overlap",
            source,
        )
    longest = bounds.longest_axle_spacing_m(
        vehicle.axles, section.path_start_m, section.path_end_m, track_length_m, config.track.sleeper_spacing_m
    )
    if spacing > longest:
        raise ParameterError(
            f"{key}.axle_spacing_m",
            f"{spacing:g} m between {vehicle.axles} axles of "
            f"{vehicle.name} is more than the {track_length_m:.2f} m track model holds with the "
            f"{config.numerics.run_in_length_m:g} m run-in, the section and "
            f"{bounds.TRACK_END_CLEARANCE_BAYS:g} bays clear at both ends: at most {longest:.3g} m "
            f"(more numerics.model_bays make the model longer)",
            source,
        )


def fastest_flat_wear_m_per_mgt(config: Config, x) -> float:
    """The flat rail's wear per MGT at the variant's softest hardness, times its largest wear factor (the weld
    metal's weld_wear_factor; the hardness law and coefficient_scale are in the flat rail's wear already)."""
    variant = config.variants[0]
    hardness = variant_hardness(variant, config, x)
    weld_factor = float(
        np.max(
            variant_wear_scale(
                variant,
                config.replace(wear=dataclasses.replace(config.wear, hardness_exponent=0.0, coefficient_scale=1.0)),
                x,
                hardness,
            )
        )
    )
    return weld_factor * static_contact.flat_rail_wear_per_mgt_m(config, float(np.min(hardness)))


def wear_steps(cfgs) -> int:
    """The wear steps of one group: total / numerics.wear_step_mgt, or for ``study.step_mode = 'max_depth'`` an
    upper bound: the steps the deepest point needs at ``study.max_step_depth_m`` a step, wearing
    MAX_DEPTH_RATE_MARGIN times as fast as the flat rail at the section's softest hardness (a growing defect's
    dynamics wear it faster), and one for the remainder."""
    study, numerics = cfgs[0].study, cfgs[0].numerics
    fixed = math.ceil(study.total_mgt / numerics.wear_step_mgt - 1e-9)
    if study.step_mode != "max_depth":
        return fixed
    x = section_points_m(cfgs[0])
    rate = MAX_DEPTH_RATE_MARGIN * max(fastest_flat_wear_m_per_mgt(c, x) for c in cfgs)
    return max(fixed, math.ceil(study.total_mgt * rate / study.max_step_depth_m - 1e-9) + 1)


def written_bytes(cfgs, steps: int, n_points: int) -> float:
    """An upper bound on the bytes a group of variants writes in ``steps`` wear steps: result.npz and the
    checkpoint's step files (every array's data, NPZ_MEMBER_BYTES a member, the configs' JSON, which result.npz
    holds as 4-byte characters), metrics.csv's rows (CSV_CELL_BYTES a cell, the variant's table for its name and
    swept values) and the other tables', and FIGURE_FILE_BYTES a figure file."""
    variants = len(cfgs)
    fatigue = any(c.fatigue.enabled for c in cfgs)
    field = BYTES_PER_FLOAT * variants * n_points
    step_fields = 2 + (len(FATIGUE_ARRAYS) if fatigue else 0)  # the profile, the wear and the fatigue arrays
    step_values = len(METRIC_NAMES) + len(DIAGNOSTIC_NAMES)  # one per variant each
    step_members = step_fields + step_values + 3  # the MGT; a checkpoint step's checksum and number
    step_data = step_fields * field + BYTES_PER_FLOAT * (variants * step_values + 2) + 4 * 64
    step_file = step_data + NPZ_MEMBER_BYTES * step_members + NPZ_FILE_BYTES
    config_chars = sum(len(json.dumps(c.to_dict())) for c in cfgs)
    result = (
        (steps + 1) * step_data
        + 3 * field
        + 4 * 2 * config_chars
        + NPZ_MEMBER_BYTES * (step_members + 4)
        + NPZ_FILE_BYTES
    )
    checkpoint = steps * step_file + 2 * config_chars  # and its config.json
    cells = 8 + 3 * len(PLASTIC_DIAGNOSTICS) + 4 + 10  # metrics.csv's columns, 10 for the swept keys
    rows = (steps + 1) * (
        variants * CSV_CELL_BYTES * cells + sum(len(json.dumps(c.variants[0].to_dict())) for c in cfgs)
    )
    tables = 2 * rows + 4 * variants * CSV_CELL_BYTES * 64 + 64 * 1024  # exceedance, assessment, ...: a row each
    pages = math.ceil(variants / VARIANTS_A_PAGE)
    welds = sum(c.variants[0].hardness_model == "csv" for c in cfgs)  # assess draws a figure per weld
    figures = FIGURE_FILE_BYTES * (2 * pages + 2 * welds + FIGURE_FILES)
    return result + checkpoint + tables + figures


def estimate(groups, track_length_m) -> RunEstimate:
    """Memory, disk, wear steps and passages of a run (the largest group's launches at once, all results kept)."""
    base = groups[0].base
    n = base.numerics
    n_dofs = 2 * (n.model_bays * n.elements_per_bay + 1) + n.model_bays + 1
    track = 260.0 * n_dofs**2  # dense K, M, C, the Cholesky factor and eigenvectors, the reduced complex eigenproblem
    n_sec = round(base.section.length_m / n.grid_spacing_m) + 1
    margin = math.ceil(section_grid.SEARCH_HALF_WIDTH_M / n.grid_spacing_m) + 2
    launch, result, passages, steps, disk = 0.0, 0.0, 0, 0, 0.0
    for group in groups:
        cfgs = group.variant_configs
        group_steps = wear_steps(cfgs)
        steps = max(steps, group_steps)
        members = sum(len(c.traffic_vehicles) * c.traffic.samples_per_vehicle for c in cfgs)
        wheels = sum(sum(v.axles for v in c.traffic_vehicles) * c.traffic.samples_per_vehicle for c in cfgs)
        pairs = sum(len(c.traffic_vehicles) for c in cfgs)
        n_modes = min(n_dofs, 2000)
        launch = max(
            launch,
            BYTES_PER_FLOAT
            * (
                members * (n_sec + 4 * n_modes)
                + wheels * (WHEEL_STATE.count + RECORD.count)  # each wheel's state and (unrecorded) record row
                + pairs * 10 * (n_sec + 2 * margin)
                + 4 * len(cfgs) * n_sec
            ),
        )
        result += BYTES_PER_FLOAT * (group_steps + 1) * len(cfgs) * n_sec * 2
        disk += written_bytes(cfgs, group_steps, n_sec)
        passages += group_steps * members
    fine_grid = n_sec > 1_000_000
    steps_key = "study.max_step_depth_m" if base.study.step_mode == "max_depth" else "study.total_mgt"
    terms = {
        ("numerics.model_bays", "the track model (numerics.model_bays x numerics.elements_per_bay)"): track,
        (
            "numerics.grid_spacing_m" if fine_grid else "traffic.samples_per_vehicle",
            "one wear step's passages (variants x vehicles x traffic.samples_per_vehicle, on the section grid)",
        ): launch,
        (
            "numerics.grid_spacing_m" if fine_grid else steps_key,
            f"the result ({steps} wear steps x variants x the section grid)",
        ): result,
    }
    dominant = max(terms, key=terms.get)
    return RunEstimate(
        memory_bytes=sum(terms.values()),
        dominant=dominant,
        wear_steps=steps,
        passages=passages,
        disk_bytes=disk,
        steps_key=steps_key,
    )


def free_disk_bytes(folder) -> float:
    """Free bytes on the file system that holds ``folder`` (or its nearest existing parent)."""
    path = Path(folder).resolve()
    while not path.exists():
        path = path.parent
    return float(shutil.disk_usage(path).free)


def check_free_disk(est: RunEstimate, folder, flag="--out"):
    """Refuse a run whose result and checkpoint would not fit on the disk of its output folder."""
    free = free_disk_bytes(folder)
    if est.disk_bytes > free:
        raise ParameterError(
            flag,
            f"the run writes up to {est.disk_bytes / 1e9:.3g} GB (result.npz, its "
            f"checkpoint, tables and figures: up to {est.wear_steps} wear steps), more than the "
            f"{free / 1e9:.3g} GB free there; fewer steps ({est.steps_key}) or another folder",
            str(folder),
        )


def preflight(
    groups, source=None, memory_limit_bytes=None, max_wear_steps=MAX_WEAR_STEPS, settings_read=True
) -> RunEstimate:
    """Check every group (:class:`~diffwear_ti.runs.sweep.RunGroup`) of a run; returns its :class:`RunEstimate`.

    The counts, the measured traverses (read, not yet on the grid) and the memory come first, so that nothing is
    allocated on a grid the run could not hold and nothing reads a traverse's hardness before its own checks.
    """
    if settings_read:
        check_settings_read(groups, source)
    for group in groups:
        base, cfgs = group.base, group.variant_configs
        track_length = base.numerics.model_bays * base.track.sleeper_spacing_m
        try:
            section = section_grid.SectionGeometry.from_config(base, track_length)
        except ValueError as err:
            raise ParameterError("numerics.model_bays", str(err).split(": ", 1)[-1], source) from None
        for cfg in cfgs:
            try:
                check_same_engine(base, cfg)
            except ValueError as err:
                key, reason = str(err).split(": ", 1)
                raise ParameterError(key, reason, source) from None
        members = sum(len(c.traffic_vehicles) * c.traffic.samples_per_vehicle for c in cfgs)
        most = INT32_MAX // section.n_points  # every passage's wear row is a stretch of one flat table
        if members > most:
            raise ParameterError(
                "traffic.samples_per_vehicle",
                f"{members} passages per wear step is more than "
                f"the {most} whose wear rows of {section.n_points} section points the kernels "
                f"index in 32 bits",
                source,
            )
        steps = cfgs[0].study.total_mgt / cfgs[0].numerics.wear_step_mgt
        if steps > max_wear_steps:
            raise ParameterError(
                "study.total_mgt",
                f"{cfgs[0].study.total_mgt:g} MGT in steps of "
                f"{cfgs[0].numerics.wear_step_mgt:g} MGT is {steps:.3g} wear steps, more than "
                f"{max_wear_steps} (raise numerics.wear_step_mgt)",
                source,
            )
    warnings = check_traverses(groups, source)
    est = estimate(groups, groups[0].base.numerics.model_bays * groups[0].base.track.sleeper_spacing_m)
    est.warnings = warnings
    limit = available_memory_bytes() if memory_limit_bytes is None else memory_limit_bytes
    if est.memory_bytes > limit:
        key, what = est.dominant
        raise ParameterError(
            key,
            f"the run needs about {est.memory_bytes / 1e9:.3g} GB, more than the "
            f"{limit / 1e9:.3g} GB limit (--memory-limit-gb; default the memory available); most "
            f"of it is {what}",
            source,
        )
    check_configs(groups, source)
    for note in profile_files.take_notes():
        say(f"note: {note}")
    return est
