"""The generic ROS 2 node of one component, generated from the component's declarations.

Nothing in this module knows a signal by name: the publishers are one per declared output
(:func:`edtwire.topics.topics_for`), the trigger layout is the declared inputs
(:class:`ros2_nodes.protocol.InputLayout`), and the ROS parameters are the declared
parameters.  The physics is the component's own ``initialize`` / ``step``.

* **Parameters** — every declared parameter is a read-only ROS parameter whose descriptor
  carries the description, unit, allowed range or choices and FLAG id.  Values come from
  ``--ros-args --params-file FILE`` / ``-p name:=value`` (the ROS 2 transport writes a params
  file with the scenario's values); the component's own validation checks them all at once
  (:class:`~components.contract.ParameterError`, exit code 2).  Unknown parameters for this
  node are errors too.  ``use_sim_time`` is true.
* **Lockstep** — see :mod:`ros2_nodes.protocol`: on each trigger the node sets the inputs it
  carries, calls ``initialize(t0)`` (then ``prepare(t_end)``, ``--prepare-until``) or
  ``step(t, dt)``, publishes every output (CDR bytes, :mod:`ros2_nodes.msgs`) and then the
  state (the acknowledgement).  A :class:`~components.contract.StepError` is reported on
  ``N/C/error`` instead of the state.  A trigger that takes longer than
  :data:`~ros2_nodes.protocol.HEARTBEAT_S` sends heartbeats from a thread (and a log line
  every 10 s), so the orchestrator tells busy from hung.
* **Lifecycle** — an ``rclpy.lifecycle`` node: configure = the parameters as they are now
  and a fresh component, active = serving triggers, deactivate, cleanup (unconfigured again),
  shutdown (the process exits).  The orchestrator drives it through ``NS/C/change_state``; a
  node nobody manages serves triggers from the start.
* **Runs** — started by ``edtsim run`` (``EDTSIM_ROS_PARENT_PID`` set) the node is shut down
  at the end (or exits after a ``terminate`` trigger); started by hand it serves one run
  after the other.
* **Wake-ups** — while stepping, the trigger subscription is waited on with an rcl wait set
  of its own (one entity, ~10× cheaper per step than a full executor spin;
  :mod:`ros2_nodes.rclpy_compat`) and the node's single executor services the rest
  (``/clock`` for ``use_sim_time``, parameter and lifecycle services) at most every 200 ms;
  after :data:`IDLE_AFTER_S` without a trigger the executor waits on everything, so services
  answer at once between runs.
* **Day grids** — the node keeps the environment's day grids in memory only; the application
  starts it through :mod:`edtsim.transports._ros2_node` (and ``edtsim node``), which adds the
  disk cache an in-process run has.

Run it as ``edtsim node NAME``, ``python -m ros2_nodes.NAME`` or ``python -m ros2_nodes.node
--component-class MODULE:CLASS`` (any :class:`~components.contract.Component`); ROS
arguments (``--ros-args …``) are stripped before our own options are parsed.  Given
``--component-class`` more than once, one process serves a node of each (*composed*, like a
ROS 2 component container: one context, one executor, one wait set on every trigger;
:func:`serve`); each node reads its own section of the params file(s) and is a lifecycle node
as above.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Sequence
from typing import Any

from components.contract import NS_PER_S, Component, EdtsimError, FieldProblem, Kind, ParameterError, Signal, StepError
from edtwire.loader import load_component_class
from edtwire.msgdefs import message_class
from edtwire.topics import topics_for
from ros2_nodes import protocol
from ros2_nodes.msgs import GarbageError, OutputCodec
from ros2_nodes.qos import protocol_qos, signal_qos
from ros2_nodes.rclpy_compat import SubscriptionWaitSet, parameter_overrides, publisher_gid, take

#: default namespace of the nodes (node ``/edt/tether``); ``--namespace`` puts a run elsewhere
NAMESPACE = protocol.DEFAULT_NAMESPACE
#: the executor is serviced at least this often while stepping (s)
SERVICE_PERIOD_S = 0.2
#: wait slice while idle (s)
IDLE_SLICE_S = 0.05
#: no trigger for this long (s): the node is idle and its executor waits on everything
IDLE_AFTER_S = 0.1
#: environment variable naming the orchestrator's pid (a node exits when it is gone)
PARENT_ENV = "EDTSIM_ROS_PARENT_PID"

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_BAD_INPUT = 2


def _ros_type(sig: Signal):
    from rcl_interfaces.msg import ParameterType

    if sig.is_vector:
        return ParameterType.PARAMETER_DOUBLE_ARRAY
    return {
        Kind.REAL: ParameterType.PARAMETER_DOUBLE,
        Kind.INTEGER: ParameterType.PARAMETER_INTEGER,
        Kind.BOOLEAN: ParameterType.PARAMETER_BOOL,
        Kind.STRING: ParameterType.PARAMETER_STRING,
    }[sig.kind]


def parameter_descriptor(sig: Signal):
    """The ROS ``ParameterDescriptor`` of one declared parameter (read-only, documented)."""
    from rcl_interfaces.msg import ParameterDescriptor

    constraints = []
    if sig.min is not None or sig.max is not None:
        lo = "-inf" if sig.min is None else repr(sig.min)
        hi = "inf" if sig.max is None else repr(sig.max)
        constraints.append(f"in [{lo}, {hi}] {sig.unit}".rstrip())
    if sig.choices is not None:
        constraints.append(f"one of {list(sig.choices)}")
    if sig.flag:
        constraints.append(f"FLAG {sig.flag} (model-notes.md)")
    unit = f" [{sig.unit}]" if sig.unit else ""
    kind = f"{sig.kind.value}[3] ({sig.frame})" if sig.is_vector else sig.kind.value
    return ParameterDescriptor(
        name=sig.name,
        type=_ros_type(sig),
        description=f"{sig.description}{unit}; {kind}; validated by the component",
        additional_constraints="; ".join(constraints),
        read_only=True,
        dynamic_typing=True,  # ints for reals etc. are coerced by the component's own validation
    )


def _managed_node_class():
    """``rclpy.lifecycle.LifecycleNode`` whose transitions call the :class:`ComponentNode` owning it."""
    from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

    class ManagedNode(LifecycleNode):
        def __init__(self, owner, *args, **kwargs) -> None:
            self.owner = owner
            super().__init__(*args, **kwargs)

        def on_configure(self, state):
            failed = self.owner.configure()
            return TransitionCallbackReturn.FAILURE if failed else TransitionCallbackReturn.SUCCESS

        def on_activate(self, state):
            self.owner.activate()
            return TransitionCallbackReturn.SUCCESS

        def on_deactivate(self, state):
            self.owner.deactivate()
            return TransitionCallbackReturn.SUCCESS

        def on_cleanup(self, state):
            self.owner.cleanup()
            return TransitionCallbackReturn.SUCCESS

        def on_shutdown(self, state):
            self.owner.shutdown()
            return TransitionCallbackReturn.SUCCESS

    return ManagedNode


def _ros_value(value: Any) -> Any:
    return [float(c) for c in value] if isinstance(value, tuple) else value


def _py_value(value: Any) -> Any:
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return tuple(value)
    return value


class ComponentNode:
    """One component behind the lockstep protocol (see the module docstring)."""

    def __init__(
        self,
        cls: type[Component],
        *,
        context=None,
        node_name: str | None = None,
        namespace: str = NAMESPACE,
        match_timeout_s: float = 10.0,
        prepare_until_s: float = 0.0,
        standalone: bool | None = None,
        executor=None,
    ) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter

        self.cls = cls
        self.name = cls.name
        self.namespace = ns = protocol.check_namespace(namespace)
        self.match_timeout_s = float(match_timeout_s)
        self.prepare_until_ns = int(round(float(prepare_until_s) * NS_PER_S))
        #: a node nobody started serves one run after the other (no exit at TERMINATE)
        self.standalone = (PARENT_ENV not in os.environ) if standalone is None else bool(standalone)
        self.node = _managed_node_class()(
            self,
            node_name or cls.name,
            namespace=ns,
            context=context,
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)],
        )
        self.context = self.node.context
        self.logger = self.node.get_logger()
        try:
            self.parameters, unknown = self._declare_parameters()
            try:
                self.component = cls(**self.parameters)
            except ParameterError as exc:
                raise ParameterError(cls.name, [*unknown, *exc.problems]) from None
            if unknown:
                raise ParameterError(cls.name, unknown)
        except BaseException:
            self.node.destroy_node()
            raise
        self.inputs = protocol.InputLayout(cls)
        self.outputs = protocol.OutputLayout(cls)
        self.codecs = [OutputCodec(spec) for spec in topics_for(cls)]
        sq, pq = signal_qos(), protocol_qos()
        pub = self.node.create_publisher
        self.publishers = [pub(message_class(c.msg_type), protocol.signal_topic(c.topic, ns), sq) for c in self.codecs]
        self._pub_out = [(c.name, c.encode, p.publish) for c, p in zip(self.codecs, self.publishers)]
        self._listening = self._pub_out
        self._counted = 0.0
        self.state_pub = pub(message_class(protocol.STATE_TYPE), protocol.state_topic(self.name, ns), pq)
        self.heartbeat_pub = pub(message_class(protocol.HEARTBEAT_TYPE), protocol.heartbeat_topic(self.name, ns), pq)
        self.error_pub = pub(message_class(protocol.ERROR_TYPE), protocol.error_topic(self.name, ns), pq)
        self._string = message_class(protocol.ERROR_TYPE)
        self.step_sub = self.node.create_subscription(
            message_class(protocol.TRIGGER_TYPE), protocol.step_topic(self.name, ns), self._on_trigger_cb, pq, raw=True
        )
        #: the executor of this node (its own, or the one it shares with the nodes of its process)
        self._own_executor = executor is None
        self.executor = SingleThreadedExecutor(context=self.context) if executor is None else executor
        self.executor.add_node(self.node)
        #: time.monotonic() of the last trigger (serve: stepping or idle)
        self.last_trigger = 0.0
        self.finished = False
        #: lifecycle: triggers are served only while active (a node nobody manages is active from the start)
        self.active = False
        self.managed = False
        #: simulation time the component holds (None before INIT)
        self.t_ns: int | None = None
        self.steps = 0
        #: wall seconds of the step triggers: in all, and in the component's step (the rest is protocol)
        self.busy_s = 0.0
        self.compute_s = 0.0
        #: wall seconds of the init trigger (initialize and prepare)
        self.init_s = 0.0
        #: GID of the publisher of the INIT trigger: triggers of any other orchestrator are ignored
        self.master_gid: bytes | None = None
        #: (stamp, monotonic start, description) of the trigger being worked on, for the heartbeat
        self._busy: tuple[int, float, str] | None = None
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._heartbeat, name=f"{self.name}-heartbeat", daemon=True)
        self._beat.start()
        self.logger.info(
            f"ready: component {cls.__module__}.{cls.__qualname__} as {ns}/{self.name} (pid {os.getpid()}), "
            f"waiting for triggers on {protocol.step_topic(self.name, ns)}"
        )

    # --- parameters -----------------------------------------------------------------------

    def _declare_parameters(self) -> tuple[dict[str, Any], list[FieldProblem]]:
        declared = self.cls.parameters()
        values: dict[str, Any] = {}
        for sig in declared.values():
            p = self.node.declare_parameter(sig.name, _ros_value(sig.start), parameter_descriptor(sig))
            values[sig.name] = _py_value(p.value)
        overrides = parameter_overrides(self.node)
        unknown = [
            FieldProblem(k, _py_value(getattr(v, "value", v)), f"unknown parameter; known: {sorted(declared)}")
            for k, v in overrides.items()
            if k not in declared and k != "use_sim_time" and not k.startswith("qos_overrides.")
        ]
        return values, unknown

    # --- the protocol ---------------------------------------------------------------------

    def _heartbeat(self) -> None:
        """While a trigger takes longer than HEARTBEAT_S: a heartbeat every HEARTBEAT_S, a log line every 10 s."""
        period = protocol.HEARTBEAT_S
        logged = 0.0
        while not self._stop.wait(period):
            busy = self._busy
            if busy is None:
                continue
            stamp, since, what = busy
            now = time.monotonic()
            if now - since < period:
                continue
            try:
                self.heartbeat_pub.publish(protocol.encode_header(stamp, self.name))
            except Exception:  # noqa: BLE001 — the node is being destroyed
                return
            if now - since >= 5.0 and now - logged >= 10.0:
                self.logger.info(f"{what}: still working after {now - since:.0f} s")
                logged = now

    def _fail(self, stamp: int, what: str, reason: str) -> None:
        self.logger.error(f"{what}: {reason}")
        self.error_pub.publish(self._string(data=f"{what}: {reason}"))

    def _wait_matched(self) -> None:
        """Before the first answer: wait (bounded) until the orchestrator's readers of state and error matched.

        The signal topics are not waited for: their subscribers (ROS tools) may never come.
        """
        deadline = time.monotonic() + self.match_timeout_s
        pubs = [self.state_pub, self.error_pub]
        while time.monotonic() < deadline and any(p.get_subscription_count() < 1 for p in pubs):
            time.sleep(0.005)

    def _listened(self) -> list:
        """The signal publishers that have a subscriber (re-counted every SERVICE_PERIOD_S).

        Nobody listening: the values still reach the orchestrator in the state; a tool that
        subscribes (``ros2 topic echo``, a bag recorder) gets samples from the next step.
        """
        now = time.monotonic()
        if now - self._counted >= SERVICE_PERIOD_S:
            self._counted = now
            self._listening = [out for out, p in zip(self._pub_out, self.publishers) if p.get_subscription_count() > 0]
        return self._listening

    def _reset(self) -> None:
        """After TERMINATE of a stand-alone node: a fresh component for the next INIT."""
        self.component = self.cls(**self.parameters)
        self.t_ns = None
        self.master_gid = None
        self.steps = 0

    # --- lifecycle (rclpy.lifecycle; the orchestrator drives it through NS/C/change_state) ---

    def configure(self) -> str | None:
        """configure: the parameters as they are now, a fresh component (None, or why it cannot be)."""
        self.managed = True
        try:
            self.parameters = {n: _py_value(self.node.get_parameter(n).value) for n in self.cls.parameters()}
            self.component = self.cls(**self.parameters)
        except ParameterError as exc:
            self.logger.error(f"configure: {exc}")
            return str(exc)
        self.t_ns, self.master_gid, self.steps = None, None, 0
        self.busy_s = self.compute_s = self.init_s = 0.0
        self.logger.info("configured")
        return None

    def activate(self) -> None:
        self.active = True
        self.logger.info("active: serving triggers")

    def deactivate(self) -> None:
        self.active = False
        self.logger.info(f"inactive; {self.stats_line()}")

    def cleanup(self) -> None:
        self.active = False
        self.component.terminate()
        self.logger.info("cleaned up: unconfigured")

    def shutdown(self) -> None:
        self.active = False
        self.finished = True
        self.logger.info("shut down")

    def stats_line(self) -> str:
        """One log line: where this node's time went (read by benchmarks/bench_ros2.py)."""
        return (
            f"stats: {self.steps} triggers, init {self.init_s:.6f} s, component {self.compute_s:.6f} s, "
            f"protocol {self.busy_s - self.compute_s:.6f} s"
        )

    def _on_trigger_cb(self, data, info) -> None:
        """A trigger the executor took (the first one after an idle spell, or one met while servicing the rest)."""
        self.on_trigger(data, info)

    def on_trigger(self, data: bytes, info=None) -> None:
        """Handle one ``N/C/step`` sample (raw CDR; ``info``: its rmw message info, for the publisher GID)."""
        t_start = time.perf_counter()
        self.last_trigger = time.monotonic()
        try:
            trig = protocol.decode_trigger(self.inputs, data)
        except protocol.ProtocolError as exc:
            self._fail(0, "trigger", f"bad trigger: {exc}")
            return
        gid = publisher_gid(info)
        if trig.phase != protocol.PHASE_INIT and None not in (gid, self.master_gid) and gid != self.master_gid:
            self.logger.warning(f"ignoring a {trig.phase} trigger of another orchestrator (not the one of INIT)")
            return
        stamp = trig.stamp_ns
        what = f"{trig.phase} to t = {stamp / NS_PER_S:.9g} s"
        if self.managed and not self.active:
            self._fail(stamp, what, "the node is not active (lifecycle): activate it through its change_state service")
            return
        if trig.phase == protocol.PHASE_TERMINATE:
            self.component.terminate()
            self.logger.info(f"terminate; {self.stats_line()}")
            if self.standalone:
                self._reset()
                self.logger.info("run over; waiting for the next init trigger")
            else:
                self.finished = True
            return
        c = self.component
        self._busy = (stamp, time.monotonic(), what)
        try:
            if trig.phase == protocol.PHASE_INIT:
                self.master_gid = gid
                self.logger.info(f"{what}")
                self._wait_matched()
                c.set_inputs(trig.inputs)
                c.initialize(stamp)
                self._prepare(stamp)
            else:
                if self.t_ns is None:
                    raise StepError(self.name, stamp, "step trigger before the init trigger")
                if stamp <= self.t_ns:
                    raise StepError(self.name, stamp, f"step trigger to t = {stamp} ns is not after t = {self.t_ns} ns")
                c.set_inputs(trig.inputs)
                t_compute = time.perf_counter()
                c.step(self.t_ns, stamp - self.t_ns)
                self.compute_s += time.perf_counter() - t_compute
            outputs = c.get_outputs()
            for name, encode, publish in self._listened():
                publish(encode(outputs[name], stamp))
            state = self.outputs.state.encode(stamp, self.outputs.doubles(outputs))
        except (StepError, GarbageError) as exc:
            self._fail(stamp, what, str(exc))
            return
        except Exception as exc:  # noqa: BLE001 — report any failure of the component, keep serving
            self.logger.error(traceback.format_exc())
            self._fail(stamp, what, f"{type(exc).__name__}: {exc}")
            return
        finally:
            self._busy = None
        self.t_ns = stamp
        self.steps += 1
        self.state_pub.publish(state)
        if trig.phase == protocol.PHASE_STEP:
            self.busy_s += time.perf_counter() - t_start
        else:
            self.init_s = time.perf_counter() - t_start

    def _prepare(self, t0_ns: int) -> None:
        if self.prepare_until_ns <= t0_ns:
            return
        t = time.monotonic()
        self.logger.info(f"preparing the steps up to t = {self.prepare_until_ns / NS_PER_S:.9g} s")
        for line in self.component.prepare(self.prepare_until_ns):
            self.logger.info(f"prepared {line}")
        self.logger.info(f"prepared in {time.monotonic() - t:.1f} s")

    def spin(self) -> int:
        """Serve triggers until TERMINATE, shutdown (SIGINT/SIGTERM) or the orchestrator's death (:func:`serve`)."""
        return serve([self], self.executor)

    def destroy(self) -> None:
        self._stop.set()
        self._beat.join(timeout=2.0)
        try:
            self.executor.remove_node(self.node)
            if self._own_executor:
                self.executor.shutdown(timeout_sec=0)
        except Exception:  # noqa: BLE001, S110 — best effort at exit
            pass
        self.node.destroy_node()


def serve(nodes: Sequence[ComponentNode], executor) -> int:
    """Serve the triggers of the nodes of one process until every one is finished.

    One node (the default), or several sharing one context and ``executor`` (a composed
    process, ``--component-class`` given more than once).  While stepping (a trigger less than
    IDLE_AFTER_S ago) the process waits on the trigger subscriptions alone and services the
    executor at most every SERVICE_PERIOD_S; idle, the executor waits on every entity, so
    lifecycle and parameter services answer at once.  Ends (EXIT_ERROR) when the orchestrator
    that started the process is gone.
    """
    ctx = nodes[0].context
    ws = SubscriptionWaitSet(len(nodes), ctx)
    subs = [n.step_sub for n in nodes]
    node_of = {id(n.step_sub): n for n in nodes}
    parent = os.environ.get(PARENT_ENV)
    parent_pid = int(parent) if parent and parent.isdigit() else None
    slice_ns = int(IDLE_SLICE_S * NS_PER_S)
    last_service = 0.0
    while ctx.ok() and not all(n.finished for n in nodes):
        now = time.monotonic()
        if now - max(n.last_trigger for n in nodes) >= IDLE_AFTER_S:
            executor.spin_once(timeout_sec=IDLE_SLICE_S)  # a trigger comes through _on_trigger_cb
        else:
            ready = ws.ready(subs, slice_ns)
            for sub in ready:
                got = take(sub, True)
                if got is not None:
                    node_of[id(sub)].on_trigger(*got)
            if ready or now - last_service < SERVICE_PERIOD_S:
                continue
            executor.spin_once(timeout_sec=0)
        last_service = now
        if parent_pid is not None and os.getppid() != parent_pid:
            nodes[0].logger.error(f"orchestrator (pid {parent_pid}) is gone; exiting")
            return EXIT_ERROR
    return EXIT_OK


# --------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------


def build_parser(prog: str, generic: bool) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run one edtsim component as a ROS 2 node speaking the lockstep protocol "
        "(docs/ros2-protocol.md). ROS arguments go after --ros-args. Started by hand (not by "
        "'edtsim run'), the node serves one run after the other until Ctrl-C / SIGTERM.",
        epilog="examples:\n  edtsim node tether --params-file tether.yaml\n"
        "  python -m ros2_nodes.tether --ros-args -p length:=15000.0 --log-level warn\n"
        "  edtsim node environment --namespace /edt2 --prepare-until 86400\n"
        "  edtsim node controller --describe",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    if generic:
        p.add_argument(
            "--component-class",
            required=True,
            action="append",
            metavar="NAME|MODULE:CLASS",
            help="component to serve; given more than once, one process serves a node of each (composed: one "
            "context, one executor, one wait set)",
        )
    p.add_argument(
        "--params-file", action="append", default=[], metavar="FILE", help="ROS 2 parameters YAML file (repeatable)"
    )
    p.add_argument(
        "--namespace",
        default=NAMESPACE,
        help=f"namespace of the run to join (default {NAMESPACE}); outside {NAMESPACE} the node's /clock is "
        "remapped to NAMESPACE/clock",
    )
    p.add_argument(
        "--match-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="at the init trigger, wait at most S s until the orchestrator's readers of the state and error "
        "topics are matched (default 10; the signal topics are never waited for)",
    )
    p.add_argument(
        "--prepare-until",
        type=float,
        default=0.0,
        metavar="T",
        help="at the init trigger, do the set-up the steps up to simulation time T s need (e.g. the environment's "
        "day grids) before answering (default 0: none); 'edtsim run' passes the run's end",
    )
    p.add_argument("--describe", action="store_true", help="print the node's topics and message layouts, then exit")
    return p


def describe(cls: type[Component], namespace: str = NAMESPACE) -> str:
    ns = namespace
    lines = [f"node {ns}/{cls.name} (component {cls.__module__}.{cls.__qualname__})", "", "publishes:"]
    lines += [
        f"  {protocol.signal_topic(s.topic, ns)}  {s.msg_type}  [{s.signal.unit or '-'}]" for s in topics_for(cls)
    ]
    lines.append(f"  {protocol.state_topic(cls.name, ns)}  {protocol.STATE_TYPE}  (the acknowledgement)")
    lines.append(f"  {protocol.heartbeat_topic(cls.name, ns)}  {protocol.HEARTBEAT_TYPE}")
    lines.append(f"  {protocol.error_topic(cls.name, ns)}  {protocol.ERROR_TYPE}")
    lines += ["subscribes:", f"  {protocol.step_topic(cls.name, ns)}  {protocol.TRIGGER_TYPE}", ""]
    lines.append("trigger: header.stamp = time to reach, header.frame_id = init | step | terminate, name/position:")
    lines += [f"  [{i}] {n}  {k}  [{u}]" for i, n, k, u, _ in protocol.InputLayout(cls).rows()]
    lines.append("state: header.stamp = time of the values, header.frame_id = " + cls.name + ", name/position:")
    lines += [f"  [{i}] {n}  {k}  [{u}]" for i, n, k, u, _ in protocol.OutputLayout(cls).rows()]
    lines += ["", "parameters:"]
    lines += [f"  {s.name} = {s.start!r}  [{s.unit or '-'}]  {s.description}" for s in cls.parameters().values()]
    return "\n".join(lines)


def main(args: Sequence[str] | None = None, component: str | type[Component] | None = None) -> int:
    """Entry point: ``args`` is a full argv (program name first; ``None`` = ``sys.argv``)."""
    try:
        import rclpy
        from rclpy.utilities import remove_ros_args
    except ImportError as exc:
        print(f"error: the ROS 2 nodes need rclpy ({exc}); install the 'ros' extra", file=sys.stderr)
        return EXIT_ERROR

    argv = list(sys.argv if args is None else args)
    if not argv:
        argv = ["ros2_nodes"]
    prog = os.path.basename(argv[0]) or "ros2_nodes"
    ours = remove_ros_args(argv)[1:]
    parser = build_parser(prog, generic=component is None)
    opts = parser.parse_args(ours)
    try:
        if component is None:
            classes = [load_component_class(c) for c in opts.component_class]
        else:
            classes = [load_component_class(component) if isinstance(component, str) else component]
    except (EdtsimError, ImportError, AttributeError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    names = [c.name for c in classes]
    if len(set(names)) < len(names):
        print(f"{prog}: error: --component-class: a component named twice ({names})", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        namespace = protocol.check_namespace(opts.namespace)
    except protocol.ProtocolError as exc:
        print(f"{prog}: error: --namespace: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if opts.describe:
        print("\n\n".join(describe(cls, namespace) for cls in classes))
        return EXIT_OK
    ros_argv = list(argv)
    ours_first = [a for f in opts.params_file for a in ("--params-file", f)]
    if namespace != NAMESPACE:
        ours_first += ["-r", f"/clock:={protocol.clock_topic(namespace)}"]
    if ours_first:  # before the user's own --ros-args, so that those override them
        ros_argv = [argv[0], "--ros-args", *ours_first, "--", *argv[1:]]
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    from rclpy.context import Context

    context = Context()
    try:
        rclpy.init(args=ros_argv, context=context)
    except Exception as exc:  # noqa: BLE001 — e.g. a malformed params file: report, no traceback
        print(f"{prog}: error: cannot initialise ROS 2: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from rclpy.executors import SingleThreadedExecutor

    nodes: list[ComponentNode] = []
    cls = classes[0]
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # SIGTERM (also PR_SET_PDEATHSIG) ends cleanly
        signal.signal(signal.SIGTERM, _interrupt)
    executor = SingleThreadedExecutor(context=context)
    try:
        for cls in classes:
            nodes.append(
                ComponentNode(
                    cls,
                    context=context,
                    namespace=namespace,
                    match_timeout_s=opts.match_timeout,
                    prepare_until_s=opts.prepare_until,
                    executor=executor,
                )
            )
        return serve(nodes, executor)
    except ParameterError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_OK
    except Exception as exc:  # noqa: BLE001 — rclpy raises plain exceptions on bad parameter types
        if type(exc).__name__.startswith(("InvalidParameter", "ParameterAlreadyDeclared")):
            print(f"{prog}: error: {cls.name}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        raise
    finally:
        for node in nodes:
            node.destroy()
        executor.shutdown(timeout_sec=0)
        if context.ok():
            rclpy.shutdown(context=context)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main_for(name: str):
    """``main(args=None)`` of the node of component ``name`` (the thin per-component modules)."""

    def _main(args: Sequence[str] | None = None) -> int:
        return main(args, component=name)

    _main.__doc__ = f"Run the {name} component as a ROS 2 node (see ros2_nodes.node)."
    return _main


if __name__ == "__main__":
    raise SystemExit(main())
