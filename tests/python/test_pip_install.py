"""pip as a user runs it (docs/conventions.md): a wheel of a clean copy of the
checkout and `pip install <checkout>` into a clean venv; then import,
version, snowtool."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import libsnow
from libsnow._ffi import lib

ROOT = Path(__file__).resolve().parents[2]


def run(*args, **kwargs):
    return subprocess.run([str(a) for a in args], check=True, capture_output=True, text=True, timeout=900, **kwargs)


def clean_checkout(dest):
    """The checkout's files as git sees them (no build folders, no venv)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for name in filter(None, files):
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    return dest


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A wheel of a clean copy of the checkout, and `pip install <checkout>`
    into a clean venv: the wheel's file names, the venv and a scratch folder."""
    tmp = tmp_path_factory.mktemp("pip")
    src = clean_checkout(tmp / "libsnow")
    venv = tmp / "venv"
    run(sys.executable, "-m", "venv", venv)
    pip = venv / "bin" / "pip"
    # One build directory for both commands, so the install does not
    # compile again; -O0 because this checks the packaging, not the speed.
    config = [f"-Cbuild-dir={tmp / 'build'}", "-Csetup-args=-Doptimization=0"]
    run(pip, "wheel", "--no-deps", "-q", "-w", tmp / "dist", *config, src)
    (wheel,) = (tmp / "dist").glob("libsnow-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    run(pip, "install", "-q", *config, src)
    return names, venv, tmp


def test_the_wheel_holds_the_package_library_tool(installed):
    names = installed[0]
    for name in ("libsnow/__init__.py", "libsnow/py.typed", "libsnow/snowtool", ".libsnow.mesonpy.libs/libsnow.so"):
        assert name in names, (name, names)
    assert any(n.startswith("libsnow/_ffi.") for n in names)


def test_pip_install_puts_this_version_into_the_venv(installed):
    _, venv, tmp = installed
    out = run(venv / "bin" / "python", "-c", "import importlib.metadata, libsnow; "
              "print(libsnow.__version__, importlib.metadata.version('libsnow'), libsnow.__file__)",
              cwd=tmp).stdout.split()
    assert out[0] == out[1] == libsnow.__version__
    assert str(venv) in out[2]   # the venv's copy, not the checkout's


@pytest.mark.skipif(not lib.snow_export_has_vdb(), reason="built without OpenVDB")
def test_the_wheel_holds_the_openvdb_module_and_finds_it(installed):
    """The module libsnow loads for .vdb (docs/export.md, "VDB") is beside
    libsnow.so in the wheel, and the venv's libsnow finds it there."""
    names, venv, tmp = installed
    assert ".libsnow.mesonpy.libs/libsnow_vdb.so" in names, names
    run(venv / "bin" / "snowtool", "scene", "post", "--size", 16, tmp / "v.h5", "--quiet")
    run(venv / "bin" / "snowtool", "export", tmp / "v.h5", tmp / "v.vdb")
    assert (tmp / "v.vdb").read_bytes()[:4] == b" BDV"


def test_the_installed_snowtool_runs(installed):
    _, venv, tmp = installed
    assert run(venv / "bin" / "snowtool", "--version").stdout.split() == ["snowtool", libsnow.__version__]
    run(venv / "bin" / "snowtool", "scene", "post", "--size", 16, tmp / "p.h5", "--quiet")
    assert libsnow.Scene.load(tmp / "p.h5").counts() == libsnow.Scene.builtin("post", size=16).counts()
