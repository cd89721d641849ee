"""Shape measures of snow on the `post` scene (SPEC section 4, issue 4):
cap width / post width, overhang voxels, cap fill fraction, snow on the top
vs. on the ground. Used by figures.py, onset.py and tests/python/test_accumulate.py."""
import numpy as np

AIR, SNOW, OBJECT, GROUND = 0, 1, 2, 3

# A crown: at least this many overhanging voxels, half a ring of one voxel
# around the 30-voxel top of the 100^3 post (docs/accumulate.md).
CROWN_OVERHANG = 62


def thesis_crown(tg, tc):
    """What thesis Fig. 6 shows in a cell: a crown for Tg = 5 at every Tc and
    for Tg = 0 at Tc >= -15; none at Tg = 0, Tc = -20 or on colder ground."""
    return tg >= 5 or (tg == 0 and tc >= -15)


def post_shape(material):
    """(x0, x1, y0, y1, z_top) of the OBJECT voxels: the post's footprint and top."""
    z, y, x = np.nonzero(material == OBJECT)
    return x.min(), x.max() + 1, y.min(), y.max() + 1, z.max()


def on_ground(m):
    """Snow whose column of snow below it ends on GROUND (the heap at the foot)."""
    base = np.zeros(m.shape, np.uint8)    # what the run of snow under each voxel rests on
    base[0] = m[0]
    for z in range(1, m.shape[0]):
        base[z] = np.where(m[z - 1] == SNOW, base[z - 1], m[z - 1])
    return (m == SNOW) & (base == GROUND)


def ridges_near_post(material, reach=8, step=3):
    """One-voxel ridges on the ground snow within `reach` columns of the post:
    columns whose heap stands `step` or more above both neighbours along x or
    along y (each direction counted)."""
    m = np.asarray(material)
    ground = on_ground(m) | (m == GROUND)
    z_index = np.arange(m.shape[0])[:, None, None]
    h = np.where(ground, z_index, 0).max(axis=0).astype(int)
    post = (m == OBJECT).any(axis=0)
    ys, xs = np.nonzero(post)
    near = np.zeros_like(post)
    near[max(ys.min() - reach, 1):ys.max() + reach + 1, max(xs.min() - reach, 1):xs.max() + reach + 1] = True
    near[-1, :] = near[:, -1] = False
    near &= ~post
    count = 0
    for axis in (0, 1):
        lo, hi = np.roll(h, 1, axis), np.roll(h, -1, axis)
        beside_post = np.roll(post, 1, axis) | np.roll(post, -1, axis)
        count += int((near & ~beside_post & (h - lo >= step) & (h - hi >= step)).sum())
    return count


def measures(material):
    """Dict of shape measures of the snow above and around the post."""
    m = np.asarray(material)
    x0, x1, y0, y1, ztop = post_shape(m)
    snow = m == SNOW
    # The cap: snow above the post's mid-height (a wet crown droops below the
    # top) that does not stand on the ground: after 150 000 particles or so
    # the heap at the foot rises past mid-height, and it is no part of the cap.
    zmid = (ztop + int(np.nonzero((m == OBJECT).any(axis=(1, 2)))[0].min())) // 2
    cap = snow & ~on_ground(m)
    cap[:zmid + 1] = False
    above_top = snow.copy()
    above_top[:ztop + 1] = False
    width = x1 - x0
    # Cap width: widest extent along x of the cap over the post's middle rows.
    mid = slice((y0 + y1) // 2 - 1, (y0 + y1) // 2 + 2)
    xs = np.nonzero(cap[:, mid, :].any(axis=(0, 1)))[0]
    cap_width = (xs.max() - xs.min() + 1) if xs.size else 0
    below_air = np.zeros_like(cap)
    below_air[1:] = m[:-1] == AIR
    overhang = int((cap & below_air).sum())          # hanging snow (air directly below)
    # Fill fraction: snow between the lowest and highest cap voxel of each column.
    cols = cap.any(axis=0)
    nz = m.shape[0]
    z_index = np.arange(nz)[:, None, None]
    lo = np.where(cap, z_index, nz).min(axis=0)
    hi = np.where(cap, z_index, -1).max(axis=0)
    span = (hi - lo + 1)[cols]
    filled = cap.sum(axis=0)[cols]
    fill = float(filled.sum() / span.sum()) if span.size else float("nan")
    col_fill = filled / span if span.size else np.array([])
    top_snow = int(above_top.sum())
    ground_snow = int(snow.sum()) - top_snow
    height = int(hi[cols].max() - ztop) if span.size else 0
    foot = np.zeros(m.shape[1:], bool)
    foot[y0:y1, x0:x1] = True
    return {
        "cap_width_ratio": cap_width / width,
        "overhang": overhang,
        "fill": fill,
        "fill_columns_ok": float((col_fill >= 0.85).mean()) if col_fill.size else float("nan"),
        "top_snow": top_snow,
        "ground_snow": ground_snow,
        "cap_height": height,
    }
