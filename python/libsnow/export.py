"""Snow out to other 3D tools (docs/export.md) from Python.

    import libsnow
    scene = libsnow.Scene.load("lantern_acc.h5")
    v, t, n = libsnow.snow_mesh(scene)        # float32 [nv, 3] m, int32 [nt, 3], float32 [nv, 3]
    libsnow.export(scene, "snow.glb", objects=True)
    libsnow.export(scene, "snow.vdb")
    unit = libsnow.export(scene, "depth.png")  # 16-bit: depth = value * unit (m)
    depth = libsnow.height_map(scene)          # float32 [ny, nx] m, row 0 = south (y = 0)

Everything calls the C library (snow_export_snow_mesh, snow_export, ...), the same
functions snowtool export does. Returned arrays are the library's memory,
not copies; they stay valid as long as any of them is alive. Keywords are
the fields of the C ``snow_export_def``, from its parameter table
(include/snow/snowout.h, snow_export_param): defaults, bounds and units
below (``up=None`` is "default"). snow_mesh, object_mesh and height_map
take the keywords that apply to them.

Parameters:
"""
import inspect

import numpy as np

from . import _params
from ._errors import check
from ._ffi import ffi, lib
from .scene import _fspath, _View

__doc__ += _params.doc("export") + "\n"

PARAMETERS = _params.names("export")
_D = _params.values("export", lib.snow_export_def_default())


def _make_def(params, caller):
    """A snow_export_def from the table's defaults and these keywords."""
    if "up" in params and params["up"] is None:
        params = {**params, "up": "default"}
    d = ffi.new("snow_export_def *", lib.snow_export_def_default())
    _params.apply("export", d, params, caller)
    return d


def _arrays(mesh):
    """numpy views of a snow_export_mesh's arrays; the C mesh is freed with the last one."""
    owner = ffi.gc(mesh, lib.snow_export_mesh_free)
    nv, nt = int(mesh.vertex_count), int(mesh.triangle_count)

    def view(pointer, shape, typestr, dtype):
        if nv == 0 or pointer == ffi.NULL:
            return np.zeros(shape, dtype=dtype)
        return np.asarray(_View(owner, int(ffi.cast("uintptr_t", pointer)), shape, typestr))

    return (view(mesh.vertices, (nv, 3), "<f4", np.float32), view(mesh.triangles, (nt, 3), "<i4", np.int32),
            view(mesh.normals, (nv, 3), "<f4", np.float32),
            None if mesh.temperature == ffi.NULL else view(mesh.temperature, (nv,), "<f4", np.float32),
            None if mesh.age == ffi.NULL else view(mesh.age, (nv,), "<f4", np.float32))


def snow_mesh(scene, *, smoothing=_D["smoothing"], faces=_D["faces"], attributes=False, threads=_D["threads"]):
    """The snow's surface: (vertices, triangles, normals) in scene metres, z up,
    watertight, counter-clockwise seen from outside. With attributes=True also
    the per-vertex temperature (C) and deposit age (steps), None where the
    scene has none: (vertices, triangles, normals, temperature, age)."""
    d = _make_def({"smoothing": smoothing, "faces": faces, "attributes": attributes, "threads": threads}, "snow_mesh")
    mesh = ffi.new("snow_export_mesh *")
    check(lib.snow_export_snow_mesh(scene._ptr, d, mesh))
    v, t, n, temperature, age = _arrays(mesh)
    return (v, t, n, temperature, age) if attributes else (v, t, n)


def object_mesh(scene, *, threads=_D["threads"]):
    """The object surfaces (the scene's surface/ mesh, else the level set of its
    OBJECT and GROUND voxels): (vertices, triangles, normals)."""
    d = _make_def({"objects": True, "attributes": False, "threads": threads}, "object_mesh")
    mesh = ffi.new("snow_export_mesh *")
    check(lib.snow_export_object_mesh(scene._ptr, d, mesh))
    return _arrays(mesh)[:3]


def height_map(scene, *, smoothing=_D["smoothing"], threads=_D["threads"]):
    """Snow depth per voxel column, m: float32 [ny, nx] (row y, column x)."""
    d = _make_def({"smoothing": smoothing, "attributes": False, "threads": threads}, "height_map")
    _, ny, nx = scene.shape
    out = np.empty((ny, nx), dtype=np.float32)
    check(lib.snow_height_map(scene._ptr, d, ffi.from_buffer("float[]", out)))
    return out


def export(scene, path, **params):
    """Writes `path` atomically in the format of its extension (.ply .obj .glb
    .stl .vdb .png .tif), or `format`. Returns the height map's metres per
    unit for .png and .tif, else None."""
    d = _make_def(params, "export")
    unit = ffi.new("double *")
    check(lib.snow_export(scene._ptr, _fspath(path), d, unit))
    return unit[0] if unit[0] > 0 else None


def has_vdb():
    """True if this libsnow writes OpenVDB files."""
    return bool(lib.snow_export_has_vdb())


export.__signature__ = inspect.Signature(
    [inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD),
     inspect.Parameter("path", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=value) for name, value in _D.items()])
export.__doc__ += "\n\nKeyword parameters (C snow_export_def, its table):\n" + _params.doc("export") + "\n"


def xdmf_series(h5_paths, xmf_path):
    """Writes the XDMF temporal collection `xmf_path` of the scene files
    `h5_paths` (e.g. the states of ``snowtool melt --states``), ordered by
    their time, so ParaView plays them (snow_write_xdmf_series; the same as
    ``snowtool export DIR OUT.xmf``)."""
    paths = [ffi.new("char[]", _fspath(p)) for p in h5_paths]
    array = ffi.new("const char *[]", paths) if paths else ffi.NULL
    check(lib.snow_write_xdmf_series(array, len(paths), _fspath(xmf_path)))
