"""SIGTERM, SIGHUP and SIGINT stop ``edtsim run`` cleanly on every transport.

What ``docker stop``, systemd, CI time-outs and a closed terminal send must not lose the run:
``edtsim run … --days 1`` is started as a subprocess (``python -m edtsim``), the signal is
sent to its PID only once it is stepping (the first chunk of the recording is on disk), and
then: the exit status is 128 + the signal number (143 SIGTERM, 129 SIGHUP), ``summary.json``
says "interrupted" and which signal, ``run.mcap`` is finalised (rosbags' ``AnyReader`` and
mcap's indexed reader accept it), nothing partial is left, and the ROS 2 node processes are
gone.  A second signal forces the stop; a signal during the ROS 2 start-up (before the
stepping loop) ends the command with the same clean-up and no run folder.  The in-process
unit tests pin the step-boundary semantics exactly.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from toys import Acc, Alg

from components.contract import NS_PER_S
from edtsim.orchestrator import Orchestrator
from edtsim.runtypes import INTERRUPTED, STOP, RunInterrupted
from edtsim.transports.inprocess import InProcessHandle

REPO = Path(__file__).resolve().parent.parent
#: the machine is shared: generous limits for start-up and for the stop
START_TIMEOUT_S = 300
STOP_TIMEOUT_S = 120


# --------------------------------------------------------------------------------------
# in-process: the step boundary, the forced stop, the signal outside the loop
# --------------------------------------------------------------------------------------


class SignallingHandle(InProcessHandle):
    """Sends itself ``count`` SIGTERMs inside step ``at`` (the signal lands mid-step)."""

    def __init__(self, component, at: int, count: int) -> None:
        super().__init__(component)
        self.at, self.count, self.k = at, count, 0
        self.step = self._step  # InProcessHandle binds the component's own step

    def _step(self, t_ns: int, dt_ns: int) -> None:
        if self.k == self.at:
            for _ in range(self.count):
                os.kill(os.getpid(), signal.SIGTERM)
        self.k += 1
        self.component.step(t_ns, dt_ns)


def _run(count: int):
    handles = {"acc": SignallingHandle(Acc(), at=2, count=count), "alg": InProcessHandle(Alg())}
    return Orchestrator(handles, dt_ns=NS_PER_S, n_steps=10).run()


def test_sigterm_stops_at_the_step_boundary():
    status = _run(count=1)
    assert status.status == INTERRUPTED and status.signal == "SIGTERM" and not status.forced
    assert status.steps_completed == 3  # the step the signal landed in is completed
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handlers are restored


def test_a_second_signal_forces_the_stop_inside_the_step():
    status = _run(count=2)
    assert status.status == INTERRUPTED and status.signal == "SIGTERM" and status.forced
    assert status.steps_completed == 2  # the step was cut short: the last delivered is before it


@pytest.fixture
def sighup_default():
    """SIGHUP at its default disposition for the test (this session may run under nohup)."""
    before = signal.signal(signal.SIGHUP, signal.SIG_DFL)
    yield
    signal.signal(signal.SIGHUP, before)


def test_outside_the_stepping_loop_a_signal_unwinds_at_once(sighup_default):
    cleaned = []
    with pytest.raises(RunInterrupted) as info, STOP.installed():
        try:
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(5)  # never reached: the handler raises
        finally:
            cleaned.append(True)
    assert info.value.signum == signal.SIGHUP and not info.value.forced and cleaned == [True]
    assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL


def test_a_start_up_signal_whose_exception_was_swallowed_still_stops_before_the_run():
    """A stop signal outside the run raises at once; when Python swallows that exception (it
    arrived in an at-fork hook or a ``__del__``: "Exception ignored in …"), the run's deferred
    section raises it on entry instead of starting the run."""
    with STOP.installed():
        try:
            STOP._handler(signal.SIGTERM, None)  # noqa: SLF001 - what the signal does
        except RunInterrupted:
            pass  # swallowed, as Python does for an exception raised in such a hook
        with pytest.raises(RunInterrupted) as info, STOP.deferred():
            pytest.fail("the deferred section must not start")
    assert info.value.signum == signal.SIGTERM
    with STOP.installed(), STOP.deferred():  # a fresh installation starts clean
        assert STOP.signum is None


def test_a_stop_signal_ignored_at_the_start_stays_ignored(sighup_default):
    """As under nohup: SIGHUP ignored before the run is neither handled nor restored to another handler."""
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    with STOP.installed():
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN  # the others are handled
        os.kill(os.getpid(), signal.SIGHUP)  # nothing happens
        time.sleep(0.05)
        assert STOP.signum is None
    assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN


# --------------------------------------------------------------------------------------
# the command line, as a supervisor sees it
# --------------------------------------------------------------------------------------


def _children_gone(pids, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    left = [p for p in pids if Path(f"/proc/{p}").exists() and _state(p) not in ("Z", "X")]
    while left and time.monotonic() < deadline:
        time.sleep(0.05)
        left = [p for p in left if Path(f"/proc/{p}").exists() and _state(p) not in ("Z", "X")]
    return left


def _state(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return None


def run_and_signal(out: Path, *options: str, sig=signal.SIGTERM, count=1, env=None, when="stepping"):
    """Start ``edtsim run baseline --days 1 --out OUT OPTIONS``, signal it; (rc, stderr, node pids)."""
    argv = [sys.executable, "-m", "edtsim", "run", "baseline", "--days", "1", "--out", str(out), *options]
    env = dict(os.environ if env is None else env, PYTHONUNBUFFERED="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    partial = out / ".partial" / "run.mcap"
    nodes: list[int] = []
    deadline = time.monotonic() + START_TIMEOUT_S
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if "--transport" in options and "ros2" in options:
                from conftest_ros import our_node_pids

                nodes = sorted(set(nodes) | set(our_node_pids(proc.pid)))
            if when == "stepping" and partial.exists() and partial.stat().st_size > 100_000:
                break
            if when == "start-up" and len(nodes) == 5 and not out.exists():
                break
            time.sleep(0.02)
        assert proc.poll() is None, f"the run ended before the signal: {proc.communicate()[1][-2000:]}"
        for _ in range(count):
            proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=STOP_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, stderr, nodes


def check_interrupted_run(out: Path, rc: int, stderr: str, sig: signal.Signals, transport: str) -> dict:
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    assert rc == 128 + sig, stderr[-3000:]
    assert "Traceback" not in stderr
    assert f"interrupted by {sig.name} at t =" in stderr
    assert sorted(os.listdir(out)) == ["run.mcap", "scenario.yaml", "summary.json"]  # nothing partial left
    run = json.loads((out / "summary.json").read_text())["run"]
    at = run["interrupted_at_s"]
    assert run["status"] == "interrupted" and run["signal"] == sig.name and run["transport"] == transport
    assert 0 < at < 86400 and run["steps_completed"] == at / 10
    with open(out / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    n, times = 0, []
    with AnyReader([out / "run.mcap"], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        for conn, t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
            times.append(t)
    # log times are UTC instants (start + t): the last sample is `at` after the first
    assert n == summary.statistics.message_count and max(times) - min(times) == at * NS_PER_S
    return run


def test_sigterm_in_process(tmp_path):
    out = tmp_path / "run"
    rc, stderr, _ = run_and_signal(out)
    check_interrupted_run(out, rc, stderr, signal.SIGTERM, "inprocess")


def test_sighup_in_process(tmp_path):
    out = tmp_path / "run"
    rc, stderr, _ = run_and_signal(out, sig=signal.SIGHUP)
    check_interrupted_run(out, rc, stderr, signal.SIGHUP, "inprocess")


def test_a_double_sigterm_still_leaves_a_valid_recording(tmp_path):
    out = tmp_path / "run"
    rc, stderr, _ = run_and_signal(out, count=2)
    check_interrupted_run(out, rc, stderr, signal.SIGTERM, "inprocess")


def test_sigterm_fmu(tmp_path, fmu_cache, fmu_dir):
    out = tmp_path / "run"
    env = dict(os.environ, EDTSIM_FMU_CACHE=str(fmu_cache))  # the session's FMUs (fmu_dir built them)
    rc, stderr, _ = run_and_signal(out, "--transport", "fmu", env=env)
    check_interrupted_run(out, rc, stderr, signal.SIGTERM, "fmu")


def _require_ros():
    from conftest_ros import check_ros_environment, require_rclpy

    require_rclpy()
    check_ros_environment()


def test_sigterm_ros2_ends_the_nodes(tmp_path):
    _require_ros()
    out = tmp_path / "run"
    rc, stderr, nodes = run_and_signal(out, "--transport", "ros2")
    check_interrupted_run(out, rc, stderr, signal.SIGTERM, "ros2")
    assert len(nodes) == 5 and _children_gone(nodes) == []


def test_sigterm_during_the_ros2_start_up_cleans_up_and_leaves_no_folder(tmp_path):
    _require_ros()
    out = tmp_path / "run"
    rc, stderr, nodes = run_and_signal(out, "--transport", "ros2", when="start-up")
    assert rc == 143, stderr[-3000:]
    assert "interrupted by SIGTERM" in stderr and "Traceback" not in stderr
    assert not out.exists()
    assert len(nodes) == 5 and _children_gone(nodes) == []


def test_a_signal_between_design_point_runs_ends_the_command_with_no_folder(tmp_path, monkeypatch, capsys):
    import edtsim.design_point as dpm
    from edtsim.cli import main as cli_main

    real = dpm.run_scenario
    runs = []

    def run_then_signal(*args, **kwargs):  # the signal arrives right after the first solving run
        result = real(*args, **kwargs)
        runs.append(result.status.status)
        if len(runs) == 1:
            os.kill(os.getpid(), signal.SIGTERM)
        return result

    monkeypatch.setattr(dpm, "run_scenario", run_then_signal)
    out = tmp_path / "run"
    argv = [
        "run",
        str(REPO / "scenarios" / "thesis" / "thruster-power-mean4N.yaml"),
        "--days",
        "0.02",
        "--quiet",
        "--out",
        str(out),
    ]
    assert cli_main(argv) == 143
    assert runs == ["completed"] and not out.exists()
    assert "interrupted by SIGTERM" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
