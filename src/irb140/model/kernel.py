"""The compiled kernel of the hot paths, when it is built and current.

``irb140.model._kernel`` (``_kernel.c``, built by ``setup.py`` when the install finds a C
compiler) holds the plant's Runge–Kutta step in a fixed friction mode, the generated dynamics
``mass_matrix_and_bias_k`` / ``torque_k`` (``dynamics_generated.h``, from the same sympy
expressions as the Python functions), nearly every step of the time-optimal planner (the stage
rows, the backward and forward passes, the binding limits' shapes and switches, the refinement's
tightening, the joint path on a grid and the dense check), and the motion generator's point
evaluations: ``joint_point`` (``ik`` and ``path_rates`` at one tool
point, for ``JointPath.evaluate``) and ``piece_evaluate`` / ``piece_advance`` (a spline
profile's ``evaluate`` and ``advance``).
It computes what the Python code computes, in the same order of operations; the tests hold the
two to each other. The plant (``plant.py``), the orbital controller (``controllers.py``), the
planner (``planning/topp/optimal.py``), the joint path and the spline profiles use it through
:data:`KERNEL`:

* None when the extension was not built (no compiler at install), when the environment sets
  ``IRB140_PURE_PYTHON=1``, or when the extension is stale: built from other sources than the
  ``_kernel.c`` and ``dynamics_generated.h`` beside it (an edit since the install; reinstall with
  ``pip install -e .``). The pure-Python code then runs, with the same results.
"""

from __future__ import annotations

import hashlib
import logging
import os
import pathlib
from types import ModuleType

from irb140.model import dynamics_generated as gen

_log = logging.getLogger(__name__)

_HERE = pathlib.Path(__file__).resolve().parent
#: The kernel's sources, in the order setup.py digests them.
SOURCES = (_HERE / "_kernel.c", _HERE / "dynamics_generated.h")


def sources_digest() -> str:
    """SHA-256 of the kernel's sources as they are now (what a current build carries).

    Returns
    -------
    str
        Hex digest, or "" when a source file is missing.
    """
    try:
        return hashlib.sha256(b"".join(path.read_bytes() for path in SOURCES)).hexdigest()
    except OSError:
        return ""


def load() -> ModuleType | None:
    """The compiled kernel, or None (not built, disabled by ``IRB140_PURE_PYTHON``, or stale).

    Returns
    -------
    module or None
        ``irb140.model._kernel`` when it can be used.
    """
    if os.environ.get("IRB140_PURE_PYTHON", "") not in ("", "0"):
        return None
    try:
        from irb140.model import _kernel
    except ImportError:
        return None
    current = sources_digest()
    if not current or _kernel.DIGEST != current:
        _log.warning("the compiled kernel irb140.model._kernel is stale (built from other sources than %s): "
                     "running the pure-Python code; reinstall (pip install -e .) to rebuild it", _HERE)
        return None
    return _kernel


#: The kernel the hot paths use, or None for the pure-Python code.
KERNEL: ModuleType | None = load()


def mass_matrix_and_bias(params, q, qd):
    """``M(q)`` (kg m^2) and the bias ``C(q, qd) qd + G(q)`` (N m) of ``params``: the compiled
    kernel's when it is there, else ``dynamics_generated.mass_matrix_and_bias_k`` (the same
    expressions).

    Parameters
    ----------
    params : RobotParameters
        The model.
    q, qd : sequence of 3 float
        Joint angles (rad) and rates (rad/s).

    Returns
    -------
    tuple
        ``(M, bias)``: three rows of three floats, and three floats.
    """
    if KERNEL is not None:
        return KERNEL.mass_matrix_and_bias(params.hoisted_bytes(), q, qd)
    return gen.mass_matrix_and_bias_k(q, qd, params.hoisted_vector())


def torque(params, q, qd, w, a):
    """``M(q) a + C(q, qd) w + G(q)`` (N m) of ``params``: the compiled kernel's when it is there,
    else ``dynamics_generated.torque_k`` (the same expressions).

    Parameters
    ----------
    params : RobotParameters
        The model.
    q, qd, w : sequence of 3 float
        Joint angles (rad), rates and the rates C multiplies (rad/s).
    a : sequence of 3 float
        Joint accelerations (rad/s^2).

    Returns
    -------
    tuple of 3 float
    """
    if KERNEL is not None:
        return KERNEL.torque(params.hoisted_bytes(), q, qd, w, a)
    return gen.torque_k(q, qd, w, a, params.hoisted_vector())
