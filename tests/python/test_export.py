"""Snow out to other tools (docs/export.md), checked by a second reader:
trimesh loads every mesh format, Pillow the height maps."""
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

import libsnow
from conftest import BIN
from libsnow._ffi import ffi, lib

trimesh = pytest.importorskip("trimesh")
from PIL import Image  # noqa: E402

D = 0.05


def _scene():
    """32 x 28 x 24 voxels: 3 layers of ground, a 10 x 8 x 9 block on it and a
    3-voxel snow cover on both, colder on the block. Origin away from 0 to
    catch a lost offset."""
    m = np.zeros((24, 28, 32), np.uint8)
    m[:3] = libsnow.GROUND
    m[3:12, 9:17, 11:21] = libsnow.OBJECT
    m[3:6][m[3:6] == libsnow.AIR] = libsnow.SNOW
    m[12:15, 9:17, 11:21] = libsnow.SNOW
    temperature = np.where(m == libsnow.SNOW, -3.0, 1.0).astype(np.float32)
    temperature[12:15][m[12:15] == libsnow.SNOW] = -7.0
    s = libsnow.Scene.from_arrays(m, voxel_size=D, origin=(10.0, -4.0, 2.0), temperature=temperature)
    s.add_deposit_step()
    s.deposit_step[m == libsnow.SNOW] = 5
    s.step = 12
    return s


def _snow_volume(scene):
    return float((scene.material == libsnow.SNOW).sum()) * scene.voxel_size ** 3


def _face_normals(v, t):
    p = v[t].astype(np.float64)
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


@pytest.fixture(scope="module")
def lantern():
    return libsnow.Scene.builtin("lantern", size=96, snow_depth=4)


@pytest.mark.parametrize("ext", ["ply", "glb", "stl", "obj"])
def test_round_trip_watertight_volume_outward(tmp_path, ext, lantern):
    path = tmp_path / f"snow.{ext}"
    libsnow.export(lantern, path, up="z")
    mesh = trimesh.load(path, force="mesh")
    assert mesh.is_watertight and mesh.is_winding_consistent
    # Outward: the signed volume is positive, and within 2 % of the snow
    # voxels' (the rounded free edges of the 4-voxel cover cost 1.4 %).
    assert mesh.volume == pytest.approx(_snow_volume(lantern), rel=0.02)
    # Scene metres: the snow's box is the grid's (the ground's cover reaches every side).
    n = 96 * lantern.voxel_size
    assert np.allclose(mesh.bounds[0][:2], 0, atol=1e-6) and np.allclose(mesh.bounds[1][:2], n, atol=1e-6)


def test_small_scene_mesh_is_closed():
    v, t, _ = libsnow.snow_mesh(_scene())
    mesh = trimesh.Trimesh(v, t, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent


def test_small_scene_mesh_holds_the_snow_volume():
    scene = _scene()
    v, t, _ = libsnow.snow_mesh(scene)
    mesh = trimesh.Trimesh(v, t, process=False)
    # The thin 3-voxel cover loses 3 % to its rounded free edges (docs/export.md).
    assert mesh.volume == pytest.approx(_snow_volume(scene), rel=0.04)


def test_small_scene_mesh_is_placed_in_scene_metres():
    scene = _scene()
    v, t, _ = libsnow.snow_mesh(scene)
    mesh = trimesh.Trimesh(v, t, process=False)
    lo = np.array(scene.origin) + D * np.array([0, 0, 3])
    assert np.allclose(mesh.bounds[0], lo, atol=1e-6)
    assert mesh.bounds[1][2] == pytest.approx(2.0 + 15 * D, abs=0.5 * D)


def test_mesh_arrays_are_float32_int32():
    v, t, n = libsnow.snow_mesh(_scene())
    assert v.dtype == np.float32 and t.dtype == np.int32 and v.shape == n.shape


def test_mesh_normals_are_unit_outward():
    v, t, n = libsnow.snow_mesh(_scene())
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    # Vertex normals agree with the outward faces around them.
    fn = _face_normals(v, t)
    assert (np.einsum("ij,ij->i", fn, n[t].mean(axis=1)) > 0).all()


def test_mesh_edges_are_each_in_two_triangles_once_each_way():
    v, t, n = libsnow.snow_mesh(_scene())
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)
    assert len(np.unique(np.sort(directed, axis=1), axis=0)) * 2 == len(directed)


def test_mesh_arrays_are_the_file_arrays(tmp_path):
    scene = _scene()
    v, t, n = libsnow.snow_mesh(scene)
    libsnow.export(scene, tmp_path / "a.ply")
    mesh = trimesh.load(tmp_path / "a.ply", process=False)
    assert np.array_equal(np.asarray(mesh.vertices, np.float32), v)
    assert np.array_equal(np.asarray(mesh.faces), t)


def test_attributes_come_from_the_snow_voxels(tmp_path):
    scene = _scene()
    v, t, n, temperature, age = libsnow.snow_mesh(scene, attributes=True)
    # Only snow temperatures (-3 on the ground, -7 on the block), never the air's 1.
    assert set(np.unique(temperature)) == {-3.0, -7.0}
    assert (temperature[v[:, 2] > 2.0 + 9 * D] == -7.0).all()
    assert (temperature[v[:, 2] < 2.0 + 7 * D] == -3.0).all()
    assert (age == 7.0).all()  # step 12 - deposit step 5
    libsnow.export(scene, tmp_path / "a.ply")
    raw = trimesh.load(tmp_path / "a.ply", process=False).metadata["_ply_raw"]["vertex"]["data"]
    assert np.array_equal(raw["temperature"], temperature)
    assert np.array_equal(raw["age"], age)


def test_gltf_is_y_up_by_default(tmp_path):
    scene = _scene()
    v, _, _ = libsnow.snow_mesh(scene)
    libsnow.export(scene, tmp_path / "a.glb")
    mesh = trimesh.load(tmp_path / "a.glb", force="mesh", process=False)
    expect = np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)
    assert np.allclose(np.sort(mesh.vertices, axis=0), np.sort(expect, axis=0), atol=1e-6)
    # A rotation: the same volume, still outward.
    assert mesh.volume == pytest.approx(trimesh.Trimesh(v, libsnow.snow_mesh(scene)[1]).volume, rel=1e-6)


def test_objects_in_the_same_file(tmp_path):
    scene = _scene()
    libsnow.export(scene, tmp_path / "a.glb", objects=True)
    loaded = trimesh.load(tmp_path / "a.glb")
    names = sorted(loaded.geometry)
    assert names == ["objects", "snow"]
    objects = loaded.geometry["objects"]
    assert objects.is_watertight and objects.is_winding_consistent
    # The voxel objects' level set (no surface/ arrays): ground + block volume, within 2 %.
    solid = float(np.isin(scene.material, (libsnow.OBJECT, libsnow.GROUND)).sum()) * D ** 3
    assert objects.volume == pytest.approx(solid, rel=0.02)


def test_objects_from_the_surface_arrays(tmp_path):
    scene = _scene()
    box = trimesh.creation.box(extents=(0.5, 0.4, 0.45))
    box.apply_translation((10.8, -3.4, 2.375))
    vertices = np.ascontiguousarray(box.vertices, np.float32)
    normals = np.ascontiguousarray(box.vertex_normals, np.float32)
    triangles = np.ascontiguousarray(box.faces, np.int32)
    for name, arr, dtype in (("vertices", vertices, lib.SNOW_DTYPE_F32), ("normals", normals, lib.SNOW_DTYPE_F32),
                             ("triangles", triangles, lib.SNOW_DTYPE_I32)):
        shape = ffi.new("int64_t[2]", arr.shape)
        assert lib.snow_grid_set_array(scene._ptr, f"surface/{name}".encode(), dtype, 2, shape,
                                       ffi.from_buffer(arr)) == 0
    v, t, n = libsnow.object_mesh(scene)
    assert np.array_equal(v, vertices) and np.array_equal(t, triangles)
    libsnow.export(scene, tmp_path / "a.glb", objects=True, up="z")
    loaded = trimesh.load(tmp_path / "a.glb")
    assert loaded.geometry["objects"].volume == pytest.approx(0.5 * 0.4 * 0.45, rel=1e-5)


@pytest.mark.skipif(not lib.snow_export_has_decimation(), reason="built without meshoptimizer")
def test_decimation_keeps_the_face_budget():
    scene = _scene()
    v0, t0, _ = libsnow.snow_mesh(scene)
    v, t, n = libsnow.snow_mesh(scene, faces=2000)
    assert 1000 < len(t) <= 2000 < len(t0)
    assert t.max() == len(v) - 1  # unused vertices dropped


@pytest.mark.skipif(not lib.snow_export_has_decimation(), reason="built without meshoptimizer")
def test_decimation_keeps_the_volume():
    scene = _scene()
    v0, t0, _ = libsnow.snow_mesh(scene)
    v, t, n = libsnow.snow_mesh(scene, faces=2000)
    vol = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
    vol0 = np.einsum("ij,ij->i", v0[t0[:, 0]], np.cross(v0[t0[:, 1]], v0[t0[:, 2]])).sum() / 6
    assert vol == pytest.approx(vol0, rel=0.01)


def test_height_maps(tmp_path):
    scene = _scene()
    depth = libsnow.height_map(scene)
    assert depth.shape == (28, 32)
    # The blur moves snow, never makes or loses it: the column sums hold
    # the snow voxels' volume.
    assert depth.sum() * D * D == pytest.approx(_snow_volume(scene), rel=1e-5)
    assert depth[2, 2] == pytest.approx(3 * D, rel=1e-5)  # open ground, far from the block
    unit = libsnow.export(scene, tmp_path / "d.png")
    img = np.asarray(Image.open(tmp_path / "d.png")).astype(np.float64)
    assert img.shape == (28, 32) and img.max() == 65535
    assert np.allclose(img[::-1] * unit, depth, atol=unit)  # row 0 north
    assert libsnow.export(scene, tmp_path / "d.tif") == 1.0
    tif = np.asarray(Image.open(tmp_path / "d.tif"))
    assert tif.dtype == np.float32 and np.array_equal(tif[::-1], depth)
    with pytest.raises(libsnow.SnowValueError, match="metres_per_unit"):
        libsnow.export(scene, tmp_path / "e.png", metres_per_unit=1e-7)
    assert not (tmp_path / "e.png").exists()


@pytest.mark.skipif(not lib.snow_export_has_vdb(), reason="built without OpenVDB")
def test_vdb_header(tmp_path):
    libsnow.export(_scene(), tmp_path / "a.vdb")
    head = (tmp_path / "a.vdb").read_bytes()
    assert struct.unpack("<I", head[:4])[0] == 0x56444220  # OpenVDB magic " BDV"
    assert b"density" in head and b"temperature" in head


@pytest.mark.skipif(not lib.snow_export_has_vdb(), reason="built without OpenVDB")
def test_openvdb_is_loaded_by_the_first_vdb_export_only(tmp_path):
    """OpenVDB takes 55 ms to load: libsnow loads its module on the first .vdb
    export (docs/export.md, "VDB"), not at `import libsnow` or for other commands."""
    code = ("import libsnow, sys\n"
            "loaded = lambda: 'libopenvdb' in open('/proc/self/maps').read()\n"
            "a = loaded(); libsnow.export(libsnow.Scene.builtin('post', size=16), sys.argv[1]); b = loaded()\n"
            "libsnow.export(libsnow.Scene.builtin('post', size=16), sys.argv[2]); print(a, b, loaded())\n")
    out = subprocess.run([sys.executable, "-c", code, tmp_path / "a.ply", tmp_path / "a.vdb"], check=True,
                         capture_output=True, text=True).stdout.split()
    assert out == ["False", "False", "True"]
    assert (tmp_path / "a.vdb").read_bytes()[:4] == b" BDV"
    # snowtool's start: the loader names every library it loads.
    env = {**os.environ, "LD_DEBUG": "libs"}
    libs = subprocess.run([BIN / "snowtool", "--help"], capture_output=True, text=True, env=env).stderr
    assert "libhdf5" in libs and "libopenvdb" not in libs


@pytest.fixture
def export_src(tmp_path):
    """The small scene saved, and an old snow.ply beside it."""
    src = tmp_path / "in.h5"
    _scene().save(src)
    out = tmp_path / "snow.ply"
    out.write_bytes(b"old")
    return src, out


def _bad_flag_exports(snowtool, src, out, tmp_path):
    for bad in (["--up", "x"], ["--faces", "2"], ["--faces", "1.5"], ["--smoothing", "9"]):
        proc = snowtool("export", src, out, *bad, check=2)
        assert proc.stderr.startswith("snowtool export:")
    snowtool("export", src, tmp_path / "snow.xyz", check=2)
    snowtool("export", src, tmp_path / "d.png", "--objects", check=2)


def _bad_input_exports(snowtool, out, tmp_path):
    snowtool("export", tmp_path / "missing.h5", out, check=3)
    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    snowtool("export", tmp_path / "junk.h5", out, check=3)


def test_snowtool_export_bad_flags_exit_2(snowtool, export_src, tmp_path):
    _bad_flag_exports(snowtool, *export_src, tmp_path)


def test_snowtool_export_bad_input_exits_3(snowtool, export_src, tmp_path):
    _bad_input_exports(snowtool, export_src[1], tmp_path)


def test_snowtool_export_failures_leave_only_the_old_file(snowtool, export_src, tmp_path):
    src, out = export_src
    _bad_flag_exports(snowtool, src, out, tmp_path)
    _bad_input_exports(snowtool, out, tmp_path)
    assert out.read_bytes() == b"old"
    # Nothing half-written or left behind by the failures.
    assert not (tmp_path / "d.png").exists()
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())


def test_snowtool_export_objects_replaces_the_file(snowtool, export_src):
    src, out = export_src
    proc = snowtool("export", src, out, "--objects", check=0)
    assert "snow.ply" in proc.stdout
    assert trimesh.load(out, force="mesh", process=False).faces.shape[0] > len(libsnow.snow_mesh(_scene())[1])


@pytest.mark.skipif(__import__("shutil").which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_render_sequence_movie(snowtool, tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in range(3):
        libsnow.Scene.builtin("post", size=16, snow_depth=i + 1).save(frames / f"f{i}.h5")
    snowtool("render", "--sequence", frames, tmp_path / "png", "--width", 32, "--height", 24, "--no-flakes",
             "--movie", tmp_path / "m.gif", "--quiet", check=0)
    gif = Image.open(tmp_path / "m.gif")
    assert gif.n_frames == 3 and gif.size == (32, 24)
    # The movie's frames are the PNGs' (GIF's palette keeps them close).
    gif.seek(2)
    last = np.asarray(gif.convert("RGB"), float)
    png = np.asarray(Image.open(tmp_path / "png" / "frame_0002.png").convert("RGB"), float)
    assert np.abs(last - png).mean() < 8
    snowtool("render", frames / "f0.h5", tmp_path / "x.png", "--movie", tmp_path / "m.gif", check=2)
    snowtool("render", "--sequence", frames, tmp_path / "png", "--movie", tmp_path / "m.avi", check=2)
    assert not any(p.name.startswith(".") or ".tmp-" in p.name for p in tmp_path.iterdir())
