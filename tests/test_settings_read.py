"""A setting the chosen model does not read is refused before anything runs, naming the key and the option that would
read it (a weld's Delta on a homogeneous rail ran as a homogeneous rail, exit 0); a sweep that reads it somewhere
keeps it."""

import dataclasses
import math

import pytest

from diffwear_ti.cli import main
from diffwear_ti.config import groups, variant, vehicle
from diffwear_ti.config.study_config import Config, toml_text
from diffwear_ti.core.errors import ParameterError
from diffwear_ti.runs.preflight import preflight
from diffwear_ti.runs.sweep import plan

HOMOGENEOUS = {
    "hardness_model": "homogeneous",
    "variation_length_m": 0.07,
    "magnitude_hv": 0.0,
    "repair_length_m": 0.03,
}


def with_tables(data, **tables):
    """The study's data with each table's keys set (``variant`` and ``vehicle``: their first table)."""
    for name, keys in tables.items():
        table = data[name][0] if name in ("variant", "vehicle") else data.setdefault(name, {})
        table.update(keys)
    return data


def check(data):
    preflight(plan(data, "cfg.toml").groups, "cfg.toml", memory_limit_bytes=math.inf)


UNREAD = [
    ("variant[0].magnitude_hv", {"variant": {**HOMOGENEOUS, "magnitude_hv": 140.0}}, "variant[0].hardness_model"),
    ("variant[0].weld_hardness_hv", {"variant": {**HOMOGENEOUS, "weld_hardness_hv": 320.0}}, "'weld_repair'"),
    ("variant[0].hardness_csv", {"variant": {**HOMOGENEOUS, "hardness_csv": "traverse.csv"}}, "'csv'"),
    ("variant[0].geometry_csv", {"variant": {"geometry_csv": "dip.csv"}}, "variant[0].geometry_model = 'flat'"),
    ("variant[0].dip_angle_rad", {"variant": {"dip_angle_rad": 0.004}}, "'dipped_weld'"),
    (
        "variant[0].irregularity_height_m",
        {"variant": {"geometry_model": "dipped_weld", "dip_angle_rad": 0.004, "irregularity_height_m": -2e-4}},
        "'cosine'",
    ),
    ("vehicle[0].creepage", {"vehicle": {"creepage": 0.002}}, "vehicle[0].traction_mode = 'constant_torque'"),
    ("vehicle[0].axle_spacing_m", {"vehicle": {"axle_spacing_m": 2.6}}, "vehicle[0].axles = 1"),
    (
        "vehicle[0].primary_stiffness_n_m",
        {"vehicle": {"axles": 2, "suspension": "independent", "primary_stiffness_n_m": 1.5e6}},
        "'independent'",
    ),
    ("wear.k_mild", {"wear": {"law": "frictional_work", "k_mild": 2e-4}}, "wear.law = 'frictional_work'"),
    ("wear.frictional_work_rate_m2_n", {"wear": {"frictional_work_rate_m2_n": 2e-13}}, "wear.law = 'archard'"),
    ("wear.filter_cutoff_m", {"wear": {"contact_filter": False, "filter_cutoff_m": 0.01}}, "contact_filter = false"),
    ("study.max_step_depth_m", {"study": {"max_step_depth_m": 5e-5}}, "study.step_mode = 'fixed_mgt'"),
    ("rail.shear_coefficient", {"rail": {"shear_coefficient": 0.5}}, "track.rail_beam = 'euler_bernoulli'"),
]


@pytest.mark.parametrize("key,tables,option", UNREAD, ids=[case[0] for case in UNREAD])
def test_a_setting_the_model_does_not_read_is_refused_naming_it(short_study, key, tables, option):
    data = with_tables(short_study(), **tables)
    with pytest.raises(ParameterError, match="has no effect") as refusal:
        check(data)
    assert refusal.value.key == key
    assert option in refusal.value.reason and "leave the key out" in refusal.value.reason


def test_the_command_refuses_it_before_an_output_is_made(short_study, tmp_path, capsys):
    """The audit's case: Delta and lambda given, hardness_model forgotten; the run printed a verdict on a
    homogeneous rail and exited 0."""
    data = short_study()
    data["variant"] = [{"name": "forgot", "variation_length_m": 0.07, "magnitude_hv": 140.0}]
    path, out = tmp_path / "forgot.toml", tmp_path / "out"
    path.write_text(toml_text(data))
    assert main(["run", str(path), "--out", str(out), "--threads", "2"]) == 2
    err = capsys.readouterr().err
    assert "variant[0].magnitude_hv: has no effect with variant[0].hardness_model = 'homogeneous'" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize(
    "tables,sweep",
    [
        (
            {"variant": {**HOMOGENEOUS, "magnitude_hv": 140.0}},
            {"variant.hardness_model": ["homogeneous", "weld_repair"]},
        ),
        ({"vehicle": {"axle_spacing_m": 2.6}}, {"vehicle[0].axles": [1, 2]}),
        ({"wear": {"frictional_work_rate_m2_n": 2e-13}}, {"wear.law": ["archard", "frictional_work"]}),
    ],
)
def test_a_sweep_that_reads_the_setting_somewhere_keeps_it(short_study, tables, sweep):
    data = with_tables(short_study(), **tables)
    data["sweep"] = sweep
    check(data)


def test_a_sweep_of_a_setting_no_combination_reads_is_refused(short_study):
    data = with_tables(short_study(), variant=dict(HOMOGENEOUS))
    data["sweep"] = {"variant.magnitude_hv": [60.0, 140.0]}
    with pytest.raises(ParameterError, match="has no effect") as refusal:
        check(data)
    assert refusal.value.key == "variant[0].magnitude_hv"


def test_a_setting_at_its_default_is_no_setting(short_study):
    """A config written whole (every key, as a run's config.toml is) holds the keys of the other options at their
    defaults: it is accepted, and so is the Python API's Config with any values (it refuses only at a run)."""
    data = with_tables(short_study(), variant=dict(HOMOGENEOUS), wear={"frictional_work_rate_m2_n": 1.24e-13})
    check(data)
    config = Config.from_dict(data)
    assert config.unused_settings() == {}
    odd = dataclasses.replace(config.variants[0], magnitude_hv=60.0)
    assert list(config.replace(variants=(odd,)).unused_settings()) == ["variant[0].magnitude_hv"]


GROUPS = [*(getattr(groups, name) for name in groups.__dict__ if name[0].isupper()), vehicle.Vehicle, variant.Variant]


@pytest.mark.parametrize("group", [g for g in GROUPS if dataclasses.is_dataclass(g)], ids=lambda g: g.__name__)
def test_each_used_with_names_an_option_of_its_group_and_values_it_takes(group):
    fields = {f.name: f for f in dataclasses.fields(group)}
    for f in fields.values():
        for option, values in f.metadata.get("used_with", {}).items():
            assert option in fields, f"{group.__name__}.{f.name}: {option}"
            meta = fields[option].metadata
            allowed = meta["choices"] if meta["check"] == "choice" else range(meta["lo"], meta["hi"] + 1)
            assert values and set(values) <= set(allowed), f"{group.__name__}.{f.name}: {values}"


def test_a_sweep_whose_only_reading_point_is_the_default_is_refused(short_study):
    """A sweep of Delta over [0, 140] on a homogeneous rail: the 0 is the default, not a setting, and no point reads
    the 140."""
    data = with_tables(short_study(), variant=dict(HOMOGENEOUS))
    data["sweep"] = {"variant.magnitude_hv": [0.0, 140.0]}
    with pytest.raises(ParameterError, match="has no effect"):
        check(data)


def test_with_parameter_draws_each_variant_answers_for_its_own_keys(short_study):
    """Parameter draws make each of several [[variant]] tables a case of its own: a homogeneous variant given a
    lambda is refused, named, though the weld-repair variant beside it reads its own."""
    from diffwear_ti.config.calibration import DRAWS_TABLE

    data = short_study()
    data["variant"].append({"name": "forgot", "variation_length_m": 0.05})
    data[DRAWS_TABLE] = [{"wear.coefficient_scale": 1.0}, {"wear.coefficient_scale": 1.1}]
    with pytest.raises(ParameterError, match="variation_length_m: has no effect") as refusal:
        check(data)
    assert "(variant 'forgot')" in str(refusal.value)
    data["variant"][1]["hardness_model"] = "weld_repair"
    check(data)
