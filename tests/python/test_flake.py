"""Flake renderer bindings (SPEC section 6): defaults shared with C, the
Nakaya mapping, texel sizes and evenness, compositing over a background
with depth, array checks, and the /flakes of a snowfall drawn over its
scene."""
import inspect

import numpy as np
import pytest

import libsnow
from libsnow import flake
from libsnow._errors import SnowStateError
from libsnow._ffi import lib
from PIL import Image


@pytest.fixture(scope="module")
def plate():
    return flake.Texel("plate", resolution=15, bundle=4)


def test_defaults_match_c():
    m, t, r = lib.snow_flake_model_def_default(), lib.snow_flake_texel_def_default(), lib.snow_flake_render_def_default()
    sig = inspect.signature(flake.Texel.__init__).parameters
    for k in ("thickness", "column_radius", "branch", "arm_width", "crystals", "seed"):
        assert sig[k].default == getattr(m, k), k
    for k in ("resolution", "bundle", "reflectance", "transmittance", "impostor_rays", "threads"):
        assert sig[k].default == getattr(t, k), k
    sig = inspect.signature(flake.render_flakes).parameters
    for k in ("radius_spread", "tilt_max", "exposure", "step", "impostor_pixels", "shutter", "spp", "seed", "threads"):
        assert sig[k].default == getattr(r, k), k
    assert sig["radius_default"].default == r.radius
    assert sig["sun"].default == (r.sun_azimuth, r.sun_elevation)
    assert sig["sun_color"].default == tuple(r.sun_color)


def test_nakaya():
    assert flake.model_for_temperature(-14, -5)["type"] == "dendrite"
    assert flake.model_for_temperature(-2, -5)["type"] == "plate"
    needle = flake.model_for_temperature(-5, -5)
    assert needle["type"] == "column" and needle["column_radius"] < 0.15
    assert flake.model_for_temperature(-14, 2)["type"] == "aggregate"
    with pytest.raises(ValueError, match="tc"):
        flake.model_for_temperature(-500, 0)


@pytest.fixture(scope="module")
def full_plate():
    return flake.Texel("plate", resolution=15, bundle=4, compressed=False)


def test_the_compressed_texel_is_20_times_smaller(full_plate, plate):
    a, b = full_plate.info, plate.info
    assert not a["compressed"] and b["compressed"] and b["symmetric"]
    assert b["bytes"] * 20 < a["bytes"]


def test_texel_density_is_even(full_plate, plate):
    w = np.array([0.3, -0.4, 0.5])
    w /= np.linalg.norm(w)
    for t in (full_plate, plate):
        assert t.density((0.1, 0.2, 0.0), w) == pytest.approx(t.density((0.1, 0.2, 0.0), -w), rel=1e-6)


def test_a_plate_is_opaque_face_on_nearly_transparent_edge_on(full_plate, plate):
    for t in (full_plate, plate):
        assert t.density((0.1, 0.2, 0.0), (0, 0, 1)) > 5 * t.density((0.1, 0.2, 0.0), (1, 0, 0))


def test_direction_nodes_are_exposed():
    assert flake.direction(0) == pytest.approx((-1.0, 0.0, 0.0))


def test_bad_texel_arguments_raise_value_error():
    with pytest.raises(ValueError, match="resolution"):
        flake.Texel("plate", resolution=8)
    with pytest.raises(ValueError, match="not one of"):
        flake.Texel("snowman")


def _one_plate(plate, w=48, h=48):
    """One plate seen face-on in a 48x48 picture: its position and keywords."""
    pos = np.array([[0.0, 0.0, 0.0]], np.float32)
    kw = dict(camera=(0, 0, 0.1), look_at=(0, 0, 0), fov=10, width=w, height=h, type="plate",
              texels={"plate": plate}, rotation=np.array([[1, 0, 0, 0]], np.float32),
              radius=np.array([0.004], np.float32), impostor_pixels=0)
    return pos, kw


def test_composite_over_an_srgb_background(plate):
    w = h = 48
    bg = np.full((h, w, 3), 40, np.uint8)
    pos, kw = _one_plate(plate)
    img = flake.render_flakes(pos, background=bg, **kw)
    assert img.dtype == np.uint8 and img.shape == (h, w, 3)
    assert (img[h // 2, w // 2] > 150).all(), "the plate seen face-on is bright white"
    assert (bg == 40).all(), "the background is not modified"


def test_composite_depth_hides_flakes_behind_the_background(plate):
    w = h = 48
    bg = np.full((h, w, 3), 40, np.uint8)
    pos, kw = _one_plate(plate)
    hidden = flake.render_flakes(pos, background=bg, depth=np.full((h, w), 0.05, np.float32), **kw)
    assert (hidden == bg).all()


def test_composite_over_a_linear_background(plate):
    w = h = 48
    pos, kw = _one_plate(plate)
    lin = flake.render_flakes(pos, background=np.zeros((h, w, 3), np.float32), **kw)
    assert lin.dtype == np.float32 and lin.max() > 0.5


def test_composite_checks_its_arrays(plate):
    pos, kw = _one_plate(plate)
    with pytest.raises(ValueError, match="positions"):
        flake.render_flakes(np.zeros((2, 2), np.float32), **kw)
    with pytest.raises(ValueError, match="float32"):
        flake.render_flakes(pos.astype(np.float64), **kw)
    with pytest.raises(ValueError, match="allowed range"):
        flake.render_flakes(pos, camera=(0, 0, 1), look_at=(0, 0, 0), width=8, height=8,
                            types=np.array([9], np.uint8), texels={"plate": plate}, radius=np.array([0.01], np.float32))


def _sun_light_case(plate):
    w = h = 32
    pos, kw = _one_plate(plate, w, h)
    kw["background"] = np.zeros((h, w, 3), np.float32)
    return pos, kw


def test_full_sun_light_is_no_sun_light_array(plate):
    """With sun_light 1 the flake is the flake without the array."""
    pos, kw = _sun_light_case(plate)
    plain = flake.render_flakes(pos, **kw)
    np.testing.assert_array_equal(flake.render_flakes(pos, sun_light=np.ones(1, np.float32), **kw), plain)


def test_zero_sun_light_is_a_black_sun(plate):
    """A flake with sun_light 0 is the flake under a black sun, lit by the
    sky alone (the scene's shadows reach flakes this way)."""
    pos, kw = _sun_light_case(plate)
    plain = flake.render_flakes(pos, **kw)
    shadowed = flake.render_flakes(pos, sun_light=np.zeros(1, np.float32), **kw)
    np.testing.assert_array_equal(shadowed, flake.render_flakes(pos, **{**kw, "sun_color": (0, 0, 0)}))
    assert 0 < shadowed.sum() < 0.8 * plain.sum()


def test_sun_light_outside_0_1_raises(plate):
    pos, kw = _sun_light_case(plate)
    with pytest.raises(ValueError, match="sun_light"):
        flake.render_flakes(pos, sun_light=np.full(1, 2.0, np.float32), **kw)


def test_threads_identical(plate):
    rng = np.random.default_rng(1)
    pos = rng.uniform(-0.2, 0.2, (400, 3)).astype(np.float32)
    kw = dict(camera=(0, 0, 1), look_at=(0, 0, 0), fov=30, width=64, height=48, type="plate",
              texels={"plate": plate}, radius_default=0.01, velocity=np.tile([0, 0, -1], (400, 1)).astype(np.float32),
              shutter=0.02, spp=2)
    a = flake.render_flakes(pos, threads=1, **kw)
    b = flake.render_flakes(pos, threads=2, **kw)
    assert np.array_equal(a, b) and a.max() > 0


SMALL = dict(width=80, height=60)
FLAKES = dict(flake_radius=0.012, flake_resolution=11)


@pytest.fixture(scope="module")
def fallen(tmp_path_factory):
    """A small post scene after a snowfall (/flakes present), and its file."""
    scene = libsnow.Scene.builtin("post", size=32, snow_depth=1)
    libsnow.fall(scene, flakes=400, steps=20, seed=2)
    path = tmp_path_factory.mktemp("fallen") / "fallen.h5"
    scene.save(path)
    return scene, path


def test_grid_defaults_match_c():
    g = lib.snow_flake_grid_def_default()
    sig = inspect.signature(libsnow.render).parameters
    for k in ("tc", "tg", "radius", "radius_spread", "spp", "impostor_pixels", "resolution", "seed"):
        assert sig["flake_" + k].default == getattr(g, k), k
    assert sig["shutter"].default == g.shutter and sig["flake_impostor"].default == bool(g.impostor)
    for fn in (flake.render_scene_flakes, flake.render_fall_frames):
        sig = inspect.signature(fn).parameters
        for k in ("tc", "tg", "radius", "radius_spread", "shutter", "spp", "impostor_pixels", "resolution", "seed",
                  "threads"):
            assert sig[k].default == getattr(g, k), (fn.__name__, k)
        assert sig["impostor"].default == bool(g.impostor)
        assert sig["fov"].default == inspect.signature(libsnow.render).parameters["fov"].default


def test_render_with_flakes_is_the_grid_function(fallen):
    scene, _ = fallen
    bg = libsnow.render(scene, flakes=False, **SMALL)   # the snow cover alone
    img = libsnow.render(scene, flakes=True, **SMALL, **FLAKES)
    changed = (img != bg).any(axis=2)
    assert 10 < changed.sum() < changed.size // 2  # flakes, not a changed picture
    # The same C function from render_scene_flakes, with its own background or ours.
    same = flake.render_scene_flakes(scene, radius=0.012, resolution=11, **SMALL)
    assert np.array_equal(img, same)
    over, st = flake.render_scene_flakes(scene, background=bg, radius=0.012, resolution=11, stats=True, **SMALL)
    assert np.array_equal(img, over) and st["visible"] > 0
    # A habit change changes the picture; bigger flakes cover more.
    wet = libsnow.render(scene, flakes=True, flake_tg=1.0, **SMALL, **FLAKES)
    assert not np.array_equal(wet, img)
    big = libsnow.render(scene, flakes=True, **SMALL, flake_radius=0.03, flake_resolution=11)
    assert ((big != bg).any(axis=2)).sum() > changed.sum()


def test_render_flakes_errors(fallen):
    bare = libsnow.Scene.builtin("post", size=16)
    with pytest.raises(SnowStateError, match="/flakes/position"):
        libsnow.render(bare, flakes=True, **SMALL)
    with pytest.raises(SnowStateError, match="/flakes/position"):
        flake.render_scene_flakes(bare, **SMALL)
    with pytest.raises(ValueError, match="radiance"):
        libsnow.render(fallen[0], flakes=True, radiance=True, **SMALL)
    with pytest.raises(ValueError, match="tc"):
        libsnow.render(fallen[0], flakes=True, flake_tc=-500, **SMALL)
    with pytest.raises(ValueError, match="resolution"):
        libsnow.render(fallen[0], flakes=True, flake_resolution=10, **SMALL)


def test_render_fall_frames_move(fallen):
    scene = libsnow.Scene.builtin("post", size=32, snow_depth=1)
    history = len(scene.history)
    frames = flake.render_fall_frames(scene, frames=2, steps_per_frame=5, fall_params=dict(flakes=300, seed=4),
                                      radius=0.012, resolution=11, **SMALL)
    bg = libsnow.render(scene, flakes=False, **SMALL)   # the snow cover alone
    assert len(frames) == 2 and frames[0].shape == (60, 80, 3)
    assert (frames[0] != bg).any() and not np.array_equal(frames[0], frames[1])
    assert len(scene.history) == history  # the snowfall ran on a copy


def test_snowtool_render_draws_the_flakes(snowtool, tmp_path, fallen):
    scene, path = fallen
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    proc = snowtool("render", path, a, "--width", 80, "--height", 60, "--flake-radius", 0.012, check=0)
    assert "flakes:" in proc.stdout
    snowtool("render", path, b, "--width", 80, "--height", 60, "--no-flakes", check=0)
    with Image.open(a) as im:
        pa, comment = np.asarray(im.convert("RGB")), im.info.get("Comment", "")
    with Image.open(b) as im:
        pb = np.asarray(im.convert("RGB"))
    assert (pa != pb).any()
    assert "stage=flake" in comment and "flake_habit=dendrite" in comment and "radius=0.012" in comment
    # Exactly the pixels of Python's render(..., flakes=True) (same library call, any thread count).
    assert np.array_equal(pa, libsnow.render(libsnow.Scene.load(path), flakes=True, width=80, height=60,
                                             flake_radius=0.012))
    assert np.array_equal(pb, libsnow.render(libsnow.Scene.load(path), flakes=False, width=80, height=60))


@pytest.mark.parametrize("flag,value", [("--flake-tc", -200), ("--flake-tg", 101), ("--flake-radius", 0),
                                        ("--flake-radius", 2), ("--shutter", -1), ("--shutter", 11)])
def test_snowtool_render_bad_flake_flags(snowtool, tmp_path, fallen, flag, value):
    proc = snowtool("render", fallen[1], tmp_path / "x.png", flag, value, check=2)
    assert flag in proc.stderr and not (tmp_path / "x.png").exists()


def test_snowtool_fall_frames_use_the_renderer(snowtool, tmp_path):
    src = tmp_path / "in.h5"
    snowtool("scene", "post", "--size", 32, "--snow-depth", 1, "-o", src, check=0)
    frames = tmp_path / "frames"
    proc = snowtool("fall", src, tmp_path / "out.h5", "--flakes", 300, "--steps", 10, "--seed", 3, "--frames", frames,
                    "--frame-every", 5, "--flake-radius", 0.012, check=0)
    assert "ms per frame" in proc.stdout
    pngs = sorted(frames.glob("fall_*.png"))
    assert len(pngs) == 3
    with Image.open(pngs[-1]) as im:
        last = np.asarray(im.convert("RGB"))
    assert last.shape == (360, 480, 3)
    # The background is the snow-cover renderer's iso picture: flakes only change some pixels.
    bg = libsnow.render(libsnow.Scene.load(src), width=480, height=360)
    changed = (last != bg).any(axis=2)
    assert 20 < changed.sum() < changed.size // 4
    proc = snowtool("fall", src, tmp_path / "o2.h5", "--frames", frames, "--view", "sideways", check=2)
    assert "--view" in proc.stderr
    proc = snowtool("fall", src, tmp_path / "o3.h5", "--frames", frames, "--flake-radius", 5, check=2)
    assert "--flake-radius" in proc.stderr
