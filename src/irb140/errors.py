"""Typed exceptions of the domain library.

Every error the library raises on purpose is an :class:`IRB140Error`. Each
carries enough context (field, value, joint, path coordinate) for the command
line to print one line and exit with code 2; no other layer formats messages.
"""

from __future__ import annotations


class IRB140Error(Exception):
    """Base class of every error raised on purpose by the library."""


class ArgumentError(IRB140Error, ValueError):
    """A bad argument to a library function: a vector of the wrong shape, an unknown option."""


class KinematicsError(IRB140Error, ValueError):
    """A point or configuration the arm cannot take."""


class UnreachableError(KinematicsError):
    """A tool point outside the reachable workspace.

    Parameters
    ----------
    point : sequence of float
        The tool point (m).
    reason : str
        Why it cannot be reached.
    """

    def __init__(self, point, reason: str):
        self.point = tuple(float(v) for v in point)
        self.reason = reason
        p = ", ".join(f"{v:.6g}" for v in self.point)
        super().__init__(f"point ({p}) m is outside the workspace: {reason}")


class JointLimitError(KinematicsError):
    """A configuration outside the joint limits of Table 4.1.

    Parameters
    ----------
    joint : int
        1-based joint index.
    value : float
        The joint angle (rad).
    lower, upper : float
        The limits (rad).
    """

    def __init__(self, joint: int, value: float, lower: float, upper: float, where: str = ""):
        self.joint = joint
        self.value = float(value)
        self.lower = float(lower)
        self.upper = float(upper)
        suffix = f" {where}" if where else ""
        super().__init__(
            f"joint {joint} angle {value:.6g} rad is outside its limits [{lower:.6g}, {upper:.6g}] rad{suffix}"
        )


class SingularityError(KinematicsError):
    """A configuration where the linear-velocity Jacobian is singular."""


class PathError(IRB140Error, ValueError):
    """A path that is malformed or that the arm cannot follow."""


class ProfileError(IRB140Error, ValueError):
    """A velocity profile that is malformed (points out of order, h(s) <= 0)."""


class InfeasibleError(IRB140Error, ValueError):
    """A planning request that no profile can satisfy."""


class ScenarioError(IRB140Error, ValueError):
    """A scenario file that cannot be read or is invalid.

    Parameters
    ----------
    field : str
        Dotted name of the offending field, e.g. ``segments[0].profile.points``.
    value : object
        The offending value (shown with ``repr``; beyond 80 characters its middle is elided).
    reason : str
        What is wrong with it.
    """

    def __init__(self, field: str, value, reason: str):
        self.field = field
        self.value = value
        self.reason = reason
        text = repr(value)
        if len(text) > 80:  # keep both ends: a file's name, a list's last items
            text = text[:38] + "..." + text[-39:]
        super().__init__(f"{field} = {text}: {reason}")


class StudyError(IRB140Error, ValueError):
    """A study (sweep, Monte Carlo) that cannot run as given: refused before any case runs."""
