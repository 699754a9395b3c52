"""ROS 2 transport: each component is a ROS 2 node in its own process, stepped in lockstep.

``edtsim run SCENARIO --transport ros2`` starts one process per component
(``python -m edtsim.transports._ros2_node --component-class NAME --namespace NS
--prepare-until T --ros-args --params-file …`` with the scenario's parameters: the generated
node of :mod:`ros2_nodes.node` with the day-grid disk cache of an in-process run), creates
the orchestrator node ``NS/orchestrator`` in this process, brings every lifecycle node to
``active`` through its ``change_state`` service (all nodes at once) and hands the master one
:class:`Ros2Handle` per component, so the run goes through the same master algorithm
(Gauss–Seidel by default, Jacobi selectable) as in-process and gives the same numbers bit for
bit: parameters travel as shortest round-trip decimal text, inputs and outputs as IEEE doubles
(:mod:`ros2_nodes.protocol`, docs/ros2-protocol.md).

One macro step k of one handle (every stamp is t_k+1, the time the step computes to)::

    NS/clock ← t_k+1                                    (once per macro step, best effort)
    NS/C/step ← JointState(stamp t_k+1, "step", inputs) (reliable; the master's set_inputs)
    wait for NS/C/state = JointState(stamp t_k+1, "C", outputs), or NS/C/error;
    every NS/C/heartbeat of the step restarts the silence timeout

``external=("controller",)`` (CLI ``--external controller``) starts no process for those
components: the orchestrator waits (``external_timeout_s``) for a node speaking the same
protocol — any implementation, e.g. ``examples/external_controller.py`` — and steps it like
the others.  Its parameters are its own business (the scenario's are not applied); the ones
it declares are read at start (:attr:`Ros2Handle.declared`, the summary's strategy).

**Faults** are detected within a bounded time and raised as :class:`NodeFault` (a
:class:`~components.contract.StepError`: the orchestrator stops the run with the node's
name, the step, the simulated time and the reason, finalises the MCAP up to the last
complete step and terminates every handle):

* *died* — a process we started exited (checked every ``POLL_S`` = 50 ms while waiting), or
  an external node's state publisher left the graph;
* *hung* — silence (no state, error or heartbeat) for ``step_timeout_s`` (default 3 s;
  ``init_timeout_s``, default 30 s, for the initialisation); the message quotes the node's
  last log line;
* *garbage* — a non-finite real, a boolean other than 0/1, a wrong ``frame_id``, ``name`` or
  ``header.stamp``, a malformed payload, a sample published before its trigger
  (``source_timestamp``), or a state from a second publisher;
* *failed* — the node reported why on ``NS/C/error``.

**Processes**: only the ones started here are ever signalled, by PID: at the end managed
nodes are deactivated, cleaned up and shut down (others get the ``terminate`` trigger), then
SIGTERM after ``terminate_timeout_s``, then SIGKILL.  They also die with the orchestrator
(``PR_SET_PDEATHSIG`` and a parent-pid watch).  Their output goes to ``log_dir/NAME.log`` (a
temporary folder, kept and named in the error when a run fails).

**Environment**: ``ROS_AUTOMATIC_DISCOVERY_RANGE`` = ``discovery_range`` (``LOCALHOST``),
``ROS_DOMAIN_ID`` = ``domain_id`` (default: the environment's, else 0) and
``RMW_IMPLEMENTATION`` (default ``rmw_fastrtps_cpp``), for this process and the nodes.

The stepping thread runs no executor: it waits on an rcl wait set of the subscriptions it
expects (on the hidden node ``NS/_orchestrator_inbox``) and takes the raw CDR states itself;
the orchestrator node's parameters and services (:mod:`edtsim.transports.ros2_control`)
are served by an executor in a thread of their own.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

try:
    import fcntl
except ImportError:  # Windows: no flock; the DDS check alone guards the namespace there
    fcntl = None

import yaml

from components.contract import NS_PER_S, Component, EdtsimError, StepError
from components.registry import component_classes
from edtsim.transports.base import scenario_classes
from edtsim.transports.ros2_control import (
    TO_ACTIVE,
    TO_UNCONFIGURED,
    LifecycleClient,
    OrchestratorControl,
    call_service,
    lifecycle_states,
    transitions,
)
from edtwire import cdr
from edtwire.msgdefs import message_class
from edtwire.topics import CLOCK_TYPE
from ros2_nodes import protocol
from ros2_nodes.msgs import GarbageError
from ros2_nodes.node import NAMESPACE, PARENT_ENV
from ros2_nodes.qos import clock_qos, protocol_qos
from ros2_nodes.rclpy_compat import SubscriptionWaitSet, publisher_gid, take

if TYPE_CHECKING:
    from edtsim.scenario import Scenario

DEFAULT_STEP_TIMEOUT_S = 3.0
DEFAULT_INIT_TIMEOUT_S = 30.0
DEFAULT_STARTUP_TIMEOUT_S = 60.0
DEFAULT_EXTERNAL_TIMEOUT_S = 60.0
DEFAULT_TERMINATE_TIMEOUT_S = 2.0
POLL_S = 0.05
#: how long the start watches the graph for another run in the same namespace (s)
DISCOVERY_GRACE_S = 2.0
RMW_DEFAULT = "rmw_fastrtps_cpp"


class Ros2TransportError(EdtsimError, RuntimeError):
    """The graph cannot be started or used (nodes missing, discovery timeout, bad option)."""


def _taken_message(namespace: str, domain_id: int, holder: str) -> str:
    return (
        f"namespace {namespace} is taken on ROS_DOMAIN_ID {domain_id}: another run's orchestrator "
        f"{namespace}/orchestrator{holder} is on the graph; give this run its own --namespace "
        "(e.g. --namespace /edt2) or wait for the other run to end"
    )


class NamespaceLock:
    """This machine's claim on ``(ROS_DOMAIN_ID, namespace)`` for the life of a run.

    An exclusive ``flock`` on a file of the user's temporary folder, taken before any node or
    process is made: a second run of the same user on the same domain and namespace is refused
    at once, naming the holder's PID, however slow DDS discovery is on a loaded machine (the
    DDS check of :meth:`Ros2Graph._refuse_taken_namespace` stays, for runs of other users or
    machines).  The kernel drops the lock when the holder exits, even by SIGKILL.
    """

    def __init__(self, namespace: str, domain_id: int, folder: Path | None = None) -> None:
        self.namespace, self.domain_id = namespace, int(domain_id)
        user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
        folder = folder or Path(tempfile.gettempdir()) / f"edtsim-ros2-{user}"
        folder.mkdir(mode=0o700, exist_ok=True)
        self.path = folder / f"domain{self.domain_id}{namespace.replace('/', '%')}.lock"
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the claim, or raise :class:`Ros2TransportError` naming the run that holds it."""
        if fcntl is None:
            return
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
            os.close(fd)
            raise Ros2TransportError(
                _taken_message(self.namespace, self.domain_id, f" (pid {holder})" if holder.isdigit() else "")
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None


class NodeFault(StepError):
    """A node died, hung, published garbage or reported a failure during a step.

    ``component``, ``t_ns`` and ``reason`` as for :class:`StepError`; ``seq`` is the trigger's
    sequence number (0 = initialisation, k + 1 = macro step k from t_k), ``step`` the macro
    step k (0 for the initialisation) and ``kind`` one of ``died``, ``hung``, ``garbage``,
    ``failed``.
    """

    def __init__(self, component: str, t_ns: int, reason: str, *, seq: int, kind: str):
        self.seq = int(seq)
        self.step = max(self.seq - 1, 0)
        self.kind = kind
        #: time.monotonic() when the fault was detected
        self.detected_monotonic = time.monotonic()
        what = "the initialisation (trigger seq 0)" if seq == 0 else f"step {seq - 1} (trigger seq {seq})"
        super().__init__(component, t_ns, f"node {kind} during {what}: {reason}")


# --------------------------------------------------------------------------------------
# Processes
# --------------------------------------------------------------------------------------


def _pdeathsig() -> None:  # pragma: no cover — runs in the child between fork and exec
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except Exception:  # noqa: BLE001, S110 — not Linux: the parent-pid watch remains
        pass


class NodeProcess:
    """One node process started by the transport (and only ever signalled by its PID)."""

    def __init__(self, name: str, cmd: list[str], env: Mapping[str, str], log_path: Path) -> None:
        self.name = name
        self.cmd = cmd
        self.log_path = log_path
        self._log = open(log_path, "wb")  # noqa: SIM115 — closed in wait()/end()
        self.popen = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env=dict(env),
            start_new_session=True,  # Ctrl-C reaches the orchestrator only; it ends the nodes
            preexec_fn=_pdeathsig if sys.platform.startswith("linux") else None,  # noqa: PLW1509
        )
        self.pid = self.popen.pid

    def poll(self) -> int | None:
        return self.popen.poll()

    def describe_exit(self) -> str:
        rc = self.popen.returncode
        if rc is None:
            return "still running"
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exited with code {rc}"

    def logged(self, text: str) -> bool:
        """Whether the log holds ``text``."""
        try:
            self._log.flush()
            return text in self.log_path.read_text(errors="replace")
        except OSError:
            return False

    def last_log_line(self, tag: str | None = None) -> str:
        """The last non-empty line of the log ("" if none); with ``tag``, the last line holding it."""
        tail = self.log_tail(1, tag)
        return tail[len("    | ") :] if tail else ""

    def log_tail(self, lines: int = 8, tag: str | None = None) -> str:
        try:
            self._log.flush()
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        tail = [ln for ln in text.splitlines() if ln.strip() and (tag is None or tag in ln)][-lines:]
        return "\n".join(f"    | {ln}" for ln in tail)

    def end(self, grace_s: float, voluntary: bool = True) -> None:
        """Wait ``grace_s`` for a voluntary exit, then SIGTERM, then SIGKILL (this PID only)."""
        p = self.popen
        stages = (("wait", grace_s),) if voluntary else ()
        for stage, patience in (*stages, ("SIGTERM", grace_s), ("SIGKILL", 5.0)):
            if p.poll() is not None:
                break
            if stage != "wait":
                with contextlib.suppress(ProcessLookupError):
                    p.send_signal(signal.SIGTERM if stage == "SIGTERM" else signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=patience)
        with contextlib.suppress(OSError):
            self._log.close()


# --------------------------------------------------------------------------------------
# The graph
# --------------------------------------------------------------------------------------


def _is_standard(cls: type[Component]) -> bool:
    return component_classes().get(cls.name) is cls


def _module_dir(cls: type[Component]) -> str | None:
    """Folder to put on the node's PYTHONPATH for a test-local top-level module."""
    mod = sys.modules.get(cls.__module__)
    path = getattr(mod, "__file__", None)
    if path and "." not in cls.__module__:
        return str(Path(path).resolve().parent)
    return None


def params_file_text(node_fqn: str, params: Mapping[str, Any]) -> str:
    """ROS 2 parameters YAML of one node; floats as shortest round-trip text (exact)."""
    values = {k: ([float(c) for c in v] if isinstance(v, tuple) else v) for k, v in params.items()}
    return yaml.safe_dump({node_fqn: {"ros__parameters": values}}, sort_keys=False, default_flow_style=False)


class _Endpoint:
    """The orchestrator's view of one component node."""

    def __init__(self, graph: Ros2Graph, name: str, cls: type[Component], external: bool) -> None:
        node, inbox, ns = graph.node, graph.inbox, graph.namespace
        self.name = name
        self.cls = cls
        self.external = external
        self.process: NodeProcess | None = None
        #: what the node's own log lines hold, in a log the process shares with other nodes (composed)
        self.log_tag: str | None = None
        #: our process logged that this node is up (its "ready: … as NS/C (pid N)" line)
        self.up = False
        self.inputs = protocol.InputLayout(cls)
        self.outputs = protocol.OutputLayout(cls)
        pq = protocol_qos()
        joint = message_class(protocol.STATE_TYPE)
        self.step_pub = node.create_publisher(joint, protocol.step_topic(name, ns), pq)
        self.state_sub = inbox.create_subscription(joint, protocol.state_topic(name, ns), _ignore, pq, raw=True)
        self.heartbeat_sub = inbox.create_subscription(
            message_class(protocol.HEARTBEAT_TYPE), protocol.heartbeat_topic(name, ns), _ignore, pq, raw=True
        )
        self.err_sub = inbox.create_subscription(
            message_class(protocol.ERROR_TYPE), protocol.error_topic(name, ns), _ignore, pq
        )
        self.ws = SubscriptionWaitSet(3, graph.context)
        self.terminated = False
        self.fault: str | None = None
        #: publisher GID of the state topic, learnt at INIT
        self.state_gid: bytes | None = None
        #: time.monotonic() of the last heartbeat (None: none in this run)
        self.last_heartbeat: float | None = None
        #: an external node's own values of the component's parameters (read at start)
        self.declared: dict[str, Any] = {}
        #: the node is a lifecycle node, driven through its change_state service
        self.managed = False
        self.lifecycle = LifecycleClient(node, f"{ns}/{name}")

    def missing_endpoints(self) -> list[str]:
        """What discovery has not matched yet (empty when the node is ready)."""
        miss = []
        if self.step_pub.get_subscription_count() < 1:
            miss.append(f"a subscriber of {self.step_pub.topic_name}")
        if self.state_sub.get_publisher_count() < 1:
            miss.append(f"a publisher of {self.state_sub.topic_name}")
        return miss

    def duplicated_endpoints(self) -> list[str]:
        return [self.state_sub.topic_name] if self.state_sub.get_publisher_count() > 1 else []


def _ignore(_msg) -> None:  # subscriptions are read through wait sets, never by an executor
    return None


_second_publisher = "a sample from a second publisher (another node of this component on the same ROS_DOMAIN_ID?)"


#: graphs not yet closed; closed at interpreter exit so that no node process is left behind
_LIVE: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _close_live_graphs() -> None:
    for graph in list(_LIVE):
        with contextlib.suppress(Exception):
            graph.close()


class Ros2Graph:
    """The orchestrator node, the node processes and the lockstep exchange with them.

    Parameters
    ----------
    classes:
        ``name → Component class`` in dependency order.
    parameters:
        ``name → {parameter: value}`` for the nodes this graph starts.
    external:
        Components served by nodes started elsewhere (``"all"`` for every one).
    domain_id:
        ``ROS_DOMAIN_ID`` (default: the environment's, else 0).
    step_timeout_s, init_timeout_s:
        Bound on one step / the initialisation before the node counts as hung.
    startup_timeout_s, external_timeout_s:
        Bound on the start and discovery of our nodes / on the wait for external nodes.
    terminate_timeout_s:
        Grace period of each end stage (TERMINATE, SIGTERM) before the next (SIGKILL).
    log_dir:
        Folder for the node logs and params files (default: a temporary folder).
    check_source_time:
        Reject samples published before their trigger (DDS ``source_timestamp``).
    node_log_level:
        ``--log-level`` of the nodes (``info``: a few lines per run, and a line every 10 s of a
        long trigger; the last one is quoted when a node hangs).
    composed:
        Start one process serving every node (one context, one executor, one wait set: like a
        ROS 2 component container; log ``nodes.log``) instead of one process per node.  The
        same protocol and results; a crash or kill of that process stops every node (the fault
        names the node being waited for), so the default is one process per node.
    namespace:
        ROS namespace of the run (default ``/edt``): its orchestrator ``NS/orchestrator``, its
        nodes ``NS/C``, its clock ``/clock`` (``NS/clock`` outside ``/edt``).  A namespace
        in use by another run's orchestrator on the domain is refused at start.
    run_info:
        ``scenario``, ``dt_s``, ``n_steps``, ``master`` of the run: parameters of the
        orchestrator node (:mod:`edtsim.transports.ros2_control`).
    prepare_until_s:
        Simulation time (s) the nodes prepare for at INIT (``--prepare-until``; make_handles
        passes the scenario's end): e.g. every day grid the run needs is built then.
    discovery_range:
        ``ROS_AUTOMATIC_DISCOVERY_RANGE`` for this process and the nodes.
    python:
        Interpreter of the node processes (default: this one).
    """

    def __init__(
        self,
        classes: Mapping[str, type[Component]],
        parameters: Mapping[str, Mapping[str, Any]],
        *,
        external: Iterable[str] = (),
        domain_id: int | None = None,
        step_timeout_s: float = DEFAULT_STEP_TIMEOUT_S,
        init_timeout_s: float = DEFAULT_INIT_TIMEOUT_S,
        startup_timeout_s: float = DEFAULT_STARTUP_TIMEOUT_S,
        external_timeout_s: float = DEFAULT_EXTERNAL_TIMEOUT_S,
        terminate_timeout_s: float = DEFAULT_TERMINATE_TIMEOUT_S,
        log_dir: str | Path | None = None,
        check_source_time: bool = True,
        node_log_level: str = "info",
        composed: bool = False,
        discovery_range: str = "LOCALHOST",
        python: str | None = None,
        namespace: str = NAMESPACE,
        prepare_until_s: float = 0.0,
        run_info: Mapping[str, Any] | None = None,
    ) -> None:
        self.classes = dict(classes)
        self.parameters = {k: dict(v) for k, v in parameters.items()}
        ext = [external] if isinstance(external, str) else list(external)
        if "all" in ext:
            ext = list(self.classes)
        problems = [f"--external {n!r}: not a component of this run ({list(self.classes)})" for n in ext]
        problems = [p for p, n in zip(problems, ext) if n not in self.classes]
        self.domain_id = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0) if domain_id is None else int(domain_id)
        if not 0 <= self.domain_id <= 232:
            problems.append(f"domain_id = {self.domain_id}: must be in [0, 232]")
        for key, value in (
            ("step_timeout_s", step_timeout_s),
            ("init_timeout_s", init_timeout_s),
            ("startup_timeout_s", startup_timeout_s),
            ("external_timeout_s", external_timeout_s),
            ("terminate_timeout_s", terminate_timeout_s),
        ):
            if not (isinstance(value, (int, float)) and 0 < float(value) < 1e6):
                problems.append(f"{key} = {value!r}: must be a number of seconds > 0")
        try:
            self.namespace = protocol.check_namespace(namespace)
        except protocol.ProtocolError as exc:
            problems.append(f"namespace: {exc}")
        if not isinstance(composed, bool):
            problems.append(f"composed = {composed!r}: must be true or false")
        if not (isinstance(prepare_until_s, (int, float)) and 0 <= float(prepare_until_s) < 1e12):
            problems.append(f"prepare_until_s = {prepare_until_s!r}: must be a simulation time in s ≥ 0")
        if problems:
            raise Ros2TransportError("invalid ROS 2 transport options:\n" + "\n".join(f"  - {p}" for p in problems))
        self.external = tuple(n for n in self.classes if n in ext)
        self.step_timeout_s = float(step_timeout_s)
        self.init_timeout_s = float(init_timeout_s)
        self.startup_timeout_s = float(startup_timeout_s)
        self.external_timeout_s = float(external_timeout_s)
        self.terminate_timeout_s = float(terminate_timeout_s)
        self.check_source_time = bool(check_source_time)
        self.node_log_level = node_log_level
        #: the nodes log their "ready" line (info): the start waits for it
        self._logs_ready = str(node_log_level).lower() in ("debug", "info")
        self.composed = composed
        self.prepare_until_s = float(prepare_until_s)
        self.run_info = dict(run_info or {})
        #: wall seconds of the stepping thread: triggers (encode, publish), waiting, states (take, decode)
        self.stats = {"trigger_s": 0.0, "wait_s": 0.0, "state_s": 0.0}
        self.control = None
        self._executor = None
        self._boundaries = 0
        self.discovery_range = discovery_range
        self.python = python or sys.executable
        self._own_log_dir = log_dir is None
        self.log_dir = Path(tempfile.mkdtemp(prefix="edtsim-ros2-")) if log_dir is None else Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.context = None
        self.node = None
        self.inbox = None
        self.endpoints: dict[str, _Endpoint] = {}
        self._clock_t: int | None = None
        self._shutting_down = False
        self._closed = False
        #: the namespace check passed for good (every node of ours is up): only then may the end of
        #: the run publish TERMINATE or call lifecycle services — on a namespace another run holds,
        #: those topics and services are that run's
        self._namespace_ours = False
        self._lock = NamespaceLock(self.namespace, self.domain_id)
        self.faulted = False
        _LIVE.add(self)

    # --- start ----------------------------------------------------------------------------

    def _env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.discovery_range
        env.setdefault("RMW_IMPLEMENTATION", RMW_DEFAULT)
        env[PARENT_ENV] = str(os.getpid())
        env["PYTHONUNBUFFERED"] = "1"
        extra = [d for d in (_module_dir(c) for c in self.classes.values()) if d]
        if extra:
            env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys([*extra, *filter(None, [env.get("PYTHONPATH")])]))
        return env

    def _command(self, classes: list[type[Component]], params_path: Path) -> list[str]:
        cmd = [self.python, "-m", "edtsim.transports._ros2_node"]
        for cls in classes:
            cmd += ["--component-class", cls.name if _is_standard(cls) else f"{cls.__module__}:{cls.__qualname__}"]
        cmd += ["--namespace", self.namespace, "--prepare-until", repr(self.prepare_until_s)]
        return [*cmd, "--ros-args", "--params-file", str(params_path), "--log-level", self.node_log_level]

    def start(self) -> Ros2Graph:
        """Start the nodes, create the orchestrator node and wait for discovery."""
        try:
            import rclpy
            from rclpy.signals import SignalHandlerOptions
        except ImportError as exc:
            raise Ros2TransportError(
                f"the ROS 2 transport needs rclpy ({exc}); install the 'ros' extra: pip install -e '.[ros]'"
            ) from None

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.discovery_range
        os.environ.setdefault("RMW_IMPLEMENTATION", RMW_DEFAULT)
        try:
            self._lock.acquire()
            from rclpy.context import Context

            self.context = Context()
            rclpy.init(
                args=[], context=self.context, domain_id=self.domain_id, signal_handler_options=SignalHandlerOptions.NO
            )
            from rclpy.executors import SingleThreadedExecutor

            self.node = rclpy.create_node("orchestrator", namespace=self.namespace, context=self.context)
            self.inbox = rclpy.create_node(
                "_orchestrator_inbox", namespace=self.namespace, context=self.context, start_parameter_services=False
            )
            self._executor = SingleThreadedExecutor(context=self.context)
            self._executor.add_node(self.node)
            self._refuse_taken_namespace()
            info = {
                **self.run_info,
                "namespace": self.namespace,
                "domain_id": self.domain_id,
                "pid": os.getpid(),
                "components": list(self.classes),
                "external": list(self.external),
            }
            self.control = OrchestratorControl(self.node, self._executor, info, alive=self._check_processes)
            self.control.start()
            clock = protocol.clock_topic(self.namespace)
            self.clock_pub = self.node.create_publisher(message_class(CLOCK_TYPE), clock, clock_qos())
            for name, cls in self.classes.items():
                self.endpoints[name] = _Endpoint(self, name, cls, name in self.external)
            self._start_processes()
            self._wait_discovery()
            self._namespace_ours = True
            for ep in self.endpoints.values():
                if ep.external:
                    ep.declared = self._read_parameters(ep)
            self._activate()
            self.control.set(run_state="running")
        except BaseException:
            self.close(clean=False)
            raise
        return self

    def _start_processes(self) -> None:
        """One process per node we start (``NAME.log``), or one for all of them when composed (``nodes.log``)."""
        env = self._env()
        ours = [ep for ep in self.endpoints.values() if not ep.external]
        groups = ([ours] if ours else []) if self.composed else [[ep] for ep in ours]
        for group in groups:
            label = "nodes" if self.composed else group[0].name
            path = self.log_dir / f"{label}.params.yaml"
            texts = [params_file_text(f"{self.namespace}/{ep.name}", self.parameters.get(ep.name, {})) for ep in group]
            path.write_text("".join(texts))
            cmd = self._command([ep.cls for ep in group], path)
            process = NodeProcess(label, cmd, env, self.log_dir / f"{label}.log")
            for ep in group:
                ep.process = process
                if self.composed:  # rclpy's logger name of node NS/C: [ns.C]
                    ep.log_tag = f"[{self.namespace[1:].replace('/', '.')}.{ep.name}]"

    def _read_parameters(self, ep: _Endpoint, timeout_s: float = 5.0) -> dict[str, Any]:
        """The values an external node gives the component's declared parameters (its parameter services).

        ``{}`` when the node has no parameter services or does not answer within ``timeout_s``;
        parameters the node does not declare are left out.
        """
        from rcl_interfaces.srv import GetParameters, ListParameters
        from rclpy.parameter import parameter_value_to_python

        base = f"{self.namespace}/{ep.name}"
        listed = call_service(self.node, ListParameters, f"{base}/list_parameters", ListParameters.Request(), timeout_s)
        names = [n for n in ep.cls.parameters() if listed is not None and n in listed.result.names]
        if not names:
            return {}
        got = call_service(
            self.node, GetParameters, f"{base}/get_parameters", GetParameters.Request(names=names), timeout_s
        )
        if got is None or len(got.values) != len(names):
            return {}
        return {n: parameter_value_to_python(v) for n, v in zip(names, got.values)}

    def _activate(self) -> None:
        """Bring every managed node to ``active`` through its lifecycle services (a fresh configuration).

        One stage (get_state, configure, activate …) of all nodes at a time.
        """
        eps = self.endpoints
        states = lifecycle_states(
            {n: ep.lifecycle for n, ep in eps.items()},
            {n: (self.startup_timeout_s if ep.process is not None else 2.0) for n, ep in eps.items()},
        )
        plans = {}
        for name, ep in eps.items():
            ep.managed = states[name] is not None  # else (a plain external node): served from the first trigger
            if ep.managed:
                plans[name] = TO_ACTIVE.get(states[name], ())
        failed = transitions({n: eps[n].lifecycle for n in plans}, plans, self.startup_timeout_s)
        for name, label in failed.items():
            ep = eps[name]
            where = f"; log {ep.process.log_path}:\n{ep.process.log_tail()}" if ep.process is not None else ""
            raise Ros2TransportError(
                f"node {self.namespace}/{name}: lifecycle transition {label!r} (from {states[name]!r} towards "
                f"active) failed{where}"
            )

    def _release(self, eps: list[_Endpoint]) -> None:
        """End of the run for managed nodes: deactivate, clean up, and shut down the ones we started (all at once)."""
        timeout = self.terminate_timeout_s
        states = lifecycle_states({ep.name: ep.lifecycle for ep in eps}, {ep.name: timeout for ep in eps})
        plans = {
            ep.name: TO_UNCONFIGURED.get(states[ep.name] or "", ()) + (("shutdown",) if ep.process is not None else ())
            for ep in eps
            if states[ep.name] is not None
        }
        transitions({n: self.endpoints[n].lifecycle for n in plans}, plans, timeout)

    def _refuse_taken_namespace(self, grace_s: float | None = None) -> None:
        """Refuse a namespace another run's orchestrator holds: watched for ``grace_s`` before any
        process starts, and again all through the discovery of the nodes.

        Nodes already in the namespace are no reason: stand-alone nodes wait there for a run
        (``--external``); a second node of a component this run starts is refused later.
        """
        deadline = time.monotonic() + (DISCOVERY_GRACE_S if grace_s is None else grace_s)
        me = ("orchestrator", self.namespace)
        while True:
            if self.node.get_node_names_and_namespaces().count(me) > 1:  # ours is listed too
                raise Ros2TransportError(_taken_message(self.namespace, self.domain_id, ""))
            if time.monotonic() >= deadline:
                return
            time.sleep(0.05)

    def _wait_discovery(self) -> None:
        t0 = time.monotonic()
        announced = False
        while True:
            self._refuse_taken_namespace(grace_s=0.0)
            waiting = {}
            for name, ep in self.endpoints.items():
                if ep.process is not None and ep.process.poll() is not None:
                    raise Ros2TransportError(
                        f"node '{name}' (pid {ep.process.pid}) {ep.process.describe_exit()} during start-up; "
                        f"log {ep.process.log_path}:\n{ep.process.log_tail()}"
                    )
                miss = ep.missing_endpoints()
                if ep.process is not None and not ep.up and self._logs_ready:
                    # matched endpoints may be another run's nodes: ours must be up too, and the
                    # namespace check above goes on until then
                    ep.up = ep.process.logged(f"as {self.namespace}/{name} (pid {ep.process.pid})")
                    if not ep.up:
                        miss.append("'ready' line in its log")
                if miss:
                    waiting[name] = miss
            if not waiting:
                break
            elapsed = time.monotonic() - t0
            ours = [n for n in waiting if not self.endpoints[n].external]
            theirs = [n for n in waiting if self.endpoints[n].external]
            if (ours and elapsed > self.startup_timeout_s) or (theirs and elapsed > self.external_timeout_s):
                late = ours if ours and elapsed > self.startup_timeout_s else theirs
                detail = "; ".join(f"{n}: no {', no '.join(waiting[n])}" for n in late)
                kind = "external node(s)" if late is theirs else "node(s)"
                limit = self.external_timeout_s if late is theirs else self.startup_timeout_s
                raise Ros2TransportError(
                    f"{kind} {', '.join(late)} did not appear on ROS_DOMAIN_ID {self.domain_id} within {limit:g} s "
                    f"({detail}); see docs/ros2-protocol.md"
                )
            if theirs and not announced and not ours:
                print(
                    f"edtsim: waiting up to {self.external_timeout_s:g} s for external node(s) {', '.join(theirs)} "
                    f"on ROS_DOMAIN_ID {self.domain_id} (protocol: docs/ros2-protocol.md); the scenario's "
                    f"parameters of {', '.join(theirs)} are not applied to them",
                    file=sys.stderr,
                )
                announced = True
            time.sleep(0.02)
        dups = {n: ep.duplicated_endpoints() for n, ep in self.endpoints.items()}
        dups = {n: d for n, d in dups.items() if d}
        if dups:
            detail = "; ".join(f"{n}: {', '.join(d[:3])}" for n, d in dups.items())
            raise Ros2TransportError(
                f"more than one publisher on the topics of {', '.join(dups)} ({detail}): is a second node of the "
                f"same component running on ROS_DOMAIN_ID {self.domain_id}?"
            )

    # --- stepping -------------------------------------------------------------------------

    def publish_clock(self, t_ns: int) -> None:
        """At a macro step boundary (a new time to reach): pause point, then ``/clock`` ← ``t_ns``."""
        if t_ns != self._clock_t:
            if self.control is not None:
                self.control.checkpoint(self._boundaries, t_ns)
            self._boundaries += 1
            self.clock_pub.publish(cdr.serialize_clock(t_ns))
            self._clock_t = t_ns

    def _check_processes(self) -> None:
        """While paused: a node process we started that exited is a fault now."""
        for ep in self.endpoints.values():
            if ep.process is not None and ep.process.poll() is not None:
                self.faulted = True
                raise self._fault(
                    ep, self._clock_t or 0, self._boundaries, "died", f"process {ep.process.describe_exit()}"
                )

    def send(self, name: str, seq: int, phase: str, stamp_ns: int, inputs: Mapping[str, Any], t_ns: int) -> tuple:
        """Publish one INIT/STEP trigger of ``name`` (``t_ns`` → ``stamp_ns``); :meth:`collect` awaits its state."""
        ep = self.endpoints[name]
        if self.faulted:
            raise Ros2TransportError(f"the ROS 2 graph stopped after a fault; cannot step '{name}'")
        self.publish_clock(stamp_ns)
        t = time.perf_counter()
        data = protocol.encode_trigger(ep.inputs, phase, stamp_ns, inputs)
        wall_ns = time.time_ns()
        ep.step_pub.publish(data)
        self.stats["trigger_s"] += time.perf_counter() - t
        timeout = self.init_timeout_s if phase == protocol.PHASE_INIT else self.step_timeout_s
        return (ep, seq, stamp_ns, t_ns, timeout, wall_ns)

    def collect(self, pending: tuple, into: dict) -> None:
        """Wait for the state answering a trigger (its values written into ``into``)."""
        try:
            self._await(*pending, into)
        except NodeFault:
            self.faulted = True
            raise

    def exchange(self, name: str, seq: int, phase: str, stamp_ns: int, inputs: Mapping[str, Any], into: dict) -> None:
        """:meth:`send` then :meth:`collect` of an INIT (``t_ns`` = ``stamp_ns``)."""
        self.collect(self.send(name, seq, phase, stamp_ns, inputs, stamp_ns), into)

    def _fault(self, ep: _Endpoint, t_ns: int, seq: int, kind: str, reason: str) -> NodeFault:
        where = ""
        if ep.process is not None:
            tail = ep.process.log_tail()
            where = f" [pid {ep.process.pid}, log {ep.process.log_path}]" + (f"\n{tail}" if tail else "")
        ep.fault = kind
        return NodeFault(ep.name, t_ns, reason + where, seq=seq, kind=kind)

    def _await(self, ep: _Endpoint, seq: int, stamp: int, t_ns: int, timeout: float, wall_ns: int, into) -> None:
        # the timeout is a bound on silence: it counts from the trigger (a deferred collect,
        # Jacobi, does not extend it) and restarts at every heartbeat of this trigger
        deadline = time.monotonic() + timeout - (time.time_ns() - wall_ns) / NS_PER_S
        subs = [ep.state_sub, ep.err_sub, ep.heartbeat_sub]
        slice_ns = int(POLL_S * NS_PER_S)
        ws = ep.ws
        stats = self.stats
        # faults name t_ns, the start of the step, as the in-process StepError does
        while True:
            t = time.perf_counter()
            got = take(ep.state_sub, True)
            if got is not None:
                self._accept_state(ep, seq, stamp, t_ns, wall_ns, got, into)
                stats["state_s"] += time.perf_counter() - t
                return
            got = take(ep.err_sub)
            if got is not None:
                raise self._fault(ep, t_ns, seq, "failed", got[0].data)
            got = take(ep.heartbeat_sub, True)
            if got is not None:
                try:
                    beat, _ = protocol.decode_header(got[0])
                except protocol.ProtocolError:
                    beat = None
                if beat == stamp:
                    ep.last_heartbeat = time.monotonic()
                    deadline = ep.last_heartbeat + timeout
                continue
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise self._fault(ep, t_ns, seq, "hung", self._silence(ep, timeout))
            t = time.perf_counter()
            ready = ws.wait(subs, min(slice_ns, int(remaining * NS_PER_S) + 1))
            stats["wait_s"] += time.perf_counter() - t
            if not ready:
                self._check_alive(ep, t_ns, seq)

    def _accept_state(self, ep: _Endpoint, seq: int, stamp: int, t_ns: int, wall_ns: int, got, into: dict) -> None:
        data, info = got
        topic = ep.state_sub.topic_name
        gid = publisher_gid(info)
        if gid != ep.state_gid:
            if ep.state_gid is not None or seq != 0:
                raise self._fault(ep, t_ns, seq, "garbage", f"{topic}: {_second_publisher}")
            ep.state_gid = gid
        src = info.get("source_timestamp") or 0
        if self.check_source_time and 0 < src < wall_ns:
            raise self._fault(ep, t_ns, seq, "garbage", f"{topic}: a sample published before this step's trigger")
        try:
            got_stamp, values = ep.outputs.state.decode(data)
            if got_stamp != stamp:
                raise protocol.ProtocolError(
                    f"header.stamp {got_stamp} ns, expected {stamp} ns (the trigger's; stale or early sample)"
                )
            into.update(ep.outputs.decode(values))
        except (protocol.ProtocolError, GarbageError) as exc:
            raise self._fault(ep, t_ns, seq, "garbage", f"{topic}: {exc}") from None

    def _silence(self, ep: _Endpoint, timeout: float) -> str:
        beat = (
            "no heartbeat"
            if ep.last_heartbeat is None
            else (f"last heartbeat {time.monotonic() - ep.last_heartbeat:.1f} s ago")
        )
        text = f"no state, no error and no heartbeat for {timeout:g} s ({beat})"
        if ep.process is not None:
            last = ep.process.last_log_line(ep.log_tag)
            text += f"; the node's last log line: {last!r}" if last else "; the node logged nothing"
        return text

    def _check_alive(self, ep: _Endpoint, t_ns: int, seq: int) -> None:
        if ep.process is not None:
            if ep.process.poll() is not None:
                raise self._fault(ep, t_ns, seq, "died", f"process {ep.process.describe_exit()}")
        elif ep.state_sub.get_publisher_count() < 1:
            raise self._fault(ep, t_ns, seq, "died", f"external node left the graph ({ep.state_sub.topic_name})")

    # --- end ------------------------------------------------------------------------------

    def _begin_shutdown(self) -> None:
        if self._shutting_down or self.node is None:
            return
        self._shutting_down = True
        if not self._namespace_ours:
            return  # start-up did not get past discovery: our processes are ended by PID (close)
        managed = []
        for ep in self.endpoints.values():
            if ep.process is not None and ep.process.poll() is not None:
                continue
            if ep.managed and ep.fault is None:
                managed.append(ep)  # lifecycle: deactivate, cleanup (and shutdown: our processes exit)
                continue
            with contextlib.suppress(Exception):
                ep.step_pub.publish(protocol.encode_trigger(ep.inputs, protocol.PHASE_TERMINATE, self._clock_t or 0))
        with contextlib.suppress(Exception):
            self._release(managed)

    def end_component(self, name: str) -> None:
        """Terminate one node: TERMINATE (to all at the first call), then end our process by PID."""
        ep = self.endpoints.get(name)
        if ep is None or ep.terminated:
            return
        self._begin_shutdown()
        ep.terminated = True
        self._end_process(ep)
        if all(e.terminated for e in self.endpoints.values()):
            self.close()

    def _end_process(self, ep: _Endpoint) -> None:
        """End the process of ``ep`` if we started it: a voluntary exit is awaited only if it was told to."""
        if ep.process is not None:
            told = self._namespace_ours and ep.fault != "hung"  # else it was sent no TERMINATE
            ep.process.end(self.terminate_timeout_s, voluntary=told)

    def close(self, clean: bool | None = None) -> None:
        """End every process we started, destroy the orchestrator node, shut the context down."""
        if self._closed:
            return
        self._closed = True
        try:
            self._begin_shutdown()
        finally:
            for ep in self.endpoints.values():
                ep.terminated = True
                self._end_process(ep)
            if self.control is not None:
                with contextlib.suppress(Exception):
                    self.control.set(run_state="failed" if self.faulted else "finished")
                with contextlib.suppress(Exception):
                    self.control.stop()
            for node in (self.inbox, self.node):
                if node is not None:
                    with contextlib.suppress(Exception):
                        node.destroy_node()
            if self.context is not None and self.context.ok():
                import rclpy

                with contextlib.suppress(Exception):
                    rclpy.shutdown(context=self.context)
            _LIVE.discard(self)
            self._lock.release()
            ok = (not self.faulted) if clean is None else clean
            if self._own_log_dir and ok:
                shutil.rmtree(self.log_dir, ignore_errors=True)

    def pids(self) -> dict[str, int]:
        """PIDs of the node processes this graph started."""
        return {n: ep.process.pid for n, ep in self.endpoints.items() if ep.process is not None}


# --------------------------------------------------------------------------------------
# Handles
# --------------------------------------------------------------------------------------


class Ros2Handle:
    """:class:`~edtsim.transports.base.ComponentHandle` of one node of a :class:`Ros2Graph`."""

    def __init__(self, graph: Ros2Graph, name: str) -> None:
        self.graph = graph
        self.name = name
        self.cls = graph.classes[name]
        self._declared_inputs = self.cls.input_signals()
        self._inputs = {s: sig.start for s, sig in self._declared_inputs.items()}
        self._outputs = {s: sig.start for s, sig in self.cls.output_signals().items()}
        self._seq = 0
        self._t_ns = 0
        self._initialized = False
        self._pending: tuple | None = None

    @property
    def pid(self) -> int | None:
        """PID of the node process (None for an external node)."""
        ep = self.graph.endpoints[self.name]
        return ep.process.pid if ep.process is not None else None

    @property
    def external(self) -> bool:
        return self.graph.endpoints[self.name].external

    @property
    def declared(self) -> dict[str, Any]:
        """An external node's own values of the component's parameters ({} for ours)."""
        return dict(self.graph.endpoints[self.name].declared)

    @property
    def node_name(self) -> str:
        return f"{self.graph.namespace}/{self.name}"

    def set_inputs(self, values: Mapping[str, Any]) -> None:
        unknown = [k for k in values if k not in self._declared_inputs]
        if unknown:
            raise StepError(self.name, self._t_ns, f"bad input: {', '.join(unknown)} not an input of {self.name}")
        self._inputs.update(values)

    def initialize(self, t0_ns: int) -> None:
        self._finish()
        self._seq = 0
        self._t_ns = int(t0_ns)
        self.graph.exchange(self.name, 0, protocol.PHASE_INIT, int(t0_ns), self._inputs, self._outputs)
        self._initialized = True

    def step(self, t_ns: int, dt_ns: int) -> None:
        """Publish the trigger; the answer is awaited by the next call (normally :meth:`get_outputs`).

        So a master that triggers every handle before reading any (Jacobi) steps the nodes in
        parallel; the step timeout still counts from the trigger.
        """
        self._finish()
        if dt_ns <= 0:
            raise StepError(self.name, t_ns, f"step size must be > 0 ns, got {dt_ns}")
        if not self._initialized:
            raise StepError(self.name, t_ns, "step() before initialize()")
        self._seq += 1
        self._t_ns = int(t_ns)
        stamp = int(t_ns) + int(dt_ns)
        self._pending = self.graph.send(self.name, self._seq, protocol.PHASE_STEP, stamp, self._inputs, int(t_ns))

    def _finish(self) -> None:
        pending, self._pending = self._pending, None
        if pending is not None:
            self.graph.collect(pending, self._outputs)

    def get_outputs(self) -> dict[str, Any]:
        self._finish()
        return dict(self._outputs)

    def get_state(self) -> Any:
        raise Ros2TransportError(
            f"{self.name}: state save/restore is not part of the ROS 2 lockstep protocol (a node's hidden state stays "
            "in its process); use the inprocess or fmu transport for roll-back"
        )

    def set_state(self, state: Any) -> None:
        self.get_state()

    def terminate(self) -> None:
        self._pending = None
        self.graph.end_component(self.name)

    def __repr__(self) -> str:
        where = "external" if self.external else f"pid {self.pid}"
        return f"Ros2Handle({self.name}, {where})"


def make_handles(
    scenario: Scenario,
    classes: Mapping[str, type[Component]] | None = None,
    *,
    external: Iterable[str] | str = (),
    **options: Any,
) -> dict[str, Ros2Handle]:
    """One handle per scenario component, in the scenario's (dependency) order.

    ``options`` are those of :class:`Ros2Graph` (``domain_id``, ``step_timeout_s``,
    ``external_timeout_s``, ``log_dir``, …); ``classes`` replaces the five (tests).
    """
    classes = scenario_classes(scenario, classes)
    names = list(classes)
    unknown = sorted(set(options) - _GRAPH_OPTIONS)
    if unknown:
        raise Ros2TransportError(f"unknown ROS 2 transport option(s) {unknown}; known: {sorted(_GRAPH_OPTIONS)}")
    graph = Ros2Graph(
        {n: classes[n] for n in names},
        {n: scenario.params_of(n) for n in names},
        external=external,
        prepare_until_s=scenario.end_s,
        run_info={
            "scenario": scenario.name,
            "dt_s": scenario.dt_s,
            "n_steps": scenario.n_steps,
            "master": scenario.master,
        },
        **options,
    ).start()
    return {n: Ros2Handle(graph, n) for n in names}


_GRAPH_OPTIONS = frozenset(
    {
        "domain_id",
        "step_timeout_s",
        "init_timeout_s",
        "startup_timeout_s",
        "external_timeout_s",
        "terminate_timeout_s",
        "log_dir",
        "check_source_time",
        "node_log_level",
        "composed",
        "discovery_range",
        "python",
        "namespace",
    }
)
