"""The reproduction's sections and how they are written: plain-text tables on stdout, CSV files
and ``report.md`` (the thesis's results chapter in our numbers).

A part of ``irb140 reproduce`` returns one :class:`Section`: its JSON results, its tables (the
same rows on stdout and in the report), its CSV files, its figures and the sentences that
explain each difference from the thesis. Nothing here computes a result.
"""

from __future__ import annotations

import csv
import math
import pathlib
from dataclasses import dataclass, field
from typing import Any, Sequence

from irb140.cli.output import table as text_table


@dataclass(frozen=True)
class Table:
    """A titled table: header cells and rows of already formatted cells."""

    title: str
    headers: Sequence[str]
    rows: Sequence[Sequence[Any]]
    #: Headers of columns measured with the clock (they differ between runs): left out of the
    #: tables written for the documentation, which a test compares with a fresh run's.
    timed: Sequence[str] = ()

    def without_timed(self) -> "Table":
        """The table without its clock-measured columns."""
        keep = [k for k, h in enumerate(self.headers) if h not in self.timed]
        return Table(self.title, [self.headers[k] for k in keep], [[row[k] for k in keep] for row in self.rows])


@dataclass(frozen=True)
class Gallery:
    """Figures in a grid (a markdown table of images): column labels, then ``(row label, [(caption, file)])``."""

    title: str
    columns: Sequence[str]
    rows: Sequence[tuple[str, Sequence[tuple[str, str]]]]


@dataclass(frozen=True)
class Section:
    """One part of the reproduction.

    Attributes
    ----------
    key : str
        The part's name (``table5.1``, ...), its key in the JSON output.
    title : str
        Heading in ``report.md``.
    intro : str
        What was run and how it is measured (one paragraph).
    results : dict
        JSON-ready results.
    tables : list of Table
    notes : list of str
        One sentence per difference from the thesis, with its explanation.
    figures : list of (str, str)
        Single figures: caption and file relative to the output folder.
    galleries : list of Gallery
    csv : dict
        File name -> (header, rows), written to the output folder.
    markdown : str
        Extra markdown (already formatted) placed after the tables.
    failed : list of str
        The cases that should have completed and did not, each ``"case (status)"``: the command
        exits with 1 naming them, after everything is written.
    verdict : str
        One sentence for the report's opening verdict: what was reproduced and how closely (a
        generic one from ``failed`` and ``notes`` where empty).
    """

    key: str
    title: str
    intro: str
    results: dict
    tables: list[Table] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figures: list[tuple[str, str]] = field(default_factory=list)
    galleries: list[Gallery] = field(default_factory=list)
    csv: dict = field(default_factory=dict)
    markdown: str = ""
    failed: list[str] = field(default_factory=list)
    verdict: str = ""


def _cell(value) -> str:
    return str(value).replace("|", "\\|")


def markdown_table(title: str | None, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table, with a ``###`` title when one is given (a ``|`` inside a cell is escaped)."""
    lines = [f"### {title}", ""] if title else []
    lines += ["| " + " | ".join(_cell(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def print_section(section: Section) -> None:
    """The section's tables as plain text on stdout (no markdown), then its notes."""
    print(f"\n{section.title}")
    for tab in section.tables:
        if tab.title:
            print(f"\n{tab.title}")
        plain = [[str(c).replace("**", "") for c in row] for row in tab.rows]
        print(text_table(list(tab.headers), plain))
    for note in section.notes:
        print(f"- {note}")


def write_csv_files(out: pathlib.Path, section: Section) -> list[pathlib.Path]:
    """Write the section's CSV files; returns their paths."""
    files = []
    for name, (header, rows) in section.csv.items():
        file = out / name
        with open(file, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(
                [["" if isinstance(v, float) and not math.isfinite(v) else v for v in row] for row in rows]
            )
        files.append(file)
    return files


def flat_rows(results: dict, first: str = "case") -> tuple[list[str], list[list]]:
    """CSV header and rows from ``{case: {key: value}}``: lists become ``key_1..``, dicts ``key.sub``."""

    def flatten(prefix: str, value, into: dict) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                flatten(f"{prefix}.{k}" if prefix else k, v, into)
        elif isinstance(value, (list, tuple)) and all(not isinstance(v, (dict, list, tuple)) for v in value):
            for i, v in enumerate(value):
                into[f"{prefix}_{i + 1}"] = v
        else:
            into[prefix] = value

    flat = {}
    for case, values in results.items():
        row: dict = {}
        flatten("", values, row)
        flat[case] = row
    header = list(dict.fromkeys(k for row in flat.values() for k in row))
    return [first, *header], [[case, *(row.get(k, "") for k in header)] for case, row in flat.items()]


def _gallery(g: Gallery) -> str:
    headers = ["", *g.columns]
    rows = [[label, *(f"![{caption}]({file})" for caption, file in cells)] for label, cells in g.rows]
    return f"**{g.title}**\n\n" + markdown_table(None, headers, rows)


def _provenance() -> str:
    """``irb140-topp X, commit Y, <UTC date>``: what wrote a report, and when."""
    import datetime
    import subprocess

    from irb140 import __version__

    root = pathlib.Path(__file__).resolve().parents[3]
    try:
        commit = (
            subprocess.run(
                ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "not a git checkout"
        )
    except (OSError, subprocess.SubprocessError):
        commit = "not a git checkout"
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"irb140-topp {__version__}, commit {commit}, {date}"


def _verdict(section: Section) -> str:
    """The section's line of the opening verdict: its own, or its first note (how close it came),
    and the cases that did not complete."""
    parts = [section.verdict or (section.notes[0].rstrip(".") if section.notes else "every case ran to its end")]
    if section.failed:
        parts.append(f"{len(section.failed)} case(s) did not complete: {', '.join(section.failed)}")
    more = len(section.notes) - (0 if section.verdict else 1)
    if more > 0:
        parts.append(f"{more} more difference(s) explained below")
    return f"- **{section.title}**: {'; '.join(parts)}."


def section_lines(section: Section, for_docs: bool = False) -> list[str]:
    """A section's markdown below its heading: what was run, its tables, its explained differences,
    and (in the report, not the docs) its figures and data files. ``for_docs``: the tables without
    their clock-measured columns, so that the text is the same at every run."""
    lines = [section.intro, ""]
    for tab in section.tables:
        tab = tab.without_timed() if for_docs else tab
        lines += [markdown_table(tab.title, tab.headers, tab.rows), ""]
    if section.markdown:
        lines += [section.markdown, ""]
    if section.notes:
        lines += [f"- {note}" for note in section.notes] + [""]
    if for_docs:
        return lines
    for caption, file in section.figures:
        lines += [f"![{caption}]({file})", "", f"*{caption}* (`{file}`)", ""]
    for g in section.galleries:
        lines += [_gallery(g), ""]
    if section.csv:
        lines += ["Data: " + ", ".join(f"`{name}`" for name in section.csv) + ".", ""]
    return lines


#: The first line of every file :func:`write_docs` writes.
DOCS_HEADER = (
    "<!-- generated by `irb140 reproduce --docs docs/generated`: do not edit; a test compares it with a fresh run -->"
)


def write_docs(folder: pathlib.Path, section: Section) -> pathlib.Path:
    """``folder/<part>.md``: the section as the documentation includes it (no figures, no timings)."""
    file = folder / f"{section.key}.md"
    lines = [DOCS_HEADER, "", f"## {section.title}", "", *section_lines(section, for_docs=True)]
    file.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return file


def write_report(out: pathlib.Path, sections: Sequence[Section]) -> pathlib.Path:
    """``report.md``: a verdict, then every section with its tables, figures and explained differences."""
    failed = [case for section in sections for case in section.failed]
    lines = [
        "# Reproduction of Røv (NTNU 2014), Chapters 4-7, in our numbers",
        "",
        f"Written by `irb140 reproduce --out` ({_provenance()}).",
        "",
        "**Verdict.** " + ("Every part reproduced." if not failed else f"{len(failed)} case(s) did not complete."),
        "",
        *[_verdict(section) for section in sections],
        "",
        "Each section gives the thesis's numbers beside ours, the figures, and one sentence per "
        "difference saying why. CSV files of every table are beside this file.",
        "",
    ]
    for section in sections:
        lines += [f"## {section.title}", "", *section_lines(section)]
    file = out / "report.md"
    file.write_text("\n".join(lines), encoding="utf-8")
    return file
