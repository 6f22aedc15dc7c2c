"""A traffic of vehicles of different axle counts (the paper's locos as a Bo-Bo and a Co-Co): one launch of the
kernel per axle count in each wear step (engine.axle_launches), the wear of all passages summed in a fixed order."""

import dataclasses

import numpy as np
import pytest

from diffwear_ti import Study, preset


@pytest.fixture(scope="module")
def bogies():
    """The paper's two locos as bogies (2 and 3 axles), on one wear step of 1 MGT."""
    return preset("sichani_bezin_2019_bogies").replace(study=Study(total_mgt=1.0))


def alone(config, name):
    """The config with its one vehicle ``name``, all the tonnage."""
    return config.replace(vehicles=(dataclasses.replace(config.vehicle(name), tonnage_share=1.0),))


def test_mixed_axle_counts_pass_the_checks(bogies):
    """Vehicles of 2 and 3 axles in one study are no longer refused before the run."""
    from diffwear_ti.runs.preflight import check_vehicles

    assert sorted(v.axles for v in bogies.vehicles) == [2, 3]
    check_vehicles(bogies, 0, "bogies.toml", bogies.numerics.model_bays * bogies.track.sleeper_spacing_m)


def test_mixed_bogie_study_is_the_tonnage_weighted_sum_of_its_vehicles(taichi_cpu, bogies):
    """The Bo-Bo + Co-Co study's wear per MGT equals the tonnage-weighted sum of each loco's own study (tonnage
    share 1), to 1e-12 of the largest wear. Not to the bit: the mixed study weights each passage's wear row by its
    share's axle passages before the contact filter, the sum of the studies alone multiplies the filtered wear by
    the share after it, and the two round differently in the last bits."""
    from diffwear_ti.study.run import run_study

    mixed = run_study(bogies, log=lambda m: None)
    shares = {v.name: v.tonnage_share for v in bogies.vehicles}
    expected = sum(share * run_study(alone(bogies, name), log=lambda m: None).wear_m for name, share in shares.items())
    assert mixed.wear_m.shape == expected.shape and np.all(np.isfinite(mixed.wear_m))
    peak = np.max(np.abs(expected))
    assert peak > 0
    np.testing.assert_allclose(mixed.wear_m, expected, rtol=0, atol=1e-12 * peak)
