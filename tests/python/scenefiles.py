"""Writes valid and deliberately broken scene files with h5py (independent
of libsnow's writer, so the reader is tested against the format itself)."""
import h5py
import numpy as np


def write_scene(path, material=None, temperature=None, attrs=None, drop_attrs=(), chunked_shape=None,
                material_dtype="u1"):
    if material is None and chunked_shape is None:
        material = np.zeros((4, 5, 6), np.uint8)
        material[0] = 3
    with h5py.File(path, "w") as f:
        root = {"format": "libsnow-scene", "format_version": 1, "libsnow_version": "test",
                "voxel_size": 0.02, "origin": np.zeros(3), "time": 0.0, "step": np.int64(0)}
        root.update(attrs or {})
        for key, value in root.items():
            if key not in drop_attrs:
                f.attrs[key] = value
        voxels = f.create_group("voxels")
        if chunked_shape is not None:
            voxels.create_dataset("material", shape=chunked_shape, dtype=material_dtype,
                                  chunks=tuple(min(8, n) if n else 1 for n in chunked_shape) if all(chunked_shape) else None)
        else:
            voxels.create_dataset("material", data=np.asarray(material).astype(material_dtype))
        if temperature is not None:
            voxels.create_dataset("temperature", data=np.asarray(temperature, np.float32))
