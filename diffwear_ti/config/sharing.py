"""Which keys the variants of one kernel launch must share: the shared value groups and the ENGINE options
declared in :mod:`diffwear_ti.config.options`."""

from __future__ import annotations

from .options import RAIL_KEYS_PER_VARIANT, SHARED_GROUPS, WEAR_KEYS_PER_VARIANT, engine_options
from .study_config import Config


def engine_keys(config: Config):
    """{(group, key): value} of everything the variants of one kernel launch must share."""
    d = config.to_dict()
    out = {
        (g, k): v
        for g in SHARED_GROUPS
        for k, v in getattr(config, g).to_dict().items()
        if not (g == "wear" and k in WEAR_KEYS_PER_VARIANT)
    }
    out.update({("rail", k): v for k, v in d["rail"].items() if k not in RAIL_KEYS_PER_VARIANT})
    out.update(engine_options(config))
    return out


def check_same_engine(config: Config, other: Config):
    """Variants run in one kernel launch share the track, section, wear law, numerics, the rail's elastic data
    and the contact model; this refuses a per-variant config that differs there, naming the key."""
    if other is config:
        return
    a, b = engine_keys(config), engine_keys(other)
    for (group, key), value in a.items():
        if b[(group, key)] != value:
            raise ValueError(
                f"{group}.{key}: differs between variants run together "
                f"({value!r} and {b[(group, key)]!r}); these keys are shared by one run"
            )
