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

from ._errors import SnowStateError, check, set_field
from ._ffi import ffi, lib
from ._progress import Progress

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
            raise TypeError(f"melt() got an unexpected keyword argument '{name}' (allowed: {', '.join(PARAMETERS)})")
        set_field(d, name, value, "melt")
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
            if rc == lib.SNOW_OK and on_step is not None:
                rc = lib.snow_grid_validate(grid)  # the last callback's writes meet no next step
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
