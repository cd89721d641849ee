"""Benchmark of the flake renderer (issue 7): ms per 1280x720 frame with
1e3, 1e4, 1e5 flakes, with and without the impostor level of detail, for
the improved (compressed) and the full texels; and bytes per flake type
before and after the reduction. Medians of repeated runs; the machine is
shared, so compare the ratios. Prints CSV and writes it to
bench/results/render_flakes.csv and bench/results/render_flakes_bytes.csv.

usage: python bench/render_flakes/bench.py [--repeats N] [--threads T] [--quick]
"""
import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

from libsnow.flake import TYPES, Texel, render_flakes

ROOT = Path(__file__).resolve().parents[2]


def scene(n, seed=11):
    """Flakes filling the view of a camera at the origin looking north (+y)."""
    rng = np.random.default_rng(seed)
    y = rng.uniform(0.3, 8.0, n)
    x = rng.uniform(-0.75, 0.75, n) * y
    z = rng.uniform(-0.45, 0.45, n) * y
    types = rng.choice([TYPES["dendrite"], TYPES["sector"], TYPES["plate"], TYPES["aggregate"]], n,
                       p=[0.4, 0.25, 0.1, 0.25]).astype(np.uint8)
    return np.column_stack([x, y, z]).astype(np.float32), types


def frame(pos, types, texels, impostor, threads):
    t0 = time.perf_counter()
    _, st = render_flakes(pos, camera=(0, 0, 0), look_at=(0, 1, 0), fov=50, width=1280, height=720,
                          types=types, texels=texels, impostor_pixels=2.0 if impostor else 0.0, radius_default=0.003,
                          threads=threads, stats=True)
    return time.perf_counter() - t0, st


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="1e3 and 1e4 flakes only")
    args = ap.parse_args()
    t0 = time.perf_counter()
    full = {k: Texel(k, compressed=False) for k in ("dendrite", "sector", "plate", "aggregate", "column")}
    registration = time.perf_counter() - t0
    small = {k: t.compress() for k, t in full.items()}
    rows = ["texel,impostor,flakes,ms_median,ms_min,visible,marched,impostors,tile_entries"]
    counts = [1000, 10000] if args.quick else [1000, 10000, 100000]
    configs = [(kind, texels, impostor) for kind, texels in (("improved", small), ("full", full)) for impostor in (1, 0)]
    for n in counts:
        pos, types = scene(n)
        times = {c[0] + str(c[2]): [] for c in configs}
        stats = {}
        # Interleaved repeats: the shared machine's load drifts, and the
        # ratios between configurations are what the numbers are for.
        for _ in range(args.repeats):
            for kind, texels, impostor in configs:
                dt, stats[kind + str(impostor)] = frame(pos, types, texels, impostor, args.threads)
                times[kind + str(impostor)].append(dt)
        for kind, _, impostor in configs:
            key, st = kind + str(impostor), stats[kind + str(impostor)]
            rows.append(f"{kind},{impostor},{n},{1e3 * statistics.median(times[key]):.1f},{1e3 * min(times[key]):.1f},"
                        f"{st['visible']},{st['marched']},{st['impostors']},{st['tile_entries']}")
            print(rows[-1], flush=True)
    bytes_rows = ["type,full_bytes,improved_bytes,ratio,bricks,symmetric"]
    for k in full:
        a, b = full[k].info, small[k].info
        bytes_rows.append(f"{k},{a['bytes']},{b['bytes']},{a['bytes'] / b['bytes']:.0f},{b['bricks_stored']},"
                          f"{int(b['symmetric'])}")
    print("\n".join(bytes_rows))
    print(f"# registration of 5 full texels (resolution {full['plate'].info['resolution']}): {registration:.2f} s;"
          f" OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'default')}")
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "render_flakes.csv").write_text("\n".join(rows) + "\n")
    (out / "render_flakes_bytes.csv").write_text("\n".join(bytes_rows) + "\n")


if __name__ == "__main__":
    main()
