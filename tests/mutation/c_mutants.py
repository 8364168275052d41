"""Apply each hand-written C mutant (``c_mutants.toml``) in turn, rebuild, run its tests.

A mutant is *killed* when its tests fail; one that survives is a gap in the tests, unless it is
marked equivalent (it changes no behaviour, with the reason). Every file is restored and the
core rebuilt at the end, whatever happens. Prints one line per mutant and the score over the
mutants that change behaviour::

    python tests/mutation/c_mutants.py [--only SUBSTRING]
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rebuild() -> None:
    subprocess.run(
        [sys.executable, "setup.py", "-q", "build_ext", "--inplace"], cwd=ROOT, check=True, capture_output=True
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run the mutants whose name contains this")
    args = parser.parse_args()
    mutants = tomllib.loads((pathlib.Path(__file__).with_name("c_mutants.toml")).read_text())["mutant"]
    if args.only:
        mutants = [m for m in mutants if args.only in m["name"]]
    killed = counted = 0
    for m in mutants:
        file = ROOT / m["file"]
        original = file.read_text()
        if original.count(m["old"]) != 1:
            print(f"{m['name']}: the text to mutate is not in {m['file']} exactly once", file=sys.stderr)
            return 2
        try:
            file.write_text(original.replace(m["old"], m["new"]))
            rebuild()
            run = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:xdist", "-o", "addopts=", *m["tests"]],
                cwd=ROOT,
                capture_output=True,
                text=True,
            )
        finally:
            file.write_text(original)
        caught = run.returncode != 0
        equivalent = m.get("equivalent")
        if not equivalent:
            counted += 1
            killed += caught
        if caught:
            print(f"killed    {m['name']}")
        elif equivalent:
            print(f"survived  {m['name']} (equivalent: {equivalent})")
        else:
            print(f"SURVIVED  {m['name']}: a gap in {', '.join(m['tests'])}")
    rebuild()
    print(f"score: {killed} of {counted} behaviour-changing mutants killed")
    return 0 if killed == counted else 1


if __name__ == "__main__":
    raise SystemExit(main())
