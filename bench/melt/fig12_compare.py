"""Fig. 12 before and after issue 13 (surface normals and exposure), side by side.

    python bench/melt/fig12_compare.py run OUT.npz      # with the libsnow on sys.path
    python bench/melt/fig12_compare.py montage OLD.npz NEW.npz [OUT.png]

`run` melts the lantern (128^3, snow depth 10, preset sun) with whichever
libsnow is imported (PYTHONPATH=<prefix of an older build>/lib/python3.X/
site-packages for the code before), keeps the pictures of steps 1, 35 and 50
from the south-west and from the north and the lost fractions (south and
north half of the lantern's snow, ground) at steps 35, 50 and 80. `montage`
puts both runs in one sheet (docs/img/melt_sun_compare.png by default).
"""
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import libsnow
from figures import lantern_masks, lost, sun_angles
from libsnow.melt import defaults as melt_defaults
from libsnow.preview import montage, shade

FRAMES = (1, 35, 50)
VIEWS = ((215.0, 28.0, 1.5), (20.0, 28.0, 1.5))
ROOT = Path(__file__).resolve().parents[2]


def run(out):
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=10)
    params = melt_defaults("sun")
    start = scene.material.copy()
    masks = lantern_masks(start)
    tiles, fractions = {}, {}

    def on_step(step, sc):
        if step in FRAMES:
            az, el = sun_angles(params, step)
            for v, (view_az, view_el, zoom) in enumerate(VIEWS):
                tiles[f"tile_{v}_{step}"] = shade(sc.material, width=360, height=300, azimuth=view_az,
                                                  elevation=view_el, sun_azimuth=az, sun_elevation=el, zoom=zoom)
        if step in (35, 50, 80):
            for region, mask in masks.items():
                fractions[f"lost_{region}_{step}"] = lost(start, sc.material, mask)
        return False

    profile = libsnow.melt(scene, preset="sun", on_step=on_step)
    np.savez_compressed(out, rays_s=profile["rays_s"], total_s=profile["total_s"], **tiles,
                        **{k: np.float64(v) for k, v in fractions.items()})
    print({k: round(v, 3) for k, v in fractions.items()}, "rays_s", round(profile["rays_s"], 2))


def sheet(old, new, out):
    a, b = np.load(old), np.load(new)
    tiles, labels = [], []
    for name, d in (("before", a), ("after", b)):
        for v, view in enumerate(("SW", "N")):
            for s in FRAMES:
                tiles.append(d[f"tile_{v}_{s}"])
                extra = ""
                if s in (35, 50):
                    extra = f", lost S {float(d[f'lost_south_{s}']):.2f} N {float(d[f'lost_north_{s}']):.2f}"
                labels.append(f"{name}: step {s} from {view}{extra}")
    Image.fromarray(montage(tiles, columns=len(FRAMES), labels=labels)).save(out)


if __name__ == "__main__":
    if sys.argv[1] == "run":
        run(sys.argv[2])
    else:
        sheet(sys.argv[2], sys.argv[3], sys.argv[4] if len(sys.argv) > 4 else ROOT / "docs" / "img" / "melt_sun_compare.png")
