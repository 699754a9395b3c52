"""Ctrl-C during ``edtsim run --bag``: progress shown, recording finalised and readable, the
summary and the rosbag2 metadata say "interrupted" and when, and the recording is still
enough to report and replay the part that ran.

The run is a one-day baseline (8640 steps, ~30 s here); SIGINT is sent once the first
chunk of the recording is on disk, i.e. while stepping.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from components.contract import NS_PER_S
from edtsim.recorder import SIM_TIME_TOPIC
from edtsim.replay import Recording
from edtsim.report import make_report
from edtsim.scene import SCENE_TOPICS
from edtwire.topics import topic_map

S = NS_PER_S
DT_S = 10


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("ctrl_c") / "run"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "edtsim", "run", "baseline", "--days", "1", "--bag", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    mcap = out / ".partial" / "run.mcap"  # streamed there until finalised
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if mcap.exists() and mcap.stat().st_size > 100_000:  # header + at least one chunk: stepping
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()[1]
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return out, proc.returncode, stdout, stderr


def test_exit_code_message_and_progress_bar(interrupted):
    out, rc, stdout, stderr = interrupted
    assert rc == 130, stderr
    assert "Traceback" not in stderr
    assert "× real time" in stderr and "t=" in stderr  # tqdm: simulated time and real-time factor
    assert "interrupted by SIGINT at t =" in stderr and "recording and summary were finalised" in stderr
    assert "run.status" in stdout and "interrupted" in stdout  # the summary table is still printed


def test_summary_says_interrupted_and_when(interrupted):
    out = interrupted[0]
    summary = json.loads((out / "summary.json").read_text())
    run = summary["run"]
    at = run["interrupted_at_s"]
    assert run["status"] == "interrupted"
    assert 0 < at < 86400 and at % DT_S == 0
    assert run["steps_completed"] == at / DT_S and run["simulated_s"] == at
    assert run["steps_planned"] == 8640


def test_mcap_is_finalised_and_every_message_reads_back(interrupted):
    out = interrupted[0]
    at = json.loads((out / "summary.json").read_text())["run"]["interrupted_at_s"]
    n = int(at / DT_S) + 1  # t0 … t_at
    rec = Recording(out / "run.mcap")
    assert rec.finalised  # footer and summary section written
    assert rec.run_status()["status"] == "interrupted" and int(rec.run_status()["t_end_ns"]) == at * S
    assert rec.summary()["run"]["interrupted_at_s"] == at
    counts = {}
    with AnyReader([out / "run.mcap"], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        for conn, t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            last = t
    scene_topics = {t for t, _ in SCENE_TOPICS}
    assert set(counts) == {"/clock", SIM_TIME_TOPIC} | {s.topic for s in topic_map()} | scene_topics
    assert {counts[t] for t in counts if t not in scene_topics} == {n}
    assert last == rec.log_offset_ns + at * S  # UTC log time
    clock = rec.series(["/clock"])["/clock"].values  # /clock holds the UTC instants
    assert np.array_equal(clock, rec.log_offset_ns + np.arange(n) * DT_S * S)


def test_bag_metadata_written_after_the_interrupt(interrupted):
    out = interrupted[0]
    at = json.loads((out / "summary.json").read_text())["run"]["interrupted_at_s"]
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"]["edtsim.run_status"] == "interrupted"
    assert meta["duration"]["nanoseconds"] == at * S
    with Reader(out) as reader:
        scene_samples = at // 60 + 1  # edtsim.scene: every 60 s
        expected = (int(at / DT_S) + 1) * (2 + len(topic_map())) + scene_samples * len(SCENE_TOPICS)
        assert reader.message_count == meta["message_count"] == expected
        assert sum(1 for _ in reader.messages()) == reader.message_count


def test_the_interrupted_recording_can_be_reported(interrupted, tmp_path):
    out = interrupted[0]
    report = make_report(out / "run.mcap", tmp_path)
    assert "interrupted (Ctrl-C) at simulated time" in report.html.read_text()
    assert {"power", "orbit", "mass"} <= {f.name for f in report.figures}
