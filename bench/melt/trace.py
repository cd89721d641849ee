"""Per-ray cost of the melt's traversal against a plain Amanatides-Woo loop
(issue 13 point 4), from bench_trace (bench/melt/bench_trace.c) on the
same rays in the same run, one thread:

    python bench/melt/trace.py [BUILD_DIR] [--out CSV]

Sizes 128 and 256, on the fresh lantern (10-voxel layer) and after 30 steps
of the sun preset (a pitted, half-melted surface), both ray sets of
bench_trace ("up": the upper cached directions from the top faces;
"surface": every cached direction in the hemisphere of each surface voxel's
open face); medians of 5. Writes bench/results/melt_trace.csv: size,
melt_steps, rays, trace_ns, plain_ns, speedup (plain / trace), mismatches
(rays whose hit differs: must be 0), set, noblock_ns (the same traversal
without the empty-block jumps).
"""
import argparse
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build", nargs="?", default=str(ROOT / "build"))
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "melt_trace.csv"))
    a = ap.parse_args()
    tool = Path(a.build) / "bench" / "melt" / "bench_trace"
    rows = ["size,melt_steps,rays,trace_ns,plain_ns,speedup,mismatches,set,noblock_ns"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    for size in (128, 256):
        for steps in (0, 30):
            for rays in ("up", "surface"):
                out = subprocess.run([str(tool), str(size), "5", str(steps), rays], capture_output=True, text=True,
                                     env=env, check=True).stdout.strip()
                rows.append(out)
                print(out, flush=True)
    Path(a.out).write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
