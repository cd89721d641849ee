"""Snow-cover rendering (SPEC section 7) from Python.

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=4)
    rgb = libsnow.render(scene, width=640, height=480, view="iso")   # (480, 640, 3) uint8
    libsnow.render_image(scene, quality="final").save("lantern.png")
    rgb = libsnow.render(fallen)   # a snowfall's /flakes are drawn over it, as snowtool render does (SPEC 6)

Every keyword default below is read from ``snow_render_def_default()`` (the
flake_* ones and shutter from ``snow_flake_grid_def_default()``), so
Python and C cannot disagree. Positions are metres in the scene frame,
angles degrees, azimuths compass bearings clockwise from north (+y).
"""
import warnings

import numpy as np

from ._errors import SnowValueError, SnowWarning, check
from ._ffi import ffi, lib
from ._progress import Progress
from .scene import holds_scene

_D = lib.snow_render_def_default()
_F = lib.snow_flake_grid_def_default()

VIEWS = {"front": lib.SNOW_RENDER_VIEW_FRONT, "iso": lib.SNOW_RENDER_VIEW_ISO, "top": lib.SNOW_RENDER_VIEW_TOP}
QUALITIES = {"draft": lib.SNOW_RENDER_DRAFT, "final": lib.SNOW_RENDER_FINAL}

# Keyword arguments copied straight into the def struct.
_SCALARS = ("sky_directions", "optical_depth", "albedo", "g", "octaves", "octave_extinction",
            "octave_contribution", "octave_g", "bulk_amplitude", "bulk_period", "grain_amplitude",
            "grain_period", "smoothing", "exposure", "empty_space_skipping", "seed", "threads")
_TRIPLES = ("sun_color", "sky_color", "object_albedo", "ground_albedo")


def _triple(value, name):
    values = [float(v) for v in value]
    if len(values) != 3:
        raise SnowValueError(f"{name} must have 3 components, got {len(values)}")
    return values


def _make_def(scene, width, height, view, camera, look_at, fov, sun, quality, spp, step, options):
    if view not in VIEWS:
        raise SnowValueError(f"view '{view}' is not one of {', '.join(VIEWS)}")
    if quality not in QUALITIES:
        raise SnowValueError(f"quality '{quality}' is not one of {', '.join(QUALITIES)}")
    d = ffi.new("snow_render_def *", lib.snow_render_def_default())
    d.camera.fov = fov
    check(lib.snow_render_view(scene._ptr, VIEWS[view], d))
    if camera is not None:
        d.camera.position = _triple(camera, "camera")
    if look_at is not None:
        d.camera.look_at = _triple(look_at, "look_at")
    d.camera.width, d.camera.height = width, height
    if sun is None:
        az, el = ffi.new("double *"), ffi.new("double *")
        if lib.snow_render_sun_from_history(scene._ptr, az, el):
            d.sun_azimuth, d.sun_elevation = az[0], el[0]
    else:
        d.sun_azimuth, d.sun_elevation = (float(v) for v in sun)
    if d.sun_elevation < 0:
        # Said, not corrected, like snowtool render (docs/conventions.md).
        source = "the melt clock" if sun is None else "sun="
        warnings.warn(f"the sun ({source}) is {-d.sun_elevation:.1f} degrees below the horizon, so only the sky "
                      "lights the scene and the picture looks like night; sun=(azimuth, elevation) sets a "
                      "daylight sun", SnowWarning, stacklevel=4)
    check(lib.snow_render_set_quality(d, QUALITIES[quality]))
    if spp is not None:
        d.spp = spp
    if step is not None:
        d.step = step
    for name in _SCALARS:
        setattr(d, name, options[name])
    for name in _TRIPLES:
        setattr(d, name, _triple(options[name], name))
    return d


def _default_options():
    """The def fields render() copies, at their C defaults."""
    out = {k: getattr(_D, k) for k in _SCALARS}
    out.update({k: tuple(getattr(_D, k)) for k in _TRIPLES})
    return out


def render_def(scene, *, width=_D.camera.width, height=_D.camera.height, view="iso", camera=None, look_at=None,
               fov=_D.camera.fov, sun=None, quality="draft"):
    """The ``snow_render_def`` (cffi) :func:`render` uses for these camera and
    sun arguments, every other field at its default."""
    return _make_def(scene, width, height, view, camera, look_at, fov, sun, quality, None, None, _default_options())


@holds_scene
def render(scene, *, width=_D.camera.width, height=_D.camera.height, view="iso", camera=None, look_at=None,
           fov=_D.camera.fov, sun=None, quality="draft", spp=None, step=None,
           sky_directions=_D.sky_directions, optical_depth=_D.optical_depth, albedo=_D.albedo, g=_D.g,
           octaves=_D.octaves, octave_extinction=_D.octave_extinction,
           octave_contribution=_D.octave_contribution, octave_g=_D.octave_g,
           bulk_amplitude=_D.bulk_amplitude, bulk_period=_D.bulk_period, grain_amplitude=_D.grain_amplitude,
           grain_period=_D.grain_period, smoothing=_D.smoothing, exposure=_D.exposure,
           empty_space_skipping=_D.empty_space_skipping,
           seed=_D.seed, threads=_D.threads, sun_color=tuple(_D.sun_color), sky_color=tuple(_D.sky_color),
           object_albedo=tuple(_D.object_albedo), ground_albedo=tuple(_D.ground_albedo), radiance=False,
           flakes=None, flake_tc=_F.tc, flake_tg=_F.tg, flake_radius=_F.radius,
           flake_radius_spread=_F.radius_spread, shutter=_F.shutter, flake_spp=_F.spp,
           flake_impostor=bool(_F.impostor), flake_impostor_pixels=_F.impostor_pixels,
           flake_resolution=_F.resolution, flake_seed=_F.seed, progress=None) -> np.ndarray:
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
    options = {k: v for k, v in locals().items() if k in _SCALARS or k in _TRIPLES}
    d = _make_def(scene, width, height, view, camera, look_at, fov, sun, quality, spp, step, options)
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
            f = flake_grid_def(tc=flake_tc, tg=flake_tg, radius=flake_radius, radius_spread=flake_radius_spread,
                               shutter=shutter, spp=flake_spp, impostor=flake_impostor,
                               impostor_pixels=flake_impostor_pixels, resolution=flake_resolution,
                               seed=flake_seed, threads=threads)
            f.progress = p.hook[0]
            try:
                draw_flakes(scene, d, f, out)
            finally:
                p.raise_if_stopped()
    return out


def flake_grid_def(*, tc=_F.tc, tg=_F.tg, radius=_F.radius, radius_spread=_F.radius_spread, shutter=_F.shutter,
                   spp=_F.spp, impostor=bool(_F.impostor), impostor_pixels=_F.impostor_pixels,
                   resolution=_F.resolution, seed=_F.seed, threads=_F.threads, texel=None, depth=None):
    """A ``snow_flake_grid_def`` (cffi) for :func:`draw_flakes`; `texel`
    (libsnow.flake.Texel) and `depth` ((h, w) float32) are borrowed caches
    and must be kept alive by the caller."""
    f = ffi.new("snow_flake_grid_def *", lib.snow_flake_grid_def_default())
    f.tc, f.tg, f.radius, f.radius_spread, f.shutter = tc, tg, radius, radius_spread, shutter
    f.spp, f.impostor, f.impostor_pixels, f.resolution = spp, int(bool(impostor)), impostor_pixels, resolution
    f.seed, f.threads = seed, threads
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
        d.camera.fov = kwargs.get("fov", _D.camera.fov)
        check(lib.snow_render_view(scenes[0]._ptr, VIEWS[kwargs.get("view", "iso")], d))
        kwargs["camera"] = tuple(d.camera.position)
        kwargs.setdefault("look_at", tuple(d.camera.look_at))
    images = [render(s, **kwargs) for s in scenes]
    from .preview import montage   # here: `python -m libsnow.preview` must not find preview imported

    return montage(images, columns, labels=labels, pad=pad)
