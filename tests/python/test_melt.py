"""Melt from Python and snowtool: defaults from C, presets, profile, CLI
flags and exit codes, resume through files, input temperatures, frames."""
import inspect

import h5py
import numpy as np
import pytest

import libsnow
from libsnow.melt import PARAMETERS, defaults, explicit_limits, melt_sun


def small(name="lantern", size=32, depth=3):
    return libsnow.Scene.builtin(name, size=size, snow_depth=depth)


def test_python_defaults_are_the_c_defaults():
    sig = inspect.signature(libsnow.melt)
    c = defaults()
    for name in PARAMETERS:
        assert sig.parameters[name].default == c[name], name
    assert c["steps"] == 81 and c["dt"] == 360.0 and c["sky_rays"] == 5 and c["object_rays"] == 5


def test_presets_follow_table_1():
    r = defaults("radiation")
    assert (r["steps"], r["dt"], r["object_rays"], r["t_sun"], r["t_object"]) == (41, 600.0, 10, 10.0, 50.0)
    s = defaults("sun")
    assert (s["t_sun"], s["t_sky"], s["t_ground"], s["t_object"], s["t_air"], s["t_snow_initial"]) == \
        (18.0, 1.0, 1.0, 2.0, 0.0, -20.0)
    with pytest.raises(libsnow.SnowValueError, match="sun, radiation"):
        defaults("moon")


def test_explicit_limits_in_parameter_units():
    cond, update = explicit_limits(0.02)
    c = defaults()
    assert cond == pytest.approx(c["snow_density"] * c["snow_heat_capacity"] * 0.02 ** 2 / (6 * c["snow_conductivity"]))
    assert cond == pytest.approx(560.0)
    assert 360.0 < update < cond


def test_sun_rises_in_the_east():
    e, n, u = melt_sun(0.0)["direction"]
    assert e > 0 and n < 0 and 0 < u < 0.5


@pytest.fixture(scope="module")
def melted():
    """15 default steps on the 32^3 lantern: the scene and the profile."""
    scene = small()
    return scene, libsnow.melt(scene, steps=15)


def test_melt_profile_times_every_phase(melted):
    scene, p = melted
    for key in ("rays_s", "conduction_s", "melting_s", "collapse_s"):
        assert p[key] >= 0.0
    assert p["total_s"] >= p["rays_s"]


def test_melt_profile_counts_what_melted(melted):
    scene, p = melted
    assert p["steps"] == 15 and p["melted"] > 0 and p["remaining"] > 0
    assert p["remaining"] == scene.counts()["snow"]


def test_melt_conserves_the_snow(melted):
    scene, p = melted
    assert p["initial_snow"] == p["melted"] + p["lost"] + p["remaining"]


def test_melt_advances_the_scene_clock(melted):
    scene, p = melted
    assert scene.step == 15 and scene.time == pytest.approx(15 * 360.0)


def test_melt_records_its_history(melted):
    scene, p = melted
    name, attrs = scene.history[-1]
    assert name.endswith("_melt") and attrs["steps"] == 15 and attrs["seed"] == 1 and "wall_time_s" in attrs


def test_the_snow_left_is_below_freezing(melted):
    scene, p = melted
    assert scene.temperature[scene.material == libsnow.SNOW].max() < 0


def test_on_step_can_stop_the_melt():
    scene = small()
    seen = []
    libsnow.melt(scene, on_step=lambda step, sc: seen.append(step) or step == 3)
    assert seen == [1, 2, 3] and scene.step == 3


def test_a_bad_melt_value_names_the_parameter():
    with pytest.raises(libsnow.SnowValueError, match="samples"):
        libsnow.melt(small(), samples=0)


def test_an_unknown_melt_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected keyword argument 'sunshine'"):
        libsnow.melt(small(), sunshine=1)


def test_an_unstable_explicit_melt_is_refused():
    with pytest.raises(libsnow.SnowUnstableError, match="explicit"):
        libsnow.melt(small(), preset="radiation", explicit_update=1)


def test_a_non_finite_temperature_is_refused_before_any_step():
    bad = small()
    bad.add_temperature(-5.0)[3, 4, 5] = np.nan
    with pytest.raises(libsnow.SnowValueError, match="not finite"):
        libsnow.melt(bad, steps=1)
    assert bad.step == 0


def test_snowtool_melt_help_shows_the_flags(snowtool):
    h = snowtool("melt", "--help", check=0).stdout
    for flag in ("--preset", "--date", "--start", "--states", "--[no-]refraction", "--[no-]explicit-update",
                 "--t-snow-initial"):
        assert flag in h, flag
    assert "explicit limits" in h


def test_snowtool_melt_bad_values_exit_2_writing_nothing(snowtool, tmp_path):
    src = tmp_path / "in.h5"
    small().save(src)
    out = tmp_path / "out.h5"
    assert "range" in snowtool("melt", src, out, "--dt", "-1", check=2).stderr
    assert "HH:MM" in snowtool("melt", src, out, "--start", "25:00", check=2).stderr
    assert "sun, radiation" in snowtool("melt", src, out, "--preset", "moon", check=2).stderr
    assert "unstable" in snowtool("melt", src, out, "--preset", "radiation", "--explicit-update", check=2).stderr
    snowtool("melt", src, tmp_path / "no" / "out.h5", check=2)
    assert not out.exists()


def test_snowtool_melt_missing_input_exits_3(snowtool, tmp_path):
    snowtool("melt", tmp_path / "missing.h5", tmp_path / "out.h5", check=3)
    assert not (tmp_path / "out.h5").exists()


def read(path):
    with h5py.File(path, "r") as f:
        return (f["voxels/material"][...], f["voxels/temperature"][...], f.attrs["time"], f.attrs["step"],
                f["melt/clock"][...])


def test_resume_through_files_is_bitwise(snowtool, tmp_path):
    src = tmp_path / "in.h5"
    small().save(src)
    snowtool("melt", src, tmp_path / "all.h5", "--steps", "81", "--quiet", check=0)
    snowtool("melt", src, tmp_path / "half.h5", "--steps", "40", "--quiet", check=0)
    snowtool("melt", tmp_path / "half.h5", tmp_path / "rest.h5", "--steps", "41", "--quiet", check=0)
    a, b = read(tmp_path / "all.h5"), read(tmp_path / "rest.h5")
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert a[2:4] == b[2:4] and np.array_equal(a[4], b[4]) and a[3] == 81
    # The float64 state the next resume starts from, and the voxels are it rounded (docs/melt.md).
    with h5py.File(tmp_path / "all.h5") as fa, h5py.File(tmp_path / "rest.h5") as fb:
        sa, sb = fa["melt/temperature64"][...], fb["melt/temperature64"][...]
    assert sa.dtype == np.float64 and np.array_equal(sa, sb)
    assert np.array_equal(sa.astype(np.float32), a[1])
    # The same through Python, preset first and flags over it.
    scene = small()
    libsnow.melt(scene, preset="sun", steps=81)
    assert np.array_equal(scene.material, a[0]) and np.array_equal(scene.temperature, a[1])


@pytest.fixture(scope="module")
def warm_cylinder_melt(snowtool, tmp_path_factory):
    """3 steps of snowtool melt on a cylinder whose file holds 30 C objects,
    with --t-object 80 and --states: the output, the frames folder, stdout."""
    tmp = tmp_path_factory.mktemp("melt_states")
    scene = small("cylinder", 24, 2)
    t = np.where(scene.material == libsnow.OBJECT, 30.0, -5.0).astype(np.float32)
    warm = libsnow.Scene.from_arrays(scene.material, temperature=t)
    src = tmp / "warm.h5"
    warm.save(src)
    frames = tmp / "frames"
    frames.mkdir()
    run = snowtool("melt", src, tmp / "out.h5", "--steps", "3", "--t-object", "80", "--states", frames, check=0)
    return tmp / "out.h5", frames, run.stdout


def test_snowtool_melt_prints_the_phase_breakdown(warm_cylinder_melt):
    stdout = warm_cylinder_melt[2]
    assert "rays" in stdout and "conduction" in stdout and "collapse" in stdout


def test_file_temperatures_win_over_the_flags(warm_cylinder_melt):
    m, temp, *_ = read(warm_cylinder_melt[0])
    assert np.all(temp[m == libsnow.OBJECT] == 30.0)


def test_snowtool_melt_states_writes_a_file_per_step(warm_cylinder_melt):
    frames = warm_cylinder_melt[1]
    assert sorted(p.name for p in frames.iterdir()) == ["melt_00001.h5", "melt_00002.h5", "melt_00003.h5"]
    assert read(frames / "melt_00003.h5")[3] == 3
