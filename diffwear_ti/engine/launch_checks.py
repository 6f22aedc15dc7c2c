"""The engine's own refusals, before any kernel runs: the member table, the contact rows, the hardness and
wear-factor rows and the record count of a launch, each refused with its reason. The bounds of the model's
validity are config.bounds' (the checks before a run read the same)."""

from dataclasses import dataclass

import numpy as np

from ..config import bounds
from .bogie_frame import MAX_AXLES
from .contact_rows import ContactRows
from .layouts import CONTACT_ROW, MEMBER, RECORD
from .member_rows import one_wheel_model
from .state import modal_columns


@dataclass(frozen=True)
class LaunchLimits:
    """What one engine's launches are checked against: the contact rows' length (points, the section grid plus
    its margins), the section's points, the time step (s), the track model's length and sleeper spacing (m),
    its largest static wheel load (N), its modal cut-off (Hz) and modes, and the limit tables' largest mu."""

    row_points: int
    section_points: int
    dt_s: float
    track_length_m: float
    sleeper_spacing_m: float
    max_wheel_load_n: float
    cutoff_hz: float
    n_modes: int
    mu_max: float


def track_holds_reason(track_length_m, sleeper_spacing_m):
    """Why a bogie's passage is refused where track_holds is false."""
    margin = bounds.TRACK_END_CLEARANCE_BAYS * sleeper_spacing_m
    return (
        f"the {track_length_m:.2f} m track model cannot hold the bogie: from its last wheel's start to its "
        f"leading wheel's end the passage must stay {margin:.2f} m clear of the model's ends (a shorter "
        f"spacing, a shorter numerics.run_in_length_m or a longer model: numerics.model_bays)"
    )


def check_tables(members, rows, limits: LaunchLimits):
    """members (float64) and rows (a NumPy array, or the :class:`ContactRows` of the row kernel, whose inputs it
    checked) in the shapes the kernel reads, finite, the Hertz constant > 0."""
    members = np.asarray(members, dtype=np.float64)
    if not isinstance(rows, ContactRows):
        rows = np.asarray(rows, dtype=np.float64)
    if members.ndim != 2 or members.shape[1] != MEMBER.count:
        raise ValueError(f"members: needs shape (n, {MEMBER.count}), got {members.shape}")
    shape = tuple(rows.shape)
    if len(shape) != 3 or shape[1] != CONTACT_ROW.count or shape[2] != limits.row_points:
        raise ValueError(
            f"rows: needs shape (n_rows, {CONTACT_ROW.count}, {limits.row_points}) "
            f"(the section grid plus its margins), got {shape}"
        )
    if not np.all(np.isfinite(members)):
        raise ValueError("members: every parameter must be finite")
    if isinstance(rows, np.ndarray):
        if not np.all(np.isfinite(rows)):
            raise ValueError("rows: every value must be finite")
        if np.any(rows[:, CONTACT_ROW.hertz_constant] <= 0):
            raise ValueError("rows: the Hertz constant must be > 0")
    return members, rows


def check_members(members, rows, limits: LaunchLimits):
    """The checked (members, rows): their tables (check_tables), then every member's parameters within the
    model's bounds (config.bounds), on the track model and inside the kernel's 32-bit indices."""
    members, rows = check_tables(members, rows, limits)
    col = MEMBER.unpack(members)
    idx = col["row"]
    if np.any(idx < 0) or np.any(idx >= rows.shape[0]) or np.any(idx != np.round(idx)):
        raise ValueError(f"members: row index must be an integer in [0, {rows.shape[0]})")
    if np.any(col["speed_m_s"] <= 0):
        raise ValueError("members: speed_m_s must be > 0")
    broken = bounds.passage_out_of_bounds(
        col["static_load_n"],
        col["speed_m_s"],
        col["friction_coefficient"],
        limits.sleeper_spacing_m,
        limits.cutoff_hz,
        limits.max_wheel_load_n,
        limits.mu_max,
    )
    if broken is not None:
        quantity, reason = broken
        what = {
            "friction_coefficient": "friction_coefficient",
            "static_wheel_load": "static wheel load",
            "speed": f"speed_m_s up to {col['speed_m_s'].max():.1f} m/s",
        }[quantity]
        raise ValueError(f"members: {what} {reason}")
    start = col["start_x_m"]
    end = start + col["n_steps"] * col["speed_m_s"] * limits.dt_s
    bogie = col["axles"] > 1
    spacing = np.where(bogie, col["axle_spacing_m"], 0.0)
    holds = bounds.track_holds(start, end, col["axles"], spacing, limits.track_length_m, limits.sleeper_spacing_m)
    if np.any(bogie & ((spacing <= 0) | ~holds)):  # a bogie's leading wheel runs its spacing further
        raise ValueError(f"axle_spacing_m: {track_holds_reason(limits.track_length_m, limits.sleeper_spacing_m)}")
    if not np.all(holds):
        margin = bounds.TRACK_END_CLEARANCE_BAYS * limits.sleeper_spacing_m
        raise ValueError(
            f"members: every passage must stay {margin:.2f} m clear of the "
            f"{limits.track_length_m:.2f} m track model's ends"
        )
    first = col["first_step"]
    if np.any(first < 0) or np.any(first >= col["n_steps"]) or np.any(first != np.round(first)):
        raise ValueError("members: first_step must be an integer in [0, n_steps)")
    per_member = max(limits.section_points, limits.n_modes * modal_columns(int(col["axles"].max())))
    if members.shape[0] * per_member > bounds.INT32_MAX:
        raise ValueError(
            f"members: {members.shape[0]} in one launch is more than the "
            f"{bounds.INT32_MAX // per_member} whose wear rows and modal states the kernel indexes "
            f"in 32 bits"
        )
    return members, rows


def check_record_every(record_every):
    if not isinstance(record_every, int) or isinstance(record_every, bool) or record_every < 1:
        raise ValueError(f"record_every: must be a positive integer, got {record_every!r}")


def check_record_count(n_members, n_record):
    """n_members x n_record records inside the kernel's 32-bit indices."""
    if n_members * n_record * RECORD.count > bounds.INT32_MAX:
        raise ValueError(
            f"record_every: {n_members} members x {n_record} records each is more than the kernel "
            f"indexes in 32 bits (record less often, or fewer members a launch)"
        )


def check_hardness(hardness_hv, members, section_points):
    """The hardness rows (n_variants, section points), HV, refused unless finite and > 0 for every variant
    a member names."""
    hardness_hv = np.asarray(hardness_hv, dtype=np.float64)
    if hardness_hv.ndim != 2 or hardness_hv.shape[1] != section_points:
        raise ValueError(
            f"hardness_hv: needs shape (n_variants, {section_points}) on the section grid, got {hardness_hv.shape}"
        )
    if not np.all(np.isfinite(hardness_hv)) or np.any(hardness_hv <= 0):
        raise ValueError("hardness_hv: must be finite and > 0 everywhere")
    variant = members[:, MEMBER.variant]
    if np.any(variant < 0) or np.any(variant >= hardness_hv.shape[0]):
        raise ValueError(f"members: variant index must lie in [0, {hardness_hv.shape[0]})")
    return hardness_hv


def check_wear_scale(wear_scale, hardness_hv):
    """The wear factor rows, in the hardness rows' shape, finite and >= 0."""
    wear_scale = np.asarray(wear_scale, dtype=np.float64)
    if wear_scale.shape != hardness_hv.shape or not np.all(np.isfinite(wear_scale)) or np.any(wear_scale < 0):
        raise ValueError(f"wear_scale: needs the hardness rows' shape {hardness_hv.shape}, finite and >= 0")
    return wear_scale


def launch_axles(members, config_switches, track_model):
    """The wheels on one rail of every member of a launch (``MEMBER.axles``: one count a launch, 1 to 3), refused
    where the contact model or the track model runs one wheel only."""
    axles = members[:, MEMBER.axles]
    if np.any(axles != np.round(axles)) or np.any(axles < 1) or np.any(axles > MAX_AXLES):
        raise ValueError(f"members: axles must be an integer in [1, {MAX_AXLES}]")
    if np.any(axles != axles[0]):
        raise ValueError(f"members: one launch runs one axle count, got {sorted(set(axles.astype(int)))}")
    count = int(axles[0])
    if np.any(members[:, MEMBER.framed] != members[0, MEMBER.framed]):
        raise ValueError("members: one launch runs one suspension (framed or independent)")
    refusal = one_wheel_model(config_switches["non_hertzian"], track_model)
    if count > 1 and refusal is not None:
        raise ValueError(": ".join(refusal))
    return count
