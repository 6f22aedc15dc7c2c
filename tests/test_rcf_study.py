"""Rolling contact fatigue in the wear loop (fatigue.enabled): the crack-initiation index per step against the
closed form of its update, its cut-off by fast wear, no damage under the paper's traffic or a free-rolling wheel,
and the fatigue arrays and CSV columns read back against the result."""

import csv
import dataclasses

import numpy as np
import pytest

from diffwear_ti import Fatigue, ParameterError, Study, Variant
from diffwear_ti.report.tables import RCF_COLUMNS, write_exceedance_csv, write_metrics_csv
from diffwear_ti.results.result import FATIGUE_ARRAYS, StudyResult
from diffwear_ti.study.run import run_study

WELD = Variant(name="l70", hardness_model="weld_repair", variation_length_m=0.07, magnitude_hv=140.0)
TRACTION_SCALE = 1.8
"""The paper's tractive torques times this: T gamma about 30 N, over the 15 N threshold (the paper's: 7.5 N)."""


def fatigue_study(paper, torque_scale, total_mgt=3.0, **fatigue_keys):
    """A 0.3 m section around the weld, 1 MGT steps, the fatigue on."""
    vehicles = tuple(
        dataclasses.replace(v, tractive_torque_n_m=v.tractive_torque_n_m * torque_scale) for v in paper.vehicles
    )
    return paper.replace(
        vehicles=vehicles,
        variants=(WELD, Variant(name="flat")),
        study=Study(total_mgt=total_mgt),
        section=dataclasses.replace(paper.section, length_m=0.3, weld_position_m=0.15),
        numerics=dataclasses.replace(paper.numerics, wear_step_mgt=1.0),
        fatigue=Fatigue(enabled=True, **fatigue_keys),
    )


@pytest.fixture(scope="module")
def damaging(taichi_cpu, paper):
    """Ten times the damage per axle of Burstow's peak, so that the index reaches 1 within the study."""
    return run_study(fatigue_study(paper, TRACTION_SCALE, peak_damage_per_axle=1e-4))


def by_hand_update(index, increment, wear_m, initiation_depth_m):
    """D' = D exp(-r) + dD (1 - exp(-r)) / r, r = dw / d_init (docs/model.md section 8a), written out."""
    r = wear_m / initiation_depth_m
    return index * np.exp(-r) + increment * -np.expm1(-r) / r


def test_damage_index_steps_are_the_closed_form(damaging):
    r = damaging
    d_init = r.config.fatigue.initiation_depth_m
    assert np.all(r.wear_m > 0) and np.all(r.rcf_damage_per_mgt > 0)
    for s in range(1, r.mgt.size):
        increment = r.rcf_damage_per_mgt[s - 1] * (r.mgt[s] - r.mgt[s - 1])
        expected = by_hand_update(r.rcf_damage_index[s - 1], increment, r.wear_m[s - 1], d_init)
        assert np.allclose(r.rcf_damage_index[s], expected, rtol=1e-12, atol=0)
    assert r.rcf_damage_index[-1].max() > 1.0  # a crack initiates: the exceedance column has a number


def test_fast_wear_cuts_the_damage_off(taichi_cpu, paper):
    """An initiation depth of 1 um against about 20 um of wear a step: each step's index is its steady value
    dD d_init / dw (the previous index is left times exp(-20)), far below 1."""
    r = run_study(
        fatigue_study(paper, TRACTION_SCALE, total_mgt=2.0, peak_damage_per_axle=1e-4, initiation_depth_m=1e-6)
    )
    increment = r.rcf_damage_per_mgt[-1] * (r.mgt[-1] - r.mgt[-2])
    assert np.all(r.wear_m[-1] > 1.5e-5)
    steady = increment * 1e-6 / r.wear_m[-1]
    assert np.allclose(r.rcf_damage_index[-1], steady, rtol=1e-6, atol=0)
    assert r.rcf_damage_index[-1].max() < 0.1 < increment.max()


@pytest.mark.parametrize("torque_scale", [1.0, 0.0], ids=["paper_traffic", "free_rolling"])
def test_no_damage_under_the_paper_s_traffic_or_a_free_rolling_wheel(taichi_cpu, paper, torque_scale):
    r = run_study(fatigue_study(paper, torque_scale, total_mgt=1.0))
    assert np.all(r.rcf_damage_per_mgt == 0) and np.all(r.rcf_damage_index == 0)
    assert np.all(r.rcf_fi_surface_max < 0)  # within the shakedown limit everywhere the wheels passed


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_csv_columns_are_the_result_s(damaging, tmp_path):
    r = damaging
    rows = read_csv(write_metrics_csv(r, tmp_path / "metrics.csv"))
    weld_mm = 1e3 * r.config.section.weld_position_m
    for row in rows:
        v, s = int(row["variant_id"]), int(np.argmin(np.abs(r.mgt - float(row["mgt"]))))
        index = r.rcf_damage_index[s, v]
        if s == 0:
            assert row["rcf_fi_surface_max"] == "" and float(row["rcf_damage_max"]) == 0 and row["rcf_x_mm"] == ""
            assert row["rcf_fi_surface_low_max"] == ""
            continue
        assert float(row["rcf_fi_surface_max"]) == pytest.approx(np.nanmax(r.rcf_fi_surface_max[s - 1, v]), rel=1e-5)
        low = np.nanmax(r.rcf_fi_surface_low_max[s - 1, v])
        assert float(row["rcf_fi_surface_low_max"]) == pytest.approx(low, rel=1e-5)
        assert low > float(row["rcf_fi_surface_max"])  # the lower yield law: nearer surface RCF
        assert float(row["rcf_damage_max"]) == pytest.approx(index.max(), rel=1e-5)
        assert float(row["rcf_x_mm"]) == pytest.approx(1e3 * r.x_m[np.argmax(index)] - weld_mm, abs=1e-3)
    assert len(rows) == r.mgt.size * 2
    exceedance = read_csv(write_exceedance_csv(r, tmp_path / "exceedance.csv"))
    for row in exceedance:
        reached = np.flatnonzero(r.rcf_damage_index[:, int(row["variant_id"])].max(axis=1) >= 1.0)
        expected = "never" if reached.size == 0 else f"{r.mgt[reached[0]]:.6g}"
        assert row["first_mgt_damage_index_1"] == expected


def test_without_the_fatigue_the_csvs_have_no_fatigue_columns(damaging, tmp_path):
    plain = dataclasses.replace(damaging, **{name: None for name in FATIGUE_ARRAYS})
    header = read_csv(write_metrics_csv(plain, tmp_path / "metrics.csv"))[0]
    assert not set(RCF_COLUMNS) & set(header)
    assert "first_mgt_damage_index_1" not in read_csv(write_exceedance_csv(plain, tmp_path / "exceedance.csv"))[0]


def test_result_npz_keeps_the_fatigue_arrays(damaging, tmp_path):
    damaging.save(tmp_path / "result.npz")
    back = StudyResult.load(tmp_path / "result.npz")
    for name in FATIGUE_ARRAYS:
        assert np.array_equal(getattr(back, name), getattr(damaging, name), equal_nan=True)
    plain = dataclasses.replace(damaging, **{name: None for name in FATIGUE_ARRAYS})
    plain.save(tmp_path / "plain.npz")
    with pytest.raises(ParameterError, match="no rcf_damage_index"):  # its fatigue.enabled promises them
        StudyResult.load(tmp_path / "plain.npz")
    off = [c.replace(fatigue=dataclasses.replace(c.fatigue, enabled=False)) for c in plain.variant_configs]
    dataclasses.replace(plain, config=off[0].replace(variants=plain.config.variants), variant_configs=off).save(
        tmp_path / "plain.npz"
    )
    assert all(getattr(StudyResult.load(tmp_path / "plain.npz"), name) is None for name in FATIGUE_ARRAYS)
    one = damaging.select([1])
    assert np.array_equal(one.rcf_damage_index, damaging.rcf_damage_index[:, 1:])
    both = StudyResult.side_by_side([damaging.select([0]), plain.select([1])])
    assert np.array_equal(both.rcf_damage_index[:, 0], damaging.rcf_damage_index[:, 0])
    assert np.all(np.isnan(both.rcf_damage_index[:, 1]))  # not computed for the part without the fatigue


def test_resume_gives_the_same_fatigue(taichi_cpu, paper, tmp_path):
    config = fatigue_study(paper, TRACTION_SCALE, total_mgt=2.0)
    whole = run_study(config, checkpoint_dir=tmp_path / "whole")
    run_study(config, checkpoint_dir=tmp_path / "part", stop_after_steps=1)
    resumed = run_study(config, checkpoint_dir=tmp_path / "part", resume=True, log=lambda message: None)
    for name in FATIGUE_ARRAYS:
        assert np.array_equal(getattr(resumed, name), getattr(whole, name), equal_nan=True)


def test_common_mgt_keeps_the_fatigue_between_its_steps(damaging):
    """Sampled at 0 and 3 MGT (beside a result of one 3 MGT step): the index at 3 MGT as it was, the damage per
    MGT the mean of the three 1 MGT steps', the fatigue index the largest of theirs."""
    from diffwear_ti.results.combine import on_common_mgt

    coarse = damaging.select([0, 1])
    coarse = dataclasses.replace(
        coarse,
        mgt=coarse.mgt[[0, 3]],
        profiles_m=coarse.profiles_m[[0, 3]],
        metrics={k: v[[0, 3]] for k, v in coarse.metrics.items()},
        rcf_damage_index=coarse.rcf_damage_index[[0, 3]],
    )
    sampled = on_common_mgt([damaging, coarse])[0]
    assert np.array_equal(sampled.mgt, [0.0, 3.0])
    assert np.array_equal(sampled.rcf_damage_index[1], damaging.rcf_damage_index[3])
    assert np.allclose(sampled.rcf_damage_per_mgt[0], damaging.rcf_damage_per_mgt.mean(axis=0), rtol=1e-14, atol=0)
    assert np.array_equal(sampled.rcf_fi_surface_max[0], damaging.rcf_fi_surface_max.max(axis=0))


def test_rcf_figure_marks_which_comes_first(damaging, monkeypatch):
    """rcf.png over a 2 x 2 sweep (the study's two variants twice): each point marked with its outcome, crack
    initiation first where the index reaches 1 before the first limit is broken."""
    from diffwear_ti.report import figure_base, figures
    from diffwear_ti.results.limits import life_mgt

    again = damaging.config.replace(
        variants=tuple(dataclasses.replace(v, name=v.name + "_again") for v in damaging.config.variants)
    )
    swept = StudyResult.side_by_side([damaging, dataclasses.replace(damaging, config=again)])
    swept.swept = {"variant.variation_length_m": [0.01, 0.01, 0.07, 0.07], "variant.magnitude_hv": [60, 140, 60, 140]}
    kept = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, out_dir, name: kept.append((fig, name)) or [])
    figures.plot_rcf(swept, "unused")
    ((fig, name),) = kept
    wear, _ = life_mgt(swept, crack=False)
    crack = []
    for v in range(4):
        reached = np.flatnonzero(swept.rcf_damage_index[:, v].max(axis=1) >= 1.0)
        crack.append(swept.mgt[reached[0]] if reached.size else np.inf)
    expected = {
        "crack initiation first": {v for v in range(4) if crack[v] < wear[v]},
        "wear limit first": {v for v in range(4) if wear[v] < crack[v]},
    }
    ax = fig.axes[0]
    lengths_m, magnitudes_hv = swept.swept["variant.variation_length_m"], swept.swept["variant.magnitude_hv"]
    position = [(1e3 * x, y) for x, y in zip(lengths_m, magnitudes_hv)]  # the axes: lambda in mm, Delta in HV
    marked = {}
    for collection in ax.collections:
        if collection.get_label() in expected:
            points = {tuple(p) for p in collection.get_offsets()}
            marked[collection.get_label()] = {v for v in range(4) if position[v] in points}
    assert name == "rcf" and any(expected.values())
    assert marked == {label: vs for label, vs in expected.items() if vs}
    figure_base.pyplot().close(fig)


def test_labelled_result_keeps_the_fatigue_arrays(damaging):
    pytest.importorskip("xarray")
    dataset = damaging.to_xarray()
    assert dataset["rcf_damage_index"].dims == ("step", "variant", "x")
    back = StudyResult.from_xarray(dataset)
    for name in FATIGUE_ARRAYS:
        assert np.array_equal(getattr(back, name), getattr(damaging, name), equal_nan=True)
    plain = dataclasses.replace(damaging, **{name: None for name in FATIGUE_ARRAYS})
    with pytest.raises(ParameterError, match="no rcf_damage_index"):  # its fatigue.enabled promises them
        StudyResult.from_xarray(plain.to_xarray())
    off = [c.replace(fatigue=dataclasses.replace(c.fatigue, enabled=False)) for c in plain.variant_configs]
    plain = dataclasses.replace(plain, config=off[0].replace(variants=plain.config.variants), variant_configs=off)
    assert all(getattr(StudyResult.from_xarray(plain.to_xarray()), name) is None for name in FATIGUE_ARRAYS)


def test_the_summary_names_a_crack_initiated_as_a_failure(damaging):
    """With fatigue on, a crack initiated (the index reaching 1) is a FAIL line of the variant's verdict, at the
    first MGT the result records and where its index is largest; a variant without one says how far it got."""
    from diffwear_ti.report.summary import summary_lines
    from diffwear_ti.results.rcf import damage_index_max, first_mgt_initiated

    lines = summary_lines(damaging)
    first = first_mgt_initiated(damaging)
    for v, name in enumerate(damaging.variant_names):
        block = [line for line in lines if line.startswith((f"  {name}: ", "    "))]
        text = "\n".join(lines)
        if np.isfinite(first[v]):
            step = int(np.searchsorted(damaging.mgt, first[v]))
            x_mm = round(damage_index_max(damaging)[1][step, v])
            assert (
                f"FAIL crack: crack-initiation index 1 (T-gamma damage, truncated by wear) first exceeded at "
                f"{first[v]:g} MGT, x = {x_mm:+d} mm from the weld"
            ) in text
        else:
            assert "no crack initiated, its index up to" in text or any("FAIL" in line for line in block)
    assert np.isfinite(first).any()


def test_crack_initiation_is_a_limit_of_the_life_the_status_and_the_envelope(damaging):
    """With fatigue on, crack initiation counts as a limit: the life (first MGT beyond any limit) is the
    earlier of the wear limits' and the crack's, a step from the crack on is over_limit, and an envelope judges
    its candidates on it where envelope.crack_limit is set (and only then)."""
    from diffwear_ti.answers.envelope import verdicts
    from diffwear_ti.results.limits import life_mgt
    from diffwear_ti.results.rcf import first_mgt_initiated
    from diffwear_ti.results.status import statuses

    crack = first_mgt_initiated(damaging)
    wear, _ = life_mgt(damaging, crack=False)
    life, limiting = life_mgt(damaging)
    assert np.array_equal(life, np.minimum(wear, crack))
    assert [name == "crack" for name in limiting] == [bool(c < w) for c, w in zip(crack, wear)]
    table = statuses(damaging)
    for v in np.flatnonzero(np.isfinite(crack)):
        step = int(np.searchsorted(damaging.mgt, crack[v]))
        assert table[step][v] == "over_limit"
    owner = np.arange(len(damaging.variant_names))
    for crack_limit, expected in ((False, wear), (True, life)):
        found = verdicts(damaging, owner, owner.size, ("value",), crack_limit)
        assert [f["value"].first_mgt for f in found] == list(expected)


def test_an_envelope_crack_limit_needs_the_fatigue(paper):
    from diffwear_ti.answers.envelope import scan_configs
    from diffwear_ti.config.envelope import Envelope

    env = Envelope(
        magnitudes_hv=(80.0,), min_variation_length_m=0.01, max_variation_length_m=0.05, scan_points=3, crack_limit=True
    )
    with pytest.raises(ParameterError, match="envelope.crack_limit"):
        scan_configs(paper.replace(variants=(WELD,)), env)
    scan_configs(fatigue_study(paper, 1.0).replace(variants=(WELD,)), env)


def test_the_damage_along_the_rail_is_drawn_from_the_result(damaging, monkeypatch):
    """rcf_damage.png: per variant the crack-initiation index after the last step and the largest FI_surf of
    the last wear step, against the position from the weld centre, with the index's line at 1."""
    from diffwear_ti.report import figure_base, figures

    kept = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, out_dir, name: kept.append((fig, name)) or [])
    figures.plot_rcf_damage(damaging, "unused")
    ((fig, name),) = kept
    damage_ax, fi_ax = fig.axes[:2]
    x_mm = 1e3 * (damaging.x_m - damaging.config.section.weld_position_m)
    for v, line in enumerate(damage_ax.get_lines()[: len(damaging.variant_names)]):
        assert np.array_equal(line.get_xdata(), x_mm)
        assert np.array_equal(line.get_ydata(), damaging.rcf_damage_index[-1, v], equal_nan=True)
        assert np.array_equal(fi_ax.get_lines()[v].get_ydata(), damaging.rcf_fi_surface_max[-1, v], equal_nan=True)
    assert fi_ax.get_xlabel() == "position from the weld centre (mm)" and name == "rcf_damage"
    assert any(line.get_label() == "crack initiated" for line in damage_ax.get_lines())
    figure_base.pyplot().close(fig)
