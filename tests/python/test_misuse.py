"""Misuse from Python (issue 18 points 1, 2, 7, 11, 12; issue 17 point 7):
closed scenes, callbacks that close or corrupt the scene, bad values written
through the numpy views, threads sharing a scene, loose parameters.

The cases that used to crash or hang the interpreter run in a child process
with a timeout, so a regression fails the test instead of the whole run; set
SNOW_ASAN_PRELOAD to the ASan runtime (and LD_LIBRARY_PATH to an ASan build
of libsnow) to run those children under AddressSanitizer."""
import gc
import os
import subprocess
import sys
import textwrap
import threading

import h5py
import numpy as np
import pytest

import libsnow
from libsnow._errors import SnowFormatError, SnowStateError, SnowValueError


def run_child(code, timeout=120):
    """Runs `code` in a fresh interpreter; returns (returncode, stdout + stderr)."""
    env = {**os.environ, "OMP_NUM_THREADS": "2"}
    if os.environ.get("SNOW_ASAN_PRELOAD"):
        env["LD_PRELOAD"] = os.environ["SNOW_ASAN_PRELOAD"]
        env["ASAN_OPTIONS"] = "detect_leaks=0:abort_on_error=0"
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout, env=env)
    return proc.returncode, proc.stdout + proc.stderr


def assert_child_ok(code, timeout=120):
    rc, out = run_child(code, timeout)
    assert rc == 0, out
    assert "AddressSanitizer" not in out and "runtime error" not in out, out
    return out


# ---- 1, 2: lifetime


def test_snowfall_keeps_its_grid_after_scene_close():
    out = assert_child_ok("""
        import gc, numpy as np, libsnow
        s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
        sim = libsnow.Snowfall(s, flakes=200, seed=4)
        s.close(); gc.collect()
        sim.advance(50)
        ref = libsnow.Snowfall(libsnow.Scene.builtin("post", size=16, snow_depth=2), flakes=200, seed=4).advance(50)
        assert np.array_equal(sim.position, ref.position)      # it ran on the same, intact grid
        try:
            sim.store()
        except ValueError as e:
            print("store:", e)
        """)
    assert "store: the scene was closed" in out


def test_melt_callback_closing_the_scene_stops_cleanly():
    out = assert_child_ok("""
        import gc, libsnow
        s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
        def close(k, sc):
            sc.close(); gc.collect()
        try:
            libsnow.melt(s, steps=3, on_step=close)
        except libsnow.SnowError as e:
            print(type(e).__name__, e.status, e)
        """)
    assert "SnowStateError SNOW_ERR_STATE melt: the on_step callback closed the scene at step 1" in out


def test_stage_from_a_callback_is_refused_reads_are_not():
    s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
    seen = []

    def cb(k, sc):
        seen.append(sc.counts()["snow"])                    # reading is fine
        with pytest.raises(SnowStateError, match="accumulate: the scene is busy with melt"):
            libsnow.accumulate(sc, particles=10)
        return k == 2

    libsnow.melt(s, steps=3, on_step=cb)
    assert len(seen) == 2
    libsnow.accumulate(s, particles=10)                     # free again after melt returned


# ---- 7, 11: state written through the views


def test_callback_writing_a_bad_code_is_an_error_not_a_hang():
    out = assert_child_ok("""
        import libsnow
        s = libsnow.Scene.builtin("post", size=16, snow_depth=3)
        def spoil(k, sc):
            sc.material[5, 8, 8] = 250
        try:
            libsnow.melt(s, steps=5, on_step=spoil)
        except libsnow.SnowFormatError as e:
            print("refused:", e)
        """, timeout=60)
    assert "refused: /voxels/material: code 250 at [z=5, y=8, x=8] is not a material" in out


def test_callback_writing_nan_temperatures_is_an_error(tmp_path):
    s = libsnow.Scene.builtin("post", size=16, snow_depth=3)

    def spoil(k, sc):
        sc.temperature[4, 2, 3] = np.nan
        return True                         # the last callback's writes are checked too

    with pytest.raises(SnowFormatError, match=r"/voxels/temperature: value nan at \[z=4, y=2, x=3\]"):
        libsnow.melt(s, steps=3, on_step=spoil)
    with pytest.raises(SnowFormatError, match="/voxels/temperature"):
        s.save(tmp_path / "nan.h5")
    assert not (tmp_path / "nan.h5").exists()


@pytest.mark.parametrize("call", [
    lambda s, p: libsnow.accumulate(s, particles=10),
    lambda s, p: libsnow.fall(s, flakes=10, steps=2),
    lambda s, p: libsnow.Snowfall(s, flakes=10),
    lambda s, p: libsnow.melt(s, steps=1),
    lambda s, p: libsnow.render(s, width=16, height=16),
    lambda s, p: s.copy(),
    lambda s, p: s.counts(),
    lambda s, p: s.save(p),
], ids=["accumulate", "fall", "Snowfall", "melt", "render", "copy", "counts", "save"])
def test_a_bad_code_through_the_view_is_refused_everywhere(call, tmp_path):
    s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
    s.material[1, 2, 3] = 250
    with pytest.raises(SnowFormatError, match=r"/voxels/material: code 250 at \[z=1, y=2, x=3\]") as e:
        call(s, tmp_path / "bad.h5")
    assert e.value.status == "SNOW_ERR_FORMAT"
    assert not (tmp_path / "bad.h5").exists()


def test_snowfall_checks_the_grid_at_every_advance():
    s = libsnow.Scene.builtin("post", size=16, snow_depth=2)
    sim = libsnow.Snowfall(s, flakes=10)
    sim.advance(2)
    s.material[0, 0, 0] = 9
    with pytest.raises(SnowFormatError, match="code 9"):
        sim.advance(1)
    s.material[0, 0, 0] = libsnow.GROUND
    sim.advance(1)


# ---- 12: smaller ones


def test_history_with_non_utf8_bytes_loads(tmp_path):
    path = tmp_path / "latin1.h5"
    libsnow.Scene.builtin("post", size=8).save(path)
    with h5py.File(path, "r+") as f:
        f["history/0_scene"].attrs.create("note", b"caf\xe9", dtype=h5py.string_dtype("ascii"))
    s = libsnow.Scene.load(path)
    assert s.history[0][1]["note"] == "caf\ufffd"


@pytest.mark.parametrize("origin", [(0, 0), (0, 0, 0, 0), 5])
def test_from_arrays_needs_a_three_component_origin(origin):
    with pytest.raises(SnowValueError, match="origin"):
        libsnow.Scene.from_arrays(np.zeros((2, 2, 2), np.uint8), origin=origin)


def test_python_errors_carry_their_status():
    with pytest.raises(SnowValueError) as e:
        libsnow.Scene.from_arrays(np.zeros((2, 2, 2), np.float32))
    assert e.value.status == "SNOW_ERR_ARGUMENT"
    s = libsnow.Scene.builtin("post", size=8)
    s.close()
    with pytest.raises(SnowValueError) as e:
        s.counts()
    assert e.value.status == "SNOW_ERR_ARGUMENT"
    assert libsnow.SnowStateError.status == "SNOW_ERR_STATE"
    assert libsnow.SnowFormatError.status == "SNOW_ERR_FORMAT"


@pytest.mark.parametrize("stage", ["fall", "accumulate", "melt"])
def test_negative_seed_is_a_value_error_in_every_stage(stage):
    s = libsnow.Scene.builtin("post", size=8, snow_depth=1)
    run = {"fall": lambda: libsnow.fall(s, flakes=5, steps=1, seed=-1),
           "accumulate": lambda: libsnow.accumulate(s, particles=5, seed=-1),
           "melt": lambda: libsnow.melt(s, steps=1, seed=-1)}[stage]
    with pytest.raises(SnowValueError, match=rf"{stage}: seed = -1 is outside the allowed range 0\.\.18446744073709551615"):
        run()


def test_fall_vortex_count_beyond_int_is_a_value_error():
    s = libsnow.Scene.builtin("post", size=8)
    with pytest.raises(SnowValueError, match=r"fall: vortices = 4294967296 is outside the allowed range"):
        libsnow.Snowfall(s, vortices=2 ** 32)


# ---- 8: the vortex population's cost is bounded


def test_a_vortex_population_too_dense_to_run_is_refused():
    s = libsnow.Scene.builtin("lantern", size=32)
    with pytest.raises(SnowValueError, match=r"fall: 8000 vortices .* overlap 8000-fold .*allowed <= 1000"):
        libsnow.Snowfall(s, flakes=10, vortices=8000)
    libsnow.Snowfall(s, flakes=10, vortices=1000)          # the bound itself runs


# ---- threads


def test_six_threads_on_one_scene_give_the_sequential_result():
    def work(scene):
        libsnow.accumulate(scene, particles=400, seed=3)

    serial = libsnow.Scene.builtin("lantern", size=24)
    for _ in range(6):
        work(serial)
    shared = libsnow.Scene.builtin("lantern", size=24)
    threads = [threading.Thread(target=work, args=(shared,)) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(shared.material, serial.material)
    np.testing.assert_array_equal(shared.deposit_step, serial.deposit_step)


def test_close_from_another_thread_waits_for_the_running_call():
    s = libsnow.Scene.builtin("post", size=16, snow_depth=3)
    started = threading.Event()
    result = {}

    def cb(k, sc):
        started.set()

    def run():
        result["profile"] = libsnow.melt(s, steps=4, on_step=cb)

    t = threading.Thread(target=run)
    t.start()
    started.wait(60)
    s.close()                                   # blocks until melt returns
    t.join()
    assert result["profile"]["steps"] == 4
    gc.collect()
    with pytest.raises(ValueError, match="closed"):
        s.counts()


# ---- 10, 12: snowtool list values and info --quiet


@pytest.fixture(scope="module")
def small_scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "post.h5"
    libsnow.Scene.builtin("post", size=12, snow_depth=1).save(path)
    return path


@pytest.mark.parametrize("wind", ["1,,2,3", ",1,2,3", "1,2,3,", "1,2", "1,2,3,4", "1, 2,3", "",
                                  "0,0," + "0" * 260 + "1,"])
def test_wind_lists_are_parsed_exactly(snowtool, small_scene, tmp_path, wind):
    proc = snowtool("fall", small_scene, tmp_path / "o.h5", "--flakes", 5, "--steps", 1, f"--wind={wind}")
    assert proc.returncode == 2, proc.stderr
    assert "--wind" in proc.stderr and "is not three numbers x,y,z" in proc.stderr
    assert not (tmp_path / "o.h5").exists()


def test_a_long_wind_value_is_read_whole(snowtool, small_scene, tmp_path):
    out = tmp_path / "o.h5"
    snowtool("fall", small_scene, out, "--flakes", 5, "--steps", 1, "--vortices", 0, "--wind",
             "0,0," + "0" * 260 + "1", "--quiet", check=0)
    fall = [attrs for name, attrs in libsnow.Scene.load(out).history if name.endswith("fall")][0]
    assert fall["wind"] == [0.0, 0.0, 1.0]                   # not cut to 0,0,0


def test_info_quiet_prints_nothing(snowtool, small_scene):
    proc = snowtool("info", small_scene, "--quiet", check=0)
    assert proc.stdout == "" and proc.stderr == ""


def test_info_quiet_still_checks_the_file(snowtool, tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not a scene")
    proc = snowtool("info", bad, "--quiet", check=3)
    assert proc.stdout == "" and "bad.h5" in proc.stderr
