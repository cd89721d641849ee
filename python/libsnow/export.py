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
not copies; they stay valid as long as any of them is alive. Keyword
defaults come from ``snow_export_def_default()``.
"""
import numpy as np

from ._errors import SnowValueError, check
from ._ffi import ffi, lib
from .scene import _fspath, _View

_D = lib.snow_export_def_default()

UPS = {None: lib.SNOW_UP_DEFAULT, "z": lib.SNOW_UP_Z, "y": lib.SNOW_UP_Y}


def _make_def(smoothing, faces, objects, attributes, up, metres_per_unit, threads):
    if up not in UPS:
        raise SnowValueError(f"up '{up}' is not one of z, y (or None for the format's default)")
    d = ffi.new("snow_export_def *", lib.snow_export_def_default())
    d.smoothing = smoothing
    d.faces = int(faces)
    d.objects = int(bool(objects))
    d.attributes = int(bool(attributes))
    d.up = UPS[up]
    d.metres_per_unit = metres_per_unit
    d.threads = threads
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


def snow_mesh(scene, *, smoothing=_D.smoothing, faces=_D.faces, attributes=False, threads=_D.threads):
    """The snow's surface: (vertices, triangles, normals) in scene metres, z up,
    watertight, counter-clockwise seen from outside. With attributes=True also
    the per-vertex temperature (C) and deposit age (steps), None where the
    scene has none: (vertices, triangles, normals, temperature, age)."""
    d = _make_def(smoothing, faces, False, attributes, None, 0.0, threads)
    mesh = ffi.new("snow_export_mesh *")
    check(lib.snow_export_snow_mesh(scene._ptr, d, mesh))
    v, t, n, temperature, age = _arrays(mesh)
    return (v, t, n, temperature, age) if attributes else (v, t, n)


def object_mesh(scene, *, threads=_D.threads):
    """The object surfaces (the scene's surface/ mesh, else the level set of its
    OBJECT and GROUND voxels): (vertices, triangles, normals)."""
    d = _make_def(_D.smoothing, 0, True, False, None, 0.0, threads)
    mesh = ffi.new("snow_export_mesh *")
    check(lib.snow_export_object_mesh(scene._ptr, d, mesh))
    return _arrays(mesh)[:3]


def height_map(scene, *, smoothing=_D.smoothing, threads=_D.threads):
    """Snow depth per voxel column, m: float32 [ny, nx] (row y, column x)."""
    d = _make_def(smoothing, 0, False, False, None, 0.0, threads)
    _, ny, nx = scene.shape
    out = np.empty((ny, nx), dtype=np.float32)
    check(lib.snow_height_map(scene._ptr, d, ffi.from_buffer("float[]", out)))
    return out


def export(scene, path, *, objects=False, faces=_D.faces, up=None, smoothing=_D.smoothing, attributes=True,
           metres_per_unit=_D.metres_per_unit, threads=_D.threads):
    """Writes `path` atomically in the format of its extension (.ply .obj .glb
    .stl .vdb .png .tif). Returns the height map's metres per unit for .png
    and .tif, else None."""
    d = _make_def(smoothing, faces, objects, attributes, up, metres_per_unit, threads)
    unit = ffi.new("double *")
    check(lib.snow_export(scene._ptr, _fspath(path), d, unit))
    return unit[0] if unit[0] > 0 else None


def has_vdb():
    """True if this libsnow writes OpenVDB files."""
    return bool(lib.snow_export_has_vdb())


def xdmf_series(h5_paths, xmf_path):
    """Writes the XDMF temporal collection `xmf_path` of the scene files
    `h5_paths` (e.g. the states of ``snowtool melt --states``), ordered by
    their time, so ParaView plays them (snow_write_xdmf_series; the same as
    ``snowtool export DIR OUT.xmf``)."""
    paths = [ffi.new("char[]", _fspath(p)) for p in h5_paths]
    array = ffi.new("const char *[]", paths) if paths else ffi.NULL
    check(lib.snow_write_xdmf_series(array, len(paths), _fspath(xmf_path)))
