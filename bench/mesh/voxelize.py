"""Voxelization benchmark: a 1M-triangle model into a 512^3 grid, libsnow
beside trimesh's voxelizer in the same run (docs/mesh.md, "Numbers").

The model is a bumpy torus (1000 x 500 quads = 1,000,000 triangles, closed,
not convex). libsnow: snow_mesh_from_arrays (weld, clean-up, orientation
check) then snow_mesh_voxelize (3-axis ray votes + thin-part rule).
trimesh: mesh.voxelized(pitch) (surface by subdivision) then .fill().
Both give solids at voxel centres of the same grid; the agreement of the
two and of libsnow with the analytic torus (away from the surface band) is
reported. Appends to bench/results/mesh_voxelize.csv.

usage: OMP_NUM_THREADS=2 nice -n 10 python bench/mesh/voxelize.py [--size 512] [--sections 1000]
"""
import argparse
import csv
import os
import platform
import time

import numpy as np
import trimesh

import libsnow
from libsnow._errors import check
from libsnow._ffi import ffi, lib

R, r, BUMP = 0.6, 0.25, 0.03


def bumpy_torus(nu, nw):
    a = 2 * np.pi * np.arange(nu) / nu
    b = 2 * np.pi * np.arange(nw) / nw
    A, B = np.meshgrid(a, b, indexing="ij")
    rr = r + BUMP * np.sin(7 * A) * np.cos(5 * B)
    v = np.stack([(R + rr * np.cos(B)) * np.cos(A), (R + rr * np.cos(B)) * np.sin(A), rr * np.sin(B)], -1)
    i, j = np.meshgrid(np.arange(nu), np.arange(nw), indexing="ij")
    p00 = i * nw + j
    p10 = ((i + 1) % nu) * nw + j
    p11 = ((i + 1) % nu) * nw + (j + 1) % nw
    p01 = i * nw + (j + 1) % nw
    t = np.concatenate([np.stack([p00, p10, p11], -1).reshape(-1, 3), np.stack([p00, p11, p01], -1).reshape(-1, 3)])
    return v.reshape(-1, 3), t.astype(np.int32)


def inside_analytic(p):
    """Inside the bumpy torus: distance to the core circle below the local tube radius."""
    a = np.arctan2(p[..., 1], p[..., 0])
    q = np.hypot(p[..., 0], p[..., 1]) - R
    b = np.arctan2(p[..., 2], q)
    return np.hypot(q, p[..., 2]) < r + BUMP * np.sin(7 * a) * np.cos(5 * b)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--sections", type=int, default=1000)
    ap.add_argument("--out", default="bench/results/mesh_voxelize.csv")
    args = ap.parse_args()
    v, t = bumpy_torus(args.sections, args.sections // 2)
    n = args.size
    half = R + r + BUMP + 0.02
    d = 2 * half / n
    origin = np.full(3, -half - d / 2)  # centres at multiples of d, as trimesh places them
    print(f"{len(t)} triangles into {n}^3, voxel {d:.5f} m, threads {os.environ.get('OMP_NUM_THREADS', 'all')}")

    # libsnow
    scene = libsnow.Scene.from_arrays(np.zeros((n, n, n), np.uint8), voxel_size=d, origin=tuple(origin))
    mdef = lib.snow_mesh_def_default()
    mdef.up = lib.SNOW_MESH_UP_Z
    out = ffi.new("snow_mesh **")
    c0, t0 = time.process_time(), time.perf_counter()
    check(lib.snow_mesh_from_arrays(ffi.from_buffer("double[]", v), len(v), ffi.from_buffer("int32_t[]", t),
                                    len(t), b"torus", ffi.new("snow_mesh_def *", mdef), out))
    t1 = time.perf_counter()
    check(lib.snow_mesh_voxelize(out[0], scene._ptr, lib.SNOW_OBJECT))
    t2, c2 = time.perf_counter(), time.process_time()
    lib.snow_mesh_free(out[0])
    ours = scene.material == lib.SNOW_OBJECT  # [z, y, x]
    print(f"libsnow: prepare {t1 - t0:.2f} s, voxelize {t2 - t1:.2f} s, total {t2 - t0:.2f} s "
          f"(CPU {c2 - c0:.2f} s), {ours.sum()} voxels")

    # trimesh, same grid: voxel (i, j, k) centred at origin + d (i + 0.5)
    mesh = trimesh.Trimesh(v, t, process=False)
    c3, t3 = time.process_time(), time.perf_counter()
    surface = mesh.voxelized(pitch=d)
    t4 = time.perf_counter()
    filled = surface.fill()
    t5, c5 = time.perf_counter(), time.process_time()
    theirs = np.zeros((n, n, n), bool)
    idx = np.round((filled.points - origin) / d - 0.5).astype(int)
    ok = np.all((idx >= 0) & (idx < n), axis=1)
    theirs[idx[ok, 2], idx[ok, 1], idx[ok, 0]] = True
    print(f"trimesh: voxelized {t4 - t3:.2f} s, fill {t5 - t4:.2f} s, total {t5 - t3:.2f} s "
          f"(CPU {c5 - c3:.2f} s), {theirs.sum()} voxels")

    # agreement with the analytic solid, slab by slab (memory)
    far_total = far_agree = 0
    for z in range(n):
        zz, yy, xx = np.meshgrid([z], np.arange(n), np.arange(n), indexing="ij")
        p = origin + d * (np.stack([xx, yy, zz], -1) + 0.5)
        ref = inside_analytic(p)[0]
        # away from the band: the analytic answer is the same 1.5 voxels either way in x, y and z
        same = np.ones_like(ref)
        for off in ((1.5, 0, 0), (-1.5, 0, 0), (0, 1.5, 0), (0, -1.5, 0), (0, 0, 1.5), (0, 0, -1.5)):
            same &= inside_analytic(p + d * np.array(off))[0] == ref
        far_total += same.sum()
        far_agree += (ours[z][same] == ref[same]).sum()
    agree_far = far_agree / far_total
    both = (ours == theirs).mean()
    print(f"libsnow vs analytic away from the band: {agree_far * 100:.4f} %; libsnow vs trimesh: {both * 100:.3f} %")

    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    new = not os.path.exists(args.out)
    with open(args.out, "a", newline="") as f:
        w = csv.writer(f)
        if new:
            w.writerow(["date", "host", "threads", "triangles", "grid", "libsnow_prepare_s", "libsnow_voxelize_s",
                        "libsnow_total_s", "libsnow_cpu_s", "trimesh_voxelized_s", "trimesh_fill_s",
                        "trimesh_total_s", "trimesh_cpu_s", "load_average",
                        "libsnow_vs_analytic_far_pct", "libsnow_vs_trimesh_pct"])
        w.writerow([time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), platform.node(),
                    os.environ.get("OMP_NUM_THREADS", ""), len(t), n, f"{t1 - t0:.3f}", f"{t2 - t1:.3f}",
                    f"{t2 - t0:.3f}", f"{c2 - c0:.3f}", f"{t4 - t3:.3f}", f"{t5 - t4:.3f}", f"{t5 - t3:.3f}",
                    f"{c5 - c3:.3f}", f"{os.getloadavg()[0]:.1f}", f"{agree_far * 100:.4f}",
                    f"{both * 100:.3f}"])


if __name__ == "__main__":
    main()
