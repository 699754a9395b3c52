"""Build the five components as FMI 2.0 co-simulation FMUs with pythonfmu.

For each component class the build

1. generates a two-line slave module (:func:`slave_module_source`)::

       from fmus.slave import EdtSlave

       class Tether(EdtSlave):
           COMPONENT = "components.tether:Tether"

2. stages it with a copy of the ``components`` package, of ``fmus/slave.py`` and of the two
   modules of ``edtwire`` the slave uses (``layout``, ``loader``; pythonfmu puts them into
   the FMU's ``resources/``, next to its own embedded ``pythonfmu``), so the
   FMU does not need edtsim installed — only a CPython of the same minor version with the
   components' third-party packages (docs/fmu.md);
3. calls ``pythonfmu.builder.FmuBuilder.build_FMU`` with honest capability flags
   (:data:`CO_SIMULATION_FLAGS`);
4. completes ``modelDescription.xml`` inside the zip (:mod:`fmus.modeldescription`): units,
   types, ranges, ``InitialUnknowns``, a GUID derived from :func:`source_hash`.

:func:`cached_fmus` keeps one build per source hash in a cache folder (used by the FMU
transport).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pythonfmu
from pythonfmu.builder import FmuBuilder

import components
import edtwire
from components.contract import Component, EdtsimError
from components.registry import component_classes
from fmus.modeldescription import complete_model_description, deterministic_guid, rewrite_in_fmu
from fmus.native import SHIM_SOURCE, ShimBuild, native_members, third_party_modules
from fmus.slave import start_values

FMUS_DIR = Path(__file__).resolve().parent
COMPONENTS_DIR = Path(components.__file__).resolve().parent
EDTWIRE_DIR = Path(edtwire.__file__).resolve().parent

#: the capability flags written into ``<CoSimulation>`` (all true statements about EdtSlave)
CO_SIMULATION_FLAGS: dict[str, bool] = {
    # the FMU runs inside the importer's process: no external tool
    "needsExecutionTool": False,
    # Component.step accepts any dt_ns > 0 at every call
    "canHandleVariableCommunicationStepSize": True,
    # inputs are held constant over a step (zero-order hold), never interpolated
    "canInterpolateInputs": False,
    # several instances share the one embedded interpreter without interfering
    "canBeInstantiatedOnlyOncePerProcess": False,
    # EdtSlave._get_fmu_state/_set_fmu_state save the component's hidden state too
    "canGetAndSetFMUstate": True,
    # ... and the state pickles to bytes
    "canSerializeFMUstate": True,
}

#: what a host runs when it is told nothing else (``fmpy simulate X.fmu``): one day in the
#: baseline's 10 s communication steps, from t = 0.  No tolerance: every component steps with
#: fixed-step integrators, so an FMI tolerance would be a number that changes nothing.
DEFAULT_EXPERIMENT: dict[str, float] = {"startTime": 0.0, "stopTime": 86400.0, "stepSize": 10.0}

#: files of the fmus package that go into every FMU (the slave and its package marker)
_FMUS_FILES = ("__init__.py", "slave.py")
#: files of the edtwire package that go into every FMU (what the slave imports)
_EDTWIRE_FILES = ("__init__.py", "layout.py", "loader.py")
#: files whose content defines an FMU build (anything else changes no FMU)
_BUILD_FILES = ("__init__.py", "slave.py", "build.py", "modeldescription.py")


class FmuBuildError(EdtsimError, RuntimeError):
    """An FMU could not be built (the message names the component and the cause)."""


def _component_files() -> list[Path]:
    return sorted(
        p
        for p in COMPONENTS_DIR.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".pyo")
    )


def source_hash() -> str:
    """SHA-256 over the components' source, the FMU build code and the pythonfmu version."""
    h = hashlib.sha256()
    h.update(f"pythonfmu {pythonfmu.__version__}; python {sys.version_info[0]}.{sys.version_info[1]}\n".encode())
    for p in _component_files():
        h.update(b"components/" + p.relative_to(COMPONENTS_DIR).as_posix().encode() + b"\0")
        h.update(p.read_bytes())
    for path in [*(FMUS_DIR / name for name in _BUILD_FILES), SHIM_SOURCE, SHIM_SOURCE.with_name("__init__.py")]:
        h.update(b"fmus/" + path.relative_to(FMUS_DIR).as_posix().encode() + b"\0")
        h.update(path.read_bytes())
    for name in _EDTWIRE_FILES:
        h.update(b"edtwire/" + name.encode() + b"\0")
        h.update((EDTWIRE_DIR / name).read_bytes())
    return h.hexdigest()


def model_identifier(cls: type[Component]) -> str:
    """FMU model name / identifier / file stem: the component's class name (``Tether``)."""
    return cls.__name__


def slave_module_source(
    cls: type[Component],
    defaults: Mapping[str, Any] | None = None,
    first_step_inputs: Mapping[str, Any] | None = None,
) -> str:
    """Source of the generated slave module for ``cls`` (no variable is listed here).

    ``defaults`` (parameter and input name → value) become the FMU's start values
    (:attr:`fmus.slave.EdtSlave.DEFAULTS`); ``first_step_inputs`` sets
    :attr:`fmus.slave.EdtSlave.FIRST_STEP_INPUTS` (the FMUs of an exported SSP system).
    """
    name = model_identifier(cls)
    spec = f"{cls.__module__}:{cls.__qualname__}"
    config = ""
    if defaults:
        config += f"    DEFAULTS = {dict(defaults)!r}\n"
    if first_step_inputs:
        config += f"    FIRST_STEP_INPUTS = {dict(first_step_inputs)!r}\n"
    return (
        f'"""pythonfmu slave of the edtsim component {cls.name!r} (generated by fmus.build; do not edit).\n\n'
        f"The FMU variables are derived from {spec}.SIGNALS by fmus.slave.scalar_variables.\n"
        f'"""\n\n'
        f"from fmus.slave import EdtSlave, pin_namespace\n\n"
        f"# pythonfmu 0.7 re-executes this module and drops a reference to its namespace at every\n"
        f"# fmi2Instantiate: give that reference back (see fmus.slave.pin_namespace).\n"
        f"pin_namespace(globals(), locals())\n\n\n"
        f"class {name}(EdtSlave):\n"
        f"    COMPONENT = {spec!r}\n"
        f"{config}"
    )


def _edtsim_version() -> str:
    try:
        return importlib.metadata.version("edtsim")
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown"


def _stage(cls: type[Component], staging: Path, source: str, module: str) -> tuple[Path, list[Path]]:
    """Write the slave module ``module`` and copies of the packages it needs; return (script, project files)."""
    module_dir = staging / model_identifier(cls)
    module_dir.mkdir(parents=True)
    script = module_dir / f"{module}.py"
    script.write_text(source, encoding="utf-8")
    comp_copy = module_dir / "components"
    shutil.copytree(COMPONENTS_DIR, comp_copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.pyo"))
    fmus_copy = module_dir / "fmus"
    fmus_copy.mkdir()
    for name in _FMUS_FILES:
        shutil.copy2(FMUS_DIR / name, fmus_copy / name)
    wire_copy = module_dir / "edtwire"
    wire_copy.mkdir()
    for name in _EDTWIRE_FILES:
        shutil.copy2(EDTWIRE_DIR / name, wire_copy / name)
    return script, [comp_copy, fmus_copy, wire_copy]


@contextlib.contextmanager
def _preserved_import_state():
    """pythonfmu's builder inserts into sys.path and imports the script: undo both."""
    path = list(sys.path)
    modules = set(sys.modules)
    try:
        yield
    finally:
        sys.path[:] = path
        for name in set(sys.modules) - modules:
            mod = sys.modules.get(name)
            origin = getattr(mod, "__file__", None) or ""
            if "pythonfmu_" in origin or "edtsim-fmu-stage" in origin:
                del sys.modules[name]


def build_fmu(
    cls: type[Component],
    out_dir: str | Path,
    *,
    default_experiment: Mapping[str, float] | None = None,
    digest: str | None = None,
    shim: ShimBuild | None = None,
    defaults: Mapping[str, Any] | None = None,
    first_step_inputs: Mapping[str, Any] | None = None,
    description: str | None = None,
) -> Path:
    """Build ``<out_dir>/<ClassName>.fmu`` for one component class; return its path.

    ``defaults`` configure the FMU for one scenario: the parameter and input values it starts
    with (its model description's start values), so that a master that applies no parameter
    binding still runs that scenario; ``first_step_inputs``: see
    :attr:`fmus.slave.EdtSlave.FIRST_STEP_INPUTS`; ``description`` replaces the model's
    description.  The GUID covers the configuration.

    On Linux the FMU's ``binaries/linux64/<ClassName>.so`` is edtsim's native front end
    (:mod:`fmus.native`, compiled once per ``shim``) in front of pythonfmu's wrapper, so that
    hosts without Python of their own run it as they are (docs/fmu.md).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    digest = digest or source_hash()
    name = model_identifier(cls)
    dest = out_dir / f"{name}.fmu"
    source = slave_module_source(cls, defaults, first_step_inputs)
    starts = start_values(cls, defaults or {})
    module = name
    if defaults or first_step_inputs:
        # a configured FMU is another model: another GUID, and another slave module name — all
        # pythonfmu FMUs of a process share one interpreter, where pythonfmu imports the slave
        # module by name, so the first FMU loaded under a name would serve every later one
        digest = hashlib.sha256(f"{digest}\n{source}".encode()).hexdigest()
        module = f"{name}_{digest[:16]}"
    with tempfile.TemporaryDirectory(prefix="edtsim-fmu-stage-") as tmp:
        script, project_files = _stage(cls, Path(tmp), source, module)
        try:
            with _preserved_import_state():
                built = FmuBuilder.build_FMU(script, dest=dest, project_files=project_files, **CO_SIMULATION_FLAGS)
        except Exception as exc:  # noqa: BLE001 — report which component failed and why
            raise FmuBuildError(f"building {name}.fmu failed: {type(exc).__name__}: {exc}") from exc
    built = Path(built)

    def complete(xml: bytes) -> bytes:
        return complete_model_description(
            xml,
            cls,
            guid=deterministic_guid(digest, name),
            version=_edtsim_version(),
            default_experiment=DEFAULT_EXPERIMENT if default_experiment is None else default_experiment,
            co_simulation=CO_SIMULATION_FLAGS,
            generation_tool=f"edtsim {_edtsim_version()} (pythonfmu {pythonfmu.__version__})",
            starts=starts,
            description=description,
        )

    if not sys.platform.startswith("linux"):
        rewrite_in_fmu(built, complete)
        return built
    with contextlib.ExitStack() as stack:
        shim = shim or stack.enter_context(ShimBuild())
        rename, add = native_members(name, shim.path(), third_party_modules(COMPONENTS_DIR))
        rewrite_in_fmu(built, complete, rename=rename, add=add)
    return built


def build_fmus(
    out_dir: str | Path,
    classes: Mapping[str, type[Component]] | None = None,
    *,
    default_experiment: Mapping[str, float] | None = None,
) -> dict[str, Path]:
    """Build one FMU per component (default: the five); return ``name → path``."""
    if classes is None:
        classes = component_classes()
    digest = source_hash()
    with ShimBuild() as shim:
        return {
            name: build_fmu(cls, out_dir, default_experiment=default_experiment, digest=digest, shim=shim)
            for name, cls in classes.items()
        }


def default_cache_dir() -> Path:
    """``$EDTSIM_FMU_CACHE``, else ``$XDG_CACHE_HOME/edtsim/fmus``, else ``~/.cache/edtsim/fmus``."""
    env = os.environ.get("EDTSIM_FMU_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "edtsim" / "fmus"


def replace_folder(tmp: Path, final: Path) -> bool:
    """Put the finished folder ``tmp`` in the place of ``final`` by renames, so that a reader sees
    the old folder or the new one, never half of one: a ``final`` already there is first renamed
    aside and deleted (its files stay readable to a process that has them open or mapped).
    False when another process's folder took the place first (``tmp`` is then the caller's)."""
    if final.exists():
        old = final.with_name(f".{final.name}-old-{os.getpid()}-{time.monotonic_ns()}")
        try:
            final.rename(old)
        except FileNotFoundError:  # another process set it aside first
            pass
        else:
            shutil.rmtree(old, ignore_errors=True)
    try:
        tmp.rename(final)
    except OSError:
        return False
    return True


def cached_fmus(
    classes: Mapping[str, type[Component]] | None = None,
    cache_dir: str | Path | None = None,
) -> dict[str, Path]:
    """FMUs of the current sources, built into ``<cache>/<source hash>/`` when missing.

    The build goes to a temporary sibling folder that is renamed into place, so a reader
    never sees a half-built set; concurrent builders race harmlessly (the loser's copy is
    discarded).
    """
    if classes is None:
        classes = component_classes()
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    digest = source_hash()
    final = root / digest[:16]
    wanted = {name: final / f"{model_identifier(cls)}.fmu" for name, cls in classes.items()}
    if all(p.is_file() for p in wanted.values()):
        return wanted
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{digest[:16]}-{os.getpid()}-", dir=root))
    try:
        if final.is_dir():  # partial set (another class list): copy what exists, build the rest
            for p in final.glob("*.fmu"):
                shutil.copy2(p, tmp / p.name)
        with ShimBuild() as shim:
            for cls in classes.values():
                if not (tmp / f"{model_identifier(cls)}.fmu").is_file():
                    build_fmu(cls, tmp, digest=digest, shim=shim)
        replace_folder(tmp, final)  # False: another process won the race, theirs is used
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return wanted
