"""Which smoothed field gives the better slope normals (issue 13, docs/melt.md "Surface geometry").

    python bench/melt/normals.py [OUT.csv]

Digital planes of solid (voxel centres on or below the plane) at 0, 20, 35,
50 degrees facing N, E, S, W; for 60 random surface voxels of each (solid with
an air 6-neighbour, 8 voxels away from the box sides) the angle between the
true normal and the estimate of each candidate:

* 6-neighbours: the sum of the directions toward the air neighbours (SPEC 5, the old rule)
* sobel: the 3x3x3 Sobel gradient of the occupancy
* gauss S cR: the gradient of the occupancy blurred by a Gaussian of sigma S voxels,
  cut at the cube +-R (what libsnow/melt_normal.c does with S = 2, R = 4)

Writes estimator, max and mean angle error (degrees) to
bench/results/melt_normals.csv.
"""
import math
import random
import sys
from pathlib import Path

import numpy as np

N = 40
ROOT = Path(__file__).resolve().parents[2]
DIRS = [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)]


def plane(theta_deg, facing):
    ax, ay = {"N": (0, 1), "E": (1, 0), "S": (0, -1), "W": (-1, 0)}[facing]
    t = math.radians(theta_deg)
    n = np.array([ax * math.sin(t), ay * math.sin(t), math.cos(t)])
    z, y, x = np.indices((N, N, N)) + 0.5
    s = n[0] * (x - N / 2) + n[1] * (y - N / 2) + n[2] * (z - N / 2)
    return np.pad((s <= 0.0123).astype(np.float64), 8, mode="edge"), n


def window(occ, x, y, z, r):
    return occ[z - r:z + r + 1, y - r:y + r + 1, x - r:x + r + 1]


def six(occ, x, y, z):
    s = sum(np.array(d) for d in DIRS if occ[z + d[2], y + d[1], x + d[0]] == 0)
    return s / max(1e-30, np.linalg.norm(s))


def separable(smooth, deriv):
    def est(occ, x, y, z):
        w = window(occ, x, y, z, len(smooth) // 2)
        g = np.array([np.einsum("zyx,z,y,x->", w, smooth, smooth, deriv),
                      np.einsum("zyx,z,y,x->", w, smooth, deriv, smooth),
                      np.einsum("zyx,z,y,x->", w, deriv, smooth, smooth)])
        return -g / np.linalg.norm(g)
    return est


def gauss(sigma, r):
    i = np.arange(-r, r + 1, dtype=float)
    g = np.exp(-i * i / (2 * sigma * sigma))
    return separable(g, i * g)


ESTIMATORS = {"6-neighbours": six, "sobel": separable(np.array([1.0, 2, 1]), np.array([-1.0, 0, 1])),
              "gauss 1.0 c2": gauss(1.0, 2), "gauss 1.5 c3": gauss(1.5, 3), "gauss 1.5 c4": gauss(1.5, 4),
              "gauss 2.0 c4": gauss(2.0, 4), "gauss 2.0 c5": gauss(2.0, 5)}


def main(out):
    rng = random.Random(1)
    errors = {k: [] for k in ESTIMATORS}
    for theta in (0, 20, 35, 50):
        for facing in "NESW":
            occ, n = plane(theta, facing)
            air = occ == 0
            nb = np.zeros_like(air)
            for dx, dy, dz in DIRS:
                nb |= np.roll(air, (-dz, -dy, -dx), axis=(0, 1, 2))
            surf = np.argwhere((occ == 1) & nb)
            surf = [tuple(v) for v in surf if all(16 <= c < N for c in v)]
            for z, y, x in rng.sample(surf, 60):
                for name, est in ESTIMATORS.items():
                    e = est(occ, x, y, z)
                    errors[name].append(math.degrees(math.acos(min(1.0, float(e @ n)))))
    rows = ["estimator,max_error_deg,mean_error_deg"]
    rows += [f"{k},{max(v):.2f},{np.mean(v):.2f}" for k, v in errors.items()]
    text = "\n".join(rows) + "\n"
    print(text, end="")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "bench" / "results" / "melt_normals.csv")
