"""Build of edtsim's compiled kernels (Cython); everything else is in ``pyproject.toml``.

Each ``components/kernels/*.pyx`` becomes the extension module ``components.kernels.<name>``:
the same floating-point operations, in the same order, as a pure-Python reference function
of ``components`` (docs/performance.md, "Compiled kernels").  The kernels are optional: a
machine without a C compiler still installs edtsim (``optional=True``: the build failure is
a warning) and runs the pure path, with the same results.

Flags that keep the kernels bit-identical to the reference: ``-ffp-contract=off`` (no fused
multiply-add, which GCC would otherwise emit where the target has it, e.g. aarch64), no
``-ffast-math``, ``-fno-builtin-pow`` (GCC otherwise turns ``pow(x, 2.0)`` into ``x * x``,
which differs from the C library's ``pow`` — what CPython's ``x ** 2`` calls — for about one
argument in a thousand); Cython's ``cdivision=False`` keeps Python's ZeroDivisionError.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).resolve().parent
#: the packages whose ``kernels/*.pyx`` are compiled (``<package>.kernels.<name>``)
KERNEL_DIRS = (Path("components") / "kernels", Path("edtsim") / "kernels")
#: compiled modules outside the kernels: the FMU transport's per-step host path (optional too)
OTHER_EXTENSIONS = (Path("edtsim") / "transports" / "fmi2_host.pyx",)


def kernel_extensions() -> list[Extension]:
    if os.environ.get("EDTSIM_BUILD_KERNELS", "1") == "0":
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:  # Cython is a build requirement; a build without it installs the pure path
        print("edtsim: Cython not found, the compiled kernels are not built (pure path)", file=sys.stderr)
        return []
    flags = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off", "-fno-fast-math", "-fno-builtin-pow"]
    extensions = [
        Extension(
            ".".join((*directory.parts, pyx.stem)),
            [str(pyx)],
            extra_compile_args=flags,
            optional=True,
        )
        for directory in KERNEL_DIRS
        for pyx in sorted((HERE / directory).glob("*.pyx"))
    ]
    extensions += [
        Extension(".".join(pyx.with_suffix("").parts), [str(HERE / pyx)], extra_compile_args=flags, optional=True)
        for pyx in OTHER_EXTENSIONS
    ]
    for ext in extensions:  # relative paths: setuptools wants them so
        ext.sources = [str(Path(s).relative_to(HERE)) for s in ext.sources]
    return cythonize(
        extensions,
        build_dir=str(Path("build") / "cython"),
        compiler_directives={
            "language_level": 3,
            "cdivision": False,
            "boundscheck": False,
            "wraparound": False,
            "initializedcheck": False,
            "embedsignature": True,
        },
        quiet=True,
    )


setup(ext_modules=kernel_extensions())
