"""The compiled part of the package: ``irb140._core``, the Python face of the numeric core
(``src/irb140/core``, plain C, which the native FMUs link too).

Everything else is in pyproject.toml. The build writes the digest of the core's sources into the
extension, so that a build left stale by an edit of those sources is refused at import
(``irb140.binding``) with the command that rebuilds it.
"""

import hashlib
import pathlib

from setuptools import Extension, setup

HERE = pathlib.Path(__file__).resolve().parent
CORE = sorted(str(p.relative_to(HERE)) for p in (HERE / "src/irb140/core").glob("*.[ch]"))
BINDING = ["src/irb140/_core.c"]
DIGEST = hashlib.sha256(b"".join((HERE / s).read_bytes() for s in sorted(CORE + BINDING))).hexdigest()
FLAGS = ["-std=c99", "-O3", "-fno-fast-math", "-ffp-contract=off"]

setup(
    ext_modules=[
        Extension(
            "irb140._core",
            sources=BINDING + [s for s in CORE if s.endswith(".c")],
            depends=[s for s in CORE if s.endswith(".h")],
            include_dirs=["src/irb140/core"],
            define_macros=[("IRB140_CORE_DIGEST", f'"{DIGEST}"')],
            extra_compile_args=FLAGS,
        ),
    ]
)
