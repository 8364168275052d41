"""The model's scaled copies and its payload, against the definitions written out here: every
inertial parameter multiplied by its factor, and a point mass merged by the parallel-axis theorem."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.errors import IRB140Error
from irb140.model.parameters import RobotParameters

BASE = RobotParameters()


def test_scaled_multiplies_every_mass_and_inertia_and_keeps_the_centres():
    s = BASE.scaled(0.5)
    assert s.masses == tuple(0.5 * m for m in BASE.masses)
    assert s.com == BASE.com
    for got, base in zip(s.inertia, BASE.inertia):
        assert np.array_equal(np.array(got), 0.5 * np.array(base))
    assert s.a == BASE.a and s.coulomb == BASE.coulomb  # geometry and friction untouched


def test_link_scaled_multiplies_each_link_by_its_own_factor():
    factors = (2.0, 1.0, 0.25)
    s = BASE.link_scaled(factors)
    assert s.masses == tuple(f * m for f, m in zip(factors, BASE.masses))
    assert s.com == BASE.com
    for f, got, base in zip(factors, s.inertia, BASE.inertia):
        assert np.array_equal(np.array(got), f * np.array(base))


def test_a_payload_is_merged_into_link_3_by_the_parallel_axis_theorem():
    """Written out: link 3 (mass m3 at c3) and a point mass m at the tool point (a3, 0, 0) of frame
    3 become one body of mass m3 + m at their mass-weighted centre, with inertia about it
    I3 + m3 (|r3|^2 1 - r3 r3^T) + m (|rt|^2 1 - rt rt^T), r from the new centre."""
    for mass in (1.0, 6.0):
        p = BASE.with_payload(mass)
        m3, c3, tool = BASE.masses[2], np.array(BASE.com[2]), np.array([BASE.a[2], 0.0, 0.0])
        com = (m3 * c3 + mass * tool) / (m3 + mass)
        inertia = np.array(BASE.inertia[2])
        for m, point in ((m3, c3), (mass, tool)):
            r = point - com
            inertia = inertia + m * (r @ r * np.eye(3) - np.outer(r, r))
        assert p.masses[:2] == BASE.masses[:2] and p.masses[2] == pytest.approx(m3 + mass, rel=1e-15)
        assert np.allclose(p.com[2], com, rtol=1e-14, atol=1e-16) and p.com[:2] == BASE.com[:2]
        assert np.allclose(p.inertia[2], inertia, rtol=1e-13, atol=1e-16)
        assert p.inertia[:2] == BASE.inertia[:2]


def test_no_payload_is_the_model_itself():
    assert BASE.with_payload(0.0) == BASE and BASE.with_payload(0) == BASE


@pytest.mark.parametrize("factor", [0.0, -0.5, math.inf, math.nan])
def test_a_scale_that_is_not_positive_and_finite_is_refused(factor):
    with pytest.raises(IRB140Error, match=r"inertial scale must be a positive number"):
        BASE.scaled(factor)
    with pytest.raises(IRB140Error, match=r"link mass scales must be three positive numbers"):
        BASE.link_scaled((1.0, factor, 1.0))


@pytest.mark.parametrize("factors", [(1.0, 1.0), (1.0, 1.0, 1.0, 1.0)])
def test_link_scales_are_three(factors):
    with pytest.raises(IRB140Error, match=r"link mass scales must be three positive numbers"):
        BASE.link_scaled(factors)


@pytest.mark.parametrize("mass", [-1.0, -1e-9, math.inf, math.nan])
def test_a_payload_that_is_not_a_non_negative_finite_mass_is_refused(mass):
    with pytest.raises(IRB140Error, match=r"payload must be a non-negative mass in kg"):
        BASE.with_payload(mass)


def test_small_scales_are_accepted():
    assert BASE.scaled(1e-3).masses[0] == pytest.approx(1e-3 * BASE.masses[0])
    assert BASE.link_scaled((0.5, 0.5, 0.5)).masses == BASE.scaled(0.5).masses
