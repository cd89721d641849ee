"""libsnow.render and `snowtool render`: defaults shared with C, shapes,
the picture itself (bright snow, darker stone, sky where nothing is), the
same pixels from Python and from snowtool, sequences, and clear errors."""
import inspect

import numpy as np
import pytest
from PIL import Image

import libsnow
from libsnow._ffi import lib

SMALL = dict(width=64, height=48)


@pytest.fixture(scope="module")
def lantern():
    return libsnow.Scene.builtin("lantern", size=32, snow_depth=2)


def test_python_defaults_are_the_c_defaults():
    d = lib.snow_render_def_default()
    params = inspect.signature(libsnow.render).parameters
    assert params["width"].default == d.camera.width
    assert params["height"].default == d.camera.height
    assert params["fov"].default == d.camera.fov
    for name in ("sky_directions", "optical_depth", "albedo", "g", "octaves", "octave_extinction",
                 "octave_contribution", "octave_g", "bulk_amplitude", "bulk_period", "grain_amplitude",
                 "grain_period", "smoothing", "exposure", "empty_space_skipping", "seed", "threads"):
        assert params[name].default == getattr(d, name), name
    for name in ("sun_color", "sky_color", "object_albedo", "ground_albedo"):
        assert tuple(params[name].default) == tuple(getattr(d, name)), name


def test_render_returns_an_rgb_array(lantern):
    rgb = libsnow.render(lantern, **SMALL)
    assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8
    image = libsnow.render_image(lantern, **SMALL)
    assert isinstance(image, Image.Image) and image.size == (64, 48) and image.mode == "RGB"
    np.testing.assert_array_equal(np.asarray(image), rgb)


def test_lit_snow_is_near_white(lantern):
    rgb = libsnow.render(lantern, width=160, height=120, view="front").astype(int)
    assert np.percentile(rgb.sum(axis=2), 99) > 3 * 200


def test_lit_snow_is_never_clipped(lantern):
    rgb = libsnow.render(lantern, width=160, height=120, view="front").astype(int)
    assert (rgb == 255).all(axis=2).sum() == 0


def test_the_sunlit_side_of_the_roof_is_brighter_than_the_shaded(lantern):
    # From the top (north up, east right) the sun-facing south-east of the
    # snowy roof is near white, its shaded north-west clearly darker.
    top = libsnow.render(lantern, width=64, height=64, view="top").astype(int).sum(axis=2)
    assert top[36:42, 36:42].mean() > 3 * 200
    assert top[24:28, 24:28].mean() < top[36:42, 36:42].mean() - 3 * 40


def test_bare_stone_is_far_darker_than_snow():
    # Bare stone (no snow layer) is grey, far darker than snow.
    bare = libsnow.Scene.builtin("post", size=32)
    stone = libsnow.render(bare, width=64, height=64, view="top").astype(int)
    assert stone[28:36, 28:36].sum(axis=2).mean() < 3 * 170


def test_empty_scene_is_sky_only():
    empty = libsnow.Scene.from_arrays(np.zeros((16, 16, 16), np.uint8))
    rgb = libsnow.render(empty, **SMALL, camera=(0.16, -1.0, 0.2), look_at=(0.16, 0.16, 0.16))
    # Each row of sky is one colour along the horizontal (the sky depends on
    # elevation only), and it is bluish.
    assert (np.abs(rgb.astype(int) - rgb[:, 32:33].astype(int)) <= 2).all()
    assert (rgb[..., 2] > rgb[..., 0]).all()


def test_radiance_is_a_finite_non_negative_float_image(lantern):
    rad = libsnow.render(lantern, **SMALL, radiance=True)
    assert rad.shape == (48, 64, 3) and rad.dtype == np.float32
    assert np.isfinite(rad).all() and (rad >= 0).all()


def test_final_quality_differs_from_draft(lantern):
    draft = libsnow.render(lantern, **SMALL, quality="draft")
    final = libsnow.render(lantern, **SMALL, quality="final")
    assert not np.array_equal(draft, final)


def test_final_quality_is_8_samples_at_quarter_voxel_steps(lantern):
    final = libsnow.render(lantern, **SMALL, quality="final")
    np.testing.assert_array_equal(final, libsnow.render(lantern, **SMALL, spp=8, step=0.25))


def test_montage_of_renders(lantern):
    other = lantern.copy()
    sheet = libsnow.render_montage([lantern, other], 2, labels=["a", "b"], **SMALL)
    assert sheet.dtype == np.uint8 and sheet.shape[1] == 4 + 2 * (64 + 4)
    # Same scene, same camera: the two tiles are identical.
    strip = 16
    tile_a = sheet[4 + strip:4 + strip + 48, 4:68]
    tile_b = sheet[4 + strip:4 + strip + 48, 72:136]
    np.testing.assert_array_equal(tile_a, tile_b)


def test_melt_history_sets_the_default_sun(lantern):
    from libsnow._ffi import ffi

    scene = lantern.copy()
    before = libsnow.render(scene, **SMALL)
    np.testing.assert_array_equal(before, libsnow.render(scene, **SMALL, sun=(130.0, 30.0)))
    entry = ffi.new("snow_history_entry **")
    assert lib.snow_grid_history_append(scene._ptr, b"melt", entry) == 0
    lib.snow_history_set_double(entry[0], b"sun_azimuth", 200.0)
    lib.snow_history_set_double(entry[0], b"sun_elevation", 15.0)
    after = libsnow.render(scene, **SMALL)
    assert not np.array_equal(before, after)
    np.testing.assert_array_equal(after, libsnow.render(scene, **SMALL, sun=(200.0, 15.0)))


def test_errors_name_the_problem(lantern):
    with pytest.raises(libsnow.SnowValueError, match="inside an OBJECT voxel"):
        libsnow.render(lantern, **SMALL, camera=(0.32, 0.32, 0.16))
    with pytest.raises(libsnow.SnowValueError, match="width = 0 pixels"):
        libsnow.render(lantern, width=0, height=10)
    with pytest.raises(libsnow.SnowValueError, match="albedo"):
        libsnow.render(lantern, **SMALL, albedo=2.0)
    with pytest.raises(libsnow.SnowValueError, match="view 'side'"):
        libsnow.render(lantern, **SMALL, view="side")
    with pytest.raises(ValueError):
        libsnow.render(lantern, **SMALL, quality="best")


def test_snowtool_writes_the_same_pixels_as_python(snowtool, tmp_path, lantern):
    scene_path = tmp_path / "l.h5"
    lantern.save(scene_path)
    out = tmp_path / "l.png"
    proc = snowtool("render", scene_path, out, "--width", 64, "--height", 48, "--view", "front", check=0)
    assert "64 x 48" in proc.stdout
    with Image.open(out) as png:
        assert png.mode == "RGB" and png.size == (64, 48)
        assert "sun_azimuth=130" in png.info["Comment"] and "source=" in png.info["Comment"]
        pixels = np.asarray(png)
    np.testing.assert_array_equal(pixels, libsnow.render(lantern, **SMALL, view="front"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.h5", "l.png"]   # no temporaries


def test_snowtool_sequence_numbers_the_frames(snowtool, tmp_path, lantern):
    frames, out = tmp_path / "frames", tmp_path / "out"
    frames.mkdir()
    out.mkdir()
    for i in range(3):
        s = lantern.copy()
        s.material[-1 - i] = libsnow.AIR
        s.save(frames / f"step_{i:03d}.h5")
    (frames / "notes.txt").write_text("not a frame")
    snowtool("render", "--sequence", frames, out, "--width", 32, "--height", 24, "--quiet", check=0)
    assert sorted(p.name for p in out.iterdir()) == ["frame_0000.png", "frame_0001.png", "frame_0002.png"]
    empty = tmp_path / "empty"
    empty.mkdir()
    proc = snowtool("render", "--sequence", empty, out, check=3)
    assert "no .h5 files" in proc.stderr


def test_snowtool_errors(snowtool, tmp_path, lantern):
    scene_path = tmp_path / "l.h5"
    lantern.save(scene_path)
    cases = [
        (["--camera", "0.32,0.32,0.16"], 2, "inside an OBJECT voxel"),
        (["--width", "0"], 2, "outside the allowed range 1..16384"),
        (["--sun", "10"], 2, "azimuth,elevation"),
        (["--quality", "best"], 2, "draft, final"),
        (["--view", "side"], 2, "front, iso, top"),
        (["--look-at", "1,2"], 2, "three finite numbers"),
    ]
    for flags, code, text in cases:
        proc = snowtool("render", scene_path, tmp_path / "x.png", *flags, check=code)
        assert text in proc.stderr, (flags, proc.stderr)
        assert "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()
    proc = snowtool("render", tmp_path / "missing.h5", tmp_path / "x.png", check=3)
    proc = snowtool("render", scene_path, tmp_path / "no_dir" / "x.png", check=2)
    assert "does not exist" in proc.stderr
    proc = snowtool("render", scene_path, check=2)
    assert "needs IN.h5 and OUT.png" in proc.stderr
