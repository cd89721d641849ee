"""Animations out (docs/export.md, "Animations"): every state that
`snowtool melt --states` saves carries its own sun (/melt/sun, written
after every step), so `snowtool render --sequence` lights each frame by the
sun of that frame's melt clock, not one sun for the whole run."""
import re

import h5py
import numpy as np
import pytest

import libsnow
from libsnow._ffi import ffi, lib
from PIL import Image

DT = 3600.0


def _sun_of(path):
    scene = libsnow.Scene.load(path)
    az, el = ffi.new("double *"), ffi.new("double *")
    assert lib.snow_render_sun_from_history(scene._ptr, az, el) == 1
    return az[0], el[0]


@pytest.fixture(scope="module")
def states(tmp_path_factory, snowtool):
    tmp = tmp_path_factory.mktemp("sequence")
    libsnow.Scene.builtin("post", size=20, snow_depth=3).save(tmp / "s.h5")
    # One hour a step from 08:44:37 on the default date: the sun climbs and
    # swings south between the states.
    snowtool("melt", tmp / "s.h5", tmp / "out.h5", "--steps", 3, "--dt", DT, "--states", tmp / "st", "--quiet",
             check=0)
    return tmp


def test_each_state_is_lit_by_the_sun_of_its_clock(states):
    paths = sorted((states / "st").glob("melt_*.h5"))
    assert [p.name for p in paths] == ["melt_00001.h5", "melt_00002.h5", "melt_00003.h5"]
    suns = []
    for k, path in enumerate(paths, start=1):
        with h5py.File(path) as f:
            clock = f["melt/clock"][...]
            stored = f["melt/sun"][...]
        assert clock[0] == k * DT
        expected = libsnow.melt.melt_sun(clock[0])
        assert stored == pytest.approx([expected["azimuth"], expected["elevation"]], abs=1e-9)
        az, el = _sun_of(path)
        assert (az, el) == pytest.approx((expected["azimuth"], expected["elevation"]), abs=1e-9)
        suns.append((az, el))
    # The light moves: more than 10 degrees of azimuth an hour in the morning.
    assert suns[1][0] - suns[0][0] > 10 and suns[2][0] - suns[1][0] > 10
    # The end state agrees with its history entry's sun (same clock).
    assert _sun_of(states / "out.h5") == pytest.approx(suns[-1], abs=1e-9)


def test_render_sequence_uses_each_frames_sun(snowtool, states):
    out = states / "png"
    proc = snowtool("render", "--sequence", states / "st", out, "--width", 48, "--height", 36, "--no-flakes",
                    check=0)
    said = [tuple(map(float, m)) for m in
            re.findall(r"sun azimuth ([-\d.]+) elevation ([-\d.]+) \(the melt clock\)", proc.stdout)]
    paths = sorted((states / "st").glob("melt_*.h5"))
    assert len(said) == len(paths) == 3
    for (az, el), path in zip(said, paths):
        assert (az, el) == pytest.approx(_sun_of(path), abs=0.051)
    frames = [np.asarray(Image.open(p).convert("L"), float) for p in sorted(out.glob("frame_*.png"))]
    assert len(frames) == 3
    # A moving sun moves the shading: the frames differ.
    assert np.abs(frames[0] - frames[2]).mean() > 1.0


def test_an_invalid_melt_sun_falls_back_to_the_history(states, tmp_path):
    # A hand-edited /melt/sun out of range is not used (the entry's sun is).
    src = states / "out.h5"
    with h5py.File(src) as f:
        entry_sun = None
        for name in f["history"]:
            if f["history"][name].attrs["stage"] == "melt":
                entry_sun = (f["history"][name].attrs["sun_azimuth"], f["history"][name].attrs["sun_elevation"])
    bad = tmp_path / "bad.h5"
    bad.write_bytes(src.read_bytes())
    with h5py.File(bad, "r+") as f:
        f["melt/sun"][...] = [400.0, 10.0]
    assert _sun_of(bad) == pytest.approx(entry_sun, abs=1e-9)
