"""The rays phase against an older build, measured in the same run (issue 13, point 4).

    python bench/melt/rays_vs_base.py BASE_SNOWTOOL [SIZE:STEPS ...] [--repeat N] [--samples N] [--out CSV]

Builds the lantern scene (snow depth 10) once per size, then runs
`snowtool melt --preset sun --steps STEPS` with this tree's snowtool (the
venv's) and with BASE_SNOWTOOL (e.g. the previous commit built beside it:
git archive <commit> | tar -x -C /tmp/base && meson setup ... && meson install),
alternating, and reads the phase breakdown they print. Writes
size, steps, build, run, total_s, rays_s, rays, remaining, cpu_s, wall_s to
bench/results/melt_rays.csv (default sizes 128:81 and 256:81): total_s and
rays_s the melt's own steps and their rays phase (its summary line), cpu_s
the whole process's user + system CPU time, wall_s its wall time (load,
steps, save). On a machine shared with other jobs the wall times swing with
the load, the CPU time much less. --samples N runs this tree's build with that
many cached samples (the base at its default; build "new_sN" in the CSV).
At the end it prints, per size, each pair's ratio of the steps' time and of the
wall time, their median and the ratio of each build's fastest run.
"""
import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NEW = Path(sys.prefix) / "bin" / "snowtool"
LINE = re.compile(r"melt: (\d+) steps .* in ([\d.]+) s: rays ([\d.]+) s .*; (\d+) rays")
COUNTS = re.compile(r"snow voxels (\d+) -> (\d+)")


def melt(tool, src, steps, out, extra=()):
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "2")}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    p = subprocess.run([str(tool), "melt", str(src), str(out), "--preset", "sun", "--steps", str(steps), *extra],
                       capture_output=True, text=True, env=env, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    out = p.stdout + p.stderr  # the summary moved to stdout after 4c01183
    m, c = LINE.search(out), COUNTS.search(out)
    return float(m.group(2)), float(m.group(3)), int(m.group(4)), int(c.group(2)), cpu, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("base")
    ap.add_argument("sizes", nargs="*", default=["128:81", "256:81"])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--samples", type=int, help="this tree's build only: --samples N (the base keeps its default)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "melt_rays.csv"))
    a = ap.parse_args()
    rows = ["size,steps,build,run,total_s,rays_s,rays,remaining,cpu_s,wall_s"]
    with tempfile.TemporaryDirectory() as tmp:
        for spec in a.sizes:
            size, steps = map(int, spec.split(":"))
            src = Path(tmp) / f"lantern{size}.h5"
            subprocess.run([str(NEW), "scene", "lantern", "--size", str(size), "--snow-depth", "10", "--quiet",
                            "-o", str(src)], check=True)
            for r in range(a.repeat):
                extra = ("--samples", str(a.samples)) if a.samples else ()
                new = f"new_s{a.samples}" if a.samples else "new"
                for build, tool, args in (("base", a.base, ()), (new, NEW, extra)):
                    total, rays_s, rays, remaining, cpu, wall = melt(tool, src, steps, Path(tmp) / "out.h5", args)
                    rows.append(f"{size},{steps},{build},{r},{total:.3f},{rays_s:.3f},{rays},{remaining},{cpu:.3f},"
                                f"{wall:.3f}")
                    print(rows[-1], flush=True)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text("\n".join(rows) + "\n")
    summarise(rows)


def summarise(rows):
    """Per size: each pair's ratio base / new of the steps' time and of the wall time, their
    median, and the ratio of each build's fastest run (what is left when the machine's
    other tenants are quietest; the pairs say how much the window moved)."""
    runs = {}
    for line in rows[1:]:
        size, _, build, r, total, _, _, _, _, wall = line.split(",")
        runs.setdefault(int(size), {}).setdefault(build != "base", []).append((float(total), float(wall)))
    for size, by in sorted(runs.items()):
        base, new = by.get(False, []), by.get(True, [])
        for k, what in ((0, "steps"), (1, "wall")):
            pairs = [b[k] / n[k] for b, n in zip(base, new)]
            if not pairs:
                continue
            fastest = min(b[k] for b in base) / min(n[k] for n in new)
            print(f"{size}^3 {what}: pairs {', '.join(f'{x:.2f}x' for x in pairs)}; "
                  f"median {statistics.median(pairs):.2f}x; fastest runs {fastest:.2f}x", flush=True)


if __name__ == "__main__":
    main()
