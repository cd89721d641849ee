"""Scene: a voxel grid owned by the C library, seen from numpy without copies.

Lifetime and threads (docs/api.md, "Python: lifetime, validation, threads"):
the grid is freed when the Scene, every numpy view of it and every object
using it (a Snowfall, a running melt) are gone; calls on one Scene take its
lock, so threads sharing a Scene run one call at a time.
"""
import contextlib
import functools
import inspect
import os
import threading
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _params
from ._errors import SnowStateError, SnowValueError, check
from ._ffi import ffi, lib

AIR, SNOW, OBJECT, GROUND = lib.SNOW_AIR, lib.SNOW_SNOW, lib.SNOW_OBJECT, lib.SNOW_GROUND


class _Handle:
    """Owns one snow_grid*; freed when the Scene, every view of it and every
    object holding this handle are gone.

    `lock` serialises the C calls on the grid (reentrant, so a callback may
    read the scene it was given); `stage` names the stage that runs on the
    grid, so that a second one started from its callback is refused instead
    of changing the grid under it."""

    def __init__(self, ptr):
        self.ptr = ffi.gc(ptr, lib.snow_grid_free)
        self.lock = threading.RLock()
        self.stage = None

    @contextlib.contextmanager
    def use(self, stage=None):
        """Holds the lock; with `stage`, marks the grid busy with that stage."""
        with self.lock:
            if stage is not None and self.stage is not None:
                raise SnowStateError(
                    f"{stage}: the scene is busy with {self.stage}, which called back into it; "
                    f"run {stage} after {self.stage} returns, or on scene.copy()")
            if stage is not None:
                self.stage = stage
            try:
                yield self.ptr
            finally:
                if stage is not None:
                    self.stage = None


class _View:
    """Exposes C memory through the array interface while keeping its grid alive."""

    def __init__(self, handle, address, shape, typestr):
        self.handle = handle
        self.__array_interface__ = {
            "data": (address, False),
            "shape": shape,
            "typestr": typestr,
            "version": 3,
        }


def holds_scene(function):
    """Decorator: `function(scene, ...)` runs holding the scene's lock (the
    threading contract of a Scene, docs/api.md), which also keeps its grid
    alive for the call."""
    @functools.wraps(function)
    def locked(scene, *args, **kwargs):
        with scene._use():
            return function(scene, *args, **kwargs)
    return locked


def _text(pointer):
    return ffi.string(pointer).decode("utf-8", "replace")


def _fspath(path):
    return os.fsencode(os.fspath(path))


def _new_grid(shape, voxel_size, origin):
    nz, ny, nx = shape
    d = lib.snow_grid_def_default()
    d.nx, d.ny, d.nz = nx, ny, nz
    d.voxel_size = voxel_size
    d.origin = list(origin)
    out = ffi.new("snow_grid **")
    check(lib.snow_grid_create(ffi.new("snow_grid_def *", d), out))
    return out[0]


def _origin(origin):
    try:
        o = tuple(float(v) for v in origin)
    except TypeError:
        raise SnowValueError(f"origin {origin!r} must be 3 numbers (x, y, z) in metres") from None
    if len(o) != 3:
        raise SnowValueError(f"origin must have 3 components (x, y, z) in metres, got {len(o)}")
    return o


def _require(array, dtype, shape, name):
    array = np.asarray(array)
    if array.dtype != dtype:
        raise SnowValueError(f"{name}: dtype {array.dtype}, expected {np.dtype(dtype)}")
    if shape is not None and array.shape != shape:
        raise SnowValueError(f"{name}: shape {array.shape}, expected {shape} ([nz, ny, nx])")
    return np.ascontiguousarray(array)


class _Mesh:
    """Owns one snow_mesh*."""

    def __init__(self, ptr):
        self.ptr = ffi.gc(ptr, lib.snow_mesh_free)


def _mesh_def(options):
    """snow_mesh_def of the per-mesh keywords (temperature None: none)."""
    d = ffi.new("snow_mesh_def *", lib.snow_mesh_def_default())
    options = dict(options)
    if options.get("temperature", 0.0) is None:
        options["temperature"] = float("nan")
    _params.apply("mesh", d, options, "Scene.from_mesh")
    return d


def _load_mesh(item, defaults):
    options = dict(defaults)
    if isinstance(item, dict):
        unknown = set(item) - {"source", *MESH_PARAMETERS}
        if unknown or "source" not in item:
            raise SnowValueError(f"mesh dict: keys {sorted(item)}, expected 'source' and any of {sorted(MESH_PARAMETERS)}")
        options.update({k: v for k, v in item.items() if k != "source"})
        item = item["source"]
    d = _mesh_def(options)
    out = ffi.new("snow_mesh **")
    if isinstance(item, (tuple, list)):
        if len(item) != 2:
            raise SnowValueError("a mesh given as arrays is a (vertices, triangles) pair")
        vertices = np.ascontiguousarray(item[0], dtype=np.float64)
        triangles = np.asarray(item[1])
        if triangles.dtype.kind not in "iu":
            raise SnowValueError(f"triangles: dtype {triangles.dtype}, expected integers")
        triangles = np.ascontiguousarray(triangles, dtype=np.int32)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise SnowValueError(f"vertices: shape {vertices.shape}, expected [n, 3]")
        if triangles.ndim != 2 or triangles.shape[1] != 3:
            raise SnowValueError(f"triangles: shape {triangles.shape}, expected [m, 3]")
        check(lib.snow_mesh_from_arrays(ffi.from_buffer("double[]", vertices), len(vertices),
                                        ffi.from_buffer("int32_t[]", triangles), len(triangles),
                                        b"arrays", d, out))
    else:
        check(lib.snow_mesh_load(_fspath(item), d, out))
    return _Mesh(out[0])


PathLike = Union[str, bytes, "os.PathLike[str]"]

# Scene.builtin's keywords, in table order (name is its positional argument).
SCENE_PARAMETERS = tuple(n for n in _params.names("scene") if n != "name")
# Scene.from_mesh's keywords: the mesh scene's and, for every mesh, the mesh's.
MESH_SCENE_PARAMETERS = _params.names("mesh_scene")
MESH_PARAMETERS = _params.names("mesh")


class Scene:
    """A scene state: materials, optional temperatures and deposit steps, clock, history.

    `material`, `temperature` and `deposit_step` are numpy views of the C
    arrays, indexed [z, y, x]: writes go straight through, nothing is copied.
    Every stage, copy() and save() first checks what such writes may have
    broken (material codes 0..3, finite temperatures) and names the array.
    Make one with Scene.builtin, Scene.load or Scene.from_arrays; ``with
    Scene.load(path) as s:`` closes it at the end of the block;
    ``np.asarray(scene)`` is the material view; ``a == b`` compares states.
    """

    def __init__(self, ptr):
        """Wraps a C ``snow_grid *`` (taking ownership); users call the class methods."""
        if not (isinstance(ptr, ffi.CData) and ffi.typeof(ptr) is ffi.typeof("snow_grid *")):
            raise TypeError(f"Scene() takes a C snow_grid pointer, not {type(ptr).__name__}; make a scene with "
                            "Scene.from_arrays(material, ...), Scene.builtin(name, ...) or Scene.load(path)")
        self._handle = _Handle(ptr)

    # ---- making and saving
    @classmethod
    def load(cls, path: PathLike, contained: bool = True) -> "Scene":
        """Reads a libsnow scene file (docs/format.md). `contained`: a child process reads it first, so
        a file that crashes HDF5 raises SnowFormatError instead of killing Python (docs/security.md,
        "Contained loads"); False loads in this process only: for trusted files, 1.2-1.7x faster."""
        out = ffi.new("snow_grid **")
        if contained:
            check(lib.snow_grid_load_contained(_fspath(path), ffi.NULL, ffi.NULL, out))
        else:
            check(lib.snow_grid_load(_fspath(path), ffi.NULL, out))
        return cls(out[0])

    @classmethod
    def builtin(cls, name: str, **params) -> "Scene":
        """A built-in scene (libsnow.builtin_scenes()) on a size^3 grid of `voxel_size` m voxels, with
        `snow_depth` voxels of snow on every upward surface open to the sky (docs/scenes.md).

        Keyword parameters (C snow_scene_def, its table):
        """
        d = ffi.new("snow_scene_def *", lib.snow_scene_def_default())
        keep = ffi.new("char[]", name.encode())
        d.name = keep
        _params.apply("scene", d, params, "Scene.builtin")
        out = ffi.new("snow_grid **")
        check(lib.snow_scene_build(d, out))
        return cls(out[0])

    @classmethod
    def from_arrays(cls, material: np.ndarray, voxel_size: float = 0.02,
                    origin: Sequence[float] = (0.0, 0.0, 0.0), temperature: Optional[np.ndarray] = None,
                    deposit_step: Optional[np.ndarray] = None) -> "Scene":
        """A new scene holding a copy of `material` (uint8 [nz, ny, nx]) and,
        if given, of `temperature` (float32) and `deposit_step` (uint32)."""
        material = _require(material, np.uint8, None, "material")
        if material.ndim != 3:
            raise SnowValueError(f"material: rank {material.ndim}, expected 3 ([nz, ny, nx])")
        scene = cls(_new_grid(material.shape, voxel_size, _origin(origin)))
        scene.material[...] = material
        if temperature is not None:
            temperature = _require(temperature, np.float32, material.shape, "temperature")
            scene.add_temperature()
            scene.temperature[...] = temperature
        if deposit_step is not None:
            deposit_step = _require(deposit_step, np.uint32, material.shape, "deposit_step")
            scene.add_deposit_step()
            scene.deposit_step[...] = deposit_step
        check(lib.snow_grid_validate(scene._ptr))
        entry = ffi.new("snow_history_entry **")
        check(lib.snow_grid_history_append(scene._ptr, b"arrays", entry))
        check(lib.snow_history_set_doubles(entry[0], b"voxel_size", 1, [voxel_size]))
        return scene

    @classmethod
    def from_mesh(cls, mesh, **params) -> "Scene":
        """A scene from polygon models (docs/mesh.md), the same call as `snowtool scene --mesh`.

        `mesh`: a model file path (OBJ, PLY, STL, glTF/GLB), a (vertices [n, 3], triangles [m, 3]) pair,
        or a list of those; a list item may also be a dict {"source": ..., "up": ..., "scale": ...,
        "material": ..., "temperature": ...} overriding the per-mesh keywords for that mesh.
        `up` "y" (glTF's axis, the default) or "z"; `size`: voxels along the longest edge unless
        `voxel_size` (m) is given; `margin` m of air beside and above (None: automatic);
        `ground` "auto" or "none"; `material` "object" or "ground"; `temperature` in C or None.

        Keyword parameters (C snow_mesh_scene_def and, per mesh, snow_mesh_def, their tables):
        """
        items = mesh if isinstance(mesh, list) else [mesh]
        if not items:
            raise SnowValueError("from_mesh: no mesh given")
        defaults = {k: v for k, v in params.items() if k in MESH_PARAMETERS}
        scene_params = {k: v for k, v in params.items() if k not in MESH_PARAMETERS}
        meshes = [_load_mesh(item, defaults) for item in items]
        if scene_params.get("voxel_size", 0.0) is None:
            scene_params["voxel_size"] = 0.0
        if scene_params.get("margin", 0.0) is None:
            scene_params["margin"] = -1.0
        d = ffi.new("snow_mesh_scene_def *", lib.snow_mesh_scene_def_default())
        _params.apply("mesh_scene", d, scene_params, "Scene.from_mesh")
        array = ffi.new("snow_mesh *[]", [m.ptr for m in meshes])
        out = ffi.new("snow_grid **")
        check(lib.snow_mesh_scene_build(d, array, len(meshes), out))
        return cls(out[0])

    def lay_snow(self, depth: int) -> None:
        """Lays `depth` voxels of snow on every solid surface open to the sky (snow_grid_lay_snow)."""
        with self._use("lay_snow") as ptr:
            check(lib.snow_grid_lay_snow(ptr, depth))

    def save(self, path: PathLike) -> None:
        """Writes the scene file atomically (a temporary file renamed over `path`)."""
        with self._use() as ptr:
            check(lib.snow_grid_save(ptr, _fspath(path)))

    def copy(self) -> "Scene":
        """An independent deep copy (arrays, extra arrays, history)."""
        out = ffi.new("snow_grid **")
        with self._use() as ptr:
            check(lib.snow_grid_clone(ptr, out))
        return Scene(out[0])

    def close(self) -> None:
        """Lets go of the grid; its memory is freed once no view of it and no
        object using it (a Snowfall, a running melt) remains. A call running
        in another thread finishes first. Every later call raises
        SnowValueError."""
        handle = self._handle
        if handle is None:
            return
        with handle.lock:
            self._handle = None

    # ---- arrays
    def _live_handle(self):
        handle = self._handle
        if handle is None:
            # ValueError, as for an operation on a closed Python file.
            raise SnowValueError("the scene was closed")
        return handle

    def _use(self, stage=None):
        """`with scene._use("melt") as ptr:` holds the scene's lock (and,
        with a stage, marks it busy) and keeps the grid alive for the block."""
        return self._live_handle().use(stage)

    @property
    def _ptr(self):
        return self._live_handle().ptr

    def _view(self, pointer, typestr):
        if pointer == ffi.NULL:
            return None
        address = int(ffi.cast("uintptr_t", pointer))
        return np.asarray(_View(self._handle, address, self.shape, typestr))

    @property
    def material(self) -> np.ndarray:
        """uint8 [z, y, x]: AIR, SNOW, OBJECT or GROUND per voxel (a view, writable)."""
        return self._view(lib.snow_grid_material(self._ptr), "|u1")

    @property
    def temperature(self) -> Optional[np.ndarray]:
        """float32 [z, y, x] in degrees C, or None until add_temperature()."""
        return self._view(lib.snow_grid_temperature(self._ptr), "<f4")

    @property
    def deposit_step(self) -> Optional[np.ndarray]:
        """uint32 [z, y, x], or None until add_deposit_step()."""
        return self._view(lib.snow_grid_deposit_step(self._ptr), "<u4")

    def add_temperature(self, fill: float = 0.0) -> np.ndarray:
        """Adds the temperature array (every voxel `fill` degrees C) if missing; returns its view."""
        with self._use() as ptr:
            check(lib.snow_grid_add_temperature(ptr, fill))
        return self.temperature

    def add_deposit_step(self) -> np.ndarray:
        """Adds the deposit-step array (zeros) if missing; returns its view."""
        with self._use() as ptr:
            check(lib.snow_grid_add_deposit_step(ptr))
        return self.deposit_step

    # ---- geometry and clock
    @property
    def shape(self) -> Tuple[int, int, int]:
        """(nz, ny, nx), the shape of every voxel array."""
        n = ffi.new("int[3]")
        lib.snow_grid_shape(self._ptr, n + 0, n + 1, n + 2)
        return (n[2], n[1], n[0])

    @property
    def voxel_size(self) -> float:
        """Voxel edge in metres."""
        return lib.snow_grid_voxel_size(self._ptr)

    @property
    def origin(self) -> Tuple[float, float, float]:
        """(x, y, z) in metres of the grid's lowest corner."""
        o = ffi.new("double[3]")
        lib.snow_grid_origin(self._ptr, o)
        return tuple(o)

    @property
    def time(self) -> float:
        """The scene clock in seconds (advanced by the stages)."""
        return lib.snow_grid_time(self._ptr)

    @time.setter
    def time(self, value: float) -> None:
        with self._use() as ptr:
            check(lib.snow_grid_set_clock(ptr, value, lib.snow_grid_step(ptr)))

    @property
    def step(self) -> int:
        """The scene's step counter (deposit steps and melt steps count on it)."""
        return lib.snow_grid_step(self._ptr)

    @step.setter
    def step(self, value: int) -> None:
        with self._use() as ptr:
            check(lib.snow_grid_set_clock(ptr, lib.snow_grid_time(ptr), value))

    def counts(self) -> Dict[str, int]:
        """Voxels per material: {'air': n, 'snow': n, 'object': n, 'ground': n}.
        Raises SnowFormatError if a code outside 0..3 was written through the view."""
        c = ffi.new("int64_t[4]")
        with self._use() as ptr:
            check(lib.snow_grid_validate(ptr))
            lib.snow_grid_count_materials(ptr, c)
        return dict(zip(("air", "snow", "object", "ground"), (int(v) for v in c)))

    @property
    def history(self) -> List[Tuple[str, Dict[str, object]]]:
        """[(name, {key: value})] in the order the stages ran. Names, keys and
        strings that are not UTF-8 (a file may hold any bytes) are decoded
        with U+FFFD for each bad byte."""
        entries = []
        with self._use() as ptr:
            for i in range(lib.snow_grid_history_count(ptr)):
                e = lib.snow_grid_history_entry(ptr, i)
                attrs = {}
                for k in range(lib.snow_history_attr_count(e)):
                    key = _text(lib.snow_history_attr_key(e, k))
                    kind = lib.snow_history_attr_type(e, k)
                    if kind == lib.SNOW_ATTR_INT:
                        attrs[key] = int(lib.snow_history_attr_int(e, k))
                    elif kind == lib.SNOW_ATTR_STRING:
                        attrs[key] = _text(lib.snow_history_attr_string(e, k))
                    else:
                        n = lib.snow_history_attr_doubles(e, k, ffi.NULL, 0)
                        buf = ffi.new("double[]", n)
                        lib.snow_history_attr_doubles(e, k, buf, n)
                        attrs[key] = buf[0] if n == 1 else list(buf)
                entries.append((_text(lib.snow_history_name(e)), attrs))
        return entries

    def preview(self, path: PathLike, **kwargs) -> None:
        """Writes a shaded view of the voxels (libsnow.preview) to `path`."""
        from .preview import save_preview

        save_preview(self.material, path, **kwargs)

    def __repr__(self) -> str:
        nz, ny, nx = self.shape
        return f"<libsnow.Scene {nx}x{ny}x{nz} voxels of {self.voxel_size} m, step {self.step}>"

    # ---- Python protocols
    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        """The material view (``np.asarray(scene)``); a copy with copy=True or another dtype."""
        m = self.material
        if dtype is not None and np.dtype(dtype) != m.dtype:
            return m.astype(dtype)
        return m.copy() if copy else m

    def _extra_arrays(self):
        """{path: bytes} of the extra arrays (flakes, surface, ...) with their dtype and shape."""
        out = {}
        for i in range(lib.snow_grid_array_count(self._ptr)):
            path = lib.snow_grid_array_path(self._ptr, i)
            dtype, ndim, shape = ffi.new("snow_dtype *"), ffi.new("int *"), ffi.new("int64_t[4]")
            data = lib.snow_grid_array(self._ptr, path, dtype, ndim, shape)
            dims = tuple(shape[k] for k in range(ndim[0]))
            size = lib.snow_dtype_size(dtype[0]) * int(np.prod(dims, dtype=np.int64))
            out[ffi.string(path).decode()] = (int(dtype[0]), dims, bytes(ffi.buffer(data, size)))
        return out

    def __eq__(self, other: object) -> bool:
        """Same state: shape, voxel size, origin, clock, every voxel array and extra
        array, value for value. The history (how each was made, when) is not compared."""
        if not isinstance(other, Scene):
            return NotImplemented
        if (self.shape, self.voxel_size, self.origin, self.time, self.step) != (
                other.shape, other.voxel_size, other.origin, other.time, other.step):
            return False
        for name in ("material", "temperature", "deposit_step"):
            a, b = getattr(self, name), getattr(other, name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return self._extra_arrays() == other._extra_arrays()

    __hash__ = None  # mutable


def _builtin_signature():
    d = _params.values("scene", ffi.new("snow_scene_def *", lib.snow_scene_def_default()))
    return inspect.Signature(
        [inspect.Parameter("cls", inspect.Parameter.POSITIONAL_OR_KEYWORD),
         inspect.Parameter("name", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=str)]
        + [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=d[k]) for k in SCENE_PARAMETERS],
        return_annotation="Scene")


Scene.builtin.__func__.__signature__ = _builtin_signature()
Scene.builtin.__func__.__doc__ += "\n" + _params.doc("scene") + "\n"


def _from_mesh_signature():
    # None: automatic voxel_size (from size), margin and temperature (melt's).
    values = {**_params.values("mesh_scene", ffi.new("snow_mesh_scene_def *", lib.snow_mesh_scene_def_default())),
              **_params.values("mesh", ffi.new("snow_mesh_def *", lib.snow_mesh_def_default()))}
    values.update(voxel_size=None, margin=None, temperature=None)
    return inspect.Signature(
        [inspect.Parameter("cls", inspect.Parameter.POSITIONAL_OR_KEYWORD),
         inspect.Parameter("mesh", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
        + [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=v) for k, v in values.items()],
        return_annotation="Scene")


Scene.from_mesh.__func__.__signature__ = _from_mesh_signature()
Scene.from_mesh.__func__.__doc__ += "\n" + _params.doc("mesh_scene") + "\n" + _params.doc("mesh") + "\n"
