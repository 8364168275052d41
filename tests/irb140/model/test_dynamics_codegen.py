"""The committed generated dynamics are what the generator produces now."""

from __future__ import annotations

import pytest

sympy = pytest.importorskip("sympy")


def test_generated_file_is_current():
    from irb140.model import dynamics_codegen

    committed = dynamics_codegen.OUTPUT.read_text()
    assert dynamics_codegen.generate() == committed, "run: python -m irb140.model.dynamics_codegen"


def test_generated_c_header_is_current():
    """The core's dynamics (dynamics_generated.h) come from the same expressions, regenerated with the Python."""
    from irb140.model import dynamics_codegen

    committed = dynamics_codegen.C_OUTPUT.read_text()
    assert dynamics_codegen.generate_c() == committed, "run: python -m irb140.model.dynamics_codegen"
