"""Scenes from model files and arrays, as users make them: OBJ, PLY, STL, GLB,
y-up and z-up, node transforms, bad files, and the surfaces through the stages."""
import h5py
import numpy as np
import pytest
import trimesh

import libsnow
from libsnow._errors import SnowError

# A box 0.5 x 0.3 x 0.2 (x, y, z in the scene), its low corner at (0.1, 0.2, 0.0).
LO, SIZE = np.array([0.1, 0.2, 0.0]), np.array([0.5, 0.3, 0.2])
D = 0.05


def box_mesh():
    return trimesh.creation.box(SIZE, transform=trimesh.transformations.translation_matrix(LO + SIZE / 2))


def y_up(mesh):
    """The same mesh written the glTF way: scene (x, y, z) -> file (x, z, -y)."""
    return mesh.copy().apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, (1, 0, 0)))


def box_voxels():
    return int(np.prod(np.round(SIZE / D)))


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "glb"])
@pytest.mark.parametrize("up", ["y", "z"])
def test_every_format_either_up_axis(tmp_path, ext, up):
    path = tmp_path / f"box.{ext}"
    (y_up(box_mesh()) if up == "y" else box_mesh()).export(path)
    s = libsnow.Scene.from_mesh(path, voxel_size=D, margin=0.1, up=up)
    assert s.counts()["object"] == box_voxels()
    ground = s.counts()["ground"]
    nz, ny, nx = s.shape
    assert ground % (nx * ny) == 0
    assert s.origin[2] + ground // (nx * ny) * D == pytest.approx(0.0, abs=1e-6)   # the slab's top is the box's bottom
    assert s.origin[0] == pytest.approx(LO[0] - 0.1, abs=1e-6) and s.origin[1] == pytest.approx(LO[1] - 0.1, abs=1e-6)
    assert (nx, ny) == (14, 10)                                          # 0.5 + 2 x 0.1 m, 0.3 + 2 x 0.1 m
    obj = np.argwhere(s.material == libsnow.scene.OBJECT)
    assert obj[:, 0].min() == ground // (nx * ny)                        # standing on the slab


@pytest.fixture(scope="module")
def two_boxes(tmp_path_factory):
    """Two boxes as glTF nodes, one turned and one turned and moved: the
    scene voxelized from the file, saved."""
    tmp = tmp_path_factory.mktemp("mesh_nodes")
    scene = trimesh.Scene()
    move = trimesh.transformations.translation_matrix((2.0, 0.0, 0.0))
    turn = trimesh.transformations.rotation_matrix(-np.pi / 2, (1, 0, 0))
    scene.add_geometry(box_mesh(), node_name="a", transform=turn)
    scene.add_geometry(box_mesh(), node_name="b", transform=turn @ move)
    path = tmp / "two.glb"
    scene.export(path)
    s = libsnow.Scene.from_mesh(path, voxel_size=D, margin=0.1, ground="none")
    p = tmp / "two.h5"
    s.save(p)
    return s, p


def test_node_transforms_place_the_parts(two_boxes):
    s, _ = two_boxes
    assert s.counts() == {"air": s.counts()["air"], "snow": 0, "object": 2 * box_voxels(), "ground": 0}
    assert s.origin[0] == pytest.approx(LO[0] - 0.1, abs=1e-6)
    assert s.shape[2] == round((2.0 + SIZE[0] + 0.2) / D)


def test_each_node_is_a_surface_part(two_boxes):
    _, p = two_boxes
    with h5py.File(p) as f:
        assert list(f["surface/part_material"][:]) == [libsnow.scene.OBJECT] * 2
        v = f["surface/vertices"][:]
        assert v[:, 0].min() == pytest.approx(LO[0], abs=1e-6) and v[:, 0].max() == pytest.approx(2.0 + LO[0] + SIZE[0], abs=1e-6)


def _box_on_a_plate():
    """A 15 C box (arrays) on a plate given as the ground."""
    m = box_mesh()
    plate = trimesh.creation.box((1.0, 1.0, 0.1), transform=trimesh.transformations.translation_matrix((0.35, 0.35, -0.05)))
    return libsnow.Scene.from_mesh([
        {"source": (m.vertices, m.faces), "temperature": 15.0},
        {"source": (plate.vertices, plate.faces), "material": "ground"},
    ], voxel_size=D, margin=0.1, up="z")


def test_a_mesh_given_as_ground_is_the_ground():
    c = _box_on_a_plate().counts()
    assert c["object"] == box_voxels() and c["ground"] == 20 * 20 * 2     # no slab: the plate is the ground


def test_a_mesh_temperature_is_its_voxels_temperature():
    s = _box_on_a_plate()
    t = s.temperature
    assert np.all(t[s.material == libsnow.scene.OBJECT] == 15.0)
    assert np.all(t[s.material == libsnow.scene.GROUND] == 1.0)          # melt's default ground temperature


def test_snow_is_laid_on_a_mesh_scene():
    s = _box_on_a_plate()
    before = s.counts()
    s.lay_snow(2)
    nz, ny, nx = s.shape
    assert s.counts()["snow"] == 2 * 20 * 20 and s.counts()["object"] == before["object"]   # on the plate only
    with pytest.raises(ValueError, match="snow depth"):
        s.lay_snow(nz)


def test_bad_input_is_named(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], float)
    with pytest.raises(SnowError, match="vertex 2"):
        libsnow.Scene.from_mesh((v, [[0, 1, 2]]))
    with pytest.raises(ValueError, match="up"):
        libsnow.Scene.from_mesh((v, [[0, 1, 2]]), up="x")
    with pytest.raises(ValueError, match="triangles"):
        libsnow.Scene.from_mesh((v, np.zeros((1, 3), float)))
    with pytest.raises(OSError):
        libsnow.Scene.from_mesh(tmp_path / "missing.obj")


def test_snowtool_scene_from_a_mesh(snowtool, tmp_path):
    path = tmp_path / "box.stl"
    box_mesh().export(path)
    out = tmp_path / "box.h5"
    snowtool("scene", "--mesh", path, "--up", "z", "--voxel-size", D, "--margin", 0.1, "--snow-depth", 1,
             "-o", out, check=0)
    s = libsnow.Scene.load(out)
    assert s.counts()["object"] == box_voxels() and s.counts()["snow"] == s.shape[1] * s.shape[2]
    assert dict(s.history[0][1])["meshes"] == str(path)


def test_snowtool_scene_names_a_bad_mesh_file(snowtool, tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n")
    proc = snowtool("scene", "--mesh", bad, "-o", tmp_path / "x.h5", check=3)
    assert str(bad) in proc.stderr and "not finite" in proc.stderr
    junk = tmp_path / "junk.glb"
    junk.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    proc = snowtool("scene", "--mesh", junk, "-o", tmp_path / "x.h5", check=3)
    assert str(junk) in proc.stderr
    snowtool("scene", "--mesh", tmp_path / "none.obj", "-o", tmp_path / "x.h5", check=3)
    assert not (tmp_path / "x.h5").exists()


def test_snowtool_scene_refuses_bad_mesh_flags(snowtool, tmp_path):
    path = tmp_path / "box.stl"
    box_mesh().export(path)
    snowtool("scene", "--mesh", path, "--up", "w", "-o", tmp_path / "x.h5", check=2)
    snowtool("scene", "--mesh", path, "--size", 32, "--voxel-size", 0.1, "-o", tmp_path / "x.h5", check=2)
    snowtool("scene", "lantern", "--mesh", path, "-o", tmp_path / "x.h5", check=2)
    assert not (tmp_path / "x.h5").exists()


def test_surfaces_go_through_every_stage(snowtool, tmp_path):
    scene = tmp_path / "s.h5"
    snowtool("scene", "lantern", "--size", 24, "--snow-depth", 2, "-o", scene, check=0)
    with h5py.File(scene) as f:
        want = {k: f["surface"][k][:] for k in f["surface"]}
    assert sorted(want) == ["normals", "part", "part_material", "triangles", "vertices"]
    steps = [
        ("fall", ["--flakes", 20, "--steps", 5]),
        ("accumulate", ["--particles", 50]),
        ("melt", ["--steps", 2, "--samples", 4]),
    ]
    src = scene
    for stage, flags in steps:
        dst = tmp_path / f"{stage}.h5"
        snowtool(stage, src, dst, *flags, "--quiet", check=0)
        with h5py.File(dst) as f:
            for k, v in want.items():
                assert np.array_equal(f["surface"][k][:], v), (stage, k)
        src = dst
    snowtool("render", src, tmp_path / "r.png", "--width", 32, "--height", 24, "--quiet", check=0)
