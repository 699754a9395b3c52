"""The handle protocol every transport implements.

The orchestrator (master algorithm) only ever talks to :class:`ComponentHandle` objects, so
the in-process, FMU and ROS 2 transports run under exactly the same master algorithm.
Values crossing a handle are plain Python (float, int, bool, tuple of 3 floats), keyed by
the declared signal name; see :mod:`components.contract`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from components.contract import Component, Declared
from components.registry import component_classes
from edtsim.runtypes import ConfigurationError

if TYPE_CHECKING:
    from edtsim.scenario import Scenario


@runtime_checkable
class ComponentHandle(Protocol):
    """One component instance as seen by the master."""

    #: component name ("orbit", "environment", "controller", "tether", "power")
    name: str
    #: the declarations this handle follows (name, signals): the component's class, or for a
    #: model made elsewhere what it describes of itself (:func:`components.contract.declared`
    #: from a foreign FMU's modelDescription.xml); the connection graph, the recorder's topics
    #: and the summary come from these, never from the implementation
    cls: type[Declared]

    def set_inputs(self, values: Mapping[str, Any]) -> None:
        """Set inputs (subset allowed) before initialize/step."""

    def initialize(self, t0_ns: int) -> None:
        """Enter and leave initialisation at t0; afterwards get_outputs() returns y(t0)."""

    def step(self, t_ns: int, dt_ns: int) -> None:
        """Advance over [t, t+dt]; afterwards get_outputs() returns y(t+dt)."""

    def get_outputs(self) -> dict[str, Any]:
        """Every declared output, by name."""

    def get_state(self) -> Any:
        """Opaque snapshot (hidden state included) for roll-back."""

    def set_state(self, state: Any) -> None:
        """Restore a snapshot taken by get_state()."""

    def terminate(self) -> None:
        """Finish and release resources; must be safe to call more than once."""


def scenario_classes(
    scenario: Scenario, classes: Mapping[str, type[Component]] | None = None
) -> dict[str, type[Component]]:
    """``name → class`` of every component of ``scenario``, in its order, from ``classes``
    (default: the five); a component without a class is a :class:`ConfigurationError`."""
    classes = component_classes() if classes is None else classes
    missing = [name for name in scenario.components if name not in classes]
    if missing:
        raise ConfigurationError(f"no component class for {missing}; have {sorted(classes)}")
    return {name: classes[name] for name in scenario.components}
