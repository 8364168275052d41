"""The code's style: ruff's lint and format, as configured in pyproject.toml."""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
CODE = ["src", "orchestrator", "fmus", "tests", "benchmarks"]


def ruff() -> str:
    found = shutil.which("ruff", path=str(pathlib.Path(sys.executable).parent)) or shutil.which("ruff")
    if found is None:
        pytest.skip("ruff not installed: pip install -e '.[test]'")
    return found


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]])
def test_ruff_is_clean(command):
    proc = subprocess.run([ruff(), *command, *CODE], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-1000:]


def test_the_commit_message_hook_refuses_a_subject_longer_than_72_characters():
    """The pre-commit commit-msg hook, applied as pre-commit's pygrep applies a ``--multiline``
    pattern (the whole file, ``re.MULTILINE | re.DOTALL``): the subject only, not the body."""
    import re

    import yaml  # mkdocs's dependency

    config = yaml.safe_load((ROOT / ".pre-commit-config.yaml").read_text(encoding="utf-8"))
    assert "commit-msg" in config["default_install_hook_types"]
    (hook,) = [h for repo in config["repos"] for h in repo["hooks"] if h["id"] == "commit-subject-length"]
    assert hook["language"] == "pygrep" and hook["args"] == ["--multiline"] and hook["stages"] == ["commit-msg"]
    refuses = re.compile(hook["entry"].encode(), re.MULTILINE | re.DOTALL).search
    body = b"\n\n" + b"a body line may run longer than the subject may, " * 3 + b"\n# git's comment lines\n"
    assert refuses(b"x" * 73 + body)
    assert not refuses(b"x" * 72 + body)
    assert not refuses(b"Short subject\n")
