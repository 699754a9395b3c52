"""The contract's in-process fast paths (components/contract.py) and the master's wiring over them.

Values are validated at the component's boundary (``set_inputs``) and trusted between
in-process components, except the inputs that declare a range or choices; a non-finite output
is still found after every step and named.
"""

from __future__ import annotations

import math

import pytest
from toys import Acc, Alg, Faulty

from components.contract import NS_PER_S, Component, Kind, StepError, inp, out
from edtsim.orchestrator import Orchestrator
from edtsim.runtypes import CollectingObserver, Observer, RunError
from edtsim.transports.inprocess import InProcessHandle

S = NS_PER_S


class Source(Component):
    """Outputs what its parameters-free schedule says: ``values[k]`` after step k."""

    name = "src"
    SIGNALS = (
        out("density", "m-3", "a density", start=1.0),
        out("mode", "", "an integer", start=1, kind=Kind.INTEGER),
        out("v_eci", "m/s", "a vector", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
    )
    schedule: list[dict] = []

    def _setup(self) -> None:
        self.k = 0

    def _initialize(self, t_ns: int) -> None:
        pass

    def _step(self, t_ns: int, dt_ns: int) -> None:
        if self.k < len(self.schedule):
            self.outputs.update(self.schedule[self.k])
        self.k += 1


class Sink(Component):
    """Copies its inputs; ``n_e`` declares a range, ``mode`` choices, ``level`` is a real fed by an integer."""

    name = "sink"
    SIGNALS = (
        inp("n_e", "m-3", "a density", source="src.density", start=1.0, min=0.0),
        inp("mode", "", "a mode", source="src.mode", start=1, kind=Kind.INTEGER, choices=(0, 1, 2)),
        inp("level", "1", "a real input fed by an integer output", source="src.mode", start=0.0),
        inp("v", "m/s", "a vector", source="src.v_eci", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("seen", "m-3", "n_e as received", start=0.0),
    )

    def _initialize(self, t_ns: int) -> None:
        self.outputs["seen"] = self.inputs["n_e"]

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self.outputs["seen"] = self.inputs["n_e"]


def _run(schedule, n=3, observers=()):
    Source.schedule = schedule
    src, sink = Source(), Sink()
    hs = {"src": InProcessHandle(src), "sink": InProcessHandle(sink)}
    col = CollectingObserver()
    status = Orchestrator(hs, dt_ns=S, n_steps=n, observers=[col, *observers]).run()
    return col, status, sink


def test_the_setter_hands_values_over_as_they_are_and_refuses_unknown_names():
    sink = Sink()
    setter = sink.input_setter(("n_e", "v"))
    vec = (1.0, 2.0, 3.0)
    setter([5.0, vec])
    assert sink.inputs["n_e"] == 5.0 and sink.inputs["v"] is vec
    with pytest.raises(StepError, match="bad input: nope = None: not an input of sink"):
        sink.input_setter(("n_e", "nope"))


@pytest.mark.parametrize(("names", "values"), [(("n_e",), [-1.0]), (("mode", "n_e"), [7, -2.0]), (("mode",), [5])])
def test_a_declared_range_or_choice_is_still_checked_with_set_inputs_error(names, values):
    with pytest.raises(StepError) as expected:
        Sink().set_inputs(dict(zip(names, values)))
    with pytest.raises(StepError) as got:
        Sink().input_setter(names)(values)
    assert str(got.value) == str(expected.value) and "bad input" in str(got.value)


def test_an_out_of_range_value_between_components_stops_the_run_naming_the_consumer():
    with pytest.raises(RunError) as info:
        _run([{"density": 2.0}, {"density": -3.0}])
    err = info.value
    assert err.component == "sink" and err.step == 1
    assert "bad input: n_e = -3.0: must be in [0.0, inf] m-3" in err.message


@pytest.mark.parametrize(
    ("bad", "named"),
    [
        ({"density": math.inf}, "density"),
        ({"v_eci": (0.0, math.nan, 1.0)}, "v_eci"),
        ({"density": math.nan, "v_eci": (math.inf, -math.inf, 0.0)}, "density, v_eci"),
    ],
)
def test_a_non_finite_output_is_named_after_the_step(bad, named):
    with pytest.raises(RunError) as info:
        _run([{}, bad])
    assert info.value.component == "src" and info.value.step == 1
    assert info.value.message == f"non-finite outputs: {named}"


def test_huge_finite_outputs_whose_sum_overflows_are_not_a_failure():
    col, status, _ = _run([{"density": 1.7e308, "v_eci": (1.7e308, 1.7e308, -1.0)}], n=2)
    assert status.ok and col.series("src.density")[-1] == 1.7e308


def test_an_integer_output_feeding_a_real_input_arrives_as_a_float():
    _, status, sink = _run([{"mode": 2}], n=1)
    assert status.ok and sink.inputs["level"] == 2.0 and type(sink.inputs["level"]) is float
    assert type(sink.inputs["mode"]) is int


def test_the_output_getter_follows_the_declared_order_and_a_restored_state():
    acc = Acc()
    get = acc.output_getter()
    state = acc.get_state()
    acc.set_inputs({"u": 2.0})
    acc.initialize(0)
    acc.step(0, S)
    assert get() == (3.0, 2.0, 0.0) == tuple(acc.get_outputs()[k] for k in Acc.output_signals())
    acc.set_state(state)
    assert get() == (0.0, 0.0, -1.0)


def test_rows_and_dicts_carry_the_same_samples():
    class Rows(Observer):
        name = "rows"

        def on_start(self, meta):
            self.keys, self.samples = meta.output_keys, []

        def on_row(self, k, t_ns, row):
            self.samples.append((k, t_ns, dict(zip(self.keys, row))))

    class StepOverride(Rows):  # a subclass that overrides on_step gets on_step, not the inherited on_row
        name = "override"

        def on_step(self, k, t_ns, values):
            self.samples.append((k, t_ns, values))

    rows, override = Rows(), StepOverride()
    col = CollectingObserver()
    Orchestrator(
        {"acc": InProcessHandle(Acc()), "alg": InProcessHandle(Alg())},
        dt_ns=S,
        n_steps=4,
        master="jacobi",
        observers=[rows, col, override],
    ).run()
    assert rows.samples == col.samples == override.samples
    assert len(col.samples) == 5 and all(isinstance(v, dict) for _, _, v in col.samples)
    assert col.samples[1][2] is not col.samples[2][2]  # a fresh dict per sample


# --- the stepper: input setter, step and output getter in one prepared call -------------------


def test_the_stepper_does_what_the_three_calls_do_and_follows_a_restored_state():
    three, one = Acc(gain=0.5), Acc(gain=0.5)
    for acc in (three, one):
        acc.initialize(0)
    set_u, get = three.input_setter(("u",)), three.output_getter()
    advance = one.stepper(("u",), 2 * S)
    state = one.get_state()
    for k, u in enumerate((1.0, -3.0, 0.25)):
        set_u([u])
        three.step(k * 2 * S, 2 * S)
        assert advance((u,), k * 2 * S) == get()
        assert one.inputs == three.inputs and one.time_ns == three.time_ns == (k + 1) * 2 * S
        assert one.steps == three.steps
    one.set_state(state)  # new dicts: the stepper must read and write those
    assert advance((1.0,), 0) == (1.5, 0.0, 0.0) and one.inputs["u"] == 1.0


@pytest.mark.parametrize(("names", "values"), [(("n_e",), [-1.0]), (("mode", "n_e"), [7, -2.0]), (("mode",), [5])])
def test_the_stepper_refuses_a_value_outside_its_range_with_set_inputs_error(names, values):
    with pytest.raises(StepError) as expected:
        Sink().set_inputs(dict(zip(names, values)))
    sink = Sink()
    with pytest.raises(StepError) as got:
        sink.stepper(names, S)(values, 0)
    assert str(got.value) == str(expected.value) and sink.outputs["seen"] == 0.0  # not stepped
    with pytest.raises(StepError, match="bad input: nope = None: not an input of sink"):
        sink.stepper(("nope",), S)


@pytest.mark.parametrize(
    ("how", "reason"),
    [("zero", "ZeroDivisionError: float division by zero"), ("nan", "non-finite outputs: z"), ("step_error", "test")],
)
def test_the_stepper_names_the_component_and_the_time_of_a_failure(how, reason):
    faulty = Faulty(fail_at_step=1, how=how)
    advance = faulty.stepper(("x",), S)
    assert advance((2.0,), 0) == (2.0,) and faulty.time_ns == S
    with pytest.raises(StepError) as info:
        advance((3.0,), S)
    err = info.value
    assert err.component == "faulty" and err.t_ns == S and reason in err.reason
    assert str(err).startswith("component 'faulty' failed at t = 1.000 s: ")
    assert faulty.time_ns == S  # the failed step did not advance the clock


def test_the_stepper_refuses_a_step_size_that_is_not_positive():
    with pytest.raises(StepError, match="step size must be > 0 ns, got 0"):
        Acc().stepper(("u",), 0)


def test_a_step_redefined_by_a_class_or_a_handle_is_kept_by_the_stepper():
    calls = []

    class Counted(Acc):
        def step(self, t_ns, dt_ns):
            calls.append(("class", t_ns))
            super().step(t_ns, dt_ns)

    class Wrapping(InProcessHandle):
        def __init__(self, component):
            super().__init__(component)
            self.step = self._counted

        def _counted(self, t_ns, dt_ns):
            calls.append(("handle", t_ns))
            self.component.step(t_ns, dt_ns)

    assert Counted().stepper(("u",), S)((1.0,), 0) == (2.0, 0.0, 0.0)
    assert Wrapping(Acc()).stepper(("u",), S)((1.0,), S) == (2.0, 0.0, 1.0)
    plain = InProcessHandle(Acc())
    assert plain.stepper(("u",), S)((1.0,), 0) == (2.0, 0.0, 0.0)
    assert calls == [("class", 0), ("handle", S)]


class Mixed(Component):
    """Vectors first, between scalars and last: every layout of the finite check's runs."""

    name = "mixed"
    SIGNALS = (
        out("a_eci", "m", "a vector", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("p", "1", "a scalar", start=0.0),
        out("flag", "", "a boolean", start=False, kind=Kind.BOOLEAN),
        out("b_eci", "m", "a vector", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("c_eci", "m", "a vector", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("q", "1", "a scalar", start=0.0),
        out("d_eci", "m", "a vector", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
    )
    bad: dict = {}

    def _initialize(self, t_ns: int) -> None:
        pass

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self.outputs.update(self.bad)


@pytest.mark.parametrize(
    ("name", "value"),
    [(n, v) for n in ("a_eci", "b_eci", "c_eci", "d_eci") for v in ((0.0, 0.0, math.nan), (math.inf, 1.0, 2.0))]
    + [(n, v) for n in ("p", "q") for v in (math.nan, -math.inf)],
)
def test_a_non_finite_value_anywhere_among_scalars_and_vectors_is_found(name, value):
    Mixed.bad = {}
    mixed = Mixed()
    advance = mixed.stepper((), S)
    assert advance((), 0) == tuple(s.start for s in Mixed.SIGNALS)
    Mixed.bad = {name: value}
    for check in (lambda: advance((), S), lambda: mixed.step(S, S)):
        with pytest.raises(StepError, match=f"non-finite outputs: {name}$"):
            check()
