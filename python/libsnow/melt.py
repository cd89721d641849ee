"""Melt (SPEC section 5): sun, sky, warm objects, air, conduction, collapse.

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=6)
    profile = libsnow.melt(scene, preset="sun")
    profile["rays_s"], profile["melted"]

Keyword parameters are the fields of the C `snow_melt_def` (units and
ranges in include/snow/melt.h and docs/melt.md); their defaults come from
`snow_melt_def_default()`. A preset ("sun" or "radiation", thesis Table 1)
is applied first, then the keywords given.
"""
import inspect

from ._errors import SnowValueError, check
from ._ffi import ffi, lib

# def fields a caller may set, in header order (progress and cookie are not parameters).
PARAMETERS = (
    "steps", "dt", "year", "month", "day", "start_hour", "utc_offset", "latitude", "longitude", "refraction",
    "sky_rays", "object_rays", "samples",
    "t_sun", "t_sky", "t_ground", "t_object", "t_air", "t_snow_initial",
    "snow_conductivity", "snow_density", "snow_heat_capacity", "object_conductivity",
    "ground_conductivity", "air_transfer", "nu", "xi", "c",
    "sun", "sky", "objects", "air", "collapse", "explicit_update", "fresh_rays", "full_work",
    "latent_heat", "latent_heat_value", "max_substeps", "substep", "seed",
)

PROFILE_FIELDS = ("rays_s", "conduction_s", "melting_s", "collapse_s", "total_s", "steps", "substeps",
                  "rays", "initial_snow", "melted", "lost", "remaining", "drops", "labelled")


def defaults(preset=None):
    """{parameter: value} of the C defaults, with `preset` applied if given."""
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    if preset is not None:
        check(lib.snow_melt_preset(d, preset.encode()))
    return {name: getattr(d, name) for name in PARAMETERS}


def explicit_limits(voxel_size=0.02, **params):
    """(conduction_s, update_s): stability limits of the thesis's explicit update."""
    d = _make_def(None, params)
    out = ffi.new("double[2]")
    check(lib.snow_melt_explicit_limits(d, voxel_size, out, out + 1))
    return out[0], out[1]


SUN_PARAMETERS = ("year", "month", "day", "hour", "utc_offset", "latitude", "longitude", "elevation",
                  "pressure", "temperature", "delta_t", "refraction")
SUN_FIELDS = ("zenith", "elevation", "azimuth", "declination", "hour_angle", "julian_day")


def sun_position(seconds=0.0, **params):
    """The sun (NREL SPA, C snow_sun_position) `seconds` after a date and
    clock time in a zone: keywords are the snow_sun_def fields (year, month,
    day, hour, utc_offset, latitude, longitude, elevation, pressure,
    temperature, delta_t (None: estimated), refraction); defaults: the
    thesis's morning at Morioka. Returns {zenith, elevation, azimuth (east of
    north), declination, hour_angle (degrees), julian_day, direction
    (east, north, up)}."""
    d = ffi.new("snow_sun_def *", lib.snow_sun_def_default())
    for name, value in params.items():
        if name not in SUN_PARAMETERS:
            raise SnowValueError(f"sun: unknown parameter '{name}' (allowed: {', '.join(SUN_PARAMETERS)})")
        setattr(d, name, float("nan") if name == "delta_t" and value is None else value)
    out = ffi.new("snow_sun *")
    check(lib.snow_sun_position(d, seconds, out))
    return {**{name: getattr(out, name) for name in SUN_FIELDS}, "direction": tuple(out.direction)}


def melt_sun(seconds=0.0, preset=None, **params):
    """The melt's sun at `seconds` on the melt clock for these melt keywords
    (year, month, day, start_hour, utc_offset, latitude, longitude,
    refraction, ...): the dict of sun_position()."""
    d = _make_def(preset, params)
    out = ffi.new("snow_sun *")
    check(lib.snow_melt_sun(d, seconds, out))
    return {**{name: getattr(out, name) for name in SUN_FIELDS}, "direction": tuple(out.direction)}


def _make_def(preset, params):
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    if preset is not None:
        check(lib.snow_melt_preset(d, preset.encode()))
    for name, value in params.items():
        if name not in PARAMETERS:
            raise SnowValueError(f"melt: unknown parameter '{name}' (allowed: {', '.join(PARAMETERS)})")
        setattr(d, name, value)
    return d


def _profile(m):
    p = ffi.new("snow_melt_profile *")
    lib.snow_melt_get_profile(m, p)
    return {name: getattr(p, name) for name in PROFILE_FIELDS}


def melt(scene, preset=None, *, on_step=None, **params):
    """Melts `scene` in place; returns the profile: per-phase seconds
    (rays_s, conduction_s, melting_s, collapse_s, total_s) and voxel counts
    (initial_snow, melted, lost, remaining, ...).

    on_step(step, scene): called after every step (step counts from 1);
    returning True stops early (the history is still recorded)."""
    d = _make_def(preset, params)
    out = ffi.new("snow_melt **")
    check(lib.snow_melt_create(scene._ptr, d, out))
    m = ffi.gc(out[0], lib.snow_melt_free)
    for step in range(1, d.steps + 1):
        check(lib.snow_melt_step(m))
        if on_step is not None:
            check(lib.snow_melt_sync(m))
            if on_step(step, scene):
                break
    check(lib.snow_melt_record(m))
    return _profile(m)


melt.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD),
     inspect.Parameter("preset", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None),
     inspect.Parameter("on_step", inspect.Parameter.KEYWORD_ONLY, default=None)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value)
       for name, value in defaults().items()])
