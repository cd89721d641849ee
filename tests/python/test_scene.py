"""Scene objects: built-in scenes, zero-copy views, round trips, history."""
import h5py
import numpy as np
import pytest

import libsnow


@pytest.fixture(scope="module")
def lantern64():
    return libsnow.Scene.builtin("lantern", size=64, snow_depth=2)


def test_builtin_lantern_shape(lantern64):
    s = lantern64
    assert s.shape == (64, 64, 64)
    assert s.voxel_size == 0.02
    m = s.material
    assert m.dtype == np.uint8 and m.shape == (64, 64, 64)
    assert (m[0] == libsnow.GROUND).all()          # z is the first index


def test_builtin_lantern_materials(lantern64):
    counts = lantern64.counts()
    assert counts["object"] > 0 and counts["snow"] == 2 * 64 * 64
    assert sum(counts.values()) == 64 ** 3


def test_builtin_scenes_are_listed():
    assert set(libsnow.builtin_scenes()) == {"ground", "post", "lantern", "cylinder"}


def test_views_share_c_memory():
    s = libsnow.Scene.builtin("ground", size=16)
    a, b = s.material, s.material
    assert a.__array_interface__["data"][0] == b.__array_interface__["data"][0]
    assert np.shares_memory(a, b)


def test_numpy_writes_reach_c():
    s = libsnow.Scene.builtin("ground", size=16)
    s.material[10, 3, 4] = libsnow.SNOW
    assert s.counts()["snow"] == 1                # C sees the numpy write
    t = s.add_temperature(-5.0)
    assert t.dtype == np.float32 and (t == -5.0).all()


def test_numpy_writes_are_saved(tmp_path):
    s = libsnow.Scene.builtin("ground", size=16)
    s.material[10, 3, 4] = libsnow.SNOW
    t = s.add_temperature(-5.0)
    t[10, 3, 4] = -1.5
    d = s.add_deposit_step()
    d[10, 3, 4] = 7
    s.save(tmp_path / "g.h5")
    back = libsnow.Scene.load(tmp_path / "g.h5")
    assert back.material[10, 3, 4] == libsnow.SNOW
    assert back.temperature[10, 3, 4] == np.float32(-1.5)
    assert back.deposit_step[10, 3, 4] == 7
    np.testing.assert_array_equal(back.material, s.material)


def test_view_outlives_closed_scene():
    s = libsnow.Scene.builtin("post", size=16)
    m = s.material
    expected = m.copy()
    s.close()
    del s
    import gc
    gc.collect()
    np.testing.assert_array_equal(m, expected)     # the grid lives while a view does


def test_closed_scene_refuses_use():
    s = libsnow.Scene.builtin("post", size=16)
    s.close()
    with pytest.raises(ValueError, match="closed"):
        s.material


def test_from_arrays_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    material = rng.integers(0, 4, size=(5, 7, 9), dtype=np.uint8)
    temperature = rng.normal(size=material.shape).astype(np.float32)
    s = libsnow.Scene.from_arrays(material, voxel_size=0.05, origin=(1, 2, 3), temperature=temperature)
    assert s.shape == (5, 7, 9) and s.origin == (1.0, 2.0, 3.0)
    s.time, s.step = 720.0, 2
    s.save(tmp_path / "a.h5")
    with h5py.File(tmp_path / "a.h5") as f:
        np.testing.assert_array_equal(f["voxels/material"][...], material)
        np.testing.assert_array_equal(f["voxels/temperature"][...], temperature)
        assert f.attrs["time"] == 720.0 and f.attrs["step"] == 2
    back = libsnow.Scene.load(tmp_path / "a.h5")
    np.testing.assert_array_equal(back.temperature, temperature)
    assert (back.time, back.step, back.voxel_size) == (720.0, 2, 0.05)
    assert [name for name, _ in back.history] == ["0_arrays"]


@pytest.mark.parametrize("bad, match", [
    (np.zeros((4, 4), np.uint8), "rank 2"),
    (np.zeros((4, 4, 4), np.int32), "dtype int32"),
    (np.full((2, 2, 2), 9, np.uint8), "code 9"),
])
def test_from_arrays_rejects(bad, match):
    with pytest.raises(libsnow.SnowValueError, match=match):
        libsnow.Scene.from_arrays(bad)


def test_from_arrays_rejects_nan_temperature():
    t = np.zeros((2, 2, 2), np.float32)
    t[1, 0, 1] = np.nan
    with pytest.raises(ValueError, match=r"temperature.*z=1, y=0, x=1"):
        libsnow.Scene.from_arrays(np.zeros((2, 2, 2), np.uint8), temperature=t)


def test_history_records_the_scene_parameters(tmp_path):
    s = libsnow.Scene.builtin("cylinder", size=32, snow_depth=1)
    name, attrs = s.history[0]
    assert name == "0_scene"
    assert attrs["name"] == "cylinder" and attrs["size"] == 32 and attrs["snow_depth"] == 1
    assert attrs["libsnow_version"] == libsnow.__version__
    s.save(tmp_path / "c.h5")
    assert libsnow.Scene.load(tmp_path / "c.h5").history == s.history


def test_copy_is_independent():
    s = libsnow.Scene.builtin("post", size=16)
    c = s.copy()
    c.material[...] = 0
    assert s.counts()["object"] > 0 and c.counts()["air"] == 16 ** 3


def test_exceptions_subclass_builtins(tmp_path):
    with pytest.raises(libsnow.SnowIOError) as e:
        libsnow.Scene.load(tmp_path / "missing.h5")
    assert isinstance(e.value, OSError) and isinstance(e.value, libsnow.SnowError)
    assert e.value.status == "SNOW_ERR_IO"
    with pytest.raises(ValueError, match="8..1024"):
        libsnow.Scene.builtin("post", size=0)
    with pytest.raises(libsnow.SnowValueError, match="igloo"):
        libsnow.Scene.builtin("igloo", size=16)


def test_python_defaults_match_c():
    import inspect

    from libsnow._ffi import ffi, lib

    c = lib.snow_scene_def_default()
    p = inspect.signature(libsnow.Scene.builtin).parameters
    assert p["size"].default == c.size
    assert p["voxel_size"].default == c.voxel_size
    assert p["snow_depth"].default == c.snow_depth
    g = lib.snow_grid_def_default()
    assert inspect.signature(libsnow.Scene.from_arrays).parameters["voxel_size"].default == g.voxel_size
    assert ffi.string(c.name).decode() in libsnow.builtin_scenes()
