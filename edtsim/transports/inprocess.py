"""In-process transport: each handle forwards to a plain Python component object.

The handle binds the component's own methods, so the master pays no extra call per
``set_inputs`` / ``step`` / ``get_outputs``.  It also offers the component's fast paths
(:meth:`~components.contract.Component.input_setter`, ``output_getter``): the master then
hands inputs over as tuples in declared order, trusted (the values are other components'
outputs, found finite after each step), and reads the outputs as tuples without a dict copy;
``stepper`` prepares the three (inputs, step, outputs) as one call per component and step.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from components.contract import Component, step_in_three
from edtsim.transports.base import scenario_classes

if TYPE_CHECKING:
    from edtsim.scenario import Scenario


class InProcessHandle:
    """:class:`~edtsim.transports.base.ComponentHandle` over a :class:`Component` instance."""

    def __init__(self, component: Component) -> None:
        self.component = component
        self.name = component.name
        self.cls = type(component)
        self.set_inputs = component.set_inputs
        self.initialize = component.initialize
        self.step = component.step
        self.get_outputs = component.get_outputs
        self.input_setter = component.input_setter
        self.output_getter = component.output_getter
        self.get_state = component.get_state
        self.set_state = component.set_state
        self._terminated = False

    def stepper(self, names: Sequence[str], dt_ns: int) -> Callable[[Sequence[Any], int], tuple]:
        """``(values, t_ns) → outputs`` in one call: the component's :meth:`~components.contract.Component.stepper`,
        or, when this handle's ``step`` is not the component's own (a subclass that wraps it), the
        handle's ``input_setter``, ``step`` and ``output_getter`` one after the other."""
        if self.step == self.component.step:
            return self.component.stepper(names, dt_ns)
        return step_in_three(self.input_setter(names), self.step, self.output_getter(), dt_ns)

    def terminate(self) -> None:
        if not self._terminated:
            self._terminated = True
            self.component.terminate()

    def __repr__(self) -> str:
        return f"InProcessHandle({self.cls.__name__})"


def make_handles(
    scenario: Scenario,
    classes: Mapping[str, type[Component]] | None = None,
    **_options: Any,
) -> dict[str, InProcessHandle]:
    """One in-process handle per scenario component, in the scenario's (dependency) order.

    ``classes`` maps component names to classes (default: ``component_classes()``); tests
    pass their own.
    """
    classes = scenario_classes(scenario, classes)
    return {name: InProcessHandle(cls(**scenario.params_of(name))) for name, cls in classes.items()}
