"""The layout: no import cycle among the project's modules (function-level imports included)."""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = {
    "irb140": ROOT / "src" / "irb140",
    "irb140_orchestrator": ROOT / "orchestrator",
    "irb140_fmus": ROOT / "fmus",
}


def modules() -> dict[str, pathlib.Path]:
    out = {}
    for package, root in PACKAGES.items():
        for file in root.rglob("*.py"):
            parts = [package, *file.relative_to(root).with_suffix("").parts]
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = file
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports anywhere in it (the top-level ``irb140``, which
    imports lazily inside its functions, left out)."""
    mods = modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for module, file in mods.items():
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            for name in names:
                while name and name not in mods:
                    name = name.rpartition(".")[0]
                # importing a.b.c runs the packages a.b's __init__ too
                while name and name != "irb140":
                    if name != module and not module.startswith(name + "."):
                        graph[module].add(name)
                    name = name.rpartition(".")[0]
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle():
    graph = import_graph()
    assert len(graph) > 50
    assert cycles(graph) == []


#: The longest a hand-written module may grow (lines); generated code is exempt.
MODULE_LINES = 800


def test_no_hand_written_module_is_longer_than_800_lines():
    long = {
        module: n
        for module, file in modules().items()
        if "generated" not in file.name and (n := len(file.read_text(encoding="utf-8").splitlines())) > MODULE_LINES
    }
    assert long == {}


#: The longest a hand-written function may grow (lines, its docstring included).
FUNCTION_LINES = 120


def test_no_hand_written_function_is_longer_than_120_lines():
    long = []
    for module, file in modules().items():
        if "generated" in file.name:
            continue
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > FUNCTION_LINES:
                    long.append(f"{module}.{node.name}: {lines}")
    assert long == []


def test_test_modules_share_helpers_through_one_module():
    """No test module imports another test module: what tests share is in ``tests/helpers.py``
    (or a fixture in a ``conftest.py``)."""
    offenders = []
    for file in (ROOT / "tests").rglob("test_*.py"):
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                last = node.module.rsplit(".", 1)[-1]
                if last.startswith("test_"):
                    offenders.append(f"{file.relative_to(ROOT)}: from {'.' * node.level}{node.module}")
    assert not offenders, offenders


def test_the_tree_needs_no_symlink():
    """A clone on any system (Windows has no symlinks by default) is the tree as committed."""
    import subprocess

    import pytest

    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    files = subprocess.run(["git", "ls-files", "-s"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    links = [line.split("\t", 1)[1] for line in files.splitlines() if line.startswith("120000")]
    assert links == []
