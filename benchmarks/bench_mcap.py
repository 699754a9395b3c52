"""Benchmark: writing and reading one simulated day of recording (MCAP), edtsim's paths against the library's.

The stream is synthetic but has the shape of a real day: the 106 outputs of the five
components plus ``/clock`` (107 channels, their real message types and frames), 8 641 steps
at dt = 10 s, 924 587 messages.  It is written through :class:`edtsim.recorder.McapRecorder`
exactly as the orchestrator drives it, and read back.  Times are CPU seconds of this process
(single-threaded work, so the wall time of an idle machine; the machine these figures come
from is shared, the wall clock was not usable), the edtsim paths best of ``--repeat``.  The
message-by-message library paths run on ``--library-days`` and are scaled to the day (their
cost per message is constant).

    .venv/bin/python benchmarks/bench_mcap.py [--days 1] [--library-days 0.2] [--repeat 3]

Figures (2 cores, load 4, one simulated day; µs per message in brackets)::

    write  hand-written writer + NumPy chunk builder (before)     0.37 s  (0.40)
           mcap Writer + NumPy block (mcap_fast.add_block)        0.45 s  (0.49)   (before the records kernel)
           mcap Writer + records kernel + compiled scene          0.27 s  (0.29)   ← edtsim now (load 1.2)
           mcap Writer.add_message + edtwire.cdr payloads         4.3–5.5 s (4.6–6.0)
           mcap_ros2 Writer (its own CDR encoder)                 6.3 s   (6.8)
    read   hand-written chunk reader + NumPy series (before)      0.21 s  (0.23)
           mcap summary/chunks + NumPy series (Recording.series)  0.25 s  (0.27)   ← edtsim now
           mcap iter_messages + edtwire.cdr.decode                14.9 s  (16.1)
           mcap iter_decoded_messages + mcap_ros2 decoder         18.7 s  (20.3)
    piece  message indexes, mcap MessageIndex.read                0.51 s
           message indexes, NumPy (mcap_fast.read_chunk)          0.06 s  (chunk read included)
    iterate Recording.messages(), hand-written (before)           0.28 s
           Recording.messages(), mcap chunks + NumPy slicing      0.30 s   ← edtsim now
           mcap iter_messages(log_time_order=True)                14.0 s

So the library writes the file and reads its structure, and the two per-message pieces stay
vectorised (:mod:`edtsim.mcap_fast`): handing every message to ``Writer.add_message`` would
cost a day 4–5 s more (a day's whole run takes well under 10 s), iterating the messages
through the library 14–19 s instead of 0.25 s.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

from components.contract import NS_PER_S

S = NS_PER_S
#: CPU s per simulated day of the hand-written writer and reader (edtsim 427d611), same stream, best of 15
BEFORE_WRITE_S = 0.37
BEFORE_READ_S = 0.21
BEFORE_MESSAGES_S = 0.28


def synthetic_stream(n_steps: int, dt_s: float = 10.0):
    """RunMeta and the per-step output dicts of the five real components (deterministic values)."""
    from components.registry import component_classes
    from edtsim.runtypes import RunMeta
    from edtwire.topics import TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, topic_map

    classes = component_classes()
    specs = topic_map(classes)
    dt_ns = int(dt_s * S)
    meta = RunMeta(
        t0_ns=0,
        dt_ns=dt_ns,
        n_steps=n_steps,
        master="gauss-seidel",
        order=tuple(classes),
        classes=classes,
        connections=(),
        output_keys=tuple(s.key for s in specs),
    )
    steps = []
    for k in range(n_steps + 1):
        values = {}
        for i, s in enumerate(specs):
            x = math.sin(0.001 * k + i)
            if s.msg_type == TYPE_FLOAT64:
                values[s.key] = x * 10.0**i
            elif s.msg_type == TYPE_INT32:
                values[s.key] = k % 7 - 3
            elif s.msg_type == TYPE_BOOL:
                values[s.key] = x > 0
            else:
                values[s.key] = (x, 2.0 * x, -x)
        phase = 2.0 * math.pi * k * dt_s / 5400.0  # a circular orbit: the scene channels (edtsim.scene) are drawn
        values["orbit.r_eci"] = (6.7e6 * math.cos(phase), 6.7e6 * math.sin(phase), 1.0e5 * math.sin(phase))
        values["orbit.v_eci"] = (-7.7e3 * math.sin(phase), 7.7e3 * math.cos(phase), 1.0e2 * math.cos(phase))
        values["orbit.orbital_period"] = 5400.0
        steps.append((k, k * dt_ns, values))
    return meta, steps


def write_recorder(path: Path, meta, steps, vectorised: bool = True) -> float:
    """edtsim's McapRecorder driven like the orchestrator drives it; wall seconds."""
    from edtsim.recorder import McapRecorder
    from edtsim.runtypes import RunStatus

    rec = McapRecorder(path, vectorised=vectorised)
    t0 = time.process_time()
    rec.on_start(meta)
    for k, t_ns, values in steps:
        rec.on_step(k, t_ns, values)
    rec.on_end(RunStatus("completed", len(steps) - 1, steps[-1][1], 0.0))
    return time.process_time() - t0


def write_mcap_ros2(path: Path, meta, steps) -> float:
    """The library alone: mcap_ros2's Writer encodes message dicts (serialize_dynamic) and writes them."""
    from mcap_ros2.writer import Writer

    from edtwire.msgdefs import full_definition
    from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, TYPE_VECTOR3_STAMPED, topic_map

    specs = topic_map(meta.classes)
    t0 = time.process_time()
    with open(path, "wb") as f:
        writer = Writer(f)
        schemas = {}
        for msg_type in [CLOCK_TYPE] + [s.msg_type for s in specs]:
            if msg_type not in schemas:
                schemas[msg_type] = writer.register_msgdef(msg_type, full_definition(msg_type))
        clock = schemas[CLOCK_TYPE]
        plan = [
            (s.topic, schemas[s.msg_type], s.key, s.signal.frame if s.msg_type == TYPE_VECTOR3_STAMPED else None)
            for s in specs
        ]
        for k, t_ns, values in steps:
            stamp = {"sec": t_ns // S, "nanosec": t_ns % S}
            writer.write_message(CLOCK_TOPIC, clock, {"clock": stamp}, t_ns, t_ns, k)
            for topic, schema, key, frame in plan:
                v = values[key]
                if frame is None:
                    msg = {"data": v}
                else:
                    msg = {"header": {"stamp": stamp, "frame_id": frame}, "vector": {"x": v[0], "y": v[1], "z": v[2]}}
                writer.write_message(topic, schema, msg, t_ns, t_ns, k)
        writer.finish()
    return time.process_time() - t0


def read_series(path: Path) -> float:
    """edtsim: Recording.series() of every topic."""
    from edtsim.replay import Recording

    t0 = time.process_time()
    Recording(path).series()
    return time.process_time() - t0


def read_library_edtsim_decode(path: Path) -> float:
    """The library's message iteration, each payload decoded by edtwire.cdr.decode, into columns."""
    import numpy as np
    from mcap.reader import make_reader

    from edtsim.replay import FIXED_TYPES
    from edtwire.cdr import decode

    t0 = time.process_time()
    cols: dict[str, tuple[list, list]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if schema.name not in FIXED_TYPES:  # the scene channels (edtsim.scene) are not columns
                continue
            ts, vs = cols.setdefault(channel.topic, ([], []))
            ts.append(message.log_time)
            vs.append(decode(schema.name, message.data))
    {t: (np.asarray(ts), np.asarray(vs)) for t, (ts, vs) in cols.items()}
    return time.process_time() - t0


def read_library_mcap_ros2(path: Path) -> float:
    """The library alone: iter_decoded_messages with mcap_ros2's DecoderFactory (decoded objects per topic)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    t0 = time.process_time()
    decoded: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            decoded.setdefault(channel.topic, []).append((message.log_time, msg))
    return time.process_time() - t0


def read_message_indexes(path: Path, library: bool) -> float:
    """Only the message indexes of every chunk: the library's MessageIndex.read, or edtsim.mcap_fast's NumPy parse."""
    from mcap.data_stream import ReadDataStream
    from mcap.reader import make_reader
    from mcap.records import MessageIndex

    from edtsim import mcap_fast

    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
        t0 = time.process_time()
        for ci in chunks:
            if library:
                for off in ci.message_index_offsets.values():
                    f.seek(off + mcap_fast.RECORD_HEAD)
                    MessageIndex.read(ReadDataStream(f))
            else:
                mcap_fast.read_chunk(f, ci)
        return time.process_time() - t0


def iterate_messages(path: Path, library: bool) -> float:
    """Every raw message in log-time order: Recording.messages() or the library's iter_messages."""
    from mcap.reader import make_reader

    from edtsim.replay import Recording

    t0 = time.process_time()
    if library:
        with open(path, "rb") as f:
            for _ in make_reader(f).iter_messages(log_time_order=True):
                pass
    else:
        for _ in Recording(path).messages():
            pass
    return time.process_time() - t0


def best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=1.0, help="stream of the edtsim paths (default 1)")
    parser.add_argument(
        "--library-days", type=float, default=0.2, help="stream of the message-by-message library paths (default 0.2)"
    )
    parser.add_argument("--repeat", type=int, default=3, help="edtsim paths: best of N (default 3)")
    args = parser.parse_args(argv)
    day_steps = 86400 / 10.0
    n_steps = int(round(args.days * day_steps))
    lib_steps = int(round(args.library_days * day_steps))
    meta, steps = synthetic_stream(max(n_steps, lib_steps))
    full, part = steps[: n_steps + 1], steps[: lib_steps + 1]
    per_step = 1 + len(meta.output_keys)
    n_msgs = len(full) * per_step
    scale = len(full) / len(part)  # the library paths cost the same per message: scaled to --days
    print(
        f"MCAP benchmark: {args.days:g} simulated day(s) at dt = 10 s, {n_msgs:,} messages on {per_step} channels; "
        f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    )
    print(f"(message-by-message library paths measured on {args.library_days:g} day and scaled ×{scale:.2f})\n")
    rows: list[tuple[str, str, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ours, lib = tmp / "ours" / "run.mcap", tmp / "lib" / "run.mcap"
        rows.append(
            ("write", "hand-written writer + NumPy chunk builder (before, docstring)", BEFORE_WRITE_S * args.days)
        )
        rows.append(
            (
                "write",
                "mcap Writer + NumPy block (edtsim.mcap_fast.add_block)",
                best(lambda: write_recorder(ours, meta, full), args.repeat),
            )
        )
        rows.append(
            (
                "write",
                "mcap Writer.add_message + edtwire.cdr payloads",
                write_recorder(lib, meta, part, vectorised=False) * scale,
            )
        )
        rows.append(
            ("write", "mcap_ros2 Writer (its own CDR encoder)", write_mcap_ros2(tmp / "ros2.mcap", meta, part) * scale)
        )
        write_recorder(lib, meta, part)  # the file the library readers read below (same bytes either path)
        rows.append(("read", "hand-written chunk reader + NumPy series (before, docstring)", BEFORE_READ_S * args.days))
        rows.append(
            (
                "read",
                "mcap summary/chunks + NumPy series (Recording.series)",
                best(lambda: read_series(ours), args.repeat),
            )
        )
        rows.append(("read", "mcap iter_messages + edtwire.cdr.decode", read_library_edtsim_decode(lib) * scale))
        rows.append(("read", "mcap iter_decoded_messages + mcap_ros2 decoder", read_library_mcap_ros2(lib) * scale))
        rows.append(("piece", "message indexes: mcap MessageIndex.read", read_message_indexes(ours, library=True)))
        rows.append(
            (
                "piece",
                "message indexes: NumPy (+ chunk read) in mcap_fast",
                best(lambda: read_message_indexes(ours, library=False), args.repeat),
            )
        )
        rows.append(("iterate", "hand-written Recording.messages() (before, docstring)", BEFORE_MESSAGES_S * args.days))
        rows.append(
            (
                "iterate",
                "Recording.messages() (mcap chunks, NumPy slicing)",
                best(lambda: iterate_messages(ours, library=False), args.repeat),
            )
        )
        rows.append(("iterate", "mcap iter_messages(log_time_order=True)", iterate_messages(lib, library=True) * scale))
    print(f"  {'':8}{'path':<66}{'CPU s':>8}{'µs/msg':>8}")
    for kind, name, secs in rows:
        print(f"  {kind:<8}{name:<66}{secs:8.2f}{secs / n_msgs * 1e6:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
