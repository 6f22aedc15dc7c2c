"""Labelled results: the xarray Dataset and its NetCDF keep every array, bit for bit, and label it."""

import numpy as np
import pytest
from same_result import assert_same_result

pytest.importorskip("xarray")


@pytest.fixture(scope="module")
def swept_result(short_study, taichi_cpu):
    """A 2 x 2 sweep over lambda and Delta, 2 MGT."""
    from diffwear_ti.runs.runner import run_configs

    data = short_study(2.0)
    data["sweep"] = {"variant.variation_length_m": [0.03, 0.07], "variant.magnitude_hv": [80.0, 140.0]}
    return run_configs(data)


def assert_round_trip(a, b):
    assert_same_result(a, b)
    for name in ("x_m", "hardness_hv", "initial_profile_m"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.swept == b.swept and a.timings == b.timings
    assert a.config.to_dict() == b.config.to_dict()
    assert [c.to_dict() for c in a.variant_configs] == [c.to_dict() for c in b.variant_configs]


def test_dataset_labels(swept_result):
    """Dimensions step / increment / variant / x, the swept keys as variant coordinates, units on every
    variable; selecting by label gives the arrays."""
    ds = swept_result.to_xarray()
    assert dict(ds.sizes) == {"step": 3, "increment": 2, "variant": 4, "x": swept_result.x_m.size}
    assert list(ds["variant.magnitude_hv"].values) == swept_result.swept["variant.magnitude_hv"]
    assert all("units" in ds[v].attrs for v in ds.data_vars)
    assert ds["vertical_deviation_mm"].attrs["units"] == "mm"
    name = swept_result.variant_names[3]
    by_mgt = ds.swap_dims(step="mgt")["profile_m"].sel(mgt=2.0, variant=name).values
    assert np.array_equal(by_mgt, swept_result.profiles_m[2, 3])


def test_xarray_and_netcdf_round_trips_keep_every_array(swept_result, tmp_path):
    from diffwear_ti.cli import main
    from diffwear_ti.results.result import StudyResult

    assert_round_trip(StudyResult.from_xarray(swept_result.to_xarray()), swept_result)
    swept_result.save(tmp_path / "result.npz")
    assert main(["export", str(tmp_path / "result.npz"), "--netcdf", str(tmp_path / "result.nc")]) == 0
    assert_round_trip(StudyResult.from_netcdf(tmp_path / "result.nc"), swept_result)


def test_missing_extra_named(monkeypatch, swept_result):
    import sys

    from diffwear_ti.core.errors import ParameterError
    from diffwear_ti.results.labelled import EXTRA

    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ParameterError, match="xarray") as err:
        swept_result.to_xarray()
    assert EXTRA in str(err.value) and "pip install xarray netCDF4" in EXTRA and '".[netcdf]"' in EXTRA


def test_life_map_beside_the_contours(swept_result, tmp_path):
    """A sweep over two numeric keys draws life.png/.pdf beside contours.png; the life of each variant is its
    first MGT over any limit (here a 0.1 mrad gradient limit, broken by the Delta = 140 HV repairs)."""
    import dataclasses

    from diffwear_ti.report.figures import plot_all
    from diffwear_ti.results.limits import exceedance_mgt, life_mgt

    strict = dataclasses.replace(
        swept_result,
        variant_configs=[
            c.replace(study=dataclasses.replace(c.study, gradient_limit_mrad=0.1)) for c in swept_result.variant_configs
        ],
    )
    names = [p.name for p in plot_all(strict, tmp_path)]
    assert "life.png" in names and "life.pdf" in names and "contours.png" in names
    first, limiting = life_mgt(strict)
    over = exceedance_mgt(strict)
    assert np.array_equal(first, np.minimum(over["flatness"], over["gradient"]))
    heavy = np.array(strict.swept["variant.magnitude_hv"]) == 140.0
    assert np.all(np.isfinite(first[heavy])) and all(limiting[v] == "gradient" for v in np.flatnonzero(heavy))


def test_export_never_overwrites_its_input(swept_result, tmp_path, capsys):
    from diffwear_ti.cli import main

    path = tmp_path / "result.npz"
    swept_result.save(path)
    before = path.read_bytes()
    assert main(["export", str(path), "--netcdf", str(tmp_path / "." / "result.npz")]) == 2
    assert "--netcdf" in capsys.readouterr().err and path.read_bytes() == before


def test_an_incomplete_result_is_refused_by_plot_and_export(swept_result, tmp_path, capsys):
    """A result.npz missing a metric, or with a truncated profile array, is refused (exit 2, the array named, no
    traceback) by plot and export: neither writes a table or a NetCDF without it."""
    from diffwear_ti.cli import main

    path = tmp_path / "result.npz"
    swept_result.save(path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    for name, change in (("metric__versine_mm", None), ("profiles_m", arrays["profiles_m"][:-1])):
        broken = dict(arrays)
        if change is None:
            del broken[name]
        else:
            broken[name] = change
        bad = tmp_path / f"bad_{name}.npz"
        np.savez(bad, **broken)
        for args in (
            ["plot", str(bad), "--out", str(tmp_path / "figs")],
            ["export", str(bad), "--netcdf", str(tmp_path / "bad.nc")],
        ):
            assert main(args) == 2
            err = capsys.readouterr().err
            assert "incomplete diffwear result" in err and name.split("__")[-1] in err and "Traceback" not in err
        assert not (tmp_path / "bad.nc").exists() and not (tmp_path / "figs").exists()
