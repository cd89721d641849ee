import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# Where snowtool and the pkg-config file were installed (default: the venv).
PREFIX = Path(os.environ.get("SNOW_PREFIX", sys.prefix))
BIN = PREFIX / "bin"


@pytest.fixture(scope="session")
def snowtool():
    path = BIN / "snowtool"
    assert path.exists(), f"{path} missing: run ./dev.sh setup"

    def run(*args, check=None):
        proc = subprocess.run([str(path), *map(str, args)], capture_output=True, text=True, timeout=300,
                              env={**os.environ, "OMP_NUM_THREADS": "2"})
        if check is not None:
            assert proc.returncode == check, (proc.returncode, proc.stdout, proc.stderr)
        return proc

    return run
