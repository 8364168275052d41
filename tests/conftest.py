"""Shared fixtures: the thesis robot and the thesis's published numbers."""

from __future__ import annotations

import os

import numpy as np
import pytest

from irb140 import IRB140, reference
from tests.helpers import SCENARIOS  # noqa: F401 - the shipped thesis scenarios, for fixtures


@pytest.fixture(scope="session", autouse=True)
def _one_blas_thread():
    """One BLAS thread in each test process, as the commands and the library's entry functions
    run (:mod:`irb140.blas`): xdist already runs one worker per core."""
    from irb140.blas import one_blas_thread

    with one_blas_thread():
        yield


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


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The units built once per test session, in one folder the xdist workers share: its builds
    (the Python units, the native ones per scenario) are locked, as a study's workers share theirs."""
    from irb140_fmus.build import ensure_built

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the session's folder, above each worker's own
    out = root / "fmus"
    ensure_built(out)
    return out
