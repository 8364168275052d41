"""The compiled core is the one built from the sources beside it, or the package says so."""

from __future__ import annotations

import hashlib
import pathlib

import pytest

from irb140 import binding

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_build_carries_the_digest_of_the_sources_beside_it():
    # setup.py's own way: the core's .c and .h files and the binding, sorted by their path.
    files = sorted(
        [p.relative_to(ROOT).as_posix() for p in (ROOT / "src" / "irb140" / "core").glob("*.[ch]")]
        + ["src/irb140/_core.c"]
    )
    digest = hashlib.sha256(b"".join((ROOT / f).read_bytes() for f in files)).hexdigest()
    assert binding.core.DIGEST == binding.sources_digest() == digest


def test_a_stale_build_is_refused_in_one_line_naming_the_remedy(monkeypatch):
    """An edit to a C source since the build (the digest differs): importing the core fails
    with the command that rebuilds it, instead of running a core older than its sources."""
    monkeypatch.setattr(binding, "sources_digest", lambda: "0" * 64)
    with pytest.raises(binding.CoreMissing, match=r"built from other sources than those in .*pip install -e \.") as err:
        binding._load()
    assert "\n" not in str(err.value)
