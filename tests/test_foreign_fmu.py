"""Any FMU as a component: ``edtsim run SCENARIO --fmu NAME=PATH.fmu`` (edtsim/transports/fmu.py).

The example controller of ``examples/fmu_controller`` is written in C without edtsim; built
here with the system compiler, it replaces the controller of the baseline.  A wrong FMU is
refused before the run with every mismatch listed.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
from pathlib import Path

import pytest

pytestmark = pytest.mark.fmu

fmpy = pytest.importorskip("fmpy")  # CI: conftest fails the session instead when fmpy is missing

from fmpy.validation import validate_fmu  # noqa: E402

from components.controller import Controller  # noqa: E402
from components.modes import Mode  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.replay import Recording  # noqa: E402
from edtsim.transports.fmu import ForeignFmuError, foreign_declarations  # noqa: E402

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "fmu_controller"


def run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli_main(argv)
    return code, err.getvalue()


@pytest.fixture(scope="module")
def soc_controller(tmp_path_factory) -> Path:
    spec = importlib.util.spec_from_file_location("fmu_controller_build", EXAMPLE / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build(tmp_path_factory.mktemp("foreign") / "SocController.fmu")


def test_the_example_is_a_valid_fmu_that_offers_the_controllers_outputs(soc_controller):
    assert validate_fmu(str(soc_controller)) == []
    decl = foreign_declarations(Controller, soc_controller)
    assert decl.__name__ == "SocController" and decl.name == "controller"
    assert set(decl.output_signals()) == set(Controller.output_signals())
    assert set(decl.input_signals()) == {"state_of_charge"}
    assert set(decl.parameters()) == {"ion_current", "ion_current_cap"}  # the FMU's own ones are not declared


def test_the_baseline_runs_with_the_example_controller(soc_controller, tmp_path):
    out = tmp_path / "run"
    argv = ["run", "baseline", "--days", "0.05", "--fmu", f"controller={soc_controller}", "--out", str(out), "--quiet"]
    code, err = run_cli(argv)
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run"]["status"] == "completed"
    assert summary["run"]["foreign_fmus"] == {"controller": str(soc_controller)}
    rec = Recording(out / "run.mcap")
    mode = rec.signal("controller.mode").values
    upper = rec.signal("controller.power_upper_cmd").values
    soc = rec.signal("power.state_of_charge").values
    load = rec.signal("tether.load_power").values
    assert (mode == int(Mode.GENERATOR_LIMITED)).all()
    assert (rec.signal("controller.ion_current_cmd").values == 1.0).all()  # the scenario's ion_current
    # the law of soc_controller.c, on the recorded state of charge (inputs of step k: soc at t_k)
    f = ((soc[:-1] - 0.8) / 0.2).clip(0.0, 1.0)
    assert upper[1:] == pytest.approx(20e3 - f * 18e3, rel=1e-12)
    assert load.max() <= 20e3 * (1 + 1e-9) and load.max() > 15e3  # the limit holds and binds


def test_a_wrong_fmu_is_refused_with_every_mismatch_and_no_traceback(fmu_dir, tmp_path):
    power = Path(fmu_dir) / "Power.fmu"
    code, err = run_cli(["run", "baseline", "--days", "0.01", "--fmu", f"controller={power}", "--quiet",
                         "--out", str(tmp_path / "x")])  # fmt: skip
    assert code == 2 and "Traceback" not in err
    assert "Power.fmu cannot replace component 'controller'" in err
    for name in ("power_upper_cmd", "ion_current_cmd", "protection_state"):
        assert f"missing output {name}" in err
    assert "mode is input Integer; expected output Integer" in err
    with pytest.raises(ForeignFmuError, match="state_of_charge is output Real; expected input Real"):
        foreign_declarations(Controller, power)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("controller", "expected NAME=PATH.fmu"),
        ("controler=x.fmu", "not a component of the scenario"),
        ("controller=/no/such.fmu", "no such file"),
    ],
)
def test_bad_fmu_options_are_clear_errors(spec, message):
    code, err = run_cli(["run", "baseline", "--days", "0.01", "--fmu", spec, "--quiet", "--no-record"])
    assert code == 2 and message in err and "Traceback" not in err


def test_a_file_that_is_not_an_fmu_is_a_clear_error(tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    code, err = run_cli(["run", "baseline", "--days", "0.01", "--fmu", f"controller={junk}", "--quiet", "--no-record"])
    assert code == 2 and "not a readable FMU" in err
