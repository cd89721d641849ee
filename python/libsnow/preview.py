"""Shaded preview pictures of a voxel material grid.

This is the stand-in for a real renderer: an orthographic, flat-shaded view
of the grid computed with numpy only, good enough to check that a scene has
the shape, orientation and snow cover one expects.

Conventions (shared with the rest of libsnow):

* ``material`` is a ``uint8`` array indexed ``[z, y, x]`` (C order, x
  fastest). z is up, +x is east, +y is north. Voxel ``[k, j, i]`` occupies
  the unit cube ``[i, i+1] x [j, j+1] x [k, k+1]`` in world space.
* Codes: 0 air, 1 snow, 2 object (stone), 3 ground.
* Azimuths are compass bearings in degrees, clockwise from north (+y)
  toward east (+x); elevations are degrees above the horizon. The camera
  azimuth/elevation say where the camera stands as seen from the grid's
  centre; the sun azimuth/elevation give the direction toward the sun.

Only numpy and Pillow are used, so this module can be imported on its own.
"""

import math

import numpy as np
from PIL import Image, ImageDraw, ImageFont

AIR = 0
SNOW = 1
OBJECT = 2
GROUND = 3
MATERIAL_CODES = 4

# Linear-light albedos, indexed by material code (AIR is never shaded).
_ALBEDO = np.array([
    [0.0, 0.0, 0.0],      # AIR
    [0.86, 0.87, 0.89],   # SNOW: near-white; the blue cast in shade comes from the sky light
    [0.26, 0.255, 0.245],  # OBJECT: stone grey
    [0.085, 0.07, 0.058],  # GROUND: dark brown-grey
])

# Linear-light illuminants. The sky is bluish so surfaces the sun does not
# reach (shadows, faces turned away) read as cool rather than just darker.
_SUN_LIGHT = np.array([0.80, 0.77, 0.70])
_SKY_LIGHT = np.array([0.33, 0.38, 0.48])

# How much the ambient-occlusion term can darken a fully enclosed corner.
_AO_STRENGTH = 0.55

# Background sky gradient, already in display (sRGB) values, top to bottom.
_SKY_TOP = np.array([150.0, 184.0, 222.0])
_SKY_BOTTOM = np.array([226.0, 233.0, 240.0])

# Fraction of empty border kept around the grid's projected bounding box.
_FIT_MARGIN = 0.04

# Shadow rays start this far off the lit face so they do not re-hit it.
_SHADOW_OFFSET = 1e-4

# Cell codes of the padded occupancy grid the ray marcher walks.
_CELL_EMPTY = 0
_CELL_SOLID = 1
_CELL_OUTSIDE = 2

# Height in pixels of the text strip above each montage tile with labels.
LABEL_HEIGHT = 16


def _compass_vector(azimuth_deg, elevation_deg):
    """Unit (x, y, z) vector for a compass bearing and elevation.

    Components below 1e-12 are snapped to zero: an elevation of exactly 90
    degrees should give a ray that is exactly parallel to the z axis, not
    one that drifts by 1e-17 and makes the traversal see huge tMax values.
    """
    az = math.radians(azimuth_deg)
    el = math.radians(elevation_deg)
    v = np.array([math.sin(az) * math.cos(el),
                  math.cos(az) * math.cos(el),
                  math.sin(el)])
    v[np.abs(v) < 1e-12] = 0.0
    return v


def background(width, height):
    """The pale sky gradient used where a ray hits nothing, (height, width, 3) uint8."""
    rows = (np.arange(height) + 0.5) / height
    colours = _SKY_TOP + (_SKY_BOTTOM - _SKY_TOP) * rows[:, None]
    line = np.round(colours).astype(np.uint8)
    return np.ascontiguousarray(np.broadcast_to(line[:, None, :], (height, width, 3)))


def _validate(material, width, height):
    if not isinstance(material, np.ndarray):
        raise ValueError(f"material must be a numpy array, got {type(material).__name__}")
    if material.ndim != 3:
        raise ValueError(f"material must be 3-D [z, y, x], got {material.ndim}-D shape {material.shape}")
    if material.dtype != np.uint8:
        raise ValueError(f"material must have dtype uint8, got {material.dtype}")
    if min(material.shape) < 1:
        raise ValueError(f"material must not have an empty axis, got shape {material.shape}")
    top = int(material.max())
    if top >= MATERIAL_CODES:
        raise ValueError(f"material codes must be < {MATERIAL_CODES} (air/snow/object/ground), found {top}")
    if int(width) != width or int(height) != height or width < 1 or height < 1:
        raise ValueError(f"width and height must be integers >= 1, got {width}x{height}")


def _march(cells, direction, origins):
    """Amanatides-Woo traversal of many parallel rays through ``cells``.

    ``cells`` is a ``[z, y, x]`` grid of ``_CELL_*`` codes whose outermost
    layer is ``_CELL_OUTSIDE``; the interior spans ``[0, n)`` per axis in
    the coordinates of ``origins`` (shape (N, 3), x/y/z). All rays share one
    ``direction``, so step and tDelta are per-axis scalars and only tMax and
    the current cell are per ray. The outside layer lets a ray notice it has
    left the box from a single lookup, with no separate bounds test.

    Returns ``(hit, t_hit, axis, voxel)``: whether each ray met a solid cell,
    the ray parameter where it entered that cell, the axis (0 x, 1 y, 2 z)
    of the face it entered through, and the cell's interior (x, y, z) index.
    ``axis`` and ``t_hit`` are exact only for rays that start outside the
    box, which is the only case where a face normal is needed.
    """
    count = origins.shape[0]
    size = np.array(cells.shape[::-1]) - 2            # interior (nx, ny, nz)
    strides = np.array([1, cells.shape[2], cells.shape[1] * cells.shape[2]])
    moving = direction != 0.0
    inverse = np.zeros(3)
    inverse[moving] = 1.0 / direction[moving]

    # Clip every ray to the box with the slab test.
    near = np.empty((count, 3))
    far = np.empty((count, 3))
    for k in range(3):
        if moving[k]:
            t_low = -origins[:, k] * inverse[k]
            t_high = (size[k] - origins[:, k]) * inverse[k]
            near[:, k] = np.minimum(t_low, t_high)
            far[:, k] = np.maximum(t_low, t_high)
        else:
            inside = (origins[:, k] >= 0.0) & (origins[:, k] < size[k])
            near[:, k] = np.where(inside, -np.inf, np.inf)
            far[:, k] = np.where(inside, np.inf, -np.inf)
    entry_axis = np.argmax(near, axis=1)
    t_near = near[np.arange(count), entry_axis]
    t_enter = np.maximum(t_near, 0.0)
    t_exit = far.min(axis=1)

    ids = np.flatnonzero(t_enter < t_exit)
    origin = origins[ids]
    start = origin + direction * t_enter[ids, None]
    cell = np.clip(np.floor(start).astype(np.int64), 0, size - 1)
    # The entry point lies on a box face; rounding could put it one cell
    # outside on the entry axis, so set that index from the step direction.
    from_outside = t_near[ids] > 0.0
    for k in range(3):
        entering = from_outside & (entry_axis[ids] == k)
        cell[entering, k] = 0 if direction[k] > 0 else size[k] - 1

    step = np.sign(direction).astype(np.int64)
    t_delta = np.where(moving, np.abs(inverse), np.inf)
    t_max = []
    for k in range(3):
        if moving[k]:
            boundary = cell[:, k] + (1 if step[k] > 0 else 0)
            t_max.append((boundary - origin[:, k]) * inverse[k])
        else:
            t_max.append(np.full(ids.size, np.inf))
    tx, ty, tz = t_max
    flat = (cell + 1) @ strides
    flat_step = step * strides
    cells_flat = cells.ravel()

    hit = np.zeros(count, dtype=bool)
    hit_flat = np.zeros(count, dtype=np.int64)
    hit_t_max = np.zeros((count, 3))
    while ids.size:
        code = cells_flat[flat]
        solid = code == _CELL_SOLID
        if solid.any():
            done = ids[solid]
            hit[done] = True
            hit_flat[done] = flat[solid]
            hit_t_max[done] = np.stack([tx[solid], ty[solid], tz[solid]], axis=1)
        going = code == _CELL_EMPTY
        if not going.all():
            ids, flat, tx, ty, tz = ids[going], flat[going], tx[going], ty[going], tz[going]
        # Step every ray across whichever cell boundary it reaches first.
        step_x = (tx <= ty) & (tx <= tz)
        step_y = ~step_x & (ty <= tz)
        step_z = ~(step_x | step_y)
        flat += np.where(step_x, flat_step[0], np.where(step_y, flat_step[1], flat_step[2]))
        np.add(tx, t_delta[0], out=tx, where=step_x)
        np.add(ty, t_delta[1], out=ty, where=step_y)
        np.add(tz, t_delta[2], out=tz, where=step_z)

    # tMax - tDelta is when each axis last crossed a boundary; the latest of
    # those crossings is where the ray entered its final cell, and its axis
    # names the face. For the first cell this is the box-entry slab itself.
    with np.errstate(invalid="ignore"):
        crossed = hit_t_max - t_delta
    crossed[:, ~moving] = -np.inf
    axis = np.argmax(crossed, axis=1)
    t_hit = np.maximum(crossed[np.arange(count), axis], t_enter)
    voxel = np.stack(np.unravel_index(hit_flat, cells.shape)[::-1], axis=1) - 1
    return hit, t_hit, axis, voxel


def _view_frame(shape_zyx, azimuth, elevation, width, height, zoom=1.0):
    """The orthographic camera fitted to the grid box: centre, view direction,
    screen right and up (world x/y/z, voxel units) and world units per pixel."""
    extent = np.array(shape_zyx[::-1], dtype=float)
    centre = extent / 2.0
    view = -_compass_vector(azimuth, elevation)
    az = math.radians(azimuth)
    # Screen "right" is horizontal and perpendicular to the bearing; unlike
    # view x up it stays defined when looking straight down.
    right = np.array([-math.cos(az), math.sin(az), 0.0])
    right[np.abs(right) < 1e-12] = 0.0
    up = np.cross(right, view)

    corners = np.array([[cx, cy, cz] for cx in (0, 1) for cy in (0, 1) for cz in (0, 1)]) * extent
    offsets = corners - centre
    span_right = np.ptp(offsets @ right)
    span_up = np.ptp(offsets @ up)
    units_per_pixel = max(span_right / width, span_up / height) * (1.0 + 2 * _FIT_MARGIN) / zoom
    return centre, view, right, up, units_per_pixel


def _camera(shape_zyx, azimuth, elevation, width, height, zoom):
    """Per-pixel ray origins (world x/y/z) and the shared view direction."""
    centre, view, right, up, units_per_pixel = _view_frame(shape_zyx, azimuth, elevation, width, height, zoom)
    extent = np.array(shape_zyx[::-1], dtype=float)

    across = ((np.arange(width) + 0.5) - width / 2.0) * units_per_pixel
    down = (height / 2.0 - (np.arange(height) + 0.5)) * units_per_pixel
    # Start every ray well behind the box; the marcher clips it anyway.
    back_off = float(np.linalg.norm(extent)) + 1.0
    origins = (centre - back_off * view
               + across[None, :, None] * right
               + down[:, None, None] * up)
    return origins.reshape(-1, 3), view


def _ambient_occlusion(solid_padded, voxel, axis, normal_sign, face_point):
    """Smooth per-pixel occlusion in [0, 1] (1 = open) for each hit face.

    Looks at the eight cells around the air cell in front of the face, in
    the face's plane, computes the classic vertex occlusion at the face's
    four corners and interpolates it bilinearly at the hit point, so creases
    darken gradually instead of one whole voxel face at a time.
    """
    count = voxel.shape[0]
    rows = np.arange(count)
    front = voxel.copy()
    front[rows, axis] += normal_sign
    front += 1                                        # into padded coordinates
    tangent_u = (axis + 1) % 3
    tangent_v = (axis + 2) % 3
    frac_u = face_point[rows, tangent_u] - voxel[rows, tangent_u]
    frac_v = face_point[rows, tangent_v] - voxel[rows, tangent_v]
    frac_u = np.clip(frac_u, 0.0, 1.0)
    frac_v = np.clip(frac_v, 0.0, 1.0)

    def solid_at(du, dv):
        cell = front.copy()
        cell[rows, tangent_u] += du
        cell[rows, tangent_v] += dv
        return solid_padded[cell[:, 2], cell[:, 1], cell[:, 0]].astype(float)

    occlusion = np.zeros(count)
    for su in (-1, 1):
        weight_u = frac_u if su > 0 else 1.0 - frac_u
        side_u = solid_at(su, 0)
        for sv in (-1, 1):
            weight_v = frac_v if sv > 0 else 1.0 - frac_v
            side_v = solid_at(0, sv)
            corner = solid_at(su, sv)
            # Two solid sides hide the corner cell completely.
            blocked = np.where((side_u > 0) & (side_v > 0), 3.0, side_u + side_v + corner)
            occlusion += weight_u * weight_v * blocked / 3.0
    return 1.0 - _AO_STRENGTH * occlusion


def shade(material, *, width=640, height=480, azimuth=225.0, elevation=35.0,
          sun_azimuth=135.0, sun_elevation=50.0, shadows=True, zoom=1.0):
    """Render ``material`` as a flat-shaded orthographic picture.

    Returns a ``(height, width, 3)`` uint8 RGB image. The view is centred on
    the grid and scaled so the whole grid box fits (times ``zoom``). Shading
    is Lambert sunlight plus a bluish sky ambient with ambient occlusion;
    with ``shadows`` a second ray toward the sun decides whether a face
    point gets sunlight at all. The result is deterministic.
    """
    _validate(material, width, height)
    if zoom <= 0:
        raise ValueError(f"zoom must be > 0, got {zoom}")
    width, height = int(width), int(height)
    image = background(width, height)
    solid = material != AIR
    if not solid.any():
        return image

    # March only through the box that holds solid voxels: a ray that misses
    # it cannot hit anything, and it skips the empty sky above a scene.
    lows, highs = [], []
    for axis_zyx in range(3):
        other = tuple(a for a in range(3) if a != axis_zyx)
        occupied = np.flatnonzero(solid.any(axis=other))
        lows.append(occupied[0])
        highs.append(occupied[-1] + 1)
    cells = np.full(tuple(h - l + 2 for l, h in zip(lows, highs)), _CELL_OUTSIDE, dtype=np.uint8)
    cells[1:-1, 1:-1, 1:-1] = solid[lows[0]:highs[0], lows[1]:highs[1], lows[2]:highs[2]]
    box_low = np.array(lows[::-1], dtype=float)       # x, y, z
    box_low_index = np.array(lows[::-1])

    origins, view = _camera(material.shape, azimuth, elevation, width, height, zoom)
    local_origins = origins - box_low
    hit, t_hit, axis, voxel = _march(cells, view, local_origins)
    pixels = np.flatnonzero(hit)
    if pixels.size == 0:
        return image
    axis = axis[pixels]
    local_point = local_origins[pixels] + view * t_hit[pixels, None]
    voxel = voxel[pixels] + box_low_index
    world_point = local_point + box_low
    rows = np.arange(pixels.size)
    # The face entered is perpendicular to ``axis`` and faces the camera.
    normal_sign = -np.sign(view)[axis].astype(np.int64)
    normal = np.zeros((pixels.size, 3))
    normal[rows, axis] = normal_sign

    toward_sun = _compass_vector(sun_azimuth, sun_elevation)
    sun_cosine = np.maximum(normal @ toward_sun, 0.0)
    if shadows:
        facing = np.flatnonzero(sun_cosine > 0.0)
        shadow_origins = local_point[facing] + normal[facing] * _SHADOW_OFFSET
        blocked = _march(cells, toward_sun, shadow_origins)[0]
        sun_cosine[facing[blocked]] = 0.0

    solid_padded = np.pad(solid, 1)
    openness = _ambient_occlusion(solid_padded, voxel, axis, normal_sign, world_point)
    # Upward faces see the whole sky, vertical ones half of it.
    sky_view = 0.5 + 0.5 * normal[:, 2]
    codes = material[voxel[:, 2], voxel[:, 1], voxel[:, 0]]
    light = (sun_cosine[:, None] * _SUN_LIGHT
             + (sky_view * openness)[:, None] * _SKY_LIGHT)
    linear = _ALBEDO[codes] * light
    display = np.round(255.0 * np.clip(linear, 0.0, 1.0) ** (1.0 / 2.2)).astype(np.uint8)
    image.reshape(-1, 3)[pixels] = display
    return image


def save_preview(material, path, **kwargs):
    """Render ``material`` with :func:`shade` and write it to ``path`` (format from the suffix)."""
    Image.fromarray(shade(material, **kwargs)).save(path)


def montage(images, columns, labels=None, pad=4):
    """Lay equal-size ``(h, w, 3)`` uint8 images out in a grid, row by row.

    With ``labels`` (one string per image) each tile gets a strip of
    ``LABEL_HEIGHT`` pixels above it with the label in Pillow's default
    font. The sheet is ``pad + rows * (strip + h + pad)`` pixels tall and
    ``pad + columns * (w + pad)`` wide, on a white background; unused
    cells of the last row stay white.
    """
    images = [np.asarray(im) for im in images]
    if not images:
        raise ValueError("montage needs at least one image")
    first = images[0]
    if first.ndim != 3 or first.shape[2] != 3 or first.dtype != np.uint8:
        raise ValueError(f"montage images must be (h, w, 3) uint8, got {first.shape} {first.dtype}")
    for index, im in enumerate(images):
        if im.shape != first.shape or im.dtype != first.dtype:
            raise ValueError(f"image {index} has shape {im.shape} {im.dtype}, expected {first.shape} uint8")
    if int(columns) != columns or columns < 1:
        raise ValueError(f"columns must be an integer >= 1, got {columns}")
    if pad < 0:
        raise ValueError(f"pad must be >= 0, got {pad}")
    if labels is not None and len(labels) != len(images):
        raise ValueError(f"got {len(labels)} labels for {len(images)} images")

    columns = int(columns)
    tile_h, tile_w = first.shape[:2]
    strip = LABEL_HEIGHT if labels is not None else 0
    rows = -(-len(images) // columns)
    sheet = np.full((pad + rows * (strip + tile_h + pad), pad + columns * (tile_w + pad), 3),
                    255, dtype=np.uint8)
    font = ImageFont.load_default()
    for index, im in enumerate(images):
        row, col = divmod(index, columns)
        top = pad + row * (strip + tile_h + pad)
        left = pad + col * (tile_w + pad)
        sheet[top + strip:top + strip + tile_h, left:left + tile_w] = im
        if labels is not None:
            # Drawing into a tile-wide strip clips long labels at the tile
            # edge instead of letting them run over the neighbouring label.
            strip_image = Image.new("RGB", (tile_w, strip), (255, 255, 255))
            ImageDraw.Draw(strip_image).text((2, 2), str(labels[index]), fill=(40, 40, 40), font=font)
            sheet[top:top + strip, left:left + tile_w] = np.asarray(strip_image)
    return sheet


def main(argv=None):
    """python -m libsnow.preview IN.h5 OUT.png [--width W --height H --azimuth A --elevation E]"""
    import argparse

    from .scene import Scene

    parser = argparse.ArgumentParser(prog="python -m libsnow.preview",
                                     description="Writes a shaded view of a scene file's voxels.")
    parser.add_argument("scene", help="libsnow scene file (.h5)")
    parser.add_argument("output", help="picture to write (.png)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--azimuth", type=float, default=225.0)
    parser.add_argument("--elevation", type=float, default=35.0)
    args = parser.parse_args(argv)
    try:
        scene = Scene.load(args.scene)
        save_preview(scene.material, args.output, width=args.width, height=args.height,
                     azimuth=args.azimuth, elevation=args.elevation)
    except (ValueError, OSError) as err:
        parser.exit(3, f"libsnow.preview: {err}\n")


if __name__ == "__main__":
    main()
