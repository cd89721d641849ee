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
    return {name: 1.0 - snow[m].sum() / m.sum() for name, m in masks.items()}


def sun_dose(azimuth_deg, steps, dt=360.0):
    a = math.radians(azimuth_deg)
    n = (math.sin(SLOPE) * math.sin(a), math.sin(SLOPE) * math.cos(a), math.cos(SLOPE))  # east, north, up
    dose = 0.0
    for k in range(steps):
        s = libsnow.melt.melt_sun((k + 0.5) * dt, preset="sun")
        if s["elevation"] > 0:
            dose += max(0.0, sum(p * q for p, q in zip(n, s["direction"])))
    return dose


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "melt_north_half.csv"))
    a = ap.parse_args()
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
