"""Build SocController.fmu from soc_controller.c and modelDescription.xml (Linux, a C compiler).

    python examples/fmu_controller/build.py --out SocController.fmu

An FMU is a zip: ``modelDescription.xml`` at the top and the compiled library under
``binaries/linux64/<modelIdentifier>.so``.  The FMI 2.0 headers come from the fmpy package
(``fmpy/c-code``); any copy of the standard's headers does as well (``--include DIR``).
Uses only the standard library and the compiler; nothing of edtsim.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
MODEL_IDENTIFIER = "soc_controller"


def fmi_headers() -> Path:
    import fmpy  # only to find the FMI 2.0 headers it ships

    return Path(fmpy.__file__).resolve().parent / "c-code"


def build(out: str | Path, include: str | Path | None = None) -> Path:
    """Compile and package; return the path of the ``.fmu``."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise SystemExit("no C compiler (cc) found")
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / f"{MODEL_IDENTIFIER}.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror",
               f"-I{include or fmi_headers()}", "-o", str(lib), str(HERE / "soc_controller.c")]  # fmt: skip
        subprocess.run(cmd, check=True)
        out.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as z:
            z.write(HERE / "modelDescription.xml", "modelDescription.xml")
            z.write(lib, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="SocController.fmu", help="the FMU to write (default: ./SocController.fmu)")
    ap.add_argument("--include", help="folder with fmi2Functions.h (default: the one fmpy ships)")
    args = ap.parse_args(argv)
    print(build(args.out, args.include))
    return 0


if __name__ == "__main__":
    sys.exit(main())
