"""This build's `snowtool export` beside another build's, in the same run.

    python bench/export/export_vs_base.py BASE_SNOWTOOL [SIZE ...]

The lantern (2.56 m, cover n/32 voxels) at each size (default 128 256) to a
binary PLY, one thread, the two snowtools in turn for 5 rounds; the time is
the one snowtool prints ("written in X s": the mesh and the file, not the
start-up or the load), the fastest of the rounds (the machine is shared).
Prints CSV and writes bench/results/export_vs_base_<host>.csv. Both PLYs
are compared byte for byte (a speed-up must not change the mesh).
"""
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROUNDS = 5


def export_seconds(tool, src, out):
    proc = subprocess.run([tool, "export", str(src), str(out), "--threads", "1"], capture_output=True, text=True,
                          check=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    return float(re.search(r"written in ([\d.]+) s", proc.stdout).group(1))


def main(argv):
    base = argv[0]
    sizes = [int(a) for a in argv[1:]] or [128, 256]
    here = Path(sys.prefix) / "bin" / "snowtool"
    rows = ["size,base_s,this_s,speedup,same_bytes"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in sizes:
            src = tmp / f"lantern{n}.h5"
            subprocess.run([str(here), "scene", "lantern", "--size", str(n), "--voxel-size", str(2.56 / n),
                            "--snow-depth", str(n // 32), "-o", str(src)], check=True, capture_output=True)
            times = {"base": [], "this": []}
            for _ in range(ROUNDS):
                times["base"].append(export_seconds(base, src, tmp / "base.ply"))
                times["this"].append(export_seconds(str(here), src, tmp / "this.ply"))
            same = (tmp / "base.ply").read_bytes() == (tmp / "this.ply").read_bytes()
            b, t = min(times["base"]), min(times["this"])
            rows.append(f"{n},{b:.4g},{t:.4g},{b / t:.3g},{same}")
            print(rows[-1], flush=True)
    out = Path(__file__).resolve().parents[1] / "results" / f"export_vs_base_{platform.node() or 'host'}.csv"
    out.write_text(f"# bench/export/export_vs_base.py {base}, {os.cpu_count()} cores\n" + "\n".join(rows) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
