"""Sweeps: a ``[sweep]`` table of a config names parameters and their values; every combination
becomes one variant, and variants that share the track, section, wear law and numerics run
together in the same kernel launches.

Keys are ``group.key`` (``contact.friction_coefficient``, ``rail.hardness_hv``, ``traffic.seed``,
``wear.placement``, ...), ``variant.key`` (the config's single ``[[variant]]``), ``vehicle.key``
(every vehicle) or ``vehicle[i].key`` (one of them). Combinations whose engine-level keys differ
(the shared groups and ENGINE options of config.options: ``wear``, ``numerics``, ``track``, ``section``,
``study``, ``plasticity``, the rail's elastic data, ``contact.model``) run one after
another and are merged into one result.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from dataclasses import dataclass

from ..config.calibration import DRAW_KEY, DRAWS_TABLE
from ..config.data import assign_key, same_setting
from ..config.sharing import engine_keys
from ..config.study_config import Config
from ..config.variant import Variant
from ..core.errors import ParameterError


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
    draws = data.pop(DRAWS_TABLE, None) or []
    if not isinstance(sweep, dict):
        raise ParameterError("sweep", "must be a table of key = [values]", source)
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise ParameterError("case", "must be an array of tables ([[case]])", source)
    for key, values in sweep.items():
        if not isinstance(values, list) or not values:
            raise ParameterError(f"sweep.{key}", "must be a non-empty list of values", source)
    rail = data.get("rail") if isinstance(data.get("rail"), dict) else {}
    if "rail.grade" in sweep and "hardness_hv" in rail and "rail.hardness_hv" not in sweep:
        raise ParameterError(
            "sweep.rail.grade",
            "rail.hardness_hv is given, and an explicit hardness wins over the "
            "grade: the sweep would change nothing (remove rail.hardness_hv)",
            source,
        )
    check_cases(cases, sweep, source)
    named_by_case = False
    if draws:
        sweep = {**sweep, DRAW_KEY: list(range(len(draws)))}
        if isinstance(data.get("variant"), list) and len(data["variant"]) > 1:
            (data, cases), named_by_case = variants_as_cases(data, cases, source), True
    keys = list(sweep)
    combos = list(itertools.product(*(sweep[k] for k in keys))) if keys else [()]
    if cases:
        keys = ["case"] + keys
        combos = [(c["name"],) + combo for c in cases for combo in combos]
    configs, labels = [], []
    base_name = None
    for combo in combos:
        cfg = combination(data, keys, combo, {c["name"]: c for c in cases}, draws, source)
        base_name = base_name or cfg.variants[0].name
        label = "__".join(f"{k.split('.')[-1]}={v}" if k != "case" else str(v) for k, v in zip(keys, combo)) or None
        if label:
            name = label if named_by_case else f"{base_name}__{label}"
            cfg = cfg.replace(variants=(dataclasses.replace(cfg.variants[0], name=name),))
        configs.append(cfg)
        labels.append(label)
    swept = {k: [c[i] for c in combos] for i, k in enumerate(keys)}
    return configs, labels, swept


def check_cases(cases, sweep, source):
    """Every [[case]] named, and none setting a key the sweep sets too (the sweep would overwrite it)."""
    for i, case in enumerate(cases):
        if not isinstance(case.get("name"), str):
            raise ParameterError(f"case[{i}].name", "every [[case]] needs a name", source)
        both = [key for key in case if any(same_setting(key, swept) for swept in sweep)]
        if both:
            raise ParameterError(
                f"case[{i}].{both[0]}",
                f"is swept too: [sweep] sets it in every combination, over the case's {case[both[0]]!r}; set it in "
                f"the cases or sweep it, not both",
                source,
            )


def combination(data, keys, combo, cases, draws, source):
    """The config of one combination: the case's keys, then each swept key's value (a parameter draw's keys)."""
    d = copy.deepcopy(data)
    values = combo
    if cases:
        for key, value in cases[combo[0]].items():
            if key != "name":
                assign_key(d, key, value, source)
        values = combo[1:]
    for key, value in zip(keys[1:] if cases else keys, values):
        for k, v in draws[value].items() if key == DRAW_KEY else [(key, value)]:
            assign_key(d, k, v, source)
    cfg = Config.from_dict(d, source=source)
    if keys and len(cfg.variants) != 1:
        raise ParameterError("variant", "a sweep builds the variants itself: give one [[variant]] at most", source)
    return cfg


def variants_as_cases(data, cases, source):
    """(config data, cases): the several [[variant]] tables become cases (each variant's every key, named by
    it), so that each runs once per parameter draw."""
    if cases:
        raise ParameterError(
            "case",
            "parameter draws (--calibration) over several [[variant]] tables take no [[case]] list as well",
            source,
        )
    tables = [Variant.from_dict(v, "variant", source).to_dict() for v in data["variant"]]
    cases = [{"name": t["name"], **{f"variant.{k}": v for k, v in t.items()}} for t in tables]
    return {**data, "variant": [tables[0]]}, cases


def _engine_signature(cfg: Config):
    return repr(sorted(engine_keys(cfg).items()))


@dataclass
class RunGroup:
    """Combinations of a run that share kernel launches."""

    base: Config
    """The config the engine is built from, with one variant per combination."""
    variant_configs: list
    """One config per variant, in the base's variant order."""
    indices: list
    """Each variant's position among the run's combinations (in the merged result)."""

    @property
    def total_mgt(self) -> float:
        return self.variant_configs[0].study.total_mgt


@dataclass
class Plan:
    """What a config runs: every combination's config, in order, and the groups of them that share kernel
    launches (:class:`RunGroup`)."""

    configs: list
    swept: dict
    groups: list

    @property
    def n_variants(self) -> int:
        return sum(len(group.base.variants) for group in self.groups)

    @property
    def total_mgt(self) -> float:
        return sum(group.total_mgt for group in self.groups)


def single_group(config: Config, variant_configs=None) -> Plan:
    """The plan of one config's variants run together (each with its own config, or ``config``)."""
    n = len(config.variants)
    group = RunGroup(config, list(variant_configs or [config] * n), list(range(n)))
    return Plan(configs=[config], swept={}, groups=[group])


def plan(data: dict, source=None) -> Plan:
    """Expand the sweep and group the combinations that can share kernel launches."""
    configs, _, swept = expand(data, source)
    if len(configs) == 1 and not swept:
        return single_group(configs[0])
    by_signature = {}
    for i, cfg in enumerate(configs):
        by_signature.setdefault(_engine_signature(cfg), []).append(i)
    groups = []
    for indices in by_signature.values():
        variant_configs = [configs[i] for i in indices]
        base = variant_configs[0].replace(variants=tuple(c.variants[0] for c in variant_configs))
        groups.append(RunGroup(base, variant_configs, indices))
    return Plan(configs=configs, swept=swept, groups=groups)
