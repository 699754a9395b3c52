"""The master algorithm (edtsim/orchestrator.py) with test-local components (tests/toys.py).

Acc: x_{k+1} = x_k + gain·u_k + 1 (u held over the step); Alg: y = 2·v (algebraic).  With
acc.u ← alg.y and alg.v ← acc.x the sequences are, from x0 = 0:

* Gauss–Seidel, order (acc, alg): x_{k+1} = 3 x_k + 1, y_k = 2 x_k
  → x = 0, 1, 4, 13, 40, 121;  y = 0, 2, 8, 26, 80, 242
* Jacobi: x_{k+1} = x_k + y_k + 1, y_{k+1} = 2 x_k
  → x = 0, 1, 2, 5, 10, 21;  y = 0, 0, 2, 4, 10, 20
* Gauss–Seidel, order (alg, acc): y_{k+1} = 2 x_k, x_{k+1} = x_k + y_{k+1} + 1
  → x = 0, 1, 4, 13, 40;  y = 0, 0, 2, 8, 26
"""

from __future__ import annotations

import pytest
from toys import Acc, Alg, Faulty

from components.contract import NS_PER_S, Component, StepError, out
from edtsim.orchestrator import Orchestrator, connection_graph, step_times
from edtsim.runtypes import COMPLETED, FAILED, INTERRUPTED, CollectingObserver, ConfigurationError, Observer, RunError
from edtsim.transports.base import ComponentHandle
from edtsim.transports.inprocess import InProcessHandle
from edtsim.transports.registry import TransportError, available_transports, get_transport

S = NS_PER_S


def handles(*components: Component) -> dict[str, InProcessHandle]:
    return {c.name: InProcessHandle(c) for c in components}


def run(hs, n=5, dt=S, master="gauss-seidel", order=None, t0=0, observers=None):
    col = CollectingObserver()
    status = Orchestrator(
        hs, dt_ns=dt, n_steps=n, t0_ns=t0, master=master, order=order, observers=[col, *(observers or [])]
    ).run()
    return col, status


def test_gauss_seidel_sequence():
    col, status = run(handles(Acc(), Alg()))
    assert col.series("acc.x") == [0.0, 1.0, 4.0, 13.0, 40.0, 121.0]
    assert col.series("alg.y") == [0.0, 2.0, 8.0, 26.0, 80.0, 242.0]
    assert status.status == COMPLETED and status.steps_completed == 5 and status.t_end_ns == 5 * S


def test_jacobi_sequence():
    col, _ = run(handles(Acc(), Alg()), master="jacobi")
    assert col.series("acc.x") == [0.0, 1.0, 2.0, 5.0, 10.0, 21.0]
    assert col.series("alg.y") == [0.0, 0.0, 2.0, 4.0, 10.0, 20.0]


class _Remote:
    """A handle without the in-process fast paths (as a ROS 2 node's): logs its calls."""

    def __init__(self, component: Component, log: list) -> None:
        self.component, self.log = component, log
        self.name, self.cls = component.name, type(component)
        self.initialize, self.terminate = component.initialize, component.terminate

    def set_inputs(self, values):
        self.component.set_inputs(values)

    def step(self, t_ns, dt_ns):
        self.log.append(("step", self.name, t_ns))
        self.component.step(t_ns, dt_ns)

    def get_outputs(self):
        self.log.append(("read", self.name))
        return self.component.get_outputs()


def test_jacobi_steps_every_remote_handle_before_reading_any_and_in_process_handles_in_one_call():
    log: list = []
    hs = {"acc": _Remote(Acc(), log), "alg": InProcessHandle(Alg())}
    hs["alg"].step = lambda t_ns, dt_ns, step=hs["alg"].step: (log.append(("step", "alg", t_ns)), step(t_ns, dt_ns))
    col, _ = run(hs, n=5, master="jacobi")
    assert col.series("acc.x") == [0.0, 1.0, 2.0, 5.0, 10.0, 21.0]
    assert col.series("alg.y") == [0.0, 0.0, 2.0, 4.0, 10.0, 20.0]
    steps = [[("step", "acc", k * S), ("step", "alg", k * S), ("read", "acc")] for k in range(5)]
    assert log == [("read", "acc"), *(call for step in steps for call in step)]  # read: after every step


def test_gauss_seidel_in_the_other_order():
    col, _ = run(handles(Acc(), Alg()), n=4, order=("alg", "acc"))
    assert col.series("acc.x") == [0.0, 1.0, 4.0, 13.0, 40.0]
    assert col.series("alg.y") == [0.0, 0.0, 2.0, 8.0, 26.0]


def test_gain_and_initial_state_enter_exactly():
    # GS (acc, alg), x0 = 3, gain 0.5: x_{k+1} = x_k + 0.5·2x_k + 1 = 2 x_k + 1
    col, _ = run(handles(Acc(x0=3.0, gain=0.5), Alg()), n=3)
    assert col.series("acc.x") == [3.0, 7.0, 15.0, 31.0]


def test_initialisation_in_dependency_order_uses_declared_starts():
    # acc first: alg is not initialised yet, so acc sees alg.y's declared start (5.0)
    col, _ = run(handles(Acc(x0=3.0), Alg()), n=0)
    (k, t, v) = col.samples[0]
    assert (k, t) == (0, 0)
    assert v["acc.u_init"] == 5.0 and v["alg.y"] == 6.0
    # alg first: it sees acc.x's declared start (0.0), then acc sees y(t0) = 0
    col, _ = run(handles(Acc(x0=3.0), Alg()), n=0, order=("alg", "acc"))
    assert col.samples[0][2]["alg.y"] == 0.0 and col.samples[0][2]["acc.u_init"] == 0.0


def test_samples_include_t0_and_every_step_and_values_are_fresh_dicts():
    col, _ = run(handles(Acc(), Alg()), n=3, dt=7 * S, t0=11)
    assert [(k, t) for k, t, _ in col.samples] == [(0, 11), (1, 11 + 7 * S), (2, 11 + 14 * S), (3, 11 + 21 * S)]
    assert len({id(v) for _, _, v in col.samples}) == 4
    assert set(col.samples[0][2]) == {"acc.x", "acc.u_init", "acc.t_first", "alg.y"}


def test_components_are_stepped_on_the_integer_clock():
    acc = Acc(gain=0.0)
    dt = 333_333_333  # 1/3 s, not representable as a float sum
    run(handles(acc, Alg()), n=1000, dt=dt, t0=5)
    assert acc.steps == [(5 + k * dt, dt) for k in range(1000)]
    assert acc.outputs["x"] == 1000.0
    assert step_times(5, dt, 3) == [5, 5 + dt, 5 + 2 * dt, 5 + 3 * dt]


class _Tick(Component):
    name = "tick"
    SIGNALS = (out("t", "s", "time", start=0),)


class _TickHandle:
    """A bare handle (not a Component): the master must accept any ComponentHandle."""

    name = "tick"
    cls = _Tick

    def __init__(self) -> None:
        self.out = {"t": 0}
        self.terminated = 0

    def set_inputs(self, values):
        pass

    def initialize(self, t0_ns):
        self.out = {"t": t0_ns}

    def step(self, t_ns, dt_ns):
        self.out = {"t": t_ns + dt_ns}

    def get_outputs(self):
        return self.out

    def get_state(self):
        return dict(self.out)

    def set_state(self, state):
        self.out = dict(state)

    def terminate(self):
        self.terminated += 1


class _ClockCheck(Observer):
    def __init__(self, t0, dt):
        self.t0, self.dt, self.bad, self.last = t0, dt, 0, None

    def on_step(self, k, t_ns, values):
        if t_ns != self.t0 + k * self.dt or values["tick.t"] != t_ns:
            self.bad += 1
        self.last = (k, t_ns)


def test_integer_clock_is_exact_over_a_million_steps():
    t0, dt, n = 7, 100_000_000, 1_000_000  # 0.1 s: a float sum would drift by ~1e-6 s
    check = _ClockCheck(t0, dt)
    h = _TickHandle()
    assert isinstance(h, ComponentHandle)
    status = Orchestrator({"tick": h}, dt_ns=dt, n_steps=n, t0_ns=t0, observers=[check]).run()
    assert check.bad == 0
    assert check.last == (n, t0 + n * dt) == (n, 100_000_000_000_007)
    assert status.t_end_ns == 100_000_000_000_007
    assert sum([0.1] * n) != 100_000.0  # what accumulating floats would have done
    assert h.terminated == 1


# --- failures -------------------------------------------------------------------------------


class _Recorder(Observer):
    name = "probe"

    def __init__(self):
        self.started = self.ended = 0
        self.ks = []
        self.status = None

    def on_start(self, meta):
        self.started += 1

    def on_step(self, k, t_ns, values):
        self.ks.append(k)

    def on_end(self, status):
        self.ended += 1
        self.status = status


@pytest.mark.parametrize(
    ("how", "message"),
    [("step_error", "operating point not found"), ("zero", "ZeroDivisionError"), ("nan", "non-finite outputs: z")],
)
def test_a_failing_component_stops_the_run_cleanly(how, message):
    probe = _Recorder()
    faulty = Faulty(fail_at_step=3, how=how)
    hs = handles(Acc(), Alg(), faulty)
    terminated = []
    for h in hs.values():
        h.component.terminate = lambda name=h.name: terminated.append(name)
    with pytest.raises(RunError) as info:
        Orchestrator(hs, dt_ns=10 * S, n_steps=10, observers=[probe]).run()
    err = info.value
    assert err.component == "faulty" and err.t_ns == 30 * S and err.step == 3
    assert message in err.message and "t = 30.000 s" in str(err)
    assert probe.ks == [0, 1, 2, 3] and probe.ended == 1
    assert probe.status.status == FAILED and probe.status.steps_completed == 3 and probe.status.t_end_ns == 30 * S
    assert probe.status.error is err
    assert sorted(terminated) == ["acc", "alg", "faulty"]


class _Explodes(_TickHandle):
    def step(self, t_ns, dt_ns):
        if t_ns >= 2 * S:
            raise KeyError("socket closed")
        super().step(t_ns, dt_ns)


def test_any_exception_from_a_handle_becomes_a_run_error():
    probe = _Recorder()
    with pytest.raises(RunError) as info:
        Orchestrator({"tick": _Explodes()}, dt_ns=S, n_steps=5, observers=[probe]).run()
    assert info.value.component == "tick" and info.value.t_ns == 2 * S
    assert "KeyError" in info.value.message and probe.status.steps_completed == 2


def test_a_step_error_at_initialisation_is_reported_at_t0():
    class BadInit(_TickHandle):
        def initialize(self, t0_ns):
            raise StepError("tick", t0_ns, "no field model")

    probe = _Recorder()
    with pytest.raises(RunError, match="no field model") as info:
        Orchestrator({"tick": BadInit()}, dt_ns=S, n_steps=5, t0_ns=3, observers=[probe]).run()
    assert info.value.t_ns == 3 and probe.ks == [] and probe.ended == 1


def test_a_failing_observer_stops_the_run_and_the_others_are_finalised():
    class Broken(Observer):
        name = "broken"

        def on_step(self, k, t_ns, values):
            if k == 2:
                raise OSError("disk full")

    probe = _Recorder()
    with pytest.raises(RunError) as info:
        Orchestrator(handles(Acc(), Alg()), dt_ns=S, n_steps=5, observers=[Broken(), probe]).run()
    assert info.value.component == "observer:broken" and "disk full" in info.value.message
    assert probe.ended == 1 and probe.ks == [0, 1]


def test_ctrl_c_finalises_observers_and_reports_the_time_reached():
    class Interrupt(_TickHandle):
        def step(self, t_ns, dt_ns):
            if t_ns == 4 * S:
                raise KeyboardInterrupt
            super().step(t_ns, dt_ns)

    probe = _Recorder()
    status = Orchestrator({"tick": Interrupt()}, dt_ns=S, n_steps=10, observers=[probe]).run()
    assert status.status == INTERRUPTED and status.interrupted
    assert status.steps_completed == 4 and status.t_end_ns == 4 * S and status.t_end_s == 4.0
    assert probe.status is status and probe.ks == [0, 1, 2, 3, 4]


def test_timings_are_reported_per_component_and_observer():
    _, status = run(handles(Acc(), Alg()), n=20)
    assert {"acc", "alg", "observer:collector", "total"} <= set(status.timings_s)
    assert all(v >= 0.0 for v in status.timings_s.values())
    assert status.timings_s["total"] >= status.timings_s["acc"]


# --- connections and configuration ------------------------------------------------------------


def test_connection_graph_from_declared_sources_and_overrides():
    conns = connection_graph({"acc": Acc, "alg": Alg})
    assert {(c.target, c.source) for c in conns} == {("acc.u", "alg.y"), ("alg.v", "acc.x")}
    conns = connection_graph({"acc": Acc, "alg": Alg}, {"alg.v": "acc.u_init"})
    assert ("alg.v", "acc.u_init") in {(c.target, c.source) for c in conns}


def test_connection_problems_are_listed_together():
    with pytest.raises(ConfigurationError) as info:
        connection_graph({"acc": Acc, "faulty": Faulty}, {"faulty.x": "acc.nope", "acc.zz": "faulty.z"})
    text = str(info.value)
    assert "acc.u ← alg.y: no component 'alg'" in text
    assert "'acc' has no output 'nope'" in text
    assert "override acc.zz" in text


def test_rerouted_input_changes_the_result():
    # alg.v ← acc.u_init (the constant 5.0 seen at init) instead of acc.x: y = 10 from t0 on
    col = CollectingObserver()
    Orchestrator(handles(Acc(), Alg()), dt_ns=S, n_steps=2, connections={"alg.v": "acc.u_init"}, observers=[col]).run()
    assert col.series("alg.y") == [10.0, 10.0, 10.0]
    assert col.series("acc.x") == [0.0, 11.0, 22.0]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt_ns": 0, "n_steps": 1},
        {"dt_ns": 1.5, "n_steps": 1},
        {"dt_ns": 1, "n_steps": -1},
        {"dt_ns": 1, "n_steps": 1, "master": "newton"},
        {"dt_ns": 1, "n_steps": 1, "order": ("acc",)},
    ],
)
def test_bad_configuration(kwargs):
    with pytest.raises(ConfigurationError):
        Orchestrator(handles(Acc(), Alg()), **kwargs)


def test_transport_registry():
    names = available_transports()
    assert names[0] == "inprocess"
    from edtsim.transports import inprocess

    assert get_transport("inprocess") is inprocess.make_handles
    with pytest.raises(TransportError, match="unknown transport 'carrier-pigeon'"):
        get_transport("carrier-pigeon")
    assert "base" not in names and "registry" not in names
    assert "ros2_control" not in names and "_ros2_node" not in names  # parts of the ROS 2 transport


def test_inprocess_handle_follows_the_protocol_and_terminates_once():
    acc = Acc()
    h = InProcessHandle(acc)
    assert isinstance(h, ComponentHandle) and h.cls is Acc and h.name == "acc"
    calls = []
    acc.terminate = lambda: calls.append(1)
    h.terminate()
    h.terminate()
    assert calls == [1]
    state = h.get_state()
    h.set_inputs({"u": 2.0})
    h.initialize(0)
    h.step(0, S)
    assert h.get_outputs()["x"] == 3.0
    h.set_state(state)
    assert h.get_outputs()["x"] == 0.0
