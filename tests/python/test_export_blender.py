"""Blender imports what snowtool export wrote and renders it (docs/export.md,
"Checked in Blender"): the glTF's snow and objects with Blender's glTF
importer, the VDB with its volume import, two 128 x 128 Cycles frames.
About 20 s; skipped where Blender is not installed (./dev.sh setup installs
Debian's blender; `./dev.sh blender` runs this file alone)."""
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import libsnow
from libsnow._ffi import lib

ndimage = pytest.importorskip("scipy.ndimage")
BLENDER = shutil.which("blender")
SCRIPT = Path(__file__).resolve().parents[1] / "blender" / "render_check.py"
N, D = 64, 0.02

pytestmark = [pytest.mark.skipif(BLENDER is None, reason="blender is not installed"),
              pytest.mark.skipif(not lib.snow_export_has_vdb(), reason="built without OpenVDB")]


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, snowtool):
    out = tmp_path_factory.mktemp("blender")
    snowtool("scene", "lantern", "--size", N, "--snow-depth", 4, "--quiet", "-o", out / "lantern.h5", check=0)
    snowtool("export", out / "lantern.h5", out / "snow.glb", "--objects", "--faces", 20000, "--quiet", check=0)
    snowtool("export", out / "lantern.h5", out / "snow.vdb", "--quiet", check=0)
    size = N * D
    # Run from another folder: the paths must not depend on the working directory.
    proc = subprocess.run([BLENDER, "-b", "--factory-startup", "--python", str(SCRIPT), "--",
                           str(out / "snow.glb"), str(out / "snow.vdb"), str(out), str(size),
                           f"{size / 2},{size / 2},{size / 2}"],
                          capture_output=True, text=True, timeout=300, cwd="/")
    assert proc.returncode == 0 and (out / "volume.png").exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    report = {}
    for line in (out / "report.txt").read_text().splitlines():
        key, *values = line.split()
        report[key] = values
    scene = libsnow.Scene.load(out / "lantern.h5")
    # Where the snow is, seen from the front (-y): rows from the top (z max),
    # 2 pixels per voxel.
    silhouette = (scene.material == libsnow.SNOW).any(axis=1)[::-1]
    expected = np.kron(silhouette, np.ones((2, 2), bool))
    return out, report, scene, expected


def _grey(path):
    return np.asarray(Image.open(path).convert("L")).astype(np.float64) / 255.0


def test_blender_places_the_mesh_in_scene_metres(rendered):
    out, report, scene, _ = rendered
    v, t, _ = libsnow.snow_mesh(scene, faces=20000)
    snow = np.array(report["snow"], float)
    assert np.allclose(snow[:3], v.min(axis=0), atol=1e-5) and np.allclose(snow[3:], v.max(axis=0), atol=1e-5)
    ov = libsnow.object_mesh(scene)[0]
    assert np.allclose(np.array(report["objects"], float), np.concatenate([ov.min(axis=0), ov.max(axis=0)]),
                       atol=1e-5)
    assert 19000 <= int(report["snow_faces"][0]) <= 20000


def test_blender_places_the_volume_in_scene_metres(rendered):
    out, report, scene, _ = rendered
    v, t, _ = libsnow.snow_mesh(scene, faces=20000)
    snow = np.array(report["snow"], float)
    # The VDB's active voxel centres: the snow's box, widened by the blur band.
    volume = np.array(report["volume"], float)
    assert np.allclose(volume[:2], 0.5 * D, atol=1e-6) and np.allclose(volume[3:5], (N - 0.5) * D, atol=1e-6)
    assert snow[2] - 4 * D <= volume[2] <= snow[2] and snow[5] <= volume[5] <= snow[5] + 4 * D
    assert report["grids"] == ["density"]


def test_blender_frame_shows_nothing_floating(rendered):
    out, _, scene, expected = rendered
    bright = _grey(out / "mesh.png") > 0.5
    near = ndimage.binary_dilation(expected, iterations=3)
    assert (bright & ~near).sum() <= 16  # nothing white away from the snow (0.1 % of the frame)


def test_blender_frame_shows_the_cap(rendered):
    out, _, scene, expected = rendered
    bright = _grey(out / "mesh.png") > 0.5
    snow_z = np.nonzero((scene.material == libsnow.SNOW).any(axis=(1, 2)))[0]
    assert snow_z.max() > 30  # the lantern's roof carries snow
    cap = expected.copy()
    cap[2 * (N - 12):] = False  # above the ground's cover (z >= 12)
    cap = ndimage.binary_erosion(cap, iterations=2)
    ground = expected.copy()
    ground[: 2 * (N - 12)] = False
    ground = ndimage.binary_erosion(ground, iterations=2)
    assert cap.sum() > 300 and ground.sum() > 300
    assert bright[cap].mean() > 0.9 and bright[ground].mean() > 0.9


def test_blender_volume_frame_matches_the_snow(rendered):
    out, _, _, expected = rendered
    smoke = _grey(out / "volume.png") > 0.2
    assert smoke.sum() > 0.8 * expected.sum()
    assert (smoke & ndimage.binary_dilation(expected, iterations=4)).sum() >= 0.95 * smoke.sum()
    assert smoke[ndimage.binary_erosion(expected, iterations=2)].mean() > 0.9
