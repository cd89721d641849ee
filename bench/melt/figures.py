"""Thesis Fig. 12 and Fig. 13 reproduced, plus the latent-heat comparison.

    python bench/melt/figures.py [OUT_DIR]

Without OUT_DIR the pictures go to docs/img and the CSV to bench/results;
with it, both go to OUT_DIR.

Writes melt_sun.png (lantern 128^3, preset sun, steps 1, 35, 50, 80, seen
from the south-west and from the north), melt_radiation.png (warm cylinder
64^3, preset radiation, steps 1, 20, 40), melt_latent.png (sun preset with
and without latent heat) and prints the melt fractions the SPEC compares
(CSV, also saved as melt_figures.csv).
"""
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import libsnow
from libsnow.melt import defaults as melt_defaults, melt_sun
from libsnow.preview import montage, shade

SNOW_DEPTH = 10  # voxels laid by the scene on every open surface (docs/melt.md)
ROOT = Path(__file__).resolve().parents[2]


def sun_angles(params, step):
    """Compass azimuth and elevation (degrees) of the melt sun in the middle of `step`."""
    sun = melt_sun((step - 0.5) * params["dt"], **params)
    return sun["azimuth"], max(5.0, sun["elevation"])


def run(scene_name, size, preset, frames, views, **extra):
    scene = libsnow.Scene.builtin(scene_name, size=size, snow_depth=SNOW_DEPTH)
    params = melt_defaults(preset)
    params.update(extra)
    start = scene.material.copy()
    tiles, states = {}, {}

    def on_step(step, sc):
        if step in frames:
            states[step] = sc.material.copy()
            az, el = sun_angles(params, step)
            for v, (view_az, view_el, zoom) in enumerate(views):
                tiles[(v, step)] = shade(sc.material, width=360, height=300, azimuth=view_az, elevation=view_el,
                                         sun_azimuth=az, sun_elevation=el, zoom=zoom)
        return False

    profile = libsnow.melt(scene, preset=preset, on_step=on_step, **extra)
    return start, states, tiles, profile


def lost(start, now, mask):
    return 1.0 - float((now[mask] == libsnow.SNOW).sum()) / max(1, int(mask.sum()))


def lantern_masks(start):
    nz, ny, nx = start.shape
    ground_top = max(1, round(0.04 * nz))
    z, y, _ = np.indices(start.shape)
    on_lantern = (start == libsnow.SNOW) & (z >= ground_top + SNOW_DEPTH)
    return {"south": on_lantern & (y < ny / 2), "north": on_lantern & (y >= ny / 2),
            "ground": (start == libsnow.SNOW) & (z < ground_top + SNOW_DEPTH)}


def ring_masks(start):
    nz, ny, nx = start.shape
    ground_top = max(1, round(0.04 * nz))
    z, y, x = np.indices(start.shape)
    gap = np.hypot(x + 0.5 - nx / 2, y + 0.5 - ny / 2) - 0.1 * nx
    ground = (start == libsnow.SNOW) & (z < ground_top + SNOW_DEPTH)
    return {"within_4": ground & (gap <= 4), "from_10_to_16": ground & (gap >= 10) & (gap <= 16)}


def main(out_dir, csv_dir):
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = ["figure,step,region,lost_fraction"]

    frames = (1, 35, 50, 80)
    views = [(215.0, 28.0, 1.5), (20.0, 28.0, 1.5)]
    start, states, tiles, profile = run("lantern", 128, "sun", frames, views)
    for step in frames:
        for region, mask in lantern_masks(start).items():
            rows.append(f"sun,{step},{region},{lost(start, states[step], mask):.4f}")
    labels = [f"step {s}, from SW" for s in frames] + [f"step {s}, from N" for s in frames]
    sheet = montage([tiles[(v, s)] for v in range(2) for s in frames], columns=4, labels=labels)
    Image.fromarray(sheet).save(out_dir / "melt_sun.png")
    print("sun", {k: round(v, 3) if isinstance(v, float) else v for k, v in profile.items()}, file=sys.stderr)

    frames = (1, 20, 40)
    views = [(200.0, 45.0, 1.3)]
    start, states, tiles, profile = run("cylinder", 64, "radiation", frames, views)
    for step in frames:
        for region, mask in ring_masks(start).items():
            rows.append(f"radiation,{step},{region},{lost(start, states[step], mask):.4f}")
    sheet = montage([tiles[(0, s)] for s in frames], columns=3, labels=[f"step {s}" for s in frames])
    Image.fromarray(sheet).save(out_dir / "melt_radiation.png")
    print("radiation", {k: round(v, 3) if isinstance(v, float) else v for k, v in profile.items()}, file=sys.stderr)

    frames = (35, 80)
    views = [(215.0, 28.0, 1.5)]
    tiles_by = {}
    for latent in (0, 1):
        start, states, tiles, profile = run("lantern", 128, "sun", frames, views, latent_heat=latent)
        tiles_by[latent] = tiles
        for step in frames:
            for region, mask in lantern_masks(start).items():
                rows.append(f"sun_latent{latent},{step},{region},{lost(start, states[step], mask):.4f}")
    labels = [f"step {s}, no latent heat" for s in frames] + [f"step {s}, latent heat" for s in frames]
    sheet = montage([tiles_by[l][(0, s)] for l in (0, 1) for s in frames], columns=2, labels=labels)
    Image.fromarray(sheet).save(out_dir / "melt_latent.png")

    text = "\n".join(rows) + "\n"
    print(text, end="")
    csv_dir.mkdir(parents=True, exist_ok=True)
    (csv_dir / "melt_figures.csv").write_text(text)


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]), Path(sys.argv[1]))
    else:
        main(ROOT / "docs" / "img", ROOT / "bench" / "results")
