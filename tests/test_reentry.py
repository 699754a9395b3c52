"""Re-entry is an event, not an error: the run ends with status ``reentered``.

A low orbit (130 km circular) decays below the orbit's ``reentry_altitude`` (default 70 km, the
thesis atmosphere's floor) within about two hours.  The run then ends at that step boundary:
the sample below the floor is not delivered (the environment would be evaluated outside its
model), the summary covers the run up to the last sample above it, the recording is finalised,
and the exit status is 0.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from components.contract import NS_PER_S
from edtsim.cli import main as cli_main
from edtsim.replay import Recording
from edtsim.runner import run_scenario
from edtsim.scenario import find_scenario, load_scenario

LOW = ["orbit.initial_altitude_km=130", "duration_days=0.2"]


def low_orbit(*more: str):
    return load_scenario(find_scenario("baseline"), overrides=[*LOW, *more, "record=false"])


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_the_run_ends_at_the_floor_as_an_event(master):
    result = run_scenario(low_orbit(), None, master=master)
    status, run = result.status, result.summary["run"]
    assert status.status == "reentered" and status.event == "orbit.reentered" and status.error is None
    assert 0 < status.steps_completed < low_orbit().n_steps
    assert status.event_t_ns == status.t_end_ns + 10 * NS_PER_S  # the first sample below the floor
    assert run["status"] == "reentered" and run["event"] == "orbit.reentered"
    assert run["event_at_s"] == run["simulated_s"] + 10 and run["error"] is None
    # a complete summary over the run up to the event
    assert run["duration_s"] == run["simulated_s"] and np.isfinite(result.summary["power"]["mean_load_W"])


def test_the_floor_is_a_parameter():
    default = run_scenario(low_orbit(), None).status
    higher = run_scenario(low_orbit("orbit.reentry_altitude_km=100"), None).status
    assert higher.status == "reentered" and higher.t_end_ns < default.t_end_ns


def test_the_cli_exits_0_and_the_recording_covers_the_run_up_to_reentry(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli_main(["run", "baseline", *[a for s in LOW for a in ("--set", s)], "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "the run ended as an event at t =" in err and "orbit.reentered" in err and "Traceback" not in err
    run = json.loads((out / "summary.json").read_text())["run"]
    rec = Recording(out / "run.mcap")
    assert rec.finalised and rec.run_status()["status"] == "reentered"
    alt = rec.series(["/edt/orbit/altitude", "/clock"])
    clock = alt["/clock"].values  # UTC instants (start + t)
    assert clock[-1] - clock[0] == run["simulated_s"] * NS_PER_S
    heights = np.asarray(alt["/edt/orbit/altitude"].values, dtype=float)
    assert heights.min() >= 70e3 and heights[-1] < 80e3  # above the floor to the end, and close to it


def test_the_report_says_the_run_ended_by_reentry(tmp_path):
    from edtsim.report import make_report

    sc = load_scenario(find_scenario("baseline"), overrides=LOW)
    run_scenario(sc, tmp_path / "run")
    html = make_report(tmp_path / "run" / "run.mcap", tmp_path / "report").html.read_text()
    assert "The run ended as an event (orbit.reentered, status reentered)" in html


#: an eccentric orbit started at apogee: the perigee pass dips below 70 km within one orbit
DIP = [
    "duration_s=5400",
    "dt_s=60",
    "orbit.initial_true_anomaly=3.141592653589793",
    "orbit.initial_eccentricity=0.0183",
]


def test_reentry_ends_a_ros2_run_at_the_same_step_as_in_process():
    from conftest_ros import check_ros_environment, require_rclpy

    require_rclpy()
    check_ros_environment()
    sc = load_scenario(find_scenario("baseline"), overrides=[*DIP, "record=false"])
    a = run_scenario(sc, None).status
    # the environment rebuilds its grids when the orbit leaves their altitude band: slow on a loaded machine
    b = run_scenario(sc, None, transport="ros2", transport_options={"step_timeout_s": 120}).status
    assert a.status == b.status == "reentered" and a.event == b.event == "orbit.reentered"
    assert (a.steps_completed, a.t_end_ns, a.event_t_ns) == (b.steps_completed, b.t_end_ns, b.event_t_ns)
