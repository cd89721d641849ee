"""Accumulation speed: particles per second, plain reference path vs fast path.

Prints CSV (and saves it under bench/results/): for `post` and `lantern` at
100^3 and 200^3, then the fast path's rate against the grid size and against
the depth of snow already lying (a shorter fall). Each row is the median of
`--repeat` runs; the peer (the reference path) is measured in the same run,
so read the ratios, not the absolute numbers (the machine is shared).

    PYTHONPATH=... python bench/accumulate/bench.py [--particles N] [--repeat R] [--quick]
"""
import argparse
import os
import platform
import statistics
import sys
import time

import libsnow

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..", "results")


def timed(scene, size, depth, particles, reference, repeat, tc=-10.0, tg=0.0):
    """Median seconds of accumulate() alone (the scene is built outside the clock)."""
    times = []
    for _ in range(repeat):
        s = libsnow.Scene.builtin(scene, size=size, snow_depth=depth)
        t = time.perf_counter()
        libsnow.accumulate(s, tc=tc, tg=tg, particles=particles, reference=reference)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=100000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")
    args = ap.parse_args(argv)
    n, rep = args.particles, args.repeat
    sizes = (48, 64) if args.quick else (100, 200)
    rows = ["table,scene,size,snow_depth,particles,path,seconds,particles_per_s,setup_s,speedup"]

    for scene in ("post", "lantern"):
        for size in sizes:
            # Interleaved: each repeat times both paths back to back, so a
            # burst of load elsewhere hits both; the speedup is the median
            # of the per-repeat ratios.
            refs, fasts, setups = [], [], []
            for _ in range(rep):
                setups.append(timed(scene, size, 0, 0, False, 1))
                refs.append(timed(scene, size, 0, n, True, 1))
                fasts.append(timed(scene, size, 0, n, False, 1))
            ref, fast, setup = (statistics.median(v) for v in (refs, fasts, setups))
            ratio = statistics.median(r / f for r, f in zip(refs, fasts))
            rows.append(f"paths,{scene},{size},0,{n},reference,{ref:.4f},{n / ref:.0f},0,1.00")
            rows.append(f"paths,{scene},{size},0,{n},fast,{fast:.4f},{n / fast:.0f},{setup:.4f},{ratio:.2f}")
            print(rows[-2], rows[-1], sep="\n", flush=True)

    # Rate against grid size: the fall jumps whole columns, so the cost per
    # particle should follow the fall height (~ size / 2 here), not size^3.
    for size in ((32, 48, 64) if args.quick else (50, 100, 150, 200, 300)):
        setup = timed("post", size, 0, 0, False, rep)
        fast = timed("post", size, 0, n, False, rep)
        ref = timed("post", size, 0, n // 10, True, 1) * 10
        rows.append(f"size,post,{size},0,{n},fast,{fast:.4f},{n / fast:.0f},{setup:.4f},{ref / fast:.2f}")
        print(rows[-1], flush=True)

    # Rate against the snow already lying (shorter falls, more migration on snow).
    size = 64 if args.quick else 100
    for depth in (0, 5, 10, 20, 30):
        setup = timed("post", size, depth, 0, False, rep)
        fast = timed("post", size, depth, n, False, rep)
        ref = timed("post", size, depth, n // 10, True, 1) * 10
        rows.append(f"depth,post,{size},{depth},{n},fast,{fast:.4f},{n / fast:.0f},{setup:.4f},{ref / fast:.2f}")
        print(rows[-1], flush=True)

    os.makedirs(RESULTS, exist_ok=True)
    name = f"accumulate_{platform.node() or 'machine'}{'_quick' if args.quick else ''}.csv"
    with open(os.path.join(RESULTS, name), "w", encoding="utf-8") as f:
        f.write(f"# libsnow {libsnow.__version__}, {platform.processor() or platform.machine()}, "
                f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'default')}\n")
        f.write("\n".join(rows) + "\n")
    print(f"saved {os.path.join(RESULTS, name)}", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
