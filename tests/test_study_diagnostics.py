"""A wear step's diagnostics per variant, read from its members' summaries all at once (WearStudy.diagnostics),
against the plain per-variant reading: the worst of each member's value, the first largest margin and where."""

from types import SimpleNamespace

import numpy as np

from diffwear_ti.engine.state import SUMMARY
from diffwear_ti.results.schema import DIAGNOSTIC_NAMES, PLASTIC_DIAGNOSTICS
from diffwear_ti.study.wear_study import WearStudy

START_M = 12.5


def one_variant_at_a_time(summary, members_of):
    """The diagnostics variant by variant, each over its own members in order (zeros without members)."""
    out = {name: np.zeros(len(members_of)) for name in DIAGNOSTIC_NAMES}
    for v, idx in enumerate(members_of):
        if not idx:
            continue
        for margin, name in PLASTIC_DIAGNOSTICS:
            ratio = summary[f"{margin}_max_ratio"][idx]
            k = int(np.argmax(ratio))
            out[name][v] = float(np.any(summary[f"{margin}_steps"][idx] > 0))
            out[f"{name}_ratio"][v] = ratio[k]
            out[f"{name}_x_m"][v] = summary[f"{margin}_x_m"][idx][k] - START_M
        out["two_point_contact"][v] = float(np.any(summary["two_point_steps"][idx] > 0))
        out["loss_of_contact"][v] = float(np.any(summary["loss_of_contact_steps"][idx] > 0))
        out["peak_p0_mpa"][v] = np.max(summary["max_p0_pa"][idx]) / 1e6
        out["min_creepage"][v] = np.min(summary["min_creepage"][idx])
        out["max_creepage"][v] = np.max(summary["max_creepage"][idx])
    return out


def test_diagnostics_of_all_variants_at_once_are_each_variants_own():
    rng = np.random.default_rng(3)
    n_members = 11
    table = rng.normal(size=(n_members, SUMMARY.count)) * 1e3
    table[rng.random(table.shape) < 0.3] = 0.0  # steps counts of zero
    ratios = [SUMMARY.names.index(f"{margin}_max_ratio") for margin, _ in PLASTIC_DIAGNOSTICS]
    table[4, ratios] = table[7, ratios]  # tied margins at other places: the variant's first member's is taken
    summary = SUMMARY.unpack(table)
    members_of = [[0, 3], [], [7, 4, 9], [1], [2, 5, 6, 8, 10], []]
    study = SimpleNamespace(section=SimpleNamespace(start_m=START_M))
    got = WearStudy.diagnostics(study, summary, members_of)
    expected = one_variant_at_a_time(summary, members_of)
    assert list(got) == list(expected)
    for name in expected:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
        assert got[name].dtype == np.float64
