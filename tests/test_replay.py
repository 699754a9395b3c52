"""Reading recordings back (edtsim/replay.py), replacing components by their recording
(edtsim/transports/replay.py, ``edtsim run --replay --replace``) and publishing a recording
onto a ROS 2 graph (``edtsim replay``).

References: the ``mcap`` reader (message bytes, order) and ``mcap_ros2``'s decoder (values),
rosbags' serialiser (big-endian CDR), the orchestrator's own samples (CollectingObserver), and an rclpy subscriber.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore
from toys import Acc, Alg, Signals

from components.contract import NS_PER_S
from edtsim.cli import main as cli_main
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import McapRecorder
from edtsim.replay import FIXED_TYPES, Recording, RecordingError, parse_rate
from edtsim.runner import run_scenario
from edtsim.runtypes import CollectingObserver
from edtsim.scenario import find_scenario, load_scenario
from edtsim.transports.inprocess import InProcessHandle
from edtsim.transports.replay import ReplayError, ReplayHandle, load_replay, make_handles
from edtwire import cdr
from edtwire.topics import CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED, topic_map

S = NS_PER_S
KILTED = get_typestore(Stores.ROS2_KILTED)
T = KILTED.types


def toy_recording(path: Path, n: int = 40, chunk_size: int = 1500) -> tuple[Path, CollectingObserver]:
    hs = {"sig": InProcessHandle(Signals(scale=3.0)), "acc": InProcessHandle(Acc()), "alg": InProcessHandle(Alg())}
    col = CollectingObserver()
    rec = McapRecorder(path, chunk_size=chunk_size)
    Orchestrator(hs, dt_ns=10 * S, n_steps=n, observers=[col, rec]).run()
    return path, col


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    return toy_recording(tmp_path_factory.mktemp("toy") / "run.mcap")


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """A 300 s baseline run (31 samples), recorded, and its scenario."""
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=300"])
    out = tmp_path_factory.mktemp("baseline") / "run"
    result = run_scenario(sc, out)
    return sc, out, result


def as_python(v):
    return tuple(float(x) for x in v) if np.ndim(v) else v.item()


# --- Recording: columns and raw messages ---------------------------------------------------------


def test_series_holds_exactly_what_the_orchestrator_gave_the_recorder(toy):
    path, col = toy
    rec = Recording(path)
    series = rec.series()
    times = [t for _, t, _ in col.samples]
    assert np.array_equal(series["/clock"].t_ns, times) and np.array_equal(series["/clock"].values, times)
    for spec in topic_map(col.meta.classes):
        s = series[spec.topic]
        assert s.t_ns.tolist() == times
        assert [as_python(v) for v in s.values] == [values[spec.key] for _, _, values in col.samples], spec.key
    assert series["/edt/sig/n"].values.dtype == np.int32 and series["/edt/sig/flag"].values.dtype == bool
    assert series["/edt/sig/w_body"].values.shape == (41, 3)
    assert rec.signal("acc.x").values.tolist() == col.series("acc.x")


def test_vectorised_path_equals_the_message_by_message_path(toy, monkeypatch):
    path, _ = toy
    fast = Recording(path).series()
    slow_rec = Recording(path)

    def no_fast_path():
        from edtsim.replay import _FastPathUnavailable

        raise _FastPathUnavailable("forced")

    monkeypatch.setattr(slow_rec, "_chunk_indexes", no_fast_path)
    slow = slow_rec.series()
    assert set(fast) == set(slow)
    for topic in fast:
        assert np.array_equal(fast[topic].t_ns, slow[topic].t_ns), topic
        assert np.array_equal(fast[topic].values, slow[topic].values), topic


def library_columns(path: Path) -> dict[str, tuple[list[int], list]]:
    """Topic → (log times, values) of every message, decoded by mcap + mcap_ros2 (log-time order)."""
    out: dict[str, tuple[list[int], list]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            if schema.name == CLOCK_TYPE:
                value = msg.clock.sec * S + msg.clock.nanosec
            elif schema.name == TYPE_VECTOR3_STAMPED:
                value = (msg.vector.x, msg.vector.y, msg.vector.z)
            else:
                value = getattr(msg, "data", msg)  # the scene messages (edtsim.scene): the message itself
            ts, vs = out.setdefault(channel.topic, ([], []))
            ts.append(message.log_time)
            vs.append(value)
    return out


@pytest.mark.parametrize("which", ["toy", "baseline"])
def test_vectorised_series_equal_mcap_ros2_on_every_message(which, toy, baseline):
    """The fast path (values gathered from the chunk bytes) against the library decoder, bit for bit."""
    path = toy[0] if which == "toy" else baseline[1] / "run.mcap"
    rec = Recording(path)
    series = rec.series()
    reference = library_columns(path)
    scene = {t for t in reference if rec.topics[t].msg_type not in FIXED_TYPES}  # edtsim.scene, not columns
    assert scene == (set() if which == "toy" else {"/edt/scene/navsat", "/tf", "/edt/scene/markers"})
    assert set(series) == set(reference) - scene
    assert rec.log_offset_ns == (324604800 * S if which == "baseline" else 0)  # baseline: 1980-04-15
    for topic, s in series.items():
        ts, vs = reference[topic]
        assert s.t_ns.tolist() == [t - rec.log_offset_ns for t in ts], topic  # simulation time
        values = np.asarray(vs, dtype=s.values.dtype).reshape(s.values.shape)
        assert values.tobytes() == s.values.tobytes(), topic  # bit for bit (NaN, −0.0 included)


def test_a_chunk_index_that_points_elsewhere_is_a_clear_error(toy, tmp_path):
    data = bytearray(toy[0].read_bytes())
    chunk = min(Recording(toy[0])._summary.chunk_indexes, key=lambda c: c.chunk_start_offset)  # noqa: SLF001
    data[chunk.chunk_start_offset] = 0x7F  # no longer a chunk record
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    # found when the file is opened, before any chunk is read
    with pytest.raises(
        RecordingError, match=f"corrupt record at offset {chunk.chunk_start_offset}: unknown record opcode"
    ):
        Recording(bad).series()


def test_messages_are_the_recorded_bytes_in_log_time_order(toy):
    path, col = toy
    with open(path, "rb") as f:
        reference = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages(log_time_order=True)]
    ours = list(Recording(path).messages())
    assert ours == reference
    assert len(ours) == 41 * (2 + len(topic_map(col.meta.classes)))
    # within one log time: file order, /clock first
    assert [t for t, _, _ in ours[:1]] == ["/clock"] and ours[0][1] == 0


def test_messages_window_and_topic_selection(toy):
    rec = Recording(toy[0])
    chosen = rec.select(["/edt/acc/*", "/clock"])
    assert chosen == ["/clock", "/edt/acc/x", "/edt/acc/u_init", "/edt/acc/t_first"]
    window = list(rec.messages(chosen, start_ns=100 * S, end_ns=200 * S))
    assert {t for t, _, _ in window} == set(chosen)
    assert sorted({t for _, t, _ in window}) == [k * 10 * S for k in range(10, 21)]  # both ends included
    assert len(window) == 11 * 4
    with pytest.raises(RecordingError, match=r"no topic matches \['/edt/nothing/\*'\]"):
        rec.select(["/edt/nothing/*"])


def test_a_truncated_recording_is_read_up_to_its_last_complete_record(toy, tmp_path):
    data = toy[0].read_bytes()
    chunks = sorted(Recording(toy[0])._summary.chunk_indexes, key=lambda c: c.chunk_start_offset)  # noqa: SLF001
    middle = chunks[len(chunks) // 2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: middle.chunk_start_offset + 20])  # killed while writing that chunk
    with pytest.raises(RecordingError, match=f"truncated at {middle.chunk_start_offset}: a CHUNK record") as err:
        Recording(cut)  # never read silently
    assert "--allow-partial" in str(err.value) and "edtsim recover" in str(err.value)
    rec = Recording(cut, allow_partial=True)
    assert rec.partial and rec.integrity.usable_chunks == len(chunks) // 2
    assert "truncated at" in rec.damage_note()
    full = Recording(toy[0]).series()
    part = rec.series()
    n = len(part["/edt/acc/x"])
    assert n * 10 * S == middle.message_start_time  # every sample before the cut chunk
    for topic, s in part.items():
        assert np.array_equal(s.values, full[topic].values[: len(s)]), topic


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(allow_nan=False, width=64),
    n=st.integers(-(2**31), 2**31 - 1),
    b=st.booleans(),
    t=st.integers(0, 2**31 * S - 1),
    frame=st.text(alphabet="abcdefghij_", min_size=0, max_size=12),
)
def test_the_cdr_decoder_reads_both_byte_orders(x, n, b, t, frame):
    sec, nanosec = divmod(t, S)
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    msgs = {
        TYPE_FLOAT64: (T[TYPE_FLOAT64](data=x), x),
        TYPE_INT32: (T[TYPE_INT32](data=n), n),
        TYPE_BOOL: (T[TYPE_BOOL](data=b), b),
        CLOCK_TYPE: (T[CLOCK_TYPE](clock=stamp), t),
        TYPE_VECTOR3_STAMPED: (
            T[TYPE_VECTOR3_STAMPED](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame),
                vector=T["geometry_msgs/msg/Vector3"](x=x, y=-x, z=1.5),
            ),
            (x, -x, 1.5),
        ),
    }
    for msg_type, (msg, value) in msgs.items():
        for little in (True, False):
            raw = bytes(KILTED.serialize_cdr(msg, msg_type, little_endian=little))
            assert cdr.decode(msg_type, raw) == value, (msg_type, little)


def test_rate_argument():
    assert parse_rate("max") is None and parse_rate("0") is None and parse_rate("2.5") == 2.5
    with pytest.raises(RecordingError, match="rate"):
        parse_rate("-1")
    with pytest.raises(RecordingError, match="rate"):
        parse_rate("fast-ish")


def test_not_a_recording(tmp_path):
    (tmp_path / "x.mcap").write_text("hello")
    with pytest.raises(RecordingError, match="not a readable MCAP file"):
        Recording(tmp_path / "x.mcap")
    with pytest.raises(RecordingError, match="no such recording"):
        Recording(tmp_path / "missing.mcap")


# --- replace components by their recording -----------------------------------------------------


def test_replaying_the_environment_reproduces_the_run_bit_for_bit(baseline, tmp_path):
    sc, out, original = baseline
    replayed = run_scenario(
        sc,
        tmp_path / "re",
        transport="replay",
        transport_options={"replay": out / "run.mcap", "replace": ["environment"]},
    )
    a = Recording(out / "run.mcap").series()
    b = Recording(tmp_path / "re" / "run.mcap").series()
    assert set(a) == set(b) and len(a) == 2 + len(topic_map())  # /clock, /edt/sim_time, the signals
    for topic in a:
        assert np.array_equal(a[topic].t_ns, b[topic].t_ns), topic
        assert np.array_equal(a[topic].values, b[topic].values), topic  # exact, every channel
    keep = {k: v for k, v in original.summary.items() if k != "run"}
    assert {k: v for k, v in replayed.summary.items() if k != "run"} == keep
    assert replayed.summary["run"]["transport"] == "replay"
    assert Recording(tmp_path / "re" / "run.mcap").edtsim["transport"] == "replay"


def test_replaying_several_components(baseline):
    sc, out, original = baseline
    hs = make_handles(sc, replay=out / "run.mcap", replace=["environment", "orbit"])
    assert list(hs) == list(sc.components)
    assert isinstance(hs["orbit"], ReplayHandle) and isinstance(hs["environment"], ReplayHandle)
    assert not isinstance(hs["tether"], ReplayHandle)
    col = CollectingObserver()
    Orchestrator(hs, dt_ns=sc.dt_ns, n_steps=sc.n_steps, observers=[col]).run()
    rec = Recording(out / "run.mcap")
    assert col.series("tether.current") == rec.signal("tether.current").values.tolist()
    assert col.series("orbit.r_eci") == [tuple(v) for v in rec.signal("orbit.r_eci").values.tolist()]


def test_a_changed_controller_runs_against_the_recorded_environment(baseline, tmp_path, capsys):
    sc, out, original = baseline
    new = tmp_path / "limited"
    rc = cli_main(
        [
            "run",
            "--replay",
            str(out / "run.mcap"),
            "--replace",
            "environment",
            "--set",
            "controller.strategy=limited",
            "--set",
            "controller.power_upper=25000",
            "--set",
            "controller.power_lower=10000",
            "--quiet",
            "--out",
            str(new),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    summary = json.loads((new / "summary.json").read_text())
    assert summary["scenario"]["controller"]["strategy"] == "limited"  # the recorded scenario + --set
    a, b = Recording(out / "run.mcap"), Recording(new / "run.mcap")
    for spec in topic_map():
        if spec.component == "environment":
            assert np.array_equal(a.series([spec.topic])[spec.topic].values, b.series([spec.topic])[spec.topic].values)
    p_new = b.signal("tether.load_power").values
    assert p_new.max() <= 25000 * (1 + 1e-9)  # the new controller's upper limit holds
    assert a.signal("tether.load_power").values.max() > 25000  # the original (max power) exceeded it


def test_mismatches_are_clear_errors_before_the_run(baseline, toy, tmp_path):
    sc, out, _ = baseline
    log = out / "run.mcap"
    with pytest.raises(ReplayError, match=r"dt differs: the log is sampled every 10 s, the scenario steps 5 s"):
        load_replay(log, ["environment"], sc.with_overrides(["dt_s=5"]))
    with pytest.raises(ReplayError, match=r"the log ends at t = 300 s \(30 steps\), the run needs 600 s \(60 steps\)"):
        load_replay(log, ["environment"], sc.with_overrides(["duration_s=600"]))
    with pytest.raises(ReplayError, match="start differs"):
        load_replay(log, ["environment"], sc.with_overrides(["start=1980-04-16T00:00:00Z"]))
    with pytest.raises(ReplayError) as info:
        load_replay(toy[0], ["environment", "weather"], sc)
    assert "['weather'] not in the scenario's components" in str(info.value)
    with pytest.raises(ReplayError) as info:
        load_replay(toy[0], ["environment"], sc)
    text = str(info.value)
    assert "the log lacks signal environment.b_eci (topic /edt/environment/b_eci)" in text
    assert "the log lacks signal environment.in_eclipse" in text
    with pytest.raises(ReplayError, match="needs a recording"):
        make_handles(sc, replace=["environment"])
    # a shorter run than the log is fine (a prefix of the grid)
    hs = load_replay(log, ["environment"], sc.with_overrides(["duration_s=100"]))
    assert hs["environment"].n_samples == 11


def test_cli_replay_errors_exit_2(baseline, tmp_path, capsys):
    sc, out, _ = baseline
    assert cli_main(["run", "baseline", "--replace", "environment", "--out", str(tmp_path / "a")]) == 2
    assert "--replace needs --replay" in capsys.readouterr().err
    assert cli_main(["run", "--replay", str(out / "run.mcap"), "--out", str(tmp_path / "b")]) == 2
    assert "--replay needs --replace" in capsys.readouterr().err
    args = ["run", "--replay", str(out / "run.mcap"), "--replace", "environment", "--dt", "5", "--quiet"]
    assert cli_main([*args, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "dt differs" in err and "Traceback" not in err
    assert not (tmp_path / "c" / "run.mcap").exists()  # refused before the run started


def test_replay_handle_protocol(baseline):
    sc, out, _ = baseline
    h = load_replay(out / "run.mcap", ["environment"], sc)["environment"]
    rec = Recording(out / "run.mcap")
    rho = rec.signal("environment.rho_atm").values
    h.initialize(0)
    assert h.get_outputs()["rho_atm"] == rho[0]
    h.set_inputs({"altitude": 1.0})  # accepted, ignored
    h.step(20 * S, 10 * S)
    assert h.get_outputs()["rho_atm"] == rho[3]
    state = h.get_state()
    h.step(30 * S, 10 * S)
    h.set_state(state)
    assert h.get_outputs()["rho_atm"] == rho[3]
    assert isinstance(h.get_outputs()["in_eclipse"], bool) and len(h.get_outputs()["b_eci"]) == 3
    from components.contract import StepError

    with pytest.raises(StepError, match="sampled every"):
        h.step(30 * S, 5 * S)
    with pytest.raises(StepError, match="ends at t = 300 s"):
        h.step(300 * S, 10 * S)
    h.terminate()
    h.terminate()


# --- publishing onto a ROS 2 graph ---------------------------------------------------------------


def _subscriber(topics: dict[str, str]):
    """An rclpy node in this process that keeps every message of ``topics`` (name → type)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from edtwire.msgdefs import message_class

    ctx = Context()
    rclpy.init(args=[], context=ctx)
    node = rclpy.create_node("edtsim_test_listener", context=ctx)
    got: dict[str, list] = {t: [] for t in topics}
    for topic, msg_type in topics.items():
        reliability = ReliabilityPolicy.BEST_EFFORT if topic == "/clock" else ReliabilityPolicy.RELIABLE
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=reliability)
        node.create_subscription(message_class(msg_type), topic, lambda m, t=topic: got[t].append(m), qos)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    return ctx, node, executor, got


def _value(msg_type, msg):
    if msg_type == CLOCK_TYPE:
        return msg.clock.sec * S + msg.clock.nanosec
    if msg_type == TYPE_VECTOR3_STAMPED:
        return (msg.vector.x, msg.vector.y, msg.vector.z)
    return msg.data


@pytest.mark.ros
def test_edtsim_replay_publishes_every_message_in_order_with_the_recorded_values(toy):
    pytest.importorskip("rclpy")
    path, col = toy
    rec = Recording(path)
    topics = {t: info.msg_type for t, info in rec.topics.items()}
    ctx, node, executor, got = _subscriber(topics)
    env = dict(os.environ, PYTHONUNBUFFERED="1")  # ROS_DOMAIN_ID from conftest (unique per session)
    # 400 s of simulation at 400× real time: 1 s of publishing, after all subscriptions matched
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "edtsim",
            "replay",
            str(path),
            "--rate",
            "400",
            "--wait-for-subscribers",
            str(len(topics)),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        expected = rec.series()
        n_expected = sum(len(s) for s in expected.values())
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and sum(len(v) for v in got.values()) < n_expected:
            executor.spin_once(timeout_sec=0.05)
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
        _, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 0, stderr
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        import rclpy

        rclpy.shutdown(context=ctx)
    assert "published 410 messages on 10 topics and 41 /clock ticks, t = 0 … 400 s" in stderr  # /edt/sim_time too
    for topic, s in expected.items():
        values = [_value(topics[topic], m) for m in got[topic]]
        assert values == [as_python(v) for v in s.values], topic  # every message, in order, exact values
    frames = {spec.topic: spec.signal.frame for spec in topic_map(col.meta.classes) if spec.signal.frame}
    for topic, frame in frames.items():
        assert {m.header.frame_id for m in got[topic]} == {frame}
        assert [m.header.stamp.sec for m in got[topic]] == [int(t) // S for t in expected[topic].t_ns]


@pytest.mark.ros
def test_play_window_topics_and_loop(toy):
    pytest.importorskip("rclpy")
    from edtsim.replay import play

    path, _ = toy
    topics = {"/edt/acc/x": TYPE_FLOAT64, "/clock": CLOCK_TYPE, "/edt/sig/n": TYPE_INT32}
    ctx, node, executor, got = _subscriber(topics)
    result = {}

    def player():
        result["stats"] = play(
            path,
            rate=None,
            topics=["/edt/acc/x", "/edt/sig/*"],
            start_s=100,
            end_s=150,
            loop=True,
            max_loops=2,
            wait_for_subscribers=3,
            wait_timeout_s=30,
            node_name="edtsim_test_player",
        )

    thread = threading.Thread(target=player)
    thread.start()
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (
            thread.is_alive() or len(got["/edt/acc/x"]) < 12 or len(got["/edt/sig/n"]) < 12
        ):
            executor.spin_once(timeout_sec=0.05)
    finally:
        thread.join(timeout=30)
        node.destroy_node()
        import rclpy

        rclpy.shutdown(context=ctx)
    stats = result["stats"]
    assert stats.loops == 2 and stats.first_ns == 100 * S and stats.last_ns == 150 * S
    # recording order; the recorded /clock is not re-published (the player drives /clock itself)
    sig = ("/edt/sig/r", "/edt/sig/n", "/edt/sig/flag", "/edt/sig/v_eci", "/edt/sig/w_body")
    assert stats.topics == (*sig, "/edt/acc/x")
    x = Recording(path).signal("acc.x").values[10:16].tolist()
    assert [m.data for m in got["/edt/acc/x"]] == x + x  # the window, twice
    n = Recording(path).signal("sig.n").values[10:16].tolist()
    assert [m.data for m in got["/edt/sig/n"]] == n + n
    ticks = [_value(CLOCK_TYPE, m) for m in got["/clock"]]
    assert stats.clock_ticks == 12  # one per recorded time of the window, per pass
    assert ticks and set(ticks) <= {k * 10 * S for k in range(10, 16)}  # best effort: some may be dropped


# --- recordings of the previous time convention (log time = simulation time) ---------------------

#: a 0.002-day baseline recorded before log times became UTC (log time from 0, no log_time_offset_ns)
OLD_FORMAT = Path(__file__).resolve().parent / "data" / "recordings" / "baseline-old-format.mcap"


def test_an_old_format_recording_is_recognised_and_read_in_simulation_time():
    old = Recording(OLD_FORMAT)
    assert "log_time_offset_ns" not in old.edtsim and old.time_base == "simulation" and old.log_offset_ns == 0
    assert old.time_range_ns[0] == 0
    s = old.signal("tether.current")
    assert s.t_ns[0] == 0 and np.array_equal(np.diff(s.t_ns), np.full(len(s) - 1, 10 * S))


def test_new_recordings_are_utc_and_read_in_simulation_time(baseline):
    _, out, _ = baseline
    rec = Recording(out / "run.mcap")
    assert rec.time_base == "utc" and rec.edtsim["start"] == "1980-04-15T00:00:00Z"
    assert rec.time_range_ns == (324604800 * S, 324604800 * S + 300 * S)
    s = rec.signal("tether.current")
    assert s.t_ns[0] == 0 and s.t_ns[-1] == 300 * S
    sim_time = rec.series(["/edt/sim_time"])["/edt/sim_time"]
    assert np.array_equal(sim_time.values, sim_time.t_ns / S)


def test_an_old_format_recording_replays_into_a_utc_recording(tmp_path):
    old = Recording(OLD_FORMAT)
    sc = old.scenario()
    result = run_scenario(
        sc, tmp_path / "re", transport="replay", transport_options={"replay": OLD_FORMAT, "replace": ["environment"]}
    )
    assert result.summary["run"]["status"] == "completed"
    new = Recording(tmp_path / "re" / "run.mcap")
    assert new.time_base == "utc" and new.time_range_ns[0] == new.log_offset_ns == 324604800 * S
    a, b = old.series(), new.series()
    for topic in (t for t in a if t.startswith("/edt/environment/")):
        assert np.array_equal(a[topic].t_ns, b[topic].t_ns), topic
        assert np.array_equal(a[topic].values, b[topic].values), topic
