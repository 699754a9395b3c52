"""``--live``: the run (and a replay) served over the Foxglove WebSocket protocol, read by a real client.

The client is the ``websockets`` package speaking the Foxglove WebSocket protocol (subprotocol
``foxglove.sdk.v1``, the successor of ``foxglove.websocket.v1``): it reads the
advertised channels, subscribes to two, and decodes the binary message frames (opcode 1,
subscription id, log time, CDR payload) with edtsim's codec.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import os
import socket
import struct
import subprocess
import sys
import threading
import time

import pytest

websockets = pytest.importorskip("websockets")
pytest.importorskip("foxglove")

from components.contract import NS_PER_S  # noqa: E402
from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.live import LiveError, LiveObserver, LiveServer  # noqa: E402
from edtsim.orchestrator import Orchestrator  # noqa: E402
from edtsim.runtypes import CollectingObserver  # noqa: E402
from edtsim.scenario import find_scenario, load_scenario  # noqa: E402
from edtsim.transports.inprocess import make_handles  # noqa: E402
from edtwire import cdr  # noqa: E402

S = NS_PER_S
START = 324604800 * S  # the baseline's 1980-04-15T00:00:00Z
SUBPROTOCOL = "foxglove.sdk.v1"  # what foxglove-sdk 0.30 accepts (the successor of foxglove.websocket.v1)


async def collect(url: str, topics: list[str], count: int, timeout: float = 60.0) -> tuple[dict, dict]:
    """Connect, subscribe to ``topics``, return (channels advertised, topic → [(log time, payload)])."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    channels: dict[str, dict] = {}
    got: dict[str, list] = {t: [] for t in topics}
    subscribed: dict[int, str] = {}
    async with ws:
        while time.monotonic() < deadline and min(len(v) for v in got.values()) < count:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(0.1, deadline - time.monotonic()))
            except (TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "advertise":
                    for ch in msg["channels"]:
                        channels[ch["topic"]] = ch
                    todo = [t for t in topics if t in channels and t not in subscribed.values()]
                    if todo:
                        subs = [
                            {"id": 100 + i, "channelId": channels[t]["id"]} for i, t in enumerate(todo, len(subscribed))
                        ]
                        subscribed.update({s["id"]: t for s, t in zip(subs, todo)})
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            elif frame[0] == 0x01:  # MessageData
                sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
                got[subscribed[sub_id]].append((log_time, bytes(frame[13:])))
    return channels, got


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_run_is_served_live_with_utc_stamps_and_the_recorded_values():
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=600"])
    col = CollectingObserver()
    orch = Orchestrator(make_handles(sc), dt_ns=sc.dt_ns, n_steps=sc.n_steps, observers=[col], scenario=sc)
    orch.run()
    live = LiveObserver(port=0)
    live.on_start(col.meta)
    topics = ["/edt/tether/current", "/edt/orbit/r_eci"]
    result = {}

    def client():
        result["value"] = asyncio.run(collect(live.server.url, topics, count=len(col.samples), timeout=30))

    thread = threading.Thread(target=client)
    thread.start()
    time.sleep(1.0)  # connect and subscribe, then the run's samples
    for k, t, values in col.samples:
        live.on_step(k, t, values)
    thread.join(timeout=40)
    live.on_end(col.status)
    live.close()
    channels, got = result["value"]
    assert {"/clock", "/edt/sim_time", "/edt/scene/navsat", "/tf", "/edt/scene/markers"} <= set(channels)
    assert channels["/edt/tether/current"]["encoding"] == "cdr"
    assert channels["/edt/tether/current"]["schemaName"] == "std_msgs/msg/Float64"
    assert channels["/edt/orbit/r_eci"]["schemaEncoding"] == "ros2msg"
    expected = {t: values for _, t, values in col.samples}
    assert [t for t, _ in got["/edt/tether/current"]] == [START + t for t in expected]  # UTC log times
    for log_time, payload in got["/edt/tether/current"]:
        assert cdr.decode_float64(payload) == expected[log_time - START]["tether.current"]
    for log_time, payload in got["/edt/orbit/r_eci"]:
        stamp, frame, vector = cdr.decode_vector3_stamped(payload)
        assert stamp == log_time and frame in (b"eci", "eci")
        assert vector == tuple(expected[log_time - START]["orbit.r_eci"])


def cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli_main(argv)
    return code, err.getvalue()


def test_cli_run_live_and_a_port_in_use(tmp_path):
    port = free_port()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cmd = [sys.executable, "-m", "edtsim", "run", "baseline", "--days", "0.01", "--no-record", "--quiet"]
    proc = subprocess.Popen([*cmd, "--live", str(port), "--rate", "40"], stderr=subprocess.PIPE, text=True, env=env)
    try:
        _, got = asyncio.run(collect(f"ws://127.0.0.1:{port}", ["/clock", "/edt/tether/current"], 5))
        # while it runs the port is taken: a clear error, exit 2, before any step
        code, err = cli(["run", "baseline", "--days", "0.01", "--no-record", "--quiet", "--live", str(port)])
        assert code == 2 and f"port {port} on 127.0.0.1 is in use" in err and "Traceback" not in err
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert len(got["/clock"]) >= 5 and len(got["/edt/tether/current"]) >= 5
    for log_time, payload in got["/clock"]:
        assert cdr.decode_clock(payload) == log_time and (log_time - START) % (10 * S) == 0
    times = [t for t, _ in got["/edt/tether/current"]]
    assert times == sorted(times) and all((t - START) % (10 * S) == 0 for t in times)
    code, err = cli(["run", "baseline", "--days", "0.01", "--no-record", "--rate", "5"])
    assert code == 2 and "--rate paces the live view" in err


def test_replay_live_serves_the_recording(tmp_path):
    out = tmp_path / "run"
    assert cli_main(["run", "baseline", "--days", "0.005", "--out", str(out), "--quiet"]) == 0
    port = free_port()
    cmd = [sys.executable, "-m", "edtsim", "replay", str(out / "run.mcap"), "--live", str(port), "--rate", "20"]
    proc = subprocess.Popen([*cmd, "--delay", "1.5", "--quiet"], stderr=subprocess.PIPE, text=True)
    try:
        _, got = asyncio.run(collect(f"ws://127.0.0.1:{port}", ["/edt/sim_time", "/edt/scene/navsat"], 2))
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    for log_time, payload in got["/edt/sim_time"]:
        assert cdr.decode_float64(payload) == (log_time - START) / S
    assert len(got["/edt/scene/navsat"]) >= 2


def test_bad_ports_and_rates_are_clear_errors():
    server = LiveServer(0)
    try:
        with pytest.raises(LiveError, match=rf"port {server.port} on 127.0.0.1 is in use"):
            LiveServer(server.port)
    finally:
        server.stop()
    with pytest.raises(LiveError, match=r"\[1, 65535\]"):
        LiveServer(70000)
    with pytest.raises(LiveError, match="> 0"):
        LiveServer(0, rate=-1.0)
