"""Mutation-test the Python modules of ``python_mutants.toml`` with cosmic-ray, each against its
focused tests, and print each module's score and its survivors.

A mutant is *killed* when its tests fail (or time out); one that survives is a gap in the tests
unless the configuration lists it as equivalent (it changes no behaviour, with the reason). The
score counts the mutants that change behaviour: killed / (all - equivalent). cosmic-ray edits
the module in place and restores it after each mutant; run this in a checkout you are not
editing::

    pip install -e ".[mutation]"
    python tests/mutation/python_mutants.py [--only PATH_SUBSTRING] [--keep DIR] [--report]

Exit code 0 when every module reaches ``--goal`` (default 0.9), 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sqlite3
import subprocess
import sys
import tempfile
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = pathlib.Path(__file__).with_name("python_mutants.toml")


def cosmic_ray_config(module: dict) -> str:
    """The cosmic-ray session configuration of one module (TOML text)."""
    tests = " ".join(module["tests"])
    command = f"{sys.executable} -m pytest -x -q -p no:xdist -p no:cacheprovider -o addopts= {tests}"
    return (
        "[cosmic-ray]\n"
        f"module-path = {json.dumps(module['path'])}\n"
        f"timeout = {float(module.get('timeout', 120.0))}\n"
        "excluded-modules = []\n"
        f"test-command = {json.dumps(command)}\n\n"
        "[cosmic-ray.distributor]\n"
        'name = "local"\n'
    )


def keep_only(db: pathlib.Path, operators: list[str], functions: list[str] | None, every: int = 1) -> None:
    """Drop the session's mutants but those of ``operators`` (regular expressions matched against
    cosmic-ray's operator names) inside ``functions`` (its definition names; None: anywhere), and
    of those every ``every``-th in the order of their place in the file (a deterministic sample)."""
    patterns = [re.compile(p) for p in operators]
    with sqlite3.connect(db) as con:
        rows = con.execute(
            "SELECT job_id, operator_name, definition_name FROM mutation_specs "
            "ORDER BY start_pos_row, start_pos_col, operator_name, occurrence"
        ).fetchall()
        wanted = [
            job
            for job, operator, function in rows
            if any(p.search(operator) for p in patterns) and (functions is None or function in functions)
        ]
        kept = set(wanted[::every])
        drop = [job for job, _, _ in rows if job not in kept]
        con.executemany("DELETE FROM mutation_specs WHERE job_id = ?", [(j,) for j in drop])
        con.executemany("DELETE FROM work_items WHERE job_id = ?", [(j,) for j in drop])


def results(db: pathlib.Path) -> list[dict]:
    """Every mutant of the session: where, which operator, what it changed, how it ended."""
    with sqlite3.connect(db) as con:
        rows = con.execute(
            "SELECT s.definition_name, s.start_pos_row, s.operator_name, r.test_outcome, r.diff "
            "FROM mutation_specs s JOIN work_results r ON r.job_id = s.job_id ORDER BY s.start_pos_row"
        ).fetchall()
    return [
        {
            "function": f,
            "line": line,
            "operator": op.removeprefix("core/"),
            "outcome": (out or "").lower(),
            "diff": d,
        }
        for f, line, op, out, d in rows
    ]


def changed_line(diff: str) -> str:
    """The mutated line of a unified diff."""
    added = [line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    return added[0] if added else ""


def survivor_key(r: dict) -> str:
    """How ``equivalent`` names a mutant: its function, its operator and the line it makes
    (which stays the same while the code around it moves)."""
    return f"{r['function']} | {r['operator']} | {changed_line(r['diff'])}"


def run_module(
    module: dict, operators: list[str], folder: pathlib.Path, report_only: bool = False
) -> tuple[int, int, list[dict]]:
    """Mutate one module (or, ``report_only``, read its kept session); (killed, counted, survivors
    not listed as equivalent)."""
    name = pathlib.Path(module["path"]).stem
    config, db = folder / f"{name}.toml", folder / f"{name}.sqlite"
    if not report_only:
        config.write_text(cosmic_ray_config(module), encoding="utf-8")
        db.unlink(missing_ok=True)
        subprocess.run(["cosmic-ray", "init", str(config), str(db)], cwd=ROOT, check=True)
        keep_only(db, operators, module.get("functions"), int(module.get("sample_every", 1)))
        subprocess.run(["cosmic-ray", "exec", str(config), str(db)], cwd=ROOT, check=True)
    equivalent = set(module.get("equivalent", {}))
    killed = counted = 0
    survivors = []
    for r in results(db):
        if r["outcome"] == "incompetent":  # the mutant does not even import: not a test's job
            continue
        key = survivor_key(r)
        if r["outcome"] == "survived" and key in equivalent:
            continue
        counted += 1
        if r["outcome"] == "killed":
            killed += 1
        else:
            survivors.append(r)
    return killed, counted, survivors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="the modules whose path contains this")
    parser.add_argument("--keep", help="keep the sessions (configuration and sqlite) in this folder")
    parser.add_argument("--report", action="store_true", help="only score the sessions kept in --keep (no run)")
    parser.add_argument("--goal", type=float, default=0.9, help="the score every module must reach (0 to 1)")
    args = parser.parse_args()
    config = tomllib.loads(CONFIG.read_text(encoding="utf-8"))
    modules = config["module"]
    if args.only:
        modules = [m for m in modules if args.only in m["path"]]
    folder = pathlib.Path(args.keep or tempfile.mkdtemp(prefix="mutants-"))
    folder.mkdir(parents=True, exist_ok=True)
    short = False
    for module in modules:
        killed, counted, survivors = run_module(module, config["operators"], folder, args.report)
        score = killed / counted if counted else 1.0
        short |= score < args.goal
        print(f"{module['path']}: {killed}/{counted} killed, score {score:.1%}")
        for r in survivors:
            print(f"  survived (line {r['line']})  {survivor_key(r)}")
    return 1 if short else 0


if __name__ == "__main__":
    sys.exit(main())
