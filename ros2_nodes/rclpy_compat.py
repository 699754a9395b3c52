"""The rclpy internals edtsim relies on, in one place (rclpy 9, ROS 2 Kilted; tested for).

rclpy's public API is the executor: a callback per message, a Python ``Node`` spin around
it.  The lockstep exchange takes ~100 samples per macro step, and an executor spin costs
~10× a wait on the one or few subscriptions that matter, so both sides wait and take
themselves, the way ``rclpy.wait_for_message`` (public, but one new wait set and
subscription per message) does inside:

* :class:`SubscriptionWaitSet` — ``rclpy.impl.implementation_singleton.rclpy_implementation
  .WaitSet`` (the rcl wait set binding: ``clear_entities``, ``add_subscription``, ``wait``,
  ``get_ready_entities``, whose subscriptions are the ``handle.pointer`` of each);
* :func:`take` — ``Subscription.handle.take_message(msg_type, raw)`` under the handle's
  context manager (returns ``(message, info)`` or ``None``);
* :func:`publisher_gid` — the ``publisher_gid`` of the rmw message info ``take`` returns;
* :func:`parameter_overrides` — ``Node._parameter_overrides``: the ``--ros-args`` /
  params-file values given to a node, including those of parameters it never declares
  (rclpy has no public accessor; a node uses it to reject unknown parameters).

``tests/test_rclpy_compat.py`` checks each of them against the installed rclpy (names,
signatures, behaviour), so an rclpy upgrade that changes one fails there, by name.
Importing this module does not import rclpy.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any


class SubscriptionWaitSet:
    """An rcl wait set for up to ``capacity`` subscriptions of one context, reused for every wait."""

    def __init__(self, capacity: int, context) -> None:
        from rclpy.impl.implementation_singleton import rclpy_implementation

        self._ws = rclpy_implementation.WaitSet(int(capacity), 0, 0, 0, 0, 0, context.handle)

    def wait(self, subscriptions: Iterable[Any], timeout_ns: int) -> bool:
        """Wait at most ``timeout_ns`` until one of ``subscriptions`` has a sample; True if one has."""
        return bool(self._wait(subscriptions, timeout_ns))

    def ready(self, subscriptions: Sequence[Any], timeout_ns: int) -> list:
        """Wait as :meth:`wait`; the subscriptions that have a sample (``[]`` after the timeout)."""
        got = self._wait(subscriptions, timeout_ns)
        return [sub for sub in subscriptions if sub.handle.pointer in got] if got else []

    def _wait(self, subscriptions: Iterable[Any], timeout_ns: int) -> list:
        ws = self._ws
        ws.clear_entities()
        for sub in subscriptions:
            ws.add_subscription(sub.handle)
        ws.wait(int(timeout_ns))
        return ws.get_ready_entities("subscription")


def take(sub, raw: bool = False):
    """Take one sample of a subscription without an executor: ``(message or bytes, info)`` or None."""
    with sub.handle:
        return sub.handle.take_message(sub.msg_type, raw)


def publisher_gid(info) -> bytes | None:
    """GID of the publisher of a taken sample (``info`` as :func:`take` returns it), None if absent."""
    try:
        return bytes(info["publisher_gid"]["data"])
    except (TypeError, KeyError):
        return None


def parameter_overrides(node) -> dict[str, Any]:
    """``name → rclpy Parameter`` of every parameter value given to ``node`` on its command line."""
    return dict(node._parameter_overrides)
