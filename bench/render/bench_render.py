"""Benchmark of the snow-cover renderer (issue 6, "Accuracy and speed").

    python bench/render/bench_render.py [--quick]

Scene: the 128^3 lantern with an accumulated wet crown (150k particles).
Part 1, speed: seconds per 1280x720 frame, draft and final, 1 and 2 threads,
with empty-space skipping on and off (the plain path; the picture is the
same), split into the light pre-pass and the drawing; the numpy
shaded-voxel preview (libsnow.preview.shade) at the same size is the peer.
Part 2, error: RMSE (8-bit sRGB) of a 320x180 frame against a reference of
step 1/16 voxel and 64 samples per pixel, for each quality setting and step
size, with its run time. Medians of repeated runs; the machine is shared,
so compare the ratios; cpu_s (process CPU time, all threads) is the
measure that survives other jobs on the machine, and the ratio column is
CPU time against the same quality with skipping on (speed) or against the
reference (error). Prints CSV and writes it to
bench/results/render_<host>.csv.
"""
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import libsnow
from libsnow._ffi import ffi, lib
from libsnow.preview import shade


def lantern():
    scene = libsnow.Scene.builtin("lantern", size=128)
    libsnow.accumulate(scene, tc=-10.0, tg=5.0, particles=150000, seed=1)
    return scene


def make_def(scene, width, height, quality, threads, skipping, spp=None, step=None):
    d = ffi.new("snow_render_def *", lib.snow_render_def_default())
    lib.snow_render_view(scene._ptr, lib.SNOW_RENDER_VIEW_ISO, d)
    d.camera.width, d.camera.height = width, height
    lib.snow_render_set_quality(d, quality)
    d.threads, d.empty_space_skipping = threads, skipping
    if spp is not None:
        d.spp = spp
    if step is not None:
        d.step = step
    return d


def timed_frame(scene, d):
    """(prepare s, draw s, CPU s of both, image) of one frame."""
    out = np.empty((d.camera.height, d.camera.width, 3), np.uint8)
    ctx = ffi.new("snow_render_ctx **")
    c0 = time.process_time()
    t0 = time.perf_counter()
    assert lib.snow_render_prepare(scene._ptr, d, ctx) == 0
    t1 = time.perf_counter()
    assert lib.snow_render_draw(ctx[0], ffi.addressof(d[0], "camera"), ffi.from_buffer("uint8_t[]", out)) == 0
    t2 = time.perf_counter()
    cpu = time.process_time() - c0
    lib.snow_render_free(ctx[0])
    return t1 - t0, t2 - t1, cpu, out


def median_frame(scene, d, repeats):
    runs = [timed_frame(scene, d) for _ in range(repeats)]
    prep = float(np.median([r[0] for r in runs]))
    draw = float(np.median([r[1] for r in runs]))
    cpu = float(np.median([r[2] for r in runs]))
    return prep, draw, cpu, runs[0][3]


def rmse(a, b):
    return float(np.sqrt(np.mean((a.astype(float) - b.astype(float)) ** 2)))


def main(quick):
    scene = lantern()
    rows = [f"# load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs",
            "part,case,threads,skipping,step,spp,width,height,prepare_s,draw_s,total_s,cpu_s,ratio,rmse"]
    reps = {lib.SNOW_RENDER_DRAFT: 1 if quick else 5, lib.SNOW_RENDER_FINAL: 1 if quick else 2}
    base = {}
    images = {}
    for quality, name in ((lib.SNOW_RENDER_DRAFT, "draft"), (lib.SNOW_RENDER_FINAL, "final")):
        for threads in (1, 2):
            for skipping in (1, 0):
                d = make_def(scene, 1280, 720, quality, threads, skipping)
                prep, draw, cpu, image = median_frame(scene, d, reps[quality])
                key = (name, threads)
                if skipping:
                    base[key] = cpu
                    images[key] = image
                else:
                    # The plain path must draw the very same picture.
                    assert np.array_equal(image, images[key]), "skipping changed the picture"
                ratio = cpu / base[key]
                rows.append(f"speed,{name},{threads},{skipping},{d.step},{d.spp},1280,720,"
                            f"{prep:.4f},{draw:.4f},{prep + draw:.4f},{cpu:.4f},{ratio:.3f},")
                print(rows[-1], flush=True)
    t, c = [], []
    for _ in range(1 if quick else 3):
        c0, t0 = time.process_time(), time.perf_counter()
        shade(scene.material, width=1280, height=720, azimuth=225.0, elevation=30.0)
        t.append(time.perf_counter() - t0)
        c.append(time.process_time() - c0)
    peer, peer_cpu = float(np.median(t)), float(np.median(c))
    rows.append(f"speed,numpy_preview,1,,,,1280,720,,,{peer:.4f},{peer_cpu:.4f},{peer_cpu / base[('draft', 1)]:.3f},")
    print(rows[-1], flush=True)

    w, h = 320, 180
    ref_def = make_def(scene, w, h, lib.SNOW_RENDER_FINAL, 2, 1, spp=16 if quick else 64, step=0.0625)
    _, ref_time, ref_cpu, reference = timed_frame(scene, ref_def)
    rows.append(f"error,reference,2,1,0.0625,{ref_def.spp},{w},{h},,{ref_time:.4f},,{ref_cpu:.4f},1,0")
    print(rows[-1], flush=True)
    cases = [("draft", lib.SNOW_RENDER_DRAFT, None, None), ("final", lib.SNOW_RENDER_FINAL, None, None)]
    for step in (1.0, 0.5, 0.25, 0.125):
        cases.append((f"step {step} spp 8", lib.SNOW_RENDER_FINAL, 8, step))
    for spp in (1, 2, 4, 16):
        cases.append((f"step 0.25 spp {spp}", lib.SNOW_RENDER_FINAL, spp, 0.25))
    for name, quality, spp, step in cases:
        d = make_def(scene, w, h, quality, 2, 1, spp=spp, step=step)
        prep, draw, cpu, image = median_frame(scene, d, 1 if quick else 3)
        rows.append(f"error,{name},2,1,{d.step},{d.spp},{w},{h},{prep:.4f},{draw:.4f},{prep + draw:.4f},"
                    f"{cpu:.4f},{cpu / ref_cpu:.4f},{rmse(image, reference):.3f}")
        print(rows[-1], flush=True)

    out = Path(__file__).resolve().parents[1] / "results" / f"render_{platform.node() or 'host'}.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows.append(f"# load average at end: {os.getloadavg()[0]:.2f}")
    out.write_text("\n".join(rows) + "\n")
    print(f"# wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main("--quick" in sys.argv)
