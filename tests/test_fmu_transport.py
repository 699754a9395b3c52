"""``--transport fmu``: the five FMUs under the same master algorithm give the in-process numbers.

Every channel of the MCAP and every number of summary.json of an FMU run is compared with the
in-process run of the same scenario (tolerance 1e-9 relative; the values cross FMI as
doubles, so they are in fact identical).  Failures inside an FMU stop the run cleanly.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from compare import close, compare_json

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from components.contract import NS_PER_S, StepError  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.cli import EXIT_OK  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.orchestrator import Orchestrator  # noqa: E402
from edtsim.runner import run_scenario  # noqa: E402
from edtsim.runtypes import CollectingObserver, RunError  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.transports import inprocess  # noqa: E402
from edtsim.transports.fmu import FmuError, FmuHandle, make_handles  # noqa: E402
from edtsim.transports.registry import available_transports  # noqa: E402
from edtwire.topics import CLOCK_TYPE, TYPE_VECTOR3_STAMPED  # noqa: E402

pytestmark = pytest.mark.fmu

CLASSES = component_classes()
#: a perigee of 60 km: the environment leaves its atmosphere model (70 km floor) at t = 2040 s
REENTRY = [
    "duration_s=5400",
    "dt_s=60",
    "orbit.initial_true_anomaly=3.141592653589793",
    "orbit.initial_eccentricity=0.0183",
]


def without_floor(scenario):
    """The same orbit without the re-entry floor, so that the atmosphere below its 70 km floor
    fails the run mid-way: a fault on purpose.  Validation refuses such a scenario (it cannot
    run to its end), so the floor is removed from the validated scenario behind its back."""
    params = tuple(
        (name, tuple((k, 0.0 if (name, k) == ("orbit", "reentry_altitude") else v) for k, v in items))
        for name, items in scenario.params
    )
    return dataclasses.replace(scenario, params=params)


def _decoded(schema_name: str, msg):
    if schema_name == CLOCK_TYPE:
        return msg.clock.sec * NS_PER_S + msg.clock.nanosec
    if schema_name == TYPE_VECTOR3_STAMPED:
        return (msg.vector.x, msg.vector.y, msg.vector.z)
    if hasattr(msg, "data"):
        return msg.data
    return _fold(msg)  # the scene messages (NavSatFix, TFMessage, MarkerArray): every field


def _fold(msg):
    """A decoded message as nested tuples of its fields (floats exact)."""
    if isinstance(msg, (list, tuple)):
        return tuple(_fold(m) for m in msg)
    if isinstance(msg, (int, float, str, bool, bytes)) or msg is None:
        return msg
    return tuple((f, _fold(getattr(msg, f))) for f in sorted(vars(msg)) if not f.startswith("_"))


def read_channels(path: Path) -> dict[tuple[str, int], object]:
    """(topic, log time) → decoded value of every message (CRCs checked)."""
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            key = (channel.topic, message.log_time)
            assert key not in out
            out[key] = _decoded(schema.name, decoded)
    return out


def test_fmu_is_a_registered_transport():
    assert "fmu" in available_transports()


def test_cli_fmu_run_matches_inprocess_on_every_channel_and_the_summary(tmp_path, fmu_cache, monkeypatch):
    monkeypatch.setenv("EDTSIM_FMU_CACHE", str(fmu_cache))
    args = ["run", "baseline", "--set", "duration_s=300", "--quiet"]
    assert cli_main([*args, "--out", str(tmp_path / "inproc")]) == EXIT_OK
    assert cli_main([*args, "--transport", "fmu", "--out", str(tmp_path / "fmu")]) == EXIT_OK
    a = read_channels(tmp_path / "inproc" / "run.mcap")
    b = read_channels(tmp_path / "fmu" / "run.mcap")
    assert set(a) == set(b)
    topics = {topic for topic, _ in a}
    outputs = {f"/edt/{name}/{s}" for name, c in CLASSES.items() for s in c.output_signals()}
    assert outputs | {"/clock"} <= topics  # every output, /clock (and the scene channels)
    assert all(sum(1 for topic, _ in a if topic == t) == 31 for t in outputs)  # t0 and 30 steps
    bad = [key for key in a if not close(a[key], b[key])]
    assert not bad, bad[:10]
    sa = json.loads((tmp_path / "inproc" / "summary.json").read_text())
    sb = json.loads((tmp_path / "fmu" / "summary.json").read_text())
    assert sa["run"]["transport"] == "inprocess" and sb["run"]["transport"] == "fmu"
    assert compare_json(sa, sb) == []


def test_jacobi_fmu_run_matches_inprocess(fmu_dir):
    scenario = load_scenario(find_scenario("baseline"), overrides=["duration_s=200", "master=jacobi"])

    def run(handles):
        col = CollectingObserver()
        Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master="jacobi", observers=[col]).run()
        return col.samples

    a = run(inprocess.make_handles(scenario))
    b = run(make_handles(scenario, fmu_dir=fmu_dir))
    assert len(a) == len(b) == 21
    for (ka, ta, va), (kb, tb, vb) in zip(a, b):
        assert (ka, ta) == (kb, tb)
        assert set(va) == set(vb)
        assert all(close(va[k], vb[k]) for k in va), [k for k in va if not close(va[k], vb[k])]


def test_failure_inside_an_fmu_stops_the_run_cleanly(tmp_path, fmu_dir):
    """Same component, time and message as in-process; the MCAP written so far is readable."""
    scenario = without_floor(load_scenario(find_scenario("baseline"), overrides=REENTRY))
    with pytest.raises(RunError) as want:
        run_scenario(scenario, tmp_path / "inproc")
    with pytest.raises(RunError) as got:
        run_scenario(scenario, tmp_path / "fmu", transport="fmu", transport_options={"fmu_dir": fmu_dir})
    e, w = got.value, want.value
    assert (e.component, e.t_ns, e.step) == (w.component, w.t_ns, w.step) == ("environment", 2040 * NS_PER_S, 34)
    assert e.message.startswith(w.message) and "fmi2DoStep returned fmi2Fatal" in e.message
    assert isinstance(e.__cause__, FmuError) and e.__cause__.function == "fmi2DoStep"
    channels = read_channels(tmp_path / "fmu" / "run.mcap")
    reference = read_channels(tmp_path / "inproc" / "run.mcap")
    times = [t for _, t in channels]  # UTC log times: start + t
    assert max(times) - min(times) == 2040 * NS_PER_S  # every sample up to the last completed step
    assert set(channels) == set(reference)
    assert all(close(channels[k], reference[k]) for k in reference)
    summary = json.loads((tmp_path / "fmu" / "summary.json").read_text())
    assert summary["run"]["status"] == "failed"
    assert summary["run"]["error"]["component"] == "environment" and summary["run"]["error"]["t_s"] == 2040.0


def test_reentry_ends_an_fmu_run_as_an_event_at_the_same_step(tmp_path, fmu_dir):
    scenario = load_scenario(find_scenario("baseline"), overrides=[*REENTRY, "record=false"])
    a = run_scenario(scenario, None).status
    b = run_scenario(scenario, None, transport="fmu", transport_options={"fmu_dir": fmu_dir}).status
    assert a.status == b.status == "reentered" and a.event == b.event == "orbit.reentered"
    assert (a.steps_completed, a.t_end_ns, a.event_t_ns) == (b.steps_completed, b.t_end_ns, b.event_t_ns)
    # the failed run's last sample (the atmosphere failed in the step from 2040 s), now an event at 2100 s
    assert (a.t_end_ns, a.event_t_ns) == (2040 * NS_PER_S, 2100 * NS_PER_S)


def test_bad_input_is_reported_with_component_and_time(fmu_dir):
    scenario = load_scenario(find_scenario("baseline"))
    h = FmuHandle("tether", CLASSES["tether"], fmu_dir / "Tether.fmu", scenario.params_of("tether"))
    try:
        from edtsim.commands.fmu import initial_inputs

        h.set_inputs(initial_inputs(scenario, CLASSES)[0]["tether"])
        h.initialize(0)
        h.step(0, 10 * NS_PER_S)
        h.set_inputs({"rho_atm": float("nan")})  # buffered by the slave, given to the component at doStep
        with pytest.raises(StepError) as info:
            h.step(10 * NS_PER_S, 10 * NS_PER_S)
        err = info.value
        assert err.component == "tether" and err.t_ns == 10 * NS_PER_S
        assert "bad input" in err.reason and "rho_atm" in err.reason
        assert "fmi2DoStep returned fmi2Fatal" in err.reason
        with pytest.raises(StepError, match="has failed"):
            h.step(10 * NS_PER_S, 10 * NS_PER_S)
    finally:
        h.terminate()
        h.terminate()  # safe twice


def test_stale_fmu_is_rejected_before_running(tmp_path, fmu_dir):
    """An FMU built from other declarations (here: Power.fmu offered as the tether) is refused."""
    scenario = load_scenario(find_scenario("baseline"))
    with pytest.raises(FmuError, match="does not match Tether's declarations"):
        FmuHandle("tether", CLASSES["tether"], fmu_dir / "Power.fmu", scenario.params_of("tether"))


def _tether_handle(fmu_dir):
    """A tether FMU handle initialised through the master's setter: (handle, inputs, names, setter)."""
    from edtsim.commands.fmu import initial_inputs

    scenario = load_scenario(find_scenario("baseline"))
    h = FmuHandle("tether", CLASSES["tether"], fmu_dir / "Tether.fmu", scenario.params_of("tether"))
    inputs = initial_inputs(scenario, CLASSES)[0]["tether"]
    names = tuple(inputs)
    setter = h.input_setter(names)
    setter(list(inputs.values()))
    h.initialize(0)
    return h, inputs, names, setter


def test_fast_setter_checks_ranges_and_choices_in_the_slave(fmu_dir):
    """The master's setter (input_setter) crosses FMI like set_inputs: a value outside its range,
    an Integer outside its choices, or an infinite component of a vector input that declares no
    range (found by the slave's one sum) is refused at doStep with the contract's error."""
    inf_vector = (1.0, float("inf"), 0.0)
    for name, bad, words in (
        ("cos_zenith", 1.5, "[-1.0, 1.0]"),
        ("mode", 42, "one of"),
        ("b_eci", inf_vector, "must be finite"),
    ):
        h, inputs, names, setter = _tether_handle(fmu_dir)
        try:
            h.step(0, 10 * NS_PER_S)
            setter([bad if n == name else inputs[n] for n in names])
            with pytest.raises(StepError) as info:
                h.step(10 * NS_PER_S, 10 * NS_PER_S)
            assert "bad input" in info.value.reason and name in info.value.reason and words in info.value.reason
        finally:
            h.terminate()


def test_held_integer_is_sent_again_after_another_writer(fmu_dir):
    """An unchanged Integer/Boolean input is not sent again by the same setter, but a value set
    meanwhile through set_inputs (another writer) is overwritten by the setter's next call."""
    h, inputs, _, setter = _tether_handle(fmu_dir)
    try:
        vr = h._vr[(CLASSES["tether"].input_signals()["mode"].causality, "mode", None)]
        assert h._fmu.getInteger([vr]) == [inputs["mode"]]
        other = 1 if inputs["mode"] != 1 else 2
        h.set_inputs({"mode": other})
        assert h._fmu.getInteger([vr]) == [other]
        setter(list(inputs.values()))
        assert h._fmu.getInteger([vr]) == [inputs["mode"]]
        h.step(0, 10 * NS_PER_S)
        outs = h.get_outputs()
        assert dict(zip(h._out_names, h.output_getter()())) == outs
    finally:
        h.terminate()


def test_per_step_calls_are_the_fmus_own_functions(fmu_dir):
    """The handle calls fmi2DoStep/fmi2Get*/fmi2Set* as the library fmpy loaded exports them
    (``FMU2Slave.dll``, an fmpy attribute the handle relies on), without fmpy's argument types."""
    import ctypes

    h, _, _, _ = _tether_handle(fmu_dir)
    try:
        address = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
        assert address(h._do_step) == address(h._fmu.dll.fmi2DoStep)
        assert h._do_step.argtypes == ()
    finally:
        h.terminate()


def test_a_host_that_changes_its_value_reference_lists_gets_the_same_values(fmu_dir):
    """A foreign host may call fmi2Get*/fmi2Set* with another list at every call (one variable
    at a time, another order): the slave, which remembers each family's last list in step
    mode, must serve every list its own values.  Handle ``b`` sets a vector input one element
    per fmi2SetReal and reads its outputs one by one and reversed; handle ``a`` does the same
    steps with the master's bulk calls; the values are the same bit for bit."""
    from components.contract import Causality, Kind

    a, inputs, names, setter_a = _tether_handle(fmu_dir)
    b, _, _, setter_b = _tether_handle(fmu_dir)
    try:
        outs = CLASSES["tether"].output_signals()
        real_out = [
            (n, ax) for n, s in outs.items() if s.kind is Kind.REAL for ax in ((0, 1, 2) if s.is_vector else (None,))
        ]
        out_vrs = [b._vr[(Causality.OUTPUT, n, ax)] for n, ax in real_out]
        for k in range(1, 4):
            b_eci = tuple(x * (1 + 1e-3 * k) for x in inputs["b_eci"])
            values = [b_eci if n == "b_eci" else inputs[n] for n in names]
            setter_a(values)
            setter_b(values)
            for axis in (2, 0, 1):  # then the vector again, one element per call, out of order
                assert b._fmu.fmi2SetReal(b._c, *_one(b._vr[(Causality.INPUT, "b_eci", axis)], b_eci[axis])) == 0
            a.step((k - 1) * 10 * NS_PER_S, 10 * NS_PER_S)
            b.step((k - 1) * 10 * NS_PER_S, 10 * NS_PER_S)
            expected = a.get_outputs()
            assert b.get_outputs() == expected
            bulk = [expected[n] if ax is None else expected[n][ax] for n, ax in real_out]
            assert [b._fmu.getReal([vr])[0] for vr in out_vrs] == bulk
            assert b._fmu.getReal(out_vrs[::-1]) == bulk[::-1]
            assert b.get_outputs() == expected  # and the bulk list again after the others
    finally:
        a.terminate()
        b.terminate()


def _one(vr: int, value: float) -> tuple:
    """fmi2SetReal's arguments after the instance for one variable: (vr array, 1, value array)."""
    import ctypes

    return (ctypes.c_uint * 1)(vr), 1, (ctypes.c_double * 1)(value)


_FREED_LOGGER_RUN = """
import ctypes, gc, sys
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy
from edtsim.runner import run_scenario
from edtsim.runtypes import RunError
from edtsim.scenario import find_scenario, load_scenario
sys.path.insert(0, {tests!r})
from test_fmu_transport import REENTRY, without_floor

scenario = without_floor(load_scenario(find_scenario("baseline"), overrides=REENTRY))
options = {{"transport": "fmu", "transport_options": {{"fmu_dir": {fmu_dir!r}}}, "record": False}}
first = load_scenario(find_scenario("baseline"), overrides=["duration_s=180", "dt_s=60"])
run_scenario(first, {out!r} + "-first", **options)  # our FMUs instantiated: our logger given to the proxy
# another user of fmpy in the process: its logger given to fmpy's (process-wide) proxy, then freed
cb = fmi2CallbackFunctions()
lg = fmi2CallbackLoggerTYPE(lambda *a: None)
cb.logger = lg
addLoggerProxy(ctypes.byref(cb))
del cb, lg
gc.collect()
try:
    run_scenario(scenario, {out!r}, **options)
except RunError as exc:
    print("RunError", exc.component, "fmi2Fatal" in exc.message)
"""


def test_a_logger_another_fmpy_user_freed_is_never_called(tmp_path, fmu_dir):
    """fmpy's logger proxy keeps ONE process-wide target, the last logger given to it: our host
    points it at its own logger at every instantiation, so the messages of a failing FMU (here
    the environment's fmi2Fatal) never reach a logger somebody else freed (a crash before)."""
    import subprocess
    import sys

    code = _FREED_LOGGER_RUN.format(tests=str(Path(__file__).parent), out=str(tmp_path / "run"), fmu_dir=str(fmu_dir))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["RunError", "environment", "True"]
