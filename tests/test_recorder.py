"""MCAP recorder: hand-written CDR byte for byte against rosbags and mcap_ros2, and round trips.

Independent references: ``rosbags`` (typestore of its own ROS 2 Kilted message types,
``serialize_cdr`` / ``AnyReader``) and ``mcap`` + ``mcap_ros2`` (``serialize_dynamic``,
``DecoderFactory``).
"""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from toys import Acc, Alg, Faulty, Signals, toy_classes

from components.contract import NS_PER_S
from edtsim import __version__
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import SIM_TIME_TOPIC, TIME_CONVENTION, McapRecorder, log_time_offset_ns, read_metadata
from edtsim.runtypes import CollectingObserver, RunError
from edtsim.scenario import scenario_from_dict
from edtsim.transports.inprocess import InProcessHandle, make_handles
from edtwire import cdr
from edtwire.msgdefs import MSG_TEXT, full_definition
from edtwire.qos import CLOCK_QOS, SIGNAL_QOS
from edtwire.topics import CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED, topic_map

S = NS_PER_S
TS = get_typestore(Stores.ROS2_KILTED)
T = TS.types
SHARE = Path(__file__).resolve().parent.parent / ".venv" / "share"


def rosbags_bytes(msg, msgtype: str) -> bytes:
    return bytes(TS.serialize_cdr(msg, msgtype))


def stamp(t_ns: int):
    sec, nanosec = divmod(t_ns, S)
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


_ENCODERS = {t: serialize_dynamic(t, full_definition(t))[t] for t in (TYPE_FLOAT64, TYPE_INT32, TYPE_BOOL)}
_ENCODERS[TYPE_VECTOR3_STAMPED] = serialize_dynamic(TYPE_VECTOR3_STAMPED, full_definition(TYPE_VECTOR3_STAMPED))[
    TYPE_VECTOR3_STAMPED
]
_ENCODERS[CLOCK_TYPE] = serialize_dynamic(CLOCK_TYPE, full_definition(CLOCK_TYPE))[CLOCK_TYPE]


def layout_bytes(msg_type: str, frame_id: str | None, **fields) -> bytes:
    """The recorder's NumPy record layout filled with ``fields`` (the bytes it writes)."""
    arr = np.zeros(1, dtype=np.dtype(cdr.payload_layout(msg_type, frame_id)))
    arr["enc"] = cdr.ENCAPSULATION_U32
    for k, v in fields.items():
        arr[k] = v
    return arr.tobytes()


# --- CDR byte for byte --------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=True, width=64)


@settings(max_examples=200, deadline=None)
@given(x=finite)
def test_float64_matches_rosbags_and_mcap_ros2(x):
    ours = cdr.serialize_float64(x)
    assert ours == rosbags_bytes(T[TYPE_FLOAT64](data=x), TYPE_FLOAT64)
    assert ours == _ENCODERS[TYPE_FLOAT64]({"data": x})
    assert ours == layout_bytes(TYPE_FLOAT64, None, data=x)
    assert len(ours) == 12 and ours[:4] == b"\x00\x01\x00\x00"


@settings(max_examples=200, deadline=None)
@given(n=st.integers(cdr.INT32_MIN, cdr.INT32_MAX))
def test_int32_matches(n):
    ours = cdr.serialize_int32(n)
    assert ours == rosbags_bytes(T[TYPE_INT32](data=n), TYPE_INT32)
    assert ours == _ENCODERS[TYPE_INT32]({"data": n})
    assert ours == layout_bytes(TYPE_INT32, None, data=n)


def test_int32_range_is_checked():
    with pytest.raises(cdr.CdrError):
        cdr.serialize_int32(2**31)


@pytest.mark.parametrize("b", [True, False])
def test_bool_matches(b):
    ours = cdr.serialize_bool(b)
    assert ours == rosbags_bytes(T[TYPE_BOOL](data=b), TYPE_BOOL)
    assert ours == _ENCODERS[TYPE_BOOL]({"data": b})
    assert ours == layout_bytes(TYPE_BOOL, None, data=b)
    assert len(ours) == 5


@settings(max_examples=100, deadline=None)
@given(t=st.integers(0, (2**31 - 1) * S + S - 1))
def test_clock_matches(t):
    ours = cdr.serialize_clock(t)
    sec, nanosec = divmod(t, S)
    assert ours == rosbags_bytes(T[CLOCK_TYPE](clock=stamp(t)), CLOCK_TYPE)
    assert ours == _ENCODERS[CLOCK_TYPE]({"clock": {"sec": sec, "nanosec": nanosec}})
    assert ours == layout_bytes(CLOCK_TYPE, None, sec=sec, nanosec=nanosec)


@settings(max_examples=200, deadline=None)
@given(
    t=st.integers(0, 10**15),
    frame=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=0, max_size=17),
    v=st.tuples(finite, finite, finite),
)
def test_vector3_stamped_matches_for_every_frame_length(t, frame, v):
    ours = cdr.serialize_vector3_stamped(t, frame, v)
    msg = T[TYPE_VECTOR3_STAMPED](
        header=T["std_msgs/msg/Header"](stamp=stamp(t), frame_id=frame),
        vector=T["geometry_msgs/msg/Vector3"](x=v[0], y=v[1], z=v[2]),
    )
    assert ours == rosbags_bytes(msg, TYPE_VECTOR3_STAMPED)
    sec, nanosec = divmod(t, S)
    d = {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame}, "vector": dict(zip("xyz", v))}
    assert ours == _ENCODERS[TYPE_VECTOR3_STAMPED](d)
    fields = {"sec": sec, "nanosec": nanosec, "flen": len(frame) + 1, "frame": frame.encode(), "x": v[0]}
    fields.update(y=v[1], z=v[2])
    assert ours == layout_bytes(TYPE_VECTOR3_STAMPED, frame, **fields)
    # the vector starts 8-aligned relative to the payload (after the 4-byte encapsulation)
    assert (len(ours) - 4 - 24) % 8 == 0 and len(ours) - 4 - 24 >= 12 + len(frame) + 1


def test_vector3_stamped_eci_layout_is_the_documented_one():
    raw = cdr.serialize_vector3_stamped(12 * S + 5, "eci", (1.0, 2.0, 3.0))
    assert raw.hex() == ("000100000c000000050000000400000065636900000000000000f03f00000000000000400000000000000840")


# --- message definitions --------------------------------------------------------------------------


def test_embedded_msg_texts_equal_the_installed_ros2_interfaces():
    if not SHARE.is_dir():
        pytest.skip("no ROS 2 share directory in this environment")
    for name, text in MSG_TEXT.items():
        pkg, _, typ = name.split("/")
        path = SHARE / pkg / "msg" / f"{typ}.msg"
        if path.exists():
            assert path.read_text() == text, name


def test_full_definition_follows_rosbag2():
    text = full_definition(TYPE_VECTOR3_STAMPED)
    sep = "\n" + "=" * 80 + "\n"
    parts = text.split(sep)
    assert parts[0] == MSG_TEXT[TYPE_VECTOR3_STAMPED]
    # dependencies depth-first in sorted order, named as written in the field
    assert [p.splitlines()[0] for p in parts[1:]] == [
        "MSG: geometry_msgs/Vector3",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    assert full_definition(TYPE_FLOAT64) == MSG_TEXT[TYPE_FLOAT64]
    assert full_definition(CLOCK_TYPE).endswith(
        "MSG: builtin_interfaces/Time\n" + MSG_TEXT["builtin_interfaces/msg/Time"]
    )
    # rosbags parses it into the same field structure as its own store
    from rosbags.typesys import get_types_from_msg

    types = get_types_from_msg(MSG_TEXT[TYPE_VECTOR3_STAMPED], TYPE_VECTOR3_STAMPED)
    assert [f[0] for f in types[TYPE_VECTOR3_STAMPED][1]] == ["header", "vector"]


# --- round trips ------------------------------------------------------------------------------------


def record(tmp_path, n=50, chunk_size=2000, compression="zstd", hs=None, scenario=None, end_metadata=None):
    hs = hs or {
        "sig": InProcessHandle(Signals(scale=3.0)),
        "acc": InProcessHandle(Acc()),
        "alg": InProcessHandle(Alg()),
    }
    col = CollectingObserver()
    path = tmp_path / "run.mcap"
    rec = McapRecorder(path, chunk_size=chunk_size, compression=compression, end_metadata=end_metadata)
    orch = Orchestrator(hs, dt_ns=10 * S, n_steps=n, observers=[col, rec], scenario=scenario)
    return path, col, rec, orch


def expected_messages(col, classes):
    """(topic, t) → expected value, from what the orchestrator gave the observers."""
    out = {}
    for _, t, values in col.samples:
        out[("/clock", t)] = t
        out[(SIM_TIME_TOPIC, t)] = t / S
        for spec in topic_map(classes):
            out[(spec.topic, t)] = values[spec.key]
    return out


def _decoded_value(msg_type, msg):
    if msg_type == CLOCK_TYPE:
        return msg.clock.sec * S + msg.clock.nanosec
    if msg_type == TYPE_VECTOR3_STAMPED:
        return (msg.vector.x, msg.vector.y, msg.vector.z)
    return msg.data


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_round_trip_with_mcap_and_mcap_ros2(tmp_path, compression):
    path, col, rec, orch = record(tmp_path, compression=compression)
    orch.run()
    expected = expected_messages(col, orch.classes)
    frames = {s.topic: s.signal.frame for s in topic_map(orch.classes)}
    seen = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2" and header.library == f"edtsim/{__version__}"
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        for schema in summary.schemas.values():
            assert schema.data.decode() == full_definition(schema.name)
        assert summary.statistics.message_count == len(expected) == 51 * 11
        assert summary.statistics.chunk_count > 5  # several chunks of whole steps
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert message.log_time == message.publish_time
            assert message.sequence == message.log_time // (10 * S)
            key = (channel.topic, message.log_time)
            assert key not in seen
            seen[key] = _decoded_value(schema.name, decoded)
            if schema.name == TYPE_VECTOR3_STAMPED:
                assert decoded.header.frame_id == frames[channel.topic]
                assert decoded.header.stamp.sec * S + decoded.header.stamp.nanosec == message.log_time
    assert seen == expected


def test_round_trip_with_rosbags_anyreader(tmp_path):
    path, col, rec, orch = record(tmp_path, n=40)
    orch.run()
    expected = expected_messages(col, orch.classes)
    seen = {}
    with AnyReader([path], default_typestore=TS) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert set(conns) == {t for t, _ in expected}
        assert conns["/clock"].ext.offered_qos_profiles[0].reliability.name == "BEST_EFFORT"
        assert conns["/clock"].ext.offered_qos_profiles[0].depth == 1
        assert conns["/edt/acc/x"].ext.offered_qos_profiles[0].reliability.name == "RELIABLE"
        assert conns["/edt/acc/x"].ext.offered_qos_profiles[0].depth == 10
        assert all(c.msgcount == 41 for c in reader.connections)
        for conn, t, raw in reader.messages():
            seen[(conn.topic, t)] = _decoded_value(conn.msgtype, reader.deserialize(raw, conn.msgtype))
    assert seen == expected
    # spot check of the values themselves (toys.Signals): v_eci = (3 t, −2.5e-5 t, 7e3)
    assert seen[("/edt/sig/v_eci", 400 * S)] == (1200.0, -2.5e-5 * 400.0, 7e3)
    assert seen[("/edt/sig/n", 50 * S)] == 2 - (2**31 - 1)
    assert seen[("/edt/acc/x", 30 * S)] == 13.0


def test_qos_metadata_is_rosbag2_yaml(tmp_path):
    path, _, _, orch = record(tmp_path, n=2)
    orch.run()
    with open(path, "rb") as f:
        channels = make_reader(f).get_summary().channels.values()
    for ch in channels:
        (profile,) = yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert profile == (CLOCK_QOS if ch.topic == "/clock" else SIGNAL_QOS)
        assert set(profile) == {
            "history",
            "depth",
            "reliability",
            "durability",
            "deadline",
            "lifespan",
            "liveliness",
            "liveliness_lease_duration",
            "avoid_ros_namespace_conventions",
        }
        assert profile["durability"] == "volatile" and profile["history"] == "keep_last"


def test_metadata_records(tmp_path):
    sc = scenario_from_dict({"name": "meta", "dt_s": 10, "duration_s": 100}, classes=toy_classes("sig", "acc", "alg"))
    hs = make_handles(sc, classes=toy_classes("sig", "acc", "alg"))
    path, _, _, orch = record(tmp_path, n=3, hs=hs, scenario=sc, end_metadata=lambda st: {"summary": {"json": "{}"}})
    status = orch.run()
    meta = read_metadata(path)
    assert list(meta) == ["edtsim", "scenario", "run", "summary", "rosbag2"]
    assert meta["edtsim"]["software_version"] == __version__
    assert meta["edtsim"]["time_convention"] == TIME_CONVENTION
    assert meta["edtsim"]["start"] == sc.start and float(meta["edtsim"]["epoch_unix"]) == sc.epoch_unix
    assert meta["edtsim"]["dt_ns"] == str(10 * S) and meta["edtsim"]["order"] == "sig,acc,alg"
    assert yaml.safe_load(meta["scenario"]["yaml"]) == sc.canonical()
    assert meta["scenario"]["digest"] == sc.digest()
    assert meta["run"]["status"] == "completed" and meta["run"]["t_end_ns"] == str(status.t_end_ns)


def test_file_is_valid_up_to_the_last_complete_step_after_a_failure(tmp_path):
    hs = {
        "acc": InProcessHandle(Acc()),
        "alg": InProcessHandle(Alg()),
        "faulty": InProcessHandle(Faulty(fail_at_step=7)),
    }
    path, col, rec, orch = record(tmp_path, n=20, chunk_size=300, hs=hs)
    with pytest.raises(RunError):
        orch.run()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        stats = reader.get_summary().statistics
        times = sorted({m.log_time for _, _, m in reader.iter_messages()})
    assert times == [k * 10 * S for k in range(8)]  # t0 … t7: the last complete step
    assert stats.message_count == 8 * stats.channel_count
    meta = read_metadata(path)
    assert meta["run"]["status"] == "failed" and "faulty" in meta["run"]["error"]
    # a reader that does not use the summary (a truncated file would be read like this)
    with open(path, "rb") as f:
        assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) == stats.message_count


def test_memory_is_bounded_by_one_chunk(tmp_path):
    class Peak(McapRecorder):
        peak = 0

        def on_step(self, k, t_ns, values):
            super().on_step(k, t_ns, values)
            Peak.peak = max(Peak.peak, self.held_steps)

    hs = {"acc": InProcessHandle(Acc(gain=0.0)), "alg": InProcessHandle(Alg())}
    rec = Peak(tmp_path / "run.mcap", chunk_size=4096)
    Orchestrator(hs, dt_ns=S, n_steps=3000, observers=[rec]).run()
    assert 0 < Peak.peak <= rec._steps_per_chunk < 3000
    assert rec.chunk_count == math.ceil(3001 / rec._steps_per_chunk)


@pytest.mark.parametrize(
    ("start", "offset_s"),
    [("1980-04-15T00:00:00Z", 324604800), ("2025-06-01T12:30:00Z", 1748781000), ("1969-07-20T20:17:00Z", 0)],
)
def test_log_times_are_utc_from_the_scenario_start(tmp_path, start, offset_s):
    """log time = header.stamp = /clock = start + t (UTC ns); before 1970 the offset is 0 (log time = t)."""
    classes = toy_classes("sig", "acc", "alg")
    sc = scenario_from_dict({"name": "utc", "start": start, "dt_s": 10, "duration_s": 30}, classes=classes)
    assert log_time_offset_ns(sc.epoch_unix) == offset_s * S
    path, col, _, orch = record(tmp_path, n=3, hs=make_handles(sc, classes=classes), scenario=sc)
    orch.run()
    assert read_metadata(path)["edtsim"]["log_time_offset_ns"] == str(offset_s * S)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        assert reader.get_summary().statistics.message_start_time == offset_s * S
        seen = 0
        for schema, channel, message, msg in reader.iter_decoded_messages():
            t = message.log_time - offset_s * S
            assert t in (0, 10 * S, 20 * S, 30 * S) and message.publish_time == message.log_time
            if schema.name == CLOCK_TYPE:
                assert msg.clock.sec * S + msg.clock.nanosec == message.log_time
            elif schema.name == TYPE_VECTOR3_STAMPED:
                assert msg.header.stamp.sec * S + msg.header.stamp.nanosec == message.log_time
            elif channel.topic == SIM_TIME_TOPIC:
                assert msg.data == t / S
            seen += 1
    assert seen == 4 * (2 + len(topic_map(classes)))
    with AnyReader([path], default_typestore=TS) as reader:  # rosbags reads the UTC file
        assert reader.start_time == offset_s * S


def test_negative_time_is_refused(tmp_path):
    hs = {"acc": InProcessHandle(Acc()), "alg": InProcessHandle(Alg())}
    rec = McapRecorder(tmp_path / "run.mcap")
    with pytest.raises(RunError, match="unsigned"):
        Orchestrator(hs, dt_ns=S, n_steps=2, t0_ns=-5 * S, observers=[rec]).run()


# --- the block fast path against the library's add_message ---------------------------------------


def replay_into(path, col, *, vectorised, compression="zstd", chunk_size=1500, background=True):
    """Feed a recorder what the orchestrator gave ``col`` (same status: byte-comparable files)."""
    rec = McapRecorder(
        path, chunk_size=chunk_size, compression=compression, vectorised=vectorised, background=background
    )
    rec.on_start(col.meta)
    for k, t, values in col.samples:
        rec.on_step(k, t, values)
    rec.on_end(col.status)
    return rec


def test_this_mcap_supports_the_block_fast_path():
    """Fails loudly when an mcap release changes the Writer internals edtsim.mcap_fast fills."""
    import io

    from mcap.writer import Writer

    from edtsim import mcap_fast

    assert mcap_fast.block_writes_supported(Writer(io.BytesIO()))


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_block_fast_path_writes_the_file_add_message_writes(tmp_path, compression):
    _, col, _, orch = record(tmp_path, n=60)
    orch.run()
    # the same file name in both: the rosbag2 record names it
    fast_path, slow_path = tmp_path / "fast" / "run.mcap", tmp_path / "slow" / "run.mcap"
    fast = replay_into(fast_path, col, vectorised=True, compression=compression)
    slow = replay_into(slow_path, col, vectorised=False, compression=compression)
    assert fast._fast and not slow._fast  # noqa: SLF001
    assert fast.chunk_count == slow.chunk_count > 5
    assert fast_path.read_bytes() == slow_path.read_bytes()
    # and every message, decoded by mcap_ros2, is what the orchestrator gave (CRCs checked)
    expected = expected_messages(col, orch.classes)
    with open(fast_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        seen = {(c.topic, m.log_time): _decoded_value(s.name, d) for s, c, m, d in reader.iter_decoded_messages()}
    assert seen == expected
    with open(fast_path, "rb") as f:  # data section CRC and every chunk CRC
        assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) == len(expected)


def test_chunks_written_on_the_flush_thread_make_the_same_file(tmp_path):
    _, col, _, orch = record(tmp_path, n=60)
    orch.run()
    threaded, inline = tmp_path / "threaded" / "run.mcap", tmp_path / "inline" / "run.mcap"
    a = replay_into(threaded, col, vectorised=True, background=True)
    b = replay_into(inline, col, vectorised=True, background=False)
    assert a.chunk_count == b.chunk_count > 5
    assert threaded.read_bytes() == inline.read_bytes()


def test_the_switch_interval_is_low_while_a_chunk_is_written_and_comes_back(tmp_path, monkeypatch):
    """The flush thread gets the GIL back within FLUSH_SWITCH_INTERVAL; the interval the process
    had (here the user's own 3 ms) is in force again once the chunks are written."""
    import sys

    from mcap.writer import Writer

    from edtsim import recorder as recorder_module

    _, col, _, orch = record(tmp_path, n=60)
    orch.run()
    seen = []
    flush = Writer.flush

    def watched(self):
        seen.append(sys.getswitchinterval())
        return flush(self)

    monkeypatch.setattr(Writer, "flush", watched)
    before = sys.getswitchinterval()
    sys.setswitchinterval(0.003)
    try:
        rec = replay_into(tmp_path / "run.mcap", col, vectorised=True, background=True)
        after = sys.getswitchinterval()
    finally:
        sys.setswitchinterval(before)
    assert rec.chunk_count > 5 and len(seen) >= rec.chunk_count
    assert max(seen[: rec.chunk_count]) == pytest.approx(recorder_module.FLUSH_SWITCH_INTERVAL)
    assert after == pytest.approx(0.003)


def test_an_error_of_the_flush_thread_stops_the_run_and_names_it(tmp_path, monkeypatch):
    """A chunk that cannot be written (here: a full disk) fails the run at the recorder's next
    use of the writer, with the writer's error; the file is closed, no thread is left behind."""
    from mcap.writer import Writer

    calls = []
    real_flush = Writer.flush

    def flush(self):
        calls.append(threading.current_thread().name)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real_flush(self)

    monkeypatch.setattr(Writer, "flush", flush)
    path, _, rec, orch = record(tmp_path, n=60)
    with pytest.raises(RunError, match="recorder.*No space left on device"):
        orch.run()
    assert calls[1] == "edtsim-recorder-flush"
    assert rec._file.closed and rec._flushing is None  # noqa: SLF001
    assert not [t for t in threading.enumerate() if t.name == "edtsim-recorder-flush"]


def test_out_of_range_values_are_refused_by_both_paths(tmp_path):
    class Big(Signals):
        def _values(self, t_ns):
            super()._values(t_ns)
            self.outputs["n"] = 2**31

    for vectorised in (True, False):
        hs = {"sig": InProcessHandle(Big(scale=1.0)), "acc": InProcessHandle(Acc()), "alg": InProcessHandle(Alg())}
        rec = McapRecorder(tmp_path / f"{vectorised}.mcap", chunk_size=1, vectorised=vectorised)
        with pytest.raises(RunError, match=r"sig\.n.*Int32"):
            Orchestrator(hs, dt_ns=S, n_steps=3, observers=[rec]).run()
        with open(tmp_path / f"{vectorised}.mcap", "rb") as f:  # finalised, without the refused step
            assert make_reader(f).get_summary().statistics.message_count == 0


def test_an_mcap_without_block_writes_records_message_by_message(tmp_path, monkeypatch):
    from edtsim import mcap_fast

    _, col, _, orch = record(tmp_path, n=12)
    orch.run()
    reference = replay_into(tmp_path / "ref" / "run.mcap", col, vectorised=False)
    monkeypatch.setattr(mcap_fast, "block_writes_supported", lambda writer: False)
    with pytest.warns(RuntimeWarning, match="message by message"):
        rec = replay_into(tmp_path / "new" / "run.mcap", col, vectorised=True)
    assert not rec._fast  # noqa: SLF001
    assert (tmp_path / "new" / "run.mcap").read_bytes() == (tmp_path / "ref" / "run.mcap").read_bytes()
    assert reference.message_count == rec.message_count == 13 * (2 + len(topic_map(orch.classes)))


def test_chunk_indexes_held_as_bytes_write_the_same_file(tmp_path, monkeypatch):
    """The recorder keeps the writer's chunk indexes as their record bytes until the summary: the
    file is byte for byte the one written with the library's ChunkIndex objects, and they are packed."""
    from mcap.records import ChunkIndex

    from edtsim import mcap_fast

    _, col, _, orch = record(tmp_path, n=60)
    orch.run()
    held = []
    real_finish = mcap_fast.Writer.finish

    def finish(writer):
        held.extend(getattr(writer, mcap_fast._CHUNK_INDICES))  # noqa: SLF001
        return real_finish(writer)

    monkeypatch.setattr(mcap_fast.Writer, "finish", finish)
    packed = replay_into(tmp_path / "packed" / "run.mcap", col, vectorised=True)
    assert packed.chunk_count > 5 and len(held) == packed.chunk_count
    assert all(isinstance(ci, mcap_fast.PackedChunkIndex) for ci in held)
    monkeypatch.setattr(mcap_fast, "pack_chunk_indexes", lambda writer: None)
    replay_into(tmp_path / "objects" / "run.mcap", col, vectorised=True)
    assert isinstance(held[-1], ChunkIndex)  # the second file kept the library's objects
    assert (tmp_path / "packed" / "run.mcap").read_bytes() == (tmp_path / "objects" / "run.mcap").read_bytes()


def test_add_messages_writes_what_add_message_writes_and_refuses_a_channel_twice(tmp_path):
    """edtsim.mcap_fast.add_messages (the scene messages of a chunk as one block, after the signals'
    block) gives the file of the same add_message calls; a channel already in the chunk is refused."""
    from mcap.writer import Writer

    from edtsim import mcap_fast

    messages = [(ch, 10 * k + ch, bytes(range(k % 7 + ch)), 10 * k + ch, k) for k in range(20) for ch in (2, 1)]
    files = []
    for blocks in (True, False):
        path = tmp_path / f"{blocks}.mcap"
        with open(path, "wb") as f:
            writer = Writer(f, chunk_size=1 << 40)
            writer.start()
            schema = writer.register_schema("s", "ros2msg", b"")
            ids = [writer.register_channel(f"/c{i}", "cdr", schema) for i in range(3)]
            writer.add_message(ids[0], 5, b"first", 5, 0)
            if blocks:
                mcap_fast.add_messages(writer, [(ids[ch], *rest) for ch, *rest in messages])
                with pytest.raises(RuntimeError, match=r"channels \[2\] have messages in this chunk"):
                    mcap_fast.add_messages(writer, [(ids[1], 1, b"", 1, 0)])
            else:
                for ch, *rest in messages:
                    writer.add_message(ids[ch], *rest)
            writer.finish()
        files.append(path.read_bytes())
    assert files[0] == files[1]


# --- zstd level of the chunks (edtsim.mcap_fast.LevelWriter) ------------------------------------


def _write_sample(path: Path, writer_class, **options) -> None:
    """A file with several chunks, metadata and an attachment, written by ``writer_class``."""
    from mcap.writer import CompressionType

    with open(path, "wb") as f:
        writer = writer_class(
            f, chunk_size=2000, compression=options.pop("compression", CompressionType.ZSTD), **options
        )
        writer.start("ros2", "test")
        schema = writer.register_schema("s", "ros2msg", b"float64 data")
        ids = [writer.register_channel(f"/c{i}", "cdr", schema) for i in range(3)]
        rng = np.random.default_rng(7)
        for k in range(400):
            writer.add_message(ids[k % 3], 10 * k, rng.bytes(8) + bytes(k % 50), 10 * k, k)
            if k == 200:
                writer.add_metadata("mid", {"k": str(k)})
                writer.flush()
        writer.add_attachment(1, 2, "a.txt", "text/plain", b"attached")
        writer.finish()


def test_level_writer_at_the_library_level_writes_the_library_file(tmp_path):
    """At zstd level 3 (the library's) LevelWriter's file is mcap's byte for byte: its chunk
    finishing is the library's; and this mcap has the internals it uses (fails loudly if not)."""
    import io

    from mcap.writer import CompressionType, Writer

    from edtsim import mcap_fast

    assert mcap_fast.level_writes_supported(Writer(io.BytesIO()))
    for compression in (CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE):
        ours, library = tmp_path / f"ours-{compression.name}.mcap", tmp_path / f"lib-{compression.name}.mcap"
        _write_sample(ours, mcap_fast.LevelWriter, zstd_level=3, compression=compression, enable_data_crcs=True)
        _write_sample(library, Writer, compression=compression, enable_data_crcs=True)
        assert ours.read_bytes() == library.read_bytes()


def test_level_writer_at_level_one_holds_the_same_messages(tmp_path):
    """Level 1: other compressed bytes, the same messages, chunk and data CRCs valid, zstd chunks."""
    from mcap.writer import Writer

    from edtsim import mcap_fast

    fast, library = tmp_path / "fast.mcap", tmp_path / "lib.mcap"
    _write_sample(fast, mcap_fast.LevelWriter, zstd_level=1, enable_data_crcs=True)
    _write_sample(library, Writer, enable_data_crcs=True)
    assert fast.read_bytes() != library.read_bytes()

    def content(path):
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            messages = [(c.topic, m.log_time, m.sequence, m.data) for _, c, m in reader.iter_messages()]
            meta = [(m.name, m.metadata) for m in reader.iter_metadata()]
            attached = [(a.name, a.data) for a in reader.iter_attachments()]
        with open(path, "rb") as f:
            assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) == len(messages)
        chunks = [(ci.compression, ci.uncompressed_size, ci.message_start_time) for ci in summary.chunk_indexes]
        return messages, meta, attached, chunks, summary.statistics

    a, b = content(fast), content(library)
    assert a == b
    assert len(a[3]) > 5 and {c[0] for c in a[3]} == {"zstd"}


def test_level_writer_falls_back_to_the_library_without_its_internals(tmp_path, monkeypatch):
    from mcap.writer import Writer

    from edtsim import mcap_fast

    monkeypatch.setattr(mcap_fast, "level_writes_supported", lambda writer: False)
    ours, library = tmp_path / "ours.mcap", tmp_path / "lib.mcap"
    _write_sample(ours, mcap_fast.LevelWriter, zstd_level=1)
    _write_sample(library, Writer)
    assert ours.read_bytes() == library.read_bytes()


def test_recording_zstd_level_is_checked_and_used(tmp_path):
    for bad in (0, 23, -1, 1.5, True, "1"):
        with pytest.raises(ValueError, match=r"zstd_level must be an integer from 1 to 22, got"):
            McapRecorder(tmp_path / "x.mcap", zstd_level=bad)
    _, col, _, orch = record(tmp_path, n=60)
    orch.run()
    one = replay_into(tmp_path / "one" / "run.mcap", col, vectorised=True)
    assert one.zstd_level == 1 and one._writer.zstd_level == 1  # noqa: SLF001
    rec = McapRecorder(tmp_path / "three" / "run.mcap", chunk_size=1500, zstd_level=3)
    rec.on_start(col.meta)
    for k, t, values in col.samples:
        rec.on_step(k, t, values)
    rec.on_end(col.status)
    files = [tmp_path / d / "run.mcap" for d in ("one", "three")]
    assert files[0].read_bytes() != files[1].read_bytes()
    decoded = []
    for path in files:
        with open(path, "rb") as f:
            decoded.append(
                [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f, validate_crcs=True).iter_messages()]
            )
    assert decoded[0] == decoded[1] and len(decoded[0]) == one.message_count
