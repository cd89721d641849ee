"""The XDMF sidecar opens from any working folder (docs/export.md, "XDMF"):
its HDF5 path is relative to the .xmf's own folder, as XDMF readers
resolve it. Checked with VTK's XDMF reader where the vtk wheel is installed,
and by resolving the path as the reader does everywhere."""
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import libsnow


def _h5_paths(xmf):
    items = ET.parse(xmf).getroot().iter("DataItem")
    return {item.text.split(":/")[0] for item in items if item.get("Format") == "HDF"}


@pytest.mark.parametrize("layout", ["same", "sibling", "parent", "absolute"])
def test_sidecar_names_the_h5_relative_to_itself(snowtool, tmp_path, layout):
    (tmp_path / "data").mkdir()
    (tmp_path / "views" / "deep").mkdir(parents=True)
    libsnow.Scene.builtin("post", size=16, snow_depth=2).save(tmp_path / "data" / "s.h5")
    xmf = {"same": tmp_path / "data" / "s.xmf", "sibling": tmp_path / "views" / "deep" / "s.xmf",
           "parent": tmp_path / "s.xmf", "absolute": tmp_path / "views" / "s.xmf"}[layout]
    h5_arg = tmp_path / "data" / "s.h5" if layout == "absolute" else os.path.relpath(tmp_path / "data" / "s.h5")
    snowtool("info", h5_arg, "--xdmf", os.path.relpath(xmf), check=0)
    (path,) = _h5_paths(xmf)
    assert not os.path.isabs(path)
    assert (xmf.parent / path).resolve() == (tmp_path / "data" / "s.h5").resolve()


def test_vtk_reads_the_sidecar_from_another_folder(snowtool, tmp_path, monkeypatch):
    vtk = pytest.importorskip("vtkmodules.vtkIOXdmf2")
    (tmp_path / "data").mkdir()
    (tmp_path / "views").mkdir()
    libsnow.Scene.builtin("post", size=16, snow_depth=2).save(tmp_path / "data" / "s.h5")
    monkeypatch.chdir(tmp_path)
    snowtool("info", "data/s.h5", "--xdmf", "views/s.xmf", check=0)
    monkeypatch.chdir(Path("/"))
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(tmp_path / "views" / "s.xmf"))
    reader.Update()
    grid = reader.GetOutputDataObject(0)
    assert grid.GetNumberOfCells() == 16 ** 3
    material = grid.GetCellData().GetArray("material")
    assert material is not None and material.GetRange() == (0.0, 3.0)


def _melt_states(snowtool, folder, steps=3, dt=600.0):
    libsnow.Scene.builtin("post", size=16, snow_depth=2).save(folder / "s.h5")
    snowtool("melt", folder / "s.h5", folder / "out.h5", "--steps", steps, "--dt", dt, "--t-sun", 40,
             "--states", folder / "states", "--quiet", check=0)
    return sorted((folder / "states").glob("melt_*.h5"))


def test_vtk_plays_a_states_folder_as_a_time_series(snowtool, tmp_path, monkeypatch):
    vtk = pytest.importorskip("vtkmodules.vtkIOXdmf2")
    from vtkmodules.numpy_interface import dataset_adapter as dsa
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as SDDP
    (tmp_path / "run").mkdir()
    (tmp_path / "views").mkdir()
    states = _melt_states(snowtool, tmp_path / "run")
    monkeypatch.chdir(tmp_path)
    snowtool("export", "run/states", "views/melt.xmf", check=0)
    monkeypatch.chdir(Path("/"))
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(tmp_path / "views" / "melt.xmf"))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    times = [info.Get(SDDP.TIME_STEPS(), i) for i in range(info.Length(SDDP.TIME_STEPS()))]
    assert times == [600.0, 1200.0, 1800.0]
    snow = []
    for t, path in zip(times, states):
        reader.UpdateTimeStep(t)
        grid = reader.GetOutputDataObject(0)
        assert grid.GetNumberOfCells() == 16 ** 3
        material = dsa.WrapDataObject(grid).CellData["material"]
        # VTK's cells are x fastest like the file's [z][y][x]: the same voxels.
        scene = libsnow.Scene.load(path)
        assert (np.asarray(material) == scene.material.ravel()).all()
        snow.append(int((np.asarray(material) == libsnow.SNOW).sum()))
    assert snow[0] > snow[-1]  # the melt plays: the 40 C sun takes snow away


def test_a_series_is_ordered_by_time(snowtool, tmp_path):
    states = _melt_states(snowtool, tmp_path, steps=2)
    # Names in the wrong order: the collection still follows the clocks.
    late = tmp_path / "states" / "a_late.h5"
    states[-1].rename(late)
    libsnow.xdmf_series([late, states[0]], tmp_path / "s.xmf")
    grids = ET.parse(tmp_path / "s.xmf").getroot().find("Domain/Grid")
    assert grids.get("CollectionType") == "Temporal"
    assert [float(g.find("Time").get("Value")) for g in grids.findall("Grid")] == [600.0, 1200.0]
    assert [g.get("Name") for g in grids.findall("Grid")] == ["melt_00001", "a_late"]


def test_a_series_refuses_bad_states_and_flags(snowtool, tmp_path):
    states = _melt_states(snowtool, tmp_path, steps=2)
    with pytest.raises(libsnow.SnowFormatError, match="both at time 600"):
        libsnow.xdmf_series([states[0], states[0]], tmp_path / "t.xmf")
    proc = snowtool("export", tmp_path / "states", tmp_path / "u.xmf", "--up", "y", check=2)
    assert "XDMF" in proc.stderr
    (tmp_path / "empty").mkdir()
    snowtool("export", tmp_path / "empty", tmp_path / "u.xmf", check=3)
    (tmp_path / "states" / "junk.h5").write_bytes(b"junk")
    snowtool("export", tmp_path / "states", tmp_path / "u.xmf", check=3)
    assert not (tmp_path / "t.xmf").exists() and not (tmp_path / "u.xmf").exists()
