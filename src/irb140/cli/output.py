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


#: The folders :func:`output_dir` made in this process, innermost first: a command that fails
#: removes those it left empty (:func:`remove_empty_outputs`).
CREATED: list[pathlib.Path] = []


def remove_empty_outputs() -> None:
    """Remove the output folders this process made and left empty (a refused or failed run)."""
    while CREATED:
        folder = CREATED.pop(0)
        try:
            folder.rmdir()  # only if empty
        except OSError:
            pass


def output_dir(path: str | pathlib.Path) -> pathlib.Path:
    """Create (if needed) and return an output folder.

    Raises
    ------
    IRB140Error
        When the folder cannot be created or is a file.
    """
    out = pathlib.Path(path)
    missing = [folder for folder in (out, *out.parents) if not folder.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
        CREATED.extend(missing)  # innermost first
    except OSError as err:
        raise IRB140Error(f"--out {str(out)!r}: cannot create the folder ({err.strerror})") from None
    return out


def progress(label: str, done: int, total: int) -> None:
    """Progress on stderr: on a terminal a one-line bar, ``label [####......] done/total``, redrawn
    in place and ended when done; elsewhere (a log file, a pipe) a plain line at each tenth of the
    way and at the end, never a carriage return."""
    stream = sys.stderr
    if not (hasattr(stream, "isatty") and stream.isatty()):
        tenth = (10 * done) // total if total else 10
        if done == total or tenth > _LOGGED.get(label, -1):
            _LOGGED[label] = tenth
            stream.write(f"{label}: {done}/{total}\n")
            stream.flush()
        if done == total:
            _LOGGED.pop(label, None)
        return
    width = 30
    filled = int(width * done / total) if total else width
    stream.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    if done == total:
        stream.write("\n")
    stream.flush()


#: The last tenth :func:`progress` logged per label, off a terminal.
_LOGGED: dict[str, int] = {}
