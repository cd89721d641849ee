"""Snowfall (SPEC section 3): flakes falling through laminar wind and Rankine vortices.

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=64)
    result = libsnow.fall(scene, **libsnow.fall_preset("storm"), flakes=3000, steps=300)
    result.position            # float64 [flakes, 3], metres in the scene frame
    libsnow.fall_animation(scene, "storm.gif", **libsnow.fall_preset("storm"))

Keyword parameters are the fields of the C `snow_fall_def`, from its
parameter table (include/snow/fall.h, snow_fall_param): defaults, bounds
and units below. `start` and `velocity` also take None (the default: not
used; a point switches use_start / use_velocity on), and
`fixed_vortices` is a list [(centre, axis, radius, omega)].

Parameters:
"""
import inspect
import time
from dataclasses import dataclass, field

import numpy as np

from . import _params
from ._errors import SnowValueError, check
from ._ffi import ffi, lib
from ._progress import Progress

__doc__ += _params.doc("fall") + "\n"

# def fields a caller may set, in table order (the fixed vortices, callbacks
# and cookie are not table rows).
PARAMETERS = _params.names("fall")

FALLING, LANDED, LOST = lib.SNOW_FLAKE_FALLING, lib.SNOW_FLAKE_LANDED, lib.SNOW_FLAKE_LOST
INTEGRATORS = dict((p.name, p.choices) for p in _params.table("fall"))["integrator"]
PROFILES = dict((p.name, p.choices) for p in _params.table("fall"))["wind_profile"]
PRESETS = tuple(ffi.string(lib.snow_fall_preset_name(i)).decode() for i in range(lib.snow_fall_preset_count()))


def _preset_values(name):
    d = ffi.new("snow_fall_def *", lib.snow_fall_def_default())
    check(lib.snow_fall_def_preset(d, name.encode()))
    return _params.values("fall", d)


def _preset_fields():
    """The fields some preset sets to other than the default (the C presets
    keep counts, steps, dt and seed)."""
    base = _params.values("fall", ffi.new("snow_fall_def *", lib.snow_fall_def_default()))
    return tuple(k for k in base if any(_preset_values(n)[k] != base[k] for n in PRESETS))


_PRESET_FIELDS = _preset_fields()


def fall_preset(name):
    """The parameters of a named preset ("calm": thesis Fig. 3, "storm": Fig. 4)
    as keyword arguments for fall(), Snowfall() and fall_animation()."""
    values = _preset_values(name)
    return {k: values[k] for k in _PRESET_FIELDS}


def _vec3(value, name):
    v = tuple(float(x) for x in value)
    if len(v) != 3:
        raise SnowValueError(f"{name} must have 3 components (x, y, z), got {len(v)}")
    return v


def _vortex_array(fixed_vortices):
    """[(centre, axis, radius, omega)] or dicts with those keys -> snow_vortex[]."""
    items = list(fixed_vortices)
    arr = ffi.new("snow_vortex[]", max(len(items), 1))
    for i, v in enumerate(items):
        if isinstance(v, dict):
            v = (v["centre"], v["axis"], v["radius"], v["omega"])
        centre, axis, radius, omega = v
        arr[i].centre = list(_vec3(centre, f"fixed_vortices[{i}].centre"))
        arr[i].axis = list(_vec3(axis, f"fixed_vortices[{i}].axis"))
        arr[i].radius, arr[i].omega, arr[i].fixed = float(radius), float(omega), 1
    return arr, len(items)


def _make_def(params):
    """The C def of fall()'s keywords, and the vortex array it points to
    (keep it alive until snow_fall_create has copied it)."""
    params = dict(params)
    d = ffi.new("snow_fall_def *", lib.snow_fall_def_default())
    fixed, count = _vortex_array(params.pop("fixed_vortices", ()))
    for name, switch in (("start", "use_start"), ("velocity", "use_velocity")):
        if name in params:
            value = params.pop(name)
            params.setdefault(switch, value is not None)
            if value is not None:
                params[name] = _vec3(value, name)
    if "wind" in params:
        params["wind"] = _vec3(params["wind"], "wind")
    _params.apply("fall", d, params, "fall")
    d.fixed, d.fixed_count = fixed, count
    return d, fixed


def _array(pointer, count, ctype, dtype, shape):
    """A copy of `count` C elements (the C memory changes on the next step)."""
    if count == 0 or pointer == ffi.NULL:
        return np.zeros(shape, dtype=dtype)
    return np.frombuffer(ffi.buffer(pointer, count * ffi.sizeof(ctype)), dtype=dtype).reshape(shape).copy()


@dataclass
class FallResult:
    """State after a snowfall run (arrays are copies; positions in metres)."""

    position: np.ndarray            # float64 [n, 3]
    velocity: np.ndarray            # float64 [n, 3], m/s; 0 for landed flakes
    state: np.ndarray               # uint8 [n]: FALLING, LANDED, LOST
    landing_position: np.ndarray    # float64 [m, 3]: where each landing happened
    landing_spawn: np.ndarray       # float64 [m, 3]: where that flake had been spawned
    landing_step: np.ndarray        # int64 [m]
    lost: int                       # flakes that left the grid so far
    velocity_variance: float        # horizontal, falling flakes, m^2/s^2
    drift_rms: float                # horizontal spawn-to-landing drift, m
    vortices: dict = field(default_factory=dict)  # centre, axis [k, 3]; radius, omega, fixed [k]

    @property
    def landed(self):
        return self.state == LANDED


class Snowfall:
    """A snowfall simulation on a scene, stepped from Python.

    Takes the keyword arguments of fall(). The scene must stay unchanged
    while the simulation lives (its solids are read at every step; each
    advance() checks the material codes first). The simulation keeps the
    grid alive: it still runs after scene.close(), only store() then
    refuses. Its calls take the scene's lock (one thread at a time).
    `progress` (see libsnow._progress) reports every advance(); Ctrl-C stops
    it after the step under way and raises KeyboardInterrupt, the
    simulation keeping the steps done.
    """

    def __init__(self, scene, progress=None, **params):
        self._scene = scene
        # The grid is read at every step: hold it (not only the Scene, which
        # close() empties) for as long as the simulation lives.
        self._handle = scene._live_handle()
        self._progress = Progress(progress)
        d, keep = _make_def(params)
        d.progress = self._progress.hook[0]
        out = ffi.new("snow_fall **")
        with self._handle.use() as grid:
            check(lib.snow_fall_create(grid, d, out))
        del keep  # create copied the fixed vortices
        self._ptr = ffi.gc(out[0], lib.snow_fall_free)
        self._steps_default = d.steps

    def _locked(self):
        return self._handle.use()

    def advance(self, steps=None):
        """Takes `steps` steps (default: the `steps` parameter)."""
        steps = self._steps_default if steps is None else steps
        with self._locked(), self._progress as p:
            p.check(lib.snow_fall_advance(self._ptr, int(steps)))
        return self

    @property
    def step(self):
        return lib.snow_fall_step_count(self._ptr)

    @property
    def time(self):
        return lib.snow_fall_time(self._ptr)

    @property
    def position(self):
        with self._locked():
            n = lib.snow_fall_flake_count(self._ptr)
            return _array(lib.snow_fall_positions(self._ptr), 3 * n, "double", np.float64, (n, 3))

    @property
    def velocity(self):
        with self._locked():
            n = lib.snow_fall_flake_count(self._ptr)
            return _array(lib.snow_fall_velocities(self._ptr), 3 * n, "double", np.float64, (n, 3))

    @property
    def state(self):
        with self._locked():
            n = lib.snow_fall_flake_count(self._ptr)
            return _array(lib.snow_fall_states(self._ptr), n, "uint8_t", np.uint8, (n,))

    def wind(self, point):
        """Air velocity u(p) in m/s at a point (metres, scene frame)."""
        u = ffi.new("double[3]")
        with self._locked():
            lib.snow_fall_wind(self._ptr, list(_vec3(point, "point")), u)
        return np.array(list(u))

    def vortices(self):
        with self._locked():
            count = lib.snow_fall_vortices(self._ptr, ffi.NULL, 0)
            buf = ffi.new("snow_vortex[]", max(count, 1))
            lib.snow_fall_vortices(self._ptr, buf, count)
        return {
            "centre": np.array([list(buf[i].centre) for i in range(count)]).reshape(count, 3),
            "axis": np.array([list(buf[i].axis) for i in range(count)]).reshape(count, 3),
            "radius": np.array([buf[i].radius for i in range(count)]),
            "omega": np.array([buf[i].omega for i in range(count)]),
            "fixed": np.array([buf[i].fixed for i in range(count)], dtype=np.uint8),
        }

    def result(self):
        with self._locked():
            return self._result()

    def _result(self):
        m = lib.snow_fall_landing_count(self._ptr)
        var, drift = ffi.new("double *"), ffi.new("double *")
        lib.snow_fall_summary(self._ptr, var, drift)
        return FallResult(
            position=self.position, velocity=self.velocity, state=self.state,
            landing_position=_array(lib.snow_fall_landing_positions(self._ptr), 3 * m, "double", np.float64, (m, 3)),
            landing_spawn=_array(lib.snow_fall_landing_spawns(self._ptr), 3 * m, "double", np.float64, (m, 3)),
            landing_step=_array(lib.snow_fall_landing_steps(self._ptr), m, "int64_t", np.int64, (m,)),
            lost=int(lib.snow_fall_lost_count(self._ptr)), velocity_variance=var[0], drift_rms=drift[0],
            vortices=self.vortices())

    def store(self, wall_time_s=0.0):
        """Writes /flakes, /landings, /vortices, the history entry and the clock into the scene."""
        with self._locked(), self._scene._use("fall") as grid:
            check(lib.snow_fall_store(self._ptr, grid, float(wall_time_s)))


def fall(scene, *, store=True, progress=None, **params) -> "FallResult":
    """Lets `flakes` flakes fall for `steps` steps of `dt` seconds on `scene`.

    M dv/dt = C (u(x) - v) + f_r + M g with M = mass (kg), C = drag (kg/s),
    f_r a random force of std random_force / sqrt(dt) per step; u is the
    laminar `wind` (m/s; wind_profile "log" scales its horizontal part by
    ln(h/roughness)/ln(reference_height/roughness)) plus `vortices` Rankine
    vortices that are born, grow, decay, die and drift, plus fixed_vortices
    [(centre, axis, radius, omega)]. start / velocity: every flake starts
    there / so instead of at random / with the local wind plus terminal fall.
    integrator: euler (refused beyond dt = 2M/C unless allow_unstable),
    semi-implicit, exponential or rk4. With `store` the state, a history
    entry and the clock go into the scene. Returns a FallResult.
    progress: see libsnow._progress; after Ctrl-C (KeyboardInterrupt) the
    scene is unchanged.
    """
    sim = Snowfall(scene, progress=progress, **params)
    started = time.perf_counter()
    sim.advance()
    if store:
        sim.store(time.perf_counter() - started)
    return sim.result()


def defaults():
    """{parameter: value} of the C defaults (snow_fall_def_default)."""
    return _params.values("fall", ffi.new("snow_fall_def *", lib.snow_fall_def_default()))


# fall()'s keywords from the table; start and velocity default to None (not used).
fall.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY,
                         default=None if name in ("start", "velocity") else value)
       for name, value in defaults().items()]
    + [inspect.Parameter("fixed_vortices", inspect.Parameter.KEYWORD_ONLY, default=()),
       inspect.Parameter("store", inspect.Parameter.KEYWORD_ONLY, default=True),
       inspect.Parameter("progress", inspect.Parameter.KEYWORD_ONLY, default=None)],
    return_annotation="FallResult")
fall.__doc__ += "\nKeyword parameters (C snow_fall_def, its table):\n" + _params.doc("fall") + "\n"


# Samples along a flake's motion streak in an animation frame.
_STREAK_TAPS = 6


def _projector(shape_zyx, azimuth, elevation, width, height):
    """World (voxel units, x/y/z) -> pixel (column, row) and depth, matching
    libsnow.preview.shade's orthographic camera for the same arguments."""
    from .preview import _view_frame

    centre, view, right, up, upp = _view_frame(shape_zyx, azimuth, elevation, width, height)
    toward_camera = -view

    def project(points):
        q = points - centre
        return (q @ right / upp + width / 2.0 - 0.5, height / 2.0 - q @ up / upp - 0.5, q @ view)

    return project, toward_camera


def _visible(solid, points, toward_camera):
    """True for points (voxel units) with no solid voxel between them and the camera."""
    n = np.array(solid.shape[::-1])
    steps = int(np.ceil(np.linalg.norm(n) / 0.5)) + 1
    visible = np.ones(len(points), dtype=bool)
    for k in range(1, steps):
        p = points + (0.5 * k) * toward_camera
        cell = np.floor(p).astype(np.int64)
        inside = np.all((cell >= 0) & (cell < n), axis=1)
        if not inside.any():
            break
        idx = np.flatnonzero(inside & visible)
        c = cell[idx]
        visible[idx[solid[c[:, 2], c[:, 1], c[:, 0]]]] = False
    return visible


def _draw_flakes(background, project, solid, points, weights):
    """Depth-cued dots (nearer: brighter, larger) at `points` with `weights` in (0, 1]."""
    image = background.astype(np.float32)
    height, width = image.shape[:2]
    col, row, depth = project(points)
    span = max(float(np.linalg.norm(solid.shape)), 1.0)
    near = np.clip(0.5 - depth / span, 0.0, 1.0)          # 1 nearest the camera, 0 farthest
    order = np.argsort(-depth)                              # far first, near drawn over
    col, row, near, weights = col[order], row[order], near[order], weights[order]
    for dx, dy, weight in ((0, 0, 1.0), (1, 0, 0.55), (-1, 0, 0.55), (0, 1, 0.55), (0, -1, 0.55)):
        big = near > 0.35 if (dx or dy) else np.ones_like(near, dtype=bool)
        c = np.round(col[big]).astype(np.int64) + dx
        r = np.round(row[big]).astype(np.int64) + dy
        ok = (c >= 0) & (c < width) & (r >= 0) & (r < height)
        alpha = (weight * weights[big][ok] * (0.35 + 0.65 * near[big][ok]))[:, None]
        px = image[r[ok], c[ok]]
        image[r[ok], c[ok]] = px + alpha * (255.0 - px)
    return np.clip(image + 0.5, 0, 255).astype(np.uint8)


def fall_animation(scene, path, *, frames=48, steps_per_frame=5, width=480, height=360, azimuth=200.0,
                   elevation=12.0, fps=15, shutter=0.03, **params):
    """Writes a GIF of falling flakes over a shaded preview of `scene`.

    Depth-cued points (nearer: brighter and larger; hidden behind solids)
    with a motion streak back along the velocity over `shutter` seconds, so
    a still frame shows how the flakes move; one frame every
    `steps_per_frame` steps; `params` are those of fall()
    (its `steps` is ignored: frames * steps_per_frame steps are taken). The
    scene is not changed. Returns the FallResult of the last frame.
    """
    from PIL import Image

    from .preview import shade

    params.pop("steps", None)
    sim = Snowfall(scene, **params)
    material = scene.material
    solid = material != 0
    background = shade(material, width=width, height=height, azimuth=azimuth, elevation=elevation)
    project, toward_camera = _projector(material.shape, azimuth, elevation, width, height)
    origin, d = np.array(scene.origin), scene.voxel_size
    pictures = []
    for f in range(frames):
        if f:
            sim.advance(steps_per_frame)
        keep = sim.state != LOST
        p, v = sim.position[keep], sim.velocity[keep]
        seen = _visible(solid, (p - origin) / d, toward_camera)  # the streak follows its head
        p, v = p[seen], v[seen]
        taps = np.linspace(0.0, 1.0, _STREAK_TAPS)
        points = np.concatenate([(p - t * shutter * v - origin) / d for t in taps])
        weights = np.repeat(1.0 - 0.7 * taps, len(p))
        pictures.append(Image.fromarray(_draw_flakes(background, project, solid, points, weights)))
    pictures[0].save(path, save_all=True, append_images=pictures[1:], duration=int(round(1000 / fps)), loop=0)
    return sim.result()

