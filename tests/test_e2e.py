"""End to end with the real components: ``edtsim run`` as a user runs it, and the run files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from components.contract import NS_PER_S
from edtsim import __version__
from edtsim.recorder import SIM_TIME_TOPIC, read_metadata
from edtsim.runner import run_scenario
from edtsim.scenario import find_scenario, load_scenario
from edtsim.scene import SCENE_TOPICS
from edtwire.topics import topic_map

S = NS_PER_S


def edtsim(*args, **kwargs) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "edtsim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **kwargs,
    )


def read_mcap(path: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        for conn, t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            value = msg.clock if conn.topic == "/clock" else getattr(msg, "data", None)
            if value is None and hasattr(msg, "vector"):
                value = (msg.vector.x, msg.vector.y, msg.vector.z)
            value = msg if value is None else value  # the scene messages (tests/test_scene.py)
            out.setdefault(conn.topic, []).append((t, value))
    return out


def trapezoid_mean(t_s: np.ndarray, y: np.ndarray) -> float:
    return float(np.sum((y[1:] + y[:-1]) * np.diff(t_s)) / 2.0 / (t_s[-1] - t_s[0]))


def test_edtsim_run_baseline(tmp_path):
    out = tmp_path / "run"
    proc = edtsim("run", "--days", "0.02", "--out", str(out))
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert "173/173" in stderr  # the progress bar (tqdm on stderr)
    assert "power.mean_load_W" in stdout and "run.status" in stdout  # the summary table

    summary = json.loads((out / "summary.json").read_text())
    run = summary["run"]
    assert run["status"] == "completed" and run["interrupted_at_s"] is None
    assert run["transport"] == "inprocess" and run["master"] == "gauss-seidel"
    assert run["wall_time_s"] > 0 and run["steps_completed"] == 173 and run["simulated_s"] == 1730.0
    assert summary["software"]["version"] == __version__
    expected = load_scenario(find_scenario("baseline"), overrides=["duration_days=0.02"])
    assert summary["scenario"] == json.loads(json.dumps(expected.canonical()))
    assert summary["scenario_digest"] == expected.digest()
    assert load_scenario(out / "scenario.yaml") == expected

    series = read_mcap(out / "run.mcap")
    scene_topics = {t for t, _ in SCENE_TOPICS}
    topics = {"/clock", SIM_TIME_TOPIC} | {s.topic for s in topic_map()} | scene_topics
    assert set(series) == topics
    assert all(len(v) == (29 if t in scene_topics else 174) for t, v in series.items())  # scene: every 60 s
    times = [t for t, _ in series["/edt/tether/load_power"]]
    start = 324604800 * S  # log times are UTC: 1980-04-15T00:00:00Z + t
    assert times == [start + k * 10 * S for k in range(174)]
    # the recording and the summary describe the same run: <P_load> over the trapezoidal rule
    t_s = (np.array(times) - start) / S
    p = np.array([v for _, v in series["/edt/tether/load_power"]])
    assert trapezoid_mean(t_s, p) == pytest.approx(summary["power"]["mean_load_W"], rel=1e-12)
    assert p.min() > 1e3  # the baseline generates kilowatts throughout
    meta = read_metadata(out / "run.mcap")
    assert json.loads(meta["summary"]["json"])["run"]["status"] == "completed"
    assert meta["edtsim"]["start"] == "1980-04-15T00:00:00Z"


def test_ctrl_c_finalises_the_recording_and_the_summary(tmp_path):
    out = tmp_path / "run"
    proc = edtsim("run", "--days", "1", "--out", str(out))
    deadline = time.monotonic() + 240
    # wait until stepping has started: the first chunk of the recording is on disk (streamed to
    # .partial/run.mcap, renamed to run.mcap once finalised)
    partial = out / ".partial" / "run.mcap"
    while time.monotonic() < deadline and proc.poll() is None:
        if partial.exists() and partial.stat().st_size > 100_000:
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()[1]
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted by SIGINT at t =" in stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    at = summary["run"]["interrupted_at_s"]
    assert summary["run"]["status"] == "interrupted" and 0 < at < 86400 and at % 10 == 0
    series = read_mcap(out / "run.mcap")
    n = int(at / 10) + 1
    scene_topics = {t for t, _ in SCENE_TOPICS}
    assert all(len(v) == n for t, v in series.items() if t not in scene_topics)
    assert all(len(series[t]) == (at // 60) + 1 for t in scene_topics)  # every 60 s
    assert series["/clock"][-1][0] == 324604800 * S + at * S  # UTC log time
    assert read_metadata(out / "run.mcap")["run"]["status"] == "interrupted"


def test_gauss_seidel_and_jacobi_in_process():
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=60", "record=false"])
    gs = run_scenario(sc, None, record=False)
    jac = run_scenario(sc, None, master="jacobi", record=False)
    assert gs.status.ok and jac.status.ok
    assert gs.summary["run"]["master"] == "gauss-seidel" and jac.summary["run"]["master"] == "jacobi"
    # the same system: both stay close; the feedback paths make them differ a little
    p_gs, p_j = gs.summary["power"]["mean_load_W"], jac.summary["power"]["mean_load_W"]
    assert p_gs == pytest.approx(p_j, rel=0.05)
    assert p_gs != p_j
