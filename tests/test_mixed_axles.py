"""A traffic of vehicles of different axle counts (the paper's locos as a Bo-Bo and a Co-Co): one launch of the
kernel per axle count in each wear step (study.axle_launches), the wear of all passages summed in a fixed order."""

import dataclasses

import numpy as np
import pytest

from diffwear_ti import Study, preset
from diffwear_ti.engine.layouts import MEMBER


@pytest.fixture(scope="module")
def bogies():
    """The paper's two locos as bogies (2 and 3 axles), on one wear step of 1 MGT."""
    return preset("sichani_bezin_2019_bogies").replace(study=Study(total_mgt=1.0))


def with_shares(config, **shares):
    """The config with only the vehicles named, each with its tonnage share."""
    return config.replace(
        vehicles=tuple(dataclasses.replace(config.vehicle(name), tonnage_share=s) for name, s in shares.items())
    )


def test_mixed_axle_counts_pass_the_checks(bogies):
    """Vehicles of 2 and 3 axles in one study are no longer refused before the run."""
    from diffwear_ti.runs.preflight import check_vehicles

    assert sorted(v.axles for v in bogies.vehicles) == [2, 3]
    check_vehicles(bogies, 0, "bogies.toml", bogies.numerics.model_bays * bogies.track.sleeper_spacing_m)


def test_mixed_bogie_study_is_the_tonnage_weighted_sum_of_its_vehicles(taichi_cpu, bogies):
    """The Bo-Bo + Co-Co study's wear per MGT equals the tonnage-weighted sum of each loco's own study (tonnage
    share 1). At shares of 0.5 to the bit: a passage's weight is its share times its study-alone weight, and
    halving commutes with every rounding of the sums and the (linear) contact filter, so each vehicle's part is
    exactly half its own study's. At 0.25 and 0.75 to 1e-12 of the largest wear: scaling by 0.75 rounds, in the
    mixed study before the filter and in the sum of the studies after it."""
    from diffwear_ti.study.run import run_study

    def wear_m(**shares):
        return run_study(with_shares(bogies, **shares), log=lambda m: None).wear_m

    passenger, freight = wear_m(passenger_loco=1.0), wear_m(freight_loco=1.0)
    assert np.max(np.abs(passenger)) > 0 and np.max(np.abs(freight)) > 0
    assert not np.allclose(passenger, freight)  # the two vehicles wear the rail differently: the sum sees both
    halves = wear_m(passenger_loco=0.5, freight_loco=0.5)
    np.testing.assert_array_equal(halves, 0.5 * passenger + 0.5 * freight)
    quarters = wear_m(passenger_loco=0.25, freight_loco=0.75)
    expected = 0.25 * passenger + 0.75 * freight
    np.testing.assert_allclose(quarters, expected, rtol=0, atol=1e-12 * np.max(np.abs(expected)))


def test_launches_are_one_per_axle_count_in_member_order():
    """The members of each (axle count, suspension) form one launch, in ascending order, each in member order;
    a group's member indices become the launch's own, -1 for the others'."""
    from diffwear_ti.study.axle_launches import add_in_order, launch_members, local_index

    members = np.zeros((5, MEMBER.count))
    members[:, MEMBER.axles] = [3, 2, 3, 1, 2]
    members[:, MEMBER.framed] = [1, 1, 1, 0, 1]
    launches = launch_members(members)
    assert [list(launch) for launch in launches] == [[3], [1, 4], [0, 2]]
    groups = np.array([[0, 2, -1], [1, 4, 3]])
    assert local_index(groups, launches[1], 5).tolist() == [[-1, -1, -1], [0, 1, -1]]
    assert local_index(groups, launches[2], 5).tolist() == [[0, 1, -1], [-1, -1, -1]]
    total = add_in_order(None, np.array([[1.0], [2.0]]), np.array([True, False]), np.array([False, False]))
    total = add_in_order(total, np.array([[9.0], [3.0]]), np.array([False, True]), np.array([True, False]))
    assert total.tolist() == [[10.0], [3.0]]  # the first group added over two launches, the second set by its one


def test_a_step_keeps_the_run_ins_of_every_axle_count(taichi_cpu, bogies):
    """Each launch of a wear step keeps the shared run-ins of the step's other launches: the second step of a
    Bo-Bo + Co-Co traffic integrates no run-in, and gives the first step's wear on the same profile."""
    from diffwear_ti.study.wear_study import WearStudy

    study = WearStudy(bogies)
    first = study.wear_per_mgt(study.initial_profile_m)[0]
    assert len(study.engine.run_ins) == 2  # one run-in per vehicle, the Bo-Bo's kept through the Co-Co's launch
    run_in_s = study.launch_timings()["run_in_s"]
    again = study.wear_per_mgt(study.initial_profile_m, step=1)[0]
    assert study.launch_timings()["run_in_s"] == run_in_s
    np.testing.assert_array_equal(again, first)


def test_the_memory_estimate_counts_every_wheel(bogies):
    """The run's memory estimate holds each wheel's state and record row: the Bo-Bo + Co-Co traffic needs the
    rows of 2 + 3 wheels a sample where the same traffic on single wheels needs 2."""
    from types import SimpleNamespace

    from diffwear_ti.engine.layouts import RECORD, WHEEL_STATE
    from diffwear_ti.runs.preflight import BYTES_PER_FLOAT, estimate

    single = bogies.replace(vehicles=tuple(dataclasses.replace(v, axles=1) for v in bogies.vehicles))
    length_m = bogies.numerics.model_bays * bogies.track.sleeper_spacing_m

    def memory_bytes(config):
        return estimate([SimpleNamespace(base=config, variant_configs=[config])], length_m).memory_bytes

    extra_wheels = (2 + 3 - 2) * bogies.traffic.samples_per_vehicle
    per_wheel = BYTES_PER_FLOAT * (WHEEL_STATE.count + RECORD.count)
    assert memory_bytes(bogies) - memory_bytes(single) == pytest.approx(extra_wheels * per_wheel, rel=1e-9)


def test_a_sweep_over_the_axles_runs_as_one_group_with_each_variant_s_own_bits(taichi_cpu, bogies):
    """The axle count is no key a launch shares: a sweep of the Bo-Bo over 1 and 2 axles is one run group (each
    wear step one launch per count), and each of its variants wears to the bit as its config run alone."""
    from diffwear_ti.runs.runner import run_configs
    from diffwear_ti.runs.sweep import plan
    from diffwear_ti.study.run import run_study

    data = with_shares(bogies, passenger_loco=1.0).to_dict()
    data["variant"] = [
        {"name": "weld", "hardness_model": "weld_repair", "variation_length_m": 0.03, "magnitude_hv": 140.0}
    ]
    data["sweep"] = {"vehicle.axles": [1, 2]}
    run_plan = plan(data)
    assert len(run_plan.groups) == 1 and [c.vehicles[0].axles for c in run_plan.configs] == [1, 2]
    result = run_configs(data)
    for v, config in enumerate(run_plan.configs):
        assert result.swept["vehicle.axles"][v] == config.vehicles[0].axles
        np.testing.assert_array_equal(result.wear_m[:, v], run_study(config, log=lambda m: None).wear_m[:, 0])


def test_a_framed_and_an_independent_bogie_in_one_study_each_wear_as_alone(taichi_cpu, bogies):
    """A traffic of a framed Bo-Bo and an independent one (the same axle count, two suspensions: a launch each)
    runs, and its wear at shares of 0.5 is half the sum of each run alone, to the bit (the sum of the launches is
    in a fixed order, the halving exact)."""
    from diffwear_ti.study.run import run_study

    passenger = dataclasses.replace(bogies.vehicle("passenger_loco"), tonnage_share=1.0)
    independent = dataclasses.replace(passenger, name="independent_loco", suspension="independent")

    def wear_m(*vehicles):
        return run_study(bogies.replace(vehicles=vehicles), log=lambda m: None).wear_m

    framed_alone, independent_alone = wear_m(passenger), wear_m(independent)
    assert not np.array_equal(framed_alone, independent_alone)  # the frame changes the wear: two launches
    both = wear_m(
        dataclasses.replace(passenger, tonnage_share=0.5), dataclasses.replace(independent, tonnage_share=0.5)
    )
    np.testing.assert_array_equal(both, 0.5 * framed_alone + 0.5 * independent_alone)
