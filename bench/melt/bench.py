"""Melt benchmarks (issue 5). Prints CSV and saves it under bench/results/.

    python bench/melt/bench.py [--quick] [--only NAME[,NAME...]]

1. melt_phases.csv: ms per step on the lantern (preset sun, snow depth 10) at
   64^3, 128^3, 256^3, split into rays, conduction, melting and collapse.
2. melt_conduction.csv: the conduction kernel's effective bandwidth (9 bytes
   per snow voxel and sub-step: T in, T out, material) against a STREAM-like
   copy (numpy, 256 MiB) measured in the same run, 1 and 2 threads.
3. melt_labelling.csv: our clump labelling (full relabel, and the incremental
   collapse of a default step) against scipy.ndimage.label and cc3d on the
   same snow volumes.
4. melt_literal.csv: the thesis-literal variant (fresh random rays every step,
   explicit update, full relabel; also at a ten times shorter step) against
   the default at several sample counts, each with its error against a
   1024-sample default run (run time against error).
Medians of repeated runs; the machine is shared, so compare ratios.
--only runs the named parts (melt_phases, melt_conduction, melt_labelling,
melt_literal) and leaves the other CSVs as they are.
"""
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "bench" / "results"
DEPTH = 10


def lantern(size):
    import libsnow
    return libsnow.Scene.builtin("lantern", size=size, snow_depth=DEPTH)


def phases(quick):
    import libsnow
    rows = ["size,steps,repeats,ms_per_step,rays_ms,conduction_ms,melting_ms,collapse_ms,rays_per_step,snow_voxels"]
    for size, repeats in ((64, 3), (128, 3), (256, 1 if quick else 2)):
        runs = []
        for _ in range(repeats):
            scene = lantern(size)
            runs.append(libsnow.melt(scene, preset="sun"))
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        steps = med["steps"]
        rows.append(f"{size},{steps},{repeats},{1e3 * med['total_s'] / steps:.2f},{1e3 * med['rays_s'] / steps:.2f},"
                    f"{1e3 * med['conduction_s'] / steps:.2f},{1e3 * med['melting_s'] / steps:.3f},"
                    f"{1e3 * med['collapse_s'] / steps:.3f},{med['rays'] / steps:.0f},{med['initial_snow']}")
    return rows


def stream_copy_gbs(repeats=7):
    """A STREAM-like copy: numpy copyto on 256 MiB float32 arrays (read + write)."""
    n = 64 * 1024 * 1024
    a = np.ones(n, np.float32)
    b = np.empty_like(a)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        np.copyto(b, a)
        times.append(time.perf_counter() - t)
    return 2 * a.nbytes / statistics.median(times) / 1e9


def conduction_worker(size):
    """Run in a child with OMP_NUM_THREADS set: conduction only, many sub-steps."""
    import libsnow
    from libsnow.melt import explicit_limits
    cond, _ = explicit_limits(0.02)
    best = []
    for _ in range(5):
        scene = lantern(size)
        p = libsnow.melt(scene, steps=2, dt=50 * cond, sun=0, sky=0, objects=0, air=0, collapse=0)
        best.append(p["conduction_s"] / p["substeps"])
    sec = statistics.median(best)
    return {"snow": p["initial_snow"], "s_per_substep": sec}


def conduction():
    rows = ["size,threads,snow_voxels,ms_per_substep,effective_GBs,stream_copy_GBs,ratio"]
    stream = stream_copy_gbs()
    for size in (128, 256):
        for threads in (1, 2):
            env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
            out = subprocess.run([sys.executable, __file__, "--conduction-worker", str(size)], env=env,
                                 capture_output=True, text=True, check=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            gbs = 9 * r["snow"] / r["s_per_substep"] / 1e9
            rows.append(f"{size},{threads},{r['snow']},{1e3 * r['s_per_substep']:.3f},{gbs:.2f},{stream:.2f},"
                        f"{gbs / stream:.2f}")
    return rows


def labelling():
    import cc3d
    import libsnow
    from scipy import ndimage
    rows = ["volume,snow_voxels,ours_full_ms,ours_incremental_ms_per_step,scipy_ms,cc3d_ms,cc3d_over_incremental"]
    structure = ndimage.generate_binary_structure(3, 1)

    def timed(fn, repeats=5):
        ts = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        return statistics.median(ts)

    for size in (64, 128, 256):
        base = lantern(size)
        # Ours, full relabel of whole clumps: one step with only the collapse on.
        full = []
        for _ in range(3):
            scene = base.copy()
            p = libsnow.melt(scene, steps=1, sun=0, sky=0, objects=0, air=0, full_work=1)
            full.append(p["collapse_s"])
        # Ours, incremental: the collapse phase of a default melt, per step.
        scene = base.copy()
        p = libsnow.melt(scene, preset="sun", steps=40)
        incremental = p["collapse_s"] / p["steps"]
        snow = np.ascontiguousarray(base.material == libsnow.SNOW)
        t_scipy = timed(lambda: ndimage.label(snow, structure=structure))
        t_cc3d = timed(lambda: cc3d.connected_components(snow, connectivity=6))
        rows.append(f"lantern{size},{int(snow.sum())},{1e3 * statistics.median(full):.2f},{1e3 * incremental:.3f},"
                    f"{1e3 * t_scipy:.2f},{1e3 * t_cc3d:.2f},{t_cc3d / incremental:.1f}")
    return rows


def literal(quick):
    import libsnow
    size = 64
    steps = (35, 81)

    def run(stride=1, **params):
        scene = lantern(size)
        kept = {}
        if stride > 1:  # the same simulated hours in `stride` times more, shorter steps
            params.update(dt=360.0 / stride, steps=81 * stride)

        def on_step(step, sc):
            if step % stride == 0 and step // stride in steps:
                kept[step // stride] = (sc.material.copy(), sc.temperature.copy())

        t = time.perf_counter()
        libsnow.melt(scene, preset="sun", on_step=on_step, **params)
        return time.perf_counter() - t, kept

    _, reference = run(samples=1024)
    start = lantern(size).material == libsnow.SNOW

    def errors(kept):
        out = []
        for s in steps:
            m, t = kept[s]
            rm, rt = reference[s]
            # Voxels whose state (snow or not) differs from the reference, per initial snow voxel.
            out.append(float(((m == libsnow.SNOW) != (rm == libsnow.SNOW))[start].mean()))
            both = (m == libsnow.SNOW) & (rm == libsnow.SNOW)
            out.append(float(np.sqrt(np.mean((t[both] - rt[both]) ** 2))) if both.any() else 0.0)
        return out

    literal_params = dict(fresh_rays=1, explicit_update=1, full_work=1)
    variants = [("thesis_literal", 1, literal_params),
                ("thesis_literal_dt36s", 10, literal_params),
                ("default_samples16", 1, dict(samples=16)),
                ("default_samples64", 1, dict()),
                ("default_samples256", 1, dict(samples=256))]
    rows = ["variant,seeds,seconds,state_error_step35,temp_rms_step35_C,state_error_step81,temp_rms_step81_C"]
    seeds = (11, 12) if quick else (11, 12, 13)
    for name, stride, params in variants:
        results = [run(stride, seed=s, **params) for s in (seeds[:1] if stride > 1 else seeds)]
        secs = statistics.median(r[0] for r in results)
        errs = [statistics.median(e) for e in zip(*(errors(r[1]) for r in results))]
        rows.append(f"{name},{len(results)},{secs:.3f}," + ",".join(f"{e:.4f}" for e in errs))
    return rows


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--conduction-worker":
        print(json.dumps(conduction_worker(int(sys.argv[2]))))
        return
    quick = "--quick" in sys.argv
    parts = (("melt_phases", lambda: phases(quick)), ("melt_conduction", conduction),
             ("melt_labelling", labelling), ("melt_literal", lambda: literal(quick)))
    only = sys.argv[sys.argv.index("--only") + 1].split(",") if "--only" in sys.argv[:-1] else None
    unknown = sorted(set(only or ()) - {name for name, _ in parts})
    if unknown:
        sys.exit(f"bench.py: --only {','.join(unknown)}: no such part (allowed: {', '.join(n for n, _ in parts)})")
    RESULTS.mkdir(parents=True, exist_ok=True)
    for name, fn in parts:
        if only is not None and name not in only:
            continue
        rows = fn()
        text = "\n".join(rows) + "\n"
        print(f"# {name}\n{text}", flush=True)
        (RESULTS / f"{name}.csv").write_text(text)


if __name__ == "__main__":
    main()
