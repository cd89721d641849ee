"""Pictures of the flake renderer (docs/flake.md):

  docs/img/flake_types.png     each flake type close up, face-on and at 60 degrees
  docs/img/flake_falling.png   many falling flakes over a plain background (+ motion blur)
  docs/img/flake_compress.png  full vs improved texel and their difference (x8)

usage: python bench/render_flakes/figures.py [OUT_DIR]
"""
import math
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from libsnow.flake import TYPES, Texel, render_flakes
from libsnow.preview import montage

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/img")
OUT.mkdir(parents=True, exist_ok=True)

SIZE = 240
R = 0.004                       # flake radius, m
BG = (22, 34, 60)               # night-blue backdrop, sRGB


def backdrop(w, h, top=BG, bottom=(60, 80, 115)):
    t = np.linspace(0.0, 1.0, h)[:, None, None]
    img = (1 - t) * np.array(top) + t * np.array(bottom)
    return np.ascontiguousarray(np.broadcast_to(img, (h, w, 3)).astype(np.uint8))


def close_up(tex, tilt_deg, spp=4):
    """One flake at the origin seen from +z, its plane tilted about x."""
    if tex.type == "column":   # lay the column's axis across the picture first
        tilt_deg += 90
    a = math.radians(tilt_deg) / 2
    q = np.array([[math.cos(a), math.sin(a), 0, 0]], np.float32)
    span = 2.3 * R
    dist = 0.05
    fov = math.degrees(2 * math.atan(0.5 * span / dist))
    return render_flakes(np.zeros((1, 3), np.float32), camera=(0, 0, dist), look_at=(0, 0, 0), fov=fov,
                         width=SIZE, height=SIZE, background=backdrop(SIZE, SIZE), rotation=q,
                         radius=np.array([R], np.float32), types=np.array([TYPES[tex.type]], np.uint8),
                         texels={tex.type: tex}, sun=(160, 55), impostor_pixels=0, spp=spp)


def contact_sheet(texels):
    tiles, labels = [], []
    for name in TYPES:
        for tilt in (0, 60):
            tiles.append(close_up(texels[name], tilt))
            labels.append(f"{name}, {'face-on' if tilt == 0 else '60 deg'}")
    Image.fromarray(montage(tiles, 4, labels=labels)).save(OUT / "flake_types.png")


def falling(texels, n=4000, shutter=0.0, spp=1, name="flake_falling.png"):
    rng = np.random.default_rng(7)
    pos = np.column_stack([rng.uniform(-1.6, 1.6, n), rng.uniform(0.5, 6.0, n), rng.uniform(-0.9, 1.9, n)])
    vel = np.column_stack([rng.normal(0.3, 0.2, n), rng.normal(0, 0.2, n), rng.normal(-1.0, 0.15, n)])
    kinds = np.array([TYPES["dendrite"], TYPES["sector"], TYPES["plate"], TYPES["aggregate"], TYPES["column"]],
                     np.uint8)
    types = kinds[rng.choice(5, n, p=[0.4, 0.2, 0.1, 0.25, 0.05])]
    radius = np.where(types == TYPES["aggregate"], 0.012, 0.006) * rng.uniform(0.7, 1.3, n)
    w, h = 960, 540
    img = render_flakes(pos.astype(np.float32), camera=(0, -0.5, 0.5), look_at=(0, 3, 0.5), fov=50, width=w,
                        height=h, background=backdrop(w, h, (40, 52, 78), (120, 130, 150)),
                        velocity=vel.astype(np.float32), radius=radius.astype(np.float32), types=types,
                        texels=texels, shutter=shutter, spp=spp, sun=(150, 35))
    Image.fromarray(img).save(OUT / name)
    return img


def compression(texels_full, texels_small):
    tiles, labels = [], []
    for name in ("dendrite", "sector", "column"):
        a = close_up(texels_full[name], 35, spp=1).astype(np.int16)
        b = close_up(texels_small[name], 35, spp=1).astype(np.int16)
        diff = np.clip(8 * np.abs(a - b), 0, 255).astype(np.uint8)
        tiles += [a.astype(np.uint8), b.astype(np.uint8), diff]
        rms = math.sqrt(float(np.mean((a - b) ** 2)))
        labels += [f"{name} full", f"{name} improved", f"|diff| x8, rms {rms:.2f}/255"]
    Image.fromarray(montage(tiles, 3, labels=labels)).save(OUT / "flake_compress.png")


if __name__ == "__main__":
    # Close-ups at a finer texel than the default (31) so the crystals read;
    # each full texel (~140 MB at 45^3) is freed once compressed.
    close, small, pair_full, pair_small = {}, {}, {}, {}
    for k in TYPES:
        full = Texel(k, compressed=False, resolution=45)
        close[k] = full.compress()
        if k in ("dendrite", "sector", "column"):
            pair_full[k], pair_small[k] = full, close[k]
        del full
        small[k] = Texel(k)
    contact_sheet(close)
    compression(pair_full, pair_small)
    del pair_full
    falling(small)
    falling(small, n=4000, shutter=0.04, spp=8, name="flake_falling_blur.png")
    print("wrote", *(sorted(p.name for p in OUT.glob("flake_*.png"))))
