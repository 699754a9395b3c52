"""Is a recording intact?  :func:`check` walks an MCAP file record by record; :func:`recover` rewrites
the usable part of a damaged one into a valid file with its summary and indexes.

A run killed with SIGKILL (or a full disk) leaves a file without its summary section and
usually with half a record at the end; a copied or stored file may have a flipped byte.  The
``mcap`` library reports such files with an exception (``InvalidMagic``, ``EndOfFile``, a
``ZstdError`` out of the decompressor, ``CRCValidationError``) or, for a streaming read, not
at all.  :func:`check` gives every problem with its byte offset and what is still usable:

* the magic at both ends; every top-level record fits in the file (else **truncated at** the
  offset of the first incomplete record);
* every chunk decompresses (the library's :func:`mcap.stream_reader.get_chunk_data_stream`)
  and matches its CRC, and every entry of its message indexes points at a message record of
  that channel and log time inside it (else **corrupt chunk at offset** …);
* the data section CRC (``DataEnd``), the summary CRC (``Footer``), and the summary itself as
  the library reads it (``make_reader(...).get_summary()``).

The walk costs one read of the file and one decompression of each chunk (about 0.1 s per
simulated day).  **Usable** are the records before the first break in the record framing,
less every corrupt chunk (and its message indexes): for a killed writer, every complete chunk.

:func:`recover` copies the usable records byte for byte (header, chunks, message indexes,
metadata, attachments) and writes a new data end, summary (schemas, channels, statistics,
chunk, attachment and metadata indexes, summary offsets) and footer with the ``mcap`` library's
record classes, exactly as :class:`mcap.writer.Writer` lays them out, so ``make_reader``,
rosbags and edtsim's fast paths read the result.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import CRCValidationError, get_chunk_data_stream

MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
#: a message record up to its data: head, channel id (u16), sequence (u32), log and publish time (u64)
_MESSAGE_HEAD = 9 + 2 + 4 + 8 + 8
_KNOWN = {int(op) for op in Opcode}
#: records of the data section that a recovered file keeps (the summary is rebuilt)
_DATA_RECORDS = {Opcode.HEADER, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.CHUNK, Opcode.MESSAGE_INDEX}
_DATA_RECORDS |= {Opcode.ATTACHMENT, Opcode.METADATA, Opcode.MESSAGE}


@dataclass(frozen=True)
class Damage:
    """One problem: what, where (byte offset), why."""

    kind: str  # "not an MCAP file" | "truncated" | "corrupt chunk" | "corrupt record" | "corrupt summary"
    offset: int
    detail: str

    def __str__(self) -> str:
        where = "at" if self.kind == "truncated" else "at offset"
        return f"{self.kind} {where} {self.offset}: {self.detail}"


@dataclass
class _ChunkInfo:
    offset: int
    length: int
    chunk: Chunk
    message_indexes: dict[int, tuple[int, int, int]] = field(default_factory=dict)  # cid → (offset, length, count)
    schemas: list[Schema] = field(default_factory=list)
    channels: list[Channel] = field(default_factory=list)


@dataclass
class Integrity:
    """What :func:`check` found."""

    path: Path
    size: int
    problems: list[Damage]
    finalised: bool  # data end, summary and footer present and valid
    usable_chunks: int = 0
    corrupt_chunks: int = 0
    usable_messages: int = 0
    usable_time_ns: tuple[int, int] | None = None  # first and last log time of the usable messages
    #: (offset, length, opcode) of every usable top-level record, in file order (the header first)
    _records: list[tuple[int, int, int]] = field(default_factory=list, repr=False)
    _chunks: dict[int, _ChunkInfo] = field(default_factory=dict, repr=False)
    #: every schema and channel found (in chunks that decompress, top-level records, a readable summary)
    _schemas: dict[int, Schema] = field(default_factory=dict, repr=False)
    _channels: dict[int, Channel] = field(default_factory=dict, repr=False)

    @property
    def ok(self) -> bool:
        return not self.problems

    def usable(self, offset_ns: int = 0) -> str:
        """What can still be used, in words (times as simulation time: log time − ``offset_ns``)."""
        if self.usable_time_ns is None:
            return "no complete message"
        lo, hi = ((t - offset_ns) / 1e9 for t in self.usable_time_ns)
        return f"{self.usable_chunks} intact chunks, {self.usable_messages} messages, t = {lo:g} … {hi:g} s"

    def describe(self, offset_ns: int = 0) -> str:
        """One paragraph: every problem and what is usable."""
        if self.ok:
            return f"{self.path}: intact"
        lines = [f"{self.path}: damaged recording ({self.size} bytes):"]
        lines += [f"  - {p}" for p in self.problems]
        lines.append(f"  usable: {self.usable(offset_ns)}")
        return "\n".join(lines)


def _read(cls, body: bytes):
    return cls.read(ReadDataStream(io.BytesIO(body)))


def check(path: str | Path, *, deep: bool = False) -> Integrity:
    """Walk the file; see the module docstring.

    A finalised file whose record framing, data-section CRC (it covers every chunk byte) and
    summary check out is intact without decompressing its chunks (the common case: about
    0.05 s per simulated day); any other file, or ``deep``, gets the chunk-by-chunk walk that
    locates the damage and what is usable.
    """
    path = Path(path)
    data = path.read_bytes()
    if not deep:
        quick = _quick(path, data)
        if quick is not None:
            return quick
    size = len(data)
    info = Integrity(path=path, size=size, problems=[], finalised=False)
    if data[: len(MAGIC)] != MAGIC:
        info.problems.append(Damage("not an MCAP file", 0, f"the file does not start with the MCAP magic {MAGIC!r}"))
        return info
    pos = len(MAGIC)
    current: _ChunkInfo | None = None  # the last usable chunk (message indexes follow it)
    inner = b""  # its decompressed data
    data_end = None
    while pos < size:
        if pos + _HEAD.size > size:
            info.problems.append(Damage("truncated", pos, f"{size - pos} bytes of a record head at the end"))
            break
        op, length = _HEAD.unpack_from(data, pos)
        end = pos + _HEAD.size + length
        if op not in _KNOWN:
            info.problems.append(Damage("corrupt record", pos, f"unknown record opcode 0x{op:02x}"))
            break
        if end > size:
            name = Opcode(op).name
            info.problems.append(
                Damage("truncated", pos, f"a {name} record of {length} bytes runs past the end of the file")
            )
            break
        body = data[pos + _HEAD.size : end]
        if op == Opcode.DATA_END:
            data_end = (pos, _read(DataEnd, body))
            pos = end
            break
        if op == Opcode.CHUNK:
            current = None
            problem = _check_chunk(body, pos)
            if isinstance(problem, Damage):
                info.problems.append(problem)
                info.corrupt_chunks += 1
            else:
                current = _ChunkInfo(pos, end - pos, problem[0], schemas=problem[1], channels=problem[2])
                inner = problem[3]
                info._schemas.update((x.id, x) for x in problem[1])
                info._channels.update((x.id, x) for x in problem[2])
                info._chunks[pos] = current
                info._records.append((pos, end - pos, op))
        elif op == Opcode.MESSAGE_INDEX:
            if current is not None:  # the indexes of a corrupt chunk are dropped with it
                bad = _check_message_index(body, inner)
                if bad:
                    info.problems.append(Damage("corrupt chunk", current.offset, f"its message index at {pos}: {bad}"))
                    info.corrupt_chunks += 1
                    del info._chunks[current.offset]
                    info._records = [r for r in info._records if r[0] < current.offset]
                    current = None
                else:
                    channel_id, nbytes = struct.unpack_from("<HI", body, 0)
                    current.message_indexes[channel_id] = (pos, end - pos, nbytes // 16)
                    info._records.append((pos, end - pos, op))
        elif op in _DATA_RECORDS:
            current = None if op != Opcode.HEADER else current
            info._records.append((pos, end - pos, op))
            if op == Opcode.SCHEMA:
                x = _read(Schema, body)
                info._schemas[x.id] = x
            elif op == Opcode.CHANNEL:
                x = _read(Channel, body)
                info._channels[x.id] = x
        pos = end
    if not info.problems and data_end is None:
        info.problems.append(Damage("truncated", pos, "no data end record: the writer did not finish the file"))
    if data_end is not None and not info.problems:
        _check_summary(data, data_end, pos, info)
    elif info.problems:
        _summary_records(data, info)
    for ch in info._chunks.values():
        n = sum(c for _, _, c in ch.message_indexes.values())
        if n:
            info.usable_chunks += 1
            info.usable_messages += n
            lo, hi = ch.chunk.message_start_time, ch.chunk.message_end_time
            old = info.usable_time_ns
            info.usable_time_ns = (lo, hi) if old is None else (min(old[0], lo), max(old[1], hi))
    return info


def _quick(path: Path, data: bytes) -> Integrity | None:
    """Integrity of an intact finalised file from its record heads and CRCs, or None (walk it deeply)."""
    size = len(data)
    if data[: len(MAGIC)] != MAGIC:
        return None
    info = Integrity(path=path, size=size, problems=[], finalised=False)
    pos = len(MAGIC)
    times: list[tuple[int, int]] = []
    chunk_messages = 0
    head, known = _HEAD.unpack_from, _KNOWN
    while pos + _HEAD.size <= size:
        op, length = head(data, pos)
        end = pos + _HEAD.size + length
        if op not in known or end > size:
            return None
        if op == Opcode.CHUNK:
            if chunk_messages:
                info.usable_chunks += 1
            chunk_messages = 0
            times.append(struct.unpack_from("<QQ", data, pos + _HEAD.size))
        elif op == Opcode.MESSAGE_INDEX:
            n = (length - 6) // 16
            chunk_messages += n
            info.usable_messages += n
        elif op == Opcode.DATA_END:
            record = _read(DataEnd, data[pos + _HEAD.size : end])
            if not record.data_section_crc:
                return None  # no CRC to vouch for the chunks: decompress them
            info.usable_chunks += 1 if chunk_messages else 0
            _check_summary(data, (pos, record), end, info)
            if info.problems or not info.finalised:
                return None
            if times and info.usable_messages:
                info.usable_time_ns = (min(t[0] for t in times), max(t[1] for t in times))
            return info
        pos = end
    return None


def _check_message_index(body: bytes, inner: bytes) -> str:
    """'' if every (log time, offset) of the message index points at a message of that log time in ``inner``."""
    if len(body) < 6:
        return "shorter than its head"
    channel_id, nbytes = struct.unpack_from("<HI", body, 0)
    if nbytes % 16 or 6 + nbytes != len(body):
        return f"{nbytes} bytes of entries in a record of {len(body)}"
    pairs = np.frombuffer(body, dtype="<u8", count=nbytes // 8, offset=6).reshape(-1, 2)
    offs = pairs[:, 1].astype(np.int64)
    if len(offs) and (offs.min() < 0 or offs.max() + _MESSAGE_HEAD > len(inner)):
        return "an offset beyond the chunk"
    buf = np.frombuffer(inner, dtype=np.uint8)
    if np.any(buf[offs] != Opcode.MESSAGE):
        return "an offset that is not a message record"
    fields = np.lib.stride_tricks.sliding_window_view(buf, 8)
    channels = buf[offs + 9].astype(np.int64) | (buf[offs + 10].astype(np.int64) << 8)
    times = fields[offs + 15].copy().view("<u8").ravel()
    if np.any(channels != channel_id) or np.any(times != pairs[:, 0]):
        return "an entry whose channel or log time differs from its message"
    return ""


def _check_chunk(body: bytes, pos: int) -> Damage | tuple[Chunk, list[Schema], list[Channel], bytes]:
    """The chunk record at ``pos``: decompressed, CRC checked, inner records framed; or the damage."""
    try:
        chunk = _read(Chunk, body)
    except Exception:  # noqa: BLE001 — a record head that does not parse
        return Damage("corrupt chunk", pos, "its record head does not parse")
    try:
        stream, n = get_chunk_data_stream(chunk, validate_crc=True)
        inner = stream.read(n)
    except CRCValidationError as exc:
        return Damage("corrupt chunk", pos, f"its CRC does not match its data ({exc.expected:08x} ≠ {exc.actual:08x})")
    except Exception as exc:  # noqa: BLE001 — any decompressor error (zstandard.ZstdError, lz4's RuntimeError, EOF)
        reason = str(exc).replace("decompression error: ", "") or type(exc).__name__
        return Damage(
            "corrupt chunk", pos, f"its {chunk.compression or 'uncompressed'} data does not decode ({reason})"
        )
    if len(inner) != chunk.uncompressed_size:
        return Damage("corrupt chunk", pos, f"{len(inner)} bytes decompressed, {chunk.uncompressed_size} declared")
    schemas, channels = [], []
    p = 0
    while p < len(inner):
        if p + _HEAD.size > len(inner):
            return Damage("corrupt chunk", pos, f"half a record head at byte {p} of its data")
        op, length = _HEAD.unpack_from(inner, p)
        end = p + _HEAD.size + length
        if op not in _KNOWN or end > len(inner):
            return Damage("corrupt chunk", pos, f"a record at byte {p} of its data does not fit")
        if op == Opcode.SCHEMA:
            schemas.append(_read(Schema, inner[p + _HEAD.size : end]))
        elif op == Opcode.CHANNEL:
            channels.append(_read(Channel, inner[p + _HEAD.size : end]))
        elif op == Opcode.MESSAGE:
            break  # the messages are checked through the CRC and the message indexes (vectorised)
        p = end
    return chunk, schemas, channels, inner


def _check_summary(data: bytes, data_end: tuple[int, DataEnd], summary_start: int, info: Integrity) -> None:
    pos, record = data_end
    size = len(data)
    if record.data_section_crc and zlib.crc32(data[:pos]) != record.data_section_crc:
        info.problems.append(Damage("corrupt record", pos, "the data section CRC does not match its bytes"))
        return
    footer_at = size - len(MAGIC) - _HEAD.size - 20
    if data[-len(MAGIC) :] != MAGIC or footer_at < summary_start or data[footer_at] != Opcode.FOOTER:
        info.problems.append(Damage("truncated", summary_start, "no footer and end magic after the data section"))
        return
    footer = _read(Footer, data[footer_at + _HEAD.size : size - len(MAGIC)])
    if footer.summary_crc and zlib.crc32(data[summary_start : size - len(MAGIC) - 4]) != footer.summary_crc:
        info.problems.append(Damage("corrupt summary", summary_start, "the summary CRC does not match its bytes"))
        return
    try:
        summary = make_reader(io.BytesIO(data)).get_summary()
    except Exception as exc:  # noqa: BLE001 — whatever the library raises on a summary it cannot read
        info.problems.append(Damage("corrupt summary", summary_start, f"{type(exc).__name__}: {exc}"))
        return
    if summary is None:
        info.problems.append(Damage("truncated", summary_start, "no summary section"))
        return
    info.finalised = True


def _summary_records(data: bytes, info: Integrity) -> None:
    """Schemas and channels of a damaged file's summary, if it still reads (a flipped byte in the data)."""
    try:
        summary = make_reader(io.BytesIO(data)).get_summary()
    except Exception:  # noqa: BLE001, S110 — no usable summary: the records found in the data section only
        return
    if summary is not None:
        for k, v in summary.schemas.items():
            info._schemas.setdefault(k, v)
        for k, v in summary.channels.items():
            info._channels.setdefault(k, v)


def recover(path: str | Path, out: str | Path, integrity: Integrity | None = None) -> Integrity:
    """Write the usable records of ``path`` into ``out`` as a valid, indexed MCAP; returns ``check(path)``."""
    info = integrity if integrity is not None else check(path, deep=True)
    if not info._records or info._records[0][2] != Opcode.HEADER:
        raise ValueError(f"{path}: nothing to recover ({info.problems[0] if info.problems else 'no header'})")
    data = Path(path).read_bytes()
    buf = bytearray(MAGIC)
    schemas = dict(sorted(info._schemas.items()))
    channels = dict(sorted(info._channels.items()))
    chunk_indexes: list[ChunkIndex] = []
    metadata_indexes: list[MetadataIndex] = []
    attachment_indexes: list[AttachmentIndex] = []
    stats = Statistics(0, 0, {}, 0, 0, 0, 0, 0, 0)
    for offset, length, op in info._records:
        here = len(buf)
        buf += data[offset : offset + length]
        body = data[offset + _HEAD.size : offset + length]
        if op == Opcode.HEADER:  # every schema and channel at the start (a dropped chunk may have held them)
            builder = RecordBuilder()
            for r in [*schemas.values(), *channels.values()]:
                r.write(builder)
            buf += builder.end()
        elif op == Opcode.CHUNK:
            ch = info._chunks[offset]
            index_lengths = sum(n for _, n, _ in ch.message_indexes.values())
            chunk_indexes.append(
                ChunkIndex(
                    chunk_length=length,
                    chunk_start_offset=here,
                    compression=ch.chunk.compression,
                    compressed_size=len(ch.chunk.data),
                    message_end_time=ch.chunk.message_end_time,
                    message_index_length=index_lengths,
                    message_index_offsets={},
                    message_start_time=ch.chunk.message_start_time,
                    uncompressed_size=ch.chunk.uncompressed_size,
                )
            )
            count = sum(c for _, _, c in ch.message_indexes.values())
            if count:
                start = ch.chunk.message_start_time
                stats.message_start_time = start if stats.message_count == 0 else min(stats.message_start_time, start)
                stats.message_end_time = max(stats.message_end_time, ch.chunk.message_end_time)
            stats.message_count += count
            for cid, (_, _, c) in ch.message_indexes.items():
                stats.channel_message_counts[cid] = stats.channel_message_counts.get(cid, 0) + c
            stats.chunk_count += 1
        elif op == Opcode.MESSAGE_INDEX:
            channel_id = struct.unpack_from("<H", body, 0)[0]
            chunk_indexes[-1].message_index_offsets[channel_id] = here
        elif op == Opcode.METADATA:
            m = _read(Metadata, body)
            metadata_indexes.append(MetadataIndex(offset=here, length=length, name=m.name))
            stats.metadata_count += 1
        elif op == Opcode.ATTACHMENT:
            a = _read(Attachment, body)
            attachment_indexes.append(
                AttachmentIndex(
                    offset=here,
                    length=length,
                    log_time=a.log_time,
                    create_time=a.create_time,
                    data_size=len(a.data),
                    name=a.name,
                    media_type=a.media_type,
                )
            )
            stats.attachment_count += 1
    stats.schema_count, stats.channel_count = len(schemas), len(channels)
    builder = RecordBuilder()
    DataEnd(zlib.crc32(buf)).write(builder)
    buf += builder.end()
    summary_start = len(buf)
    offsets = []
    groups = [
        (Opcode.SCHEMA, list(schemas.values())),
        (Opcode.CHANNEL, list(channels.values())),
        (Opcode.STATISTICS, [stats]),
        (Opcode.CHUNK_INDEX, chunk_indexes),
        (Opcode.ATTACHMENT_INDEX, attachment_indexes),
        (Opcode.METADATA_INDEX, metadata_indexes),
    ]
    for opcode, records in groups:
        start = builder.count
        for r in records:
            r.write(builder)
        offsets.append(
            SummaryOffset(group_opcode=opcode, group_start=summary_start + start, group_length=builder.count - start)
        )
    summary_offset_start = summary_start + builder.count
    for o in offsets:
        o.write(builder)
    summary = builder.end()
    head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start)
    crc = zlib.crc32(head, zlib.crc32(summary))
    Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(builder)
    buf += summary + builder.end() + MAGIC
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".partial")
    tmp.write_bytes(bytes(buf))
    tmp.replace(out)
    return info
