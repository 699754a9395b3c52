"""The component-class loader shared by the FMU slave, the ROS 2 node and the CLI.

``"tether"`` (a name of :func:`components.registry.component_classes`) or
``"package.module:Class"`` (any :class:`~components.contract.Component` subclass; the class
part may be dotted, ``module:Outer.Inner``).  Copied into every FMU with the slave: it
imports only the standard library and ``components``.
"""

from __future__ import annotations

import importlib
from typing import Any

from components.contract import Component, EdtsimError
from components.registry import component_classes


class ComponentLoadError(EdtsimError, ValueError):
    """A component spec does not name a Component subclass (the message says why)."""


def load_component_class(spec: str) -> type[Component]:
    """``NAME`` of one of the five components, or ``MODULE:CLASS`` → the class."""
    if ":" not in spec:
        classes = component_classes()
        if spec not in classes:
            raise ComponentLoadError(f"unknown component {spec!r}; one of {list(classes)} or MODULE:CLASS")
        return classes[spec]
    module_name, _, qualname = spec.partition(":")
    if not module_name or not qualname:
        raise ComponentLoadError(f"component spec must be NAME or 'module:Class', got {spec!r}")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ComponentLoadError(f"{spec}: cannot import {module_name} ({exc})") from None
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    if not (isinstance(obj, type) and issubclass(obj, Component)):
        raise ComponentLoadError(f"{spec} is not a components.contract.Component subclass")
    return obj
