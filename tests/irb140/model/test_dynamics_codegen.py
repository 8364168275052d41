"""The committed generated dynamics are what the generator produces now."""

from __future__ import annotations

import pytest

sympy = pytest.importorskip("sympy")


def test_generated_file_is_current():
    from irb140.model import dynamics_codegen

    committed = dynamics_codegen.OUTPUT.read_text()
    assert dynamics_codegen.generate() == committed, "run: python -m irb140.model.dynamics_codegen"
