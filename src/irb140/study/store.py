"""Results that are never lost: one CSV row appended (and flushed) as each case finishes.

A study folder holds ``study.json`` (what the study is: its kind, scenario, parameters and
columns, written before the first case runs) and ``<kind>.csv`` (a header, then one row per
finished case, in the order they finished, each with its case index). ``--resume`` checks that
``study.json`` describes the same study, reads the indexes already there and runs the others.
With pyarrow installed the rows are also written as ``<kind>.parquet`` at the end (or when the
study is interrupted).
"""

from __future__ import annotations

import csv
import json
import math
import os
import pathlib

from irb140.errors import StudyError


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


class ResultStore:
    """The rows of a study, appended to ``folder/<kind>.csv`` as cases finish.

    Parameters
    ----------
    folder : pathlib.Path
        The study folder.
    kind : str
        ``sweep`` or ``robustness`` (the file names).
    description : dict
        What the study is (JSON-ready); a resumed study must have the same.
    columns : list of str
        The CSV columns, ``case`` first.
    resume : bool
        Continue the study in the folder; otherwise the folder must not hold one.
    restart : bool
        Discard a study already in the folder.

    Raises
    ------
    StudyError
        A folder that holds another study, or a study when neither ``resume`` nor ``restart``.
    """

    def __init__(
        self,
        folder: pathlib.Path,
        kind: str,
        description: dict,
        columns: list[str],
        resume: bool = False,
        restart: bool = False,
    ):
        self.folder = pathlib.Path(folder)
        self.kind = kind
        self.columns = list(columns)
        self.csv_path = self.folder / f"{kind}.csv"
        self.meta_path = self.folder / "study.json"
        self.done: dict[int, dict] = {}
        meta = {"kind": kind, "columns": self.columns} | description
        existing = self.meta_path.exists() or self.csv_path.exists()
        if resume:
            if not self.meta_path.exists():
                raise StudyError(f"--resume: {self.folder} holds no study (no study.json)")
            old = json.loads(self.meta_path.read_text())
            for key in sorted(set(old) | set(meta)):
                if old.get(key) != meta.get(key):
                    raise StudyError(
                        f"--resume: the study in {self.folder} differs in {key!r} "
                        f"({_short(old.get(key))} there, {_short(meta.get(key))} now)"
                    )
            self.done = self._read()
        elif existing and not restart:
            count = len(self._read()) if self.csv_path.exists() else 0
            raise StudyError(
                f"--out {self.folder}: holds a study ({count} cases done); "
                "give --resume to complete it or --restart to discard it"
            )
        else:
            self.csv_path.unlink(missing_ok=True)
            (self.folder / f"{kind}.parquet").unlink(missing_ok=True)
            self.meta_path.write_text(json.dumps(meta, indent=2) + "\n")
        new_file = not self.csv_path.exists()
        if not new_file:
            with open(self.csv_path, "rb") as fh:
                cut = False
                if fh.seek(0, os.SEEK_END) > 0:
                    fh.seek(-1, os.SEEK_END)
                    cut = fh.read(1) != b"\n"  # (seek returns the position: never `seek() or read()`)
            if cut:  # the last row was cut short by a crash: the next starts on a line of its own
                with open(self.csv_path, "a", encoding="utf-8") as fh:
                    fh.write("\n")
        self._fh = open(self.csv_path, "a", newline="", encoding="utf-8")
        self._writer = csv.writer(self._fh)
        if new_file:
            self._writer.writerow(self.columns)
            self._fh.flush()

    def _read(self) -> dict[int, dict]:
        if not self.csv_path.exists():
            return {}
        with open(self.csv_path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames != self.columns:
                raise StudyError(f"{self.csv_path}: its columns are not this study's")
            rows = {}
            for row in reader:
                if None in row or any(v is None for v in row.values()):
                    continue  # a row cut short (or run together) by a crash: the case runs again
                try:
                    rows[int(row["case"])] = row
                except ValueError:
                    continue
        return rows

    def append(self, row: dict) -> None:
        """Write one finished case (``row["case"]`` its index) and flush it to disk."""
        self._writer.writerow([_cell(row.get(c)) for c in self.columns])
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.done[int(row["case"])] = {c: _cell(row.get(c)) for c in self.columns}

    def rows(self) -> list[dict]:
        """Every finished case, by index, with numbers, booleans and lists read back."""
        return [{c: _value(row[c]) for c in self.columns} for _, row in sorted(self.done.items())]

    def close(self) -> pathlib.Path | None:
        """Close the CSV and read back what it holds (a Ctrl-C between writing a row and recording
        it leaves the file the truth); write ``<kind>.parquet`` of every row when pyarrow is
        installed (its path)."""
        self._fh.close()
        self.done = self._read()
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return None
        rows = sorted(self.done.values(), key=lambda r: int(r["case"]))
        table = pa.table({c: _column([r[c] for r in rows]) for c in self.columns})
        path = self.folder / f"{self.kind}.parquet"
        pq.write_table(table, path)
        return path


def _value(text: str | None):
    """A CSV cell back as a Python value ("" -> None)."""
    if text is None or text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if text.startswith("["):
        try:
            return json.loads(text)
        except ValueError:
            return text
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number


def _column(cells: list[str]) -> list:
    """A CSV column back as booleans, numbers or text (empty cells: null), for Parquet."""
    filled = [c for c in cells if c != ""]
    if filled and all(c in ("true", "false") for c in filled):
        return [None if c == "" else c == "true" for c in cells]
    try:
        return [None if c == "" else float(c) for c in cells]
    except ValueError:
        return [None if c == "" else c for c in cells]


def _short(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."
