"""Vortex advection cost against the vortex count (issue 18 point 8).

Each row: seconds per vortex-field step (births, decay, advection, bounce,
rehash) with the block-kernel advection ("block") and the per-vortex scalar
hash lookup it replaced ("plain"), measured in the same process on the same
state, plus whether both gave bitwise the same vortices. Two fields:

- storm: the storm preset's vortices (R 0.1..0.35 m, window 2.5) in the
  128^3 lantern (2.56 m): the issue's case, 1e3..16e3 vortices (32e3 overlap
  ~1900-fold, beyond SNOW_FALL_OVERLAP_MAX, and are refused);
- small: R 0.03..0.08 m in the same grid, 1e3..1e5 vortices.

usage: bench_vortex.py [BUILD_DIR]   (default build/); writes
bench/results/fall_vortices.csv
"""
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FIELDS = {"storm": (0.1, 0.35, (1000, 2000, 4000, 8000, 16000)),
          "small": (0.03, 0.08, (1000, 3000, 10000, 30000, 100000))}


def main():
    build = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build"
    exe = build / "bench" / "fall" / "bench_vortex"
    rows = ["field,size,vortices,alive,threads,block_s_per_step,plain_s_per_step,speedup,bitwise_same"]
    for name, (rmin, rmax, counts) in FIELDS.items():
        for threads in (1, 2):
            for n in counts:
                steps = 4 if n <= 16000 else 2
                out = subprocess.run([str(exe), "128", str(n), str(steps), str(rmin), str(rmax)], check=True,
                                     capture_output=True, text=True,
                                     env={**os.environ, "OMP_NUM_THREADS": str(threads)}).stdout.strip()
                size, vortices, alive, thr, block, plain, same = out.split(",")
                row = f"{name},{size},{vortices},{alive},{thr},{block},{plain},{float(plain) / float(block):.2f},{same}"
                print(row, flush=True)
                rows.append(row)
    (ROOT / "bench" / "results" / "fall_vortices.csv").write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
