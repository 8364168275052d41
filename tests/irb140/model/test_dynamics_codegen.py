"""The committed generated dynamics are what the generator produces now."""

from __future__ import annotations

import pytest

#: Both on one xdist worker: the second derivation finds sympy's cache of the first.
pytestmark = pytest.mark.xdist_group("codegen")


@pytest.fixture
def dynamics_codegen():
    """The generator (sympy imported here, not when the suite is collected: it takes a second)."""
    pytest.importorskip("sympy")
    from irb140.model import dynamics_codegen

    return dynamics_codegen


def test_generated_file_is_current(dynamics_codegen):
    committed = dynamics_codegen.OUTPUT.read_text()
    assert dynamics_codegen.generate() == committed, "run: python -m irb140.model.dynamics_codegen"


def test_generated_c_header_is_current(dynamics_codegen):
    """The core's dynamics (dynamics_generated.h) come from the same expressions, regenerated with the Python."""
    committed = dynamics_codegen.C_OUTPUT.read_text()
    assert dynamics_codegen.generate_c() == committed, "run: python -m irb140.model.dynamics_codegen"
