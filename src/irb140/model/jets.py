"""Truncated Taylor series ("jets") for exact derivatives along a path.

A :class:`Jet` holds the Taylor coefficients ``c_0 .. c_K`` of a function of one variable ``t``
at ``t = 0`` (each coefficient a float or an array over samples). Sums, products, integer powers,
``sin`` and ``cos`` of jets are exact to order ``K``, so any closed form built from them (the
forward kinematics, the generated dynamics) gives its derivatives along a curve to machine
precision, with no step size: this is how :meth:`irb140.path.joint_path.JointPath.sample3` gets
``Phi'''`` and :func:`irb140.model.dynamics.path_dynamics_rates` the rates of the torque
coefficients.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["Jet", "jet_cos", "jet_sin"]


class Jet:
    """Taylor coefficients ``c_0 .. c_K`` of a function of ``t`` at ``t = 0``.

    Parameters
    ----------
    coefficients : sequence of float or ndarray
        ``c_k = f^(k)(0) / k!``; arrays broadcast together (one value per sample).
    """

    __slots__ = ("c",)
    __array_priority__ = 1000  # numpy arrays defer to the jet's reflected operators

    def __init__(self, coefficients: Sequence) -> None:
        self.c = [np.asarray(v, dtype=float) for v in coefficients]

    @property
    def order(self) -> int:
        """Highest order ``K`` held."""
        return len(self.c) - 1

    def derivative(self, k: int) -> np.ndarray:
        """``f^(k)(0)`` (the coefficient times ``k!``)."""
        return self.c[k] * float(np.prod(np.arange(1, k + 1)))

    def _lift(self, other) -> "Jet":
        if isinstance(other, Jet):
            return other
        return Jet([other] + [0.0] * self.order)

    def __add__(self, other) -> "Jet":
        o = self._lift(other)
        return Jet([a + b for a, b in zip(self.c, o.c)])

    __radd__ = __add__

    def __neg__(self) -> "Jet":
        return Jet([-a for a in self.c])

    def __sub__(self, other) -> "Jet":
        return self + (-self._lift(other))

    def __rsub__(self, other) -> "Jet":
        return self._lift(other) - self

    def __mul__(self, other) -> "Jet":
        if not isinstance(other, Jet):
            return Jet([a * other for a in self.c])
        n = min(self.order, other.order) + 1
        return Jet([sum(self.c[j] * other.c[k - j] for j in range(k + 1)) for k in range(n)])

    __rmul__ = __mul__

    def __truediv__(self, other) -> "Jet":
        if isinstance(other, Jet):
            return self * other.reciprocal()
        return Jet([a / other for a in self.c])

    def __rtruediv__(self, other) -> "Jet":
        return self._lift(other) * self.reciprocal()

    def reciprocal(self) -> "Jet":
        """``1 / f`` (``c_0`` nonzero): ``sum_j c_j r_(k-j) = 0`` for ``k >= 1``."""
        r = [1.0 / self.c[0]]
        for k in range(1, len(self.c)):
            r.append(-sum(self.c[j] * r[k - j] for j in range(1, k + 1)) * r[0])
        return Jet(r)

    def __pow__(self, exponent: int) -> "Jet":
        if not isinstance(exponent, int) or exponent < 0:
            raise TypeError("jets take non-negative integer powers only")
        out = Jet([1.0] + [0.0] * self.order)
        for _ in range(exponent):
            out = out * self
        return out


def _sin_cos(u: Jet) -> tuple[Jet, Jet]:
    """``sin u`` and ``cos u`` together: ``k s_k = sum_j j u_j c_(k-j)``, ``k c_k = -sum_j j u_j s_(k-j)``."""
    s, c = [np.sin(u.c[0])], [np.cos(u.c[0])]
    for k in range(1, len(u.c)):
        s.append(sum(j * u.c[j] * c[k - j] for j in range(1, k + 1)) / k)
        c.append(-sum(j * u.c[j] * s[k - j] for j in range(1, k + 1)) / k)
    return Jet(s), Jet(c)


def jet_sin(u):
    """``sin`` of a jet (or of a float/array)."""
    return _sin_cos(u)[0] if isinstance(u, Jet) else np.sin(u)


def jet_cos(u):
    """``cos`` of a jet (or of a float/array)."""
    return _sin_cos(u)[1] if isinstance(u, Jet) else np.cos(u)
