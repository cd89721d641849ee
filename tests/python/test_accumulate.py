"""libsnow.accumulate and `snowtool accumulate` (SPEC section 4)."""
import h5py
import numpy as np
import pytest

import libsnow
from libsnow._ffi import lib


def test_python_defaults_are_the_c_defaults():
    import inspect
    d = lib.snow_accumulate_def_default()
    params = inspect.signature(libsnow.accumulate).parameters
    for name in ("tc", "tg", "particles", "seed", "ts", "td", "alpha", "beta", "ka", "kb", "slide_threshold",
                 "catch_factor", "shelter_length", "landing_fall"):
        assert params[name].default == getattr(d, name), name
    assert tuple(params["wind"].default) == tuple(d.wind)
    assert params["reference"].default == bool(d.reference)
    assert (d.ts, d.td, d.alpha, d.beta, d.ka, d.kb, d.slide_threshold) == (-5, 5, 0.1, 0.2, 30, 0, 0.3)


@pytest.fixture(scope="module")
def lantern_run():
    """5000 particles on the 40^3 lantern, in place: the scene, its material
    before, and the counts."""
    s = libsnow.Scene.builtin("lantern", size=40, snow_depth=1)
    before = s.material.copy()
    r = libsnow.accumulate(s, tg=5, particles=5000)
    return s, before, r


def test_every_particle_is_deposited_or_lost(lantern_run):
    s, before, r = lantern_run
    assert r["deposited"] + r["lost"] == 5000


def test_each_deposited_particle_is_one_new_snow_voxel(lantern_run):
    s, before, r = lantern_run
    added = (before == libsnow.AIR) & (s.material == libsnow.SNOW)
    assert added.sum() == r["deposited"]
    steps = s.deposit_step[added]
    assert steps.min() >= 1 and steps.max() <= 5000


def test_nothing_solid_is_overwritten(lantern_run):
    s, before, r = lantern_run
    solid = before != libsnow.AIR
    np.testing.assert_array_equal(s.material[solid], before[solid])


def test_the_scene_step_advances_by_the_particles(lantern_run):
    s, before, r = lantern_run
    assert s.step == 5000


def test_the_history_entry_records_the_run(lantern_run):
    s, before, r = lantern_run
    name, h = s.history[-1]
    assert name.endswith("_accumulate")
    assert h["particles_deposited"] == r["deposited"] and h["particles_lost"] == r["lost"]
    assert h["tg"] == 5 and h["kb"] == 40 and h["seed"] == 1 and "wall_time_s" in h


def test_the_fast_path_gives_the_reference_grid():
    a = libsnow.Scene.builtin("post", size=32)
    b = a.copy()
    libsnow.accumulate(a, tg=5, particles=4000, kb=10, wind=(0.5, 0.2, 0))
    libsnow.accumulate(b, tg=5, particles=4000, kb=10, wind=(0.5, 0.2, 0), reference=True)
    np.testing.assert_array_equal(a.material, b.material)
    np.testing.assert_array_equal(a.deposit_step, b.deposit_step)


def _hanging(tg):
    """Overhanging snow voxels of the Tg pattern of thesis Fig. 6 at a
    reduced scale: 40^3 post, Kb = 40."""
    s = libsnow.Scene.builtin("post", size=40)
    libsnow.accumulate(s, tc=-10, tg=tg, particles=16000)
    m = s.material
    return int(((m[1:] == libsnow.SNOW) & (m[:-1] == libsnow.AIR)).sum())


def test_wet_snow_overhangs():
    assert _hanging(5) > 40


def test_dry_snow_does_not_overhang():
    assert _hanging(-5) <= 5


def _shape_measures():
    """bench/accumulate/shape.py: the measures of the docs' Fig. 6 table."""
    import importlib.util
    import os
    path = os.path.join(os.path.dirname(__file__), "..", "..", "bench", "accumulate", "shape.py")
    spec = importlib.util.spec_from_file_location("accumulate_shape", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fig6_matrix_shows_the_thesis_pattern_at_100k_particles():
    """Thesis Fig. 6 on the 100^3 post: crowns for Tg = 5 at every Tc and for
    Tg = 0 at Tc >= -15, none at Tg = 0, Tc = -20 and on colder ground; the
    caps dense (fill >= 0.85, SPEC section 4). 100 000 particles lie in the
    window of run lengths where the model shows this (docs/accumulate.md)."""
    shape = _shape_measures()
    for tg in (5, 0, -5):
        for tc in (-5, -10, -15, -20):
            s = libsnow.Scene.builtin("post", size=100)
            libsnow.accumulate(s, tc=tc, tg=tg, particles=100000)
            m = shape.measures(s.material)
            crown = m["overhang"] >= shape.CROWN_OVERHANG
            assert crown == shape.thesis_crown(tg, tc), (tg, tc, m)
            assert m["fill"] >= 0.85, (tg, tc, m)


def test_a_long_fall_is_a_new_landing_no_ridges_along_the_drip_line():
    """Particles that used up their moves on the cap and drop off its edge
    built one-voxel ridges and slots on the ground along the post's walls
    (warm cloud, D = 1); as a new landing after the fall they slide off such
    a ridge. 100^3 post, Tg = -5, Tc = -5, 200 000 particles."""
    shape = _shape_measures()
    ridges = {}
    for landing_fall in (0, 4):
        s = libsnow.Scene.builtin("post", size=100)
        libsnow.accumulate(s, tc=-5, tg=-5, particles=200000, landing_fall=landing_fall)
        ridges[landing_fall] = shape.ridges_near_post(s.material)
    assert ridges[0] >= 60 and ridges[4] <= 6, ridges


def test_bad_values_raise_value_error():
    s = libsnow.Scene.builtin("post", size=16)
    with pytest.raises(ValueError, match="tc"):
        libsnow.accumulate(s, tc=500)
    with pytest.raises(ValueError, match="wind"):
        libsnow.accumulate(s, wind=(0, 0, 2))
    with pytest.raises(ValueError, match="3 components"):
        libsnow.accumulate(s, wind=(1, 0))
    with pytest.raises(ValueError, match="seed"):
        libsnow.accumulate(s, seed=-1)
    with pytest.raises(ValueError, match="particles"):
        libsnow.accumulate(s, particles=-3)
    with pytest.raises(ValueError, match="landing_fall"):
        libsnow.accumulate(s, landing_fall=-1)
    assert s.counts()["snow"] == 0


def test_snowtool_records_the_largest_int64_seed_exactly(snowtool, tmp_path):
    """--seed takes 0..2^63 - 1 in every stage (the history holds int64)."""
    scene, out = tmp_path / "p.h5", tmp_path / "a.h5"
    snowtool("scene", "post", "--size", 16, "--quiet", "-o", scene, check=0)
    big = 2 ** 63 - 1
    snowtool("accumulate", scene, out, "--particles", 50, "--seed", big, "--quiet", check=0)
    with h5py.File(out) as f:
        assert int(f["history/1_accumulate"].attrs["seed"]) == big


def test_snowtool_refuses_a_seed_outside_int64_naming_the_range(snowtool, tmp_path):
    """A seed past 2^63 - 1, negative or not a number exits 2 naming the range."""
    scene = tmp_path / "p.h5"
    snowtool("scene", "post", "--size", 16, "--quiet", "-o", scene, check=0)
    for stage in ("accumulate", "fall", "melt"):
        for bad in (2 ** 63, -1, "7x"):
            proc = snowtool(stage, scene, tmp_path / "b.h5", "--seed", bad, check=2)
            assert "9223372036854775807" in proc.stderr and not (tmp_path / "b.h5").exists(), (stage, bad)


@pytest.fixture(scope="module")
def snowtool_runs(snowtool, tmp_path_factory):
    """A 32^3 post, then 3000 particles on it, then 2000 more with wind, and
    the 3000 again by the plain algorithm; and the first run's stdout."""
    tmp = tmp_path_factory.mktemp("accumulate")
    scene, once, twice, ref = tmp / "p.h5", tmp / "a.h5", tmp / "b.h5", tmp / "r.h5"
    snowtool("scene", "post", "--size", 32, "--snow-depth", 1, "--quiet", "-o", scene, check=0)
    proc = snowtool("accumulate", scene, once, "--tc", -15, "--tg", 5, "--particles", 3000, "--seed", 9, check=0)
    snowtool("accumulate", once, twice, "--particles", 2000, "--wind", "0.3,0,0", "--quiet", check=0)
    snowtool("accumulate", scene, ref, "--tc", -15, "--tg", 5, "--particles", 3000, "--seed", 9,
             "--reference", "--quiet", check=0)
    return scene, once, twice, ref, proc.stdout


def test_snowtool_accumulate_prints_the_counts(snowtool_runs):
    assert "deposited" in snowtool_runs[4]


def test_snowtool_accumulate_adds_the_deposited_snow(snowtool_runs):
    scene, once, twice = snowtool_runs[:3]
    with h5py.File(scene) as f0, h5py.File(once) as f1, h5py.File(twice) as f2:
        m0, m1, m2 = (f["voxels/material"][...] for f in (f0, f1, f2))
        h1 = f1["history/1_accumulate"].attrs
        h2 = f2["history/2_accumulate"].attrs
        assert (m1 == 1).sum() - (m0 == 1).sum() == h1["particles_deposited"]
        assert (m2 == 1).sum() - (m1 == 1).sum() == h2["particles_deposited"]
        assert h1["particles_deposited"] + h1["particles_lost"] == 3000


def test_snowtool_accumulate_records_its_parameters(snowtool_runs):
    scene, once, twice = snowtool_runs[:3]
    with h5py.File(once) as f1, h5py.File(twice) as f2:
        h1 = f1["history/1_accumulate"].attrs
        h2 = f2["history/2_accumulate"].attrs
        assert h1["tc"] == -15 and h1["tg"] == 5 and h1["seed"] == 9 and h1["reference"] == 0
        assert list(h2["wind"]) == [0.3, 0, 0]


def test_snowtool_accumulate_continues_the_steps(snowtool_runs):
    twice = snowtool_runs[2]
    with h5py.File(twice) as f2:
        assert f2["history/2_accumulate"].attrs["first_step"] == 3001
        assert f2.attrs["step"] == 5000
        assert f2["voxels/deposit_step"][...].max() <= 5000


def test_snowtool_accumulate_reference_gives_the_same_grid(snowtool_runs):
    once, ref = snowtool_runs[1], snowtool_runs[3]
    with h5py.File(once) as f1, h5py.File(ref) as fr:
        np.testing.assert_array_equal(f1["voxels/material"][...], fr["voxels/material"][...])


def test_snowtool_accumulate_bad_input(snowtool, tmp_path):
    scene = tmp_path / "p.h5"
    snowtool("scene", "post", "--size", 16, "--quiet", "-o", scene, check=0)
    out = tmp_path / "o.h5"
    for args, code, text in [
        (("--tc", "abc"), 2, "--tc"),
        (("--tg", "1000"), 2, "allowed range"),
        (("--particles", "-5"), 2, "--particles"),
        (("--wind", "1,2"), 2, "--wind"),
        (("--wind", "0,0,3"), 2, "0.9"),
        (("--kb", "0.5"), 2, "kb"),
        (("--bogus",), 2, "unknown flag"),
    ]:
        proc = snowtool("accumulate", scene, out, *args)
        assert proc.returncode == code, (args, proc.stderr)
        assert text in proc.stderr, (args, proc.stderr)
        assert not out.exists()
    proc = snowtool("accumulate", tmp_path / "missing.h5", out)
    assert proc.returncode == 3 and "missing.h5" in proc.stderr
    proc = snowtool("accumulate", scene, tmp_path / "no" / "dir.h5")
    assert proc.returncode == 2
    proc = snowtool("accumulate", scene)
    assert proc.returncode == 2
    proc = snowtool("accumulate", "--help", check=0)
    for flag in ("--tc", "--tg", "--particles", "--wind", "--seed", "--[no-]reference", "--ts", "--td",
                 "--alpha", "--beta", "--ka", "--kb", "--slide-threshold", "--catch-factor", "--shelter-length",
                 "--landing-fall"):
        assert flag in proc.stdout


def test_fast_equals_reference_on_random_scenes():
    """Random blocks, roofs, pre-laid snow with deposit steps newer than the
    clock, random wind, shelter, thresholds: both paths lay the same voxels."""
    rng = np.random.default_rng(11)
    for _ in range(25):
        nx, ny, nz = rng.integers(3, 20, 3)
        m = np.zeros((nz, ny, nx), np.uint8)
        m[0] = libsnow.GROUND
        for _ in range(rng.integers(0, 6)):
            x0, y0, z0 = rng.integers(0, nx), rng.integers(0, ny), rng.integers(1, nz)
            m[rng.integers(0, z0 + 1):z0, y0:y0 + rng.integers(1, 6), x0:x0 + rng.integers(1, 6)] = rng.choice([1, 2])
        if rng.random() < 0.3:
            m[nz - 3, : ny // 2, :] = libsnow.OBJECT
        dep = (rng.integers(0, 50, m.shape) * (m == libsnow.SNOW)).astype(np.uint32)
        windy = rng.random() < 0.6
        kw = dict(tc=float(rng.uniform(-25, 0)), tg=float(rng.uniform(-5, 5)), particles=int(rng.integers(50, 1500)),
                  kb=float(rng.integers(1, 12)), seed=int(rng.integers(0, 1000)),
                  wind=(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(-1, 0.5)))
                  if windy else (0.0, 0.0, 0.0),
                  shelter_length=int(rng.integers(0, 10)), slide_threshold=float(rng.uniform(0, 0.8)),
                  catch_factor=float(rng.uniform(1, 3)), landing_fall=int(rng.integers(0, 6)))
        a = libsnow.Scene.from_arrays(m, deposit_step=dep)
        b = a.copy()
        assert libsnow.accumulate(a, **kw) == libsnow.accumulate(b, reference=True, **kw)
        np.testing.assert_array_equal(a.material, b.material, err_msg=str(kw))
        np.testing.assert_array_equal(a.deposit_step, b.deposit_step, err_msg=str(kw))
        solid = m != libsnow.AIR
        np.testing.assert_array_equal(a.material[solid], m[solid])
