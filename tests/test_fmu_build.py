"""The five components as FMI 2.0 co-simulation FMUs: build, model description, run alone, state.

The FMUs are built once per session into the pytest temporary folder (the cache keyed by
the source hash: test_fmu_transport.py and test_ssp.py reuse the same build).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from components.contract import NS_PER_S, Causality, Kind  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from fmus.build import CO_SIMULATION_FLAGS, cached_fmus, slave_module_source, source_hash  # noqa: E402
from fmus.modeldescription import BASE_DIMS, UNITS, UnitError, unit_definition  # noqa: E402
from fmus.slave import enum_value, scalar_variables, variable_name  # noqa: E402

pytestmark = pytest.mark.fmu

ROOT = Path(__file__).resolve().parents[1]
CLASSES = component_classes()
NAMES = list(CLASSES)


@pytest.fixture(scope="session")
def fmus(fmu_cache) -> dict[str, Path]:
    return cached_fmus(cache_dir=fmu_cache)


@pytest.fixture(scope="session")
def scenario():
    return load_scenario(find_scenario("baseline"), overrides=["duration_s=60"])


@pytest.fixture(scope="session")
def t0_inputs(scenario):
    from edtsim.commands.fmu import initial_inputs

    return initial_inputs(scenario, CLASSES)[0]  # the inputs each component is initialised with


def test_build_writes_the_five_fmus(fmus):
    assert sorted(p.name for p in fmus.values()) == sorted(
        ["Orbit.fmu", "Environment.fmu", "Controller.fmu", "Tether.fmu", "Power.fmu"]
    )
    # the cache is keyed by the source hash: same sources, same folder
    assert all(p.parent.name == source_hash()[:16] for p in fmus.values())


def test_generated_slave_module_lists_no_variable():
    src = slave_module_source(CLASSES["tether"])
    assert "class Tether(EdtSlave):" in src
    assert "COMPONENT = 'components.tether:Tether'" in src
    code = [line for line in src.splitlines() if line and not line.startswith(("#", '"', " ", "from", "The"))]
    assert code == ["pin_namespace(globals(), locals())", "class Tether(EdtSlave):"]


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validation_reports_no_problem(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_model_description_follows_the_declarations(fmus, name):
    cls = CLASSES[name]
    md = read_model_description(str(fmus[name]))
    assert md.modelName == cls.__name__ and md.coSimulation.modelIdentifier == cls.__name__
    cs = md.coSimulation
    assert cs.needsExecutionTool is False
    assert cs.canHandleVariableCommunicationStepSize is True
    assert cs.canGetAndSetFMUstate is True and cs.canSerializeFMUstate is True
    assert cs.canInterpolateInputs is False
    assert CO_SIMULATION_FLAGS["needsExecutionTool"] is False

    units = {u.name: u for u in md.unitDefinitions}
    svars = scalar_variables(cls)
    assert [v.name for v in md.modelVariables] == [v.name for v in svars]
    assert [v.valueReference for v in md.modelVariables] == list(range(len(svars)))
    for mv, sv in zip(md.modelVariables, svars):
        sig = sv.signal
        assert mv.description and sig.description in mv.description
        expected = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String"}[sig.kind]
        if sig.kind is Kind.STRING and sig.choices:  # a string choice is an FMI Enumeration of its choices
            expected = "Enumeration"
            items = [(i.name, int(i.value)) for i in mv.declaredType.items]
            assert items == [(c, k) for k, c in enumerate(sig.choices, start=1)]
        assert mv.type == expected
        assert mv.causality == sig.causality.value
        if sig.causality is Causality.PARAMETER:
            assert (mv.variability, mv.initial) == ("fixed", "exact")
            start = sig.start[sv.index] if sv.index is not None else sig.start
            if sig.kind is Kind.REAL:
                assert float(mv.start) == float(start)  # repr(): exact round trip
            elif sig.kind is Kind.BOOLEAN:
                assert mv.start in ("true", "false") and (mv.start == "true") == bool(start)
            elif expected == "Enumeration":
                assert int(mv.start) == sig.choices.index(start) + 1
            else:
                assert str(mv.start) == str(start)
        elif sig.causality is Causality.OUTPUT:
            assert mv.initial == "calculated" and mv.start is None
        else:
            assert mv.start is not None
        if sig.kind is Kind.REAL:
            assert mv.variability in ("continuous", "fixed")
            if sig.unit:
                assert mv.unit == sig.unit and mv.declaredType is not None and mv.declaredType.unit == sig.unit
                assert sig.unit in units
        else:
            assert mv.variability in ("discrete", "fixed")
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert [u.variable for u in md.initialUnknowns] == outputs


def test_vectors_are_three_scalars_named_with_fmi_array_indices(fmus):
    md = read_model_description(str(fmus["orbit"]))
    names = [v.name for v in md.modelVariables]
    i = names.index("r_eci[1]")
    assert names[i : i + 3] == ["r_eci[1]", "r_eci[2]", "r_eci[3]"]
    assert md.modelVariables[i + 1].description.endswith("[y component, frame eci]")
    assert variable_name("r_eci", 2) == "r_eci[3]"


def test_fmi_names_are_the_declared_names():
    """No component declares a name twice, so every FMU variable is the signal's own name."""
    for cls in CLASSES.values():
        names = [s.name for s in cls.SIGNALS]
        assert len(names) == len(set(names)), cls.__name__
        assert {v.signal.name for v in scalar_variables(cls)} == set(names)
        assert {v.name for v in scalar_variables(cls) if not v.signal.is_vector} == {
            s.name for s in cls.SIGNALS if not s.is_vector
        }
    tether = {v.name: v for v in scalar_variables(CLASSES["tether"])}
    assert tether["length"].signal.causality is Causality.PARAMETER
    assert tether["length_actual"].signal.causality is Causality.OUTPUT


@pytest.mark.parametrize(
    ("unit", "exps", "factor"),
    [  # SI brochure (9th ed.), table 4: derived units in base units; exps = kg, m, s, A, K, mol, cd, rad
        ("T", (1, 0, -2, -1, 0, 0, 0, 0), 1.0),
        ("V", (1, 2, -3, -1, 0, 0, 0, 0), 1.0),
        ("ohm", (1, 2, -3, -2, 0, 0, 0, 0), 1.0),
        ("J/(kg.K)", (0, 2, -2, 0, -1, 0, 0, 0), 1.0),
        ("A/m2", (0, -2, 0, 1, 0, 0, 0, 0), 1.0),
        ("m-3", (0, -3, 0, 0, 0, 0, 0, 0), 1.0),
        ("rad/s", (0, 0, -1, 0, 0, 0, 0, 1), 1.0),
        ("h", (0, 0, 1, 0, 0, 0, 0, 0), 3600.0),
        ("yr", (0, 0, 1, 0, 0, 0, 0, 0), 365.25 * 86400.0),
        ("sfu", (1, 0, -2, 0, 0, 0, 0, 0), 1e-22),  # 1e-22 W m-2 Hz-1
    ],
)
def test_unit_strings_map_to_si_base_units(unit, exps, factor):
    u = unit_definition(unit)
    assert u.exps == exps and u.factor == pytest.approx(factor, rel=1e-15)


def test_the_unit_table_is_exactly_the_declared_units():
    declared = {s.unit for cls in CLASSES.values() for s in cls.SIGNALS if s.unit}
    assert not declared - set(UNITS), f"declared units missing from UNITS: {declared - set(UNITS)}"
    assert not set(UNITS) - declared, f"UNITS entries no signal declares: {set(UNITS) - declared}"


def test_the_unit_table_is_dimensionally_consistent():
    """A compound entry (``J/(kg.K)``, ``kg/m3``, ``A.m``) is the product of its symbols' entries:
    ``.`` multiplies, every factor after ``/`` divides, a trailing integer is a power."""
    atoms = {k: u.exps for k, u in UNITS.items() if re.fullmatch(r"[A-Za-z]+", k)} | {"1": (0,) * len(BASE_DIMS)}
    for unit, u in UNITS.items():
        total = [0] * len(BASE_DIMS)
        for n, part in enumerate(unit.replace("(", "").replace(")", "").split("/")):
            for factor in part.split("."):
                sym, power = re.fullmatch(r"([A-Za-z]+|1)(-?\d*)", factor).groups()
                for i, e in enumerate(atoms[sym]):
                    total[i] += e * int(power or 1) * (1 if n == 0 else -1)
        assert tuple(total) == u.exps, unit


def test_unknown_unit_is_an_error_naming_it():
    with pytest.raises(UnitError, match="furlong"):
        unit_definition("furlong/s")


def test_fmu_carries_the_component_source(fmus):
    with zipfile.ZipFile(fmus["tether"]) as z:
        names = set(z.namelist())
        assert z.read("resources/slavemodule.txt").decode().strip() == "Tether"
        for p in (ROOT / "components").rglob("*.py"):
            arc = "resources/" + p.relative_to(ROOT).as_posix()
            assert arc in names
            assert z.read(arc) == p.read_bytes()
        assert z.read("resources/fmus/slave.py") == (ROOT / "fmus" / "slave.py").read_bytes()
        assert "resources/pythonfmu/fmi2slave.py" in names
        assert "binaries/linux64/Tether.so" in names


def test_fmu_runs_without_the_project_installed(fmus, tmp_path):
    """A fresh interpreter that cannot import edtsim, components or fmus still runs the FMU."""
    script = textwrap.dedent(
        f"""
        import importlib.util, sys
        sys.path[:] = [p for p in sys.path if p.rstrip("/") not in ("", {str(ROOT)!r})]
        sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()
                            and "editable" not in getattr(f, "__module__", "").lower()]
        for m in ("components", "edtsim", "fmus"):
            assert importlib.util.find_spec(m) is None, m
        from fmpy import read_model_description, extract
        from fmpy.fmi2 import FMU2Slave
        path = {str(fmus["power"])!r}
        md = read_model_description(path)
        vr = {{v.name: v.valueReference for v in md.modelVariables}}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="Power", instanceName="p")
        fmu.instantiate(); fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode(); fmu.exitInitializationMode()
        fmu.doStep(0.0, 10.0)
        soc = fmu.getReal([vr["state_of_charge"]])[0]
        import components
        print(soc, components.__file__)
        fmu.terminate(); fmu.freeInstance()
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    soc, where = proc.stdout.split()
    assert 0.0 <= float(soc) <= 1.0
    assert "/resources/components/" in where and not where.startswith(str(ROOT))


@pytest.mark.parametrize("name", NAMES)
def test_each_fmu_alone_with_fmpy_simulate_matches_the_component(fmus, scenario, t0_inputs, name):
    """fmpy.simulate_fmu with the scenario parameters and the t0 inputs held gives the
    component's own outputs, bit for bit, at every communication point."""
    cls = CLASSES[name]
    params = scenario.params_of(name)
    inputs = t0_inputs[name]
    start_values = {}
    for v in scalar_variables(cls):
        source = params if v.signal.causality is Causality.PARAMETER else inputs
        if v.signal.causality is Causality.OUTPUT or v.signal.name not in source:
            continue
        value = source[v.signal.name]
        value = value[v.index] if v.index is not None else value
        start_values[v.name] = enum_value(v.signal, value) if v.fmi_type == "Enumeration" else value
    dt, n = 10.0, 6
    outputs = [v.name for v in scalar_variables(cls) if v.signal.causality is Causality.OUTPUT]
    result = simulate_fmu(
        str(fmus[name]),
        start_time=0.0,
        stop_time=dt * n,
        output_interval=dt,
        start_values=start_values,
        output=outputs,
    )
    assert len(result) == n + 1
    comp = cls(**params)
    comp.set_inputs(inputs)
    comp.initialize(0)
    for k, row in enumerate(result):
        assert row["time"] == pytest.approx(k * dt, abs=1e-9)
        if k > 0:
            comp.step((k - 1) * int(dt * NS_PER_S), int(dt * NS_PER_S))
        for v in scalar_variables(cls):
            if v.signal.causality is not Causality.OUTPUT:
                continue
            want = comp.outputs[v.signal.name]
            want = want[v.index] if v.index is not None else want
            got = row[v.name]
            if isinstance(want, float) and math.isnan(want):
                assert math.isnan(got)
            else:
                assert got == want, (k, v.name)


@pytest.mark.parametrize("name", ["orbit", "tether", "power"])
def test_state_rollback_restores_hidden_state(fmus, scenario, t0_inputs, name):
    """doStep, save, doStep ×2, restore, doStep → the outputs of the first step after the save."""
    from edtsim.transports.fmu import FmuHandle

    h = FmuHandle(name, CLASSES[name], fmus[name], scenario.params_of(name))
    try:
        h.set_inputs(t0_inputs[name])
        h.initialize(0)
        dt = 60 * NS_PER_S
        h.step(0, dt)
        state = h.get_state()
        h.step(dt, dt)
        after_one = h.get_outputs()
        h.step(2 * dt, dt)
        after_two = h.get_outputs()
        assert after_two != after_one  # the hidden state moved on: the check below can fail
        h.set_state(state)
        h.step(dt, dt)
        assert h.get_outputs() == after_one
        h.set_state(state)  # a state can be restored more than once
        h.step(dt, dt)
        assert h.get_outputs() == after_one
    finally:
        h.terminate()


def test_unserialized_fmu_state_with_fmpy(fmus, scenario, t0_inputs):
    """The same roll-back through fmpy's fmi2GetFMUstate/fmi2SetFMUstate (no serialisation)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    path = str(fmus["tether"])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="Tether", instanceName="t")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for v in scalar_variables(CLASSES["tether"]):
            if v.signal.causality is Causality.INPUT:
                x = t0_inputs["tether"][v.signal.name]
                x = x[v.index] if v.index is not None else x
                setter = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean}[v.fmi_type]
                setter([vr[v.name]], [x])
        fmu.exitInitializationMode()
        watch = [vr["temperature"], vr["current"]]
        fmu.doStep(0.0, 60.0)
        state = fmu.getFMUstate()
        fmu.doStep(60.0, 60.0)
        first = fmu.getReal(watch)
        fmu.doStep(120.0, 60.0)
        assert fmu.getReal(watch) != first
        fmu.setFMUstate(state)
        fmu.doStep(60.0, 60.0)
        assert fmu.getReal(watch) == first
        fmu.freeFMUstate(state)
        fmu.terminate()
    finally:
        fmu.freeInstance()
