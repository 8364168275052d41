"""The numeric core, as the Python package reaches it.

Every hot formula of the closed loop is written once, in plain C, in ``src/irb140/core``: the
generated dynamics, the arm's kinematics, the paths, the velocity profiles and their time laws,
the motion generator, the plant, the sensor and the control laws. The native FMUs link those
sources; the Python package calls them through the CPython extension ``irb140._core``
(``src/irb140/_core.c``, a thin layer), which ``setup.py`` builds at install.

:data:`core` is that extension. Importing this module fails with a one-line message naming the
command that builds it when the extension is missing, or stale: built from other sources than
those beside it (an edit since the install).
"""

from __future__ import annotations

import hashlib
import pathlib
from types import ModuleType

from irb140.errors import IRB140Error, SingularityError

_HERE = pathlib.Path(__file__).resolve().parent
#: The folder of the core's C sources.
CORE_DIR = _HERE / "core"
#: The binding's own source.
BINDING_SOURCE = _HERE / "_core.c"

REBUILD = "reinstall the package (pip install -e .) to build it"


class CoreMissing(ImportError):
    """The compiled core is not there, or not built from the sources beside it."""


def sources() -> list[pathlib.Path]:
    """The core's C sources and the binding's, in the order ``setup.py`` digests them (sorted by
    their path relative to the project)."""
    files = sorted(CORE_DIR.glob("*.[ch]")) + [BINDING_SOURCE]
    return sorted(files, key=lambda f: f.relative_to(_HERE).as_posix())


def sources_digest() -> str:
    """SHA-256 of the core's sources as they are now (what a current build carries); "" when one
    is missing."""
    try:
        return hashlib.sha256(b"".join(f.read_bytes() for f in sources())).hexdigest()
    except OSError:
        return ""


def _load() -> ModuleType:
    try:
        from irb140 import _core
    except ImportError as err:
        raise CoreMissing(f"the numeric core irb140._core is not built ({err}): {REBUILD}") from None
    current = sources_digest()
    if current and _core.DIGEST != current:
        raise CoreMissing(
            f"the numeric core irb140._core was built from other sources than those in {CORE_DIR}: {REBUILD}"
        )
    return _core


#: The compiled core (``irb140._core``).
core: ModuleType = _load()

#: The core's error: ``CoreError(status, message)``.
CoreError = core.CoreError


def raise_typed(err: Exception, where: str = "") -> None:
    """Raise the package's typed error for a :data:`CoreError` (a singular Jacobian as
    :class:`SingularityError`, the rest as :class:`IRB140Error`), its message prefixed by ``where``."""
    status, message = err.args if len(err.args) == 2 else (-1, str(err))
    text = f"{where}: {message}" if where else message
    if status == core.STATUS_SINGULAR:
        raise SingularityError(text) from None
    raise IRB140Error(text) from None
