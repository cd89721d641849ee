"""Falling-flake rendering (SPEC section 6): anisotropic texels of snow
crystals, drawn by the thousands over a picture.

    import libsnow
    from libsnow.flake import Texel, render_flakes, render_scene_flakes
    dendrite = Texel("dendrite")                       # registered, then compressed
    rgb = render_flakes(positions, camera=(0, -2, 1), look_at=(0, 0, 0.5),
                        texels={"dendrite": dendrite})
    rgb = render_scene_flakes(scene)                   # /flakes of a snowfall over the snow cover
                                                       # (snow_flake_render_grid, as snowtool render)

Every keyword default is read from the C default functions, so Python and C
cannot disagree. Keywords are the fields of the C defs, from their
parameter tables (include/snow/flake.h, snow_flake_*_param): Texel takes
``snow_flake_model_def`` and ``snow_flake_texel_def``'s, render_flakes
``snow_flake_render_def``'s (radius as radius_default, the sun as sun=),
render_scene_flakes and render_fall_frames ``snow_flake_grid_def``'s.
Positions are metres in the scene frame, angles degrees.
"""
import inspect

import numpy as np

from . import _params
from ._errors import SnowValueError, check
from ._ffi import ffi, lib
from .scene import holds_scene

_M = lib.snow_flake_model_def_default()
_T = lib.snow_flake_texel_def_default()
_R = lib.snow_flake_render_def_default()
_G = lib.snow_flake_grid_def_default()
_V = lib.snow_render_def_default()  # libsnow.render's camera defaults

for _stage in ("flake_model", "flake_texel", "flake_render", "flake_grid"):
    __doc__ += f"\n{_stage} parameters (snow_{_stage}_def):\n" + _params.doc(_stage) + "\n"

TYPES = {ffi.string(lib.snow_flake_type_name(i)).decode(): i for i in range(lib.SNOW_FLAKE_TYPE_COUNT)}

MODEL_PARAMETERS = _params.names("flake_model")
TEXEL_PARAMETERS = _params.names("flake_texel")
# render_flakes: the flake renderer's rows but radius (radius_default there:
# `radius` is the per-flake array) and the sun (sun=(azimuth, elevation)).
RENDER_PARAMETERS = tuple(n for n in _params.names("flake_render")
                          if n not in ("radius", "sun_azimuth", "sun_elevation"))


def _type_index(kind):
    if isinstance(kind, str):
        if kind not in TYPES:
            raise SnowValueError(f"flake type '{kind}' is not one of {', '.join(TYPES)}")
        return TYPES[kind]
    return int(kind)


def model_for_temperature(tc, tg):
    """The Nakaya-diagram habit for cloud temperature `tc` and ground air
    temperature `tg` (degrees C): a dict of the model fields, type by name."""
    d = ffi.new("snow_flake_model_def *", lib.snow_flake_model_def_default())
    check(lib.snow_flake_model_for_temperature(tc, tg, d))
    return _params.values("flake_model", d)


class Texel:
    """The anisotropic texel of one flake type (density and shade spheres per
    voxel). `compressed=True` keeps the improved type (hemisphere, hexagonal
    wedge, sparse bricks, 8 bits) and frees the full registration."""

    def __init__(self, type="dendrite", *, compressed=True, **params):
        m = ffi.new("snow_flake_model_def *", lib.snow_flake_model_def_default())
        t = ffi.new("snow_flake_texel_def *", lib.snow_flake_texel_def_default())
        texel = {k: v for k, v in params.items() if k in TEXEL_PARAMETERS}
        _params.apply("flake_model", m, {"type": type, **{k: v for k, v in params.items() if k not in texel}}, "Texel")
        _params.apply("flake_texel", t, texel, "Texel")
        out = ffi.new("snow_flake_texel **")
        check(lib.snow_flake_texel_create(m, t, out))
        full = ffi.gc(out[0], lib.snow_flake_texel_free)
        if compressed:
            small = ffi.new("snow_flake_texel **")
            check(lib.snow_flake_texel_compress(full, small))
            self._ptr = ffi.gc(small[0], lib.snow_flake_texel_free)
            ffi.release(full)  # the full registration is not needed any more
        else:
            self._ptr = full

    @classmethod
    def for_temperature(cls, tc, tg, **kwargs):
        """The texel of the Nakaya habit for (tc, tg); see model_for_temperature."""
        model = model_for_temperature(tc, tg)
        for k, v in model.items():
            kwargs.setdefault(k, v)
        return cls(**kwargs)

    def compress(self):
        """A new Texel of the improved type made from this full one."""
        small = ffi.new("snow_flake_texel **")
        check(lib.snow_flake_texel_compress(self._ptr, small))
        obj = object.__new__(Texel)
        obj._ptr = ffi.gc(small[0], lib.snow_flake_texel_free)
        return obj

    @property
    def info(self):
        """type, resolution, compressed, symmetric, voxels_stored, bricks_stored, bytes, bound."""
        i = ffi.new("snow_flake_texel_info *")
        check(lib.snow_flake_texel_get_info(self._ptr, i))
        out = {k: getattr(i, k) for k in ("resolution", "voxels_stored", "bricks_stored", "bytes", "bound")}
        out["type"] = ffi.string(lib.snow_flake_type_name(i.type)).decode()
        out["compressed"], out["symmetric"] = bool(i.compressed), bool(i.symmetric)
        return out

    @property
    def type(self):
        return self.info["type"]

    def density(self, point, direction):
        """D (per flake radius) of the voxel holding `point` along unit `direction`."""
        out = ffi.new("double *")
        check(lib.snow_flake_texel_density(self._ptr, list(map(float, point)), list(map(float, direction)), out))
        return out[0]

    def shade(self, point, view, light):
        """H (0..1) of the voxel holding `point`, seen from `view`, lit from `light`."""
        out = ffi.new("double *")
        check(lib.snow_flake_texel_shade(self._ptr, list(map(float, point)), list(map(float, view)),
                                         list(map(float, light)), out))
        return out[0]

    def impostor(self, direction, light):
        """(opacity area in flake radii^2, mean shade) of the whole flake."""
        a, s = ffi.new("double *"), ffi.new("double *")
        check(lib.snow_flake_texel_impostor(self._ptr, list(map(float, direction)), list(map(float, light)), a, s))
        return a[0], s[0]


def direction(node):
    """Unit vector of direction node 0..127 of the density and shade spheres."""
    out = ffi.new("double[3]")
    check(lib.snow_flake_direction(node, out))
    return tuple(out)


def _array(a, dtype, shape, name):
    a = np.asarray(a)
    if a.dtype != dtype:
        raise SnowValueError(f"{name}: dtype {a.dtype}, expected {np.dtype(dtype)}")
    if a.shape != shape:
        raise SnowValueError(f"{name}: shape {a.shape}, expected {shape}")
    if not a.flags.c_contiguous:
        raise SnowValueError(f"{name} must be C-contiguous")
    return a


def _camera(camera, look_at, fov, width, height):
    c = ffi.new("snow_render_camera *")
    c.position = [float(v) for v in camera]
    c.look_at = [float(v) for v in look_at]
    c.fov, c.width, c.height = fov, width, height
    return c


_cache = {}


def _default_texel(kind):
    """A compressed texel of `kind` with default parameters, built once per process."""
    if kind not in _cache:
        _cache[kind] = Texel(kind)
    return _cache[kind]


def render_flakes(positions, *, camera, look_at, fov=40.0, width=640, height=480, background=None,
                  depth=None, velocity=None, rotation=None, radius=None, types=None, sun_light=None, texels=None,
                  sun=(_R.sun_azimuth, _R.sun_elevation), radius_default=_R.radius, stats=False, **params):
    """Draws flakes at `positions` ([n, 3] float32, m) through a pinhole
    camera over `background` and returns the picture.

    background: None (black), an (height, width, 3) uint8 sRGB array (the
    result is uint8) or float32 linear radiance (the result is float32); it
    is not modified. depth: (height, width) float32 distances (m) that hide
    flakes behind the background (see :func:`depth`). velocity [n, 3]
    float32 (m/s) for motion blur with `shutter` > 0; rotation [n, 4] unit
    quaternions (w, x, y, z); radius [n] float32 (m); types [n] uint8;
    sun_light [n] float32 0..1, the part of the direct sun that reaches each
    flake (0 in a shadow; default 1). Without them rotations, radii and the
    one `type` come from the seed. texels:
    {type name: Texel}; missing types are built with defaults (once).
    """
    pos = np.asarray(positions)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise SnowValueError(f"positions: shape {pos.shape}, expected (n, 3)")
    pos = _array(pos, np.float32, pos.shape, "positions")
    n = pos.shape[0]
    keep = []
    s = ffi.new("snow_flake_scene *")
    s.count = n
    s.position = ffi.from_buffer("float[]", pos)
    keep.append(pos)
    if velocity is not None:
        v = _array(velocity, np.float32, (n, 3), "velocity")
        s.velocity = ffi.from_buffer("float[]", v)
        keep.append(v)
    if rotation is not None:
        q = _array(rotation, np.float32, (n, 4), "rotation")
        s.rotation = ffi.from_buffer("float[]", q)
        keep.append(q)
    if radius is not None:
        r = _array(radius, np.float32, (n,), "radius")
        s.radius = ffi.from_buffer("float[]", r)
        keep.append(r)
    if sun_light is not None:
        li = _array(sun_light, np.float32, (n,), "sun_light")
        s.sun_light = ffi.from_buffer("float[]", li)
        keep.append(li)
    unknown = [k for k in params if k not in RENDER_PARAMETERS]
    if unknown:
        raise TypeError(f"render_flakes() got an unexpected keyword argument '{unknown[0]}' "
                        f"(allowed: {', '.join(RENDER_PARAMETERS)}, radius_default, sun)")
    d = ffi.new("snow_flake_render_def *", lib.snow_flake_render_def_default())
    az, el = (float(x) for x in sun)
    _params.apply("flake_render", d, {**params, "radius": radius_default, "sun_azimuth": az, "sun_elevation": el},
                  "render_flakes")
    needed = {d.type}
    if types is not None:
        t = _array(types, np.uint8, (n,), "types")
        s.type = ffi.from_buffer("uint8_t[]", t)
        keep.append(t)
        needed = {int(k) for k in np.unique(t)}
    given = {_type_index(k): v for k, v in (texels or {}).items()}
    names = {i: k for k, i in TYPES.items()}
    held = []
    for k in needed:
        if k not in names:
            raise SnowValueError(f"flake type {k} is outside the allowed range 0..{len(TYPES) - 1}")
        tex = given.get(k) or _default_texel(names[k])
        held.append(tex)
        d.texels[k] = tex._ptr
    cam = _camera(camera, look_at, fov, width, height)
    dz = ffi.NULL
    if depth is not None:
        dep = _array(depth, np.float32, (height, width), "depth")
        dz = ffi.from_buffer("float[]", dep)
        keep.append(dep)
    st = ffi.new("snow_flake_stats *")
    if background is None or np.asarray(background).dtype == np.uint8:
        out = np.zeros((height, width, 3), np.uint8) if background is None else \
            _array(background, np.uint8, (height, width, 3), "background").copy()
        check(lib.snow_flake_render_srgb(d, s, cam, ffi.from_buffer("uint8_t[]", out, require_writable=True), dz, st))
    else:
        out = _array(background, np.float32, (height, width, 3), "background").copy()
        check(lib.snow_flake_render(d, s, cam, ffi.from_buffer("float[]", out, require_writable=True), dz, st))
    if stats:
        return out, {k: getattr(st, k) for k in ("visible", "marched", "impostors", "tile_entries")}
    return out


@holds_scene
def depth(scene, *, camera, look_at, fov=40.0, width=640, height=480):
    """(height, width) float32 distance (m) from the camera to the first
    voxel of `scene` that is not AIR along each pixel-centre ray (inf where
    the ray leaves the grid)."""
    out = np.empty((height, width), np.float32)
    check(lib.snow_flake_depth(scene._ptr, _camera(camera, look_at, fov, width, height),
                               ffi.from_buffer("float[]", out, require_writable=True)))
    return out


def _grid_texel(fdef):
    """The compressed texel snow_flake_render_grid would build for `fdef`
    (the Nakaya habit of its tc, tg), built once to be reused by frames."""
    out = ffi.new("snow_flake_texel **")
    check(lib.snow_flake_grid_texel(fdef, out))
    obj = object.__new__(Texel)
    obj._ptr = ffi.gc(out[0], lib.snow_flake_texel_free)
    return obj


@holds_scene
def render_scene_flakes(scene, *, view="iso", width=_V.camera.width, height=_V.camera.height, fov=_V.camera.fov,
                        camera=None, look_at=None, sun=None, background=None, texel=None, stats=False, **params):
    """The falling flakes of `scene` (/flakes/position, /flakes/velocity,
    /flakes/landed of a snowfall) over its snow-cover picture, depth-correct,
    drawn by ``snow_flake_render_grid`` (what snowtool render and
    ``libsnow.render(..., flakes=True)`` call).

    The camera is libsnow.render's `view` preset unless `camera`/`look_at`
    are given; `background` ((height, width, 3) uint8, not modified)
    defaults to ``libsnow.render(scene, ...)`` with the same camera. The
    habit is the Nakaya one of (tc, tg) unless a `texel` is given. A scene
    without /flakes raises an error naming the dataset.
    """
    from .render import render, render_def, flake_grid_def, draw_flakes

    d = render_def(scene, width=width, height=height, view=view, camera=camera, look_at=look_at, fov=fov, sun=sun)
    if background is None:
        out = np.empty((height, width, 3), np.uint8)
        check(lib.snow_render_image(scene._ptr, d, ffi.from_buffer("uint8_t[]", out, require_writable=True)))
    else:
        out = _array(background, np.uint8, (height, width, 3), "background").copy()
    f = flake_grid_def(**params, texel=texel)
    st = {}
    draw_flakes(scene, d, f, out, st)
    return (out, st) if stats else out


def render_fall_frames(scene, *, frames=24, steps_per_frame=4, view="iso", width=480, height=360, fov=_V.camera.fov,
                       camera=None, look_at=None, sun=None, fall_params=None, **params):
    """A snowfall on a copy of `scene` (libsnow.Snowfall with `fall_params`,
    e.g. ``libsnow.fall_preset("storm")``) drawn the way ``snowtool fall
    --frames`` draws it: the snow cover rendered once, then every frame the
    falling flakes written into the grid (``snow_flake_grid_set_fall``) and
    composited by ``snow_flake_render_grid`` with one texel and one depth
    buffer. Returns a list of (height, width, 3) uint8 frames."""
    from .fall import Snowfall
    from .render import render_def, flake_grid_def, draw_flakes

    work = scene.copy()
    d = render_def(work, width=width, height=height, view=view, camera=camera, look_at=look_at, fov=fov, sun=sun)
    background = np.empty((height, width, 3), np.uint8)
    check(lib.snow_render_image(work._ptr, d, ffi.from_buffer("uint8_t[]", background, require_writable=True)))
    dz = np.empty((height, width), np.float32)
    check(lib.snow_flake_depth(work._ptr, ffi.addressof(d[0], "camera"),
                               ffi.from_buffer("float[]", dz, require_writable=True)))
    texel = _grid_texel(flake_grid_def(**params))
    f = flake_grid_def(**params, texel=texel, depth=dz)
    sim = Snowfall(work, **(fall_params or {}))
    out = []
    for _ in range(frames):
        sim.advance(steps_per_frame)
        check(lib.snow_flake_grid_set_fall(work._ptr, sim._ptr))
        img = background.copy()
        draw_flakes(work, d, f, img)
        out.append(img)
    return out


def _signature(fn, rows, return_annotation=inspect.Signature.empty):
    """fn's explicit arguments, then one keyword per {name: default} of rows."""
    explicit = [p for p in inspect.signature(fn).parameters.values() if p.kind != inspect.Parameter.VAR_KEYWORD]
    return inspect.Signature(explicit + [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=v)
                                         for k, v in rows.items()], return_annotation=return_annotation)


Texel.__init__.__signature__ = _signature(Texel.__init__, {
    **{k: v for k, v in _params.values("flake_model", _M).items() if k != "type"},
    **_params.values("flake_texel", _T)})
Texel.__doc__ += ("\n\n    Keywords (C snow_flake_model_def and snow_flake_texel_def, their tables):\n"
                  + _params.doc("flake_model") + "\n" + _params.doc("flake_texel") + "\n")
_R_VALUES = _params.values("flake_render", _R)
render_flakes.__signature__ = _signature(render_flakes, {k: _R_VALUES[k] for k in RENDER_PARAMETERS})
render_flakes.__doc__ += ("\n\n    Keywords (C snow_flake_render_def, its table; radius is radius_default, the sun "
                          "sun=):\n" + _params.doc("flake_render") + "\n")
_G_VALUES = _params.values("flake_grid", _G)
render_scene_flakes.__signature__ = _signature(render_scene_flakes, _G_VALUES)
render_fall_frames.__signature__ = _signature(render_fall_frames, _G_VALUES)
for _fn in (render_scene_flakes, render_fall_frames):
    _fn.__doc__ += ("\n\n    Flake keywords (C snow_flake_grid_def, its table):\n" + _params.doc("flake_grid") + "\n")
