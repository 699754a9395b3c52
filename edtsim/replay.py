"""Reading a recording back: :class:`Recording` (MCAP → columns, raw messages, metadata) and
:func:`play` (publish it onto a ROS 2 graph, like ``ros2 bag play --clock``).

:class:`Recording` is what ``edtsim report``, ``edtsim replay`` and the replay transport
(``edtsim run --replay RUN.mcap --replace NAME``) read.  It works from the MCAP file alone.

The ``mcap`` library reads the file: header, summary (schemas, channels, statistics, chunk
indexes), metadata and attachments (:func:`mcap.reader.make_reader`), each chunk record and
its decompression (:func:`edtsim.mcap_fast.read_chunk`).  A file is checked first
(:mod:`edtsim.mcap_check`): a damaged one (a writer killed before its summary, a flipped byte)
is refused with the damage named, or with ``allow_partial`` its usable part is rewritten into
a valid file (:func:`edtsim.mcap_check.recover`) and read.  Iterating a simulated day's
~10⁶ messages through the library costs 14 s (19 s decoded by ``mcap_ros2``;
``benchmarks/bench_mcap.py``), so the bulk of an indexed file is decoded from the chunk
bytes the library hands over:

* :meth:`Recording.series` decodes whole channels into NumPy columns.  For files with
  chunk and message indexes (every edtsim recording, and what rosbag2 writes) it gathers
  the values straight out of each decompressed chunk at the offsets of the message index,
  vectorised, for the five message types edtsim records (``std_msgs/Float64``, ``Int32``,
  ``Bool``, ``geometry_msgs/Vector3Stamped``, ``rosgraph_msgs/Clock``): a simulated day of
  every signal decodes in 0.25 s.  Other files (no chunk or message index, big-endian CDR)
  take the library's message-by-message path with the same result (``tests/test_replay.py``
  compares both, and the fast path with ``mcap_ros2``'s decoder).
* :meth:`Recording.messages` yields the raw CDR payloads in log-time order (file order
  within one log time), optionally filtered by topic and time window: sliced out of the
  chunk bytes for indexed files (in the order of the library's ``iter_messages`` with
  ``log_time_order=True``, tested), through the library otherwise.
* The metadata records (``edtsim``, ``scenario``, ``run``, ``summary``, ``rosbag2``) give the
  scenario (:meth:`Recording.scenario`), the run summary and the time grid.

:func:`play` needs rclpy (the ``ros`` extra).  It publishes every selected message as the
recorded CDR bytes (``Publisher.publish(bytes)``, no re-serialisation), each topic with the
QoS profile recorded in its channel's ``offered_qos_profiles``, in log-time order, at
``rate`` × real time or as fast as possible (``rate=None``).  ``/clock`` is driven from the
log: before the messages of each new log time ``t`` it publishes
``rosgraph_msgs/Clock(t)`` (best effort, depth 1, the QoS of ``/clock`` in rosbag2 and in
the recording), so nodes with ``use_sim_time`` follow the recorded simulation time; the
recorded ``/clock`` channel itself is not re-published (it would duplicate the ticks).
A reliable keep-last publisher never overwrites a sample its reliable subscribers have not
acknowledged: after ``depth`` messages on a topic the player waits for the acknowledgements
(``Publisher.wait_for_all_acked``, at most :data:`ACK_TIMEOUT_S`) — so ``--rate max`` is as
fast as the subscribers, not lossy.  Best-effort topics (``/clock``) may drop or coalesce.
Unless already set, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps discovery on this
machine; ``ROS_DOMAIN_ID`` and ``RMW_IMPLEMENTATION`` are taken from the environment.
"""

from __future__ import annotations

import fnmatch
import functools
import json
import os
import struct
import time
import types
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Metadata
from mcap.stream_reader import StreamReader

from components.contract import NS_PER_S, EdtsimError
from edtsim import mcap_check, mcap_fast
from edtsim.scenario import scenario_from_dict
from edtwire import cdr
from edtwire.msgdefs import MessageTypeError, message_class
from edtwire.topics import (
    CLOCK_TOPIC,
    CLOCK_TYPE,
    TYPE_BOOL,
    TYPE_FLOAT64,
    TYPE_INT32,
    TYPE_VECTOR3_STAMPED,
    topic_name,
)
from ros2_nodes.qos import rclpy_qos

if TYPE_CHECKING:
    from edtsim.scenario import Scenario

FIXED_TYPES = (TYPE_FLOAT64, TYPE_INT32, TYPE_BOOL, TYPE_VECTOR3_STAMPED, CLOCK_TYPE)


class RecordingError(EdtsimError, ValueError):
    """The recording cannot be read, or lacks what was asked for (names file and item)."""


class RecordingDamaged(RecordingError):
    """The file is truncated or corrupt (:mod:`edtsim.mcap_check`): names each damage and what is usable."""


def offset_of(info: mcap_check.Integrity) -> int:
    """``log_time_offset_ns`` of a damaged file, from its ``edtsim`` record if one still reads (else 0)."""
    try:
        with open(info.path, "rb") as f:
            for rec in StreamReader(f, emit_chunks=True).records:
                if isinstance(rec, Metadata) and rec.name == "edtsim":
                    return int(rec.metadata.get("log_time_offset_ns", 0))
    except Exception:  # noqa: BLE001, S110 — a damaged file: read up to the damage only
        pass
    return 0


@dataclass(frozen=True)
class RecordedTopic:
    """One channel of the recording."""

    topic: str
    msg_type: str
    channel_id: int
    message_encoding: str
    qos_profiles: tuple[Mapping[str, Any], ...]
    type_hash: str
    message_count: int | None


@dataclass(frozen=True)
class Series:
    """One channel as columns: ``t_ns`` (int64 simulation time, log time − :attr:`Recording.log_offset_ns`), ``values``.

    ``values`` is float64 for Float64, int32 for Int32, bool for Bool, int64 ns for Clock
    and an ``(n, 3)`` float64 array for Vector3Stamped.
    """

    topic: str
    msg_type: str
    t_ns: np.ndarray
    values: np.ndarray

    @property
    def t_s(self) -> np.ndarray:
        return self.t_ns / NS_PER_S

    def __len__(self) -> int:
        return len(self.t_ns)


class _FastPathUnavailable(Exception):
    pass


class Recording:
    """A recorded run (``run.mcap``), opened read-only; see the module docstring."""

    def __init__(self, path: str | Path, *, allow_partial: bool = False) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise RecordingError(f"{self.path}: no such recording")
        try:
            self.integrity = mcap_check.check(self.path)
        except OSError as exc:
            raise RecordingError(f"{self.path}: cannot read ({exc})") from None
        self._source = self.path  # the file read: the recording, or its usable part rewritten (allow_partial)
        self.partial = not self.integrity.ok
        if self.partial:
            self._open_usable_part(allow_partial)
        self._summary = None
        self.finalised = True  # the file read has its summary (a damaged one is refused or rewritten)
        try:
            with open(self._source, "rb") as f:
                reader = make_reader(f)
                self.header = reader.get_header()
                try:
                    self._summary = reader.get_summary()
                except (McapError, struct.error, ValueError, EOFError):
                    self._summary = None
                if self._summary is not None:
                    self.metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
                    self.attachment_names = tuple(a.name for a in reader.iter_attachments())
        except (McapError, OSError, struct.error, ValueError, EOFError) as exc:
            raise RecordingError(f"{self.path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
        if self._summary is None:  # mcap_check vouched for the summary: the library disagrees
            raise RecordingError(f"{self.path}: the mcap reader finds no summary section; try edtsim recover")
        self._schemas, self._channels = self._summary.schemas, self._summary.channels
        stats = self._summary.statistics
        counts = dict(stats.channel_message_counts) if stats is not None else {}
        self.topics: dict[str, RecordedTopic] = {}
        for cid, ch in sorted(self._channels.items()):
            schema = self._schemas.get(ch.schema_id)
            self.topics[ch.topic] = RecordedTopic(
                topic=ch.topic,
                msg_type=schema.name if schema is not None else "",
                channel_id=cid,
                message_encoding=ch.message_encoding,
                qos_profiles=_parse_qos(ch.metadata.get("offered_qos_profiles", "")),
                type_hash=ch.metadata.get("topic_type_hash", ""),
                message_count=counts.get(cid),
            )

    def _open_usable_part(self, allow_partial: bool) -> None:
        """A damaged file: refuse it, naming the damage, or (``allow_partial``) read its usable part."""
        info = self.integrity
        if info.problems[0].kind == "not an MCAP file":
            raise RecordingError(f"{self.path}: not a readable MCAP file (it does not start with the MCAP magic)")
        offset = offset_of(info)
        if not allow_partial or info.usable_time_ns is None:
            hint = (
                "nothing in it can be used"
                if info.usable_time_ns is None
                else f"read the usable part with --allow-partial, or rewrite it: edtsim recover {self.path}"
            )
            raise RecordingDamaged(f"{info.describe(offset)}\n  {hint}")
        import tempfile

        fd, name = tempfile.mkstemp(prefix="edtsim-usable-", suffix=".mcap")
        os.close(fd)
        self._usable_copy = Path(name)
        try:
            mcap_check.recover(self.path, self._usable_copy, info)
        except (OSError, ValueError) as exc:
            self._usable_copy.unlink(missing_ok=True)
            raise RecordingDamaged(
                f"{info.describe(offset)}\n  and its usable part cannot be rewritten: {exc}"
            ) from None
        self._source = self._usable_copy

    def __del__(self) -> None:
        copy = getattr(self, "_usable_copy", None)
        if copy is not None:
            copy.unlink(missing_ok=True)

    def damage_note(self) -> str:
        """'' for an intact file; else the damage and what of it is read (for reports and CLI warnings)."""
        if not self.partial:
            return ""
        return self.integrity.describe(self.log_offset_ns) + "\n  read: the usable part only (--allow-partial)"

    # --- metadata ---------------------------------------------------------------------------

    def __repr__(self) -> str:
        return f"Recording({str(self.path)!r}, {len(self.topics)} topics)"

    @property
    def edtsim(self) -> dict[str, str]:
        """The ``edtsim`` metadata record (empty if the file was not written by edtsim)."""
        return self.metadata.get("edtsim", {})

    @property
    def dt_ns(self) -> int | None:
        value = self.edtsim.get("dt_ns")
        return int(value) if value else None

    @property
    def t0_ns(self) -> int:
        return int(self.edtsim.get("t0_ns", 0))

    @property
    def log_offset_ns(self) -> int:
        """Log time of simulation time 0: the UTC start in ns (recorder ``log_time_offset_ns``).

        0 for recordings of a start before 1970, for recordings older than that key (log
        time counted from the start) and for files not written by edtsim.
        """
        return int(self.edtsim.get("log_time_offset_ns", 0))

    @property
    def time_base(self) -> str:
        """``"utc"`` (log time = UTC instant) or ``"simulation"`` (log time = t, older recordings)."""
        return "utc" if "log_time_offset_ns" in self.edtsim and self.log_offset_ns else "simulation"

    @property
    def software_version(self) -> str | None:
        return self.edtsim.get("software_version")

    @property
    def time_range_ns(self) -> tuple[int, int] | None:
        """First and last log time (UTC ns for current recordings, see :attr:`log_offset_ns`)."""
        stats = self._summary.statistics if self._summary is not None else None
        if stats is None or not stats.message_count:
            return None
        return int(stats.message_start_time), int(stats.message_end_time)

    def run_status(self) -> dict[str, str]:
        """The ``run`` record (status, steps_completed, t_end_ns, …); empty if missing."""
        return self.metadata.get("run", {})

    def summary(self) -> dict[str, Any] | None:
        """The run summary (``summary.json`` as written by ``edtsim run``), or None."""
        text = self.metadata.get("summary", {}).get("json")
        return json.loads(text) if text else None

    def scenario_dict(self) -> dict[str, Any]:
        """The canonical scenario recorded in the file (``scenario`` record)."""
        rec = self.metadata.get("scenario")
        if not rec or not (rec.get("json") or rec.get("yaml")):
            raise RecordingError(
                f"{self.path}: the recording holds no scenario (no 'scenario' metadata record); give SCENARIO"
            )
        if rec.get("json"):
            return json.loads(rec["json"])
        import yaml

        return yaml.safe_load(rec["yaml"])

    def scenario(self, overrides: Sequence[str] = (), classes=None) -> Scenario:
        """The recorded scenario, validated again (``--set`` style ``overrides`` applied)."""
        return scenario_from_dict(
            self.scenario_dict(), overrides=overrides, classes=classes, source=f"{self.path} (recorded scenario)"
        )

    def attachment(self, name: str) -> bytes:
        """The data of the attachment ``name`` (``scenario.yaml``, ``summary.json``)."""
        with open(self._source, "rb") as f:
            for a in make_reader(f).iter_attachments():
                if a.name == name:
                    return a.data
        raise RecordingError(f"{self.path}: no attachment {name!r} (have {list(self.attachment_names)})")

    def schema(self, topic: str) -> tuple[str, str, bytes]:
        """``(name, encoding, data)`` of the schema of ``topic``'s channel (empty if it has none)."""
        info = self.topics[topic]
        sc = self._schemas.get(self._channels[info.channel_id].schema_id)
        return (sc.name, sc.encoding, sc.data) if sc is not None else ("", "", b"")

    # --- topic selection --------------------------------------------------------------------

    def select(self, patterns: Iterable[str] | None = None) -> list[str]:
        """Topics matching any of ``patterns`` (exact names or shell patterns such as ``/edt/tether/*``)."""
        if patterns is None:
            return list(self.topics)
        patterns = list(patterns)
        chosen = [t for t in self.topics if any(t == p or fnmatch.fnmatchcase(t, p) for p in patterns)]
        unmatched = [p for p in patterns if not any(t == p or fnmatch.fnmatchcase(t, p) for t in self.topics)]
        if unmatched:
            raise RecordingError(f"{self.path}: no topic matches {unmatched}; the recording has {len(self.topics)}")
        return chosen

    # --- low level: chunks ------------------------------------------------------------------

    def _chunk_indexes(self):
        if self._summary is None or not self._summary.chunk_indexes:
            raise _FastPathUnavailable("no chunk index")
        idx = sorted(self._summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset))
        if any(not c.message_index_offsets and c.message_index_length == 0 for c in idx if c.uncompressed_size):
            raise _FastPathUnavailable("chunks without message indexes")
        return idx

    def _read_chunk(self, f, ci) -> tuple[np.ndarray, bytes, dict[int, tuple[np.ndarray, np.ndarray]]]:
        """Decompressed chunk (as uint8 array and bytes) and ``channel → (log times, offsets)``."""
        try:
            data, indexes = mcap_fast.read_chunk(f, ci)
        except (McapError, ValueError, EOFError) as exc:
            raise RecordingError(f"{self.path}: chunk at offset {ci.chunk_start_offset}: {exc}") from None
        return np.frombuffer(data, dtype=np.uint8), data, indexes

    # --- columns ----------------------------------------------------------------------------

    def series(self, topics: Iterable[str] | None = None) -> dict[str, Series]:
        """Every message of ``topics`` (default: all of edtsim's fixed types) as :class:`Series`, in log-time order."""
        names = list(self.topics) if topics is None else list(topics)
        unknown = [t for t in names if t not in self.topics]
        if unknown:
            raise RecordingError(f"{self.path}: no topic {unknown}")
        if topics is None:
            names = [t for t in names if self.topics[t].msg_type in FIXED_TYPES]
        bad = [f"{t} ({self.topics[t].msg_type})" for t in names if self.topics[t].msg_type not in FIXED_TYPES]
        if bad:
            raise RecordingError(f"{self.path}: cannot decode {bad} as columns (edtsim decodes {list(FIXED_TYPES)})")
        try:
            out = self._series_fast(names)
        except _FastPathUnavailable:
            out = self._series_slow(names)
        offset = self.log_offset_ns
        if offset:
            out = {t: Series(s.topic, s.msg_type, s.t_ns - offset, s.values) for t, s in out.items()}
        return out

    def signal(self, key: str) -> Series:
        """The series of signal ``"component.signal"`` (topic ``/edt/component/signal``)."""
        comp, _, sig = key.partition(".")
        topic = topic_name(comp, sig)
        if topic not in self.topics:
            raise RecordingError(f"{self.path}: signal {key} (topic {topic}) was not recorded")
        return self.series([topic])[topic]

    def _series_fast(self, names: list[str]) -> dict[str, Series]:
        chunk_indexes = self._chunk_indexes()
        want = {self.topics[t].channel_id: t for t in names}
        parts: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {cid: [] for cid in want}
        with open(self._source, "rb") as f:
            for n_chunk, ci in enumerate(chunk_indexes):
                if not any(cid in ci.message_index_offsets for cid in want):
                    continue
                buf, _, indexes = self._read_chunk(f, ci)
                for cid in want:
                    if cid not in indexes:
                        continue
                    times, offs = indexes[cid]
                    if len(offs) == 0:
                        continue
                    if np.any(buf[offs] != Opcode.MESSAGE):
                        raise RecordingError(f"{self.path}: message index of channel {cid} is corrupt")
                    values = cdr.decode_columns(self.topics[want[cid]].msg_type, buf, offs + mcap_fast.MESSAGE_PAYLOAD)
                    if values is None:
                        raise _FastPathUnavailable("not little-endian CDR")
                    order = np.full(len(offs), n_chunk, dtype=np.int64)
                    parts[cid].append((times, order * (1 << 40) + offs, values))
        out = {}
        for cid, topic in want.items():
            msg_type = self.topics[topic].msg_type
            if parts[cid]:
                t = np.concatenate([p[0] for p in parts[cid]])
                where = np.concatenate([p[1] for p in parts[cid]])
                v = np.concatenate([p[2] for p in parts[cid]])
                order = np.lexsort((where, t))
                t, v = t[order], v[order]
            else:
                t, v = np.zeros(0, np.int64), _empty(msg_type)
            out[topic] = Series(topic, msg_type, t, v)
        return out

    def _series_slow(self, names: list[str]) -> dict[str, Series]:
        cols: dict[str, tuple[list[int], list[Any]]] = {t: ([], []) for t in names}
        for topic, t_ns, data in self.messages(names):
            ts, vs = cols[topic]
            ts.append(t_ns)
            vs.append(cdr.decode(self.topics[topic].msg_type, data))
        out = {}
        for topic, (ts, vs) in cols.items():
            msg_type = self.topics[topic].msg_type
            values = np.asarray(vs, dtype=_dtype(msg_type)) if vs else _empty(msg_type)
            if msg_type == TYPE_VECTOR3_STAMPED:
                values = values.reshape(-1, 3)
            out[topic] = Series(topic, msg_type, np.asarray(ts, dtype=np.int64), values)
        return out

    # --- raw messages -----------------------------------------------------------------------

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, log_time_ns, cdr_bytes)`` in log-time order, ``start_ns ≤ log time ≤ end_ns``.

        Log times, not simulation times: add :attr:`log_offset_ns` to a simulation-time window.
        """
        names = list(self.topics) if topics is None else list(topics)
        want = {self.topics[t].channel_id: t for t in names}
        lo = -1 if start_ns is None else int(start_ns)
        hi = (1 << 64) if end_ns is None else int(end_ns)
        try:
            chunk_indexes = self._chunk_indexes()
            ordered = all(a.message_end_time <= b.message_start_time for a, b in zip(chunk_indexes, chunk_indexes[1:]))
            if not ordered:
                raise _FastPathUnavailable("overlapping chunks")
        except _FastPathUnavailable:
            yield from self._messages_slow(want, lo, hi)
            return
        with open(self._source, "rb") as f:
            for ci in chunk_indexes:
                if ci.message_end_time < lo or ci.message_start_time > hi:
                    continue
                if not any(cid in ci.message_index_offsets for cid in want):
                    continue
                buf, data, indexes = self._read_chunk(f, ci)
                ts, offs, cids = [], [], []
                for cid in want:
                    if cid in indexes and len(indexes[cid][1]):
                        t, o = indexes[cid]
                        ts.append(t)
                        offs.append(o)
                        cids.append(np.full(len(o), cid, dtype=np.int64))
                if not ts:
                    continue
                t = np.concatenate(ts)
                o = np.concatenate(offs)
                c = np.concatenate(cids)
                keep = (t >= lo) & (t <= hi)
                t, o, c = t[keep], o[keep], c[keep]
                order = np.lexsort((o, t))
                t, o, c = t[order], o[order], c[order]
                lengths = cdr.gather(buf, o + 1, 8, "<u8")[:, 0].astype(np.int64)
                begin = (o + mcap_fast.MESSAGE_PAYLOAD).tolist()
                end = (o + mcap_fast.RECORD_HEAD + lengths).tolist()
                for topic_id, t_ns, b, e in zip(c.tolist(), t.tolist(), begin, end):
                    yield want[topic_id], t_ns, data[b:e]

    def _messages_slow(self, want: Mapping[int, str], lo: int, hi: int) -> Iterator[tuple[str, int, bytes]]:
        with open(self._source, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
                if channel.id in want and lo <= message.log_time <= hi:
                    yield want[channel.id], message.log_time, message.data


def _dtype(msg_type: str):
    return {
        TYPE_FLOAT64: np.float64,
        TYPE_INT32: np.int32,
        TYPE_BOOL: bool,
        CLOCK_TYPE: np.int64,
        TYPE_VECTOR3_STAMPED: np.float64,
    }[msg_type]


def _empty(msg_type: str) -> np.ndarray:
    if msg_type == TYPE_VECTOR3_STAMPED:
        return np.zeros((0, 3))
    return np.zeros(0, dtype=_dtype(msg_type))


@functools.lru_cache(maxsize=64)
def _parse_qos(text: str) -> tuple[Mapping[str, Any], ...]:
    """``offered_qos_profiles`` text → profiles (cached: every channel of a file shares a few texts)."""
    if not text:
        return ()
    import yaml

    try:
        profiles = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))  # noqa: S506 (safe loaders)
    except yaml.YAMLError:
        return ()
    return tuple(types.MappingProxyType(p) for p in (profiles or ()) if isinstance(p, Mapping))


# --------------------------------------------------------------------------------------
# Publishing onto a ROS 2 graph
# --------------------------------------------------------------------------------------

#: rosbag2's default offer when a topic recorded no QoS (Rosbag2QoS{}: keep last 10, reliable, volatile)
DEFAULT_QOS: Mapping[str, Any] = {
    "history": "keep_last",
    "depth": 10,
    "reliability": "reliable",
    "durability": "volatile",
    "liveliness": "automatic",
    "avoid_ros_namespace_conventions": False,
}
#: QoS of the generated /clock when the recording has no /clock channel (rclcpp::ClockQoS)
CLOCK_QOS: Mapping[str, Any] = {
    "history": "keep_last",
    "depth": 1,
    "reliability": "best_effort",
    "durability": "volatile",
}
#: longest wait for reliable subscribers to acknowledge a full history (then the player goes on)
ACK_TIMEOUT_S = 2.0


@dataclass
class PlayStats:
    """What :func:`play` did (``first_ns``, ``last_ns``: log times)."""

    messages: int = 0
    clock_ticks: int = 0
    loops: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    wall_s: float = 0.0
    interrupted: bool = False
    topics: tuple[str, ...] = ()
    #: topics not published because their message package is not installed ("topic (type)")
    skipped: tuple[str, ...] = ()


def _rate(rate: float | None) -> float | None:
    if rate is None:
        return None
    rate = float(rate)
    if rate != rate or rate < 0:
        raise RecordingError(f"rate must be > 0 (× real time), or 0 / 'max' for as fast as possible; got {rate}")
    return None if rate == 0 or rate == float("inf") else rate


def parse_rate(text: str) -> float | None:
    """``--rate`` argument: a positive factor, or ``0`` / ``max`` / ``inf`` (as fast as possible → None)."""
    if str(text).strip().lower() in ("max", "inf", "fast", "0", "0.0"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise RecordingError(f"--rate {text!r}: give a factor > 0, or 0 / 'max' for as fast as possible") from None
    return _rate(value)


def play(
    recording: Recording | str | Path,
    *,
    rate: float | None = 1.0,
    topics: Iterable[str] | None = None,
    start_s: float | None = None,
    end_s: float | None = None,
    loop: bool = False,
    delay_s: float = 0.0,
    wait_for_subscribers: int = 0,
    wait_timeout_s: float = 30.0,
    clock: bool = True,
    node_name: str = "edtsim_replay",
    progress: Callable[[int, int], None] | None = None,
    max_loops: int | None = None,
) -> PlayStats:
    """Publish the recording onto the ROS 2 graph; see the module docstring.

    Parameters
    ----------
    rate:
        Real-time factor R (> 0): simulated second ``t`` is published ``(t − t_start)/R`` wall
        seconds after the start.  ``None`` (CLI ``--rate max`` or ``0``): as fast as possible.
    topics:
        Topic names or shell patterns (default: every topic).
    start_s, end_s:
        Window of simulation time (log time, s), both ends included.
    loop:
        Start again from ``start_s`` after the end (until Ctrl-C, or ``max_loops`` passes).
    delay_s:
        Wait this long after creating the publishers (discovery) before the first message.
    wait_for_subscribers:
        Before the delay, wait (at most ``wait_timeout_s``) until the publishers (``/clock``
        included) have this many matched subscriptions in total.
    clock:
        Publish ``/clock`` driven from the log (default True).
    progress:
        ``callback(messages_published, messages_planned)`` every few hundred messages.
    """
    rec = recording if isinstance(recording, Recording) else Recording(recording)
    rate = _rate(rate)
    if delay_s is None or delay_s < 0:
        raise RecordingError(f"delay must be ≥ 0 s, got {delay_s}")
    if start_s is not None and end_s is not None and end_s < start_s:
        raise RecordingError(f"--end {end_s} s is before --start {start_s} s")
    chosen = rec.select(topics)
    data_topics = [t for t in chosen if not (clock and t == CLOCK_TOPIC)]
    # the window is in simulation time; the messages carry log times (UTC for current recordings)
    start_ns = None if start_s is None else rec.log_offset_ns + int(round(start_s * NS_PER_S))
    end_ns = None if end_s is None else rec.log_offset_ns + int(round(end_s * NS_PER_S))
    planned = _count_planned(rec, data_topics, start_ns, end_ns)

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(args=[], context=context)
    stats = PlayStats(topics=tuple(data_topics))
    node = None
    try:
        node = rclpy.create_node(node_name, context=context, start_parameter_services=False)
        from rclpy.qos import HistoryPolicy, ReliabilityPolicy

        publishers = {}
        window: dict[str, int] = {}  # reliable keep-last topics: history depth
        for t in list(data_topics):
            info = rec.topics[t]
            qos = rclpy_qos(info.qos_profiles[0] if info.qos_profiles else DEFAULT_QOS)
            try:
                cls = message_class(info.msg_type)
            except MessageTypeError:  # e.g. the scene's tf2_msgs / visualization_msgs without their packages
                data_topics.remove(t)
                stats.skipped += (f"{t} ({info.msg_type})",)
                continue
            publishers[t] = node.create_publisher(cls, t, qos)
            if qos.reliability == ReliabilityPolicy.RELIABLE and qos.history == HistoryPolicy.KEEP_LAST:
                window[t] = qos.depth
        stats.topics = tuple(data_topics)
        planned = _count_planned(rec, data_topics, start_ns, end_ns)
        unacked = dict.fromkeys(window, 0)
        clock_pub = None
        if clock:
            recorded = rec.topics.get(CLOCK_TOPIC)
            profile = recorded.qos_profiles[0] if recorded is not None and recorded.qos_profiles else CLOCK_QOS
            clock_pub = node.create_publisher(message_class(CLOCK_TYPE), CLOCK_TOPIC, rclpy_qos(profile))
        if wait_for_subscribers > 0:
            deadline = time.monotonic() + wait_timeout_s
            pubs = list(publishers.values()) + ([clock_pub] if clock_pub is not None else [])
            while time.monotonic() < deadline and sum(p.get_subscription_count() for p in pubs) < wait_for_subscribers:
                time.sleep(0.02)
        if delay_s:
            time.sleep(delay_s)

        wall0 = time.perf_counter()
        while True:
            t_first = None
            last_t = None
            loop_wall0 = time.perf_counter()
            for topic, t_ns, data in rec.messages(data_topics, start_ns, end_ns):
                if t_ns != last_t:
                    if t_first is None:
                        t_first = start_ns if start_ns is not None else t_ns
                    if rate is not None:
                        target = loop_wall0 + (t_ns - t_first) / NS_PER_S / rate
                        pause = target - time.perf_counter()
                        if pause > 0:
                            time.sleep(pause)
                    if clock_pub is not None:
                        clock_pub.publish(cdr.serialize_clock(t_ns))
                        stats.clock_ticks += 1
                    last_t = t_ns
                    if stats.first_ns is None:
                        stats.first_ns = t_ns
                    stats.last_ns = t_ns
                if topic in unacked:
                    if unacked[topic] >= window[topic]:
                        # the keep-last history is full: let the subscribers acknowledge it first
                        publishers[topic].wait_for_all_acked(timeout=_duration(ACK_TIMEOUT_S))
                        unacked[topic] = 0
                    unacked[topic] += 1
                publishers[topic].publish(data)
                stats.messages += 1
                if progress is not None and stats.messages % 500 == 0:
                    progress(stats.messages, planned)
            stats.loops += 1
            if not loop or (max_loops is not None and stats.loops >= max_loops) or last_t is None:
                break
        if progress is not None:
            progress(stats.messages, planned)
        # let reliable subscribers receive the tail before the publishers go away
        for p in publishers.values():
            try:
                p.wait_for_all_acked(timeout=_duration(5.0))
            except Exception:  # noqa: BLE001, S112 — best effort (not every RMW supports it)
                continue
        stats.wall_s = time.perf_counter() - wall0
    except KeyboardInterrupt:
        stats.interrupted = True
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)
    return stats


def _duration(seconds: float):
    from rclpy.duration import Duration

    return Duration(nanoseconds=int(seconds * NS_PER_S))


def _count_planned(rec: Recording, topics: Sequence[str], start_ns: int | None, end_ns: int | None) -> int:
    if start_ns is None and end_ns is None and all(rec.topics[t].message_count is not None for t in topics):
        return sum(rec.topics[t].message_count for t in topics)
    return 0  # unknown up front
