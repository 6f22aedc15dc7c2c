"""Sweeps: a ``[sweep]`` table of a config names parameters and their values; every combination
becomes one variant, and variants that share the track, section, wear law and numerics run
together in the same kernel launches.

Keys are ``group.key`` (``contact.friction_coefficient``, ``rail.hardness_hv``, ``traffic.seed``,
``wear.placement``, ...), ``variant.key`` (the config's single ``[[variant]]``), ``vehicle.key``
(every vehicle) or ``vehicle[i].key`` (one of them). Combinations whose engine-level keys differ
(``wear``, ``numerics``, ``track``, ``section``, ``study``, the rail's elastic data) run one after
another and are merged into one result.
"""

from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass

import numpy as np

from ..config.parameters import Config, ParameterError
from ..study.wear_loop import StudyResult, engine_keys, run_study

_KEY = re.compile(r"^(?P<group>[a-z_]+)(\[(?P<index>\d+)\])?\.(?P<key>[a-z0-9_]+)$")


def _assign(data, dotted, value, source):
    m = _KEY.match(dotted)
    if not m:
        raise ParameterError(f"sweep.{dotted}", "keys look like 'group.key' or 'vehicle[i].key'", source)
    group, index, key = m["group"], m["index"], m["key"]
    if group in ("vehicle", "variant"):
        tables = data.setdefault(group, [{}])
        if group == "variant" and len(tables) != 1:
            raise ParameterError(f"sweep.{dotted}", "a sweep over variant keys needs exactly one [[variant]]", source)
        targets = tables if index is None else [tables[int(index)]] if int(index) < len(tables) else None
        if targets is None:
            raise ParameterError(f"sweep.{dotted}", f"there is no {group}[{index}]", source)
        for t in targets:
            t[key] = value
    else:
        data.setdefault(group, {})[key] = value


def expand(data: dict, source=None):
    """(configs, labels, swept) for every combination of the config's ``[[case]]`` list and ``[sweep]``.

    ``[[case]]`` tables are explicit alternatives (a ``name`` and dotted keys, e.g. the paper's four
    modelling features); ``[sweep]`` gives the product of its value lists; both together give every
    case times every sweep point. configs[i] is a full config whose single variant is combination i;
    swept maps each swept key (and ``case``) to its value per combination.
    """
    data = copy.deepcopy(data)
    sweep = data.pop("sweep", None) or {}
    cases = data.pop("case", None) or []
    if not isinstance(sweep, dict):
        raise ParameterError("sweep", "must be a table of key = [values]", source)
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise ParameterError("case", "must be an array of tables ([[case]])", source)
    for key, values in sweep.items():
        if not isinstance(values, list) or not values:
            raise ParameterError(f"sweep.{key}", "must be a non-empty list of values", source)
    for i, case in enumerate(cases):
        if not isinstance(case.get("name"), str):
            raise ParameterError(f"case[{i}].name", "every [[case]] needs a name", source)
    keys = list(sweep)
    combos = list(itertools.product(*(sweep[k] for k in keys))) if keys else [()]
    case_list = cases or [None]
    if cases:
        keys = ["case"] + keys
        combos = [(c["name"],) + combo for c in cases for combo in combos]
    configs, labels = [], []
    base_name = None
    for combo in combos:
        d = copy.deepcopy(data)
        values = combo
        if cases:
            case = next(c for c in case_list if c["name"] == combo[0])
            for key, value in case.items():
                if key != "name":
                    _assign(d, key, value, source)
            values = combo[1:]
        for key, value in zip(keys[1:] if cases else keys, values):
            _assign(d, key, value, source)
        cfg = Config.from_dict(d, source=source)
        if keys and len(cfg.variants) != 1:
            raise ParameterError("variant", "a sweep builds the variants itself: give one [[variant]] at most",
                                 source)
        base_name = base_name or cfg.variants[0].name
        label = "__".join(f"{k.split('.')[-1]}={v}" if k != "case" else str(v) for k, v in zip(keys, combo)) or None
        if label:
            variant = cfg.variants[0].__class__(**{**cfg.variants[0].to_dict(), "name": f"{base_name}__{label}"})
            cfg = cfg.replace(variants=(variant,))
        configs.append(cfg)
        labels.append(label)
    swept = {k: [c[i] for c in combos] for i, k in enumerate(keys)}
    return configs, labels, swept


def _engine_signature(cfg: Config):
    return repr(sorted(engine_keys(cfg).items()))


@dataclass
class Plan:
    """What a config runs: every combination's config, in order, and the groups of them that share kernel
    launches (base config, one config per variant, each variant's position in the merged result)."""

    configs: list
    swept: dict
    groups: list

    @property
    def n_variants(self) -> int:
        return sum(len(base.variants) for base, _, _ in self.groups)

    @property
    def total_mgt(self) -> float:
        return sum(members[0].study.total_mgt for _, members, _ in self.groups)

    def checks(self):
        """(base config, one config per variant) of every group, for validate.preflight."""
        return [(base, members) for base, members, _ in self.groups]


def plan(data: dict, source=None) -> Plan:
    """Expand the sweep and group the combinations that can share kernel launches."""
    configs, _, swept = expand(data, source)
    if len(configs) == 1 and not swept:
        config = configs[0]
        n = len(config.variants)
        return Plan(configs=configs, swept={}, groups=[(config, [config] * n, list(range(n)))])
    by_signature = {}
    for i, cfg in enumerate(configs):
        by_signature.setdefault(_engine_signature(cfg), []).append(i)
    groups = []
    for indices in by_signature.values():
        members = [configs[i] for i in indices]
        groups.append((members[0].replace(variants=tuple(c.variants[0] for c in members)), members, indices))
    return Plan(configs=configs, swept=swept, groups=groups)


def run_configs(data: dict, source=None, run_plan=None, checkpoint_dir=None, progress=None, client=None,
                unit_variants=None, **run_kwargs) -> StudyResult:
    """Run every group of combinations that can share kernel launches, one after another, and merge.

    Every group is checked before the first runs. progress: True for one progress bar over all groups, or a
    callable(step, mgt, total_mgt, elapsed_s) per group. client: a Dask client: the groups run as work units
    on its cluster (:mod:`diffwear_ti.distributed`; ``unit_variants`` variants a unit), with the same result.
    """
    from ..study.wear_loop import ProgressBar
    from .preflight import preflight

    run_plan = run_plan or plan(data, source)
    if not run_kwargs.pop("checked", False):
        preflight(run_plan.checks(), source, memory_limit_bytes=run_kwargs.pop("memory_limit_bytes", None))
    run_kwargs.pop("memory_limit_bytes", None)
    if client is not None:
        from .distributed import run_on_cluster

        return run_on_cluster(run_plan, client, checkpoint_dir=checkpoint_dir, resume=run_kwargs.get("resume", False),
                              unit_variants=unit_variants, progress=progress is True, log=run_kwargs.get("log"),
                              arch=run_kwargs.get("arch", "cpu"))
    bar = ProgressBar(run_plan.total_mgt) if progress is True else None
    results, order, offset = [], [], 0.0
    try:
        for g, (base, members, indices) in enumerate(run_plan.groups):
            kwargs = dict(run_kwargs, checked=True)
            if checkpoint_dir is not None:
                kwargs["checkpoint_dir"] = (f"{checkpoint_dir}/group_{g:03d}" if len(run_plan.groups) > 1
                                            else checkpoint_dir)
            part = bar.part(offset) if bar is not None else progress
            results.append(run_study(base, variant_configs=members, progress=part, **kwargs))
            offset += members[0].study.total_mgt
            order += indices
    finally:
        if bar is not None:
            bar.close()
    if len(results) == 1 and not run_plan.swept:
        return results[0]
    merged = merge(results)
    # back into the order of the combinations
    merged = select(merged, np.argsort(order))
    merged.swept = run_plan.swept
    return merged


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
        diagnostics = {k: np.array([v[a:b].max(axis=0) if b > a else v[a] for a, b in zip(idx[:-1], idx[1:])])
                       for k, v in r.diagnostics.items()}
        for k in ("min_creepage",):
            diagnostics[k] = np.array([r.diagnostics[k][a:b].min(axis=0) for a, b in zip(idx[:-1], idx[1:])])
        out.append(StudyResult(config=r.config, x_m=r.x_m, hardness_hv=r.hardness_hv,
                               initial_profile_m=r.initial_profile_m, mgt=common, profiles_m=profiles,
                               wear_m=profiles[:-1] - profiles[1:], metrics={k: v[idx] for k, v in r.metrics.items()},
                               diagnostics=diagnostics, timings=r.timings, variant_configs=r.variant_configs))
    return out


def merge(results):
    if any(r.mgt.shape != results[0].mgt.shape or not np.allclose(r.mgt, results[0].mgt) for r in results):
        results = on_common_mgt(results)
    first = results[0]
    cat = lambda name: np.concatenate([getattr(r, name) for r in results], axis=0)  # noqa: E731
    cat1 = lambda arrs: np.concatenate(arrs, axis=1)  # noqa: E731
    variants = tuple(v for r in results for v in r.config.variants)
    timings = {}
    for r in results:
        for k, v in r.timings.items():
            timings[k] = timings.get(k, 0.0) + v
    return StudyResult(
        config=first.config.replace(variants=variants), x_m=first.x_m, hardness_hv=cat("hardness_hv"),
        initial_profile_m=cat("initial_profile_m"), mgt=first.mgt,
        profiles_m=cat1([r.profiles_m for r in results]), wear_m=cat1([r.wear_m for r in results]),
        metrics={k: cat1([r.metrics[k] for r in results]) for k in first.metrics},
        diagnostics={k: cat1([r.diagnostics[k] for r in results]) for k in first.diagnostics},
        timings=timings, variant_configs=[c for r in results for c in r.variant_configs])


def select(result: StudyResult, index):
    index = np.asarray(index)
    variants = tuple(result.config.variants[i] for i in index)
    return StudyResult(
        config=result.config.replace(variants=variants), x_m=result.x_m, hardness_hv=result.hardness_hv[index],
        initial_profile_m=result.initial_profile_m[index], mgt=result.mgt, profiles_m=result.profiles_m[:, index],
        wear_m=result.wear_m[:, index], metrics={k: v[:, index] for k, v in result.metrics.items()},
        diagnostics={k: v[:, index] for k, v in result.diagnostics.items()}, timings=result.timings,
        variant_configs=[result.variant_configs[i] for i in index], swept=result.swept)
