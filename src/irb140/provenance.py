"""Identity of the library's source, so that an FMU can refuse a library it was not built with."""

from __future__ import annotations

import functools
import hashlib
import pathlib

PACKAGE_DIR = pathlib.Path(__file__).resolve().parent


@functools.cache
def _package_digest() -> bytes:
    # Cached: an FMU may delete the folder it extracted this package to while the module lives on.
    digest = hashlib.sha256()
    # The Python sources and the numeric core's C sources (core/, _core.c).
    for file in sorted(f for pattern in ("*.py", "*.c", "*.h") for f in PACKAGE_DIR.rglob(pattern)):
        if "__pycache__" in file.parts:
            continue
        digest.update(file.relative_to(PACKAGE_DIR).as_posix().encode())
        digest.update(file.read_bytes())
    return digest.digest()


def source_digest(extra: tuple[bytes, ...] = ()) -> str:
    """SHA-256 over the package's Python and C sources (sorted by relative path) and extra contents.

    Parameters
    ----------
    extra : tuple of bytes
        More content to include (e.g. the source of an FMU's support module).

    Returns
    -------
    str
        Hex digest.
    """
    digest = hashlib.sha256(_package_digest())
    for blob in extra:
        digest.update(blob)
    return digest.hexdigest()
