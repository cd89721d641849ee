"""Benchmark of the snow mesh export (issue 15, "Benchmarks").

    python bench/export/bench_export.py [--quick]

Scene: the built-in lantern, 2.56 m across, at 128^3 and 256^3 with a
0.08 m snow cover (4 and 8 voxels), saved to a scene file. Both sides run
in this process, in the same run, from the file to a binary PLY:
  libsnow:  Scene.load + libsnow.export(.ply)  (what snowtool export does),
            also with --faces 20000 (Blender Real Snow's ~20 000 faces);
  peer:     the 11-line script of the issue: h5py, scipy.ndimage Gaussian
            blur (sigma 1.25, the renderer's), scikit-image marching cubes
            (Lewiner) at 0.5 on the padded field, trimesh, PLY export.
Surface agreement: each libsnow vertex's distance to the peer's level set,
|f - 0.5| / |grad f| of the peer's blurred field (trilinear), in voxels,
over all vertices: median, 99th percentile, and the share within half a
voxel. Fastest of 5 interleaved rounds (wall time; the machine is shared:
read the ratio). Run with OMP_NUM_THREADS=1: the peer is single-threaded, and on
an oversubscribed machine OpenMP's barriers cost more than they give. Prints CSV and writes bench/results/export_<host>.csv.
"""
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import trimesh
from scipy import ndimage
from skimage import measure

import libsnow

SIGMA = 1.25


def peer(path, out):
    """The user's script: blur, marching cubes, trimesh, PLY."""
    with h5py.File(path, "r") as f:
        material = f["voxels/material"][...]
        d = float(f.attrs["voxel_size"])
        origin = np.asarray(f.attrs["origin"], float)
    occ = ndimage.gaussian_filter((material == 1).astype(np.float32), SIGMA, mode="mirror")
    occ = np.pad(occ, 1)
    verts, faces, normals, _ = measure.marching_cubes(occ, 0.5)
    # [z][y][x] -> (x, y, z) is a mirror, and so is scikit-image's winding
    # (its faces are clockwise seen from outside): the two cancel.
    xyz = (verts[:, ::-1] - 1 + 0.5) * d + origin
    mesh = trimesh.Trimesh(xyz, faces, vertex_normals=normals[:, ::-1])
    mesh.export(out)
    return mesh, occ


def interleaved(fns, repeat):
    """Runs the functions in turn, `repeat` rounds, so that a burst of load
    from other jobs hits both sides alike; returns each one's fastest time
    (the least disturbed run: on a shared machine the median is mostly the
    neighbours' load) and its last result."""
    times = [[] for _ in fns]
    results = [None] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t = time.perf_counter()
            results[k] = fn()
            times[k].append(time.perf_counter() - t)
    return [float(min(t)) for t in times], results


def distance_to_peer(vertices, occ, d, origin):
    """Vertices' distance to the peer's 0.5 level set, voxels (first order)."""
    p = (vertices - origin) / d - 0.5 + 1  # voxel-centre index in the padded field, (x, y, z)
    coords = p[:, ::-1].T  # (z, y, x)
    f = ndimage.map_coordinates(occ, coords, order=1)
    g = np.stack([ndimage.map_coordinates(np.gradient(occ, axis=a), coords, order=1) for a in range(3)])
    return np.abs(f - 0.5) / np.maximum(np.linalg.norm(g, axis=0), 1e-6)


def main(argv):
    quick = "--quick" in argv
    sizes = [64] if quick else [128, 256]
    repeat = 1 if quick else 5
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in sizes:
            d = 2.56 / n
            src = tmp / f"lantern{n}.h5"
            libsnow.Scene.builtin("lantern", size=n, voxel_size=d, snow_depth=n // 32).save(src)
            (t_lib, t_dec, t_peer), (_, _, (pmesh, occ)) = interleaved(
                [lambda: libsnow.export(libsnow.Scene.load(src), tmp / "a.ply"),
                 lambda: libsnow.export(libsnow.Scene.load(src), tmp / "b.ply", faces=20000),
                 lambda: peer(src, tmp / "p.ply")], repeat)
            scene = libsnow.Scene.load(src)
            v, t, _ = libsnow.snow_mesh(scene)
            dist = distance_to_peer(v.astype(np.float64), occ, d, np.asarray(scene.origin))
            voxels = float((scene.material == libsnow.SNOW).sum()) * d ** 3
            mesh = trimesh.Trimesh(v, t, process=False)
            dec = trimesh.load(tmp / "b.ply", force="mesh")
            rows.append(dict(size=n, voxels_m3=voxels, libsnow_s=t_lib, libsnow_faces=len(t),
                             libsnow_volume_rel=mesh.volume / voxels - 1, libsnow_watertight=mesh.is_watertight,
                             decimated_s=t_dec, decimated_faces=len(dec.faces),
                             peer_s=t_peer, peer_faces=len(pmesh.faces), peer_volume_rel=pmesh.volume / voxels - 1,
                             peer_watertight=pmesh.is_watertight, speedup=t_peer / t_lib,
                             dist_median_vox=float(np.median(dist)), dist_p99_vox=float(np.percentile(dist, 99)),
                             within_half_voxel=float((dist <= 0.5).mean())))
            print(rows[-1], flush=True)
    keys = list(rows[0])
    lines = [",".join(keys)] + [",".join(f"{r[k]:.6g}" if isinstance(r[k], float) else str(r[k]) for k in keys)
                                for r in rows]
    text = "\n".join(lines) + "\n"
    print(text)
    if not quick:
        out = Path(__file__).resolve().parents[1] / "results" / f"export_{platform.node() or 'host'}.csv"
        out.write_text(f"# bench/export/bench_export.py, {os.cpu_count()} cores, OMP_NUM_THREADS="
                       f"{os.environ.get('OMP_NUM_THREADS', 'all')}\n" + text)
        print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
