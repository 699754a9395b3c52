"""Hardware in the loop: the graph with an external node in place of one component.

``examples/external_controller.py`` (plain rclpy, not ros2_nodes) replaces the controller;
the orchestrator waits for it and steps it like the others.  The recording must show its
power-limiting law applied to exactly the inputs the master handed it (the state of charge
of the previous sample under Gauss–Seidel), and the tether's load power held under the limit.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from conftest_ros import check_ros_environment, end_process, our_node_pids, require_rclpy, start_script, wait_gone

require_rclpy()

from components.modes import Mode  # noqa: E402
from components.registry import component_classes  # noqa: E402
from edtsim.cli import EXIT_OK  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.commands.ros import add_run_arguments, run_transport_options  # noqa: E402
from edtsim.replay import Recording  # noqa: E402
from edtsim.runner import run_scenario  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.scene import SCENE_TOPICS  # noqa: E402
from edtsim.transports.ros2 import Ros2TransportError  # noqa: E402
from edtwire.topics import topic_map  # noqa: E402

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "external_controller.py"


@pytest.fixture(autouse=True)
def _ros_environment():
    check_ros_environment()
    yield
    left = wait_gone(our_node_pids())
    assert not left, f"node processes left behind: {left}"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("external_controller", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_speaks_the_controllers_declared_interface(example):
    cls = component_classes()["controller"]
    assert list(example.INPUTS) == list(cls.input_signals())
    assert [n for n, _ in example.OUTPUTS] == list(cls.output_signals())
    types = {s.signal.name: s.msg_type for s in topic_map() if s.component == "controller"}
    assert {n: f"std_msgs/msg/{t.__name__}" for n, t in example.OUTPUTS} == types
    assert example.GENERATOR_LIMITED == Mode.GENERATOR_LIMITED


def test_the_law_lowers_the_limit_when_the_battery_is_full(example):
    law = {"p_upper_max": 20e3, "p_upper_min": 2e3, "soc_knee": 0.8, "soc_full": 1.0}
    assert example.upper_limit(0.5, **law) == 20e3
    assert example.upper_limit(0.9, **law) == pytest.approx(11e3, rel=1e-12)
    assert example.upper_limit(1.0, **law) == 2e3
    values = [example.upper_limit(s, **law) for s in np.linspace(0, 1, 101)]
    assert all(a >= b for a, b in zip(values, values[1:]))  # monotone non-increasing


def test_the_graph_runs_with_the_external_controller_example(tmp_path, example):
    scenario = load_scenario(
        find_scenario("short"), overrides=["duration_s=2000", "power.initial_state_of_charge=0.95"]
    )
    proc = start_script(EXAMPLE, "--ros-args", "-p", "soc_knee:=0.9", log=tmp_path / "example.log")
    try:
        result = run_scenario(
            scenario,
            tmp_path / "run",
            transport="ros2",
            transport_options={"external": ["controller"], "external_timeout_s": 60},
        )
        assert result.status.ok and result.status.steps_completed == 200
        proc.wait(timeout=10)  # the example exits after TERMINATE
        assert proc.returncode == 0
    finally:
        end_process(proc)
    rec = Recording(tmp_path / "run" / "run.mcap")
    assert set(rec.topics) == {s.topic for s in topic_map()} | {"/clock", "/edt/sim_time"} | {
        t for t, _ in SCENE_TOPICS
    }
    s = rec.series()
    mode = s["/edt/controller/mode"].values
    ul = s["/edt/controller/power_upper_cmd"].values
    soc = s["/edt/power/state_of_charge"].values
    load = s["/edt/tether/load_power"].values
    assert len(ul) == 201 and set(mode.tolist()) == {int(Mode.GENERATOR_LIMITED)}
    law = {"p_upper_max": 20e3, "p_upper_min": 2e3, "soc_knee": 0.9, "soc_full": 1.0}
    # Gauss–Seidel: the controller (before power in the order) saw the state of charge of the previous sample
    assert ul[1:].tolist() == [example.upper_limit(x, **law) for x in soc[:-1]]
    start = component_classes()["power"].output_signals()["state_of_charge"].start
    assert ul[0] == example.upper_limit(start, **law)  # INIT: power not initialised yet → declared start
    assert ul.min() < 12e3  # derated: SoC ≈ 0.95 > knee
    assert np.all(load[1:] <= ul[1:] * (1 + 1e-9))  # the tether holds the load under the limit
    assert np.all(load[1:] > 0.5 * ul[1:])  # and uses it (sunlit generator, P_max ≫ UL)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["run"]["transport"] == "ros2" and summary["run"]["status"] == "completed"
    # hardware in the loop, said everywhere: the summary, the MCAP metadata, the report
    assert summary["strategy"] == example.STRATEGY  # what the external node declares, not the scenario's
    assert summary["run"]["external_components"] == ["controller"]
    assert summary["run"]["external_nodes"] == {"controller": "/edt/controller"}
    recorded = rec.summary()
    assert recorded["strategy"] == example.STRATEGY and recorded["run"]["external_components"] == ["controller"]
    from edtsim.report import key_figure_rows

    rows = {label: value for label, value, _ in key_figure_rows(summary)}
    assert rows["external components (hardware in the loop)"] == "controller"
    assert rows["controller strategy"] == example.STRATEGY


def test_run_options_for_the_ros2_transport():
    parser = argparse.ArgumentParser()
    parser.add_argument("--transport", default="inprocess")
    add_run_arguments(parser)
    args = parser.parse_args(
        ["--transport", "ros2", "--external", "controller", "power", "--ros-domain-id", "7", "--ros-step-timeout", "2"]
        + ["--namespace", "/hil", "--ros-composed"]
    )
    assert run_transport_options(args) == {
        "external": ["controller", "power"],
        "domain_id": 7,
        "step_timeout_s": 2.0,
        "namespace": "/hil",
        "composed": True,
    }
    assert run_transport_options(parser.parse_args(["--transport", "ros2"])) == {}
    with pytest.raises(Ros2TransportError, match="need --transport ros2"):
        run_transport_options(parser.parse_args(["--external", "controller"]))
    with pytest.raises(Ros2TransportError, match="need --transport ros2"):
        run_transport_options(parser.parse_args(["--ros-composed"]))


def test_edtsim_run_with_the_ros2_transport(tmp_path):
    out = tmp_path / "cli"
    args = ["run", "short", "--set", "duration_s=200", "--transport", "ros2", "--quiet", "--out", str(out)]
    assert cli_main(args) == EXIT_OK
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run"]["transport"] == "ros2" and summary["run"]["steps_completed"] == 20
    assert len(Recording(out / "run.mcap").series()["/edt/tether/current"].t_ns) == 21
