"""The two pieces of MCAP input/output that edtsim does with NumPy instead of the ``mcap`` library.

Everything else — header, schemas, channels, chunks (compression, CRCs), chunk and message
indexes, statistics, metadata, attachments, summary, footer, reading the summary, the chunk
records and their decompression — is the ``mcap`` library (:class:`mcap.writer.Writer`,
:func:`mcap.reader.make_reader`, :mod:`mcap.stream_reader`); :class:`LevelWriter` only gives
its zstd compression a level of its own.  Its Python costs a few µs per
message, and a simulated day holds 924 587 messages; ``benchmarks/bench_mcap.py`` measured
(2 cores, one day; figures in its docstring):

* **writing**: ``Writer.add_message`` with edtsim's CDR payloads takes 4.3–5.5 s a day (CPU),
  ``mcap_ros2``'s Writer 6.3 s, against ≈ 0.09 s for the whole recorder this way (9.6–11.3 µs
  a step in a one-day run, the compression on its own thread).  :func:`add_block` therefore
  hands the writer's chunk builder the byte image of many whole message records at once (built
  by :mod:`edtsim.recorder`: the compiled records kernel or a NumPy structured array for the
  signals, then :func:`message_records` for the scene messages, one write) with their message indexes, and
  updates the writer's statistics — exactly what the same ``add_message`` calls would have
  done: the file is byte for byte the one the library writes message by message
  (``tests/test_recorder.py``, ``tests/test_kernel_records.py``).  Several blocks may go into
  one chunk when their channels differ (:func:`add_messages`).  The library's own
  :meth:`~mcap.writer.Writer.flush` then
  compresses the chunk and writes it with its index.  This reaches two private attributes of
  ``mcap.writer.Writer`` (``__chunk_builder``, ``__statistics``, checked by
  :func:`block_writes_supported`); with an ``mcap`` that changes them the recorder falls back
  to ``add_message`` (same file, slower) and the test says so.
* **reading**: iterating the messages with the library (``iter_messages``) takes 14 s a day
  and decoding them with ``mcap_ros2`` 19 s, against 0.25 s for every series with NumPy.  The
  library reads the chunk record and decompresses it (:func:`read_chunk`); the message index
  records that follow it are parsed with NumPy here (``MessageIndex.read`` loops over every
  entry in Python: 0.51 s a day against 0.06 s), and :mod:`edtsim.replay` gathers the values
  at those offsets, vectorised.

Record layouts used (MCAP specification, little endian): a record is ``opcode (u8), length
(u64), body``; a Message body is ``channel_id (u16), sequence (u32), log_time (u64),
publish_time (u64), data``; a Message Index body is ``channel_id (u16), records length (u32),
(log_time u64, offset u64)*`` with offsets into the uncompressed chunk.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.opcode import Opcode
from mcap.records import Chunk, ChunkIndex, MessageIndex
from mcap.stream_reader import get_chunk_data_stream
from mcap.writer import CompressionType, IndexType, Writer

#: opcode (1) + record length (8)
RECORD_HEAD = 1 + 8
#: offset of the payload in a Message record: record head, channel id, sequence, log and publish time
MESSAGE_PAYLOAD = RECORD_HEAD + 2 + 4 + 8 + 8
#: NumPy fields of a Message record up to its payload (the recorder appends the CDR payload fields)
MESSAGE_HEAD_FIELDS = [("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("lt", "<u8"), ("pt", "<u8")]

#: a Message Index record up to its entries: opcode, record length, channel id, entries length
_INDEX_HEAD = struct.Struct("<BQHI")

_CHUNK_BUILDER = "_Writer__chunk_builder"
_STATISTICS = "_Writer__statistics"
_CHUNK_INDICES = "_Writer__chunk_indices"
#: the further Writer internals :class:`LevelWriter` uses to finish a chunk as the library does
_CHUNK_STATE = ("compression", "enable_crcs", "record_builder", "stream", "index_types")


class McapFormatError(ValueError):
    """An index of the file points at something else than it says."""


@dataclass
class ArrayMessageIndex(MessageIndex):
    """A Message Index whose ``records`` are an ``(n, 2)`` uint64 array (log time, offset), written at once."""

    def write(self, stream: RecordBuilder) -> None:
        """The record the library's ``MessageIndex.write`` makes, in one write."""
        body = np.ascontiguousarray(self.records, dtype="<u8").tobytes()
        stream.write(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), self.channel_id, len(body)) + body)


class PackedChunkIndex:
    """A Chunk Index record kept as its bytes (≈ 1.2 kB with 113 channels) in the writer's list of
    chunk indexes, instead of a :class:`~mcap.records.ChunkIndex` with a dict of one offset per
    channel (≈ 8 kB of Python objects): written into the summary as the same bytes."""

    __slots__ = ("record",)

    def __init__(self, index: ChunkIndex) -> None:
        stream = RecordBuilder()
        index.write(stream)
        self.record = stream.end()

    def write(self, stream: RecordBuilder) -> None:
        stream.write(self.record)


def pack_chunk_indexes(writer: Writer) -> None:
    """Keep the writer's chunk indexes so far as their bytes (:class:`PackedChunkIndex`): the
    summary ``finish`` writes is the same, the memory they hold until then ≈ 7× less.
    Nothing happens with a ``mcap`` Writer that keeps them elsewhere."""
    indexes = getattr(writer, _CHUNK_INDICES, None)
    if isinstance(indexes, list):
        for i in range(len(indexes) - 1, -1, -1):
            if not isinstance(indexes[i], ChunkIndex):
                break  # the earlier ones are packed already
            indexes[i] = PackedChunkIndex(indexes[i])


class LevelWriter(Writer):
    """The library's :class:`~mcap.writer.Writer`, its zstd chunks compressed at ``zstd_level``.

    ``Writer`` compresses every zstd chunk with ``zstandard.compress`` at zstd's default level
    (3), and has no option for it.  A recorder that writes while it simulates wants zstd's fast
    end (level 1 is the "fastest" preset of MCAP's Go writer): on edtsim's chunks (4.5 MB of
    CDR messages) level 1 takes 5.8 ms a chunk against 13 ms and even writes 14 % less
    (822 against 960 kB), which takes ≈ 75 ms of CPU and 20–30 ms of waiting for the flush
    thread out of a simulated day (``docs/performance.md``, "The recording's share").

    Everything but the compression call is the library's: its chunk builder, its
    :class:`~mcap.records.Chunk`, :class:`~mcap.records.ChunkIndex` and message index records,
    CRCs, statistics and summary.  :meth:`_Writer__finalize_chunk` is the library's own
    method (mcap 1.6) with the level given to ``zstandard``; at level 3 the file is the
    library's byte for byte (``tests/test_recorder.py``).  With an ``mcap`` whose Writer keeps
    other internals (:func:`level_writes_supported`), or for lz4 and uncompressed chunks, the
    library's method runs unchanged.
    """

    def __init__(self, *args, zstd_level: int = 3, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.zstd_level = int(zstd_level)
        self._compressor = zstandard.ZstdCompressor(level=self.zstd_level)
        self._own_chunks = level_writes_supported(self)

    def _Writer__finalize_chunk(self) -> None:  # noqa: N802 — overrides the library's private method
        if not (self._own_chunks and self._Writer__compression == CompressionType.ZSTD):
            return Writer._Writer__finalize_chunk(self)  # noqa: SLF001
        builder = getattr(self, _CHUNK_BUILDER)
        if not builder or builder.num_messages == 0:
            return None
        stats = getattr(self, _STATISTICS)
        records: RecordBuilder = self._Writer__record_builder
        stream = self._Writer__stream
        stats.chunk_count += 1
        chunk_data = builder.end()
        compressed = self._compressor.compress(chunk_data)
        chunk = Chunk(
            compression="zstd",
            data=compressed,
            message_start_time=builder.message_start_time,
            message_end_time=builder.message_end_time,
            uncompressed_crc=zlib.crc32(chunk_data) if self._Writer__enable_crcs else 0,
            uncompressed_size=len(chunk_data),
        )
        self._Writer__flush()
        chunk_start_offset = stream.tell()
        chunk.write(records)
        chunk_index = ChunkIndex(
            message_start_time=chunk.message_start_time,
            message_end_time=chunk.message_end_time,
            chunk_start_offset=chunk_start_offset,
            chunk_length=records.count,
            message_index_offsets={},
            message_index_length=0,
            compression=chunk.compression,
            compressed_size=len(compressed),
            uncompressed_size=chunk.uncompressed_size,
        )
        self._Writer__flush()
        message_index_start_offset = stream.tell()
        if self._Writer__index_types & IndexType.MESSAGE:
            for channel_id, index in builder.message_indices.items():
                chunk_index.message_index_offsets[channel_id] = message_index_start_offset + records.count
                index.write(records)
        chunk_index.message_index_length = records.count
        self._Writer__flush()
        getattr(self, _CHUNK_INDICES).append(chunk_index)
        builder.reset()
        return None


def level_writes_supported(writer: Writer) -> bool:
    """True if this ``mcap`` Writer has the internals :class:`LevelWriter` finishes chunks with."""
    builder = getattr(writer, _CHUNK_BUILDER, None)
    chunk_fields = ("num_messages", "message_start_time", "message_end_time", "message_indices", "end", "reset")
    return (
        all(hasattr(writer, f"_Writer__{name}") for name in _CHUNK_STATE)
        and isinstance(getattr(writer, _CHUNK_INDICES, None), list)
        and callable(getattr(writer, "_Writer__flush", None))
        and hasattr(getattr(writer, _STATISTICS, None), "chunk_count")
        and builder is not None
        and all(hasattr(builder, name) for name in chunk_fields)
    )


def block_writes_supported(writer: Writer) -> bool:
    """True if this ``mcap`` Writer has the chunk builder and statistics :func:`add_block` fills."""
    builder = getattr(writer, _CHUNK_BUILDER, None)
    stats = getattr(writer, _STATISTICS, None)
    return (
        builder is not None
        and all(hasattr(builder, a) for a in ("record_writer", "message_indices", "num_messages", "count"))
        and all(hasattr(builder, a) for a in ("message_start_time", "message_end_time"))
        and stats is not None
        and all(hasattr(stats, a) for a in ("message_count", "channel_message_counts"))
        and all(hasattr(stats, a) for a in ("message_start_time", "message_end_time"))
    )


def chunk_offset(writer: Writer) -> int:
    """Where the next message record will start in the current chunk (its uncompressed bytes)."""
    return getattr(writer, _CHUNK_BUILDER).count


def add_block(
    writer: Writer, records: bytes, indexes: Mapping[int, np.ndarray], span: tuple[int, int] | None = None
) -> None:
    """Add the message records ``records`` (whole records, back to back; any buffer) to the writer's open chunk.

    ``indexes``: channel id → ``(n, 2)`` array of (log time, offset of the record in the chunk,
    i.e. :func:`chunk_offset` before the call + offset in ``records``), in the order the
    messages would have been given to ``add_message``, channels in order of first message.
    A channel that already has messages in the chunk cannot be in a block (its message index
    is the block's): several blocks per chunk are fine when their channels differ.  ``span``:
    the earliest and latest log time of the block when the caller knows them (else they are
    found in ``indexes``).
    """
    builder = getattr(writer, _CHUNK_BUILDER)
    stats = getattr(writer, _STATISTICS)
    indexes = {cid: ix for cid, ix in indexes.items() if len(ix)}
    if not indexes:
        return
    again = [cid for cid in indexes if cid in builder.message_indices]
    if again:
        raise RuntimeError(f"add_block: channels {again} have messages in this chunk already (flush the writer first)")
    n = sum(len(ix) for ix in indexes.values())
    if span is None:
        span = (
            min(int(ix[:, 0].min()) for ix in indexes.values()),
            max(int(ix[:, 0].max()) for ix in indexes.values()),
        )
    first, last = (int(t) for t in span)
    for cid, ix in indexes.items():
        builder.message_indices[cid] = ArrayMessageIndex(channel_id=cid, records=ix)
        stats.channel_message_counts[cid] += len(ix)
    builder.message_start_time = first if builder.num_messages == 0 else min(builder.message_start_time, first)
    builder.message_end_time = max(builder.message_end_time, last)
    builder.num_messages += n
    builder.record_writer.write(records)
    stats.message_start_time = first if stats.message_count == 0 else min(stats.message_start_time, first)
    stats.message_end_time = max(stats.message_end_time, last)
    stats.message_count += n


#: a Message record up to its data: opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")


def message_records(
    messages: list[tuple[int, int, bytes, int, int]], offset: int
) -> tuple[bytes, dict[int, np.ndarray]]:
    """The Message records of ``messages`` (``add_message`` arguments: channel id, log time, data,
    publish time, sequence) back to back, and their :func:`add_block` indexes, the first record at
    ``offset`` in the chunk."""
    head = _MESSAGE_HEAD.pack
    pieces: list[bytes] = []
    entries: dict[int, list[int]] = {}
    for channel_id, log_time, data, publish_time, sequence in messages:
        length = MESSAGE_PAYLOAD - RECORD_HEAD + len(data)
        pieces += (head(Opcode.MESSAGE, length, channel_id, sequence, log_time, publish_time), data)
        entries.setdefault(channel_id, []).extend((log_time, offset))
        offset += MESSAGE_PAYLOAD + len(data)
    indexes = {cid: np.array(flat, dtype="<u8").reshape(-1, 2) for cid, flat in entries.items()}
    return b"".join(pieces), indexes


def add_messages(writer: Writer, messages: list[tuple[int, int, bytes, int, int]]) -> None:
    """``writer.add_message(*m)`` for each ``m`` of ``messages`` as one :func:`add_block` (channels
    without messages in the chunk yet)."""
    add_block(writer, *message_records(messages, chunk_offset(writer)))


def read_chunk(f: BinaryIO, ci: ChunkIndex) -> tuple[bytes, dict[int, tuple[np.ndarray, np.ndarray]]]:
    """The uncompressed bytes of the chunk ``ci`` points at, and ``channel → (log times, record offsets)``.

    The chunk record is read and decompressed by the library; its message indexes are parsed here.
    """
    f.seek(ci.chunk_start_offset)
    stream = ReadDataStream(f)
    if stream.read1() != Opcode.CHUNK:
        raise McapFormatError(f"chunk index points at offset {ci.chunk_start_offset}, which is not a chunk record")
    stream.read8()  # record length
    data_stream, size = get_chunk_data_stream(Chunk.read(stream))
    data = data_stream.read(size)
    base = ci.chunk_start_offset + ci.chunk_length
    f.seek(base, io.SEEK_SET)
    blob = f.read(ci.message_index_length)
    indexes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for off in ci.message_index_offsets.values():
        p = off - base
        if not 0 <= p < len(blob) or blob[p] != Opcode.MESSAGE_INDEX:
            raise McapFormatError(f"message index offset {off} does not point at a message index record")
        channel_id, nbytes = struct.unpack_from("<HI", blob, p + RECORD_HEAD)
        pairs = np.frombuffer(blob, dtype="<u8", count=nbytes // 8, offset=p + RECORD_HEAD + 6).reshape(-1, 2)
        indexes[channel_id] = (pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64))
    return data, indexes
