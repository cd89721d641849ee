"""Cost of a contained load (docs/security.md, "Contained loads"): Scene.load with and without the
child process, on 128^3 and 256^3 lantern scenes with temperature and deposit steps.

Each size: a warm-up load, then `--pairs` alternating (plain, contained) pairs in this one process;
the ratio compares medians measured in the same run. `--ballast-gib G` also repeats each size
while this process holds G GiB of touched memory (fork copies the page tables of all of it).
Writes bench/results/io_contain.csv.

    nice -n 10 .venv/bin/python bench/io/contain.py [--pairs 5] [--sizes 128,256] [--ballast-gib 2]
"""
import argparse
import csv
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import libsnow

ROOT = Path(__file__).resolve().parents[2]


def scene_file(folder, n):
    s = libsnow.Scene.builtin("lantern", size=n, snow_depth=4)
    mat = np.asarray(s).copy()
    rng = np.random.default_rng(n)
    # A melt-like temperature field: a vertical gradient plus noise (so deflate has work to do).
    z = np.arange(n, dtype=np.float32)[:, None, None]
    temp = (-8.0 + 6.0 * z / n + rng.normal(0, 0.3, mat.shape)).astype(np.float32)
    dep = np.where(mat == 1, rng.integers(0, 200, mat.shape), 0).astype(np.uint32)
    path = Path(folder) / f"lantern{n}.h5"
    libsnow.Scene.from_arrays(mat, 0.02, temperature=temp, deposit_step=dep).save(path)
    return path


def timed(path, contained):
    t = time.perf_counter()
    s = libsnow.Scene.load(path, contained=contained)
    dt = time.perf_counter() - t
    s.close()
    return dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--sizes", default="128,256")
    ap.add_argument("--ballast-gib", type=float, default=0.0)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "io_contain.csv"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        paths = {n: scene_file(folder, n) for n in map(int, args.sizes.split(","))}
        ballasts = [0.0] + ([args.ballast_gib] if args.ballast_gib > 0 else [])
        for gib in ballasts:
            ballast = np.ones(int(gib * 2**30) // 8) if gib > 0 else None  # touched: really resident
            for n, path in paths.items():
                timed(path, False)  # page cache and HDF5 warm
                plain, contained = [], []
                for _ in range(args.pairs):
                    plain.append(timed(path, False))
                    contained.append(timed(path, True))
                p, c = statistics.median(plain), statistics.median(contained)
                rows.append({"size": n, "file_mib": round(os.path.getsize(path) / 2**20, 2), "ballast_gib": gib,
                             "pairs": args.pairs, "plain_s": round(p, 4), "contained_s": round(c, 4),
                             "ratio": round(c / p, 3), "extra_s": round(c - p, 4)})
                print(rows[-1], flush=True)
            del ballast
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
