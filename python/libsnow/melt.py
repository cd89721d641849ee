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
    "steps", "dt", "start_hour", "latitude", "day", "sky_rays", "object_rays", "samples",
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


def sun_direction(latitude, day, hour):
    """Unit (east, north, up) vector toward the sun at local solar time `hour`."""
    out = ffi.new("double[3]")
    check(lib.snow_sun_direction(latitude, day, hour, out))
    return tuple(out)


def _make_def(preset, params):
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    if preset is not None:
        check(lib.snow_melt_preset(d, preset.encode()))
    for name, value in params.items():
        if name not in PARAMETERS:
            raise SnowValueError(f"melt: unknown parameter '{name}' (allowed: {', '.join(PARAMETERS)})")
        setattr(d, name, value)
    return d


def melt(scene, preset=None, *, on_step=None, **params):
    """Melts `scene` in place; returns the profile: per-phase seconds
    (rays_s, conduction_s, melting_s, collapse_s, total_s) and voxel counts
    (initial_snow, melted, lost, remaining, ...), and `interrupted`.

    on_step(step, scene): called after every whole step (step counts from 1,
    the scene synced); returning True stops there: the scene keeps the steps
    done, its history entry says `interrupted` (recorded by the C library,
    snow_melt_run), and melting it on continues exactly."""
    d = _make_def(preset, params)
    failure = []

    def hook(user, stage, done, total):
        try:
            return 1 if on_step(int(done), scene) else 0
        except BaseException as e:  # re-raised below, after the C run has recorded the steps done
            failure.append(e)
            return 1

    callback = None
    if on_step is not None:
        callback = ffi.callback("int(void *, const char *, int64_t, int64_t)", hook)
        d.progress.fn = callback
    p = ffi.new("snow_melt_profile *")
    rc = lib.snow_melt_run(scene._ptr, d, p)
    if failure:
        raise failure[0]
    interrupted = rc == lib.SNOW_ERR_STATE and on_step is not None
    if not interrupted:
        check(rc)
    profile = {name: getattr(p, name) for name in PROFILE_FIELDS}
    profile["interrupted"] = interrupted
    return profile


melt.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD),
     inspect.Parameter("preset", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None),
     inspect.Parameter("on_step", inspect.Parameter.KEYWORD_ONLY, default=None)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value)
       for name, value in defaults().items()])
