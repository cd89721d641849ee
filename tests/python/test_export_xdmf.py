"""The XDMF sidecar opens from any working folder (docs/export.md, "XDMF"):
its HDF5 path is relative to the .xmf's own folder, as XDMF readers
resolve it. Checked with VTK's XDMF reader where the vtk wheel is installed,
and by resolving the path as the reader does everywhere."""
import os
import xml.etree.ElementTree as ET
from pathlib import Path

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
