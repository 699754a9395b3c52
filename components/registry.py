"""The registry of the five co-simulation components: name → class, in dependency order.

It lives apart from :mod:`components.contract` because it imports every component, and
every component imports the contract.
"""

from __future__ import annotations

from components.contract import Component
from components.controller import Controller
from components.environment import Environment
from components.orbit import Orbit
from components.power import Power
from components.tether import Tether

__all__ = ["component_classes"]


def component_classes() -> dict[str, type[Component]]:
    """Name → class of the five components, in the default (dependency) order (a new dict)."""
    return {c.name: c for c in (Orbit, Environment, Controller, Tether, Power)}
