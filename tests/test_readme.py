"""The README's Python API block runs as written (a newcomer copies it)."""

from __future__ import annotations

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_block(heading: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split(f"\n## {heading}\n", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_python_api_block_runs(fmu_dir, tmp_path, monkeypatch):
    # From a scratch folder with the repository's scenarios beside it, as a user's checkout has.
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("IRB140_FMU_DIR", str(fmu_dir))
    code = readme_block("Python API")
    namespace: dict = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the README's own code
    # What the block's comments promise.
    assert 1.085 < namespace["seg"].bounds.max_ratio < 1.086  # hc-f's 8.5 %
    assert len(namespace["result"].rows) == 97  # the sl-s closed loop, as the comment says
    assert namespace["prof"].method == "optimal" and namespace["taught"].s_range[1] > 3.14159
    assert namespace["fig"].axes[0].get_xlabel() == "s, path coordinate (rad)"
    assert (tmp_path / "sl-s.ssp").exists()
