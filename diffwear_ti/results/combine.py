"""Results of parts of a run put together: merged over variants, a selection of variants, sampled at common MGT."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from .result import FI_SURFACE_ARRAYS, StudyResult


def on_common_mgt(results):
    """Sample every result at the MGT values all of them passed (e.g. 0, 5, 10, ... for steps of
    5, 2, 1 and 0.5 MGT): profiles and metrics there, wear and the worst diagnostics between them."""
    common = set(np.round(results[0].mgt, 9))
    for r in results[1:]:
        common &= set(np.round(r.mgt, 9))
    common = np.array(sorted(common))
    out = []
    for r in results:
        idx = np.searchsorted(np.round(r.mgt, 9), common)
        profiles = r.profiles_m[idx]
        diagnostics = {
            k: np.array([v[a:b].max(axis=0) if b > a else v[a] for a, b in itertools.pairwise(idx)])
            for k, v in r.diagnostics.items()
        }
        for k in ("min_creepage",):
            diagnostics[k] = np.array([r.diagnostics[k][a:b].min(axis=0) for a, b in itertools.pairwise(idx)])
        out.append(
            dataclasses.replace(
                r,
                mgt=common,
                profiles_m=profiles,
                wear_m=profiles[:-1] - profiles[1:],
                metrics={k: v[idx] for k, v in r.metrics.items()},
                diagnostics=diagnostics,
                swept={},
                **fatigue_on_common_mgt(r, idx),
            )
        )
    return out


def fatigue_on_common_mgt(result, idx):
    """The fatigue arrays of a result at its steps ``idx`` ({} without them): the damage index there, and
    between them the damage per MGT averaged over the steps' MGT and the largest fatigue index."""
    if result.rcf_damage_index is None:
        return {}
    step_mgt = np.diff(result.mgt)
    spans = list(itertools.pairwise(idx))
    shape = (len(spans),) + result.rcf_damage_index.shape[1:]
    per_mgt = [np.average(result.rcf_damage_per_mgt[a:b], axis=0, weights=step_mgt[a:b]) for a, b in spans]
    out = {"rcf_damage_index": result.rcf_damage_index[idx], "rcf_damage_per_mgt": np.reshape(np.array(per_mgt), shape)}
    for name in FI_SURFACE_ARRAYS:
        fi = getattr(result, name)
        if fi is not None:
            out[name] = np.reshape(np.array([np.fmax.reduce(fi[a:b], axis=0) for a, b in spans]), shape)
    return out


def merge(results):
    """The variants of every result side by side (on the MGT all of them passed, where their steps differ)."""
    if any(r.mgt.shape != results[0].mgt.shape or not np.allclose(r.mgt, results[0].mgt) for r in results):
        results = on_common_mgt(results)
    return StudyResult.side_by_side(results)


def in_study_order(parts, order, swept):
    """The parts of a run as one result in the order of its combinations: ``order`` lists the combination index
    of every variant of the parts, part after part; ``swept`` the values of the swept keys."""
    merged = merge(parts) if len(parts) > 1 else parts[0]
    merged = merged.select(np.argsort(order))
    merged.swept = swept
    return merged
