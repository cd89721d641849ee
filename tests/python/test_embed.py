"""The embedding example builds against the installed pkg-config file."""
import os
import subprocess
from pathlib import Path

import libsnow
from conftest import PREFIX

ROOT = Path(__file__).resolve().parents[2]


def test_embed_example_compiles_and_runs(tmp_path):
    env = {**os.environ, "PKG_CONFIG_PATH": str(PREFIX / "lib" / "pkgconfig")}
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "libsnow"], env=env, capture_output=True,
                           text=True, check=True).stdout.split()
    exe = tmp_path / "embed"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", str(ROOT / "examples" / "embed.c"),
                    "-o", str(exe), *flags, f"-Wl,-rpath,{PREFIX / 'lib'}"], check=True)
    out = tmp_path / "embedded.h5"
    proc = subprocess.run([str(exe), str(out)], capture_output=True, text=True, check=True)
    scene = libsnow.Scene.load(out)
    assert scene.shape == (40, 32, 48)
    c = scene.counts()
    assert f"{c['object']} object" in proc.stdout and c["snow"] == 3 * 48 * 32
    assert [name for name, _ in scene.history] == ["0_embed_example"]
