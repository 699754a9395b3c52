"""Transport registry: ``--transport NAME`` ↔ module ``edtsim.transports.NAME``.

A transport is any module in this package (other than ``base`` and ``registry``) that
exposes ``make_handles(scenario, **options) -> dict[name, ComponentHandle]``.  Discovery lists
module names without importing them (the ROS 2 transport imports rclpy, which is slow and
optional); the module is imported only when the transport is chosen.  Adding
``edtsim/transports/fmu.py`` or ``ros2.py`` is all it takes to plug one in.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from collections.abc import Callable, Mapping
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import edtsim.transports as _package
from components.contract import EdtsimError

if TYPE_CHECKING:
    from edtsim.scenario import Scenario
    from edtsim.transports.base import ComponentHandle

DEFAULT_TRANSPORT = "inprocess"
#: modules of the package that are parts of a transport, not transports (no make_handles)
_NOT_TRANSPORTS = frozenset({"base", "registry", "ros2_control"})


class TransportError(EdtsimError, ValueError):
    """Unknown transport, or a transport module that cannot be loaded."""


def available_transports() -> list[str]:
    """Names of the transport modules present, ``inprocess`` first."""
    names = sorted(
        m.name
        for m in pkgutil.iter_modules(_package.__path__)
        if not m.name.startswith("_") and m.name not in _NOT_TRANSPORTS
    )
    return sorted(names, key=lambda n: (n != DEFAULT_TRANSPORT, n))


def transport_module(name: str) -> ModuleType:
    """The module of transport ``name``, imported on first use (transports are plugins)."""
    known = available_transports()
    if name not in known:
        raise TransportError(f"unknown transport {name!r}; available: {', '.join(known)}")
    try:
        return importlib.import_module(f"{_package.__name__}.{name}")
    except ImportError as exc:
        raise TransportError(f"transport {name!r} cannot be loaded: {exc}") from exc


def get_transport(name: str) -> Callable[..., dict[str, ComponentHandle]]:
    """The ``make_handles`` function of transport ``name``."""
    module = transport_module(name)
    factory = getattr(module, "make_handles", None)
    if not callable(factory):
        raise TransportError(f"transport module {module.__name__} has no make_handles(scenario, **options)")
    return factory


def make_handles(
    name: str, scenario: Scenario, *, foreign_fmus: Mapping[str, str | Path] | None = None, **options: Any
) -> dict[str, ComponentHandle]:
    """Build the handles of ``scenario`` with transport ``name``.

    ``foreign_fmus`` (``component → .fmu``, ``edtsim run --fmu NAME=PATH``): those components run
    as the given FMUs, made by any tool (:func:`edtsim.transports.fmu.foreign_handles`), the
    others with transport ``name``.  Returned in the scenario's order.
    """
    if not foreign_fmus:
        return get_transport(name)(scenario, **options)
    foreign = transport_module("fmu").foreign_handles(scenario, foreign_fmus, options.get("classes"))
    rest = dataclasses.replace(scenario, params=tuple((n, p) for n, p in scenario.params if n not in foreign))
    try:
        others = get_transport(name)(rest, **options) if rest.params else {}
    except BaseException:
        for h in foreign.values():
            h.terminate()
        raise
    return {n: foreign[n] if n in foreign else others[n] for n in scenario.components}
