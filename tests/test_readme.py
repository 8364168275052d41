"""The README's Python example runs as written (a newcomer copies it), and the Python API
page's example keeps what its comments promise."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_readme_example_runs_in_an_empty_folder(tmp_path):
    (code,) = python_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    status, period, error = proc.stdout.split()
    assert status == "completed" and abs(float(period) - 0.3562) < 5e-5 and float(error) < 1e-3
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == ["errors.png", "joints.png", "task_space.png"]


def test_the_api_pages_library_example_keeps_its_comments_promises(fmu_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("IRB140_FMU_DIR", str(fmu_dir))
    blocks = python_blocks((ROOT / "docs" / "guide" / "python-api.md").read_text(encoding="utf-8"))
    (code,) = [b for b in blocks if "from irb140 import IRB140" in b]  # the library below the scripts' API
    namespace: dict = {"__name__": "docs"}
    exec(compile(code, "python-api.md", "exec"), namespace)  # noqa: S102 - the page's own code
    assert 1.085 < namespace["seg"].bounds.max_ratio < 1.086  # hc-f's 8.5 %
    assert len(namespace["result"].rows) == 97  # the sl-s closed loop, as the comment says
    assert namespace["prof"].method == "optimal" and namespace["taught"].s_range[1] > 3.14159
    assert namespace["fig"].axes[0].get_xlabel() == "s, path coordinate (rad)"
    assert (tmp_path / "sl-s.ssp").exists()
