"""Helpers shared by the commands: JSON on stdout, tables, output folders."""

from __future__ import annotations

import pathlib
import sys
from typing import Any, Sequence

from irb140.errors import IRB140Error
from irb140.strict_json import dumps, strict_json  # noqa: F401  (the commands' JSON)

#: Whether this process has printed its JSON object (a command prints exactly one).
JSON_PRINTED = False


def print_json(obj: dict) -> None:
    """Print exactly one JSON object on stdout (non-finite numbers become null)."""
    global JSON_PRINTED
    sys.stdout.write(dumps(obj) + "\n")
    JSON_PRINTED = True


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain-text table with right-aligned columns."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[k]) for r in cells) for k in range(len(headers))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def output_dir(path: str | pathlib.Path) -> pathlib.Path:
    """Create (if needed) and return an output folder.

    Raises
    ------
    IRB140Error
        When the folder cannot be created or is a file.
    """
    out = pathlib.Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise IRB140Error(f"--out {str(out)!r}: cannot create the folder ({err.strerror})") from None
    return out


def progress(label: str, done: int, total: int) -> None:
    """A one-line progress bar on stderr, ``label [####......] done/total``, ended when done."""
    width = 30
    filled = int(width * done / total) if total else width
    sys.stderr.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()
