"""snowtool's conventions (docs/conventions.md): one output form for every
stage, PNG only from render, progress lines off a terminal, summaries on
stdout, a sun below the horizon said, info --json."""
import json

import h5py
import numpy as np
import pytest
from PIL import Image

import libsnow


@pytest.fixture
def src(tmp_path):
    path = tmp_path / "in.h5"
    libsnow.Scene.builtin("lantern", size=24, snow_depth=2).save(path)
    return path


def material(path):
    with h5py.File(path, "r") as f:
        return f["voxels/material"][...]


STAGES = {
    "accumulate": ("--particles", 300, "--seed", 3),
    "fall": ("--flakes", 40, "--steps", 5),
    "melt": ("--steps", 2),
}


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_stage_takes_out_positional_or_with_o(snowtool, src, tmp_path, stage):
    a, b, c = tmp_path / "a.h5", tmp_path / "b.h5", tmp_path / "c.h5"
    snowtool(stage, src, a, *STAGES[stage], "--quiet", check=0)
    snowtool(stage, src, "-o", b, *STAGES[stage], "--quiet", check=0)
    snowtool(stage, "--output", c, src, *STAGES[stage], "--quiet", check=0)
    assert np.array_equal(material(a), material(b)) and np.array_equal(material(a), material(c))
    proc = snowtool(stage, src, a, "-o", b, *STAGES[stage], check=2)
    assert "given twice" in proc.stderr


def test_scene_takes_the_output_as_an_argument_or_with_o(snowtool, tmp_path):
    snowtool("scene", "post", "--size", 16, tmp_path / "p.h5", "--quiet", check=0)
    snowtool("scene", "post", "--size", 16, "-o", tmp_path / "q.h5", "--quiet", check=0)
    assert np.array_equal(material(tmp_path / "p.h5"), material(tmp_path / "q.h5"))


def test_scene_requires_an_output(snowtool):
    assert "required" in snowtool("scene", "post", check=2).stderr


def test_render_takes_the_output_as_an_argument_or_with_o(snowtool, src, tmp_path):
    args = ("--width", 32, "--height", 24, "--quiet")
    snowtool("render", src, tmp_path / "p.png", *args, check=0)
    snowtool("render", src, "-o", tmp_path / "q.png", *args, check=0)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "p.png")), np.asarray(Image.open(tmp_path / "q.png")))


def test_info_has_no_output_flag(snowtool, src, tmp_path):
    # info writes nothing: -o is not one of its flags.
    assert "unknown flag '-o'" in snowtool("info", src, "-o", tmp_path / "x", check=2).stderr


@pytest.mark.parametrize("name", ["x.jpg", "x.exr", "x.PNG.tif", "x"])
def test_render_refuses_names_it_would_not_honour(snowtool, src, tmp_path, name):
    proc = snowtool("render", src, tmp_path / name, "--width", 16, "--height", 16, check=2)
    assert "PNG only" in proc.stderr
    assert not (tmp_path / name).exists()
    snowtool("render", src, tmp_path / "upper.PNG", "--width", 16, "--height", 16, "--quiet", check=0)
    assert (tmp_path / "upper.PNG").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_melt_states_not_frames(snowtool, src, tmp_path):
    proc = snowtool("melt", src, tmp_path / "o.h5", "--steps", 1, "--frames", tmp_path / "d", check=2)
    assert "--states" in proc.stderr and not (tmp_path / "d").exists()
    snowtool("melt", src, tmp_path / "o.h5", "--steps", 2, "--states", tmp_path / "s", "--quiet", check=0)
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["melt_00001.h5", "melt_00002.h5"]


def test_progress_lines_off_a_terminal(snowtool, src, tmp_path):
    """stderr is a pipe here: one full line per tenth, none with --quiet;
    the summary is on stdout."""
    proc = snowtool("melt", src, tmp_path / "o.h5", "--steps", 40, check=0)
    lines = [line for line in proc.stderr.splitlines() if line.startswith("melt:")]
    assert [int(line.split()[1].rstrip("%")) for line in lines] == list(range(10, 101, 10)), proc.stderr
    assert "\r" not in proc.stderr
    assert "snow voxels" in proc.stdout and "snow voxels" not in proc.stderr
    quiet = snowtool("melt", src, tmp_path / "o.h5", "--steps", 40, "--quiet", check=0)
    assert quiet.stderr == "" and quiet.stdout == ""
    acc = snowtool("accumulate", src, tmp_path / "a.h5", "--particles", 5000, check=0)
    assert sum(line.startswith("accumulate:") for line in acc.stderr.splitlines()) == 10


def test_sun_below_the_horizon_is_said(snowtool, src, tmp_path):
    night = tmp_path / "night.h5"
    snowtool("melt", src, night, "--steps", 1, "--start", "21:00", "--quiet", check=0)
    args = ("--width", 16, "--height", 16)
    proc = snowtool("render", night, tmp_path / "n.png", *args, check=0)
    assert "below the horizon" in proc.stderr and "melt clock" in proc.stderr and "--sun" in proc.stderr
    assert "below the horizon" not in snowtool("render", night, tmp_path / "d.png", *args, "--sun", "150,35",
                                               check=0).stderr
    day = tmp_path / "day.h5"
    snowtool("melt", src, day, "--steps", 1, "--quiet", check=0)
    assert "below the horizon" not in snowtool("render", day, tmp_path / "m.png", *args, check=0).stderr


def test_fall_summary_counts_events(snowtool, src, tmp_path):
    out = tmp_path / "f.h5"
    proc = snowtool("fall", src, out, "--flakes", 50, "--steps", 300, check=0)
    landings = int(proc.stdout.split(" landings")[0].split()[-1])
    exits = int(proc.stdout.split(" exits from the grid")[0].split()[-1])
    with h5py.File(out, "r") as f:
        assert landings == f["landings/position"].shape[0]
    assert "events over the run" in proc.stdout and "respawned" in proc.stdout
    assert landings + exits > 50   # more events than flakes: respawns are counted
    fixed = snowtool("fall", src, out, "--flakes", 50, "--steps", 300, "--no-respawn", check=0)
    assert "respawned" not in fixed.stdout


def test_info_json_is_the_file(snowtool, src, tmp_path):
    out = tmp_path / "a.h5"
    snowtool("accumulate", src, out, "--particles", 200, "--quiet", check=0)
    proc = snowtool("info", out, "--json", check=0)
    info = json.loads(proc.stdout)
    scene = libsnow.Scene.load(out)
    nz, ny, nx = scene.shape
    assert info["dims"] == {"nx": nx, "ny": ny, "nz": nz} and info["voxels"] == nx * ny * nz
    assert info["voxel_size"] == scene.voxel_size and tuple(info["origin"]) == scene.origin
    assert info["materials"] == scene.counts()
    assert info["clock"] == {"time": scene.time, "step": scene.step}
    assert info["deposit_step"] == (scene.deposit_step is not None)
    assert [(e["name"], e["attributes"]) for e in info["history"]] == [
        (name, {k: v for k, v in attrs.items()}) for name, attrs in scene.history]
    assert info["temperature"] is None
    melted = tmp_path / "m.h5"
    snowtool("melt", out, melted, "--steps", 1, "--quiet", check=0)
    t = json.loads(snowtool("info", melted, "--json", check=0).stdout)["temperature"]
    s = libsnow.Scene.load(melted)
    snow = s.temperature[s.material == libsnow.SNOW]
    assert t["snow"] == [float(snow.min()), float(snow.max())]
