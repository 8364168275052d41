"""Jets and the exact third derivatives they give, against finite differences and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.model.dynamics import path_dynamics, path_dynamics_rates
from irb140.model.jets import Jet, jet_cos, jet_sin
from irb140.model.parameters import RobotParameters
from irb140.path.joint_path import JointPath
from irb140.path.paths import preset


@settings(max_examples=30, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_sin_of_a_jet_is_the_taylor_series_of_the_composition(a, b, c):
    # u(t) = a + b t + c t^2; sin(u(t)) expanded to third order, against its closed-form derivatives.
    u = Jet([a, b, c, 0.0])
    s = jet_sin(u)
    d1 = np.cos(a) * b
    d2 = -np.sin(a) * b * b + np.cos(a) * 2 * c
    d3 = -np.cos(a) * b**3 - 3 * np.sin(a) * b * 2 * c
    assert np.allclose([s.derivative(1), s.derivative(2), s.derivative(3)], [d1, d2, d3], atol=1e-12)
    assert np.allclose((jet_sin(u) ** 2 + jet_cos(u) ** 2).c, [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    assert np.allclose((u * u.reciprocal()).c, [1.0, 0.0, 0.0, 0.0], atol=1e-9) if abs(a) > 0.1 else True


@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_phi_third_derivative_against_central_differences_of_phi_second(name):
    path = preset(name)
    jp = JointPath(RobotParameters(), path)
    s = np.linspace(path.s_range[0] + 0.01, path.s_range[1] - 0.01, 9)
    _, _, _, dddq = jp.sample3(s)
    h = 1e-4
    fd = (jp.sample(s + h)[2] - jp.sample(s - h)[2]) / (2 * h)
    assert np.allclose(dddq, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(dddq).max()))


@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_torque_coefficient_rates_against_central_differences(name):
    path = preset(name)
    params = RobotParameters()
    jp = JointPath(params, path)
    s = np.linspace(path.s_range[0] + 0.01, path.s_range[1] - 0.01, 9)
    pairs = path_dynamics_rates(params, *jp.sample3(s))
    h = 1e-5
    plus, minus, here = (
        path_dynamics(params, *jp.sample(s + h)),
        path_dynamics(params, *jp.sample(s - h)),
        path_dynamics(params, *jp.sample(s)),
    )
    for (value, rate), p, m, v in zip(pairs, plus, minus, here):
        assert np.allclose(value, v, rtol=0, atol=1e-12)
        fd = (p - m) / (2 * h)
        assert np.allclose(rate, fd, rtol=1e-5, atol=1e-5 * max(1.0, np.abs(rate).max()))
