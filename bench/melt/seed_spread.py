"""The Monte Carlo noise of a melt's outcome, for any build's snowtool
(issue 13 point 4: "the same outcome within the Monte Carlo noise"):

    python bench/melt/seed_spread.py SNOWTOOL LABEL [--samples N] [--size N] [--seeds K] [--out CSV]

Runs `SNOWTOOL melt --preset sun` (81 steps, 2 threads unless
OMP_NUM_THREADS says otherwise) on the lantern (snow depth 10) with seeds
11, 12, ... and compares the final grids pairwise: the fraction of the
initial snow voxels whose state (snow or not) differs, and the RMS
temperature difference over voxels that are snow in both; the medians over
the pairs are the noise that build's estimator carries at that sample count.
Appends "label,size,samples,seeds,state_spread,temp_spread_C,snow_left" to
CSV (default bench/results/melt_seed_spread.csv). The scene comes from this
tree's snowtool, so every build melts the same file.
"""
import argparse
import itertools
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py

from samples_error import state_error, temp_rms

ROOT = Path(__file__).resolve().parents[2]
THIS = Path(sys.prefix) / "bin" / "snowtool"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("snowtool")
    ap.add_argument("label")
    ap.add_argument("--samples", type=int, help="--samples N (default: the build's own)")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "melt_seed_spread.csv"))
    a = ap.parse_args()
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "2")}
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "lantern.h5"
        subprocess.run([str(THIS), "scene", "lantern", "--size", str(a.size), "--snow-depth", "10", "--quiet",
                        "-o", str(src)], check=True)
        with h5py.File(src) as f:
            start = f["voxels/material"][...] == 1
        runs = []
        for seed in range(11, 11 + a.seeds):
            out = Path(tmp) / f"out{seed}.h5"
            extra = ["--samples", str(a.samples)] if a.samples else []
            subprocess.run([a.snowtool, "melt", str(src), str(out), "--preset", "sun", "--seed", str(seed), "--quiet",
                            *extra], check=True, env=env)
            with h5py.File(out) as f:
                runs.append((f["voxels/material"][...] == 1, f["voxels/temperature"][...]))
    pairs = list(itertools.combinations(runs, 2))
    state = [state_error(a_, b_, start) for a_, b_ in pairs]
    temp = [temp_rms(a_, b_) for a_, b_ in pairs]
    left = "/".join(str(int(r[0].sum())) for r in runs)
    row = (f"{a.label},{a.size},{a.samples or 'default'},{a.seeds},{statistics.median(state):.4f},"
           f"{statistics.median(temp):.3f},{left}")
    print(row, flush=True)
    out = Path(a.out)
    new = not out.exists()
    with out.open("a") as f:
        if new:
            f.write("label,size,samples,seeds,state_spread,temp_spread_C,snow_left\n")
        f.write(row + "\n")


if __name__ == "__main__":
    main()
