"""The FMUs' fast path (docs/fmu.md, "Speed") changes no value a host sees.

* The native shim answers fmi2Set*/fmi2Get* of inputs and outputs in step mode from a buffer
  it shares with the slave and crosses into Python once per fmi2DoStep.  A foreign host's
  script of FMI calls (fmpy's ``FMU2Slave``: a get after a set before the step, a discrete input
  changed, every output type, one variable at a time, fmi2LastSuccessfulTime, a state saved and
  restored with inputs set and not yet stepped, fmi2Reset, an infinite input that makes the
  step fail) gets the same values, statuses and messages with the fast path as without it
  (``EDTSIM_FMU_FAST=0``: every call goes to pythonfmu's wrapper, as before).
* The FMU transport's per-step host path in C (``edtsim.transports.fmi2_host``) returns what
  its Python path returns, value for value and type for type.
"""

from __future__ import annotations

import ctypes
import math
import os

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2LastSuccessfulTime,
)
from fmpy.logging import addLoggerProxy  # noqa: E402

import edtsim.transports.fmu as fmu_transport  # noqa: E402
from components.contract import NS_PER_S, Causality, Kind  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.commands.fmu import initial_inputs  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.transports.fmu import FmuHandle  # noqa: E402
from fmus.slave import EdtSlave, scalar_variables  # noqa: E402

pytestmark = pytest.mark.fmu

CLASSES = component_classes()
SCENARIO = load_scenario(find_scenario("baseline"))
T0_INPUTS = initial_inputs(SCENARIO, CLASSES)[0]


#: the loggers given to fmpy's process-wide proxy (freed, the next message anywhere would crash)
_KEPT_LOGGERS: list = []


class Log:
    """One fmi2CallbackFunctions whose logger keeps (instance, status, message)."""

    def __init__(self) -> None:
        self.messages: list[tuple[str, int, str]] = []

        def on_log(env, instance, status, category, message):
            self.messages.append((instance.decode(), status, message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(on_log)
        self.callbacks.logger = self._logger
        addLoggerProxy(ctypes.byref(self.callbacks))
        # fmpy's proxy keeps the last logger it was given for the whole process: never freed
        _KEPT_LOGGERS.append((self.callbacks, self._logger))


def _vrs(md, cls, causality: Causality, kind: Kind) -> tuple[list[int], list[str]]:
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    names = [v.name for v in scalar_variables(cls) if v.signal.causality is causality and v.signal.kind is kind]
    return [by_name[n] for n in names], names


def _t0_values(cls, names: list[str]) -> list:
    out = []
    for v in scalar_variables(cls):
        if v.name in names:
            x = T0_INPUTS[cls.name][v.signal.name]
            out.append(x[v.index] if v.index is not None else x)
    return out


def scripted_host(path, tmp_path, instance: str, log: Log) -> list:
    """Drive one Tether FMU through a script of FMI calls; every value read and status, in order."""
    cls = CLASSES["tether"]
    md = read_model_description(str(path))
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / instance)), modelIdentifier="Tether",
        instanceName=instance,
    )  # fmt: skip
    r_in, r_names = _vrs(md, cls, Causality.INPUT, Kind.REAL)
    i_in, i_names = _vrs(md, cls, Causality.INPUT, Kind.INTEGER)
    b_in, b_names = _vrs(md, cls, Causality.INPUT, Kind.BOOLEAN)
    r_out, _ = _vrs(md, cls, Causality.OUTPUT, Kind.REAL)
    i_out, _ = _vrs(md, cls, Causality.OUTPUT, Kind.INTEGER)
    b_out, _ = _vrs(md, cls, Causality.OUTPUT, Kind.BOOLEAN)
    b_eci = [r_in[r_names.index(f"b_eci[{i}]")] for i in (1, 2, 3)]
    reals, ints, bools = _t0_values(cls, r_names), _t0_values(cls, i_names), _t0_values(cls, b_names)
    seen: list = []

    def outputs(tag):
        seen.append((tag, fmu.getReal(r_out), fmu.getInteger(i_out), fmu.getBoolean(b_out)))

    def inputs(tag):
        seen.append((tag, fmu.getReal(r_in), fmu.getInteger(i_in), fmu.getBoolean(b_in)))

    def start():
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal(r_in, reals)
        fmu.setInteger(i_in, ints)
        fmu.setBoolean(b_in, bools)
        outputs("init mode")
        fmu.exitInitializationMode()
        outputs("t0")

    fmu.instantiate(callbacks=log.callbacks)
    try:
        start()
        other_mode = [1 if ints[0] != 1 else 2]
        state = stepped_state = None
        for k in range(8):
            scale = 1 + 1e-3 * k
            values = [x * scale if vr in b_eci else x for vr, x in zip(r_in, reals)]
            fmu.setReal(r_in, values)
            if k != 6:  # (a read of an input makes the shim store the inputs in the slave)
                seen.append(("input after set", fmu.getReal(b_eci[::-1])))
            if k == 2:
                fmu.setInteger(i_in, other_mode)
                seen.append(("mode after set", fmu.getInteger(i_in)))
            if k == 4:
                fmu.setInteger(i_in, ints)
                fmu.setBoolean(b_in, [not bools[0]])
            if k == 3:
                fmu.setReal(b_eci[1:2], [values[r_in.index(b_eci[1])] * 1.5])  # set, not yet stepped
                state = fmu.getFMUstate()
            fmu.doStep(currentCommunicationPoint=10.0 * k, communicationStepSize=10.0)
            outputs(f"step {k}")
            seen.append(("one by one, reversed", [fmu.getReal([vr])[0] for vr in r_out[::-1]]))
            seen.append(("last successful time", fmu.getRealStatus(fmi2LastSuccessfulTime)))
            if k == 5:
                fmu.setFMUstate(state)
                outputs("restored")
                inputs("restored")
                fmu.doStep(currentCommunicationPoint=30.0, communicationStepSize=10.0)
                outputs("restored, stepped")
            if k == 6:
                stepped_state = fmu.getFMUstate()  # nothing set since the step: the step's inputs
            if k == 7:
                fmu.setFMUstate(stepped_state)
                inputs("restored after a step")
        fmu.freeFMUstate(state)
        fmu.freeFMUstate(stepped_state)
        fmu.reset()
        start()
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=10.0)
        outputs("after reset")
        fmu.setReal([b_eci[1]], [math.inf])  # declares no range: refused by the finiteness check
        try:
            fmu.doStep(currentCommunicationPoint=10.0, communicationStepSize=10.0)
            seen.append(("inf accepted",))
        except FMICallException as exc:
            seen.append(("inf refused", exc.status))
    except FMICallException as exc:
        raise AssertionError(f"{instance}: {exc}") from exc
    return seen


def test_a_foreign_host_script_gets_the_same_with_and_without_the_fast_path(fmu_dir, tmp_path, monkeypatch):
    steps = []
    original = EdtSlave._fast_step

    def counted(self, *args):
        steps.append(self.instance_name)
        return original(self, *args)

    monkeypatch.setattr(EdtSlave, "_fast_step", counted)
    log = Log()
    fast = scripted_host(fmu_dir / "Tether.fmu", tmp_path, "fast", log)
    monkeypatch.setenv("EDTSIM_FMU_FAST", "0")
    slow = scripted_host(fmu_dir / "Tether.fmu", tmp_path, "slow", log)
    assert repr(fast) == repr(slow)  # every float exact (repr round-trips), NaN included
    assert ("inf refused", 4) in fast  # fmi2Fatal
    assert len([s for s in steps if s == "fast"]) >= 8 and "slow" not in steps  # the fast path was taken
    fatal = {name: [m for n, status, m in log.messages if n == name and status == 4] for name in ("fast", "slow")}
    assert fatal["fast"] == fatal["slow"] and "b_eci" in fatal["fast"][-1] and "finite" in fatal["fast"][-1]


def _tether(fmu_dir):
    h = FmuHandle("tether", CLASSES["tether"], fmu_dir / "Tether.fmu", SCENARIO.params_of("tether"))
    names = tuple(T0_INPUTS["tether"])
    h.input_setter(names)(list(T0_INPUTS["tether"].values()))
    h.initialize(0)
    return h, names


def test_the_compiled_host_path_is_built_in_ci():
    if os.environ.get("CI"):
        assert fmu_transport._HOST is not None
    elif fmu_transport._HOST is None:
        pytest.skip("edtsim.transports.fmi2_host is not built (setup.py build_ext --inplace)")


@pytest.mark.skipif(fmu_transport._HOST is None, reason="edtsim.transports.fmi2_host is not built")
def test_the_compiled_host_path_returns_what_the_python_path_returns(fmu_dir, monkeypatch):
    dt = 10 * NS_PER_S
    a, names = _tether(fmu_dir)
    b, _ = _tether(fmu_dir)
    try:
        compiled = a.stepper(names, dt)
        assert isinstance(compiled, fmu_transport._HOST.Advance)
        monkeypatch.setattr(fmu_transport, "_HOST", None)
        python = b.stepper(names, dt)
        values = list(T0_INPUTS["tether"].values())
        mode = names.index("mode")
        for k in range(6):
            if k == 3:  # a discrete input changes, then is held again
                values[mode] = 1 if values[mode] != 1 else 2
            values = [tuple(x * 1.001 for x in v) if n == "b_eci" else v for n, v in zip(names, values)]
            got, want = compiled(values, k * dt), python(values, k * dt)
            assert repr(got) == repr(want) and list(map(type, got)) == list(map(type, want))
            assert a._t_ns == b._t_ns == (k + 1) * dt
    finally:
        a.terminate()
        b.terminate()


@pytest.mark.skipif(fmu_transport._HOST is None, reason="edtsim.transports.fmi2_host is not built")
def test_the_compiled_host_path_sends_a_held_integer_again_after_another_writer(fmu_dir):
    """As the Python setter: an unchanged Integer is not sent again, but it is after set_inputs
    (another writer) and after set_state (the state's inputs)."""
    h, names = _tether(fmu_dir)
    try:
        vr = h._vr[(Causality.INPUT, "mode", None)]
        mode = T0_INPUTS["tether"]["mode"]
        other = 1 if mode != 1 else 2
        values = list(T0_INPUTS["tether"].values())
        advance = h.stepper(names, 10 * NS_PER_S)
        advance(values, 0)
        h.set_inputs({"mode": other})
        assert h._fmu.getInteger([vr]) == [other]
        advance(values, 10 * NS_PER_S)
        assert h._fmu.getInteger([vr]) == [mode]
        h.set_inputs({"mode": other})
        h.step(20 * NS_PER_S, 10 * NS_PER_S)
        state = h.get_state()  # its mode: other
        advance(values, 30 * NS_PER_S)
        assert h._fmu.getInteger([vr]) == [mode]
        h.set_state(state)
        assert h._fmu.getInteger([vr]) == [other]
        advance(values, 30 * NS_PER_S)
        assert h._fmu.getInteger([vr]) == [mode]
    finally:
        h.terminate()


def test_an_fmu_of_the_build_cache_is_unpacked_once_and_again_when_rebuilt(fmu_dir, tmp_path):
    import shutil

    from edtsim.transports.fmu import unpacked_fmu

    fmu = tmp_path / "Power.fmu"
    shutil.copy2(fmu_dir / "Power.fmu", fmu)
    (tmp_path / "Power.unpacked").mkdir()  # a half-written folder of an interrupted run: replaced
    first = unpacked_fmu(fmu)
    assert (first / "modelDescription.xml").is_file() and (first / "binaries" / "linux64" / "Power.so").is_file()
    marker = first / "resources" / "marker"
    marker.write_text("x")
    assert unpacked_fmu(fmu) == first and marker.is_file()  # reused as it is
    os.utime(fmu, ns=(fmu.stat().st_atime_ns, fmu.stat().st_mtime_ns + 10**9))  # rebuilt
    assert unpacked_fmu(fmu) == first and not marker.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["Power.fmu", "Power.unpacked"]  # nothing left over
    h = FmuHandle("power", CLASSES["power"], fmu, SCENARIO.params_of("power"), unpacked=first)
    try:
        assert h._unzip == first
    finally:
        h.terminate()
    assert (first / "modelDescription.xml").is_file()  # left in place for the next run
