"""``edtsim export-ssp``: an SSP 1.0 package that a standard SSP master runs as it is.

fmpy's ``simulate_ssp`` — a fixed-step Jacobi loop that applies no parameter binding and
starts every connector at 0.0 — runs the package unmodified; its results equal our FMU
transport under the Jacobi master (shifted by one row: fmpy labels y(t+dt) with t), because
the exported FMUs start with the bound values and know the inputs of the first Jacobi step
(fmus.slave.EdtSlave.FIRST_STEP_INPUTS).  The reference is run in the same process after the
SSP's FMUs, so a slave-module clash between the generic and the exported FMUs would show.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from fmpy import read_model_description  # noqa: E402
from fmpy.ssp.simulation import simulate_ssp  # noqa: E402
from fmpy.ssp.ssd import find_components, get_connections, read_ssd  # noqa: E402

from components.registry import component_classes  # noqa: E402
from edtsim.cli import EXIT_OK  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.orchestrator import Orchestrator  # noqa: E402
from edtsim.runtypes import CollectingObserver  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.transports.fmu import make_handles  # noqa: E402
from fmus.slave import enum_value, scalar_variables  # noqa: E402

pytestmark = pytest.mark.fmu

CLASSES = component_classes()
OVERRIDES = ["duration_s=150", "master=jacobi", "tether.length_km=15"]


@pytest.fixture(scope="session")
def ssp(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ssp") / "system.ssp"
    args = ["export-ssp", "baseline", "--out", str(out)]
    for o in OVERRIDES:
        args += ["--set", o]
    assert cli_main(args) == EXIT_OK
    return out


def test_ssd_is_schema_valid_and_complete(ssp):
    ssd = read_ssd(str(ssp), validate=True)  # the SSP 1.0 XSD that fmpy ships (fmpy/ssp/schema/)
    comps = {c.name: c for c in find_components(ssd.system)}
    assert list(comps) == list(CLASSES)
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
    for name, cls in CLASSES.items():
        assert comps[name].source == f"resources/{cls.__name__}.fmu" and comps[name].source in names
        # a connector for every input, output and (bound) parameter scalar
        want = {(v.name, v.causality) for v in scalar_variables(cls)}
        assert {(c.name, c.kind) for c in comps[name].connectors} == want
    # every input scalar is connected to its declared source
    connections = get_connections(ssd.system)
    ends = {(b.parent.name, b.name): (a.parent.name, a.name) for a, b in connections}
    n_inputs = sum(1 for cls in CLASSES.values() for v in scalar_variables(cls) if v.causality == "input")
    assert len(ends) == n_inputs
    assert ends[("environment", "r_eci[2]")] == ("orbit", "r_eci[2]")
    assert ends[("orbit", "f_em_eci[3]")] == ("tether", "f_em_eci[3]")
    assert ends[("power", "mode")] == ("controller", "mode")
    # units of every Real connector are defined, with SI base units
    units = {u.name: u for u in ssd.units}
    assert (int(units["T"].kg), int(units["T"].s), int(units["T"].A), int(units["T"].m)) == (1, -2, -1, 0)


def test_parameter_bindings_hold_the_scenario(ssp):
    scenario = load_scenario(find_scenario("baseline"), overrides=OVERRIDES)
    ssd = read_ssd(str(ssp))
    sets = {ps.name: ps for b in ssd.system.parameterBindings for ps in b.parameterValues}
    assert set(sets) == {"baseline", "baseline-initial-inputs"}
    bound = {p.name: p for p in sets["baseline"].parameters}
    assert float(bound["tether.length"].value) == 15e3
    assert bound["tether.length"].unit == "m"
    assert float(bound["orbit.epoch_unix"].value) == scenario.epoch_unix
    assert (bound["controller.strategy"].type, bound["controller.strategy"].value) == ("Enumeration", "max_power")
    assert not [p.name for p in bound.values() if p.type == "String"]  # nothing fmpy's reader rejects
    n_params = sum(1 for cls in CLASSES.values() for v in scalar_variables(cls) if v.causality == "parameter")
    assert len(bound) == n_params
    inputs = {p.name: float(p.value) for p in sets["baseline-initial-inputs"].parameters if p.type == "Real"}
    assert math.hypot(inputs["environment.r_eci[1]"], inputs["environment.r_eci[2]"]) > 6.6e6


def test_the_exported_fmus_start_with_the_bound_values_and_say_so(ssp, tmp_path):
    ssd = read_ssd(str(ssp))
    bound = {p.name: p for b in ssd.system.parameterBindings for ps in b.parameterValues for p in ps.parameters}
    with zipfile.ZipFile(ssp) as z:
        z.extract("resources/Tether.fmu", tmp_path)
    md = read_model_description(str(tmp_path / "resources" / "Tether.fmu"))
    assert "configured for scenario baseline" in md.description
    starts = {f"tether.{v.name}": v.start for v in md.modelVariables if v.causality in ("parameter", "input")}
    assert float(starts["tether.length"]) == float(bound["tether.length"].value) == 15e3
    sig = CLASSES["tether"].parameters()["anode_model"]
    assert int(starts["tether.anode_model"]) == enum_value(sig, bound["tether.anode_model"].value)
    assert float(starts["tether.r_eci[1]"]) == float(bound["tether.r_eci[1]"].value)  # the initial inputs


def test_the_annotation_states_the_jacobi_master(ssp):
    with zipfile.ZipFile(ssp) as z:
        text = z.read("SystemStructure.ssd").decode()
    assert 'master="jacobi"' in text and "gauss" not in text.lower()


def test_plain_fmpy_simulate_ssp_matches_the_jacobi_fmu_transport(ssp, fmu_dir):
    scenario = load_scenario(find_scenario("baseline"), overrides=OVERRIDES)
    result = simulate_ssp(str(ssp), stop_time=scenario.end_s, step_size=scenario.dt_s)
    assert len(result) == scenario.n_steps == 15
    assert list(result["time"]) == pytest.approx([k * scenario.dt_s for k in range(15)], abs=1e-9)
    col = CollectingObserver()
    handles = make_handles(scenario, fmu_dir=fmu_dir)
    Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master="jacobi", observers=[col]).run()
    compared = 0
    worst, where = 0.0, ""
    for i, row in enumerate(result):
        _, _, values = col.samples[i + 1]  # fmpy's row i holds y(t_i + dt)
        for comp, cls in CLASSES.items():
            for v in scalar_variables(cls):
                if v.causality != "output":
                    continue
                ours = values[f"{comp}.{v.signal.name}"]
                ours = ours[v.index] if v.index is not None else ours
                theirs = row[f"{comp}.{v.name}"]
                compared += 1
                if float(ours) != float(theirs):
                    rel = abs(float(ours) - float(theirs)) / max(abs(float(ours)), 1e-300)
                    if rel > worst:
                        worst, where = rel, f"row {i} {comp}.{v.name}: ours {ours!r}, fmpy {theirs!r}"
    assert compared == 15 * sum(1 for cls in CLASSES.values() for v in scalar_variables(cls) if v.causality == "output")
    assert worst <= 1e-9, where
