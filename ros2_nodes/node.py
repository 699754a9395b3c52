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
  carries, calls ``initialize(t0)`` or ``step(t, dt)``, publishes every output (CDR bytes,
  :mod:`ros2_nodes.msgs`) and then the acknowledgement.  A
  :class:`~components.contract.StepError` is reported on ``/edt/C/error`` with status 1.
* **Wake-ups** — the trigger subscription is waited on with an rcl wait set of its own (one
  entity, ~10× cheaper per step than a full executor spin;
  :mod:`ros2_nodes.rclpy_compat`); the node's single executor
  services the rest (``/clock`` for ``use_sim_time``, parameter services) when idle and at
  most every 50 ms.

Run it as ``edtsim node NAME``, ``python -m ros2_nodes.NAME`` or ``python -m ros2_nodes.node
--component-class MODULE:CLASS`` (any :class:`~components.contract.Component`); ROS
arguments (``--ros-args …``) are stripped before our own options are parsed.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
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

#: namespace of every edtsim node (node ``/edt/tether``)
NAMESPACE = "/edt"
#: the executor is serviced at least this often while stepping (s)
SERVICE_PERIOD_S = 0.05
#: wait-set slice while idle (s)
IDLE_SLICE_S = 0.05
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
    ) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        self.cls = cls
        self.name = cls.name
        self.match_timeout_s = float(match_timeout_s)
        self.node = Node(
            node_name or cls.name,
            namespace=namespace,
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
        self.layout = protocol.InputLayout(cls)
        self.codecs = [OutputCodec(spec) for spec in topics_for(cls)]
        sq = signal_qos()
        self.publishers = [self.node.create_publisher(message_class(c.msg_type), c.topic, sq) for c in self.codecs]
        self._pub_out = [(c.name, c.encode, p.publish) for c, p in zip(self.codecs, self.publishers)]
        multi = message_class(protocol.STEP_TYPE)
        pq = protocol_qos()
        self.done_pub = self.node.create_publisher(multi, protocol.done_topic(self.name), pq)
        self.error_pub = self.node.create_publisher(
            message_class(protocol.ERROR_TYPE), protocol.error_topic(self.name), pq
        )
        self.step_sub = self.node.create_subscription(multi, protocol.step_topic(self.name), self._on_trigger_cb, pq)
        self._done_msg = multi()
        self._string = message_class(protocol.ERROR_TYPE)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._ws = SubscriptionWaitSet(1, self.context)
        self.initialized = False
        self.finished = False
        self.last_seq: int | None = None
        self.steps = 0
        #: GID of the publisher of the INIT trigger: triggers of any other orchestrator are ignored
        self.master_gid: bytes | None = None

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

    def _ack(self, seq: int, status: int) -> None:
        self._done_msg.data = [int(seq), int(status)]
        self.done_pub.publish(self._done_msg)

    def _fail(self, seq: int, reason: str) -> None:
        self.logger.error(f"step {seq}: {reason}")
        self.error_pub.publish(self._string(data=f"seq {seq}: {reason}"))
        self._ack(seq, protocol.STATUS_FAILED)

    def _wait_matched(self) -> None:
        """Before the first outputs: wait (bounded) until every writer has a matched reader."""
        deadline = time.monotonic() + self.match_timeout_s
        pubs = [*self.publishers, self.done_pub, self.error_pub]
        while time.monotonic() < deadline and any(p.get_subscription_count() < 1 for p in pubs):
            time.sleep(0.005)

    def _on_trigger_cb(self, msg, info) -> None:
        self.on_trigger(msg, info)

    def on_trigger(self, msg, info=None) -> None:
        """Handle one ``/edt/C/step`` message (``info``: its rmw message info, for the publisher GID)."""
        data = msg.data
        seq = int(data[0]) if len(data) else 0
        gid = publisher_gid(info)
        if len(data) > 1 and int(data[1]) != protocol.PHASE_INIT and None not in (gid, self.master_gid):
            if gid != self.master_gid:
                self.logger.warning(f"ignoring trigger seq {seq} of another orchestrator (not the one of INIT)")
                return
        try:
            trig = protocol.decode_trigger(self.layout, data)
        except protocol.ProtocolError as exc:
            self._fail(seq, f"bad trigger: {exc}")
            return
        if trig.phase == protocol.PHASE_INIT:
            self.master_gid = gid
        if trig.phase == protocol.PHASE_TERMINATE:
            self.component.terminate()
            self.finished = True
            self._ack(trig.seq, protocol.STATUS_OK)
            return
        c = self.component
        try:
            if trig.phase == protocol.PHASE_INIT:
                self._wait_matched()
                c.set_inputs(trig.inputs)
                c.initialize(trig.t_ns)
                self.initialized = True
            else:
                if not self.initialized:
                    raise StepError(self.name, trig.t_ns, f"STEP trigger {trig.seq} before the INIT trigger")
                c.set_inputs(trig.inputs)
                c.step(trig.t_ns, trig.dt_ns)
            outputs = c.get_outputs()
            stamp = trig.stamp_ns
            for name, encode, publish in self._pub_out:
                publish(encode(outputs[name], stamp))
        except (StepError, GarbageError) as exc:
            self._fail(trig.seq, str(exc))
            return
        except Exception as exc:  # noqa: BLE001 — report any failure of the component, keep serving
            self.logger.error(traceback.format_exc())
            self._fail(trig.seq, f"{type(exc).__name__}: {exc}")
            return
        self.last_seq = trig.seq
        self.steps += 1
        self._ack(trig.seq, protocol.STATUS_OK)

    def spin(self) -> int:
        """Serve triggers until TERMINATE, shutdown (SIGINT/SIGTERM) or the orchestrator's death."""
        ws = self._ws
        step_sub = [self.step_sub]
        parent = os.environ.get(PARENT_ENV)
        parent_pid = int(parent) if parent and parent.isdigit() else None
        slice_ns = int(IDLE_SLICE_S * NS_PER_S)
        last_service = 0.0
        ctx = self.context
        while ctx.ok() and not self.finished:
            got = take(self.step_sub) if ws.wait(step_sub, slice_ns) else None
            if got is not None:
                self.on_trigger(*got)
            now = time.monotonic()
            if got is None or now - last_service >= SERVICE_PERIOD_S:
                self.executor.spin_once(timeout_sec=0)
                last_service = now
                if parent_pid is not None and os.getppid() != parent_pid:
                    self.logger.error(f"orchestrator (pid {parent_pid}) is gone; exiting")
                    return EXIT_ERROR
        return EXIT_OK

    def destroy(self) -> None:
        try:
            self.executor.remove_node(self.node)
            self.executor.shutdown(timeout_sec=0)
        except Exception:  # noqa: BLE001, S110 — best effort at exit
            pass
        self.node.destroy_node()


# --------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------


def build_parser(prog: str, generic: bool) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run one edtsim component as a ROS 2 node speaking the lockstep protocol "
        "(docs/ros2-protocol.md). ROS arguments go after --ros-args.",
        epilog="examples:\n  edtsim node tether --params-file tether.yaml\n"
        "  python -m ros2_nodes.tether --ros-args -p length:=15000.0 --log-level warn\n"
        "  edtsim node controller --describe",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    if generic:
        p.add_argument("--component-class", required=True, metavar="NAME|MODULE:CLASS", help="component to serve")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE", help="ROS 2 parameters YAML file")
    p.add_argument("--namespace", default=NAMESPACE, help=f"node namespace (default {NAMESPACE})")
    p.add_argument(
        "--match-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="at INIT, wait at most S s for the orchestrator to match every output (default 10)",
    )
    p.add_argument("--describe", action="store_true", help="print the node's topics and trigger layout, then exit")
    return p


def describe(cls: type[Component]) -> str:
    lines = [f"node {NAMESPACE}/{cls.name} (component {cls.__module__}.{cls.__qualname__})", "", "publishes:"]
    lines += [f"  {s.topic}  {s.msg_type}  [{s.signal.unit or '-'}]" for s in topics_for(cls)]
    lines.append(f"  {protocol.done_topic(cls.name)}  {protocol.DONE_TYPE}")
    lines.append(f"  {protocol.error_topic(cls.name)}  {protocol.ERROR_TYPE}")
    lines += ["subscribes:", f"  {protocol.step_topic(cls.name)}  {protocol.STEP_TYPE}", "", "trigger layout:"]
    lines.append("  data[0..3] = seq, phase (0 INIT, 1 STEP, 2 TERMINATE), t_ns, dt_ns")
    lines += [f"  data[{i}] = {n}  {k}  [{u}]" for i, n, k, u, _ in protocol.InputLayout(cls).rows()]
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
            cls = load_component_class(opts.component_class)
        elif isinstance(component, str):
            cls = load_component_class(component)
        else:
            cls = component
    except (EdtsimError, ImportError, AttributeError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if opts.describe:
        print(describe(cls))
        return EXIT_OK
    ros_argv = list(argv)
    if opts.params_file:  # before the user's own --ros-args, so that those override them
        files = [a for f in opts.params_file for a in ("--params-file", f)]
        ros_argv = [argv[0], "--ros-args", *files, "--", *argv[1:]]
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    from rclpy.context import Context

    context = Context()
    try:
        rclpy.init(args=ros_argv, context=context)
    except Exception as exc:  # noqa: BLE001 — e.g. a malformed params file: report, no traceback
        print(f"{prog}: error: cannot initialise ROS 2: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    node = None
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # SIGTERM (also PR_SET_PDEATHSIG) ends cleanly
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        node = ComponentNode(cls, context=context, namespace=opts.namespace, match_timeout_s=opts.match_timeout)
        return node.spin()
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
        if node is not None:
            node.destroy()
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
