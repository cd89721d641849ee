"""Accumulation (SPEC section 4): virtual snow particles dropped on a scene.

Keyword parameters are the fields of the C `snow_accumulate_def`, from its
parameter table (include/snow/accumulate.h, snow_accumulate_param):
defaults, bounds and units below.

Parameters:
"""
import inspect

from . import _params
from ._ffi import ffi, lib
from ._progress import Progress

__doc__ += _params.doc("accumulate") + "\n"

# def fields a caller may set, in table order (progress and cookie are not parameters).
PARAMETERS = _params.names("accumulate")


def defaults():
    """{parameter: value} of the C defaults (snow_accumulate_def_default)."""
    return _params.values("accumulate", ffi.new("snow_accumulate_def *", lib.snow_accumulate_def_default()))


def accumulate(scene, *, progress=None, **params) -> dict:
    """Drops `particles` virtual snow particles on `scene`, in place.

    tc, tg: cloud and ground temperatures (degrees C) that set the migration
    limit D (eq. 4) and the adhesion time A (eq. 6); ts, td, alpha, beta, ka,
    kb: the constants of those equations (kb = 0: the grid's nx); wind:
    (east, north, up) in units of the fall speed; shelter_length: columns
    upwind within which a solid at or above a particle cuts its wind (the lee
    eddy that makes a lee drift; 0 = off); catch_factor: a particle still
    moving (moves left) is caught only by snow older than catch_factor * A,
    one that has used up its moves by snow older than A (1 = one adhesion
    time for both, the thesis's literal rule); landing_fall: a fall of at
    least this many voxels below the particle's last landing is a new landing
    and its moves restart (0 = off); reference: run the plain
    algorithm instead of the fast path (same result). Returns a dict with
    deposited, lost, migration_limit, adhesion_time, catch_time, first_step,
    last_step.

    progress: see libsnow._progress (None: shown on a terminal). Ctrl-C
    raises KeyboardInterrupt within a report; the scene keeps the particles
    dropped so far and its history says the run was interrupted.
    """
    d = ffi.new("snow_accumulate_def *", lib.snow_accumulate_def_default())
    _params.apply("accumulate", d, params, "accumulate")
    r = ffi.new("snow_accumulate_result *")
    with scene._use("accumulate") as grid, Progress(progress) as p:
        d.progress = p.hook[0]
        p.check(lib.snow_accumulate(grid, d, r))
    return {"deposited": r.deposited, "lost": r.lost, "migration_limit": r.migration_limit,
            "adhesion_time": r.adhesion_time, "catch_time": r.catch_time, "first_step": r.first_step,
            "last_step": r.last_step}


accumulate.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value) for name, value in defaults().items()]
    + [inspect.Parameter("progress", inspect.Parameter.KEYWORD_ONLY, default=None)], return_annotation=dict)
accumulate.__doc__ += "\nKeyword parameters (C snow_accumulate_def, its table):\n" + _params.doc("accumulate") + "\n"
