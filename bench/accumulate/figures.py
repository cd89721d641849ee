"""The accumulation figures of docs/accumulate.md (thesis Fig. 6 and 7, wind).

    PYTHONPATH=... python bench/accumulate/figures.py [--particles N] [--out docs/img]

Writes fig6.png (the 3 x 4 matrix Tg in {5, 0, -5} x Tc in {-5, -10, -15,
-20} on a 100^3 post), accumulate_fig6_sections.png (the same cut through
the middle, to show the snow is dense), accumulate_fig6_200k.png (the
matrix after twice as many particles), accumulate_fig7.gif and .png (a
lantern accumulating over time, Tc = -10, Tg = 0), accumulate_wind.png, and prints the table of
shape measures (shape.py) as Markdown.
"""
import argparse
import os
import sys
import time

import numpy as np
from PIL import Image

import libsnow
from libsnow.preview import montage, shade

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from shape import measures  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
TGS = (5, 0, -5)
TCS = (-5, -10, -15, -20)


def section(material):
    """The grid with its south half (y < ny/2) removed: a cut through the middle."""
    cut = material.copy()
    cut[:, : material.shape[1] // 2, :] = libsnow.AIR
    return cut


def fig6(out, particles, size, views="fig6.png", sections="accumulate_fig6_sections.png"):
    tiles, cuts, labels, rows = [], [], [], []
    for tg in TGS:
        for tc in TCS:
            s = libsnow.Scene.builtin("post", size=size)
            t = time.perf_counter()
            r = libsnow.accumulate(s, tc=tc, tg=tg, particles=particles)
            dt = time.perf_counter() - t
            m = s.material
            tiles.append(shade(m, width=300, height=240, azimuth=215, elevation=28, zoom=1.7))
            cuts.append(shade(section(m), width=300, height=240, azimuth=180, elevation=8, zoom=1.7))
            labels.append(f"Tg {tg:+d}  Tc {tc:+d}  (D {r['migration_limit']:.1f}, A {r['adhesion_time']:.0f})")
            rows.append((tg, tc, r, measures(m), dt))
            print(f"fig6 Tg={tg} Tc={tc}: {dt:.2f} s", file=sys.stderr, flush=True)
    Image.fromarray(montage(tiles, 4, labels)).save(os.path.join(out, views))
    if sections:
        Image.fromarray(montage(cuts, 4, labels)).save(os.path.join(out, sections))
    print(f"\n{size}^3 post, {particles} particles, seed 1\n")
    print("| Tg | Tc | D | A | cap width / post width | overhang voxels | cap fill | snow on top | snow on ground | run s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for tg, tc, r, m, dt in rows:
        print(f"| {tg} | {tc} | {r['migration_limit']:.2f} | {r['adhesion_time']:.0f} | {m['cap_width_ratio']:.2f} | "
              f"{m['overhang']} | {m['fill']:.3f} | {m['top_snow']} | {m['ground_snow']} | {dt:.2f} |")


def fig7(out, size, frames, every):
    s = libsnow.Scene.builtin("lantern", size=size)
    images, labels = [], []
    for k in range(frames + 1):
        if k:
            libsnow.accumulate(s, tc=-10, tg=0, particles=every)
        images.append(shade(s.material, width=320, height=320, azimuth=215, elevation=25, zoom=1.25))
        labels.append(f"{k * every} particles")
    gif = [Image.fromarray(im) for im in images]
    gif[0].save(os.path.join(out, "accumulate_fig7.gif"), save_all=True, append_images=gif[1:],
                duration=400, loop=0)
    pick = [0, frames // 4, frames // 2, 3 * frames // 4, frames]
    sheet = montage([images[i] for i in pick], len(pick), [labels[i] for i in pick])
    Image.fromarray(sheet).save(os.path.join(out, "accumulate_fig7.png"))


def wind(out, size, particles):
    s = libsnow.Scene.builtin("post", size=size)
    r = libsnow.accumulate(s, tc=-10, tg=0, particles=particles, wind=(1.0, 0.0, 0.0))
    m = s.material
    views = [shade(m, width=420, height=320, azimuth=200, elevation=30, zoom=1.3),
             shade(section(m), width=420, height=320, azimuth=180, elevation=8, zoom=1.3)]
    labels = [f"wind 1.0 east (from the west), {particles} particles, {r['lost']} lost",
              "cut through the middle: windward bank (left), lee (right)"]
    Image.fromarray(montage(views, 2, labels)).save(os.path.join(out, "accumulate_wind.png"))
    x0, x1 = np.nonzero((m == libsnow.OBJECT).any(axis=(0, 1)))[0][[0, -1]]
    col = (m == libsnow.SNOW).sum(axis=0)
    mid = m.shape[1] // 2
    print(f"\nwind: snow depth (voxels) along the middle row, west of the post {col[mid, x0 - 6:x0].tolist()}, "
          f"east of it {col[mid, x1 + 1:x1 + 7].tolist()}")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=100000)
    ap.add_argument("--size", type=int, default=100)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "img"))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    fig6(args.out, args.particles, args.size)
    # Twice as long: past the window of run lengths where the matrix shows
    # the thesis's pattern (docs/accumulate.md), every cell crowns.
    fig6(args.out, 2 * args.particles, args.size, views="accumulate_fig6_200k.png", sections=None)
    fig7(args.out, args.size, 10, 15 * args.particles // 100)
    wind(args.out, args.size, args.particles)


if __name__ == "__main__":
    main(sys.argv[1:])
