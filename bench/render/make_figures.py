"""Pictures of the snow-cover renderer for docs/render.md (docs/img/render_*.png).

    python bench/render/make_figures.py [OUT_DIR]     (default docs/img)

1. render_lantern_compare.png: the lantern after accumulation, wet crown
   (Tg = 5) and dry powder (Tg = -5, Tc = -20), the shaded-voxel preview
   beside the renderer.
2. render_crown_detail.png: the wet crown close up, final quality, full size.
3. render_phase.png: sun behind the camera; physical g = 0.85 with plain
   single scattering, the effective g = 0.25 (default), g = 0.85 with three
   multiple-scattering octaves, and isotropic.
4. render_melt_sequence.png: the dry lantern melting under the "sun" preset,
   the sun taken from each frame's melt clock.
5. render_quality.png: the same crop at draft and final quality.
"""
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import libsnow
from libsnow.preview import montage, shade

SIZE = 128
PARTICLES = 150000


def accumulated(tg, tc):
    scene = libsnow.Scene.builtin("lantern", size=SIZE)
    libsnow.accumulate(scene, tc=tc, tg=tg, particles=PARTICLES, seed=1)
    return scene


def preview_of(scene, width, height):
    # The preview's orthographic camera from the same side as the front view.
    return shade(scene.material, width=width, height=height, azimuth=180.0, elevation=15.0,
                 sun_azimuth=130.0, sun_elevation=30.0)


def main(out):
    out.mkdir(parents=True, exist_ok=True)
    wet, dry = accumulated(5.0, -10.0), accumulated(-5.0, -20.0)
    w, h = 480, 400
    tiles = []
    for scene in (wet, dry):
        tiles += [preview_of(scene, w, h), libsnow.render(scene, width=w, height=h, view="front", quality="final")]
    labels = ["wet crown (Tg 5, Tc -10): voxel preview", "wet crown: renderer (final)",
              "dry powder (Tg -5, Tc -20): voxel preview", "dry powder: renderer (final)"]
    Image.fromarray(montage(tiles, 2, labels=labels)).save(out / "render_lantern_compare.png")

    # Close-up of the crown: camera south-south-west of the roof, a little above it.
    close = dict(camera=(0.35, -0.95, 2.15), look_at=(1.28, 1.28, 1.62), fov=28.0)
    libsnow.render_image(wet, width=1280, height=720, quality="final", **close).save(out / "render_crown_detail.png")

    # Phase functions with the sun straight behind the camera (front view from the south).
    back = dict(width=400, height=330, view="front", sun=(180.0, 20.0), quality="final")
    phase_tiles = [libsnow.render(wet, g=0.85, **back), libsnow.render(wet, **back),
                   libsnow.render(wet, g=0.85, octaves=3, **back), libsnow.render(wet, g=0.0, **back)]
    Image.fromarray(montage(phase_tiles, 4, labels=["g 0.85, single scattering", "g 0.25 effective (default)",
                                                    "g 0.85 + 3 octaves", "isotropic g 0"])
                    ).save(out / "render_phase.png")

    # One camera for every frame (the framing must not follow the melting
    # snow); the sun from each frame's melt clock, and for the first frame
    # the melt clock's start (09:00), which no melt entry records yet.
    from libsnow._ffi import ffi, lib
    d = ffi.new("snow_render_def *", lib.snow_render_def_default())
    lib.snow_render_view(dry._ptr, lib.SNOW_RENDER_VIEW_ISO, d)
    fixed = dict(camera=tuple(d.camera.position), look_at=tuple(d.camera.look_at))
    from libsnow.melt import defaults as melt_defaults, melt_sun
    melt = melt_defaults("sun")
    start = melt_sun(0.0, preset="sun")
    sun0 = (start["azimuth"], start["elevation"])
    frames, names = [], []
    scene = dry.copy()
    for k in range(5):
        if k:
            libsnow.melt(scene, preset="sun", steps=20)
        frames.append(libsnow.render(scene, width=400, height=330, quality="final", sun=None if k else sun0,
                                     **fixed))
        clock = melt["start_hour"] + scene.time / 3600.0
        names.append(f"melt step {20 * k} ({int(clock):02d}:{int(round(60 * (clock % 1))):02d})")
    Image.fromarray(montage(frames, 5, labels=names)).save(out / "render_melt_sequence.png")

    crop = dict(width=640, height=360, **close)
    draft = libsnow.render(wet, quality="draft", **crop)
    final = libsnow.render(wet, quality="final", **crop)
    Image.fromarray(montage([draft[60:300, 120:520], final[60:300, 120:520]], 2,
                            labels=["draft: step 0.5, 1 spp", "final: step 0.25, 8 spp"])
                    ).save(out / "render_quality.png")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "docs" / "img")
