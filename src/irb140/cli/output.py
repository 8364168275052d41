"""Helpers shared by the commands: JSON on stdout, tables, output folders."""

from __future__ import annotations

import json
import math
import pathlib
import sys
from typing import Any, Sequence

from ..errors import IRB140Error


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def print_json(obj: dict) -> None:
    """Print exactly one JSON object on stdout (non-finite numbers become null)."""
    sys.stdout.write(json.dumps(_clean(obj), indent=2) + "\n")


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
