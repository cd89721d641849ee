"""Writes the fuzzer's seed corpus (fuzz/corpus/seed_*.h5): small valid scene
files in the layouts a scene file can have -- contiguous and chunked +
compressed voxels, optional fields, extra arrays (/flakes, /surface) and
history entries with every attribute kind. Run: python fuzz/make_seeds.py"""
import os
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def scene(path, shape=(3, 4, 5), chunks=None, temperature=False, deposit=False, flakes=0,
          history=True, surface=False, track_order=False, libver=None):
    material = np.zeros(shape, np.uint8)
    material[0] = 3
    material[1, 1, 1] = 1
    with h5py.File(path, "w", track_order=track_order, libver=libver) as f:
        f.attrs["format"] = "libsnow-scene"
        f.attrs["format_version"] = np.int64(1)
        f.attrs["libsnow_version"] = "seed"
        f.attrs["voxel_size"] = 0.02
        f.attrs["origin"] = np.array([0.0, -1.0, 0.5])
        f.attrs["time"] = 1.5
        f.attrs["step"] = np.int64(3)
        v = f.create_group("voxels")
        kw = dict(chunks=chunks, compression="gzip", shuffle=True) if chunks else {}
        v.create_dataset("material", data=material, **kw)
        if temperature:
            v.create_dataset("temperature", data=np.full(shape, -4.0, np.float32), **kw)
        if deposit:
            v.create_dataset("deposit_step", data=np.arange(material.size, dtype=np.uint32).reshape(shape), **kw)
        if flakes:
            g = f.create_group("flakes")
            g["position"] = np.linspace(0, 0.05, 3 * flakes, dtype=np.float32).reshape(flakes, 3)
            g["velocity"] = np.full((flakes, 3), -0.5, np.float32)
            g["landed"] = np.arange(flakes, dtype=np.uint8) % 2
        if surface:
            g = f.create_group("surface")
            g["vertices"] = np.array([[0, 0, 0], [0.02, 0, 0], [0, 0.02, 0]], np.float32)
            g["normals"] = np.array([[0, 0, 1]] * 3, np.float32)
            g["triangles"] = np.array([[0, 1, 2]], np.int32)
            g["part"] = np.array([0], np.int32)
            g["part_material"] = np.array([2], np.uint8)
        if history:
            h = f.create_group("history", track_order=True)
            e = h.create_group("0_scene", track_order=True)
            e.attrs["stage"] = "scene"
            e.attrs["size"] = np.int64(8)
            e.attrs["sun"] = np.array([150.0, 35.0])
            e.attrs["note"] = np.bytes_(b"fixed-length")
            e2 = h.create_group("1_melt")
            e2.attrs["stage"] = "melt"
            e2.attrs["steps"] = np.int64(2)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "corpus")
    os.makedirs(out, exist_ok=True)
    scene(os.path.join(out, "seed_plain.h5"))
    scene(os.path.join(out, "seed_fields.h5"), temperature=True, deposit=True)
    scene(os.path.join(out, "seed_chunked.h5"), chunks=(1, 2, 5), temperature=True, track_order=True)
    scene(os.path.join(out, "seed_flakes.h5"), flakes=4, history=False)
    scene(os.path.join(out, "seed_surface.h5"), shape=(2, 2, 2), surface=True)
    # The newest object headers and superblock: smaller files, other code paths.
    scene(os.path.join(out, "seed_latest.h5"), temperature=True, libver="latest")
    scene(os.path.join(out, "seed_latest_chunked.h5"), chunks=(1, 4, 5), deposit=True, flakes=2,
          libver="latest", track_order=True)


if __name__ == "__main__":
    main()
