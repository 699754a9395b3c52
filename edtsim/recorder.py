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
= ``/clock`` = the *simulation time* ``t`` in ns, counted from the scenario start
(``t0 = 0``).  The UTC instant of ``t = 0`` is the scenario ``start`` (``epoch_unix``),
stored in the ``edtsim`` metadata record.  Unix-epoch log times were rejected because MCAP
log times are unsigned (scenarios may start in 1900–1969) and because the ROS 2 graph
publishes the same simulation time on ``/clock``, so a bag recorded there and this file agree.

**Metadata records**: ``edtsim`` (software version, time convention, start, epoch, dt,
master, transport, component order), ``scenario`` (canonical YAML and JSON, digest) at the
start; at the end ``run`` (status, steps, simulated time reached, wall time, error) and any
records returned by the ``end_metadata`` callback (the CLI adds ``summary``), then
``rosbag2``.  **Attachments**: ``scenario.yaml`` (canonical scenario, at the start) and
``summary.json`` (the ``json`` of a ``summary`` record, at the end), so that
``mcap get attachment`` (or :meth:`edtsim.replay.Recording.attachment`) recovers the files
needed to reproduce and to report the run.

**Speed.**  Messages are not written one by one: the recorder keeps the samples of the
current chunk and, per chunk, fills one NumPy structured array whose packed layout is the
byte image of all message records of a step (record header + CDR payload, see
:mod:`edtwire.cdr`), then writes it, its message indexes and the chunk record at once.
Memory stays bounded by one chunk.  If the run stops (failure or Ctrl-C) the observer's
``on_end`` writes the samples received so far and a complete summary, so the file is valid
up to the last complete step.
"""

from __future__ import annotations

import json
import operator
import struct
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from edtsim import bag
from edtsim.orchestrator import Observer, RunMeta, RunStatus
from edtwire import cdr
from edtwire.msgdefs import full_definition
from edtwire.qos import CLOCK_QOS, SIGNAL_QOS, qos_yaml
from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED, topic_map

MCAP_MAGIC = b"\x89MCAP0\r\n"
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
TIME_CONVENTION = (
    "log_time = publish_time = header.stamp = /clock = simulation time t in ns since the scenario "
    "start (t0 = 0); t = 0 is the UTC instant 'start' (epoch_unix s since 1970-01-01T00:00:00Z)"
)

_REC_HEADER = [("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("lt", "<u8"), ("pt", "<u8")]
_REC_HEADER_SIZE = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time


class _ChannelPlan:
    """Where one channel's message sits in the per-step record block."""

    __slots__ = ("channel_id", "topic", "msg_type", "key", "frame", "prefix", "offset", "record_size")

    def __init__(self, channel_id: int, topic: str, msg_type: str, key: str | None, frame: str | None):
        self.channel_id = channel_id
        self.topic = topic
        self.msg_type = msg_type
        self.key = key
        self.frame = frame
        self.prefix = f"c{channel_id}_"
        self.offset = 0
        self.record_size = 0


class McapRecorder(Observer):
    """Streams ``run.mcap``; see the module docstring.

    Parameters
    ----------
    path:
        Output file (parent directories are created).
    chunk_size:
        Target uncompressed chunk size in bytes (whole steps per chunk).
    compression:
        ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
    software_version:
        Written to the ``edtsim`` metadata record (default: ``edtsim.__version__``).
    end_metadata:
        ``callback(status) -> {record name: {key: text}}``, called in :meth:`on_end`
        after the last chunk; the CLI uses it to store the summary.
    """

    name = "recorder"

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
        software_version: str | None = None,
        end_metadata: Callable[[RunStatus], Mapping[str, Mapping[str, str]]] | None = None,
    ) -> None:
        if compression not in ("zstd", "lz4", "none"):
            raise ValueError(f"compression must be 'zstd', 'lz4' or 'none', got {compression!r}")
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.compression = compression
        if software_version is None:
            from edtsim import __version__ as software_version
        self.software_version = software_version
        self.end_metadata = end_metadata
        self._file = None
        self._closed = False
        self.message_count = 0
        self.chunk_count = 0

    # --- low-level output ---------------------------------------------------------------

    def _write(self, data: bytes) -> None:
        self._file.write(data)
        self._pos += len(data)
        self._data_crc = zlib.crc32(data, self._data_crc)

    def _write_record(self, record) -> int:
        """Write one mcap record object; return its file offset."""
        builder = RecordBuilder()
        record.write(builder)
        offset = self._pos
        self._write(builder.end())
        return offset

    def _compress(self, data: bytes) -> tuple[str, bytes]:
        if self.compression == "zstd":
            return "zstd", self._zstd.compress(data)
        if self.compression == "lz4":
            return "lz4", self._lz4.compress(data)
        return "", data

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write an MCAP metadata record now (data section, indexed in the summary)."""
        record = Metadata(name=name, metadata={str(k): str(v) for k, v in data.items()})
        builder = RecordBuilder()
        record.write(builder)
        blob = builder.end()
        self._metadata_indexes.append(MetadataIndex(offset=self._pos, length=len(blob), name=name))
        self._write(blob)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time: int = 0) -> None:
        """Write an MCAP attachment now (data section, indexed in the summary)."""
        import time

        record = Attachment(
            create_time=time.time_ns(), log_time=int(log_time), name=name, media_type=media_type, data=bytes(data)
        )
        builder = RecordBuilder()
        record.write(builder)
        blob = builder.end()
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=self._pos,
                length=len(blob),
                log_time=record.log_time,
                create_time=record.create_time,
                data_size=len(record.data),
                name=name,
                media_type=media_type,
            )
        )
        self._write(blob)

    # --- observer hooks -----------------------------------------------------------------

    def on_start(self, meta: RunMeta) -> None:
        if self.compression == "zstd":
            import zstandard

            self._zstd = zstandard.ZstdCompressor(level=3)
        elif self.compression == "lz4":
            import lz4.frame

            self._lz4 = lz4.frame
        self.meta = meta
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 — closed in on_end
        self._pos = 0
        self._data_crc = 0
        self._schemas: dict[str, Schema] = {}
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._rows: list[tuple[int, int, tuple]] = []
        self._first_time: int | None = None
        self._last_time = 0
        self._samples = 0

        self._write(MCAP_MAGIC)
        self._write_record(Header(profile=PROFILE, library=f"edtsim/{self.software_version}"))

        # channels: /clock, then every output of every component (topic map order)
        plans = [_ChannelPlan(1, CLOCK_TOPIC, CLOCK_TYPE, None, None)]
        for spec in topic_map(meta.classes):
            plans.append(_ChannelPlan(len(plans) + 1, spec.topic, spec.msg_type, spec.key, spec.signal.frame))
        missing = [p.key for p in plans[1:] if p.key not in meta.output_keys]
        if missing:
            raise ValueError(f"recorder: outputs {missing} are not delivered by the orchestrator")
        for plan in plans:
            if plan.msg_type not in self._schemas:
                schema = Schema(
                    id=len(self._schemas) + 1,
                    name=plan.msg_type,
                    encoding=SCHEMA_ENCODING,
                    data=full_definition(plan.msg_type).encode(),
                )
                self._schemas[plan.msg_type] = schema
                self._write_record(schema)
            qos = CLOCK_QOS if plan.topic == CLOCK_TOPIC else SIGNAL_QOS
            channel = Channel(
                id=plan.channel_id,
                topic=plan.topic,
                message_encoding=MESSAGE_ENCODING,
                schema_id=self._schemas[plan.msg_type].id,
                metadata={"offered_qos_profiles": qos_yaml(qos), "topic_type_hash": bag.type_hash(plan.msg_type)},
            )
            self._channels.append(channel)
            self._write_record(channel)
        self._plans = plans
        self._value_plans = plans[1:]
        self._getter = operator.itemgetter(*(p.key for p in self._value_plans)) if self._value_plans else None

        # the byte image of one step: every message record back to back
        fields: list[tuple[str, str]] = []
        offset = 0
        for plan in plans:
            payload = cdr.payload_layout(plan.msg_type, plan.frame)
            rec_fields = [(plan.prefix + n, d) for n, d in _REC_HEADER + payload]
            size = int(np.dtype(rec_fields).itemsize)
            plan.offset = offset
            plan.record_size = size
            offset += size
            fields.extend(rec_fields)
        self._dtype = np.dtype(fields)
        template = np.zeros(1, dtype=self._dtype)
        for plan in plans:
            p = plan.prefix
            template[p + "op"] = int(Opcode.MESSAGE)
            template[p + "len"] = plan.record_size - 9
            template[p + "ch"] = plan.channel_id
            template[p + "enc"] = cdr.ENCAPSULATION_U32
            if plan.msg_type == TYPE_VECTOR3_STAMPED:
                raw = plan.frame.encode()
                template[p + "flen"] = len(raw) + 1
                template[p + "frame"] = raw
        self._template = template
        self._step_size = self._dtype.itemsize
        self._steps_per_chunk = max(1, self.chunk_size // self._step_size)

        self.add_metadata("edtsim", self._run_metadata(meta))
        if meta.scenario is not None:
            sc = meta.scenario
            self.add_metadata("scenario", {"yaml": sc.to_yaml(), "json": sc.to_json(), "digest": sc.digest()})
            self.add_attachment("scenario.yaml", "application/yaml", sc.to_yaml().encode(), log_time=meta.t0_ns)

    def _run_metadata(self, meta: RunMeta) -> dict[str, str]:
        sc = meta.scenario
        data = {
            "software_version": self.software_version,
            "time_convention": TIME_CONVENTION,
            "t0_ns": str(meta.t0_ns),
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
        self._rows.append((k, t_ns, row))  # one append: a Ctrl-C never leaves half a step
        if len(self._rows) >= self._steps_per_chunk:
            self._flush_chunk()

    def on_end(self, status: RunStatus) -> None:
        if self._file is None or self._closed:
            return
        try:
            self._flush_chunk()
            end = {
                "status": status.status,
                "steps_completed": str(status.steps_completed),
                "t_end_ns": str(status.t_end_ns),
                "wall_time_s": f"{status.wall_time_s:.6f}",
                "error": "" if status.error is None else str(status.error),
            }
            self.add_metadata("run", end)
            if self.end_metadata is not None:
                for name, data in self.end_metadata(status).items():
                    self.add_metadata(name, data)
                    if name == "summary" and data.get("json"):
                        self.add_attachment("summary.json", "application/json", data["json"].encode(), status.t_end_ns)
            self.add_metadata(bag.ROSBAG2_RECORD, bag.rosbag2_record(self._bag_info(status)))
            self._finish()
        finally:
            self._file.close()
            self._closed = True

    def _bag_info(self, status: RunStatus) -> bag.BagInfo:
        """What rosbag2 would list for this file (every channel has one message per sample)."""
        channels = [(p.topic, p.msg_type, [CLOCK_QOS if p.topic == CLOCK_TOPIC else SIGNAL_QOS]) for p in self._plans]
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
            topics=bag.bag_topics(channels, {p.topic: self._samples for p in self._plans}),
            start_ns=self._first_time or 0,
            end_ns=self._last_time,
            custom_data=custom,
        )

    # --- chunks ---------------------------------------------------------------------------

    def _flush_chunk(self) -> None:
        rows = self._rows
        n = len(rows)
        if n == 0:
            return
        self._rows = []
        ks = np.fromiter((r[0] for r in rows), dtype=np.int64, count=n)
        ts = np.fromiter((r[1] for r in rows), dtype=np.int64, count=n)
        columns = list(zip(*(r[2] for r in rows))) if self._value_plans else []
        arr = np.repeat(self._template, n)
        sec, nanosec = np.divmod(ts, cdr.NS_PER_S)
        if sec.max() > cdr.INT32_MAX:
            raise ValueError("recorder: simulation time beyond the int32 seconds of builtin_interfaces/Time")
        seq = (ks & 0xFFFFFFFF).astype(np.uint32)
        for plan in self._plans:
            p = plan.prefix
            arr[p + "seq"] = seq
            arr[p + "lt"] = ts
            arr[p + "pt"] = ts
        clock = self._plans[0].prefix
        arr[clock + "sec"] = sec
        arr[clock + "nanosec"] = nanosec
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
        data = arr.tobytes()
        compression, compressed = self._compress(data)
        t_first, t_last = int(ts.min()), int(ts.max())
        chunk = Chunk(
            message_start_time=t_first,
            message_end_time=t_last,
            uncompressed_size=len(data),
            uncompressed_crc=zlib.crc32(data),
            compression=compression,
            data=compressed,
        )
        chunk_start = self._pos
        self._write_record(chunk)
        chunk_length = self._pos - chunk_start

        # message indexes: (log time, offset of the record inside the uncompressed chunk)
        index_start = self._pos
        offsets: dict[int, int] = {}
        step_offsets = np.arange(n, dtype=np.uint64) * np.uint64(self._step_size)
        pairs = np.empty((n, 2), dtype="<u8")
        pairs[:, 0] = ts
        blobs = []
        pos = index_start
        for plan in self._plans:
            pairs[:, 1] = step_offsets + np.uint64(plan.offset)
            body = pairs.tobytes()
            head = struct.pack("<BQHI", int(Opcode.MESSAGE_INDEX), 2 + 4 + len(body), plan.channel_id, len(body))
            offsets[plan.channel_id] = pos
            blobs.append(head)
            blobs.append(body)
            pos += len(head) + len(body)
        self._write(b"".join(blobs))
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=t_first,
                message_end_time=t_last,
                chunk_start_offset=chunk_start,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=self._pos - index_start,
                compression=compression,
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        if self._first_time is None:
            self._first_time = t_first
        self._last_time = max(self._last_time, t_last)
        self._samples += n
        self.message_count += n * len(self._plans)
        self.chunk_count += 1
        self._file.flush()

    # --- summary section ------------------------------------------------------------------

    def _finish(self) -> None:
        self._write_record(DataEnd(data_section_crc=self._data_crc))
        summary_start = self._pos
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: Opcode, records) -> None:
            start = builder.count
            for r in records:
                r.write(builder)
            if builder.count > start:
                offsets.append(SummaryOffset(opcode, summary_start + start, builder.count - start))

        group(Opcode.SCHEMA, self._schemas.values())
        group(Opcode.CHANNEL, self._channels)
        stats = Statistics(
            message_count=self.message_count,
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes),
            chunk_count=self.chunk_count,
            message_start_time=self._first_time or 0,
            message_end_time=self._last_time,
            channel_message_counts={c.id: self._samples for c in self._channels},
        )
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, self._attachment_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + builder.count
        for off in offsets:
            off.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", int(Opcode.FOOTER), 20, summary_start, summary_offset_start), crc)
        self._file.write(summary)
        self._pos += len(summary)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(footer)
        self._file.write(footer.end())
        self._file.write(MCAP_MAGIC)


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """All metadata records of an MCAP file (name → key → text)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def summary_metadata(summary: Mapping[str, Any]) -> dict[str, dict[str, str]]:
    """``end_metadata`` helper: the run summary as a ``summary`` metadata record (JSON text)."""
    return {"summary": {"json": json.dumps(summary, sort_keys=True, default=str)}}
