"""The time-optimal planner's compiled passes, when they are built and current.

``irb140.model._kernel`` (``_kernel.c``, built by ``setup.py``) holds nearly every step of the
time-optimal planner (the stage rows, the backward and forward passes, the binding limits'
shapes and switches, the refinement's tightening, the dense check) and the path dynamics on a
grid. The loop's formulas are not here: they are the numeric core's (:mod:`irb140.binding`).
The planner uses the kernel through :data:`KERNEL`:

* None when the extension was not built, when the environment sets ``IRB140_PURE_PYTHON=1``, or
  when the extension is stale: built from other sources than the ``_kernel.c`` and
  ``core/dynamics_generated.h`` beside it (an edit since the install; reinstall with
  ``pip install -e .``). The numpy code then runs, with the same results.
"""

from __future__ import annotations

import hashlib
import logging
import os
import pathlib
from types import ModuleType


_log = logging.getLogger(__name__)

_HERE = pathlib.Path(__file__).resolve().parent
#: The kernel's sources, in the order setup.py digests them.
SOURCES = (_HERE / "_kernel.c", _HERE.parent / "core" / "dynamics_generated.h")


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
