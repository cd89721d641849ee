"""Where the north half of the lantern's roof loses its snow (issue 13 point 2).

    python bench/melt/north_half.py [--size 128] [--out CSV]

The built-in lantern's roof is round (a cone of 27 degrees, data/scenes.inc),
so its "north half" (y >= ny/2) is the north sector plus most of the
north-east and north-west ones. For each of 8 compass sectors of the roof
snow this writes: the direct sun it gets over the first 35 steps of the
`sun` preset on the sloped cone face of that azimuth (the sum of
max(0, n.s) over the steps' mid-times with the sun up, n the cone's normal,
s the melt's SPA sun; relative to the south sector), and the part of its
snow lost at step 35 with the sun and with --no-sun, from two melts of the
lantern (snow depth 10). Writes bench/results/melt_north_half.csv.

    python bench/melt/north_half.py --constants [--out CSV]

instead melts the lantern with other snow densities and conductivities
(SPEC section 5's prototype set, a sweep of the conductivity, and the pairs
of Sturm et al. 1997's fit k = 0.138 - 1.01 rho + 3.233 rho^2, rho in
g/cm^3) and writes, for each, the south and north halves' losses at step 35
and the roof snow left at step 80 (bench/results/melt_north_half_constants.csv).
"""
import argparse
import math
from pathlib import Path

import numpy as np

import libsnow

ROOT = Path(__file__).resolve().parents[2]
SLOPE = math.atan2(0.08, 0.200 - 0.045)  # the kasa frustum of data/scenes.inc
NAMES = ["N", "NE", "E", "SE", "S", "SW", "W", "NW"]


def lost_by_sector(size, steps, **keywords):
    scene = libsnow.Scene.builtin("lantern", size=size, snow_depth=10)
    start = scene.material.copy()
    nz, ny, nx = start.shape
    z, y, x = np.indices(start.shape)
    roof = (start == libsnow.SNOW) & (z >= round(0.04 * nz) + 10)  # the lantern's snow: all of it on the roof
    azimuth = np.degrees(np.arctan2(x + 0.5 - nx / 2, y + 0.5 - ny / 2)) % 360
    masks = {name: roof & (((azimuth + 22.5 - 45 * k) % 360) < 45) for k, name in enumerate(NAMES)}
    masks["north half"] = roof & (y >= ny / 2)
    masks["south half"] = roof & (y < ny / 2)
    libsnow.melt(scene, preset="sun", steps=steps, **keywords)
    snow = scene.material == libsnow.SNOW
    lost = {name: 1.0 - snow[m].sum() / m.sum() for name, m in masks.items()}
    lost["roof voxels left"] = int(snow[roof].sum())
    return lost


def sun_dose(azimuth_deg, steps, dt=360.0):
    a = math.radians(azimuth_deg)
    n = (math.sin(SLOPE) * math.sin(a), math.sin(SLOPE) * math.cos(a), math.cos(SLOPE))  # east, north, up
    dose = 0.0
    for k in range(steps):
        s = libsnow.melt.melt_sun((k + 0.5) * dt, preset="sun")
        if s["elevation"] > 0:
            dose += max(0.0, sum(p * q for p, q in zip(n, s["direction"])))
    return dose


def sturm(density):
    """Snow conductivity W/(m K) at density kg/m^3 (Sturm et al. 1997, J. Glaciology 43)."""
    r = density / 1000.0
    return 0.138 - 1.01 * r + 3.233 * r * r


def constants(size, out):
    pairs = [(400.0, 0.1)] + [(400.0, k) for k in (0.15, 0.175, 0.2, 0.225, 0.25, 0.3)]
    pairs += [(rho, round(sturm(rho), 3)) for rho in (300.0, 350.0)] + [(360.0, 0.2)]
    rows = ["snow_density,snow_conductivity,south_lost_35,north_lost_35,due_north_lost_35,south_lost_80,"
            "north_lost_80,roof_voxels_left_80"]
    for rho, k in pairs:
        a = lost_by_sector(size, 35, snow_density=rho, snow_conductivity=k)
        b = lost_by_sector(size, 80, snow_density=rho, snow_conductivity=k)
        rows.append(f"{rho:g},{k:g},{a['south half']:.3f},{a['north half']:.3f},{a['N']:.3f},"
                    f"{b['south half']:.3f},{b['north half']:.4f},{b['roof voxels left']}")
        print(rows[-1], flush=True)
    Path(out).write_text("\n".join(rows) + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--constants", action="store_true", help="sweep the snow's density and conductivity")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    results = ROOT / "bench" / "results"
    if a.constants:
        constants(a.size, a.out or str(results / "melt_north_half_constants.csv"))
        return
    a.out = a.out or str(results / "melt_north_half.csv")
    steps = 35
    with_sun = lost_by_sector(a.size, steps)
    no_sun = lost_by_sector(a.size, steps, sun=False)
    south = sun_dose(180.0, steps)
    rows = ["sector,azimuth_deg,sun_dose_vs_south,lost_35,lost_35_no_sun"]
    for k, name in enumerate(NAMES):
        rows.append(f"{name},{45 * k},{sun_dose(45.0 * k, steps) / south:.3f},{with_sun[name]:.3f},{no_sun[name]:.3f}")
    for name in ("north half", "south half"):
        rows.append(f"{name},,,{with_sun[name]:.3f},{no_sun[name]:.3f}")
    Path(a.out).write_text("\n".join(rows) + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
