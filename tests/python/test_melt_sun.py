"""Solar position (issue 12): libsnow's SPA against pvlib's independent
implementation of the same algorithm over a sweep of dates, places and
zones; the melt's sun through the CLI flags and Python keywords; how far the
earlier Spencer model was from it."""
import math

import h5py
import numpy as np
import pytest

import libsnow
from libsnow.melt import melt_sun, sun_position

spa = pytest.importorskip("pvlib.spa")


def pvlib_sun(unixtime, lat, lon, elev, pressure, temp, delta_t):
    """(apparent zenith, zenith without refraction, azimuth) from pvlib's numpy SPA."""
    r = spa.solar_position_numpy(np.array([unixtime]), lat, lon, elev, pressure, temp, delta_t, 0.5667, 1)
    return r[0][0], r[1][0], r[4][0]


def unix(year, month, day, hour, utc_offset):
    import datetime as dt
    base = dt.datetime(year, month, day, tzinfo=dt.timezone.utc).timestamp()
    return base + (hour - utc_offset) * 3600.0


def test_spa_papers_example():
    s = sun_position(year=2003, month=10, day=17, hour=12 + 30 / 60 + 30 / 3600, utc_offset=-7,
                     latitude=39.742476, longitude=-105.1786, elevation=1830.14, pressure=820, temperature=11,
                     delta_t=67)
    assert s["zenith"] == pytest.approx(50.11162, abs=1e-5)
    assert s["azimuth"] == pytest.approx(194.34024, abs=1e-5)


def test_sweep_against_pvlib():
    """1000 instants from 1900 to 2100 (every month, any hour, zones -12..+14,
    both hemispheres), refraction on and off: within 1e-6 degrees of pvlib
    (the issue asks for 0.01)."""
    rng = np.random.default_rng(12)
    worst = 0.0
    for _ in range(1000):
        year, month = int(rng.integers(1900, 2101)), int(rng.integers(1, 13))
        day = int(rng.integers(1, 29))
        hour, zone = float(rng.uniform(0, 24)), float(rng.integers(-12, 15))
        lat, lon = float(rng.uniform(-89, 89)), float(rng.uniform(-180, 180))
        elev, pressure, temp = float(rng.uniform(0, 3000)), float(rng.uniform(700, 1050)), float(rng.uniform(-30, 40))
        delta_t = float(rng.uniform(-5, 120))
        refraction = int(rng.integers(0, 2))
        s = sun_position(year=year, month=month, day=day, hour=hour, utc_offset=zone, latitude=lat, longitude=lon,
                         elevation=elev, pressure=pressure, temperature=temp, delta_t=delta_t, refraction=refraction)
        apparent, geometric, azimuth = pvlib_sun(unix(year, month, day, hour, zone), lat, lon, elev, pressure, temp,
                                                 delta_t)
        zenith = apparent if refraction else geometric
        daz = abs((s["azimuth"] - azimuth + 180) % 360 - 180)
        worst = max(worst, abs(s["zenith"] - zenith), daz * math.sin(math.radians(zenith)))
    assert worst < 1e-6, worst


def test_estimated_delta_t_is_close_enough():
    """delta_t left out (estimated) against the measured 69.2 s of 2024: the sun moves < 0.001 degrees."""
    kw = dict(year=2024, month=6, day=21, hour=12.0, utc_offset=2, latitude=46.5, longitude=7.5)
    a, b = sun_position(**kw), sun_position(delta_t=69.2, **kw)
    assert abs(a["zenith"] - b["zenith"]) < 1e-3 and abs(a["azimuth"] - b["azimuth"]) < 1e-3


def test_spencer_was_a_quarter_degree_off():
    """The earlier model (day 15, local solar time 09:00 + 6 min steps) against SPA at the same
    apparent solar times over the sun preset's 81 steps: 0.15-0.29 degrees (issue 12)."""
    from libsnow._ffi import ffi, lib
    out = ffi.new("double[3]")
    errs = []
    for step in range(81):
        sun = melt_sun((step + 0.5) * 360.0, refraction=0)
        solar_hour = 12.0 + sun["hour_angle"] / 15.0
        lib.snow_sun_direction(39.7, 15, solar_hour, out)
        d = sun["direction"]
        errs.append(math.degrees(math.acos(min(1.0, sum(out[i] * d[i] for i in range(3))))))
    assert 0.1 < min(errs) and max(errs) < 0.35, (min(errs), max(errs))


NEW_YORK = dict(year=2024, month=12, day=21, start_hour=13.5 + 15 / 3600, utc_offset=-5.0, latitude=40.7,
                longitude=-74.0, refraction=0)


@pytest.fixture(scope="module")
def new_york_melt(snowtool, tmp_path_factory):
    """3 steps on a 16^3 ground scene on a New York winter afternoon, through
    snowtool's flags and through Python's keywords."""
    tmp = tmp_path_factory.mktemp("melt_sun")
    src, out = tmp / "in.h5", tmp / "out.h5"
    libsnow.Scene.builtin("ground", size=16, snow_depth=2).save(src)
    snowtool("melt", src, out, "--steps", "3", "--date", "2024-12-21", "--start", "13:30:15", "--utc-offset",
             "-5", "--latitude", "40.7", "--longitude", "-74.0", "--no-refraction", "--quiet", check=0)
    py = libsnow.Scene.builtin("ground", size=16, snow_depth=2)
    libsnow.melt(py, steps=3, **NEW_YORK)
    return src, out, py


def test_melt_flags_give_the_result_of_the_keywords(new_york_melt):
    src, out, py = new_york_melt
    with h5py.File(out) as f:
        assert np.array_equal(f["voxels/temperature"][...], py.temperature)


def test_the_melt_history_holds_the_sun_at_the_melt_clock(new_york_melt):
    name, attrs = new_york_melt[2].history[-1]
    sun = melt_sun(3 * 360.0, **NEW_YORK)
    assert attrs["sun_azimuth"] == pytest.approx(sun["azimuth"], abs=1e-12)
    assert attrs["sun_elevation"] == pytest.approx(sun["elevation"], abs=1e-12)


def test_the_melt_history_holds_the_date_fields(new_york_melt):
    name, attrs = new_york_melt[2].history[-1]
    assert (attrs["year"], attrs["month"], attrs["day"], attrs["refraction"]) == (2024, 12, 21, 0)


def test_the_melt_sun_is_where_pvlib_sees_it():
    # The same instant as pvlib sees it (New York, winter solstice, 13:30:15 EST + 18 min).
    sun = melt_sun(3 * 360.0, **NEW_YORK)
    _, zen, az = pvlib_sun(unix(2024, 12, 21, 13.5 + 15 / 3600, -5) + 1080, 40.7, -74.0, 0, 1010, 10, 69.2)
    assert abs(sun["elevation"] - (90 - zen)) < 0.01 and abs(sun["azimuth"] - az) < 0.01


def test_snowtool_melt_refuses_a_bad_date_or_clock_time(snowtool, new_york_melt):
    src, out, _ = new_york_melt
    assert "day = 30" in snowtool("melt", src, out, "--date", "2025-02-30", check=2).stderr
    assert "YYYY-MM-DD" in snowtool("melt", src, out, "--date", "15/01/2026", check=2).stderr
    assert "HH:MM" in snowtool("melt", src, out, "--start", "9:00:61", check=2).stderr
