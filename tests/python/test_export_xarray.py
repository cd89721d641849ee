"""xarray opens a scene file's voxels with named dimensions, coordinates and
units (docs/format.md, "Coordinates"): /voxels/z, y, x are HDF5 dimension
scales of the voxel centres in metres, attached to every voxel dataset, with
CF attributes. Checked with xarray itself (h5netcdf engine)."""
import numpy as np
import pytest

import libsnow
from scenefiles import write_scene

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

D = 0.05
ORIGIN = (10.0, -4.0, 2.0)


def _scene():
    m = np.zeros((6, 5, 4), np.uint8)
    m[:2] = libsnow.GROUND
    m[2, 1:4, 1:3] = libsnow.SNOW
    s = libsnow.Scene.from_arrays(m, voxel_size=D, origin=ORIGIN,
                                  temperature=np.linspace(-5, 1, m.size, dtype=np.float32).reshape(m.shape))
    s.add_deposit_step()
    s.deposit_step[m == libsnow.SNOW] = 7
    return s


def test_xarray_sees_dims_coordinates_and_units(tmp_path):
    scene = _scene()
    scene.save(tmp_path / "s.h5")
    with xr.open_dataset(tmp_path / "s.h5", engine="h5netcdf", group="voxels") as ds:
        for name in ("material", "temperature", "deposit_step"):
            assert ds[name].dims == ("z", "y", "x")
        # Voxel centres in scene metres: origin + (i + 1/2) d along x east, y north, z up.
        for axis, k, n in (("x", 0, 4), ("y", 1, 5), ("z", 2, 6)):
            assert ds[axis].values == pytest.approx(ORIGIN[k] + (np.arange(n) + 0.5) * D, abs=1e-12)
            assert ds[axis].attrs["units"] == "m" and ds[axis].attrs["axis"] == axis.upper()
        assert ds.z.attrs["positive"] == "up"
        assert ds.temperature.attrs["units"] == "degree_Celsius"
        assert (ds.material.values == scene.material).all()
        assert (ds.temperature.values == scene.temperature).all()
        assert (ds.deposit_step.values == scene.deposit_step).all()
        assert list(ds.material.attrs["flag_values"]) == [0, 1, 2, 3]
        assert ds.material.attrs["flag_meanings"].split() == ["air", "snow", "object", "ground"]
        # Selection by coordinate: the snow layer is at z = 2 + 2.5 d.
        layer = ds.material.sel(z=ORIGIN[2] + 2.5 * D)
        assert int((layer == libsnow.SNOW).sum()) == 6
    # The coordinates are not part of the grid: a load-save round trip keeps it equal.
    again = libsnow.Scene.load(tmp_path / "s.h5")
    assert again == scene


def test_files_without_coordinates_still_load_and_gain_them(tmp_path):
    material = np.zeros((4, 5, 6), np.uint8)
    material[0] = libsnow.GROUND
    write_scene(tmp_path / "old.h5", material=material)
    old = libsnow.Scene.load(tmp_path / "old.h5")
    assert (old.material == material).all()
    old.save(tmp_path / "new.h5")
    with xr.open_dataset(tmp_path / "new.h5", engine="h5netcdf", group="voxels") as ds:
        assert ds.material.dims == ("z", "y", "x") and "temperature" not in ds
        assert ds.x.values == pytest.approx((np.arange(6) + 0.5) * 0.02)
