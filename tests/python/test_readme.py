"""The README's snippets run as written and give the same picture from the
CLI and from Python (the only change: .venv/bin/ is where this test's
snowtool is installed)."""
import os
import re
import subprocess
from pathlib import Path

import numpy as np
from PIL import Image

import libsnow
from conftest import BIN

ROOT = Path(__file__).resolve().parents[2]


def blocks(language):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Using it"):text.index("## Layout")]
    return re.findall(rf"```{language}\n(.*?)```", section, flags=re.S)


def test_readme_pipelines_give_the_same_picture(tmp_path, monkeypatch):
    (shell,), (python,) = blocks("sh"), blocks("python")
    cli, py = tmp_path / "cli", tmp_path / "py"
    cli.mkdir(), py.mkdir()
    env = {**os.environ, "OMP_NUM_THREADS": "2"}
    proc = subprocess.run(["bash", "-euo", "pipefail", "-c", shell.replace(".venv/bin/", f"{BIN}/")], cwd=cli,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "below the horizon" not in proc.stderr
    monkeypatch.chdir(py)
    namespace = {}
    exec(compile(python, "README.md", "exec"), namespace)
    picture = np.asarray(Image.open(cli / "melted.png"))
    assert picture.shape == (360, 640, 3) and np.array_equal(namespace["image"], picture)
    assert libsnow.Scene.load(py / "melted.h5") == libsnow.Scene.load(cli / "melted.h5")
    history = [name.split("_", 1)[1] for name, _ in libsnow.Scene.load(cli / "melted.h5").history]
    assert history == ["scene", "fall", "accumulate", "melt"]
