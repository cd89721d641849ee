"""Snow-cover rendering (SPEC section 7) from Python.

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=4)
    rgb = libsnow.render(scene, width=640, height=480, view="iso")   # (480, 640, 3) uint8
    libsnow.render_image(scene, quality="final").save("lantern.png")
    rgb = libsnow.render(fallen)   # a snowfall's /flakes are drawn over it, as snowtool render does (SPEC 6)

The keywords are the fields of the C ``snow_render_def`` and of its
``camera`` (``snow_render_camera``: fov, width, height), from their
parameter tables (include/snow/render.h, snow_render_param and
snow_render_camera_param): defaults, bounds and units below. The sun is
``sun=(azimuth, elevation)`` (None: the melt clock), the camera place
``view``, ``camera`` and ``look_at``; ``quality`` ("draft" or "final", the
C presets) is applied first, then the keywords given. The flake_* ones and
shutter are ``snow_flake_grid_def_default()``'s. Positions are metres in
the scene frame, angles degrees, azimuths compass bearings clockwise from
north (+y).

Parameters:
"""
import inspect
import warnings

import numpy as np

from . import _params
from ._errors import SnowValueError, SnowWarning, check
from ._ffi import ffi, lib
from ._progress import Progress
from .scene import holds_scene

__doc__ += _params.doc("render_camera") + "\n" + _params.doc("render") + "\n"

# The falling flakes' keywords of render(): flake_NAME for each row of
# snow_flake_grid_def (shutter keeps its name), threads the render's.
FLAKE_KEYWORDS = {("shutter" if n == "shutter" else "flake_" + n): n
                  for n in _params.names("flake_grid") if n != "threads"}

VIEWS = {"front": lib.SNOW_RENDER_VIEW_FRONT, "iso": lib.SNOW_RENDER_VIEW_ISO, "top": lib.SNOW_RENDER_VIEW_TOP}
QUALITIES = tuple(ffi.string(lib.snow_render_preset_name(i)).decode() for i in range(lib.snow_render_preset_count()))
PRESETS = QUALITIES

# Keywords: the camera's table but its place (view, camera, look_at), and
# the render table but the sun (sun=); help() lists every row.
CAMERA_PARAMETERS = tuple(n for n in _params.names("render_camera") if n not in ("position", "look_at"))
PARAMETERS = tuple(n for n in _params.names("render") if n not in ("sun_azimuth", "sun_elevation"))


def _triple(value, name):
    values = [float(v) for v in value]
    if len(values) != 3:
        raise SnowValueError(f"{name} must have 3 components, got {len(values)}")
    return values


def _split(params, caller):
    """The keywords as (camera ones, render ones); an unknown one is a TypeError."""
    camera = {k: v for k, v in params.items() if k in CAMERA_PARAMETERS}
    rest = {k: v for k, v in params.items() if k not in CAMERA_PARAMETERS}
    unknown = [k for k in rest if k not in PARAMETERS]
    if unknown:
        raise TypeError(f"{caller}() got an unexpected keyword argument '{unknown[0]}' "
                        f"(allowed: {', '.join(CAMERA_PARAMETERS + PARAMETERS)})")
    return camera, rest


def _make_def(scene, view, camera, look_at, sun, quality, params, caller):
    if view not in VIEWS:
        raise SnowValueError(f"view '{view}' is not one of {', '.join(VIEWS)}")
    if quality not in QUALITIES:
        raise SnowValueError(f"quality '{quality}' is not one of {', '.join(QUALITIES)}")
    camera_params, params = _split(params, caller)
    d = ffi.new("snow_render_def *", lib.snow_render_def_default())
    _params.apply("render_camera", ffi.addressof(d[0], "camera"), camera_params, caller)
    check(lib.snow_render_view(scene._ptr, VIEWS[view], d))
    if camera is not None:
        d.camera.position = _triple(camera, "camera")
    if look_at is not None:
        d.camera.look_at = _triple(look_at, "look_at")
    if sun is None:
        az, el = ffi.new("double *"), ffi.new("double *")
        if lib.snow_render_sun_from_history(scene._ptr, az, el):
            d.sun_azimuth, d.sun_elevation = az[0], el[0]
    else:
        d.sun_azimuth, d.sun_elevation = (float(v) for v in sun)
    check(lib.snow_render_def_validate(d))
    if d.sun_elevation < 0:
        # Said, not corrected, like snowtool render (docs/conventions.md).
        source = "the melt clock" if sun is None else "sun="
        warnings.warn(f"the sun ({source}) is {-d.sun_elevation:.1f} degrees below the horizon, so only the sky "
                      "lights the scene and the picture looks like night; sun=(azimuth, elevation) sets a "
                      "daylight sun", SnowWarning, stacklevel=4)
    check(lib.snow_render_preset(d, quality.encode()))
    _params.apply("render", d, params, caller)
    return d


def defaults(quality="draft"):
    """{keyword: value} of the C defaults (camera fields and render fields),
    with the quality preset applied."""
    d = ffi.new("snow_render_def *", lib.snow_render_def_default())
    check(lib.snow_render_preset(d, quality.encode()))
    camera = _params.values("render_camera", d.camera)
    values = _params.values("render", d)
    return {**{k: camera[k] for k in CAMERA_PARAMETERS}, **{k: values[k] for k in PARAMETERS}}


def render_def(scene, *, view="iso", camera=None, look_at=None, sun=None, quality="draft", **params):
    """The ``snow_render_def`` (cffi) :func:`render` uses for these
    arguments and keywords (the fields of the tables), every other field at
    its default."""
    return _make_def(scene, view, camera, look_at, sun, quality, params, "render_def")


@holds_scene
def render(scene, *, view="iso", camera=None, look_at=None, sun=None, quality="draft", radiance=False,
           flakes=None, progress=None, **params) -> np.ndarray:
    """Renders `scene`; returns an (height, width, 3) uint8 sRGB array, or
    with ``radiance=True`` the linear radiance as float32 before tone mapping.

    The camera is the `view` preset ("front", "iso", "top") framing the
    scene's objects unless `camera` / `look_at` (m) are given. `sun` is
    (azimuth, elevation) in degrees; None takes the scene's melt clock if it
    has one, else the default morning sun. `quality` "draft" or "final" sets
    `step` (voxels) and `spp` unless they are given.

    The scene's falling flakes (/flakes of a snowfall) are then drawn over
    the picture, as ``snowtool render`` does: ``flakes=None`` (default) draws
    them when the scene has them, False never, True requires them. They are
    drawn with the flake renderer, depth-correct, by
    ``snow_flake_render_grid`` (the function snowtool render calls): the
    habit from the cloud and ground temperatures `flake_tc`, `flake_tg`
    (Nakaya), radius `flake_radius` (m), motion blur `shutter` (s).

    `progress`: see libsnow._progress (None: shown on a terminal); Ctrl-C
    stops the render within a band of tiles and raises KeyboardInterrupt.
    """
    flake_params = {FLAKE_KEYWORDS[k]: params.pop(k) for k in list(params) if k in FLAKE_KEYWORDS}
    d = _make_def(scene, view, camera, look_at, sun, quality, params, "render")
    width, height = d.camera.width, d.camera.height
    if flakes and radiance:
        raise SnowValueError("flakes=True composites over the 8-bit picture; it cannot be combined with radiance=True")
    if flakes is None:
        flakes = not radiance and lib.snow_grid_array(scene._ptr, b"flakes/position", ffi.NULL, ffi.NULL,
                                                      ffi.NULL) != ffi.NULL
    with Progress(progress) as p:
        d.progress = p.hook[0]
        if radiance:
            out = np.empty((height, width, 3), dtype=np.float32)
            ctx = ffi.new("snow_render_ctx **")
            check(lib.snow_render_prepare(scene._ptr, d, ctx))
            try:
                p.check(lib.snow_render_draw_radiance(ctx[0], ffi.addressof(d[0], "camera"),
                                                      ffi.from_buffer("float[]", out, require_writable=True)))
            finally:
                lib.snow_render_free(ctx[0])
            return out
        out = np.empty((height, width, 3), dtype=np.uint8)
        p.check(lib.snow_render_image(scene._ptr, d, ffi.from_buffer("uint8_t[]", out, require_writable=True)))
        if flakes:
            f = flake_grid_def(**flake_params, threads=d.threads)
            f.progress = p.hook[0]
            try:
                draw_flakes(scene, d, f, out)
            finally:
                p.raise_if_stopped()
    return out


def flake_grid_def(*, texel=None, depth=None, **params):
    """A ``snow_flake_grid_def`` (cffi) for :func:`draw_flakes`, keywords
    the fields of its table (libsnow.flake); `texel` (libsnow.flake.Texel)
    and `depth` ((h, w) float32) are borrowed caches and must be kept alive
    by the caller."""
    f = ffi.new("snow_flake_grid_def *", lib.snow_flake_grid_def_default())
    _params.apply("flake_grid", f, params, "flake_grid_def")
    if texel is not None:
        f.texel = texel._ptr
    if depth is not None:
        f.depth = ffi.from_buffer("float[]", depth)
    return f


@holds_scene
def draw_flakes(scene, rdef, fdef, rgb, stats=None):
    """Composites the falling /flakes of `scene` over `rgb` ((h, w, 3) uint8,
    the picture through ``rdef.camera``) in place with
    ``snow_flake_render_grid``; fills the dict `stats` if given."""
    st = ffi.new("snow_flake_stats *")
    check(lib.snow_flake_render_grid(scene._ptr, rdef, fdef, ffi.from_buffer("uint8_t[]", rgb, require_writable=True),
                                     st))
    if stats is not None:
        stats.update({k: getattr(st, k) for k in ("visible", "marched", "impostors", "tile_entries")})


def render_image(scene, **kwargs):
    """:func:`render` as a ``PIL.Image`` (RGB)."""
    from PIL import Image

    return Image.fromarray(render(scene, **kwargs), "RGB")


def render_montage(scenes, columns, labels=None, pad=4, **kwargs):
    """Renders every scene with the same parameters and lays the pictures
    out with :func:`libsnow.preview.montage` (a contact sheet). Without an
    explicit `camera`, every tile uses the camera that frames the first
    scene, so the tiles compare like with like."""
    scenes = list(scenes)
    if not scenes:
        raise SnowValueError("render_montage needs at least one scene")
    if kwargs.get("camera") is None:
        d = ffi.new("snow_render_def *", lib.snow_render_def_default())
        _params.apply("render_camera", ffi.addressof(d[0], "camera"),
                      {k: kwargs[k] for k in ("fov",) if k in kwargs}, "render_montage")
        check(lib.snow_render_view(scenes[0]._ptr, VIEWS[kwargs.get("view", "iso")], d))
        kwargs["camera"] = tuple(d.camera.position)
        kwargs.setdefault("look_at", tuple(d.camera.look_at))
    images = [render(s, **kwargs) for s in scenes]
    from .preview import montage   # here: `python -m libsnow.preview` must not find preview imported

    return montage(images, columns, labels=labels, pad=pad)


def _signature(fn, first, flakes=False):
    """fn's explicit parameters, then one keyword per table row (its default)."""
    explicit = [p for p in inspect.signature(fn).parameters.values() if p.kind != inspect.Parameter.VAR_KEYWORD]
    values = defaults()
    if flakes:
        grid = _params.values("flake_grid", lib.snow_flake_grid_def_default())
        values.update({k: grid[n] for k, n in FLAKE_KEYWORDS.items()})
    rows = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value) for name, value in values.items()]
    return inspect.Signature(explicit[:first] + rows + explicit[first:],
                             return_annotation=inspect.signature(fn).return_annotation)


render.__signature__ = _signature(render, 1, flakes=True)
render_def.__signature__ = _signature(render_def, 1)
render.__doc__ += ("\n\nKeyword parameters (C snow_render_camera and snow_render_def, their tables):\n"
                   + _params.doc("render_camera") + "\n" + _params.doc("render") + "\n")
