"""pip as a user runs it (docs/conventions.md): a wheel of a clean copy of the
checkout and `pip install <checkout>` into a clean venv; then import,
version, snowtool."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import libsnow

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


def test_wheel_and_pip_install_into_a_clean_venv(tmp_path):
    src = clean_checkout(tmp_path / "libsnow")
    venv = tmp_path / "venv"
    run(sys.executable, "-m", "venv", venv)
    pip, python = venv / "bin" / "pip", venv / "bin" / "python"
    # One build directory for both commands, so the install does not
    # compile again; -O0 because this checks the packaging, not the speed.
    config = [f"-Cbuild-dir={tmp_path / 'build'}", "-Csetup-args=-Doptimization=0"]
    run(pip, "wheel", "--no-deps", "-q", "-w", tmp_path / "dist", *config, src)
    (wheel,) = (tmp_path / "dist").glob("libsnow-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for name in ("libsnow/__init__.py", "libsnow/py.typed", "libsnow/snowtool", ".libsnow.mesonpy.libs/libsnow.so"):
        assert name in names, (name, names)
    assert any(n.startswith("libsnow/_ffi.") for n in names)
    run(pip, "install", "-q", *config, src)
    out = run(python, "-c", "import importlib.metadata, libsnow; "
                            "print(libsnow.__version__, importlib.metadata.version('libsnow'), libsnow.__file__)",
              cwd=tmp_path).stdout.split()
    assert out[0] == out[1] == libsnow.__version__
    assert str(venv) in out[2]   # the venv's copy, not the checkout's
    assert run(venv / "bin" / "snowtool", "--version").stdout.split() == ["snowtool", libsnow.__version__]
    run(venv / "bin" / "snowtool", "scene", "post", "--size", 16, tmp_path / "p.h5", "--quiet")
    assert libsnow.Scene.load(tmp_path / "p.h5").counts() == libsnow.Scene.builtin("post", size=16).counts()
