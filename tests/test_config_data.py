"""Config data edited in one place: Config.with_keys and the dotted keys a [sweep] sets are the same rule."""

import pytest

from diffwear_ti import ParameterError
from diffwear_ti.config.data import assign_key, flat_keys
from diffwear_ti.config.study_config import Config


def test_with_keys_sets_group_vehicle_and_variant_keys(paper):
    changed = paper.with_keys(
        {
            "wear.coefficient_scale": 2.7,
            "vehicle[1].speed_km_h": 70.0,
            "vehicle.wheel_inertia_kg_m2": 150.0,
            "variant.magnitude_hv": 60.0,
        }
    )
    assert changed.wear.coefficient_scale == 2.7
    assert [v.speed_km_h for v in changed.vehicles] == [paper.vehicles[0].speed_km_h, 70.0]
    assert all(v.wheel_inertia_kg_m2 == 150.0 for v in changed.vehicles)
    assert changed.variants[0].magnitude_hv == 60.0
    untouched = {
        k: v
        for k, v in flat_keys(paper.to_dict()).items()
        if k
        not in (
            "wear.coefficient_scale",
            "vehicle[1].speed_km_h",
            "vehicle[0].wheel_inertia_kg_m2",
            "vehicle[1].wheel_inertia_kg_m2",
            "variant[0].magnitude_hv",
        )
    }
    assert all(flat_keys(changed.to_dict()).get(k) == v for k, v in untouched.items())


def test_with_keys_is_what_a_sweep_assigns(paper):
    data = paper.to_dict()
    assign_key(data, "contact.friction_coefficient", 0.25)
    assert Config.from_dict(data) == paper.with_keys({"contact.friction_coefficient": 0.25})


@pytest.mark.parametrize(
    "key, value, reason",
    [
        ("wear.coefficient_scale", -1.0, "wear.coefficient_scale"),
        ("vehicle[7].speed_km_h", 80.0, "draw.vehicle[7].speed_km_h"),
        ("nonsense", 1.0, "draw.nonsense"),
    ],
)
def test_with_keys_checks_the_whole_config_again(paper, key, value, reason):
    with pytest.raises(ParameterError, match=reason.replace("[", r"\[").replace("]", r"\]")):
        paper.with_keys({key: value}, table="draw")
