"""The ROS 2 transport: real node processes over DDS on loopback, stepped in lockstep.

* the graph reproduces the in-process run on every channel of run.mcap and in summary.json
  (Gauss–Seidel, via ``run_scenario``) and sample by sample (Jacobi), to 1e-9 relative — in
  practice bit for bit;
* the graph's topics and types are those of the topic map (and of run.mcap);
* faults: a node killed with SIGKILL, a hung node (SIGSTOP), a node reporting a StepError,
  garbage (NaN, wrong frame_id, wrong stamp, wrong acknowledgement) and missing external
  nodes stop the run with the node's name, the step and the reason, within the stated
  bound, leave no process of ours behind, and keep the MCAP readable.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from compare import REL, compare_json
from conftest_ros import (
    FAKE_SIG_NODE,
    alive,
    check_ros_environment,
    end_process,
    our_node_pids,
    require_rclpy,
    start_script,
    wait_gone,
)

require_rclpy()

from toys import toy_classes  # noqa: E402

from components.models import daygrid  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.orchestrator import Orchestrator  # noqa: E402
from edtsim.replay import Recording  # noqa: E402
from edtsim.runner import run_scenario  # noqa: E402
from edtsim.runtypes import CollectingObserver, Observer, RunError  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario, scenario_from_dict  # noqa: E402
from edtsim.transports import inprocess, ros2  # noqa: E402
from edtsim.transports.registry import available_transports  # noqa: E402
from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, topic_map  # noqa: E402
from ros2_nodes import protocol  # noqa: E402

pytestmark = pytest.mark.ros

SHORT = ["duration_s=3000"]  # 300 steps of 10 s


@pytest.fixture(autouse=True)
def _ros_environment():
    check_ros_environment()
    yield
    left = wait_gone(our_node_pids())
    assert not left, f"node processes left behind: {left}"


def compare_recordings(path_a, path_b) -> tuple[int, list[str]]:
    """(messages compared, problems) over every channel of two run.mcap files."""
    a, b = Recording(path_a), Recording(path_b)
    problems = []
    if set(a.topics) != set(b.topics):
        return 0, [f"topics differ: {sorted(set(a.topics) ^ set(b.topics))}"]
    sa, sb = a.series(), b.series()
    n = 0
    for topic in sorted(sa):
        x, y = sa[topic], sb[topic]
        if x.msg_type != y.msg_type or not np.array_equal(x.t_ns, y.t_ns):
            problems.append(f"{topic}: type or time axis differs")
            continue
        vx, vy = np.asarray(x.values, dtype=float), np.asarray(y.values, dtype=float)
        bad = ~((vx == vy) | (np.abs(vx - vy) <= REL * np.maximum(np.abs(vx), np.abs(vy))))
        if bad.any():
            problems.append(f"{topic}: {int(bad.sum())} samples differ, first {vx[bad][0]!r} != {vy[bad][0]!r}")
        n += len(x.t_ns)
    return n, problems


def test_ros2_is_a_registered_transport():
    assert "ros2" in available_transports()


def test_gauss_seidel_graph_matches_inprocess_on_every_channel_and_the_summary(tmp_path):
    scenario = load_scenario(find_scenario("short"), overrides=SHORT)
    assert scenario.master == "gauss-seidel" and scenario.n_steps == 300
    run_scenario(scenario, tmp_path / "inproc")
    result = run_scenario(scenario, tmp_path / "ros2", transport="ros2")
    assert result.status.ok and result.status.steps_completed == 300
    n, problems = compare_recordings(tmp_path / "inproc" / "run.mcap", tmp_path / "ros2" / "run.mcap")
    assert problems == []
    n_topics = len(topic_map()) + 2  # every output, /clock and /edt/sim_time
    assert n == n_topics * 301
    sa = json.loads((tmp_path / "inproc" / "summary.json").read_text())
    sb = json.loads((tmp_path / "ros2" / "summary.json").read_text())
    assert sa["run"]["transport"] == "inprocess" and sb["run"]["transport"] == "ros2"
    assert compare_json(sa, sb) == []


def test_jacobi_graph_matches_inprocess_and_publishes_the_topic_map():
    scenario = load_scenario(find_scenario("short"), overrides=["duration_s=1000", "master=jacobi"])

    def run(handles):
        col = CollectingObserver()
        Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master="jacobi", observers=[col]).run()
        return col.samples

    expected = run(inprocess.make_handles(scenario))
    handles = ros2.make_handles(scenario)
    graph = next(iter(handles.values())).graph
    try:
        assert sorted(graph.pids()) == sorted(component_classes())
        # what the graph carries: every topic of the map with its type, /clock, the protocol topics
        want = {s.topic: s.msg_type for s in topic_map()} | {CLOCK_TOPIC: CLOCK_TYPE}
        for name in component_classes():
            want |= protocol.protocol_topics(name)
            want[f"/edt/{name}/transition_event"] = "lifecycle_msgs/msg/TransitionEvent"  # lifecycle nodes
        want_nodes = {f"/edt/{n}" for n in component_classes()} | {"/edt/orchestrator"}
        deadline = time.monotonic() + 10
        while True:
            types = graph.node.get_topic_names_and_types()
            seen = {t: ty for t, ty in types if t.startswith(("/edt/", "/clock"))}
            nodes = set(graph.node.get_fully_qualified_node_names())
            if (set(seen) >= set(want) and nodes >= want_nodes) or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        assert {t: seen.get(t) for t in want} == {t: [ty] for t, ty in want.items()}
        assert set(seen) == set(want), sorted(set(seen) - set(want))
        assert want_nodes <= nodes
    except BaseException:
        graph.close()
        raise
    got = run(handles)
    assert len(got) == len(expected) == 101
    for (ka, ta, va), (kb, tb, vb) in zip(expected, got):
        assert (ka, ta) == (kb, tb)
        assert set(va) == set(vb)
        assert [k for k in va if va[k] != vb[k]] == []  # bit for bit


class _At(Observer):
    """Runs ``action`` once, right after sample ``k`` was delivered."""

    def __init__(self, k, action):
        self.k, self.action, self.when = k, action, None

    def on_step(self, k, t_ns, values):
        if k == self.k:
            self.when = time.monotonic()
            self.action()


def test_a_node_killed_mid_run_stops_the_run_cleanly_and_the_mcap_stays_readable(tmp_path, monkeypatch):
    scenario = load_scenario(find_scenario("short"), overrides=["duration_s=1000"])
    pids: dict[str, int] = {}
    keep = {}

    real = ros2.make_handles

    def make(sc, **opts):
        handles = real(sc, **opts)
        pids.update({n: h.pid for n, h in handles.items()})
        keep["log_dir"] = next(iter(handles.values())).graph.log_dir
        return handles

    killer = _At(40, lambda: os.kill(pids["tether"], signal.SIGKILL))
    monkeypatch.setattr(ros2, "make_handles", make)  # the registry looks make_handles up on the module
    with pytest.raises(RunError) as err:
        run_scenario(scenario, tmp_path / "run", transport="ros2", observers=[killer])
    e = err.value
    detected = e.__cause__.detected_monotonic - killer.when
    assert e.component == "tether" and e.step == 40 and e.t_ns == 400 * 10**9
    assert "node died during step 40" in str(e) and "SIGKILL" in str(e)
    assert detected < 0.5  # the process poll runs every 50 ms
    assert keep["log_dir"].is_dir()  # kept for the post-mortem, named in the message
    assert str(keep["log_dir"]) in str(e)
    assert wait_gone(pids.values()) == []
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["run"]["status"] == "failed" and summary["run"]["error"]["component"] == "tether"
    rec = Recording(tmp_path / "run" / "run.mcap")
    series = rec.series()
    assert {len(s.t_ns) for s in series.values()} == {41}  # t0 and the 40 complete steps
    assert series["/edt/orbit/altitude"].t_ns[-1] == 400 * 10**9
    assert rec.run_status()["status"] == "failed"


def test_a_composed_graph_matches_inprocess_and_a_kill_of_its_process_stops_the_run(tmp_path):
    """composed=True: one process serves the five lifecycle nodes; the same numbers; killing it is a fault."""
    scenario = load_scenario(find_scenario("short"), overrides=["duration_s=1000"])
    run_scenario(scenario, tmp_path / "inproc")
    result = run_scenario(scenario, tmp_path / "ros2", transport="ros2", transport_options={"composed": True})
    assert result.status.ok and result.status.steps_completed == 100
    n, problems = compare_recordings(tmp_path / "inproc" / "run.mcap", tmp_path / "ros2" / "run.mcap")
    assert problems == [] and n == (len(topic_map()) + 2) * 101

    handles = ros2.make_handles(scenario, composed=True)
    graph = next(iter(handles.values())).graph
    pids = set(graph.pids().values())
    assert len(pids) == 1 and sorted(graph.pids()) == sorted(component_classes())
    assert all(ep.managed for ep in graph.endpoints.values())  # each node of the process is a lifecycle node
    (pid,) = pids
    killer = _At(40, lambda: os.kill(pid, signal.SIGKILL))
    with pytest.raises(RunError) as err:
        Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, observers=[killer]).run()
    e = err.value
    assert e.component == "orbit" and e.step == 40  # the first node awaited after the kill
    assert "node died during step 40" in str(e) and "SIGKILL" in str(e)
    assert e.__cause__.detected_monotonic - killer.when < 0.5
    assert wait_gone([pid]) == []


def test_a_hung_composed_process_names_the_awaited_node_and_its_own_last_log_line():
    classes = toy_classes("acc", "alg")
    handles = ros2.make_handles(
        _toy_scenario("acc", "alg"), classes, step_timeout_s=1.0, terminate_timeout_s=0.5, composed=True
    )
    pid = handles["alg"].pid
    assert handles["acc"].pid == pid
    stopper = _At(5, lambda: os.kill(pid, signal.SIGSTOP))
    with pytest.raises(RunError) as err:
        Orchestrator(handles, dt_ns=10**10, n_steps=20, observers=[stopper]).run()
    assert err.value.component == "acc" and err.value.step == 5
    assert "node hung during step 5" in str(err.value)
    last = str(err.value.__cause__).split("the node's last log line: ", 1)[1].split("' [pid", 1)[0].strip("'")
    assert "[edt.acc]" in last  # the shared log holds both nodes' lines; the message quotes acc's own
    assert last in (next(iter(handles.values())).graph.log_dir / "nodes.log").read_text()
    assert wait_gone([pid]) == []


def _toy_scenario(*names, **sections):
    return scenario_from_dict({"name": "toy", "duration_s": 200, "dt_s": 10, **sections}, classes=toy_classes(*names))


def test_a_hung_node_is_detected_within_the_step_timeout():
    classes = toy_classes("acc", "alg")
    handles = ros2.make_handles(_toy_scenario("acc", "alg"), classes, step_timeout_s=1.0, terminate_timeout_s=0.5)
    pid = handles["alg"].pid
    stopper = _At(5, lambda: os.kill(pid, signal.SIGSTOP))
    orch = Orchestrator(handles, dt_ns=10**10, n_steps=20, observers=[stopper])
    with pytest.raises(RunError) as err:
        orch.run()
    detected = err.value.__cause__.detected_monotonic - stopper.when
    assert err.value.component == "alg" and err.value.step == 5
    assert "node hung during step 5" in str(err.value) and "no heartbeat for 1 s" in str(err.value)
    fault = err.value.__cause__
    last = str(fault).split("the node's last log line: ", 1)[1].split("' [pid", 1)[0].strip("'")
    assert "[edt.alg]" in last
    log = next(iter(handles.values())).graph.log_dir / "alg.log"
    assert last in log.read_text()  # the node's log file holds the line the message quotes
    assert 1.0 <= detected < 1.5  # the step timeout, then the next 50 ms poll
    assert wait_gone([pid]) == []


def test_a_step_error_inside_a_node_is_reported_with_its_reason():
    scenario = _toy_scenario("acc", "alg", "faulty", faulty={"fail_at_step": 3})
    handles = ros2.make_handles(scenario, toy_classes("acc", "alg", "faulty"))
    with pytest.raises(RunError) as err:
        Orchestrator(handles, dt_ns=10**10, n_steps=10).run()
    assert err.value.component == "faulty" and err.value.step == 3
    assert "node failed during step 3" in str(err.value)
    assert "operating point not found (test)" in str(err.value)


@pytest.mark.parametrize(
    ("fault", "kind", "text"),
    [
        ("nan", "garbage", "/edt/sig/state: non-finite value of r"),
        ("frame", "garbage", "/edt/sig/state: header.frame_id 'sog', expected 'sig'"),
        ("stamp", "garbage", "/edt/sig/state: header.stamp 30000000001 ns, expected 30000000000 ns"),
        ("names", "garbage", "/edt/sig/state: name ['w_body.z'"),
        ("silent", "hung", "no state, no error and no heartbeat for 1 s (no heartbeat)"),
        ("error", "failed", "fake failure at trigger 3"),
    ],
)
def test_garbage_from_an_external_node_is_detected(tmp_path, fault, kind, text):
    script = tmp_path / "fake_sig.py"
    script.write_text(FAKE_SIG_NODE)
    fake = start_script(script, fault, "3", log=tmp_path / "fake.log")
    try:
        handles = ros2.make_handles(
            _toy_scenario("sig"), toy_classes("sig"), external=["sig"], external_timeout_s=30, step_timeout_s=1.0
        )
        assert handles["sig"].pid is None and handles["sig"].external
        col = CollectingObserver()
        with pytest.raises(RunError) as err:
            Orchestrator(handles, dt_ns=10**10, n_steps=10, observers=[col]).run()
        assert err.value.component == "sig" and err.value.step == 2  # trigger seq 3 = step 2
        assert f"node {kind} during step 2" in str(err.value)
        assert text in str(err.value), str(err.value)
        assert [k for k, _, _ in col.samples] == [0, 1, 2]  # the steps before the fault were complete
        assert col.samples[2][2]["sig.r"] == 3.0  # the fake's value of seq 2
    finally:
        end_process(fake)


def test_a_missing_external_node_times_out_with_a_clear_message():
    t0 = time.monotonic()
    with pytest.raises(ros2.Ros2TransportError) as err:
        ros2.make_handles(_toy_scenario("sig"), toy_classes("sig"), external="sig", external_timeout_s=1.0)
    assert time.monotonic() - t0 < 5
    msg = str(err.value)
    assert "external node(s) sig did not appear" in msg and f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}" in msg
    assert "/edt/sig/step" in msg


def test_invalid_parameters_stop_the_start_with_the_nodes_own_validation():
    graph = ros2.Ros2Graph(toy_classes("acc"), {"acc": {"gain": 100.0, "x0": 0.0}})
    with pytest.raises(ros2.Ros2TransportError) as err:
        graph.start()
    msg = str(err.value)
    assert "node 'acc'" in msg and "exited with code 2" in msg
    assert "acc.gain = 100.0: must be in [-10.0, 10.0]" in msg


def test_options_are_validated_before_anything_starts():
    with pytest.raises(ros2.Ros2TransportError) as err:
        ros2.make_handles(
            _toy_scenario("acc", "alg"), toy_classes("acc", "alg"), external=["nope"], step_timeout_s=0, composed="yes"
        )
    assert "--external 'nope'" in str(err.value) and "step_timeout_s = 0" in str(err.value)
    assert "composed = 'yes': must be true or false" in str(err.value)
    with pytest.raises(ros2.Ros2TransportError, match="unknown ROS 2 transport option"):
        ros2.make_handles(_toy_scenario("acc", "alg"), toy_classes("acc", "alg"), step_timout_s=1.0)


ORCHESTRATOR = """
import sys
from edtsim.scenario import find_scenario, load_scenario
from edtsim.orchestrator import Orchestrator
sc = load_scenario(find_scenario("short"), overrides=["duration_s=100000"])
orch = Orchestrator.from_scenario(sc, transport="ros2")
print(" ".join(str(h.pid) for h in orch.handles.values()), flush=True)
orch.run()
"""


def test_the_nodes_die_with_a_killed_orchestrator(tmp_path):
    script = tmp_path / "orchestrator.py"
    script.write_text(ORCHESTRATOR)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 5 and all(alive(p) for p in pids)
        time.sleep(0.5)  # stepping
    finally:
        proc.kill()  # SIGKILL: no clean-up code of the orchestrator runs
        proc.wait(timeout=10)
    assert wait_gone(pids, timeout_s=5.0) == []  # PR_SET_PDEATHSIG → SIGTERM → the nodes exit


def _client_node():
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("hil_engineer", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    return ctx, node, ex


def _call(node, ex, srv, name, request, timeout=30.0):
    client = node.create_client(srv, name)
    assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
    future = client.call_async(request)
    ex.spin_until_future_complete(future, timeout_sec=timeout)
    assert future.done(), f"no answer from {name} within {timeout} s"
    return future.result()


def _until(cond, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, "condition not reached in time"
        time.sleep(0.02)


def test_the_orchestrator_node_has_parameters_and_pause_step_resume_services():
    import threading

    import rclpy
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.parameter import Parameter, parameter_value_to_python
    from std_srvs.srv import Trigger

    handles = ros2.make_handles(_toy_scenario("acc", "alg"), toy_classes("acc", "alg"))
    col = CollectingObserver()
    orch = Orchestrator(handles, dt_ns=10**10, n_steps=20, observers=[col])
    ctx, node, ex = _client_node()
    base = "/edt/orchestrator"

    def params(*names):
        got = _call(node, ex, GetParameters, f"{base}/get_parameters", GetParameters.Request(names=list(names)))
        return [parameter_value_to_python(v) for v in got.values]

    def trigger(name):
        return _call(node, ex, Trigger, f"{base}/{name}", Trigger.Request())

    errors = []
    runner = threading.Thread(target=lambda: errors.append(_run_catching(orch)))
    try:
        assert params("scenario", "dt_s", "n_steps", "components", "external", "pid", "namespace") == [
            "toy",
            10.0,
            20,
            ["acc", "alg"],
            [],
            os.getpid(),
            "/edt",
        ]
        assert params("run_state") == ["running"]
        refused = _call(
            node,
            ex,
            SetParameters,
            f"{base}/set_parameters",
            SetParameters.Request(parameters=[Parameter("dt_s", value=1.0).to_parameter_msg()]),
        )
        assert not refused.results[0].successful and "read-only" in refused.results[0].reason
        assert not trigger("resume").success and not trigger("step_once").success  # nothing to do yet
        assert trigger("pause").success
        runner.start()
        _until(lambda: params("run_state") == ["paused"])
        assert col.samples == []  # paused before the initialisation
        assert trigger("step_once").success
        _until(lambda: len(col.samples) == 1 and params("run_state") == ["paused"])
        time.sleep(0.5)
        assert len(col.samples) == 1  # held: the world stands still
        assert trigger("step_once").success
        _until(lambda: len(col.samples) == 2 and params("run_state") == ["paused"])
        assert params("step", "sim_time_s") == [2, 20.0]  # paused before macro step 2 (to t = 20 s)
        assert trigger("resume").success
        runner.join(timeout=120)
        assert not runner.is_alive() and errors == [None]
        assert len(col.samples) == 21
    finally:
        if runner.is_alive():
            trigger("resume")
            runner.join(timeout=60)
        ex.shutdown(timeout_sec=0)
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def _run_catching(orch):
    try:
        orch.run()
    except Exception as exc:  # noqa: BLE001 — reported by the test
        return exc
    return None


def test_the_namespace_lock_is_one_run_per_domain_and_namespace(tmp_path):
    a = ros2.NamespaceLock("/edt", 7, folder=tmp_path)
    a.acquire()
    taken = rf"namespace /edt is taken on ROS_DOMAIN_ID 7.*pid {os.getpid()}"
    with pytest.raises(ros2.Ros2TransportError, match=taken):
        ros2.NamespaceLock("/edt", 7, folder=tmp_path).acquire()
    others = [ros2.NamespaceLock("/edt", 8, folder=tmp_path), ros2.NamespaceLock("/edt2", 7, folder=tmp_path)]
    for lock in others:  # another domain, another namespace
        lock.acquire()
        lock.release()
    a.release()
    b = ros2.NamespaceLock("/edt", 7, folder=tmp_path)
    b.acquire()  # free again once the holder released it
    b.release()


def test_a_taken_namespace_is_refused_at_once_naming_the_other_orchestrator():
    """Refused by the machine's namespace lock before any node or process is made, however slow
    DDS discovery is (on a loaded machine it outlasted the grace, the second run started nodes and
    its TERMINATE reached the first run's nodes, which share the topics)."""
    scenario = _toy_scenario("acc", "alg")
    first = ros2.make_handles(scenario, toy_classes("acc", "alg"), namespace="/taken")
    try:
        before = set(our_node_pids())
        t0 = time.monotonic()
        with pytest.raises(ros2.Ros2TransportError) as err:
            ros2.make_handles(scenario, toy_classes("acc", "alg"), namespace="taken")
        # at once: no process was started for the second run, the first run's all live on (the
        # bound only catches a hang)
        assert set(our_node_pids()) == before and time.monotonic() - t0 < 60
        msg = str(err.value)
        assert "namespace /taken is taken" in msg and f"orchestrator /taken/orchestrator (pid {os.getpid()})" in msg
        assert "--namespace" in msg
        # the first run is untouched
        Orchestrator(first, dt_ns=10**10, n_steps=20).run()
    finally:
        for h in first.values():
            h.terminate()


def test_two_runs_started_together_on_one_domain_in_two_namespaces_both_equal_inprocess(tmp_path):
    edtsim = [sys.executable, "-m", "edtsim", "run", "short", "--set", "duration_s=1500", "--quiet"]
    subprocess.run([*edtsim, "--out", str(tmp_path / "inproc")], check=True, timeout=600)
    runs = {
        ns: subprocess.Popen(
            [*edtsim, "--transport", "ros2", "--namespace", ns, "--out", str(tmp_path / ns)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        for ns in ("run_a", "run_b")
    }
    for ns, proc in runs.items():
        out, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, f"{ns}: {out[-3000:]}"
    for ns in runs:
        n, problems = compare_recordings(tmp_path / "inproc" / "run.mcap", tmp_path / ns / "run.mcap")
        assert problems == [] and n == (len(topic_map()) + 2) * 151, ns
        assert json.loads((tmp_path / ns / "summary.json").read_text())["run"]["status"] == "completed"


def _equal_over_ros(tmp_path, monkeypatch, overrides, steps):
    # the in-process run reuses the grid nodes that earlier runs of this session left in the
    # process-wide and disk caches; the ROS 2 node processes build every node afresh (new
    # processes, an empty disk cache): bit-identical, a node's value does not depend on the call
    # that built it (docs/environment.md, "Nodes on demand")
    scenario = load_scenario(find_scenario("baseline"), overrides=overrides)
    assert scenario.n_steps == steps
    run_scenario(scenario, tmp_path / "inproc")
    assert daygrid.grid_cache_sizes()  # the in-process grids went through the shared cache
    monkeypatch.setenv("EDTSIM_GRID_CACHE", str(tmp_path / "grids"))
    result = run_scenario(scenario, tmp_path / "ros2", transport="ros2")
    assert result.status.ok and result.status.steps_completed == steps
    n, problems = compare_recordings(tmp_path / "inproc" / "run.mcap", tmp_path / "ros2" / "run.mcap")
    assert problems == [] and n == (len(topic_map()) + 2) * (steps + 1)


def test_a_run_across_utc_midnight_completes_and_equals_inprocess(tmp_path, monkeypatch):
    """The environment's day grid of 16 April is built at INIT (prepare), not in the step crossing midnight."""
    _equal_over_ros(tmp_path, monkeypatch, ["start=1980-04-15T23:58:00Z", "duration_days=0.005"], 44)


@pytest.mark.slow
def test_a_three_day_run_from_23h_ut_completes_and_equals_inprocess(tmp_path, monkeypatch):
    _equal_over_ros(tmp_path, monkeypatch, ["start=1980-04-15T23:00:00Z", "duration_days=3", "dt_s=60"], 4320)


def test_nodes_are_lifecycle_nodes_and_one_process_serves_run_after_run(tmp_path):
    """A stand-alone generated node: configured and activated by each run, cleaned up after it, shut down on request."""
    import rclpy

    from edtsim.transports.ros2_control import change_state, lifecycle_state

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]))
    log = open(tmp_path / "sig.log", "wb")  # noqa: SIM115
    node_proc = subprocess.Popen(
        [sys.executable, "-m", "ros2_nodes.node", "--component-class", "toys:Signals"],
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
    )
    ctx, node, ex = _client_node()
    ex.shutdown(timeout_sec=0)
    spinner = _spin_in_thread(node, ctx)
    try:
        assert lifecycle_state(node, "/edt/sig", 30.0) == "unconfigured"
        scenario = _toy_scenario("sig")
        expected = _collect(inprocess.make_handles(scenario, toy_classes("sig")))
        for _ in range(2):  # the same process, re-configured by each run
            handles = ros2.make_handles(scenario, toy_classes("sig"), external=["sig"], external_timeout_s=60)
            assert handles["sig"].graph.endpoints["sig"].managed
            got = _collect(handles)
            assert got == expected  # bit for bit, from a fresh configuration each time
            assert node_proc.poll() is None
            assert lifecycle_state(node, "/edt/sig", 10.0) == "unconfigured"  # cleaned up after the run
        for label, state in (("configure", "inactive"), ("activate", "active"), ("deactivate", "inactive")):
            assert change_state(node, "/edt/sig", label, 10.0)
            assert lifecycle_state(node, "/edt/sig", 10.0) == state
        assert change_state(node, "/edt/sig", "shutdown", 10.0)
        assert node_proc.wait(timeout=10) == 0  # shutdown ends the process
    finally:
        spinner.stop()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        end_process(node_proc)
        log.close()


def _collect(handles):
    col = CollectingObserver()
    Orchestrator(handles, dt_ns=10**10, n_steps=20, observers=[col]).run()
    return col.samples


class _spin_in_thread:
    """Spin one node in a thread (the client side of service calls made with ros2_control.call_service)."""

    def __init__(self, node, ctx):
        import threading

        from rclpy.executors import SingleThreadedExecutor

        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        with contextlib.suppress(Exception):
            self.ex.spin()

    def stop(self):
        self.ex.shutdown(timeout_sec=1)
        self.thread.join(timeout=5)


def _doc_reader() -> str:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "ros2-protocol.md").read_text()
    block = doc.split("<!-- reader:begin -->", 1)[1].split("<!-- reader:end -->", 1)[0]
    return block.split("```python\n", 1)[1].rsplit("```", 1)[0]


def test_a_plain_rclpy_reader_written_from_the_doc_decodes_every_trigger_state_and_signal_topic(tmp_path):
    code = _doc_reader()
    assert "edtsim" not in code.replace("an edtsim ROS 2 run", "") and "ros2_nodes" not in code
    script = tmp_path / "reader.py"
    script.write_text(code)
    out = open(tmp_path / "reader.jsonl", "w")  # noqa: SIM115
    reader = subprocess.Popen([sys.executable, str(script), "/edt", "300"], stdout=out, stderr=subprocess.STDOUT)
    try:
        time.sleep(2.0)  # the reader is up and watching the graph before the nodes appear
        # 3000 steps: at ~3000× real time the run lasts seconds, long enough for the reader (it looks
        # for new topics every 0.2 s) to subscribe to every signal topic while the run steps
        scenario = load_scenario(find_scenario("short"), overrides=["duration_s=30000"])
        run_scenario(scenario, tmp_path / "run", transport="ros2")
        time.sleep(1.0)
    finally:
        end_process(reader)
        out.close()
    lines = [json.loads(x) for x in (tmp_path / "reader.jsonl").read_text().splitlines() if x.startswith("{")]
    rec = Recording(tmp_path / "run" / "run.mcap").series()
    classes = component_classes()
    by_topic: dict[str, list] = {}
    for x in lines:
        by_topic.setdefault(x["topic"], []).append(x)

    def recorded(component, slot, t_ns):
        name, _, axis = slot.partition(".")
        s = rec[f"/edt/{component}/{name}"]
        v = s.values[list(s.t_ns).index(t_ns)]
        return float(v["xyz".index(axis)] if axis else v)

    for name, cls in classes.items():
        states = [x for x in by_topic.get(f"/edt/{name}/state", []) if x["frame_id"] == name]
        triggers = [x for x in by_topic.get(f"/edt/{name}/step", []) if x["frame_id"] == "step"]
        assert states and triggers, f"{name}: no state or trigger decoded"
        assert states[0]["names"] == protocol.OutputLayout(cls).names
        assert triggers[0]["names"] == protocol.InputLayout(cls).names
        for x in states[:: max(1, len(states) // 20)]:  # the values the orchestrator recorded, bit for bit
            assert x["values"] == [recorded(name, n, x["stamp_ns"]) for n in x["names"]], (name, x["stamp_ns"])
    # a trigger's inputs are the master's: the environment gets the orbit's outputs of the same step
    env = [x for x in by_topic["/edt/environment/step"] if x["frame_id"] == "step"][5]
    got = dict(zip(env["names"], env["values"]))
    assert got["altitude"] == recorded("orbit", "altitude", env["stamp_ns"])
    # every signal topic (typed) is decoded too, with recorded values
    for spec in topic_map():
        samples = by_topic.get(spec.topic)
        assert samples, f"{spec.topic}: nothing decoded"
        series = rec[spec.topic]
        for x in samples[-3:]:
            if "stamp_ns" in x:  # Vector3Stamped
                assert x["frame_id"] == spec.signal.frame
                assert x["value"] == list(series.values[list(series.t_ns).index(x["stamp_ns"])])
            else:
                assert x["value"] in series.values.tolist(), spec.topic


def test_a_busy_node_sends_heartbeats_and_is_not_taken_for_hung(tmp_path):
    """A step of 6 s under a 1 s step timeout: the timeout counts silence, the heartbeats say "busy"."""
    scenario = _toy_scenario("acc", "alg", "slow", slow={"slow_at_step": 2, "seconds": 6.0})
    handles = ros2.make_handles(
        scenario, toy_classes("acc", "alg", "slow"), step_timeout_s=1.0, log_dir=tmp_path / "logs"
    )
    graph = handles["slow"].graph
    col = CollectingObserver()
    Orchestrator(handles, dt_ns=10**10, n_steps=5, observers=[col]).run()
    assert len(col.samples) == 6
    assert graph.endpoints["slow"].last_heartbeat is not None
    assert graph.endpoints["acc"].last_heartbeat is None  # quick steps send none
    log = (tmp_path / "logs" / "slow.log").read_text()
    assert "step to t = 30 s: still working after" in log
