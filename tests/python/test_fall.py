"""Snowfall from Python and from snowtool: defaults shared with C, the file
contents, the presets' difference, the stability rule, and bad input."""
import inspect

import h5py
import numpy as np
import pytest
from PIL import Image

import libsnow
from libsnow.fall import PROFILES
from libsnow._ffi import ffi, lib


def test_python_defaults_are_the_c_defaults():
    d = lib.snow_fall_def_default()
    params = inspect.signature(libsnow.fall).parameters
    checked = 0
    for name in ffi.typeof("snow_fall_def").fields:
        name = name[0]
        if name not in params or name in ("start", "velocity", "progress"):
            continue
        value = params[name].default
        c = getattr(d, name)
        if name == "integrator":
            c = ffi.string(lib.snow_fall_integrator_name(c)).decode()
        elif name == "wind_profile":
            c = PROFILES[c]
        elif name == "wind":
            c = tuple(c)
        elif name in ("respawn", "allow_unstable"):
            c = bool(c)
        assert value == c, name
        checked += 1
    assert checked >= 24
    # start/velocity default to None: C's use_start = use_velocity = 0.
    assert d.use_start == 0 and params["start"].default is None
    assert d.use_velocity == 0 and params["velocity"].default is None
    assert params["fixed_vortices"].default == () and d.fixed_count == 0


@pytest.fixture(scope="module")
def post_fall(tmp_path_factory):
    """300 flakes, 120 steps, 4 vortices over a 32^3 post, saved: the scene,
    the result and the file."""
    scene = libsnow.Scene.builtin("post", size=32)
    r = libsnow.fall(scene, flakes=300, steps=120, vortices=4, seed=5)
    path = tmp_path_factory.mktemp("fall") / "f.h5"
    scene.save(path)
    return scene, r, path


def test_fall_returns_the_flake_arrays(post_fall):
    scene, r, path = post_fall
    assert r.position.shape == (300, 3) and r.position.dtype == np.float64
    assert r.velocity.shape == (300, 3) and r.state.shape == (300,)
    assert np.isfinite(r.position).all()
    assert r.vortices["centre"].shape == (4, 3)


def test_fall_returns_the_landings_in_step_order(post_fall):
    scene, r, path = post_fall
    assert len(r.landing_step) == len(r.landing_position) > 0
    assert (np.diff(r.landing_step) >= 0).all()


def test_fall_advances_the_scene_clock(post_fall):
    scene, r, path = post_fall
    assert scene.step == 120 and abs(scene.time - 1.2) < 1e-12


def test_fall_stores_its_state_in_the_file(post_fall):
    scene, r, path = post_fall
    with h5py.File(path) as f:
        pos = f["flakes/position"]
        assert pos.dtype == np.float32 and pos.shape == (300, 3)
        np.testing.assert_allclose(pos[...], r.position, rtol=1e-6)
        landed = f["flakes/landed"][...]
        assert landed.dtype == np.uint8 and set(np.unique(landed)) <= {0, 1}
        np.testing.assert_array_equal(landed, r.landed.astype(np.uint8))
        assert f["vortices/radius"].shape == (4,)
        assert f["landings/step"].shape == r.landing_step.shape


def test_fall_records_its_history(post_fall):
    scene, r, path = post_fall
    with h5py.File(path) as f:
        names = list(f["history"])
        h = f["history/" + names[-1]].attrs
        assert h["stage"] in ("fall", b"fall")
        assert h["flakes"] == 300 and h["steps"] == 120 and h["seed"] == 5
        assert "wall_time_s" in h


def test_stepping_equals_one_run_of_the_same_seed():
    scene = libsnow.Scene.builtin("lantern", size=32)
    a = libsnow.fall(scene, flakes=200, steps=60, store=False, **libsnow.fall_preset("storm"))
    sim = libsnow.Snowfall(scene, flakes=200, **libsnow.fall_preset("storm"))
    for _ in range(6):
        sim.advance(10)
    b = sim.result()
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.landing_position, b.landing_position)


def test_one_flake_follows_the_closed_form():
    scene = libsnow.Scene.from_arrays(np.zeros((8, 8, 8), np.uint8), voxel_size=10.0)
    d = lib.snow_fall_def_default()
    tau = d.mass / d.drag
    r = libsnow.fall(scene, flakes=1, steps=30, dt=0.01, vortices=0, random_force=0.0, wind=(1.0, 0.0, 0.0),
                     start=(40, 40, 70), velocity=(0, 0, 0), respawn=False, store=False)
    t = 0.3
    vinf = np.array([1.0, 0.0, -tau * d.gravity])
    expect = vinf * (1 - np.exp(-t / tau))
    np.testing.assert_allclose(r.velocity[0], expect, atol=1e-13)


def test_storm_differs_from_calm_measurably():
    scene = libsnow.Scene.builtin("lantern", size=48)
    calm = libsnow.fall(scene, flakes=1500, steps=200, store=False, **libsnow.fall_preset("calm"))
    storm = libsnow.fall(scene, flakes=1500, steps=200, store=False, **libsnow.fall_preset("storm"))
    assert storm.velocity_variance > 100 * calm.velocity_variance
    assert storm.drift_rms > 4 * calm.drift_rms
    # Calm flakes fall nearly straight: drift well under their fall height.
    assert calm.drift_rms < 0.1


def test_unstable_euler_is_refused_with_the_limit():
    scene = libsnow.Scene.builtin("ground", size=16)
    with pytest.raises(libsnow.SnowUnstableError, match=r"2M/C = 0\.2 s"):
        libsnow.fall(scene, integrator="euler", dt=0.25, flakes=10, steps=1)
    with pytest.raises(ValueError):
        libsnow.fall(scene, integrator="leapfrog")
    with pytest.raises(libsnow.SnowValueError, match="window"):
        libsnow.fall(scene, window=0.5)
    r = libsnow.fall(scene, integrator="exponential", dt=20.0, flakes=10, steps=3, store=False)
    assert np.isfinite(r.velocity).all()


def _fixed_vortex_sim():
    scene = libsnow.Scene.from_arrays(np.zeros((16, 16, 16), np.uint8), voxel_size=0.1)
    return libsnow.Snowfall(scene, flakes=1, vortices=0, fixed_vortices=[((0.8, 0.8, 0.8), (0, 0, 1), 0.2, 2.0)])


def test_wind_query_inside_a_fixed_vortex_core():
    u = _fixed_vortex_sim().wind((0.9, 0.8, 0.8))          # inside the core, r = 0.1: omega r along +y
    w = (1 - (0.1 / (2.5 * 0.2)) ** 2) ** 2
    np.testing.assert_allclose(u, [0.0, 2.0 * 0.1 * w, 0.0], atol=1e-14)


def test_a_fixed_vortex_is_listed_as_fixed():
    assert _fixed_vortex_sim().vortices()["fixed"].tolist() == [1]


def test_animation_writes_a_gif(tmp_path):
    scene = libsnow.Scene.builtin("post", size=32)
    path = tmp_path / "a.gif"
    libsnow.fall_animation(scene, path, frames=4, steps_per_frame=3, width=96, height=72, flakes=400)
    with Image.open(path) as im:
        assert im.n_frames == 4 and im.size == (96, 72)
        im.seek(3)
        frame = np.asarray(im.convert("RGB")).astype(int)
    assert frame.max() >= 240  # white flakes over the scene


def test_snowtool_fall_writes_the_file(snowtool, tmp_path):
    src, out = tmp_path / "in.h5", tmp_path / "out.h5"
    snowtool("scene", "post", "--size", 32, "-o", src, check=0)
    frames = tmp_path / "frames"
    proc = snowtool("fall", src, out, "--flakes", 200, "--steps", 40, "--preset", "storm", "--seed", 3,
                    "--frames", frames, "--frame-every", 20, check=0)
    assert "landings" in proc.stdout and "variance" in proc.stdout
    pngs = sorted(frames.glob("fall_*.png"))
    assert len(pngs) == 3  # steps 0, 20, 40
    with Image.open(pngs[-1]) as im:
        assert im.size[0] > 0
    with h5py.File(out) as f:
        assert f["flakes/position"].shape == (200, 3)
        assert f["flakes/landed"].dtype == np.uint8
        assert "vortices/omega" in f
        names = list(f["history"])
        h = f["history/" + names[-1]].attrs
        assert h["seed"] == 3 and h["vortices"] == 48
        assert f.attrs["step"] == 40


def test_snowtool_fall_start_velocity_give_every_flake_the_same_path(snowtool, tmp_path):
    src, out = tmp_path / "in.h5", tmp_path / "out.h5"
    snowtool("scene", "ground", "--size", 16, "-o", src, check=0)
    snowtool("fall", src, out, "--flakes", 5, "--steps", 3, "--vortices", 0, "--random-force", 0, "--no-respawn",
             "--start", "0.1,0.1,0.25", "--velocity", "0.5,0,0", "--wind", "0.5,0,0", check=0)
    with h5py.File(out) as f:
        p = f["flakes/position"][...]
        v = f["flakes/velocity"][...]
    assert np.all(p == p[0]) and np.all(v == v[0])
    assert abs(p[0, 0] - (0.1 + 0.03 * 0.5)) < 1e-6   # the wind equals the start velocity in x


@pytest.mark.parametrize("args, code, text", [
    (["--dt", "0.3", "--integrator", "euler"], 2, "2M/C"),
    (["--integrator", "verlet"], 2, "allowed"),
    (["--preset", "hurricane"], 2, "calm, storm"),
    (["--flakes", "0"], 2, "1..100000000"),
    (["--wind", "1,2"], 2, "three"),
    (["--window", "1"], 2, "[1.5, 10]"),
    (["--start", "9,9,9"], 2, "outside the grid"),
    (["--decay", "0.05"], 2, "growth"),
])
def test_snowtool_fall_bad_values(snowtool, tmp_path, args, code, text):
    src, out = tmp_path / "in.h5", tmp_path / "out.h5"
    snowtool("scene", "ground", "--size", 16, "-o", src, check=0)
    proc = snowtool("fall", src, out, "--steps", 2, *args)
    assert proc.returncode == code, proc.stderr
    assert text in proc.stderr
    assert not out.exists()


def test_snowtool_fall_bad_input_file(snowtool, tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    proc = snowtool("fall", bad, tmp_path / "out.h5")
    assert proc.returncode == 3
    proc = snowtool("fall", tmp_path / "missing.h5", tmp_path / "out.h5")
    assert proc.returncode == 3
    proc = snowtool("fall", bad, tmp_path / "no" / "dir" / "out.h5")
    assert proc.returncode == 2
