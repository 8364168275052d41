"""Numerical parameters of the 3-DOF IRB140 model.

Every number is copied from the thesis (M. N. Røv, *Time Optimal Motion
Planning and Motion Control for Industrial Manipulators*, NTNU 2014); the
table or section is named beside it. The project never reads the thesis at
run time.

Inertia tensors (erratum 3). The thesis prints them non-symmetric (A.3–A.5)
and the Maple code and the S-function copy a different, also non-symmetric,
version. A physical inertia tensor is symmetric positive definite and obeys
the triangle inequality ``I_a + I_b >= I_c``. We take the symmetric part
``(I + I.T) / 2`` of the appendix tensors (A.3–A.5): it is the symmetric
matrix closest to the printed one (Frobenius norm) and favours neither printed
triangle. Only link 1 is affected (its (2,3) and (3,2) entries read
0.0703356 and -0.0627205; the mean is 0.00380755). :func:`check_inertia`
verifies every tensor when a :class:`RobotParameters` is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from irb140.binding import core
from irb140.errors import IRB140Error

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

#: Table 3.1 / Table 3.2: DH parameters (m, rad).
DH_A: Vec3 = (0.070, 0.360, 0.445)
DH_ALPHA: Vec3 = (-math.pi / 2, 0.0, 0.0)
DH_D: Vec3 = (0.352, 0.0, 0.0)
DH_THETA_OFFSET: Vec3 = (0.0, -math.pi / 2, math.pi / 2)

#: Table 3.3: link masses (kg).
MASSES: Vec3 = (34.655, 15.994, 20.862)

#: Section 3.2.2: r_{i-1,ci}, from the origin of frame i-1 to the centre of
#: mass of link i, expressed in frame i (m).
COM_FROM_PREVIOUS: Mat3 = (
    (0.08903, -0.02789, 0.04312),
    (0.19829, -0.09243, 0.00973),
    (0.07996, 0.00456, 0.00586),
)

#: Appendix A.3–A.5 as printed (kg m^2, about the centre of mass, frame i
#: axes). Non-symmetric: see the module docstring.
INERTIA_AS_PRINTED = (
    (
        (0.51205253974, 0.00136134, 0.051305),
        (0.00136134, 0.46407468859, 0.0703356),
        (0.051305, -0.0627205, 0.55411384358),
    ),
    (
        (0.0948179, -0.00385971, 0.037932),
        (-0.00385971, 0.32860416324, -0.00108897),
        (0.037932, -0.00108897, 0.27746300488),
    ),
    (
        (0.50006091595, -0.00186325, 0.000934876),
        (-0.00186325, 0.0751527, -0.0152041),
        (0.000934876, -0.0152041, 0.51542475434),
    ),
)

#: Section 3.2.4: gravity (m/s^2), along -z of frame 0.
GRAVITY = 9.81

#: Appendix D (S-function friction model): Coulomb (N m) and viscous
#: (N m s/rad) coefficients.
COULOMB: Vec3 = (21.522476573748172, 26.685483301181058, 9.699584289009023)
VISCOUS: Vec3 = (9.193839979114159, 5.106491748638457, 3.765788262834416)

#: Table 4.1: joint position (rad) and velocity (rad/s) limits.
Q_MIN: Vec3 = (-3.1415, -1.5708, -4.0143)
Q_MAX: Vec3 = (3.1415, 1.9199, 0.8727)
QD_MAX: Vec3 = (3.4907, 3.4907, 4.5379)

#: Section 5.2: the ABB controller's sample time (s).
SAMPLE_TIME = 0.004


def symmetrised(tensor) -> Mat3:
    """Symmetric part ``(I + I.T) / 2`` of a 3x3 tensor.

    Parameters
    ----------
    tensor : array_like, shape (3, 3)
        Inertia tensor as printed (kg m^2).

    Returns
    -------
    tuple of tuple of float
        The symmetric tensor (kg m^2).
    """
    t = np.asarray(tensor, dtype=float)
    s = 0.5 * (t + t.T)
    return tuple(tuple(float(v) for v in row) for row in s)  # type: ignore[return-value]


def check_inertia(tensor, link: int) -> None:
    """Raise if a tensor is not a physical inertia tensor.

    Parameters
    ----------
    tensor : array_like, shape (3, 3)
        Inertia about the centre of mass (kg m^2).
    link : int
        1-based link index, for the message.

    Raises
    ------
    IRB140Error
        When the tensor is not symmetric, not positive definite, or its
        principal moments violate the triangle inequality.
    """
    t = np.asarray(tensor, dtype=float)
    if t.shape != (3, 3):
        raise IRB140Error(f"inertia of link {link} has shape {t.shape}, expected (3, 3)")
    if not np.allclose(t, t.T, rtol=0.0, atol=1e-12):
        raise IRB140Error(f"inertia of link {link} is not symmetric")
    moments = np.linalg.eigvalsh(t)
    if moments[0] <= 0.0:
        raise IRB140Error(f"inertia of link {link} is not positive definite (moments {moments})")
    if moments[0] + moments[1] < moments[2] * (1.0 - 1e-12):
        raise IRB140Error(f"inertia of link {link} violates the triangle inequality (moments {moments})")


@dataclass(frozen=True)
class RobotParameters:
    """All numbers of the 3-DOF IRB140 model, thesis values by default.

    Attributes
    ----------
    a, alpha, d, theta_offset : tuple of float
        DH parameters of Table 3.1 (m, rad).
    masses : tuple of float
        Link masses (kg).
    com : tuple of tuple of float
        r_{i-1,ci} in frame i (m), Section 3.2.2.
    inertia : tuple of tuple of tuple of float
        Inertia about the centre of mass in frame-i axes (kg m^2), symmetric.
    gravity : float
        Gravity (m/s^2).
    coulomb, viscous : tuple of float
        Friction F = coulomb * sgn(qd) + viscous * qd (N m, N m s/rad).
    q_min, q_max, qd_max : tuple of float
        Joint limits (rad, rad/s).
    """

    a: Vec3 = DH_A
    alpha: Vec3 = DH_ALPHA
    d: Vec3 = DH_D
    theta_offset: Vec3 = DH_THETA_OFFSET
    masses: Vec3 = MASSES
    com: Mat3 = COM_FROM_PREVIOUS
    inertia: tuple[Mat3, Mat3, Mat3] = field(default_factory=lambda: tuple(symmetrised(t) for t in INERTIA_AS_PRINTED))
    gravity: float = GRAVITY
    coulomb: Vec3 = COULOMB
    viscous: Vec3 = VISCOUS
    q_min: Vec3 = Q_MIN
    q_max: Vec3 = Q_MAX
    qd_max: Vec3 = QD_MAX

    def __post_init__(self) -> None:
        if tuple(self.alpha) != DH_ALPHA or tuple(self.theta_offset) != DH_THETA_OFFSET:
            raise IRB140Error("alpha and theta_offset are structural and cannot be overridden")
        if float(self.d[1]) != 0.0 or float(self.d[2]) != 0.0:
            raise IRB140Error(f"d2 and d3 are structural zeros, got d = {self.d!r}")
        for name in ("a", "d", "masses", "coulomb", "viscous", "q_min", "q_max", "qd_max"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise IRB140Error(f"{name} must be three finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, values)
        for name in ("masses", "qd_max"):
            if min(getattr(self, name)) <= 0.0:
                raise IRB140Error(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("coulomb", "viscous"):
            if min(getattr(self, name)) < 0.0:
                raise IRB140Error(f"{name} must be non-negative, got {getattr(self, name)!r}")
        if any(lo >= hi for lo, hi in zip(self.q_min, self.q_max)):
            raise IRB140Error(f"q_min {self.q_min!r} must lie below q_max {self.q_max!r}")
        inertia = tuple(tuple(tuple(float(v) for v in row) for row in t) for t in self.inertia)
        for i, t in enumerate(inertia):
            check_inertia(t, i + 1)
        object.__setattr__(self, "inertia", inertia)
        com = tuple(tuple(float(v) for v in c) for c in self.com)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "_vector", self._build_vector())
        object.__setattr__(self, "arm", (self.a[0], self.a[1], self.a[2], self.d[0]))

    def _with_vector(self, vector: Sequence[float]) -> "RobotParameters":
        """A copy with the masses, centres of mass and inertias of a 35-parameter vector (the
        layout of :meth:`dynamic_vector`)."""
        links = [vector[5 + 10 * i : 15 + 10 * i] for i in range(3)]
        return replace(
            self,
            masses=tuple(float(link[0]) for link in links),
            com=tuple((float(link[1]), float(link[2]), float(link[3])) for link in links),
            inertia=tuple(
                ((link[4], link[5], link[6]), (link[5], link[7], link[8]), (link[6], link[8], link[9]))
                for link in links
            ),
        )

    def scaled(self, factor: float) -> "RobotParameters":
        """Copy with masses and inertias multiplied by ``factor`` (model mismatch).

        Parameters
        ----------
        factor : float
            Positive scale on every inertial parameter (dimensionless).

        Returns
        -------
        RobotParameters
            The scaled parameters; M, C and G scale by ``factor``.
        """
        if not (factor > 0.0 and math.isfinite(factor)):
            raise IRB140Error(f"inertial scale must be a positive number, got {factor!r}")
        return self._with_vector(core.model_parameters(self._vector, float(factor), (1.0, 1.0, 1.0), 0.0))

    def link_scaled(self, factors: Sequence[float]) -> "RobotParameters":
        """Copy with each link's mass and inertia multiplied by its own factor.

        The centre of mass stays where it is, so the link's mass, first moment
        (mass times centre of mass) and second moment (inertia) scale together.

        Parameters
        ----------
        factors : sequence of 3 float
            Positive scale per link (dimensionless).

        Returns
        -------
        RobotParameters
            The scaled parameters.
        """
        factors = tuple(float(f) for f in factors)
        if len(factors) != 3 or not all(f > 0.0 and math.isfinite(f) for f in factors):
            raise IRB140Error(f"link mass scales must be three positive numbers, got {factors!r}")
        return self._with_vector(core.model_parameters(self._vector, 1.0, factors, 0.0))

    def with_payload(self, mass: float) -> "RobotParameters":
        """Copy with a point mass at the tool point, merged into link 3.

        The tool point is the origin of frame 3, at ``r_{2,3} = (a3, 0, 0)``
        in frame 3. The merged link has mass ``m3 + m``, its centre of mass
        at the mass-weighted mean, and its inertia about the new centre of
        mass by the parallel-axis theorem (a point mass has no inertia of
        its own).

        Parameters
        ----------
        mass : float
            Payload (kg), non-negative; the IRB140's rated payload is 6 kg.

        Returns
        -------
        RobotParameters
            The parameters with the payload.
        """
        mass = float(mass)
        if not (mass >= 0.0 and math.isfinite(mass)):
            raise IRB140Error(f"payload must be a non-negative mass in kg, got {mass!r}")
        if mass == 0.0:
            return self
        return self._with_vector(core.model_parameters(self._vector, 1.0, (1.0, 1.0, 1.0), mass))

    def modified(
        self, inertia_scale: float = 1.0, mass_scale: Sequence[float] = (1.0, 1.0, 1.0), payload: float = 0.0
    ) -> "RobotParameters":
        """:meth:`scaled`, :meth:`link_scaled` and :meth:`with_payload` at once (one pass of the
        numeric core's, as a native plant unit makes its arm): every mass and inertia times
        ``inertia_scale``, each link's also times its ``mass_scale``, then the payload (kg) at the
        tool point.

        Returns
        -------
        RobotParameters
            The modified parameters.
        """
        factors = tuple(float(f) for f in mass_scale)
        if not (inertia_scale > 0.0 and math.isfinite(inertia_scale)):
            raise IRB140Error(f"inertial scale must be a positive number, got {inertia_scale!r}")
        if len(factors) != 3 or not all(f > 0.0 and math.isfinite(f) for f in factors):
            raise IRB140Error(f"link mass scales must be three positive numbers, got {factors!r}")
        if not (payload >= 0.0 and math.isfinite(payload)):
            raise IRB140Error(f"payload must be a non-negative mass in kg, got {payload!r}")
        return self._with_vector(core.model_parameters(self._vector, float(inertia_scale), factors, float(payload)))

    def dynamic_vector(self) -> tuple[float, ...]:
        """Flat parameter vector used by the generated dynamics code (cached).

        Returns
        -------
        tuple of float
            See :meth:`_build_vector`.
        """
        return self._vector  # type: ignore[attr-defined]

    def hoisted_vector(self) -> tuple[float, ...]:
        """The constants of the generated dynamics (``mass_matrix_and_bias_k``, ``torque_k``):
        every parameter-only product of M, C, G, made by the numeric core on first use and cached.

        Returns
        -------
        tuple of float
            The constants (SI units).
        """
        k = self.__dict__.get("_hoisted")
        if k is None:
            k = tuple(np.frombuffer(self.hoisted_bytes()).tolist())
            object.__setattr__(self, "_hoisted", k)
        return k

    def hoisted_bytes(self) -> bytes:
        """:meth:`hoisted_vector` as the packed doubles the numeric core reads (cached).

        Returns
        -------
        bytes
            The constants in native byte order, 8 bytes each.
        """
        b = self.__dict__.get("_hoisted_bytes")
        if b is None:
            b = core.model_constants(self._vector)
            object.__setattr__(self, "_hoisted_bytes", b)
        return b

    def _build_vector(self) -> tuple[float, ...]:
        """Flat parameter vector used by the generated dynamics code.

        Returns
        -------
        tuple of float
            ``(a1, a2, a3, d1, g, m1, c1x, c1y, c1z, I1xx, I1xy, I1xz, I1yy,
            I1yz, I1zz, m2, ..., I3zz)``: 5 + 3 * 10 = 35 numbers (SI units).
        """
        out = [self.a[0], self.a[1], self.a[2], self.d[0], self.gravity]
        for m, c, t in zip(self.masses, self.com, self.inertia):
            out += [m, c[0], c[1], c[2], t[0][0], t[0][1], t[0][2], t[1][1], t[1][2], t[2][2]]
        return tuple(out)
