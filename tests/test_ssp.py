"""``edtsim export-ssp``: an SSP 1.0 package of the five FMUs that fmpy's SSP simulator runs.

fmpy's loop is fixed-step Jacobi; with the connectors started from the FMUs' outputs after
initialisation (and the consistent t0 inputs bound in the SSD) its results equal our FMU
transport under the Jacobi master, shifted by one row (fmpy labels y(t+dt) with t).
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from fmpy.ssp.ssd import find_components, get_connections, read_ssd  # noqa: E402

from components.contract import Causality  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.cli import EXIT_OK  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.orchestrator import Orchestrator  # noqa: E402
from edtsim.runtypes import CollectingObserver  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.transports.fmu import fmpy_parameter_set, make_handles, simulate_ssp_with_fmpy  # noqa: E402
from fmus.slave import scalar_variables  # noqa: E402

pytestmark = pytest.mark.fmu

CLASSES = component_classes()
OVERRIDES = ["duration_s=150", "master=jacobi", "tether.length_km=15"]


@pytest.fixture(scope="session")
def ssp(tmp_path_factory, fmu_dir) -> Path:
    out = tmp_path_factory.mktemp("ssp") / "system.ssp"
    args = ["export-ssp", "baseline", "--out", str(out), "--fmu-dir", str(fmu_dir)]
    for o in OVERRIDES:
        args += ["--set", o]
    assert cli_main(args) == EXIT_OK
    return out


def test_ssd_is_schema_valid_and_complete(ssp, fmu_dir):
    ssd = read_ssd(str(ssp), validate=True)  # XSD of SSP 1.0
    comps = {c.name: c for c in find_components(ssd.system)}
    assert list(comps) == list(CLASSES)
    with zipfile.ZipFile(ssp) as z:
        for name, cls in CLASSES.items():
            assert comps[name].source == f"resources/{cls.__name__}.fmu"
            assert z.read(comps[name].source) == (fmu_dir / f"{cls.__name__}.fmu").read_bytes()
    for name, cls in CLASSES.items():
        want = {(v.name, v.causality) for v in scalar_variables(cls) if v.signal.causality is not Causality.PARAMETER}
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
    assert bound["controller.strategy"].type == "String"
    n_params = sum(1 for cls in CLASSES.values() for v in scalar_variables(cls) if v.causality == "parameter")
    assert len(bound) == n_params
    inputs = {p.name: float(p.value) for p in sets["baseline-initial-inputs"].parameters if p.type == "Real"}
    assert math.hypot(inputs["environment.r_eci[1]"], inputs["environment.r_eci[2]"]) > 6.6e6


def test_fmpy_parameter_set_converts_what_fmpy_cannot_read(ssp):
    ps = fmpy_parameter_set(ssp)
    by_name = {p.name: p for p in ps.parameters}
    assert by_name["orbit.enable_drag"].value in (0.0, 1.0)
    assert "controller.strategy" not in by_name  # equal to the FMU default: left to the FMU


def test_fmpy_ssp_run_matches_the_jacobi_fmu_transport(ssp, fmu_dir):
    scenario = load_scenario(find_scenario("baseline"), overrides=OVERRIDES)
    result = simulate_ssp_with_fmpy(ssp)
    assert len(result) == scenario.n_steps == 15
    assert list(result["time"]) == pytest.approx([k * scenario.dt_s for k in range(15)], abs=1e-9)
    col = CollectingObserver()
    handles = make_handles(scenario, fmu_dir=fmu_dir)
    Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master="jacobi", observers=[col]).run()
    compared = 0
    worst = 0.0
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
                    worst = max(worst, abs(float(ours) - float(theirs)) / max(abs(float(ours)), 1e-300))
    assert compared == 15 * sum(1 for cls in CLASSES.values() for v in scalar_variables(cls) if v.causality == "output")
    assert worst <= 1e-12
