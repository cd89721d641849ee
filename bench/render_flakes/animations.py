"""The calm and storm snowfalls (SPEC 3, thesis Figs. 3-4) drawn with the
flake renderer over the snow-cover picture of a snowy lantern, depth-correct:
docs/img/flake_calm.gif, docs/img/flake_storm.gif and a PNG frame of each.
Every frame goes through snow_flake_grid_set_fall + snow_flake_render_grid,
the calls of `snowtool fall --frames` (libsnow.flake.render_fall_frames).

usage: python bench/render_flakes/animations.py [OUT_DIR] [--frames N]
"""
import argparse
import time
from pathlib import Path

from PIL import Image

import libsnow
from libsnow.flake import render_fall_frames


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", nargs="?", default="docs/img")
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for preset, tc, tg in (("calm", -14.0, -5.0), ("storm", -14.0, 1.0)):
        scene = libsnow.Scene.builtin("lantern", size=args.size, voxel_size=0.04, snow_depth=2)
        params = dict(libsnow.fall_preset(preset), flakes=5000, seed=5)
        started = time.perf_counter()
        frames = render_fall_frames(scene, frames=args.frames, steps_per_frame=3, width=480, height=360,
                                    tc=tc, tg=tg, fall_params=params, radius=0.012, shutter=0.03, spp=2)
        seconds = time.perf_counter() - started
        images = [Image.fromarray(f) for f in frames]
        images[0].save(out / f"flake_{preset}.gif", save_all=True, append_images=images[1:], duration=80, loop=0)
        images[len(images) // 2].save(out / f"flake_{preset}_frame.png")
        print(f"{preset}: {len(frames)} frames, {1e3 * seconds / len(frames):.0f} ms per frame "
              f"(snowfall, flakes, background and texel included)")


if __name__ == "__main__":
    main()
