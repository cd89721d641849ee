"""Melt (SPEC section 5): sun, sky, warm objects, air, conduction, collapse.

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=6)
    profile = libsnow.melt(scene, preset="sun")
    profile["rays_s"], profile["melted"]

Keyword parameters are the fields of the C `snow_melt_def`, from its
parameter table (include/snow/melt.h, snow_melt_param): defaults, bounds
and units below. A preset ("sun" or "radiation", thesis Table 1) is applied
first, then the keywords given.

Parameters:
"""
import inspect

from . import _params
from ._errors import SnowStateError, check
from ._ffi import ffi, lib
from ._progress import Progress

__doc__ += _params.doc("melt") + "\n"

# def fields a caller may set, in table order (progress and cookie are not parameters).
PARAMETERS = _params.names("melt")
PRESETS = tuple(ffi.string(lib.snow_melt_preset_name(i)).decode() for i in range(lib.snow_melt_preset_count()))

PROFILE_FIELDS = ("rays_s", "conduction_s", "melting_s", "collapse_s", "total_s", "steps", "substeps",
                  "rays", "initial_snow", "melted", "lost", "remaining", "drops", "labelled")


def defaults(preset=None):
    """{parameter: value} of the C defaults, with `preset` applied if given."""
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    if preset is not None:
        check(lib.snow_melt_preset(d, preset.encode()))
    return _params.values("melt", d)


def explicit_limits(voxel_size=0.02, **params):
    """(conduction_s, update_s): stability limits of the thesis's explicit update."""
    d = _make_def(None, params)
    out = ffi.new("double[2]")
    check(lib.snow_melt_explicit_limits(d, voxel_size, out, out + 1))
    return out[0], out[1]


SUN_PARAMETERS = _params.names("sun")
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
    if params.get("delta_t", 0.0) is None:
        params["delta_t"] = float("nan")
    _params.apply("sun", d, params, "sun_position")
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
    _params.apply("melt", d, params, "melt")
    return d


def melt(scene, preset=None, *, on_step=None, progress=None, **params) -> dict:
    """Melts `scene` in place; returns the profile: per-phase seconds
    (rays_s, conduction_s, melting_s, collapse_s, total_s) and voxel counts
    (initial_snow, melted, lost, remaining, ...), and `interrupted`.

    on_step(step, scene): called after every whole step (step counts from 1,
    the scene synced); returning True (or raising) stops there: the scene
    keeps the steps done, its history entry says `interrupted` (recorded by
    the C library, snow_melt_run), and melting it on continues exactly. It may
    read and write the scene's arrays (the next step checks the material codes
    and temperatures and names a bad one) but not start another stage on it;
    closing the scene in it stops the melt with SnowStateError.
    progress: see libsnow._progress (None: shown on a terminal). Ctrl-C
    stops after the step under way and raises KeyboardInterrupt; the scene
    then holds the steps done, synced and recorded in its history (the same
    interrupted entry)."""
    d = _make_def(preset, params)
    failure = []
    handle = scene._live_handle()  # keeps the grid alive, whatever the callback does

    with Progress(progress) as p:
        # One hook for both: the progress report (and its Ctrl-C point), then on_step.
        def hook(user, stage, done, total):
            try:
                if p.report(ffi.string(stage).decode("utf-8", "replace"), done, total):
                    return 1
                if on_step is None:
                    return 0
                stop = on_step(int(done), scene)
                if scene._handle is not handle:
                    raise SnowStateError(f"melt: the on_step callback closed the scene at step {int(done)}")
                return 1 if stop else 0
            except BaseException as e:  # re-raised below, after the C run has recorded the steps done
                failure.append(e)
                return 1

        def entry_error(exc_type, exc_value, traceback):  # a signal handled on entering the hook
            failure.append(exc_value)
            return 1

        callback = ffi.callback("int(void *, const char *, int64_t, int64_t)", hook, onerror=entry_error)
        d.progress.fn = callback
        prof = ffi.new("snow_melt_profile *")
        with handle.use("melt") as grid:
            rc = lib.snow_melt_run(grid, d, prof)
            if rc in (lib.SNOW_OK, lib.SNOW_ERR_STATE) and on_step is not None:
                valid = lib.snow_grid_validate(grid)  # the last callback's writes meet no next step
                rc = rc if valid == lib.SNOW_OK else valid
        p.raise_if_stopped()
        if failure:
            raise failure[0]
    interrupted = rc == lib.SNOW_ERR_STATE and on_step is not None
    if not interrupted:
        check(rc)
    profile = {name: getattr(prof, name) for name in PROFILE_FIELDS}
    profile["interrupted"] = interrupted
    return profile


melt.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD),
     inspect.Parameter("preset", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None),
     inspect.Parameter("on_step", inspect.Parameter.KEYWORD_ONLY, default=None),
     inspect.Parameter("progress", inspect.Parameter.KEYWORD_ONLY, default=None)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value)
       for name, value in defaults().items()], return_annotation=dict)

melt.__doc__ += "\n\nKeyword parameters (C snow_melt_def, its table):\n" + _params.doc("melt") + "\n"
sun_position.__doc__ += "\n\nKeyword parameters (C snow_sun_def, its table):\n" + _params.doc("sun") + "\n"
