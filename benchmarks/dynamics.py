"""The closed loop's hot kernels, before and after folding the parameter-only products (issue 13).

Times, on the same inputs and the same way (best of --repeat timeit runs):

* the plant's dynamics, ``M(q)`` and the bias ``C(q, qd) qd + G(q)``: the generated
  ``mass_matrix_and_bias`` on the 35 parameters against ``mass_matrix_and_bias_k`` on the
  constants ``hoisted_constants(p)``;
* the controller's model torque ``M(q) a + C(q, qd) w + G(q)``: the three generated functions
  and the products against ``torque_k``;
* ``Phi'``, ``Phi''`` at a path point: numpy-free Cramer solves of the Jacobian
  (``solve3`` twice, ``jacobian``, ``jacobian_dot``) against the closed-form ``path_rates``;

and the generated Python against the same expressions in the numeric core (``irb140._core``):
``mass_matrix_and_bias_k`` and ``torque_k``.

Prints each ratio, with the largest difference of the two results.

    python benchmarks/dynamics.py [--repeat N]
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

from irb140.binding import core
from irb140.model import dynamics_generated as gen
from irb140.model.kinematics import jacobian, jacobian_dot, path_rates, solve3
from irb140.model.parameters import RobotParameters


def best(fn, repeat: int, number: int = 20000) -> float:
    """Best time of one call (s)."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def generic_torque(q, qd, w, a, p):
    m, c, g = gen.mass_matrix(q, p), gen.coriolis_matrix(q, qd, p), gen.gravity(q, p)
    return tuple(sum(m[i][j] * a[j] + c[i][j] * w[j] for j in range(3)) + g[i] for i in range(3))


def generic_rates(params, q, dp, ddp):
    jac = jacobian(params, q)
    dq = solve3(jac, dp)
    jd = jacobian_dot(params, q, dq)
    return dq, solve3(jac, tuple(ddp[i] - sum(jd[i][k] * dq[k] for k in range(3)) for i in range(3)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    params = RobotParameters()
    p, k = params.dynamic_vector(), params.hoisted_vector()
    q, qd, w, a = (0.3, -0.2, 0.4), (0.5, 0.6, -0.7), (0.1, 0.2, 0.3), (1.0, 2.0, 3.0)
    dp, ddp = (0.1, -0.3, 0.2), (0.5, 0.1, -0.4)
    cases = {
        "M and bias (plant)": (
            lambda: gen.mass_matrix_and_bias(q, qd, p),
            lambda: gen.mass_matrix_and_bias_k(q, qd, k),
        ),
        "M a + C w + G (controller)": (lambda: generic_torque(q, qd, w, a, p), lambda: gen.torque_k(q, qd, w, a, k)),
        "Phi', Phi'' (trajectory)": (lambda: generic_rates(params, q, dp, ddp), lambda: path_rates(params, q, dp, ddp)),
    }
    kb = params.hoisted_bytes()
    cases |= {
        "M and bias, core": (
            lambda: gen.mass_matrix_and_bias_k(q, qd, k),
            lambda: core.mass_matrix_and_bias(kb, q, qd),
        ),
        "M a + C w + G, core": (lambda: gen.torque_k(q, qd, w, a, k), lambda: core.torque(kb, q, qd, w, a)),
    }
    print(f"{'kernel':28s} {'before (us)':>12s} {'after (us)':>11s} {'ratio':>7s} {'max diff':>9s}")
    for label, (old, new) in cases.items():
        t_old, t_new = best(old, args.repeat), best(new, args.repeat)
        diff = np.abs(np.concatenate([np.ravel(x) for x in old()]) - np.concatenate([np.ravel(x) for x in new()])).max()
        print(f"{label:28s} {t_old * 1e6:12.2f} {t_new * 1e6:11.2f} {t_old / t_new:6.2f}x {diff:9.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
