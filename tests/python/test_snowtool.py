"""snowtool as a user runs it: scenes, info, help, and every bad input."""
import h5py
import numpy as np
import pytest

import libsnow
from scenefiles import write_scene


def no_traceback(proc):
    assert "Traceback" not in proc.stderr
    assert "AddressSanitizer" not in proc.stderr


def test_scene_file_matches_the_spec(snowtool, tmp_path):
    out = tmp_path / "l.h5"
    snowtool("scene", "lantern", "--size", 128, "-o", out, check=0)
    with h5py.File(out) as f:
        m = f["voxels/material"]
        assert m.dtype == np.uint8 and m.shape == (128, 128, 128)
        assert m.compression == "gzip" and m.shuffle and m.chunks is not None
        a = f.attrs
        assert a["format"] in ("libsnow-scene", b"libsnow-scene")
        assert a["format_version"] == 1
        assert a["voxel_size"] == 0.02 and list(a["origin"]) == [0, 0, 0]
        assert a["time"] == 0.0 and a["step"] == 0
        assert "libsnow_version" in a
        entries = list(f["history"])
        assert entries == ["0_scene"]
        h = f["history/0_scene"].attrs
        assert h["size"] == 128 and h["snow_depth"] == 0 and "wall_time_s" in h
    assert not [p for p in tmp_path.iterdir() if p.name != "l.h5"]   # no temporaries left


def test_info_describes_the_file(snowtool, tmp_path):
    out = tmp_path / "p.h5"
    snowtool("scene", "post", "--size", 32, "--snow-depth", 2, "--quiet", "-o", out, check=0)
    proc = snowtool("info", out, check=0)
    s = libsnow.Scene.load(out)
    c = s.counts()
    assert "32 x 32 x 32" in proc.stdout
    assert f"snow     {c['snow']}" in proc.stdout and f"object   {c['object']}" in proc.stdout
    assert "0_scene" in proc.stdout and "snow_depth = 2" in proc.stdout
    assert "clock: time 0 s, step 0" in proc.stdout


def test_help_shows_each_stage_usage(snowtool):
    for stage in ("scene", "info"):
        proc = snowtool(stage, "--help", check=0)
        assert proc.stdout.startswith(f"usage: snowtool {stage}")
    assert "lantern" in snowtool("scene", "--help", check=0).stdout
    assert "scene" in snowtool("--help", check=0).stdout


def test_version_is_the_library_version(snowtool):
    assert snowtool("--version", check=0).stdout.strip() == f"snowtool {libsnow.__version__}"


def test_quiet_prints_nothing(snowtool, tmp_path):
    proc = snowtool("scene", "ground", "--size", 8, "--quiet", "--threads", 1, "-o", tmp_path / "g.h5", check=0)
    assert proc.stdout == "" and proc.stderr == ""


def test_an_unknown_stage_exits_2(snowtool):
    assert snowtool("nonsense").returncode == 2


@pytest.mark.parametrize("args, words", [
    (["--size", "0"], ["--size: size = 0", "8..1024"]),
    (["--size", "-3"], ["--size: size = -3", "8..1024"]),
    (["--size", "abc"], ["--size: size 'abc'", "not an integer"]),
    (["--size", "16", "--snow-depth", "40"], ["snow_depth = 40", "0..15"]),
    (["--size", "16", "--snow-depth", "16"], ["snow_depth = 16"]),
    (["--voxel-size", "-1"], ["--voxel-size: voxel_size = -1"]),
    (["--threads", "0"], ["--threads 0", "1..1024"]),
    (["--bogus"], ["unknown flag '--bogus'"]),
])
def test_bad_flags_exit_2(snowtool, tmp_path, args, words):
    out = tmp_path / "x.h5"
    proc = snowtool("scene", "post", *args, "-o", out)
    assert proc.returncode == 2, proc.stderr
    for w in words:
        assert w in proc.stderr
    no_traceback(proc)
    assert not out.exists() and not list(tmp_path.iterdir())


def test_output_in_missing_folder_exits_2(snowtool, tmp_path):
    out = tmp_path / "nowhere" / "x.h5"
    proc = snowtool("scene", "post", "--size", 16, "-o", out)
    assert proc.returncode == 2
    assert "nowhere" in proc.stderr and "does not exist" in proc.stderr
    assert not out.parent.exists()


def test_unknown_scene_exits_2(snowtool, tmp_path):
    proc = snowtool("scene", "igloo", "-o", tmp_path / "x.h5")
    assert proc.returncode == 2 and "unknown scene 'igloo'" in proc.stderr


def bad_files(tmp_path):
    """(name, path, words the message must contain)"""
    cases = []

    def case(name, words, **kwargs):
        path = tmp_path / f"{name}.h5"
        write_scene(path, **kwargs)
        cases.append((name, path, words))

    missing = tmp_path / "missing.h5"
    cases.append(("missing", missing, ["missing.h5"]))
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    cases.append(("empty", empty, ["empty.h5"]))
    text = tmp_path / "text.h5"
    text.write_text("this is not HDF5\n")
    cases.append(("text", text, ["text.h5"]))
    case("no_format", ["no_format.h5", "format"], drop_attrs=("format",))
    case("wrong_format", ["wrong_format.h5", "format"], attrs={"format": "something-else"})
    case("version_2", ["version_2.h5", "format_version", "2"], attrs={"format_version": 2})
    case("rank_2", ["rank_2.h5", "/voxels/material", "rank 2"], material=np.zeros((4, 4), np.uint8))
    case("zero_dim", ["zero_dim.h5", "/voxels/material"], chunked_shape=(4, 0, 4))
    case("overflow", ["overflow.h5", "/voxels/material"], chunked_shape=(2 ** 22, 2 ** 21, 2 ** 21))
    case("too_big", ["too_big.h5", "/voxels/material", "memory limit"], chunked_shape=(2048, 1024, 1024))
    case("shape_mismatch", ["shape_mismatch.h5", "/voxels/temperature", "shape"],
         material=np.zeros((4, 5, 6), np.uint8), temperature=np.zeros((4, 5, 7)))
    bad = np.zeros((4, 5, 6), np.uint8)
    bad[2, 3, 1] = 9
    case("code_9", ["code_9.h5", "/voxels/material", "code 9"], material=bad)
    t = np.zeros((4, 5, 6), np.float32)
    t[1, 1, 1] = np.nan
    case("nan", ["nan.h5", "/voxels/temperature", "not finite"], material=np.zeros((4, 5, 6), np.uint8), temperature=t)
    t = np.zeros((4, 5, 6), np.float32)
    t[0, 0, 5] = np.inf
    case("inf", ["inf.h5", "/voxels/temperature", "not finite"], material=np.zeros((4, 5, 6), np.uint8), temperature=t)
    return cases


def test_bad_files_exit_3_with_a_clear_message(snowtool, tmp_path):
    cases = bad_files(tmp_path)
    assert len(cases) == 14
    for name, path, words in cases:
        proc = snowtool("info", path)
        assert proc.returncode == 3, (name, proc.returncode, proc.stderr)
        for w in words:
            assert w in proc.stderr, (name, w, proc.stderr)
        assert proc.stdout == "", name
        no_traceback(proc)


def test_bad_files_raise_in_python(tmp_path):
    for name, path, words in bad_files(tmp_path):
        expected = libsnow.SnowIOError if name == "missing" else libsnow.SnowValueError
        with pytest.raises(expected) as e:
            libsnow.Scene.load(path)
        for w in words:
            assert w in str(e.value), (name, w, str(e.value))


def test_valid_helper_file_loads(tmp_path):
    write_scene(tmp_path / "ok.h5")
    s = libsnow.Scene.load(tmp_path / "ok.h5")
    assert s.shape == (4, 5, 6) and s.counts()["ground"] == 30


def test_xdmf_sidecar_describes_the_voxels(snowtool, tmp_path):
    import xml.etree.ElementTree as ET

    out = tmp_path / "c.h5"
    snowtool("scene", "cylinder", "--size", 16, "--quiet", "-o", out, check=0)
    snowtool("info", out, "--xdmf", tmp_path / "c.xmf", check=0)
    root = ET.parse(tmp_path / "c.xmf").getroot()
    topo = root.find(".//Topology")
    assert topo.get("TopologyType") == "3DCoRectMesh" and topo.get("Dimensions") == "17 17 17"
    item = root.find(".//Attribute[@Name='material']/DataItem")
    assert item.text == "c.h5:/voxels/material" and item.get("Dimensions") == "16 16 16"
    spacing = root.findall(".//Geometry/DataItem")[1].text.split()
    assert [float(v) for v in spacing] == [0.02, 0.02, 0.02]
    assert snowtool("info", out, "--xdmf", tmp_path / "no" / "c.xmf").returncode == 2
