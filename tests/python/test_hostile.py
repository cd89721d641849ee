"""Hostile and damaged scene files (docs/security.md), built here with h5py:
no file makes libsnow read another file, crash, allocate without bound or
fail late; every such file exits 3 from snowtool and raises in Python. Also
what writing an output means: never over its own input, exclusive
temporaries, mode kept, read-only refused, symlinks written through."""
import os
import resource
import stat
import subprocess
from pathlib import Path
import sys

import h5py
import numpy as np
import pytest

import libsnow
from conftest import BIN
from scenefiles import write_scene


def expect_exit_3(snowtool, path, *words, stage=("info",)):
    proc = snowtool(*stage, path)
    assert proc.returncode == 3, (proc.returncode, proc.stderr)
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)
    assert "Traceback" not in proc.stderr
    with pytest.raises(libsnow.SnowValueError) as e:
        libsnow.Scene.load(path)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def edit(path, fn):
    with h5py.File(path, "a") as f:
        fn(f)


# ---- issue 17.1: no indirection reads another file ----

@pytest.fixture
def secret(tmp_path):
    p = tmp_path / "secret.bin"
    p.write_bytes(b"root:x:0:0:SECRET" * 8)
    return p


def test_external_raw_storage_is_refused(snowtool, tmp_path, secret):
    path = tmp_path / "ext.h5"
    write_scene(path)
    n = 4 * 5 * 6
    edit(path, lambda f: f["voxels"].create_dataset("deposit_step", shape=(4, 5, 6), dtype="<u4",
                                                    external=[(str(secret), 0, 4 * n)]))
    expect_exit_3(snowtool, path, "/voxels/deposit_step", "external raw storage")
    # the same in an extra array
    path2 = tmp_path / "ext2.h5"
    write_scene(path2)
    edit(path2, lambda f: f.create_group("misc").create_dataset("leak", shape=(16,), dtype="u1",
                                                                 external=[(str(secret), 0, 16)]))
    expect_exit_3(snowtool, path2, "/misc/leak", "external raw storage")


def _link_target(tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["t"] = np.zeros((4, 5, 6), np.float32)
        f.create_group("g")["a"] = np.zeros(3)
    return other


def test_an_external_link_to_a_dataset_is_refused(snowtool, tmp_path):
    other = _link_target(tmp_path)
    path = tmp_path / "elink.h5"
    write_scene(path)
    edit(path, lambda f: f["voxels"].__setitem__("temperature", h5py.ExternalLink(str(other), "/t")))
    expect_exit_3(snowtool, path, "/voxels/temperature", "external link")


def test_an_external_link_to_a_group_is_refused(snowtool, tmp_path):
    other = _link_target(tmp_path)
    path = tmp_path / "elink_group.h5"
    write_scene(path)
    edit(path, lambda f: f.__setitem__("misc", h5py.ExternalLink(str(other), "/g")))
    expect_exit_3(snowtool, path, "/misc", "external link")


def test_a_soft_link_is_refused(snowtool, tmp_path):
    path = tmp_path / "softlink.h5"
    write_scene(path)
    edit(path, lambda f: f.create_group("misc").__setitem__("m", h5py.SoftLink("/voxels/material")))
    expect_exit_3(snowtool, path, "/misc/m", "soft or external link")


def test_virtual_dataset_is_refused(snowtool, tmp_path):
    other = tmp_path / "src.h5"
    with h5py.File(other, "w") as f:
        f["t"] = np.full((4, 5, 6), -3.0, np.float32)
    path = tmp_path / "vds.h5"
    write_scene(path)

    def add(f):
        layout = h5py.VirtualLayout(shape=(4, 5, 6), dtype="f4")
        layout[...] = h5py.VirtualSource(str(other), "t", shape=(4, 5, 6))
        f["voxels"].create_virtual_dataset("temperature", layout)

    edit(path, add)
    expect_exit_3(snowtool, path, "/voxels/temperature", "virtual dataset")


def test_plugin_filters_are_refused(snowtool, tmp_path):
    # lzf (h5py's own filter, id 32000) is no HDF5 built-in: a file must not
    # make HDF5 search for and load a plugin.
    path = tmp_path / "lzf.h5"
    write_scene(path)
    edit(path, lambda f: f.create_group("misc").create_dataset("x", data=np.arange(100), compression="lzf"))
    expect_exit_3(snowtool, path, "/misc/x", "filter 32000")


# ---- issue 17.2: the global heap behind variable-length strings ----

def corrupt_heap_object(path, new_size):
    """Sets the size of the first object in the first global heap collection."""
    data = bytearray(path.read_bytes())
    at = data.find(b"GCOL")
    assert at > 0, "the file has a global heap"
    obj = at + 16  # collection header: signature, version, 3 reserved, 8-byte size
    assert int.from_bytes(data[obj:obj + 2], "little") > 0
    data[obj + 8:obj + 16] = int(new_size).to_bytes(8, "little")
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("size", [2 ** 20, 2 ** 62, 5000])
def test_corrupted_global_heap_length_exits_3(snowtool, tmp_path, size):
    path = tmp_path / "heap.h5"
    write_scene(path)  # h5py writes str attributes as variable-length strings
    corrupt_heap_object(path, size)
    expect_exit_3(snowtool, path, "global heap collection")


def test_zero_sized_free_heap_object_exits_3(snowtool, tmp_path):
    # index 0 with size 0 would make HDF5's heap parser loop forever
    path = tmp_path / "heap0.h5"
    write_scene(path)
    data = bytearray(path.read_bytes())
    at = data.find(b"GCOL")
    size = int.from_bytes(data[at + 8:at + 16], "little")
    p = at + 16
    while int.from_bytes(data[p:p + 2], "little") != 0:
        p += 16 + (int.from_bytes(data[p + 8:p + 16], "little") + 7) // 8 * 8
    assert p < at + size
    data[p + 8:p + 16] = (0).to_bytes(8, "little")
    path.write_bytes(bytes(data))
    expect_exit_3(snowtool, path, "global heap collection", "does not fit")


def test_long_strings_in_a_valid_file_load(tmp_path):
    path = tmp_path / "long.h5"
    write_scene(path)
    edit(path, lambda f: f.create_group("history").create_group("0_scene").attrs.__setitem__("note", "x" * 4000))
    s = libsnow.Scene.load(path)
    assert s.history[0][1]["note"] == "x" * 4000


# ---- issue 17.3: memory amplification ----

def limited(code, mb=600):
    """Runs `code` in a Python whose address space is capped at `mb` MiB."""
    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (mb << 20, mb << 20))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          preexec_fn=cap)


def test_never_written_gib_array_is_refused_without_allocating(snowtool, tmp_path):
    path = tmp_path / "amp.h5"
    write_scene(path)
    edit(path, lambda f: f.create_group("misc").create_dataset("big", shape=(2 ** 30,), dtype="u1",
                                                              chunks=(2 ** 20,)))
    assert path.stat().st_size < 64 * 1024
    expect_exit_3(snowtool, path, "/misc/big", "declares 1073741824 bytes but stores only 0")
    proc = limited(f"import libsnow\ntry:\n    libsnow.Scene.load({str(path)!r})\n"
                   f"except libsnow.SnowLimitError as e:\n    print('refused')\n")
    assert proc.returncode == 0 and "refused" in proc.stdout, proc.stderr


def test_never_written_material_is_refused(snowtool, tmp_path):
    path = tmp_path / "amp_material.h5"
    write_scene(path, chunked_shape=(512, 512, 512))  # 128 MiB declared, nothing stored
    expect_exit_3(snowtool, path, "/voxels/material", "stores only")


def test_extra_array_budget(tmp_path):
    path = tmp_path / "budget.h5"
    write_scene(path)
    edit(path, lambda f: f.create_group("misc").create_dataset("a", data=np.random.default_rng(1).random(1000)))
    assert libsnow.Scene.load(path).shape == (4, 5, 6)  # 8000 bytes: well within the default 1 GiB


# ---- issue 17.4 / 18.9: every bad value from a file exits 3 at load ----

@pytest.mark.parametrize("attrs,words", [
    ({"voxel_size": 1e-300}, ["voxel_size", "allowed range"]),
    ({"voxel_size": 1e-6}, ["voxel_size", "allowed range"]),
    ({"voxel_size": 1e6}, ["voxel_size", "allowed range"]),
    ({"origin": np.array([0.0, 1e300, 0.0])}, ["origin", "allowed range"]),
    ({"time": 1e300}, ["'time'", "allowed range"]),
    ({"step": np.int64(2 ** 63 - 1)}, ["'step'", "cannot advance"]),
    ({"step": np.int64(2 ** 62 + 1)}, ["'step'", "cannot advance"]),
])
def test_bad_root_values_exit_3(snowtool, tmp_path, attrs, words):
    path = tmp_path / "bad.h5"
    write_scene(path, attrs=attrs)
    expect_exit_3(snowtool, path, *words)


def test_a_late_step_still_runs_a_stage(snowtool, tmp_path):
    path = tmp_path / "late.h5"
    write_scene(path, attrs={"step": np.int64(2 ** 62 - 10)})
    out = tmp_path / "late_melt.h5"
    snowtool("melt", path, out, "--steps", 1, check=0)
    assert libsnow.Scene.load(out).step == 2 ** 62 - 9


def test_save_refuses_what_load_would_refuse(tmp_path):
    s = libsnow.Scene.builtin("post", size=8)
    s.step = 2 ** 62 + 1
    with pytest.raises(libsnow.SnowValueError, match="outside the range a scene file allows"):
        s.save(tmp_path / "x.h5")
    assert os.listdir(tmp_path) == []


def add_flakes(f, n=3, drop=(), position=None, velocity=None):
    g = f.create_group("flakes")
    arrays = {"position": np.zeros((n, 3), np.float32) if position is None else position,
              "velocity": np.zeros((n, 3), np.float32) if velocity is None else velocity,
              "landed": np.zeros(n, np.uint8)}
    for k, v in arrays.items():
        if k not in drop:
            g[k] = v


@pytest.mark.parametrize("kwargs,words", [
    ({"drop": ("velocity",)}, ["/flakes/velocity is missing"]),
    ({"drop": ("landed",)}, ["/flakes/landed is missing"]),
    ({"position": np.array([[0, np.nan, 0]] * 3, np.float32)}, ["/flakes/position", "flake 0"]),
    ({"position": np.array([[0, 0, 0], [0, 0, 0], [np.inf, 0, 0]], np.float32)}, ["/flakes/position", "flake 2"]),
    ({"velocity": np.array([[0, 0, -np.inf]] * 3, np.float32)}, ["/flakes/velocity", "flake 0"]),
    ({"velocity": np.zeros((2, 3), np.float32)}, ["/flakes/velocity has 2 rows"]),
])
def test_bad_flake_group_exits_3(snowtool, tmp_path, kwargs, words):
    path = tmp_path / "flakes.h5"
    write_scene(path)
    edit(path, lambda f: add_flakes(f, **kwargs))
    expect_exit_3(snowtool, path, *words)


def test_bad_flake_group_exits_3_from_every_stage(snowtool, tmp_path):
    path = tmp_path / "flakes_nan.h5"
    write_scene(path)
    edit(path, lambda f: add_flakes(f, velocity=np.array([[np.nan, 0, 0]] * 3, np.float32)))
    for args in (("render", path, tmp_path / "x.png"), ("fall", path, tmp_path / "x.h5"),
                 ("melt", path, tmp_path / "m.h5"), ("accumulate", path, tmp_path / "a.h5")):
        proc = snowtool(*args)
        assert proc.returncode == 3, (args[0], proc.returncode, proc.stderr)
        assert "/flakes/velocity" in proc.stderr


# ---- issue 17.5: failed writes ----

SAVE_UNDER_LIMIT = """
import resource, sys, libsnow
s = libsnow.Scene.builtin("post", size=64, snow_depth=4)
s.add_temperature(-3.0)
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
try:
    s.save(sys.argv[1])
    print("saved")
except libsnow.SnowError as e:
    print("error:", e)
s.close()
"""


@pytest.fixture(scope="module")
def save_over_limit(tmp_path_factory):
    """A save under a 4 KiB file size limit over an old file, in a child
    process: the process, the output and its folder."""
    tmp = tmp_path_factory.mktemp("fsize")
    out = tmp / "big.h5"
    out.write_bytes(b"old contents")
    proc = subprocess.run([sys.executable, "-c", SAVE_UNDER_LIMIT, str(out)], capture_output=True, text=True,
                          timeout=120)
    return proc, out, tmp


def test_save_over_a_file_size_limit_exits_cleanly(save_over_limit):
    proc = save_over_limit[0]
    assert proc.returncode == 0, (proc.returncode, proc.stderr)  # no SIGSEGV at exit
    assert "infinite loop" not in proc.stderr and "HDF5" not in proc.stderr, proc.stderr


def test_save_over_a_file_size_limit_raises_the_error(save_over_limit):
    proc = save_over_limit[0]
    assert "error:" in proc.stdout and "File too large" in proc.stdout, proc.stdout


def test_save_over_a_file_size_limit_keeps_the_old_file(save_over_limit):
    _, out, tmp = save_over_limit
    assert out.read_bytes() == b"old contents"
    assert sorted(os.listdir(tmp)) == ["big.h5"]  # the temporary is gone


def test_snowtool_over_a_file_size_limit_exits_1(tmp_path, snowtool):
    src = tmp_path / "in.h5"
    snowtool("scene", "post", "--size", 48, "--snow-depth", 3, "--quiet", "-o", src, check=0)
    out = tmp_path / "out.h5"

    def cap():
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
    proc = subprocess.run([str(BIN / "snowtool"), "melt", str(src), str(out), "--steps", "1"],
                          capture_output=True, text=True, timeout=300, preexec_fn=cap)
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "File too large" in proc.stderr
    assert not out.exists() and sorted(os.listdir(tmp_path)) == ["in.h5"]


# ---- issue 17.6: temporaries ----

def test_a_stale_temporary_is_never_reused(tmp_path):
    # A stale temporary from a killed run is never reused or overwritten.
    s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
    stale = tmp_path / ".out.h5.tmp.abcdef"
    stale.write_bytes(b"stale")
    s.save(tmp_path / "out.h5")
    assert stale.read_bytes() == b"stale"
    assert sorted(os.listdir(tmp_path)) == [".out.h5.tmp.abcdef", "out.h5"]


# ---- issue 18.3: output == input ----

@pytest.fixture
def scene_file(tmp_path, snowtool):
    p = tmp_path / "in.h5"
    snowtool("scene", "post", "--size", 16, "--snow-depth", 2, "--quiet", "-o", p, check=0)
    return p


def same_file_forms(tmp_path, src):
    hard = tmp_path / "hard.h5"
    os.link(src, hard)
    sym = tmp_path / "sym.h5"
    os.symlink(src, sym)
    return [src, hard, sym, tmp_path / "." / src.name]


@pytest.mark.parametrize("stage", ["render", "fall", "accumulate", "info"])
def test_output_that_is_the_input_is_refused(snowtool, tmp_path, scene_file, stage):
    before = scene_file.read_bytes()
    for out in same_file_forms(tmp_path, scene_file):
        args = ("info", scene_file, "--xdmf", out) if stage == "info" else (stage, scene_file, out)
        proc = snowtool(*args)
        assert proc.returncode == 2, (stage, out, proc.returncode, proc.stderr)
        assert "is the input file" in proc.stderr
        assert scene_file.read_bytes() == before


def test_melt_writes_in_place(snowtool, scene_file):
    snowtool("melt", scene_file, scene_file, "--steps", 1, check=0)
    assert libsnow.Scene.load(scene_file).history[-1][0].endswith("_melt")


# ---- issue 18.4: the XDMF temporary ----

def test_xdmf_never_writes_through_a_planted_symlink(snowtool, tmp_path, scene_file):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    for name in ("x.xmf.tmp", ".x.xmf.tmp"):
        os.symlink(victim, tmp_path / name)
    snowtool("info", scene_file, "--xdmf", tmp_path / "x.xmf", check=0)
    assert victim.read_text() == "precious"
    assert "<Xdmf" in (tmp_path / "x.xmf").read_text()
    assert not any(n.startswith(".x.xmf.tmp.") for n in os.listdir(tmp_path))


# ---- issue 18.5: what replacing an output means ----

def test_replaced_output_keeps_its_mode(snowtool, tmp_path, scene_file):
    out = tmp_path / "out.h5"
    out.write_bytes(b"old")
    os.chmod(out, 0o600)
    snowtool("accumulate", scene_file, out, "--particles", 10, check=0)
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    xmf = tmp_path / "o.xmf"
    xmf.write_text("old")
    os.chmod(xmf, 0o640)
    snowtool("info", scene_file, "--xdmf", xmf, check=0)
    assert stat.S_IMODE(xmf.stat().st_mode) == 0o640 and "<Xdmf" in xmf.read_text()


def test_read_only_output_is_refused(snowtool, tmp_path, scene_file):
    out = tmp_path / "ro.h5"
    out.write_bytes(b"keep me")
    os.chmod(out, 0o444)
    proc = snowtool("accumulate", scene_file, out, "--particles", 10)
    assert proc.returncode == 2 and "read-only" in proc.stderr, proc.stderr
    assert out.read_bytes() == b"keep me"
    with pytest.raises(libsnow.SnowIOError, match="read-only"):
        libsnow.Scene.load(scene_file).save(out)


def test_symlink_output_is_written_through(snowtool, tmp_path, scene_file):
    real_dir = tmp_path / "real"
    real_dir.mkdir()
    real = real_dir / "target.h5"
    real.write_bytes(b"old")
    link = tmp_path / "link.h5"
    os.symlink(real, link)
    snowtool("accumulate", scene_file, link, "--particles", 10, check=0)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert libsnow.Scene.load(real).history[-1][0].endswith("_accumulate")
    dangling = tmp_path / "dangling.h5"
    os.symlink(tmp_path / "nowhere" / "x.h5", dangling)
    proc = snowtool("accumulate", scene_file, dangling, "--particles", 10)
    assert proc.returncode == 2 and "symlink to a missing file" in proc.stderr



@pytest.mark.parametrize("name,args,magic", [
    ("snow.ply", ["export"], b"ply"),
    ("depth.png", ["export"], b"\x89PNG"),
    ("view.png", ["render", "--width", 16, "--height", 12, "--no-flakes"], b"\x89PNG"),
])
def test_export_and_render_outputs_replace_like_scene_files(snowtool, tmp_path, scene_file, name, args, magic):
    """Meshes, height maps and pictures go through the scene files' atomic
    writer: a symlink is written through and the replaced file keeps its mode."""
    real_dir = tmp_path / "real"
    real_dir.mkdir()
    real = real_dir / name
    real.write_bytes(b"old")
    os.chmod(real, 0o640)
    link = tmp_path / name
    os.symlink(real, link)
    snowtool(args[0], scene_file, link, *args[1:], "--quiet", check=0)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_bytes().startswith(magic)
    assert stat.S_IMODE(real.stat().st_mode) == 0o640
    assert sorted(os.listdir(real_dir)) == [name]   # no temporaries left

# ---- issue 18.6: history entry names never collide ----

def test_history_without_its_first_entry_gets_a_fresh_name(snowtool, tmp_path):
    path = tmp_path / "h.h5"
    write_scene(path)

    def history(f):
        h = f.create_group("history", track_order=True)
        for name in ("1_melt", "2_melt"):
            h.create_group(name).attrs["stage"] = "melt"
    edit(path, history)
    out = tmp_path / "h_out.h5"
    snowtool("melt", path, out, "--steps", 1, check=0)
    assert [n for n, _ in libsnow.Scene.load(out).history] == ["1_melt", "2_melt", "3_melt"]


# ---- the fuzzer's findings that libsnow now refuses (fuzz/README.md) ----

FIXED = sorted((Path(__file__).resolve().parents[2] / "fuzz" / "corpus").glob("fixed_*.h5"))


@pytest.mark.parametrize("path", FIXED, ids=[p.stem for p in FIXED])
def test_fixed_fuzz_findings_exit_3(snowtool, path):
    proc = snowtool("info", path)
    assert proc.returncode == 3, (proc.returncode, proc.stderr)
    assert str(path) in proc.stderr


# ---- an allocation HDF5 cannot make is the contained load's limit, not a bad file ----

HDF5_OOM = Path(__file__).resolve().parents[2] / "fuzz" / "hdf5_1.10_ooms" / "H5T__conv_vlen_4g_root_attribute.h5"


def test_hdf5_out_of_memory_is_the_limit(snowtool):
    # HDF5 1.10.8 sizes a 4.3 GB conversion buffer from the root attribute's string descriptor;
    # in the child that allocation fails, and the error names the child's memory limit.
    with pytest.raises(libsnow.SnowLimitError, match=r"memory allocation failed.*limited to \d+ MiB"):
        libsnow.Scene.load(HDF5_OOM)
    proc = snowtool("info", HDF5_OOM)
    assert proc.returncode == 3 and "snow_contain_def.max_bytes" in proc.stderr, (proc.returncode, proc.stderr)


# ---- crashes inside HDF5 1.10.8 itself: contained (docs/security.md, "Contained loads") ----

HDF5_CRASHES = sorted((Path(__file__).resolve().parents[2] / "fuzz" / "hdf5_1.10_crashes").iterdir())
HEAP_INDEX_CRASH = HDF5_CRASHES[0].parent / "H5HG_read_bad_heap_index.h5"

# Loads each file given with Scene.load in a fresh interpreter (a signal there is Python dying) with
# OpenMP workers and a second Python thread alive, so the child is forked from a multithreaded process.
LOAD_ALL = r"""
import sys, threading, numpy as np, libsnow
s = libsnow.Scene.builtin("lantern", size=24, snow_depth=2)
libsnow.melt(s, "sun", steps=1)  # starts the OpenMP pool
stop = threading.Event()
def spin():
    while not stop.is_set():
        np.sort(np.random.default_rng(0).random(20000))
t = threading.Thread(target=spin); t.start()
contained = sys.argv[1] == "contained"
for p in sys.argv[2:]:
    try:
        libsnow.Scene.load(p, contained=contained)
        print("LOADED", p)
    except libsnow.SnowError as e:
        print(type(e).__name__, e)
stop.set(); t.join()
"""


def load_in_python(*paths, contained=True):
    return subprocess.run([sys.executable, "-c", LOAD_ALL, "contained" if contained else "plain", *map(str, paths)],
                          capture_output=True, text=True, timeout=300, env={**os.environ, "OMP_NUM_THREADS": "2"})


@pytest.mark.parametrize("path", HDF5_CRASHES, ids=[p.name for p in HDF5_CRASHES])
def test_hdf5_crash_exits_3_from_snowtool(snowtool, path):
    proc = snowtool("info", path)
    assert proc.returncode == 3, (proc.returncode, proc.stderr)
    assert f"snowtool info: {path}: " in proc.stderr


def test_hdf5_crashes_raise_the_file_error_in_python(tmp_path):
    good = tmp_path / "good.h5"
    write_scene(good)
    proc = load_in_python(good, *HDF5_CRASHES, good)
    assert proc.returncode == 0, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stdout.splitlines()
    assert lines[0] == f"LOADED {good}" and lines[-1] == f"LOADED {good}", proc.stdout
    assert len(lines) == len(HDF5_CRASHES) + 2, proc.stdout
    for path, line in zip(HDF5_CRASHES, lines[1:-1]):
        assert line.startswith(("SnowFormatError", "SnowLimitError")) and f" {path}: " in line, line


def test_the_heap_index_crash_is_real_and_contained():
    # Without containment this input kills the process inside HDF5 1.10.8 (H5HG_read); with it, the
    # same process gets the file error naming HDF5's crash.
    plain = load_in_python(HEAP_INDEX_CRASH, contained=False)
    if plain.returncode == 0:
        pytest.skip(f"this HDF5 reads {HEAP_INDEX_CRASH.name} without crashing: {plain.stdout.strip()}")
    assert plain.returncode == -11, (plain.returncode, plain.stderr)
    proc = load_in_python(HEAP_INDEX_CRASH)
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    assert "crashed while reading it (signal 11, SIGSEGV)" in proc.stdout, proc.stdout


CONCURRENT = r"""
import sys, threading, libsnow
good, bad = sys.argv[1], sys.argv[2]
want = libsnow.Scene.load(good, contained=False)
results = []
def worker(path, n):
    for _ in range(n):
        try:
            results.append((path, libsnow.Scene.load(path) == want))
        except libsnow.SnowFormatError as e:
            results.append((path, str(e)))
threads = [threading.Thread(target=worker, args=(p, 6)) for p in (good, good, bad)]
for t in threads: t.start()
for t in threads: t.join()
print(sum(r is True for p, r in results if p == good), sum("crashed while reading it" in str(r) for p, r in results if p == bad))
"""


def test_contained_loads_from_several_threads_at_once(tmp_path):
    # The parent never enters HDF5 during a contained load, so loads forked from several threads at
    # once neither deadlock nor mix their results.
    good = tmp_path / "good.h5"
    write_scene(good)
    proc = subprocess.run([sys.executable, "-c", CONCURRENT, str(good), str(HEAP_INDEX_CRASH)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    loaded, crashed = map(int, proc.stdout.split())
    assert loaded == 12
    if load_in_python(HEAP_INDEX_CRASH, contained=False).returncode == -11:
        assert crashed == 6
