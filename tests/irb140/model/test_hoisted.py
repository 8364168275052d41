"""The hot-path dynamics (parameter-only products folded into constants) equal M, C, G."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.model import dynamics_generated as gen
from irb140.model.parameters import RobotParameters

angle = st.floats(-3.2, 3.2)
rate = st.floats(-6.0, 6.0)
vec = st.tuples(rate, rate, rate)
# The thesis robot, and one far from it: heavier links, a payload (every constant changes).
PARAMS = (RobotParameters(), RobotParameters().scaled(1.7).link_scaled((0.6, 1.4, 0.9)).with_payload(5.0))


@settings(max_examples=150, deadline=None)
@given(q=st.tuples(angle, angle, angle), qd=vec, w=vec, a=vec, which=st.sampled_from((0, 1)))
def test_hoisted_forms_equal_the_closed_form_dynamics(q, qd, w, a, which):
    params = PARAMS[which]
    p, k = params.dynamic_vector(), params.hoisted_vector()
    m, c, g = np.array(gen.mass_matrix(q, p)), np.array(gen.coriolis_matrix(q, qd, p)), np.array(gen.gravity(q, p))
    m_k, bias_k = gen.mass_matrix_and_bias_k(q, qd, k)
    scale = (
        1.0
        + np.abs(m).max() * (1.0 + max(map(abs, qd)) ** 2 + max(map(abs, a)) + max(map(abs, w)) ** 2)
        + np.abs(g).max()
    )
    assert np.abs(np.array(m_k) - m).max() <= 1e-13 * scale
    assert np.abs(np.array(bias_k) - (c @ np.array(qd) + g)).max() <= 1e-13 * scale
    tau = m @ np.array(a) + c @ np.array(w) + g
    assert np.abs(np.array(gen.torque_k(q, qd, w, a, k)) - tau).max() <= 1e-13 * scale


def test_hoisted_constants_follow_the_parameters():
    base = RobotParameters()
    heavy = base.with_payload(3.0)
    assert heavy.hoisted_vector() != base.hoisted_vector()
    assert base.hoisted_vector() is base.hoisted_vector()  # computed once per parameter set
