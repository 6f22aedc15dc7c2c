"""A wear step's members in one kernel launch per axle count.

The wheels on one rail are a compile-time count of the kernel (launch_checks.launch_axles), so a traffic that mixes
vehicles of different axle counts (a Bo-Bo and a Co-Co) runs the members of each count, and suspension, together in
a launch of their own, the launches in ascending order of the count. Each launch's wear rows are summed into the
step's groups before the next launch, which may reuse the buffers; a group whose members lie in several launches
gets their sums added in the launches' order. Every sum is in a fixed order, so a step is bit-identical for the same
inputs and thread count, and a traffic of one axle count is one launch, with the bits of a single launch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..engine.layouts import MEMBER


@dataclass
class StepResult:
    """One wear step's results in the step's member and group order."""

    summary: dict
    """Per member, each summary column (engine.state.SUMMARY)."""
    wear: np.ndarray
    """groups x section points: each group's weighted sum of its members' wear rows."""
    damage: np.ndarray = None
    """With the fatigue on, groups x section points: the same sum of the members' T-gamma damage rows."""
    fi_surface: np.ndarray = None
    """With the fatigue on, members x yield laws x section points (EnsembleResult.fi_surface)."""


def launch_members(members):
    """Each launch's member indices, in member order: one launch per (axle count, suspension), in ascending order."""
    keys = np.asarray(members)[:, [MEMBER.axles, MEMBER.framed]]
    return [np.flatnonzero(np.all(keys == key, axis=1)) for key in sorted({tuple(k) for k in keys.tolist()})]


def local_index(member_index, launch, n_members):
    """member_index (groups x k, -1 for none) as indices into the launch's members; -1 for a member not in it."""
    position = np.full(n_members, -1, dtype=np.int32)
    position[launch] = np.arange(len(launch), dtype=np.int32)
    return np.where(member_index >= 0, position[np.maximum(member_index, 0)], -1).astype(np.int32)


def run_wear_step(engine, members, rows, member_index, weight, **run_options) -> StepResult:
    """Run a wear step's members (engine.run without records, ``run_options`` its keywords: hardness_hv,
    wear_scale) in one launch per axle count, and sum each group's wear (and damage) rows with the weights
    (DynamicsEngine.sum_wear's member_index and weight, indices into ``members``)."""
    members = np.asarray(members)
    member_index = np.asarray(member_index)
    launches = launch_members(members)
    if len(launches) == 1:  # one axle count: the launch as it is, bit for bit
        result = engine.run(members, rows, record=False, **run_options)
        fatigue = result.damage_buffer is not None
        damage = engine.sum_wear(result, member_index, weight, rows=result.damage_buffer) if fatigue else None
        wear = engine.sum_wear(result, member_index, weight)
        return StepResult(result.summary, wear, damage, result.fi_surface if fatigue else None)
    n = members.shape[0]
    summary, fi_surface, wear, damage = {}, None, None, None
    seen = np.zeros(member_index.shape[0], dtype=bool)
    for launch in launches:
        result = engine.run(members[launch], rows, record=False, **run_options)
        index = local_index(member_index, launch, n)
        has = np.any(index >= 0, axis=1)
        first, again = has & ~seen, has & seen
        seen |= has
        wear = add_in_order(wear, engine.sum_wear(result, index, weight), first, again)
        if result.damage_buffer is not None:
            part = engine.sum_wear(result, index, weight, rows=result.damage_buffer)
            damage = add_in_order(damage, part, first, again)
            fi_surface = place(fi_surface, result.fi_surface, launch, n)
        for column, values in result.summary.items():
            summary[column] = place(summary.get(column), values, launch, n)
    return StepResult(summary, wear, damage, fi_surface)


def add_in_order(total, part, first, again):
    """total (groups x points, None before the first launch) with a launch's sums: set for the groups it is the
    first launch of (``first``), added for those an earlier launch began (``again``)."""
    total = np.zeros_like(part) if total is None else total
    total[first] = part[first]
    total[again] += part[again]
    return total


def place(table, values, launch, n_members):
    """table (members x ..., None before the first launch) with a launch's per-member values in its rows."""
    table = np.empty((n_members,) + values.shape[1:], values.dtype) if table is None else table
    table[launch] = values
    return table
