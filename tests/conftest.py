"""Shared fixtures: the thesis robot and the thesis's published numbers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from irb140 import IRB140, reference

#: The shipped thesis scenarios (the repository's ``scenarios/thesis``).
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios" / "thesis"


@pytest.fixture(scope="session")
def robot() -> IRB140:
    """The thesis IRB140 model."""
    return IRB140()


@pytest.fixture(scope="session")
def thesis():
    """The thesis's published results (transcribed in irb140.reference)."""
    return reference


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, fresh per test."""
    return np.random.default_rng(20140601)


def random_configuration(rng: np.random.Generator, elbow: str = "up") -> np.ndarray:
    """A joint configuration inside the limits, away from singularities, for an elbow."""
    for _ in range(MAX_DRAWS):
        q1 = rng.uniform(-3.0, 3.0)
        q2 = rng.uniform(-1.4, 1.8)
        q3 = rng.uniform(-1.45, 0.85) if elbow == "up" else rng.uniform(-3.9, -1.7)
        q = np.array([q1, q2, q3])
        r = 0.070 + 0.360 * np.sin(q2) + 0.445 * np.cos(q2 + q3)
        if r > 0.05 and abs(np.cos(q3)) > 0.05:
            return q
    raise AssertionError(f"no configuration away from singularities in {MAX_DRAWS} draws")


#: Every loop in test code has a cap: a bug must fail a test, never hang it.
MAX_DRAWS = 1000


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The four units built once per test session."""
    from irb140_fmus.build import build_all

    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out
