"""Tests for libsnow.preview, the numpy shaded-preview renderer.

The module is loaded straight from its file so these tests run without the
compiled libsnow package being importable.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

_PREVIEW_PATH = Path(__file__).resolve().parents[2] / "python" / "libsnow" / "preview.py"
_spec = importlib.util.spec_from_file_location("libsnow_preview", _PREVIEW_PATH)
preview = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(preview)

# Looking straight down from the south: north is up and east is right in the
# picture, which makes positions in the image easy to predict.
MAP_VIEW = dict(azimuth=180.0, elevation=90.0)


def brightness(pixels):
    return np.asarray(pixels, dtype=float).sum(axis=-1)


def ground_slab(nx=32, ny=32, nz=16, thickness=2):
    material = np.zeros((nz, ny, nx), dtype=np.uint8)
    material[:thickness] = preview.GROUND
    return material


def test_all_air_is_background():
    material = np.zeros((8, 10, 12), dtype=np.uint8)
    image = preview.shade(material, width=64, height=48)
    assert image.shape == (48, 64, 3)
    assert image.dtype == np.uint8
    np.testing.assert_array_equal(image, preview.background(64, 48))


def test_background_is_vertical_gradient():
    sky = preview.background(5, 40)
    # Every row is a single colour, and the sky gets paler toward the bottom.
    assert (sky == sky[:, :1]).all()
    assert brightness(sky[-1, 0]) > brightness(sky[0, 0])


def test_single_voxel_from_above_covers_centre_not_corners():
    material = np.zeros((9, 9, 9), dtype=np.uint8)
    material[4, 4, 4] = preview.OBJECT
    image = preview.shade(material, width=90, height=90, **MAP_VIEW)
    sky = preview.background(90, 90)
    assert (image[44:46, 44:46] != sky[44:46, 44:46]).any(axis=-1).all()
    for row, col in [(0, 0), (0, 89), (89, 0), (89, 89)]:
        np.testing.assert_array_equal(image[row, col], sky[row, col])
    # The voxel is 1/9 of the grid width, so it covers about 1/81 of the image.
    covered = (image != sky).any(axis=-1).mean()
    assert 0.5 / 81 < covered < 1.5 / 81


def test_map_view_orientation_east_right_north_up():
    material = np.zeros((4, 20, 20), dtype=np.uint8)
    material[0, 10, 17] = preview.OBJECT      # east of centre
    material[0, 17, 10] = preview.SNOW        # north of centre
    image = preview.shade(material, width=100, height=100, **MAP_VIEW)
    covered = (image != preview.background(100, 100)).any(axis=-1)
    rows, cols = np.nonzero(covered)
    east = cols > 60
    north = rows < 40
    assert east.any() and north.any()
    assert not (east & north).any()
    # The east voxel sits on the centre row, the north one on the centre column.
    assert np.all(np.abs(rows[east] - 50) < 6)
    assert np.all(np.abs(cols[north] - 50) < 6)


def test_z_is_up_in_side_view():
    material = np.zeros((20, 20, 20), dtype=np.uint8)
    material[18, 10, 10] = preview.OBJECT
    image = preview.shade(material, width=100, height=100, azimuth=180.0, elevation=0.0)
    rows, _ = np.nonzero((image != preview.background(100, 100)).any(axis=-1))
    assert rows.size > 0
    assert rows.max() < 20


def test_lambert_top_face_brighter_under_high_sun():
    material = ground_slab()
    overhead = preview.shade(material, width=64, height=64, sun_elevation=90.0, **MAP_VIEW)
    low_sun = preview.shade(material, width=64, height=64, sun_elevation=15.0, **MAP_VIEW)
    centre = (slice(24, 40), slice(24, 40))
    assert brightness(overhead[centre]).min() > brightness(low_sun[centre]).max()


def test_tall_block_shadows_ground_away_from_sun():
    material = ground_slab(nz=24)
    material[2:22, 14:18, 14:18] = preview.OBJECT
    # Sun in the east, low: the shadow falls across the ground to the west.
    kwargs = dict(width=128, height=128, sun_azimuth=90.0, sun_elevation=30.0, **MAP_VIEW)
    lit = preview.shade(material, **kwargs)
    west_of_block = lit[60:68, 30:50]
    east_of_block = lit[60:68, 78:98]
    assert brightness(west_of_block).max() < brightness(east_of_block).min()
    # Without shadows the two sides of the flat ground shade the same.
    flat = preview.shade(material, shadows=False, **kwargs)
    np.testing.assert_array_equal(flat[60:68, 30:50], flat[60:68, 78:98])


def test_faces_turned_from_sun_are_darker():
    material = np.zeros((16, 16, 16), dtype=np.uint8)
    material[4:12, 4:12, 4:12] = preview.OBJECT
    # Camera in the south-west sees the south and west faces; sun in the
    # south-east lights the south face only.
    image = preview.shade(material, width=120, height=120, azimuth=225.0, elevation=20.0,
                          sun_azimuth=135.0, sun_elevation=20.0)
    west_face = image[60:70, 40:50]    # left of centre: the west face
    south_face = image[60:70, 70:80]   # right of centre: the south face
    assert brightness(south_face).min() > brightness(west_face).max()


def _non_cubic_preview():
    material = np.zeros((5, 30, 70), dtype=np.uint8)
    material[:2] = preview.GROUND
    material[2, :, :35] = preview.SNOW
    return preview.shade(material, width=37, height=23)


def test_preview_output_format():
    image = _non_cubic_preview()
    assert image.shape == (23, 37, 3)
    assert image.dtype == np.uint8


def test_preview_of_a_non_cubic_grid_shows_it():
    image = _non_cubic_preview()
    assert (image != preview.background(37, 23)).any()


def test_zoom_enlarges_object():
    material = np.zeros((9, 9, 9), dtype=np.uint8)
    material[4, 4, 4] = preview.OBJECT
    sky = preview.background(90, 90)
    normal = (preview.shade(material, width=90, height=90, **MAP_VIEW) != sky).any(axis=-1).sum()
    zoomed = (preview.shade(material, width=90, height=90, zoom=2.0, **MAP_VIEW) != sky).any(axis=-1).sum()
    assert 3.0 * normal < zoomed < 5.0 * normal


def test_deterministic():
    rng = np.random.default_rng(7)
    material = (rng.random((24, 20, 28)) < 0.2).astype(np.uint8) * rng.integers(1, 4, (24, 20, 28)).astype(np.uint8)
    first = preview.shade(material, width=80, height=60)
    second = preview.shade(material.copy(), width=80, height=60)
    np.testing.assert_array_equal(first, second)


@pytest.mark.parametrize("material, message", [
    (np.zeros((4, 4), dtype=np.uint8), "3-D"),
    (np.zeros((4, 4, 4), dtype=np.int32), "uint8"),
    (np.full((4, 4, 4), 4, dtype=np.uint8), "codes"),
    (np.zeros((0, 4, 4), dtype=np.uint8), "empty"),
    ([[[0]]], "numpy array"),
])
def test_invalid_material_raises(material, message):
    with pytest.raises(ValueError, match=message):
        preview.shade(material, width=8, height=8)


@pytest.mark.parametrize("kwargs", [dict(width=0), dict(height=0), dict(width=2.5), dict(zoom=0.0)])
def test_invalid_size_raises(kwargs):
    with pytest.raises(ValueError):
        preview.shade(np.zeros((2, 2, 2), dtype=np.uint8), **kwargs)


def test_save_preview_writes_image(tmp_path):
    material = ground_slab(8, 8, 4, 1)
    path = tmp_path / "preview.png"
    preview.save_preview(material, path, width=40, height=30)
    with Image.open(path) as saved:
        assert saved.size == (40, 30)
        np.testing.assert_array_equal(np.asarray(saved.convert("RGB")),
                                      preview.shade(material, width=40, height=30))


def test_montage_layout_without_labels():
    images = [np.full((20, 30, 3), 10 * i, dtype=np.uint8) for i in range(5)]
    sheet = preview.montage(images, columns=3, pad=4)
    assert sheet.shape == (4 + 2 * (20 + 4), 4 + 3 * (30 + 4), 3)
    assert sheet.dtype == np.uint8
    np.testing.assert_array_equal(sheet[4:24, 4:34], images[0])
    np.testing.assert_array_equal(sheet[28:48, 38:68], images[4])
    # The sixth cell is empty and stays white.
    assert (sheet[28:48, 72:102] == 255).all()


def test_montage_labels_add_strip_with_text():
    images = [np.zeros((20, 30, 3), dtype=np.uint8) for _ in range(4)]
    sheet = preview.montage(images, columns=2, labels=["a", "b", "c", "d"], pad=2)
    strip = preview.LABEL_HEIGHT
    assert sheet.shape == (2 + 2 * (strip + 20 + 2), 2 + 2 * (30 + 2), 3)
    np.testing.assert_array_equal(sheet[2 + strip:2 + strip + 20, 2:32], images[0])
    assert (sheet[2:2 + strip, 2:32] < 255).any(), "label text should be drawn in the strip"


@pytest.mark.parametrize("images, kwargs", [
    ([], dict(columns=2)),
    ([np.zeros((4, 4, 3), np.uint8), np.zeros((5, 4, 3), np.uint8)], dict(columns=2)),
    ([np.zeros((4, 4), np.uint8)], dict(columns=1)),
    ([np.zeros((4, 4, 3), np.uint8)], dict(columns=0)),
    ([np.zeros((4, 4, 3), np.uint8)], dict(columns=1, labels=["a", "b"])),
])
def test_montage_invalid_raises(images, kwargs):
    with pytest.raises(ValueError):
        preview.montage(images, **kwargs)


def _first_hit_by_sampling(solid, origin, direction, t_start, t_stop, step=5e-4):
    """Reference first solid voxel along one ray, by dense point sampling."""
    ts = np.arange(t_start, t_stop, step)
    points = origin + ts[:, None] * direction
    cells = np.floor(points).astype(int)
    inside = np.all((cells >= 0) & (cells < np.array(solid.shape[::-1])), axis=1)
    cells = cells[inside]
    hits = solid[cells[:, 2], cells[:, 1], cells[:, 0]]
    return tuple(cells[np.argmax(hits)]) if hits.any() else None


def test_voxel_traversal_matches_dense_sampling():
    rng = np.random.default_rng(3)
    solid = rng.random((6, 7, 8)) < 0.15
    cells = np.full((8, 9, 10), preview._CELL_OUTSIDE, dtype=np.uint8)
    cells[1:-1, 1:-1, 1:-1] = solid
    direction = np.array([0.62, -0.35, 0.70])
    direction /= np.linalg.norm(direction)
    centre = np.array([4.0, 3.5, 3.0])
    # Rays start behind the box, spread over a plane facing the direction.
    offsets = rng.uniform(-4, 4, (300, 2))
    side = np.cross(direction, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, direction)
    origins = centre - 20 * direction + offsets[:, :1] * side + offsets[:, 1:] * up
    hit, t_hit, axis, voxel = preview._march(cells, direction, origins)
    agree = 0
    for ray in range(len(origins)):
        expected = _first_hit_by_sampling(solid, origins[ray], direction, 10.0, 30.0)
        got = tuple(voxel[ray]) if hit[ray] else None
        agree += expected == got
        if hit[ray]:
            # The hit point lies on the entered face of the hit voxel.
            point = origins[ray] + t_hit[ray] * direction
            face = voxel[ray][axis[ray]] + (0 if direction[axis[ray]] > 0 else 1)
            assert point[axis[ray]] == pytest.approx(face, abs=1e-9)
    # Dense sampling can miss a corner graze, so allow a stray mismatch.
    assert agree >= len(origins) - 2
    assert hit.sum() > 100
