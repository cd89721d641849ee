"""The `snowtool` console script of a pip-installed libsnow: runs the
snowtool binary that the wheel keeps inside the package (pyproject.toml)."""
import os
import sys
from pathlib import Path


def main() -> None:
    exe = Path(__file__).with_name("snowtool")
    if not exe.is_file():
        sys.exit(f"snowtool: {exe} is missing (this libsnow was not installed from a wheel)")
    os.execv(str(exe), [str(exe), *sys.argv[1:]])
