"""The one compiled part of the package (``irb140.model._kernel``): the plant's Runge–Kutta step,
the hot-path dynamics and the time-optimal planner's passes.

Everything else is in pyproject.toml. The extension is optional: without a C compiler the
install goes on and the plant, the controller and the planner run their pure-Python code (the
same results).
The build writes the digest of the kernel's sources into it, so that a kernel left stale by an
edit of those sources is noticed at import and not used (``irb140.model.kernel``).
"""

import hashlib
import pathlib

from setuptools import Extension, setup

HERE = pathlib.Path(__file__).resolve().parent
SOURCES = ["src/irb140/model/_kernel.c", "src/irb140/model/dynamics_generated.h"]
DIGEST = hashlib.sha256(b"".join((HERE / s).read_bytes() for s in SOURCES)).hexdigest()

setup(
    ext_modules=[
        Extension(
            "irb140.model._kernel",
            sources=SOURCES[:1],
            depends=SOURCES[1:],
            define_macros=[("IRB140_KERNEL_DIGEST", f'"{DIGEST}"')],
            optional=True,
        )
    ]
)
