"""MCAP recorder (an orchestrator observer): every output of every component at every step.

The file follows the ROS 2 MCAP profile as rosbag2 writes it:

* header profile ``ros2``; one schema per message type, encoding ``ros2msg`` with the
  complete concatenated definition (:func:`edtwire.msgdefs.full_definition`); message
  encoding ``cdr``;
* one channel per topic of :mod:`edtwire.topics` plus ``/clock``, each with channel
  metadata ``offered_qos_profiles`` in rosbag2's YAML form (reliable, keep-last depth 10,
  volatile for the signals; best-effort, keep-last depth 1 for ``/clock``) and
  ``topic_type_hash`` (RIHS01, :func:`edtsim.bag.type_hash`);
* at the end the ``rosbag2`` metadata record (``serialized_metadata``: the bag metadata
  version 9 that ``ros2 bag info`` reads, :mod:`edtsim.bag`);
* chunked (zstd by default, lz4 or none selectable), with message indexes, chunk indexes,
  statistics, metadata indexes and summary offsets, so readers can seek.

**Time convention.**  ``log_time`` = ``publish_time`` = ``header.stamp`` of stamped messages
= ``/clock`` = the simulated UTC instant in ns since 1970-01-01T00:00:00Z: the scenario's
``start`` plus the simulation time ``t`` (the orchestrator's clock, ``t0 = 0`` at ``start``),
so a viewer shows the simulated date.  The offset (``start`` in ns, :func:`log_time_offset_ns`)
is the ``edtsim`` metadata key ``log_time_offset_ns``; readers subtract it to get ``t`` back
(:class:`edtsim.replay.Recording`), and ``t`` itself is recorded on :data:`SIM_TIME_TOPIC`
(``std_msgs/Float64``, s) for plots.  MCAP log times are unsigned, so a scenario starting
before 1970 is recorded with offset 0 (log time = ``t``, the convention of recordings before
this one, which carry no ``log_time_offset_ns`` key and are read with offset 0 too).

**Metadata records**: ``edtsim`` (software version, time convention, start, epoch, dt,
master, transport, component order), ``scenario`` (canonical YAML and JSON, digest) at the
start; at the end ``run`` (status, steps, simulated time reached, wall time, error) and any
records returned by the ``end_metadata`` callback (the CLI adds ``summary``), then
``rosbag2``.  **Attachments**: ``scenario.yaml`` (canonical scenario, at the start) and
``summary.json`` (the ``json`` of a ``summary`` record, at the end), so that
``mcap get attachment`` (or :meth:`edtsim.replay.Recording.attachment`) recovers the files
needed to reproduce and to report the run.

**Writing.**  The file is written by the ``mcap`` library (:class:`mcap.writer.Writer`:
chunks, compression, CRCs, message and chunk indexes, statistics, summary, footer; zstd chunks
at zstd's fastest level, ``zstd_level``, through :class:`edtsim.mcap_fast.LevelWriter`).  The
recorder holds the steps of the current chunk and, after whole steps (``chunk_size`` bytes,
4 MiB by default), hands them to the writer and lets it close the chunk (``Writer.flush``), so
every chunk holds whole steps and the steps held stay bounded by one chunk.  What does grow
with the run is the writer's chunk index (≈ 8 kB per chunk: one message-index offset per
channel, needed by the summary written at the end): at 4 MiB a simulated day at dt = 10 s makes
≈ 10 chunks, ≈ 0.08 MB of index per day (1 MiB chunks made ≈ 0.33 MB per day, 9 MB over 30
days; ``docs/performance.md``) — as ``ChunkIndex`` objects; the recorder keeps each as its
record's bytes instead (≈ 1.2 kB, :func:`edtsim.mcap_fast.pack_chunk_indexes`), the same summary
written at the end.  The messages of a chunk go to the writer as one block, the byte image of
all its message records (record head + CDR payload, see :mod:`edtwire.cdr`) with their message
indexes (:func:`edtsim.mcap_fast.add_block`).  With the compiled records kernel
(:mod:`edtsim.kernels.records`) each step's records are written when the step arrives
(``Encoder.row``) into an image of the chunk that holds the template of every step (the
constant fields) and is reused chunk after chunk; the rows are not kept.  Without it — or from
a value it cannot encode exactly as NumPy does (an int beyond int32, a NumPy scalar, a string
…) to the chunk's end, the steps before it read back from the image — the steps are kept as
rows and the pure path writes the chunk: a NumPy structured array whose packed layout is one
step (:meth:`McapRecorder._block_records`, the reference; its errors are the recorder's).  The
scene's records follow the signals' in the same block.  ``Writer.add_message`` per message
costs 4.3–5.5 s per simulated day (924 587 messages); the whole recorder costs 9.6–11.3 µs a
step in a one-day baseline run with the kernels (its ``observer:recorder`` time, 8640 steps;
36–44 µs before them, 34–40 µs on the pure path; ``docs/performance.md``).  The file is byte
for byte the one ``add_message`` would write (``vectorised=False``; ``tests/test_recorder.py``,
``tests/test_kernel_records.py``).  If the run stops (failure or Ctrl-C) the observer's
``on_end`` writes the steps received so far and a complete summary, so the file is valid up to
the last complete step.

**Scene channels.**  When the run has an orbit, the environment and a tether, every
:data:`edtsim.scene.SCENE_PERIOD_S` of simulated time the recorder adds the position
(``sensor_msgs/NavSatFix``), the frames (``/tf``) and the 3-D markers of :mod:`edtsim.scene`
after the signal messages of that chunk: in the same block on the fast path
(:func:`edtsim.mcap_fast.message_records`), one ``Writer.add_message`` each on the library path
— the same bytes.  A sample's three messages take ≈ 9 µs with the compiled scene
(:meth:`edtsim.scene.SceneBuilder.messages`), ≈ 40 µs in Python (the geometry of ``sample``
and :func:`edtsim.scene.encode_fast`); 1441 samples a day.
"""

from __future__ import annotations

import json
import operator
import sys
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np
from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer
from mcap.writer import __version__ as mcap_version

from components.contract import tuple_getter
from edtsim import __version__ as edtsim_version
from edtsim import bag, kernels, mcap_fast, scene
from edtsim.runtypes import Observer, RunMeta, RunStatus
from edtwire import cdr
from edtwire.msgdefs import full_definition
from edtwire.qos import CLOCK_QOS, SIGNAL_QOS, qos_yaml
from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED, topic_map

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
TIME_CONVENTION = (
    "log_time = publish_time = header.stamp = /clock = log_time_offset_ns + t: UTC ns since "
    "1970-01-01T00:00:00Z, log_time_offset_ns = the scenario 'start' (0 for a start before 1970); "
    "t = simulation time in ns since 'start', also on /edt/sim_time (s)"
)
#: channel of the simulation time t (s since the scenario start), one message per step
SIM_TIME_TOPIC = "/edt/sim_time"

#: the Writer never closes a chunk by itself: the recorder closes one after whole steps (``flush``)
_NO_AUTO_CHUNK = 1 << 62
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
#: zstd level of the chunks by default (zstd's fastest) and the highest zstd has
ZSTD_LEVEL = 1
ZSTD_MAX_LEVEL = 22

#: the interpreter's switch interval (s) while a chunk is written on the flush thread
FLUSH_SWITCH_INTERVAL = 0.0005


class _QuickHandoff:
    """The interpreter's switch interval lowered while chunks are written on flush threads.

    The flush thread is mostly C that releases the GIL (zstd, CRCs, file writes), but it needs
    the GIL back between those calls, a few times a chunk; the stepping thread holds it and
    lets go only when the switch interval (5 ms by default) has passed.  A chunk then took
    ≈ 38 ms of wall time for ≈ 13 ms of work, and the run waited for it at the next chunk and
    at the end: 60–140 ms a simulated day (``docs/performance.md``, "The recording's share").
    With :data:`FLUSH_SWITCH_INTERVAL` the hand-over takes at most 0.5 ms; the interval in
    force before the first flush (the user's own too) comes back when the last one ends.
    Nothing else changes: the same threads do the same work in the same order.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._active = 0
        self._saved = 0.0

    def begin(self) -> None:
        with self._lock:
            if self._active == 0:
                self._saved = sys.getswitchinterval()
                sys.setswitchinterval(min(self._saved, FLUSH_SWITCH_INTERVAL))
            self._active += 1

    def end(self) -> None:
        with self._lock:
            self._active -= 1
            if self._active == 0:
                sys.setswitchinterval(self._saved)


_HANDOFF = _QuickHandoff()
#: the compiled records kernel (edtsim/kernels/records.pyx), None on the pure path; it writes little-endian
_RECORDS = kernels.load("records") if sys.byteorder == "little" else None


class _ChannelPlan:
    """One channel, and where its message sits in the per-step record block."""

    __slots__ = ("channel_id", "topic", "msg_type", "key", "frame", "prefix", "offset", "record_size")

    def __init__(self, topic: str, msg_type: str, key: str | None, frame: str | None):
        self.channel_id = 0
        self.topic = topic
        self.msg_type = msg_type
        self.key = key
        self.frame = frame
        self.prefix = ""
        self.offset = 0
        self.record_size = 0


class McapRecorder(Observer):
    """Streams ``run.mcap`` with :class:`mcap.writer.Writer`; see the module docstring.

    Parameters
    ----------
    path:
        Output file (parent directories are created).
    chunk_size:
        Target uncompressed chunk size in bytes (whole steps per chunk).
    compression:
        ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
    zstd_level:
        zstd's compression level of the chunks, 1–22 (default :data:`ZSTD_LEVEL`, zstd's
        fastest: edtsim's chunks come out smaller than at the library's level 3, in less than
        half the time; :class:`edtsim.mcap_fast.LevelWriter`).  Used for zstd chunks only.
    software_version:
        Written to the ``edtsim`` metadata record (default: ``edtsim.__version__``).
    end_metadata:
        ``callback(status) -> {record name: {key: text}}``, called in :meth:`on_end`
        after the last chunk; the CLI uses it to store the summary.
    vectorised:
        True (default): the messages of a chunk go to the writer as one NumPy-built block
        (:func:`edtsim.mcap_fast.add_block`).  False: one ``Writer.add_message`` per message
        with :func:`edtwire.cdr.serialize` payloads — the same file, about ten times slower.
    background:
        True (default): the library's compression and writing of a chunk (``Writer.flush``:
        zstd, CRCs, the write — C code that releases the GIL) runs on a thread of its own while
        the run steps on; the next use of the writer waits for it, and an error it raised is
        raised there.  The file is the same byte for byte.  False: in the calling thread.
    """

    name = "recorder"

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = 4 << 20,
        compression: str = "zstd",
        zstd_level: int = ZSTD_LEVEL,
        software_version: str | None = None,
        end_metadata: Callable[[RunStatus], Mapping[str, Mapping[str, str]]] | None = None,
        vectorised: bool = True,
        background: bool = True,
    ) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be 'zstd', 'lz4' or 'none', got {compression!r}")
        if isinstance(zstd_level, bool) or not isinstance(zstd_level, int) or not 1 <= zstd_level <= ZSTD_MAX_LEVEL:
            raise ValueError(f"zstd_level must be an integer from 1 to {ZSTD_MAX_LEVEL}, got {zstd_level!r}")
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.compression = compression
        self.zstd_level = zstd_level
        self.software_version = edtsim_version if software_version is None else software_version
        self.end_metadata = end_metadata
        self.vectorised = bool(vectorised)
        self.background = bool(background)
        self._flushing: threading.Thread | None = None
        self._flush_error: BaseException | None = None
        self._file = None
        self._writer: Writer | None = None
        self._closed = False
        self.message_count = 0
        self.chunk_count = 0

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write an MCAP metadata record now (data section, indexed in the summary)."""
        self._wait()
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time: int = 0) -> None:
        """Write an MCAP attachment now (data section, indexed in the summary)."""
        self._wait()
        self._writer.add_attachment(
            create_time=time.time_ns(), log_time=int(log_time), name=name, media_type=media_type, data=bytes(data)
        )

    # --- observer hooks -----------------------------------------------------------------

    def on_start(self, meta: RunMeta) -> None:
        self.meta = meta
        # channels: /clock, the simulation time, then every output of every component (topic map order)
        self.offset_ns = log_time_offset_ns(meta.scenario.epoch_unix) if meta.scenario is not None else 0
        plans = [
            _ChannelPlan(CLOCK_TOPIC, CLOCK_TYPE, None, None),
            _ChannelPlan(SIM_TIME_TOPIC, TYPE_FLOAT64, None, None),
        ]
        plans += [_ChannelPlan(s.topic, s.msg_type, s.key, s.signal.frame) for s in topic_map(meta.classes)]
        missing = [p.key for p in plans[2:] if p.key not in meta.output_keys]
        if missing:
            raise ValueError(f"recorder: outputs {missing} are not delivered by the orchestrator")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 — closed in on_end
        writer = mcap_fast.LevelWriter(
            self._file,
            chunk_size=_NO_AUTO_CHUNK,
            compression=_COMPRESSION[self.compression],
            enable_data_crcs=True,
            zstd_level=self.zstd_level,
        )
        self._writer = writer
        writer.start(profile=PROFILE, library=f"edtsim/{self.software_version}")
        schemas: dict[str, int] = {}
        for plan in plans:
            if plan.msg_type not in schemas:
                data = full_definition(plan.msg_type).encode()
                schemas[plan.msg_type] = writer.register_schema(plan.msg_type, SCHEMA_ENCODING, data)
            qos = CLOCK_QOS if plan.topic == CLOCK_TOPIC else SIGNAL_QOS
            plan.channel_id = writer.register_channel(
                plan.topic,
                MESSAGE_ENCODING,
                schemas[plan.msg_type],
                {"offered_qos_profiles": qos_yaml(qos), "topic_type_hash": bag.type_hash(plan.msg_type)},
            )
            plan.prefix = f"c{plan.channel_id}_"
        self._plans = plans
        self._value_plans = plans[2:]
        self._scene = None
        if all(k in meta.output_keys for k in scene.NEEDS):  # positions, frames and markers for viewers
            self._scene = scene.SceneBuilder(meta.dt_ns)
            self._scene_channels = {}
            for topic, msg_type in scene.SCENE_TOPICS:
                if msg_type not in schemas:
                    schemas[msg_type] = writer.register_schema(
                        msg_type, SCHEMA_ENCODING, full_definition(msg_type).encode()
                    )
                self._scene_channels[topic] = writer.register_channel(
                    topic,
                    MESSAGE_ENCODING,
                    schemas[msg_type],
                    {"offered_qos_profiles": qos_yaml(SIGNAL_QOS), "topic_type_hash": bag.type_hash(msg_type)},
                )
            keys = [p.key for p in self._value_plans]
            self._scene_index = [keys.index(k) for k in scene.NEEDS]
            self._scene_pick = tuple_getter(self._scene_index)
        self._getter = operator.itemgetter(*(p.key for p in self._value_plans)) if self._value_plans else None
        position = {key: i for i, key in enumerate(meta.output_keys)}
        picks = [position[p.key] for p in self._value_plans]
        self._row_pick = None if picks == list(range(len(meta.output_keys))) else tuple_getter(picks)
        self._fast = self.vectorised and mcap_fast.block_writes_supported(writer)
        if self.vectorised and not self._fast:
            warnings.warn(
                f"mcap {mcap_version}: no block writes (edtsim.mcap_fast); recording message by message",
                RuntimeWarning,
                stacklevel=2,
            )
        self._layout(plans)
        self._rows: list[tuple[int, int, tuple]] = []
        self._scene_counts: dict[str, int] = {}
        self._first_time: int | None = None
        self._last_time = 0
        self._samples = 0

        self.add_metadata("edtsim", self._run_metadata(meta))
        if meta.scenario is not None:
            sc = meta.scenario
            text = sc.to_yaml()
            self.add_metadata("scenario", {"yaml": text, "json": sc.to_json(), "digest": sc.digest()})
            t0 = self.offset_ns + meta.t0_ns
            self.add_attachment("scenario.yaml", "application/yaml", text.encode(), log_time=t0)

    def _layout(self, plans: list[_ChannelPlan]) -> None:
        """The byte image of one step: every message record (head + CDR payload) back to back."""
        fields: list[tuple[str, str]] = []
        offset = 0
        for plan in plans:
            payload = cdr.payload_layout(plan.msg_type, plan.frame)
            rec_fields = [(plan.prefix + n, d) for n, d in mcap_fast.MESSAGE_HEAD_FIELDS + payload]
            plan.offset = offset
            plan.record_size = int(np.dtype(rec_fields).itemsize)
            offset += plan.record_size
            fields.extend(rec_fields)
        self._dtype = np.dtype(fields)
        template = np.zeros(1, dtype=self._dtype)
        for plan in plans:
            p = plan.prefix
            template[p + "op"] = int(Opcode.MESSAGE)
            template[p + "len"] = plan.record_size - mcap_fast.RECORD_HEAD
            template[p + "ch"] = plan.channel_id
            template[p + "enc"] = cdr.ENCAPSULATION_U32
            if plan.msg_type == TYPE_VECTOR3_STAMPED:
                raw = plan.frame.encode()
                template[p + "flen"] = len(raw) + 1
                template[p + "frame"] = raw
        self._template = template
        self._step_size = self._dtype.itemsize
        self._steps_per_chunk = max(1, self.chunk_size // self._step_size)
        self._record_offsets = np.array([plan.offset for plan in plans], dtype=np.uint64)
        self._encoder = self._make_encoder(plans) if _RECORDS is not None and self._fast else None

    def _make_encoder(self, plans: list[_ChannelPlan]):
        """The records kernel's writer of the steps (``records.Encoder``) and its chunk image: the
        template of every step of a chunk, then room for the chunk's scene records; reused chunk
        after chunk (the kernel writes only the fields that change)."""
        capacity = max(1, min(self._steps_per_chunk, self.meta.n_steps + 1))
        room = capacity * self._step_size // 4 + (64 << 10)
        self._image = np.concatenate([np.repeat(self._template, capacity).view(np.uint8), np.zeros(room, np.uint8)])
        self._times = np.empty(capacity, dtype=np.int64)
        self._capacity = capacity
        every, index = (self._scene.every, self._scene_index) if self._scene is not None else (0, ())
        tables = self._kernel_tables(plans)
        return _RECORDS.Encoder(
            self._image, self._times, self.offset_ns, self._step_size, capacity, *tables, every, index
        )

    def _kernel_tables(self, plans: list[_ChannelPlan]) -> tuple[np.ndarray, ...]:
        """Per channel: type code, record offset, ``data`` (or ``sec``) offset, ``x`` offset (records.Encoder)."""
        fields = self._dtype.fields
        codes = {TYPE_FLOAT64: _RECORDS.FLOAT64, TYPE_INT32: _RECORDS.INT32, TYPE_BOOL: _RECORDS.BOOL}
        codes[TYPE_VECTOR3_STAMPED] = _RECORDS.VECTOR3
        table = [(_RECORDS.CLOCK, plans[0].offset, fields[plans[0].prefix + "sec"][1], 0)]
        table.append((_RECORDS.SIM_TIME, plans[1].offset, fields[plans[1].prefix + "data"][1], 0))
        for plan in plans[2:]:
            p = plan.prefix
            if plan.msg_type == TYPE_VECTOR3_STAMPED:
                table.append((_RECORDS.VECTOR3, plan.offset, fields[p + "sec"][1], fields[p + "x"][1]))
            else:
                table.append((codes[plan.msg_type], plan.offset, fields[p + "data"][1], 0))
        code, head, field, vector = zip(*table)
        return (np.array(code, dtype=np.intc), *(np.array(c, dtype=np.intp) for c in (head, field, vector)))

    def _run_metadata(self, meta: RunMeta) -> dict[str, str]:
        sc = meta.scenario
        data = {
            "software_version": self.software_version,
            "time_convention": TIME_CONVENTION,
            "t0_ns": str(meta.t0_ns),
            "log_time_offset_ns": str(self.offset_ns),
            "dt_ns": str(meta.dt_ns),
            "n_steps": str(meta.n_steps),
            "master": meta.master,
            "transport": meta.transport,
            "order": ",".join(meta.order),
        }
        if sc is not None:
            data.update({"scenario": sc.name, "start": sc.start, "epoch_unix": repr(sc.epoch_unix)})
        return data

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        if t_ns < 0:
            raise ValueError(f"recorder: MCAP log times are unsigned; got t = {t_ns} ns")
        row = self._getter(values) if self._getter else ()
        if len(self._value_plans) == 1:
            row = (row,)
        self._take(k, t_ns, row)

    def on_row(self, k: int, t_ns: int, row: tuple) -> None:
        """:meth:`on_step` with the values in the order of ``meta.output_keys`` (the orchestrator's fast path)."""
        if t_ns < 0:
            raise ValueError(f"recorder: MCAP log times are unsigned; got t = {t_ns} ns")
        self._take(k, t_ns, row if self._row_pick is None else self._row_pick(row))

    def _take(self, k: int, t_ns: int, row: tuple) -> None:
        """One step: written into the chunk image by the records kernel, or kept as it is (after a
        value the kernel declines, the rest of the chunk too); either is one operation, so a
        Ctrl-C never leaves half a step."""
        rows = self._rows
        written = 0 if self._encoder is None or rows else self._encoder.row(k, t_ns, row)
        if not written:
            rows.append((k, t_ns, row))
            written = self.held_steps
        if written >= self._steps_per_chunk:
            self._flush_chunk()

    @property
    def held_steps(self) -> int:
        """The steps received and not yet handed to the writer (at most one chunk's)."""
        return len(self._rows) + (self._encoder.count if self._encoder is not None else 0)

    def on_end(self, status: RunStatus) -> None:
        if self._writer is None or self._closed:
            return
        try:
            self._flush_chunk()
            # the records' contents are made while the last chunk is written on the flush thread
            # (the summary, the rosbag2 YAML: ≈ 15 ms); they are written after it, in this order
            end = {
                "status": status.status,
                "steps_completed": str(status.steps_completed),
                "t_end_ns": str(status.t_end_ns),
                "wall_time_s": f"{status.wall_time_s:.6f}",
                "error": "" if status.error is None else str(status.error),
            }
            extra = self.end_metadata(status) if self.end_metadata is not None else {}
            rosbag2 = bag.rosbag2_record(self._bag_info(status))
            self.add_metadata("run", end)
            for name, data in extra.items():
                self.add_metadata(name, data)
                if name == "summary" and data.get("json"):
                    self.add_attachment(
                        "summary.json", "application/json", data["json"].encode(), self.offset_ns + status.t_end_ns
                    )
            self.add_metadata(bag.ROSBAG2_RECORD, rosbag2)
            self._writer.finish()
        finally:
            self._wait(raise_error=False)  # never close the file under a chunk being written
            self._file.close()
            self._closed = True

    def _bag_info(self, status: RunStatus) -> bag.BagInfo:
        """What rosbag2 would list for this file (signal channels: one message per sample; scene: per scene sample)."""
        channels = [(p.topic, p.msg_type, [CLOCK_QOS if p.topic == CLOCK_TOPIC else SIGNAL_QOS]) for p in self._plans]
        counts = {p.topic: self._samples for p in self._plans}
        if self._scene is not None:
            channels += [(topic, msg_type, [SIGNAL_QOS]) for topic, msg_type in scene.SCENE_TOPICS]
            counts.update({topic: self._scene_counts.get(topic, 0) for topic, _ in scene.SCENE_TOPICS})
        sc = self.meta.scenario
        custom = bag.custom_data(
            self.software_version,
            scenario=sc.name if sc is not None else None,
            scenario_digest=sc.digest() if sc is not None else None,
            status=status.status,
            time_convention=TIME_CONVENTION,
            start=sc.start if sc is not None else None,
        )
        return bag.BagInfo(
            file_name=self.path.name,
            topics=bag.bag_topics(channels, counts),
            start_ns=self._first_time or 0,
            end_ns=self._last_time,
            custom_data=custom,
        )

    # --- chunks ---------------------------------------------------------------------------

    def _wait(self, raise_error: bool = True) -> None:
        """Wait for the chunk being written on the flush thread; raise what it raised."""
        thread, self._flushing = self._flushing, None
        if thread is not None:
            thread.join()
        error, self._flush_error = self._flush_error, None
        if error is not None and raise_error:
            raise error

    def _write_chunk(self) -> None:
        try:
            self._writer.flush()  # the library compresses and writes the chunk and its message indexes
            mcap_fast.pack_chunk_indexes(self._writer)  # its chunk index kept as bytes until the summary
        except BaseException as exc:  # noqa: BLE001 — handed to the recording thread by _wait
            self._flush_error = exc

    def _write_chunk_in_background(self) -> None:
        try:
            self._write_chunk()
        finally:
            _HANDOFF.end()

    def _flush_chunk(self) -> None:
        """Give the writer the samples of one chunk (whole steps) and let it write the chunk."""
        if self.held_steps == 0:
            return
        self._wait()
        rows, self._rows = self._rows, []
        samples = []  # the scene samples written by the kernel: (step in the chunk, k, values)
        written = 0
        if self._encoder is not None:
            written, samples = self._encoder.reset()
            if rows:  # a value the kernel declined: the whole chunk by the pure path
                rows = self._written_rows(written) + rows
        if rows:
            ts = np.fromiter((r[1] for r in rows), dtype=np.int64, count=len(rows)) + np.int64(self.offset_ns)
        else:
            ts = self._times[:written].copy()
        if ts.max() // cdr.NS_PER_S > cdr.INT32_MAX:
            raise ValueError("recorder: a time beyond 2038-01-19 (the int32 seconds of builtin_interfaces/Time)")
        times = ts.tolist()
        scene_samples = [(k, times[i], values) for i, k, values in samples]
        if self._scene is not None and len(rows) > written:  # the scene samples of the steps kept as rows
            wanted, pick = self._scene.wanted, self._scene_pick
            kept = enumerate(rows[written:], written)
            scene_samples += [(k, times[i], pick(row)) for i, (k, _, row) in kept if wanted(k)]
        n = len(ts)
        if self._fast:
            self._add_block(rows or None, ts, scene_samples)
        else:
            self._add_messages(rows, scene_samples)
        if self.background:
            self._flushing = threading.Thread(
                target=self._write_chunk_in_background, name="edtsim-recorder-flush", daemon=True
            )
            _HANDOFF.begin()
            try:
                self._flushing.start()
            except BaseException:
                self._flushing = None
                _HANDOFF.end()
                raise
        else:
            self._write_chunk()
            self._wait()
        t_first = int(ts.min())
        if self._first_time is None:
            self._first_time = t_first
        self._last_time = max(self._last_time, int(ts.max()))
        self._samples += n
        self.message_count += n * len(self._plans)
        self.chunk_count += 1

    def _written_rows(self, n: int) -> list[tuple[int, int, tuple]]:
        """The first ``n`` steps of the chunk image read back as rows, for the pure path: the
        values it writes as they were written (a float for an int of a float channel, a tuple for
        a list), ``k`` as its sequence number (all the pure path uses of it)."""
        arr = np.frombuffer(self._image, dtype=self._dtype, count=n)
        ks = arr[self._plans[0].prefix + "seq"].tolist()
        t_sim = (self._times[:n] - np.int64(self.offset_ns)).tolist()
        columns = []
        for plan in self._value_plans:
            p = plan.prefix
            if plan.msg_type == TYPE_VECTOR3_STAMPED:
                columns.append(list(zip(arr[p + "x"].tolist(), arr[p + "y"].tolist(), arr[p + "z"].tolist())))
            else:
                data = arr[p + "data"]
                columns.append((data.astype(bool) if plan.msg_type == TYPE_BOOL else data).tolist())
        values = list(zip(*columns)) if columns else [()] * n
        return list(zip(ks, t_sim, values))

    def _scene_messages(self, samples: list[tuple[int, int, tuple]]) -> list[tuple]:
        """The scene messages (:mod:`edtsim.scene`) of the chunk's scene samples ``(k, log time,
        values of scene.NEEDS)``, as ``add_message`` arguments (channel id, log time, payload,
        publish time, sequence)."""
        messages: list[tuple] = []
        if not samples:
            return messages
        counts = self._scene_counts
        channels = self._scene_channels
        for k, t_ns, values in samples:
            seq = k & 0xFFFFFFFF
            for topic, payload in self._scene.messages(t_ns, dict(zip(scene.NEEDS, values))):
                messages.append((channels[topic], t_ns, payload, t_ns, seq))
                counts[topic] = counts.get(topic, 0) + 1
        self.message_count += len(messages)
        return messages

    def _add_messages(self, rows: list[tuple[int, int, tuple]], scene_samples: list) -> None:
        """The library path: every message through ``Writer.add_message`` (all encoded before the
        first), the scene messages after the signals'."""
        messages = []
        clock, sim_time = self._plans[0].channel_id, self._plans[1].channel_id
        for k, t_sim, row in rows:
            seq = k & 0xFFFFFFFF
            t_ns = self.offset_ns + t_sim
            messages.append((clock, t_ns, cdr.serialize_clock(t_ns), t_ns, seq))
            messages.append((sim_time, t_ns, cdr.serialize_float64(t_sim / cdr.NS_PER_S), t_ns, seq))
            for plan, value in zip(self._value_plans, row):
                try:
                    payload = cdr.serialize(plan.msg_type, t_ns, value, plan.frame)
                except cdr.CdrError as exc:
                    raise ValueError(f"recorder: {plan.key}: {exc}") from None
                messages.append((plan.channel_id, t_ns, payload, t_ns, seq))
        messages += self._scene_messages(scene_samples)
        add = self._writer.add_message
        for message in messages:
            add(*message)

    def _add_block(self, rows: list[tuple[int, int, tuple]] | None, ts: np.ndarray, scene_samples: list) -> None:
        """The fast path: every message record of the chunk in one block (``ts``: log times): the
        signals' written by the records kernel into the chunk image (``rows`` None) or by
        :meth:`_block_records`; then the scene's (:func:`edtsim.mcap_fast.message_records`)."""
        n = len(ts)
        size = n * self._step_size
        records = self._image[:size] if rows is None else self._block_records(rows, ts)
        # message indexes: (log time, offset of the record in the uncompressed chunk), channel by channel
        base = mcap_fast.chunk_offset(self._writer)
        step_offsets = np.arange(n, dtype=np.uint64) * np.uint64(self._step_size) + np.uint64(base)
        pairs = np.empty((len(self._plans), n, 2), dtype="<u8")
        pairs[:, :, 0] = ts
        pairs[:, :, 1] = step_offsets + self._record_offsets[:, None]
        indexes = dict(zip((p.channel_id for p in self._plans), pairs))
        scene_messages = self._scene_messages(scene_samples)
        end = size
        if scene_messages:
            extra, scene_indexes = mcap_fast.message_records(scene_messages, base + size)
            indexes.update(scene_indexes)
            end = size + len(extra)
            if rows is None and end <= len(self._image):  # after the steps, in the image
                self._image[size:end] = np.frombuffer(extra, dtype=np.uint8)
                records = self._image[:end]
            else:
                records = bytes(records) + extra
        span = (ts.min(), ts.max())  # the scene's samples are steps of the chunk
        mcap_fast.add_block(self._writer, records, indexes, span)  # one write into the chunk (a copy)
        if rows is None and end > size and n < self._capacity:  # scene records over unused steps: template back
            steps = min(self._capacity, -(-end // self._step_size))
            self._image[size : steps * self._step_size] = np.repeat(self._template, steps - n).view(np.uint8)

    def _block_records(self, rows: list[tuple[int, int, tuple]], ts: np.ndarray) -> bytes:
        """The records of :meth:`_add_block` made with a NumPy structured array (the pure path, the
        reference of the records kernel): the step template repeated, then one column per field."""
        n = len(rows)
        ks = np.fromiter((r[0] for r in rows), dtype=np.int64, count=n)
        columns = list(zip(*(r[2] for r in rows))) if self._value_plans else []
        arr = np.repeat(self._template, n)
        sec, nanosec = np.divmod(ts, cdr.NS_PER_S)
        seq = (ks & 0xFFFFFFFF).astype(np.uint32)
        for plan in self._plans:
            p = plan.prefix
            arr[p + "seq"] = seq
            arr[p + "lt"] = ts
            arr[p + "pt"] = ts
        clock = self._plans[0].prefix
        arr[clock + "sec"] = sec
        arr[clock + "nanosec"] = nanosec
        arr[self._plans[1].prefix + "data"] = (ts - np.int64(self.offset_ns)) / cdr.NS_PER_S
        for plan, col in zip(self._value_plans, columns):
            p = plan.prefix
            if plan.msg_type == TYPE_FLOAT64:
                arr[p + "data"] = np.asarray(col, dtype=np.float64)
            elif plan.msg_type == TYPE_INT32:
                ints = np.asarray(col, dtype=np.int64)
                if ints.min() < cdr.INT32_MIN or ints.max() > cdr.INT32_MAX:
                    raise ValueError(f"recorder: {plan.key} does not fit std_msgs/Int32")
                arr[p + "data"] = ints
            elif plan.msg_type == TYPE_BOOL:
                arr[p + "data"] = np.asarray(col, dtype=bool)
            else:  # Vector3Stamped
                vec = np.asarray(col, dtype=np.float64).reshape(n, 3)
                arr[p + "sec"] = sec
                arr[p + "nanosec"] = nanosec
                arr[p + "x"] = vec[:, 0]
                arr[p + "y"] = vec[:, 1]
                arr[p + "z"] = vec[:, 2]
        return arr.tobytes()


def log_time_offset_ns(epoch_unix: float) -> int:
    """MCAP log time of the scenario start: ``epoch_unix`` in ns, or 0 before 1970 (log times are unsigned)."""
    if epoch_unix < 0:
        return 0
    return int(Decimal(repr(float(epoch_unix))) * cdr.NS_PER_S)


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """All metadata records of an MCAP file (name → key → text)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def summary_metadata(summary: Mapping[str, Any]) -> dict[str, dict[str, str]]:
    """``end_metadata`` helper: the run summary as a ``summary`` metadata record (JSON text)."""
    return {"summary": {"json": json.dumps(summary, sort_keys=True, default=str)}}
