"""Scene: a voxel grid owned by the C library, seen from numpy without copies."""
import os

import numpy as np

from ._errors import SnowValueError, check
from ._ffi import ffi, lib

AIR, SNOW, OBJECT, GROUND = lib.SNOW_AIR, lib.SNOW_SNOW, lib.SNOW_OBJECT, lib.SNOW_GROUND


class _Handle:
    """Owns one snow_grid*; freed when the Scene and every view of it are gone."""

    def __init__(self, ptr):
        self.ptr = ffi.gc(ptr, lib.snow_grid_free)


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
    d = lib.snow_mesh_def_default()
    ups = {"y": lib.SNOW_MESH_UP_Y, "z": lib.SNOW_MESH_UP_Z}
    materials = {"object": OBJECT, "ground": GROUND}
    if options["up"] not in ups:
        raise SnowValueError(f"up: {options['up']!r}, allowed 'y' or 'z'")
    if options["material"] not in materials:
        raise SnowValueError(f"material: {options['material']!r}, allowed 'object' or 'ground'")
    d.up, d.material, d.scale = ups[options["up"]], materials[options["material"]], options["scale"]
    d.temperature = float("nan") if options["temperature"] is None else options["temperature"]
    return ffi.new("snow_mesh_def *", d)


def _load_mesh(item, defaults):
    options = dict(defaults)
    if isinstance(item, dict):
        unknown = set(item) - {"source", *defaults}
        if unknown or "source" not in item:
            raise SnowValueError(f"mesh dict: keys {sorted(item)}, expected 'source' and any of {sorted(defaults)}")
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


class Scene:
    """A scene state: materials, optional temperatures and deposit steps, clock, history.

    `material`, `temperature` and `deposit_step` are numpy views of the C
    arrays, indexed [z, y, x]: writes go straight through, nothing is copied.
    """

    def __init__(self, ptr):
        self._handle = _Handle(ptr)

    # ---- making and saving
    @classmethod
    def load(cls, path):
        out = ffi.new("snow_grid **")
        check(lib.snow_grid_load(_fspath(path), ffi.NULL, out))
        return cls(out[0])

    @classmethod
    def builtin(cls, name, size=128, voxel_size=0.02, snow_depth=0):
        d = lib.snow_scene_def_default()
        keep = ffi.new("char[]", name.encode())
        d.name = keep
        d.size, d.voxel_size, d.snow_depth = size, voxel_size, snow_depth
        out = ffi.new("snow_grid **")
        check(lib.snow_scene_build(ffi.new("snow_scene_def *", d), out))
        return cls(out[0])

    @classmethod
    def from_arrays(cls, material, voxel_size=0.02, origin=(0.0, 0.0, 0.0), temperature=None,
                    deposit_step=None):
        """A new scene holding a copy of `material` (uint8 [nz, ny, nx]) and,
        if given, of `temperature` (float32) and `deposit_step` (uint32)."""
        material = _require(material, np.uint8, None, "material")
        if material.ndim != 3:
            raise SnowValueError(f"material: rank {material.ndim}, expected 3 ([nz, ny, nx])")
        scene = cls(_new_grid(material.shape, voxel_size, origin))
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
    def from_mesh(cls, mesh, size=128, voxel_size=None, margin=None, ground="auto", snow_depth=0, up="y",
                  scale=1.0, material="object", temperature=None):
        """A scene from polygon models (docs/mesh.md), the same call as `snowtool scene --mesh`.

        `mesh`: a model file path (OBJ, PLY, STL, glTF/GLB), a (vertices [n, 3], triangles [m, 3]) pair,
        or a list of those; a list item may also be a dict {"source": ..., "up": ..., "scale": ...,
        "material": ..., "temperature": ...} overriding the per-mesh keywords for that mesh.
        `up` "y" (glTF's axis, the default) or "z"; `size`: voxels along the longest edge unless
        `voxel_size` (m) is given; `margin` m of air beside and above (None: automatic);
        `ground` "auto" or "none"; `material` "object" or "ground"; `temperature` in C or None."""
        items = mesh if isinstance(mesh, list) else [mesh]
        if not items:
            raise SnowValueError("from_mesh: no mesh given")
        defaults = {"up": up, "scale": scale, "material": material, "temperature": temperature}
        meshes = [_load_mesh(item, defaults) for item in items]
        if ground not in ("auto", "none"):
            raise SnowValueError(f"ground: {ground!r}, allowed 'auto' or 'none'")
        d = lib.snow_mesh_scene_def_default()
        d.size = size
        d.voxel_size = 0.0 if voxel_size is None else voxel_size
        d.margin = -1.0 if margin is None else margin
        d.ground = lib.SNOW_MESH_GROUND_AUTO if ground == "auto" else lib.SNOW_MESH_GROUND_NONE
        d.snow_depth = snow_depth
        array = ffi.new("snow_mesh *[]", [m.ptr for m in meshes])
        out = ffi.new("snow_grid **")
        check(lib.snow_mesh_scene_build(ffi.new("snow_mesh_scene_def *", d), array, len(meshes), out))
        return cls(out[0])

    def lay_snow(self, depth):
        """Lays `depth` voxels of snow on every solid surface open to the sky (snow_grid_lay_snow)."""
        check(lib.snow_grid_lay_snow(self._ptr, depth))

    def save(self, path):
        check(lib.snow_grid_save(self._ptr, _fspath(path)))

    def copy(self):
        out = ffi.new("snow_grid **")
        check(lib.snow_grid_clone(self._ptr, out))
        return Scene(out[0])

    def close(self):
        """Lets go of the grid; its memory is freed once no view of it remains."""
        self._handle = None

    # ---- arrays
    @property
    def _ptr(self):
        if self._handle is None:
            raise SnowValueError("the scene was closed")
        return self._handle.ptr

    def _view(self, pointer, typestr):
        if pointer == ffi.NULL:
            return None
        address = int(ffi.cast("uintptr_t", pointer))
        return np.asarray(_View(self._handle, address, self.shape, typestr))

    @property
    def material(self):
        return self._view(lib.snow_grid_material(self._ptr), "|u1")

    @property
    def temperature(self):
        """float32 [z, y, x] in degrees C, or None until add_temperature()."""
        return self._view(lib.snow_grid_temperature(self._ptr), "<f4")

    @property
    def deposit_step(self):
        """uint32 [z, y, x], or None until add_deposit_step()."""
        return self._view(lib.snow_grid_deposit_step(self._ptr), "<u4")

    def add_temperature(self, fill=0.0):
        check(lib.snow_grid_add_temperature(self._ptr, fill))
        return self.temperature

    def add_deposit_step(self):
        check(lib.snow_grid_add_deposit_step(self._ptr))
        return self.deposit_step

    # ---- geometry and clock
    @property
    def shape(self):
        n = ffi.new("int[3]")
        lib.snow_grid_shape(self._ptr, n + 0, n + 1, n + 2)
        return (n[2], n[1], n[0])

    @property
    def voxel_size(self):
        return lib.snow_grid_voxel_size(self._ptr)

    @property
    def origin(self):
        o = ffi.new("double[3]")
        lib.snow_grid_origin(self._ptr, o)
        return tuple(o)

    @property
    def time(self):
        return lib.snow_grid_time(self._ptr)

    @time.setter
    def time(self, value):
        check(lib.snow_grid_set_clock(self._ptr, value, self.step))

    @property
    def step(self):
        return lib.snow_grid_step(self._ptr)

    @step.setter
    def step(self, value):
        check(lib.snow_grid_set_clock(self._ptr, self.time, value))

    def counts(self):
        """Voxels per material: {'air': n, 'snow': n, 'object': n, 'ground': n}."""
        c = ffi.new("int64_t[4]")
        lib.snow_grid_count_materials(self._ptr, c)
        return dict(zip(("air", "snow", "object", "ground"), (int(v) for v in c)))

    @property
    def history(self):
        """[(name, {key: value})] in the order the stages ran."""
        entries = []
        for i in range(lib.snow_grid_history_count(self._ptr)):
            e = lib.snow_grid_history_entry(self._ptr, i)
            attrs = {}
            for k in range(lib.snow_history_attr_count(e)):
                key = ffi.string(lib.snow_history_attr_key(e, k)).decode()
                kind = lib.snow_history_attr_type(e, k)
                if kind == lib.SNOW_ATTR_INT:
                    attrs[key] = int(lib.snow_history_attr_int(e, k))
                elif kind == lib.SNOW_ATTR_STRING:
                    attrs[key] = ffi.string(lib.snow_history_attr_string(e, k)).decode()
                else:
                    n = lib.snow_history_attr_doubles(e, k, ffi.NULL, 0)
                    buf = ffi.new("double[]", n)
                    lib.snow_history_attr_doubles(e, k, buf, n)
                    attrs[key] = buf[0] if n == 1 else list(buf)
            entries.append((ffi.string(lib.snow_history_name(e)).decode(), attrs))
        return entries

    def preview(self, path, **kwargs):
        """Writes a shaded view of the voxels (libsnow.preview) to `path`."""
        from .preview import save_preview

        save_preview(self.material, path, **kwargs)

    def __repr__(self):
        nz, ny, nx = self.shape
        return f"<libsnow.Scene {nx}x{ny}x{nz} voxels of {self.voxel_size} m, step {self.step}>"
