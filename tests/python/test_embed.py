"""Embedding from C as the README says: the installed pkg-config file, no
extra flags, the binary runs; version macros; no unprefixed exports."""
import os
import re
import subprocess
from pathlib import Path

import pytest

import libsnow
from conftest import PREFIX

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PKG_CONFIG_PATH": str(PREFIX / "lib" / "pkgconfig")}


def pkg_config(*args):
    return subprocess.run(["pkg-config", *args, "libsnow"], env=ENV, capture_output=True, text=True,
                          check=True).stdout.split()


def build(source, exe):
    """cc SOURCE $(pkg-config --cflags --libs libsnow), the README's line."""
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", str(source), "-o", str(exe),
                    *pkg_config("--cflags", "--libs")], check=True)


@pytest.fixture(scope="module")
def embedded(tmp_path_factory):
    """examples/embed.c built with the README's line and run: its scene and stdout."""
    tmp = tmp_path_factory.mktemp("embed")
    exe = tmp / "embed"
    build(ROOT / "examples" / "embed.c", exe)
    out = tmp / "embedded.h5"
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}   # the .pc's rpath finds libsnow
    proc = subprocess.run([str(exe), str(out)], capture_output=True, text=True, check=True, env=env)
    return libsnow.Scene.load(out), proc.stdout


def test_embed_example_writes_its_scene(embedded):
    scene, _ = embedded
    assert scene.shape == (40, 32, 48)
    assert scene.counts()["snow"] == 3 * 48 * 32


def test_embed_example_prints_the_counts(embedded):
    scene, stdout = embedded
    assert f"{scene.counts()['object']} object" in stdout


def test_embed_example_records_its_history(embedded):
    scene, _ = embedded
    assert [name for name, _ in scene.history] == ["0_embed_example"]


def test_version_macros_match_the_library(tmp_path):
    src = tmp_path / "v.c"
    src.write_text('#include <stdio.h>\n#include <snow/snow.h>\n'
                   '#if SNOW_VERSION_NUMBER < SNOW_VERSION_ENCODE(0, 1, 0)\n#error too old\n#endif\n'
                   'int main(void) { printf("%d %d %d %s %s\\n", SNOW_VERSION_MAJOR, SNOW_VERSION_MINOR, '
                   'SNOW_VERSION_PATCH, SNOW_VERSION_STRING, snow_version()); return 0; }\n')
    build(src, tmp_path / "v")
    major, minor, patch, string, runtime = subprocess.run([str(tmp_path / "v")], capture_output=True, text=True,
                                                          check=True).stdout.split()
    assert string == runtime == f"{major}.{minor}.{patch}" == libsnow.__version__


def test_static_link_lists_the_dependencies():
    static = pkg_config("--static", "--libs")
    for lib in ("-lsnow", "-lhdf5", "-lpng16", "-lgomp", "-lm"):
        assert lib in static, (lib, static)
    assert "hdf5" in " ".join(pkg_config("--print-requires-private"))


def test_every_exported_symbol_is_prefixed():
    lib = PREFIX / "lib" / "libsnow.so"
    names = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True,
                           check=True).stdout.split("\n")
    symbols = [line.split()[-1] for line in names if line.strip()]
    assert len(symbols) > 100
    # No C symbol without the prefix. The optional OpenVDB unit (C++) also
    # exports the weak template instantiations of the library headers it uses
    # (OpenVDB needs them at default visibility, docs/export.md): those are
    # mangled names in third-party namespaces only, never one of ours.
    assert [s for s in symbols if not re.match(r"snow_|_Z", s)] == []
    mangled = [s for s in symbols if s.startswith("_Z")]
    if mangled:
        plain = subprocess.run(["c++filt"], input="\n".join(mangled), capture_output=True, text=True,
                               check=True).stdout.split("\n")
        assert [n for n in plain if n and not re.search(r"openvdb::|tbb::|std::|boost::|Imath", n)] == []
