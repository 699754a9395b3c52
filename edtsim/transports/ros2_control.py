"""What ROS users see of the orchestrator node ``NS/orchestrator``: parameters and services.

* **Parameters** (standard parameter services: ``ros2 param dump /edt/orchestrator``) —
  ``scenario``, ``dt_s``, ``n_steps``, ``master``, ``namespace``, ``domain_id``, ``pid``,
  ``components``, ``external`` and ``run_state`` (``starting``, ``running``, ``paused``,
  ``finished``, ``failed``), plus ``step`` (the macro step being computed) and ``sim_time_s``
  (its end).  They describe the run: a ``ros2 param set`` is refused.
* **Services** (``std_srvs/srv/Trigger``): ``NS/orchestrator/pause`` stops the simulated world
  before the next macro step (every node holds its state at the last complete step, ``/clock``
  stands still); ``NS/orchestrator/step_once`` runs one macro step while paused;
  ``NS/orchestrator/resume`` goes on.  Each answers ``success`` and a message saying what it
  did (and ``success = false`` when it has nothing to do, e.g. ``resume`` while running).

The orchestrator node's executor runs in a thread of its own (:meth:`OrchestratorControl.start`),
so parameters and services answer at any time; the node has no subscriptions (the
orchestrator's readers live on the hidden node ``NS/_orchestrator_inbox``, read through wait
sets by the stepping thread).  The graph calls :meth:`OrchestratorControl.checkpoint` at every
macro step boundary: it blocks while paused and refreshes ``step`` / ``sim_time_s`` at most
every :data:`SERVICE_PERIOD_S`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

#: while running, the orchestrator's services and parameters are serviced at most this often (s)
SERVICE_PERIOD_S = 0.2
#: while paused, one wait slice (s)
PAUSED_SLICE_S = 0.05

RUN_STATES = ("starting", "running", "paused", "finished", "failed")


class OrchestratorControl:
    """Parameters and pause / resume / step-once services of the orchestrator node."""

    def __init__(self, node, executor, info: Mapping[str, Any], alive: Callable[[], None] | None = None) -> None:
        from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
        from rclpy.parameter import Parameter
        from std_srvs.srv import Trigger

        self.node = node
        self.executor = executor
        self._alive = alive
        self._internal = False
        self.paused = False
        self._step_once = False
        self._wake = threading.Condition()
        self._serviced = 0.0
        self._thread: threading.Thread | None = None
        self._result = SetParametersResult
        values = {**dict(info), "run_state": "starting", "step": 0, "sim_time_s": 0.0}
        arrays = {}
        for name, value in values.items():
            if isinstance(value, (list, tuple)):  # a string array, possibly empty: declared by type, set below
                arrays[name] = value
                value = Parameter.Type.STRING_ARRAY
            node.declare_parameter(name, value, ParameterDescriptor(description=_DESCRIPTIONS.get(name, name)))
        self.set(**arrays)
        node.add_on_set_parameters_callback(self._on_set)
        base = node.get_fully_qualified_name()
        self.services = [
            node.create_service(Trigger, f"{base}/pause", self._pause),
            node.create_service(Trigger, f"{base}/resume", self._resume),
            node.create_service(Trigger, f"{base}/step_once", self._step),
        ]

    # --- parameters -----------------------------------------------------------------------

    def _on_set(self, params):
        if self._internal:
            return self._result(successful=True)
        return self._result(successful=False, reason="the orchestrator's parameters describe the run (read-only)")

    def set(self, **values: Any) -> None:
        from rclpy.parameter import Parameter

        self._internal = True
        try:
            self.node.set_parameters(
                [
                    Parameter(k, Parameter.Type.STRING_ARRAY, [str(x) for x in v])
                    if isinstance(v, (list, tuple))
                    else Parameter(k, value=v)
                    for k, v in values.items()
                ]
            )
        finally:
            self._internal = False

    # --- services -------------------------------------------------------------------------

    def _pause(self, request, response):
        with self._wake:
            response.success = not self.paused
            response.message = "already paused" if self.paused else "pausing before the next macro step"
            self.paused = True
        return response

    def _resume(self, request, response):
        with self._wake:
            response.success = self.paused
            response.message = "resumed" if self.paused else "not paused"
            self.paused = False
            self._step_once = False
            self._wake.notify_all()
        return response

    def _step(self, request, response):
        with self._wake:
            response.success = self.paused
            response.message = "one macro step" if self.paused else "not paused: call pause first"
            self._step_once = self.paused
            self._wake.notify_all()
        return response

    # --- threads --------------------------------------------------------------------------

    def start(self) -> None:
        """Service the orchestrator node from a thread of its own until :meth:`stop`."""

        def spin() -> None:
            try:
                self.executor.spin()
            except Exception:  # noqa: BLE001, S110 — the context is being shut down
                pass

        self._thread = threading.Thread(target=spin, name="orchestrator-services", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def checkpoint(self, step: int, t_ns: int) -> None:
        """At the boundary before macro step ``step`` (to ``t_ns``): block while paused."""
        now = time.monotonic()
        if not self.paused and now - self._serviced < SERVICE_PERIOD_S:
            return
        self._serviced = now
        if self.paused and not self._step_once:
            self.set(run_state="paused", step=int(step), sim_time_s=t_ns / 1e9)
            with self._wake:
                while self.paused and not self._step_once:
                    self._wake.wait(PAUSED_SLICE_S)
                    if self._alive is not None:
                        self._alive()
        self._step_once = False
        self.set(run_state="running", step=int(step), sim_time_s=t_ns / 1e9)


_DESCRIPTIONS = {
    "scenario": "name of the scenario being run",
    "dt_s": "macro step [s]",
    "n_steps": "macro steps of the run",
    "master": "master algorithm of the scenario (gauss-seidel or jacobi)",
    "namespace": "ROS namespace of the run",
    "domain_id": "ROS_DOMAIN_ID of the run",
    "pid": "process id of the orchestrator",
    "components": "components of the run, in stepping order",
    "external": "components served by external nodes (hardware in the loop)",
    "run_state": f"one of {list(RUN_STATES)}",
    "step": "macro step being computed, or next while paused (0 = initialisation; updated every 200 ms)",
    "sim_time_s": "simulation time that step computes to [s]",
}


# --------------------------------------------------------------------------------------
# Calls from the stepping thread (the executor thread completes the futures)
# --------------------------------------------------------------------------------------


def call_service(node, srv_type, name: str, request, timeout_s: float):
    """Call service ``name`` of type ``srv_type``; the response, or None (no service / no answer in time)."""
    client = node.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout_s):
            return None
        future = client.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.005)
        return future.result() if future.done() else None
    finally:
        node.destroy_client(client)


def lifecycle_state(node, fqn: str, timeout_s: float) -> str | None:
    """Lifecycle state of node ``fqn`` (``unconfigured``, ``inactive``, ``active`` …); None: not managed."""
    from lifecycle_msgs.srv import GetState

    got = call_service(node, GetState, f"{fqn}/get_state", GetState.Request(), timeout_s)
    return None if got is None else got.current_state.label


def change_state(node, fqn: str, label: str, timeout_s: float) -> bool:
    """Trigger lifecycle transition ``label`` (``configure``, ``activate`` …) of node ``fqn``; True if it succeeded."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState

    got = call_service(
        node, ChangeState, f"{fqn}/change_state", ChangeState.Request(transition=Transition(label=label)), timeout_s
    )
    return bool(got is not None and got.success)


class LifecycleClient:
    """The ``get_state`` / ``change_state`` clients of one lifecycle node, created once.

    A new client is matched by discovery first (~0.1 s), so a run creates these with its
    endpoints (they match while the node processes start) and drives every node's
    transition of one stage at the same time (:func:`lifecycle_states`, :func:`transitions`).
    """

    def __init__(self, node, fqn: str) -> None:
        from lifecycle_msgs.srv import ChangeState, GetState

        self.node = node
        self.fqn = fqn
        self._get = node.create_client(GetState, f"{fqn}/get_state")
        self._change = node.create_client(ChangeState, f"{fqn}/change_state")

    def _call(self, client, request, deadline: float):
        if not client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
            return None
        return client.call_async(request)

    def request_state(self, deadline: float):
        """A future of the ``get_state`` answer (None: no such service before ``deadline``)."""
        from lifecycle_msgs.srv import GetState

        return self._call(self._get, GetState.Request(), deadline)

    def request_change(self, label: str, deadline: float):
        """A future of the ``change_state`` answer to transition ``label`` (None: no service)."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        return self._call(self._change, ChangeState.Request(transition=Transition(label=label)), deadline)

    def destroy(self) -> None:
        for client in (self._get, self._change):
            self.node.destroy_client(client)


def _answers(futures: Mapping[str, Any], deadline: float) -> dict[str, Any]:
    """``name → response`` (None: no service, or no answer before ``deadline``) of pending service futures."""
    while any(f is not None and not f.done() for f in futures.values()) and time.monotonic() < deadline:
        time.sleep(0.002)
    return {n: (f.result() if f is not None and f.done() else None) for n, f in futures.items()}


def lifecycle_states(clients: Mapping[str, LifecycleClient], timeout_s: Mapping[str, float]) -> dict[str, str | None]:
    """The lifecycle state of every node at once (``timeout_s`` per node; None: not a managed node)."""
    now = time.monotonic()
    futures = {n: c.request_state(now + timeout_s[n]) for n, c in clients.items()}
    got = _answers(futures, now + max(timeout_s.values(), default=0.0))
    return {n: (None if r is None else r.current_state.label) for n, r in got.items()}


def transitions(clients: Mapping[str, LifecycleClient], plans: Mapping[str, tuple[str, ...]], timeout_s: float):
    """Run each node's transitions in order, one stage of every node at the same time.

    Returns ``name → label`` of the transition that failed (or went unanswered within
    ``timeout_s``) for the nodes that did not complete their plan; later stages of such a node
    are not attempted.
    """
    failed: dict[str, str] = {}
    for stage in range(max((len(p) for p in plans.values()), default=0)):
        labels = {n: p[stage] for n, p in plans.items() if len(p) > stage and n not in failed}
        deadline = time.monotonic() + timeout_s
        futures = {n: clients[n].request_change(label, deadline) for n, label in labels.items()}
        for n, r in _answers(futures, deadline).items():
            if r is None or not r.success:
                failed[n] = labels[n]
    return failed


#: transitions from each state to ``active`` (a fresh configuration: an active node is reset)
TO_ACTIVE = {
    "unconfigured": ("configure", "activate"),
    "inactive": ("cleanup", "configure", "activate"),
    "active": ("deactivate", "cleanup", "configure", "activate"),
}
#: transitions from each state to ``unconfigured`` (the end of a run)
TO_UNCONFIGURED = {"active": ("deactivate", "cleanup"), "inactive": ("cleanup",), "unconfigured": ()}
