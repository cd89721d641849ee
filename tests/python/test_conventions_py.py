"""The Python conventions (docs/conventions.md): stage modules that are also
the stage functions, TypeError for unknown keywords, Scene protocols and
docstrings, the CLI's render defaults, progress= and Ctrl-C."""
import inspect
import os
import signal
import subprocess
import sys
import textwrap
import time
import types
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import libsnow


def small(depth=2, size=24):
    return libsnow.Scene.builtin("lantern", size=size, snow_depth=depth)


def test_stage_modules_are_callable_modules():
    import libsnow.melt as m
    import libsnow.render as r
    from libsnow import accumulate, fall

    for module in (m, r, accumulate, fall):
        assert isinstance(module, types.ModuleType) and callable(module)
    assert m is libsnow.melt and m.defaults()["steps"] == 81 and callable(m.melt_sun)


def test_a_stage_module_has_the_signature_of_its_function():
    import libsnow.melt as m
    assert inspect.signature(libsnow.melt) == inspect.signature(m.melt)
    assert "progress" in inspect.signature(libsnow.render).parameters


def test_calling_a_stage_module_calls_its_function():
    import libsnow.melt as m
    assert libsnow.melt(small(), steps=2)["steps"] == 2 == m.melt(small(), steps=2)["steps"]


@pytest.mark.parametrize("call", [
    lambda s: libsnow.melt(s, stepz=3),
    lambda s: libsnow.render(s, widht=10),
    lambda s: libsnow.accumulate(s, particle=10),
    lambda s: libsnow.fall(s, flake=10),
    lambda s: libsnow.Snowfall(s, flake=10),
])
def test_unknown_keyword_is_a_type_error(call):
    with pytest.raises(TypeError):
        call(small())


def test_scene_from_an_array_is_a_clear_type_error():
    with pytest.raises(TypeError, match="from_arrays"):
        libsnow.Scene(np.zeros((4, 4, 4), np.uint8))


def test_scene_protocols():
    scene = small()
    with scene.copy() as c:
        assert c == scene and not (c != scene)
        assert np.asarray(c) is not None and np.shares_memory(np.asarray(c), c.material)
        assert np.array_equal(np.asarray(c, dtype=np.int32), scene.material.astype(np.int32))
        c.material[0, 0, 0] ^= 1
        assert c != scene
    with pytest.raises(libsnow.SnowError):
        c.material   # closed by the with block
    other = scene.copy()
    other.time = 5.0
    assert other != scene
    assert libsnow.Scene.from_arrays(scene.material) == libsnow.Scene.from_arrays(scene.material.copy())
    assert (scene == 3) is False and Scene_unhashable(scene)


def Scene_unhashable(scene):
    with pytest.raises(TypeError):
        hash(scene)
    return True


def _public_scene_members():
    for name, member in vars(libsnow.Scene).items():
        if name.startswith("_") and name not in ("__init__", "__eq__", "__array__"):
            continue
        yield name, member.fget if isinstance(member, property) else getattr(member, "__func__", member)


def test_every_public_member_is_documented():
    for name, target in _public_scene_members():
        assert inspect.getdoc(target), name


def test_every_public_member_is_typed():
    for name, target in _public_scene_members():
        assert inspect.signature(target).return_annotation is not inspect.Signature.empty or name == "__init__", name
    for function in (libsnow.melt.melt, libsnow.render.render, libsnow.accumulate.accumulate, libsnow.fall.fall,
                     libsnow.builtin_scenes):
        assert inspect.signature(function).return_annotation is not inspect.Signature.empty
    assert (Path(libsnow.__file__).parent / "py.typed").is_file()


def test_render_default_is_the_cli_default(snowtool, tmp_path):
    """The CLI draws a snowfall's flakes unless --no-flakes; so does Python."""
    scene = small()
    libsnow.fall(scene, flakes=300, steps=20, progress=False)
    path = tmp_path / "fallen.h5"
    scene.save(path)
    snowtool("render", path, tmp_path / "cli.png", "--width", 96, "--height", 72, "--quiet", check=0)
    cli = np.asarray(Image.open(tmp_path / "cli.png"))
    python = libsnow.render(libsnow.Scene.load(path), width=96, height=72, progress=False)
    assert np.array_equal(cli, python)
    bare = libsnow.render(scene, width=96, height=72, flakes=False, progress=False)
    assert not np.array_equal(bare, python)   # the flakes are in the default picture


def test_preview_module_runs_without_a_warning(tmp_path):
    small().save(tmp_path / "s.h5")
    proc = subprocess.run([sys.executable, "-W", "error", "-m", "libsnow.preview", str(tmp_path / "s.h5"),
                           str(tmp_path / "s.png")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr and (tmp_path / "s.png").exists()


def test_progress_reports_through_the_c_hook():
    for stage, call in (("render", lambda p: libsnow.render(small(), width=64, height=48, progress=p)),
                        ("melt", lambda p: libsnow.melt(small(), steps=4, progress=p)),
                        ("accumulate", lambda p: libsnow.accumulate(small(), particles=2000, progress=p)),
                        ("fall", lambda p: libsnow.fall(small(), flakes=20, steps=7, progress=p))):
        seen = []
        call(lambda *report: seen.append(report))
        assert seen and all(s == stage for s, _, _ in seen), (stage, seen)
        done = [d for _, d, _ in seen]
        assert done == sorted(done) and done[-1] == seen[-1][2], (stage, seen)
    with pytest.raises(TypeError, match="progress"):
        libsnow.melt(small(), steps=1, progress="yes")


def test_progress_is_silent_off_a_terminal(capsys):
    libsnow.melt(small(), steps=3)                   # stderr is not a terminal here: nothing
    assert capsys.readouterr().err == ""


def test_progress_on_request_uses_tqdm(capsys):
    pytest.importorskip("tqdm")
    libsnow.melt(small(), steps=3, progress=True)    # tqdm when installed
    err = capsys.readouterr().err
    assert "melt" in err and "3/3" in err and "it/s" in err


def test_progress_on_request_without_tqdm_is_a_text_line(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)   # not installed: a text line
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    libsnow.melt(small(), steps=3, progress=True)
    assert capsys.readouterr().err == "\rmelt: 1/3\rmelt: 2/3\rmelt: 3/3\n"


def test_an_exception_in_the_hook_stops_the_stage_consistently():
    def stop_at(n):
        def hook(stage, done, total):
            if done >= n:
                raise KeyboardInterrupt
        return hook

    scene = small()
    with pytest.raises(KeyboardInterrupt):
        libsnow.accumulate(scene, particles=100_000, progress=stop_at(2000))
    name, attrs = scene.history[-1]
    assert name.endswith("accumulate") and attrs.get("interrupted") == 1
    assert scene.counts()["snow"] > small().counts()["snow"]       # the particles dropped are kept
    scene = small()
    with pytest.raises(KeyboardInterrupt):
        libsnow.melt(scene, steps=10, progress=stop_at(3))
    name, attrs = scene.history[-1]
    assert name.endswith("melt") and attrs["steps"] == 3 and attrs["melt_step"] == 3
    # The three steps, as a three-step melt makes them.
    three = small()
    libsnow.melt(three, steps=3)
    assert np.array_equal(three.material, scene.material) and np.array_equal(three.temperature, scene.temperature)
    with pytest.raises(ZeroDivisionError):
        libsnow.render(small(), width=64, height=48, progress=lambda *a: 1 / 0)


CHILD = textwrap.dedent("""
    import signal, sys, time
    import libsnow
    signal.signal(signal.SIGINT, signal.default_int_handler)   # as in a terminal (a background job ignores it)
    stage = sys.argv[1]
    scene = libsnow.Scene.builtin("lantern", size=96 if stage == "melt" else 64, snow_depth=6)
    before = scene.copy()
    print("ready", flush=True)
    try:
        if stage == "render":
            libsnow.render(scene, width=960, height=720, quality="final", threads=1, progress=False)
        else:
            libsnow.melt(scene, preset="sun", progress=False, full_work=True)  # every ray every step: seconds, not one
        print("finished", time.monotonic(), flush=True)
    except KeyboardInterrupt:
        print("interrupted", time.monotonic(), flush=True)
        if stage == "render":
            assert scene == before
        else:
            name, attrs = scene.history[-1]
            assert name.endswith("melt") and 0 < attrs["steps"] < 81 and attrs["melt_step"] == attrs["steps"]
        print("consistent", flush=True)
""")


@pytest.mark.parametrize("stage", ["render", "melt"])
def test_ctrl_c_raises_keyboard_interrupt_within_a_second(tmp_path, stage):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    child = subprocess.Popen([sys.executable, str(script), stage], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    assert child.returncode == 0, err
    words = out.split()
    assert words[0] == "interrupted" and words[-1] == "consistent", out
    assert float(words[1]) - sent < 1.0


def test_a_sun_below_the_horizon_warns():
    night = small()
    libsnow.melt(night, steps=1, start_hour=21.0, progress=False)
    with pytest.warns(libsnow.SnowWarning, match="below the horizon"):
        libsnow.render(night, width=16, height=16, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        libsnow.render(night, width=16, height=16, sun=(150, 35), progress=False)
