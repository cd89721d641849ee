"""Accumulation (SPEC section 4): virtual snow particles dropped on a scene."""
from ._errors import SnowValueError, check, set_field
from ._ffi import ffi, lib
from ._progress import Progress

_DEFAULT = lib.snow_accumulate_def_default()


def accumulate(scene, *, tc=_DEFAULT.tc, tg=_DEFAULT.tg, particles=_DEFAULT.particles,
               wind=tuple(_DEFAULT.wind), seed=_DEFAULT.seed, reference=bool(_DEFAULT.reference),
               ts=_DEFAULT.ts, td=_DEFAULT.td, alpha=_DEFAULT.alpha, beta=_DEFAULT.beta,
               ka=_DEFAULT.ka, kb=_DEFAULT.kb, slide_threshold=_DEFAULT.slide_threshold,
               catch_factor=_DEFAULT.catch_factor, shelter_length=_DEFAULT.shelter_length,
               landing_fall=_DEFAULT.landing_fall, progress=None) -> dict:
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
    d = lib.snow_accumulate_def_default()
    for name, value in (("tc", tc), ("tg", tg), ("particles", int(particles)), ("seed", int(seed))):
        set_field(d, name, value, "accumulate")
    if len(wind) != 3:
        raise SnowValueError(f"accumulate: wind must have 3 components (east, north, up), got {len(wind)}")
    d.wind = [float(w) for w in wind]
    d.reference = 1 if reference else 0
    d.ts, d.td, d.alpha, d.beta, d.ka, d.kb = ts, td, alpha, beta, ka, kb
    d.slide_threshold = slide_threshold
    d.catch_factor = catch_factor
    d.shelter_length = shelter_length
    d.landing_fall = landing_fall
    r = ffi.new("snow_accumulate_result *")
    with scene._use("accumulate") as grid, Progress(progress) as p:
        d.progress = p.hook[0]
        p.check(lib.snow_accumulate(grid, ffi.new("snow_accumulate_def *", d), r))
    return {"deposited": r.deposited, "lost": r.lost, "migration_limit": r.migration_limit,
            "adhesion_time": r.adhesion_time, "catch_time": r.catch_time, "first_step": r.first_step,
            "last_step": r.last_step}
