"""What the sample count of the cached hemisphere rays buys (issue 13 point 4):
error against cost on the Fig. 12 preset, next to the Monte Carlo noise of
the outcome itself.

    python bench/melt/samples_error.py [--size N] [--seeds K] [--samples 16,32,64,128] [--out CSV]

Preset sun on the lantern (snow depth 10), 81 steps, this tree's build, the
threads OMP_NUM_THREADS gives (2 by default). A reference run with 512
samples (seed 101); then samples 16, 32, 64, 128 (or the --samples list) with seeds 11, 12, ...
Per run: the melt steps' seconds and rays, the state error at steps 35 and
81 (initial snow voxels whose state, snow or not, differs from the
reference's), the RMS temperature difference over voxels that are snow in
both, the Fig. 12 numbers (lost at step 35 of the lantern's south and north
halves, tests/python/test_melt_shade.py) and the snow left. The rows
"seed_spread" give, per sample count, the median state difference between
two seeds at that count: the noise of the outcome that any estimator with
that count carries, the yardstick for "the same outcome within the Monte
Carlo noise". Writes bench/results/melt_samples_error.csv.
"""
import argparse
import itertools
import os
import statistics
from pathlib import Path

import numpy as np

import libsnow

ROOT = Path(__file__).resolve().parents[2]
STEPS = (35, 81)


def regions(start):
    nz, ny, nx = start.shape
    z, y, _ = np.indices(start.shape)
    on_lantern = (start == libsnow.SNOW) & (z >= round(0.04 * nz) + 10)
    return {"south": on_lantern & (y < ny / 2), "north": on_lantern & (y >= ny / 2)}


def run(size, **params):
    scene = libsnow.Scene.builtin("lantern", size=size, snow_depth=10)
    kept = {}

    def on_step(step, sc):
        if step in STEPS:
            kept[step] = (sc.material == libsnow.SNOW, sc.temperature.copy())

    profile = libsnow.melt(scene, preset="sun", on_step=on_step, **params)
    return profile, kept


def state_error(a, b, start):
    return float((a[0] != b[0])[start].mean())


def temp_rms(a, b):
    both = a[0] & b[0]
    return float(np.sqrt(np.mean((a[1][both] - b[1][both]) ** 2))) if both.any() else 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--samples", default="16,32,64,128", help="the sample counts, comma-separated")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "melt_samples_error.csv"))
    a = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "2")
    start = libsnow.Scene.builtin("lantern", size=a.size, snow_depth=10).material == libsnow.SNOW
    reg = regions(libsnow.Scene.builtin("lantern", size=a.size, snow_depth=10).material)
    _, ref = run(a.size, samples=512, seed=101)
    rows = ["size,samples,seed,steps_s,rays,state_error_35,temp_rms_35_C,state_error_81,temp_rms_81_C,"
            "south_lost_35,north_lost_35,snow_left_81"]
    spread = []
    for samples in (int(c) for c in a.samples.split(",")):
        runs = {}
        for seed in range(11, 11 + a.seeds):
            p, kept = run(a.size, samples=samples, seed=seed)
            runs[seed] = kept
            lost = {k: 1.0 - kept[35][0][m].sum() / m.sum() for k, m in reg.items()}
            row = (f"{a.size},{samples},{seed},{p['total_s']:.3f},{p['rays']},"
                   f"{state_error(kept[35], ref[35], start):.4f},{temp_rms(kept[35], ref[35]):.3f},"
                   f"{state_error(kept[81], ref[81], start):.4f},{temp_rms(kept[81], ref[81]):.3f},"
                   f"{lost['south']:.3f},{lost['north']:.3f},{int(kept[81][0].sum())}")
            rows.append(row)
            print(row, flush=True)
        pairs = list(itertools.combinations(runs, 2))
        s35 = statistics.median(state_error(runs[i][35], runs[j][35], start) for i, j in pairs)
        s81 = statistics.median(state_error(runs[i][81], runs[j][81], start) for i, j in pairs)
        spread.append(f"{a.size},{samples},seed_spread,,,{s35:.4f},,{s81:.4f},,,,")
        print(spread[-1], flush=True)
    Path(a.out).write_text("\n".join(rows + spread) + "\n")


if __name__ == "__main__":
    main()
