"""The native front end of our FMUs: a small C library in front of pythonfmu's wrapper.

``fmi2_shim.c`` (beside this file) is compiled by ``edtsim build-fmus`` with the system C
compiler into ``binaries/linux64/<Model>.so``; pythonfmu's prebuilt wrapper moves to
``<Model>.pythonfmu.so`` beside it, and ``resources/edtsim-python.cfg`` records the Python the
FMU was built with.  Why, and what it fixes, is said at the top of the C file and in
``docs/fmu.md`` ("Hosts without Python").
"""

from __future__ import annotations

import ast
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Iterable
from pathlib import Path

import fmpy

from components.contract import EdtsimError

SHIM_SOURCE = Path(__file__).resolve().parent / "fmi2_shim.c"
#: the platform whose binary the shim replaces (pythonfmu ships linux64, win64, darwin64)
PLATFORM = "linux64"
CONFIG_NAME = "edtsim-python.cfg"
WRAPPER_SUFFIX = ".pythonfmu.so"


class NativeBuildError(EdtsimError, RuntimeError):
    """The shim could not be compiled (the message says what is missing)."""


def fmi_headers() -> Path:
    """The FMI 2.0 headers (``fmi2Functions.h`` …) that fmpy ships."""
    return Path(fmpy.__file__).resolve().parent / "c-code"


def libpython() -> Path | None:
    """The shared libpython of this interpreter, or None for a statically linked Python."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    path = Path(sysconfig.get_config_var("LIBDIR")) / name
    return path if path.exists() else None


def compiler() -> str:
    """The C compiler: ``$CC``, else ``cc`` on PATH."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise NativeBuildError("no C compiler found (set CC, or install gcc) to build the FMUs' native front end")
    return cc


def shim_digest() -> str:
    """What defines the compiled shim: its source, the Python and FMI headers' versions."""
    h = hashlib.sha256(SHIM_SOURCE.read_bytes())
    h.update(f"{sys.version_info[:2]} {sysconfig.get_paths()['include']}".encode())
    return h.hexdigest()


def compile_shim(out_dir: str | Path) -> Path:
    """Compile ``fmi2_shim.c`` into ``out_dir/fmi2_shim.so``; return its path."""
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise NativeBuildError(
            f"Python.h not found in {include}: install the Python development headers (Debian: python3-dev)"
        )
    out = Path(out_dir) / "fmi2_shim.so"
    cmd = [
        compiler(), "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror",
        f"-I{include}", f"-I{fmi_headers()}", "-o", str(out), str(SHIM_SOURCE), "-ldl", "-lpthread",
    ]  # fmt: skip
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise NativeBuildError(f"compiling the FMU front end failed: {exc}") from exc
    if done.returncode != 0:
        raise NativeBuildError(f"compiling the FMU front end failed ({' '.join(cmd)}):\n{done.stderr.strip()}")
    return out


def third_party_modules(package_dir: Path) -> list[str]:
    """Top-level modules outside the standard library that ``package_dir``'s files import."""
    own = package_dir.name
    found: set[str] = set()
    for path in sorted(package_dir.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            names: Iterable[str] = ()
            if isinstance(node, ast.Import):
                names = (a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = (node.module,)
            for name in names:
                top = name.split(".")[0]
                if top != own and top not in sys.stdlib_module_names and top != "__future__":
                    found.add(top)
    return sorted(found)


def python_config(modules: Iterable[str]) -> bytes:
    """``resources/edtsim-python.cfg``: the interpreter this FMU runs with, and what it must import."""
    lib = libpython()
    lines = [
        "# The Python this FMU was built with (read by binaries/linux64/<Model>.so in hosts that have",
        "# no Python of their own). On another machine set EDTSIM_FMU_PYTHON (the python executable,",
        "# a virtual environment's included) and EDTSIM_FMU_LIBPYTHON (its libpython3.X.so).",
        f"executable={sys.executable}",
        f"libpython={lib if lib is not None else ''}",
        f"modules={','.join(modules)}",
    ]
    return ("\n".join(lines) + "\n").encode()


def native_members(
    model_identifier: str, shim: Path, modules: Iterable[str]
) -> tuple[dict[str, str], dict[str, bytes]]:
    """(renames, additions) that put the shim in front of pythonfmu's wrapper in one FMU zip."""
    binary = f"binaries/{PLATFORM}/{model_identifier}.so"
    rename = {binary: f"binaries/{PLATFORM}/{model_identifier}{WRAPPER_SUFFIX}"}
    add = {binary: shim.read_bytes(), f"resources/{CONFIG_NAME}": python_config(modules)}
    return rename, add


class ShimBuild:
    """One compiled shim for a whole build (compiled on first use, removed with the object)."""

    def __init__(self) -> None:
        self._dir: tempfile.TemporaryDirectory[str] | None = None
        self._path: Path | None = None

    def path(self) -> Path:
        if self._path is None:
            self._dir = tempfile.TemporaryDirectory(prefix="edtsim-fmu-shim-")
            self._path = compile_shim(self._dir.name)
        return self._path

    def close(self) -> None:
        if self._dir is not None:
            self._dir.cleanup()
        self._dir = self._path = None

    def __enter__(self) -> ShimBuild:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
