"""The documentation: the README's length, the site built with warnings as errors, and every
Python example of the guide run as written in a fresh folder."""

from __future__ import annotations

import pathlib
import re
import shlex
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
BLOCK = re.compile(r"(?:<!-- docs-test: before: (?P<before>[^\n]*?) -->\n)?```python\n(?P<code>.*?)```", re.S)


def python_pages() -> list[str]:
    return sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "```python" in p.read_text(encoding="utf-8"))


def test_the_readme_is_short():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, len(lines)


def test_the_site_builds_without_a_warning(tmp_path):
    mkdocs = shutil.which("mkdocs", path=str(pathlib.Path(sys.executable).parent)) or shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs not installed: pip install -e '.[docs]'")
    proc = subprocess.run(
        [mkdocs, "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "site" / "reference" / "api" / "index.html").read_text().count("run_scenario") >= 1


def test_every_guide_page_with_examples_is_found():
    assert "guide/python-api.md" in python_pages() and "guide/fmi-hosts.md" in python_pages()


@pytest.mark.parametrize("page", python_pages())
def test_the_examples_run_as_written(page, tmp_path):
    """Each page's Python blocks, in order, as one script in an empty folder (after the shell
    command a ``docs-test: before:`` comment gives, as a reader would have run it)."""
    text = (DOCS / page).read_text(encoding="utf-8")
    blocks = list(BLOCK.finditer(text))
    assert blocks
    for block in blocks:
        if block["before"]:
            argv = shlex.split(block["before"])
            assert argv[0] == "irb140"
            done = subprocess.run(
                [sys.executable, "-m", "irb140.cli.main", *argv[1:]],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert done.returncode == 0, done.stderr
    script = "\n\n".join(block["code"] for block in blocks)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"{page}:\n{proc.stderr[-3000:]}"
