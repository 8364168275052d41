"""Velocity profiles sd = h(s), their period and their feasibility (thesis Section 4.2.3).

* :class:`VelocityProfile`: what every profile offers (this module's splines and
  :class:`irb140.planning.topp.optimal.OptimalProfile`), so that nothing dispatches on its kind;
* :func:`bound_curve`: ``sd_max(s) = min_i qd_max_i / |phi'_i(s)|`` (4.14)
  and the binding joint;
* :class:`SplineProfile`: h(s) through (s, sd) points with the interpolants
  the thesis compares (natural cubic, the one it used; not-a-knot; pchip),
  all from :mod:`scipy.interpolate`;
* :func:`planned_period`: ``T = integral ds / h(s)`` (4.9);
* :func:`check_velocity_bounds`: the largest ``h(s) / sd_max(s)`` on a dense
  grid refined by a bounded scalar maximisation, its joint and its ``s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal, Protocol, Sequence, runtime_checkable

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator, PPoly
from scipy.optimize import minimize_scalar

from irb140.binding import core
from irb140.errors import ProfileError
from irb140.path.joint_path import JointPath

Interpolant = Literal["natural", "not-a-knot", "pchip"]
INTERPOLANTS: tuple[str, ...] = ("natural", "not-a-knot", "pchip")


@runtime_checkable
class VelocityProfile(Protocol):
    """A path velocity profile ``sd = h(s) > 0`` on ``[s_start, s_end]``.

    Attributes
    ----------
    method : str
        ``"spline"`` or ``"optimal"``, as in the scenario's ``[segments.profile]``.
    label : str
        A name for legends and tables (e.g. ``"natural spline"``).
    """

    method: ClassVar[str]

    @property
    def label(self) -> str: ...

    @property
    def s_start(self) -> float: ...

    @property
    def s_end(self) -> float: ...

    def __call__(self, s):
        """h(s) (path units/s); arrays are accepted."""

    def derivative(self, s):
        """h'(s) (1/s); arrays are accepted."""

    def acceleration(self, s):
        """Planned path acceleration ``sdd = h h'`` (path units/s^2); arrays are accepted."""

    def evaluate(self, s: float) -> tuple[float, float]:
        """``(h(s), h'(s))`` for one float, clamped to the range."""

    def advance(self, s: float, dt: float, floor: float = 0.0) -> float:
        """Where the planned time law is ``dt`` seconds (s) after ``s``."""

    def period(self, s_lo: float | None = None, s_hi: float | None = None) -> float:
        """Planned traversal time between two path coordinates (s)."""


class PiecewiseProfile:
    """A profile stored as a scipy :class:`~scipy.interpolate.PPoly` (cubic pieces).

    Subclasses build the polynomial and call :meth:`_setup`; this class evaluates it (scipy on
    arrays; the numeric core, which the motion generator runs, one point at a time, its time law
    and its period), and checks it is positive on its range.
    """

    method: ClassVar[str] = "spline"
    poly: PPoly
    _dpoly: PPoly
    _knots: list[float]
    core_profile: bytes

    def _setup(self, poly: PPoly) -> None:
        object.__setattr__(self, "poly", poly)
        object.__setattr__(self, "_dpoly", poly.derivative())
        object.__setattr__(self, "_knots", [float(x) for x in poly.x])
        # The knots and scipy's coefficients (one row per piece), packed for the core.
        object.__setattr__(
            self,
            "core_profile",
            core.spline_profile(np.ascontiguousarray(poly.x, dtype=float), np.ascontiguousarray(poly.c.T, dtype=float)),
        )

    @property
    def label(self) -> str:
        """``"<interpolant> spline"``."""
        return f"{getattr(self, 'interpolant', 'cubic')} spline"

    def acceleration(self, s):
        """Planned path acceleration ``sdd = h h'`` (path units/s^2); arrays are accepted."""
        return self.poly(s) * self._dpoly(s)

    def period(self, s_lo: float | None = None, s_hi: float | None = None) -> float:
        """:func:`planned_period` between two path coordinates (s)."""
        return planned_period(self, s_lo, s_hi)

    @property
    def s_start(self) -> float:
        """First path coordinate of the profile."""
        return self._knots[0]

    @property
    def s_end(self) -> float:
        """Last path coordinate of the profile."""
        return self._knots[-1]

    def __call__(self, s):
        """h(s) (path units/s); arrays are accepted."""
        return self.poly(s)

    def derivative(self, s):
        """h'(s) (1/s); arrays are accepted."""
        return self._dpoly(s)

    def evaluate(self, s: float) -> tuple[float, float]:
        """``(h(s), h'(s))`` for one float, clamped to the profile's range."""
        return core.profile_evaluate(self.core_profile, s)

    def advance(self, s: float, dt: float, floor: float = 0.0) -> float:
        """Where the planned time law ``sd = max(h(s), floor)`` is ``dt`` seconds after ``s``.

        One classical Runge–Kutta step (four evaluations of h): a second-order
        step would reach the end of the thesis's zero-start profiles up to
        0.4 ms late (their path speed grows nearly exponentially from 0.001),
        this one within 0.02 ms. The profile ends at ``s_end``, where the time
        law stops.
        """
        return core.profile_advance(self.core_profile, s, dt, floor)

    def check_positive(self) -> None:
        """Raise :class:`ProfileError` if ``h(s) <= 0`` anywhere on the range.

        Exact for piecewise polynomials: h can only change sign at a knot or
        at a real root of a piece, and scipy finds both.
        """
        knots = np.asarray(self._knots)
        values = self.poly(knots)
        if np.any(values <= 0.0):
            k = int(np.argmin(values))
            raise ProfileError(f"profile is <= 0 at s = {knots[k]:.6g} (h = {values[k]:.3g})")
        roots = self.poly.roots(extrapolate=False)
        roots = roots[np.isfinite(roots)]
        if roots.size:
            raise ProfileError(f"profile is <= 0 inside its range, at s = {roots[0]:.6g}")


@dataclass(frozen=True)
class SplineProfile(PiecewiseProfile):
    """Interpolating profile through ``(s, sd)`` points.

    Parameters
    ----------
    s : sequence of float
        Path coordinates, strictly increasing (rad or m).
    sd : sequence of float
        Path velocities at those points, positive (path units/s). The thesis
        enters "zero" as 0.001.
    interpolant : {"natural", "not-a-knot", "pchip"}
        scipy ``CubicSpline(bc_type="natural")``, ``CubicSpline(bc_type="not-a-knot")``
        or ``PchipInterpolator``.

    Raises
    ------
    ProfileError
        Points not strictly increasing, too few, non-finite, or h <= 0 inside the range.
    """

    s: tuple[float, ...]
    sd: tuple[float, ...]
    interpolant: Interpolant = "natural"
    poly: PPoly = field(init=False, repr=False, compare=False)
    _dpoly: PPoly = field(init=False, repr=False, compare=False)
    _knots: list[float] = field(init=False, repr=False, compare=False)
    core_profile: bytes = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.interpolant not in INTERPOLANTS:
            raise ProfileError(f"interpolant {self.interpolant!r} is not one of {', '.join(INTERPOLANTS)}")
        s = tuple(float(v) for v in self.s)
        sd = tuple(float(v) for v in self.sd)
        if len(s) != len(sd):
            raise ProfileError(f"{len(s)} path coordinates but {len(sd)} velocities")
        if len(s) < 2 or (self.interpolant == "not-a-knot" and len(s) < 4 and len(s) != 2):
            raise ProfileError(f"too few points ({len(s)}) for a {self.interpolant} interpolant")
        if not all(math.isfinite(v) for v in s + sd):
            raise ProfileError("profile points must be finite numbers")
        for k in range(1, len(s)):
            if s[k] <= s[k - 1]:
                raise ProfileError(
                    f"points must be strictly increasing in s: point {k + 1} has s = {s[k]:.6g} "
                    f"after s = {s[k - 1]:.6g}"
                )
        for k, v in enumerate(sd):
            if v <= 0.0:
                raise ProfileError(f"velocity at point {k + 1} (s = {s[k]:.6g}) is {v:.6g}; it must be > 0")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "sd", sd)
        if self.interpolant == "pchip":
            spline = PchipInterpolator(s, sd)
            poly = PPoly(spline.c, spline.x)
        else:
            spline = CubicSpline(s, sd, bc_type=self.interpolant)
            poly = PPoly(spline.c, spline.x)
        self._setup(poly)
        self.check_positive()


def planned_period(profile: VelocityProfile, s_lo: float | None = None, s_hi: float | None = None) -> float:
    """Planned traversal time ``T = integral ds / h(s)`` (4.9).

    Integrated piece by piece with adaptive Gauss–Kronrod quadrature (7-15 points, relative
    tolerance 1e-12: the numeric core's, which the motion generator runs too; the tests hold it
    to :func:`scipy.integrate.quad`).

    Parameters
    ----------
    profile : VelocityProfile
        The profile h(s) > 0. A spline is integrated here; other profiles give their own
        (exact) :meth:`~VelocityProfile.period`.
    s_lo, s_hi : float, optional
        Integration range; the profile's range by default.

    Returns
    -------
    float
        Period (s).
    """
    lo = profile.s_start if s_lo is None else s_lo
    hi = profile.s_end if s_hi is None else s_hi
    if not isinstance(profile, PiecewiseProfile):
        return float(profile.period(lo, hi))
    return core.profile_period(profile.core_profile, lo, hi)


@dataclass(frozen=True)
class BoundCurve:
    """Joint-velocity bound curves on a grid (4.14).

    Attributes
    ----------
    s : ndarray, shape (n,)
        Path coordinates.
    per_joint : ndarray, shape (3, n)
        ``qd_max_i / |phi'_i(s)|`` per joint (inf where phi'_i = 0).
    sd_max : ndarray, shape (n,)
        The minimum over joints.
    binding_joint : ndarray of int, shape (n,)
        1-based joint attaining the minimum.
    """

    s: np.ndarray
    per_joint: np.ndarray
    sd_max: np.ndarray
    binding_joint: np.ndarray


def bound_curve(joint_path: JointPath, s: Sequence[float], qd_max: Sequence[float]) -> BoundCurve:
    """Velocity bound ``sd_max(s) = min_i qd_max_i / |phi'_i(s)|`` on a grid.

    Parameters
    ----------
    joint_path : JointPath
        Phi(s).
    s : sequence of float
        Path coordinates.
    qd_max : sequence of 3 float
        Joint velocity limits (rad/s).

    Returns
    -------
    BoundCurve
    """
    s_arr = np.asarray(s, dtype=float)
    _, dq, _ = joint_path.sample(s_arr)
    with np.errstate(divide="ignore", over="ignore"):  # |Phi'| = 0 or subnormal: no bound (inf)
        per = np.asarray(qd_max, dtype=float)[:, None] / np.abs(dq.T)
    return BoundCurve(s_arr, per, per.min(axis=0), per.argmin(axis=0) + 1)


@dataclass(frozen=True)
class BoundCheck:
    """Result of :func:`check_velocity_bounds`.

    Attributes
    ----------
    max_ratio : float
        Largest ``h(s) / sd_max(s) = max_i h(s) |phi'_i(s)| / qd_max_i``; > 1 is a violation.
    joint : int
        1-based joint attaining it.
    s : float
        Path coordinate where it is attained.
    """

    max_ratio: float
    joint: int
    s: float

    @property
    def feasible(self) -> bool:
        """True when no joint velocity exceeds its limit (ratio <= 1 + 1e-9)."""
        return self.max_ratio <= 1.0 + 1e-9


#: The highest grid peaks of each joint's ratio that :func:`check_velocity_bounds` samples again.
PEAKS_REFINED = 16

#: Points of that closer look across the two grid intervals around each peak.
FINE_SAMPLES = 65


def check_velocity_bounds(
    joint_path: JointPath,
    profile: PiecewiseProfile,
    qd_max: Sequence[float],
    samples: int = 4001,
    s_range: tuple[float, float] | None = None,
) -> BoundCheck:
    """Largest ratio of the profile to the velocity bound, its joint and its s.

    The ratio is evaluated on a uniform grid of ``samples`` points over the
    profile's range and at an optimal profile's gridpoints (where it may peak at a kink, a switch
    from speeding up to braking); for each joint, again on :data:`FINE_SAMPLES` points around each of its
    :data:`PEAKS_REFINED` highest grid peaks (a profile riding the bound has many near-equal
    ones); then refined around the highest point found with
    :func:`scipy.optimize.minimize_scalar` (bounded, xatol 1e-10).

    Parameters
    ----------
    joint_path : JointPath
        Phi(s).
    profile : PiecewiseProfile
        h(s).
    qd_max : sequence of 3 float
        Joint velocity limits (rad/s).
    samples : int
        Grid size before refinement.
    s_range : pair of float, optional
        The part of the profile's range to check (all of it by default).

    Returns
    -------
    BoundCheck
    """
    limits = np.asarray(qd_max, dtype=float)
    lo, hi = s_range if s_range is not None else (profile.s_start, profile.s_end)
    s = np.linspace(lo, hi, samples)
    knots = np.asarray(getattr(profile, "grid", ()), dtype=float)  # an optimal profile's kinks
    s = np.union1d(s, knots[(knots > lo) & (knots < hi)])
    samples = len(s)
    _, dq, _ = joint_path.sample(s)
    ratio = np.abs(dq) * profile(s)[:, None] / limits[None, :]
    best = BoundCheck(-math.inf, 0, math.nan)
    for j in range(3):
        # A profile that rides the bound has many near-equal peaks: look closer at the highest
        # few (PEAKS_REFINED of them, on FINE_SAMPLES points each) before the final refinement.
        r = ratio[:, j]
        peaks = np.nonzero((r >= np.append(-np.inf, r[:-1])) & (r >= np.append(r[1:], -np.inf)))[0]
        peaks = np.sort(peaks[np.argsort(-r[peaks], kind="stable")[:PEAKS_REFINED]])  # in order of s
        left, right = s[np.maximum(peaks - 1, 0)], s[np.minimum(peaks + 1, samples - 1)]
        fine = (left[:, None] + (right - left)[:, None] * np.linspace(0.0, 1.0, FINE_SAMPLES)[None, :]).ravel()
        _, dq_fine, _ = joint_path.sample(fine)
        r_fine = np.abs(dq_fine[:, j]) * profile(fine) / limits[j]
        top = r_fine.max()
        f = int(np.argmax(r_fine >= top - 1e-12 * abs(top)))  # equal peaks (a symmetric path): the first
        if r_fine[f] > r[peaks].max():
            step = (right[f // FINE_SAMPLES] - left[f // FINE_SAMPLES]) / (FINE_SAMPLES - 1)
            lo, hi, k_value, k_s = max(fine[f] - step, s[0]), min(fine[f] + step, s[-1]), r_fine[f], fine[f]
        else:
            k = int(np.argmax(r))
            lo, hi, k_value, k_s = s[max(k - 1, 0)], s[min(k + 1, samples - 1)], r[k], s[k]

        def neg(x: float, j: int = j) -> float:
            return -abs(joint_path.evaluate(x)[1][j]) * profile.evaluate(x)[0] / limits[j]

        res = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        value, where = (-res.fun, float(res.x)) if -res.fun > k_value else (float(k_value), float(k_s))
        if value > best.max_ratio:
            best = BoundCheck(float(value), j + 1, where)
    return best
