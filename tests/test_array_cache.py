"""The arrays kept on disk between processes (core.array_cache): the track's modes and the Hertz shape table read
back are the bits their computation gave, a file is named by everything its values come from, and a file that
cannot be read is computed again."""

import dataclasses

import numpy as np
import pytest

from diffwear_ti import preset
from diffwear_ti.core.array_cache import cached_arrays, content_key, linear_algebra_key, read_arrays
from diffwear_ti.engine import track_modes
from diffwear_ti.engine.track import TrackModel
from diffwear_ti.engine.track_modes import MODE_ARRAYS
from diffwear_ti.physics import hertz


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("DIFFWEAR_CACHE_DIR", str(tmp_path))
    return tmp_path


def track_of(config):
    return TrackModel(config.rail, config.track, config.numerics)


def test_content_key_tells_values_types_shapes_and_order_apart():
    keys = {
        content_key(1, 2),
        content_key(2, 1),
        content_key(1.0, 2),
        content_key("1", 2),
        content_key(np.zeros(2)),
        content_key(np.zeros(2, dtype=np.float32)),
        content_key(np.zeros((1, 2))),
        content_key(np.array([0.0, -0.0])),
        content_key(b"ab", b"c"),
        content_key(b"a", b"bc"),
    }
    assert len(keys) == 10
    assert content_key(np.arange(3.0), "x") == content_key(np.arange(3.0), "x")


def test_the_modes_read_back_are_the_solved_bits(cache_dir, monkeypatch):
    config = preset()
    track = track_of(config)
    solved = track_modes.solve_modes(
        track.M, track.K, track.C, track.dof_w, track.dof_theta, config.numerics.modal_cutoff_hz
    )
    first = track_of(config).modes()
    files = list(cache_dir.glob("track_modes_*.npz"))
    assert len(files) == 1
    kept = read_arrays(files[0])
    assert sorted(kept) == sorted(MODE_ARRAYS)
    for name in MODE_ARRAYS:
        assert kept[name].dtype == solved[name].dtype and np.array_equal(kept[name], solved[name])

    def unsolvable(*args):
        raise AssertionError("the modes were solved again, not read from the cache")

    monkeypatch.setattr(track_modes, "solve_modes", unsolvable)
    again = track_of(config).modes()
    for name in MODE_ARRAYS:
        assert np.array_equal(getattr(again, name), getattr(first, name))
    assert again.cutoff_hz == first.cutoff_hz and again.element_length_m == first.element_length_m


def cache_file(track, cutoff_hz):
    return track_modes.modes_cache_file(track.M, track.K, track.C, track.dof_w, track.dof_theta, cutoff_hz)


def test_other_tracks_and_cut_offs_are_kept_apart(cache_dir):
    config = preset()
    track = track_of(config)
    stiffness = 0.5 * config.track.pad_stiffness_n_m
    softer = track_of(config.replace(track=dataclasses.replace(config.track, pad_stiffness_n_m=stiffness)))
    cutoff = config.numerics.modal_cutoff_hz
    names = {cache_file(track, cutoff), cache_file(track, 0.5 * cutoff), cache_file(softer, cutoff)}
    assert len(names) == 3
    assert cache_file(track, cutoff) == cache_file(track_of(config), cutoff)
    assert track.modes(0.5 * cutoff).n_modes < track.modes().n_modes
    assert len(list(cache_dir.glob("track_modes_*.npz"))) == 2


@pytest.mark.parametrize("damage", ["not an npz", "truncated", "a byte flipped", "a name missing"])
def test_a_file_that_cannot_be_read_is_computed_again(cache_dir, damage):
    path = cache_dir / "table.npz"
    np.savez(path, value=np.arange(1000.0), other=np.ones(3))
    data = path.read_bytes()
    if damage == "not an npz":
        path.write_bytes(b"not an npz file")
    elif damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "a byte flipped":
        flip = len(data) // 4  # inside the first array's values: its checksum no longer holds
        path.write_bytes(data[:flip] + bytes([data[flip] ^ 0xFF]) + data[flip + 1 :])
    else:
        np.savez(path, value=np.arange(1000.0))
    computed = []

    def compute():
        computed.append(1)
        return {"value": np.arange(4.0), "other": np.ones(3)}

    table = cached_arrays(path, compute, names=("value", "other"))
    assert computed == [1] and np.array_equal(table["other"], np.ones(3))
    kept = read_arrays(path, names=("value", "other"))
    assert np.array_equal(kept["value"], np.arange(4.0)) and np.array_equal(kept["other"], np.ones(3))
    cached_arrays(path, compute, names=("value", "other"))
    assert computed == [1]


def test_a_cache_that_cannot_be_written_is_skipped(tmp_path, monkeypatch):
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    monkeypatch.setenv("DIFFWEAR_CACHE_DIR", str(blocked / "cache"))
    table = cached_arrays(blocked / "cache" / "table.npz", lambda: {"value": np.ones(2)})
    assert np.array_equal(table["value"], np.ones(2))


def test_the_hertz_table_read_back_is_the_solved_bits(cache_dir):
    solved = hertz.solve_unit_table()
    first = hertz.kept_unit_table()
    (path,) = cache_dir.glob("hertz_unit_table_*.npz")
    kept = read_arrays(path)
    assert sorted(kept) == sorted(hertz.UNIT_TABLE_ROWS)
    for name, row, again in zip(hertz.UNIT_TABLE_ROWS, first, hertz.kept_unit_table()):
        assert np.array_equal(kept[name], solved[name]) and np.array_equal(row, solved[name])
        assert np.array_equal(again, solved[name])
    assert np.array_equal(hertz.unit_hertz_table(), np.stack([solved[n] for n in hertz.UNIT_TABLE_ROWS]))


def test_the_linear_algebra_key_names_numpy_its_code_paths_and_its_blas():
    from threadpoolctl import threadpool_limits

    version, machine, code_paths, blas = linear_algebra_key()
    assert version == np.__version__ and machine and "current" in code_paths
    assert blas and all(len(entry) == 5 for entry in blas)
    with threadpool_limits(limits=1, user_api="blas"):
        one_thread = linear_algebra_key()
    with threadpool_limits(limits=2, user_api="blas"):
        two_threads = linear_algebra_key()
    assert one_thread != two_threads  # a multithreaded eigensolution differs in its last bits
    assert linear_algebra_key() == linear_algebra_key()
