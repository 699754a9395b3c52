"""Damaged recordings (issue 15, item 4): truncated or corrupt ``run.mcap`` files are never read silently.

``report``, ``replay`` and ``run --replay`` name the damage ("truncated at …", "corrupt chunk at
offset …") and what is usable, exit 2 with no traceback; ``--allow-partial`` reads the usable
part on purpose; ``edtsim recover`` rewrites it into a valid file (mcap's indexed reader with
CRCs, rosbags).  :func:`corrupted_recordings` is the generator of damaged files that other
malformed-input tests can draw from.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from components.contract import NS_PER_S
from edtsim import mcap_check
from edtsim.cli import main as cli_main
from edtsim.recorder import McapRecorder, summary_metadata
from edtsim.replay import Recording, RecordingDamaged, RecordingError
from edtsim.runner import run_scenario
from edtsim.scenario import find_scenario, load_scenario

S = NS_PER_S


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    """A 2000 s baseline recording in small chunks (several chunks to damage), with its summary record."""
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=2000"])
    path = tmp_path_factory.mktemp("good") / "run.mcap"
    summary = {}
    recorder = McapRecorder(path, chunk_size=40_000, end_metadata=lambda status: summary_metadata(summary))
    summary.update(run_scenario(sc, None, record=False, observers=[recorder]).summary)
    return path


def chunk_offsets(path: Path) -> list[tuple[int, int]]:
    """(start, length) of every chunk record, in file order."""
    with open(path, "rb") as f:
        cis = make_reader(f).get_summary().chunk_indexes
    return sorted((c.chunk_start_offset, c.chunk_length) for c in cis)


def corrupted_recordings(good: Path, out_dir: Path) -> Iterator[tuple[str, Path, str]]:
    """``(case, path, expected phrase)``: damaged copies of the recording ``good``.

    Truncations at the end of the header, inside the first chunk, between chunks, inside the
    summary and one byte short; single flipped bytes inside every chunk's compressed data, in a
    message index, in the summary and the footer; a zeroed tail; a file that is not MCAP.
    """
    data = good.read_bytes()
    chunks = chunk_offsets(good)
    out_dir.mkdir(parents=True, exist_ok=True)

    def put(name: str, content: bytes) -> Path:
        p = out_dir / f"{name}.mcap"
        p.write_bytes(content)
        return p

    first, length = chunks[0]
    yield "cut after the header", put("cut-header", data[:first]), "truncated at"
    yield "cut inside the first chunk", put("cut-chunk0", data[: first + length // 2]), "truncated at"
    second = chunks[len(chunks) // 2]
    yield "cut inside a middle chunk", put("cut-middle", data[: second[0] + 100]), "truncated at"
    yield "one byte short", put("cut-1", data[:-1]), "truncated at"
    yield "cut inside the summary", put("cut-summary", data[: len(data) - 200]), "truncated at"
    yield "a zeroed tail", put("zero-tail", data[: len(data) // 2] + bytes(len(data) - len(data) // 2)), ""
    for i, (start, length) in enumerate(chunks):
        b = bytearray(data)
        b[start + length - 40] ^= 0x5A  # inside the compressed data
        yield f"flipped byte in chunk {i}", put(f"flip-chunk{i}", bytes(b)), f"corrupt chunk at offset {start}"
    b = bytearray(data)
    b[first + length + 30] ^= 0x01  # the first message index after chunk 0
    yield "flipped byte in a message index", put("flip-index", bytes(b)), f"corrupt chunk at offset {first}"
    b = bytearray(data)
    b[len(data) - 300] ^= 0x01
    yield "flipped byte in the summary", put("flip-summary", bytes(b)), "corrupt summary"
    b = bytearray(data)
    b[len(data) - 12] ^= 0x01  # the footer's summary CRC
    yield "flipped byte in the footer", put("flip-footer", bytes(b)), "corrupt summary"
    yield "not an MCAP file", put("text", b"hello, not a recording\n" * 10), "not a readable MCAP file"


def cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli_main(argv)
    return code, err.getvalue()


def test_an_intact_recording_checks_clean(good):
    info = mcap_check.check(good)
    assert info.ok and info.finalised and info.corrupt_chunks == 0
    assert info.usable_chunks == len(chunk_offsets(good)) > 3
    with open(good, "rb") as f:
        assert info.usable_messages == make_reader(f).get_summary().statistics.message_count


def test_every_damaged_file_is_named_by_report_replay_and_run_replay(good, tmp_path):
    cases = list(corrupted_recordings(good, tmp_path / "bad"))
    assert len(cases) >= 12
    for case, path, phrase in cases:
        with pytest.raises(RecordingError) as err:
            Recording(path)
        assert phrase in str(err.value), (case, str(err.value))
        for argv in (
            ["report", str(path), "--out", str(tmp_path / "rep")],
            ["replay", str(path), "--list"],
            ["run", "baseline", "--replay", str(path), "--replace", "environment", "--out", str(tmp_path / "r")],
        ):
            code, stderr = cli(argv)
            assert code == 2, (case, argv, stderr)
            assert "Traceback" not in stderr and "ZstdError" not in stderr, (case, stderr)
            assert phrase in stderr, (case, argv, stderr)
            if "not an MCAP" not in case:
                assert "usable:" in stderr or "nothing in it" in stderr, (case, stderr)
        assert not (tmp_path / "rep" / "index.html").exists(), case  # no report of a damaged file


def test_random_single_byte_flips_are_always_detected(good, tmp_path):
    """Every byte of the file is covered by a check: a flip anywhere is found (or is harmless padding)."""
    data = good.read_bytes()
    rng = np.random.default_rng(15)
    missed = []
    for k in rng.integers(0, len(data), 120):
        b = bytearray(data)
        b[int(k)] ^= 1 << int(rng.integers(0, 8))
        p = tmp_path / "x.mcap"
        p.write_bytes(bytes(b))
        try:
            Recording(p)
        except RecordingDamaged:
            continue
        except RecordingError as exc:
            assert "not a readable MCAP" in str(exc) and k < 8
            continue
        missed.append(int(k))
    assert not missed, f"flips at {missed} were not detected"


def test_allow_partial_reads_the_usable_part(good, tmp_path):
    data = good.read_bytes()
    chunks = chunk_offsets(good)
    start, length = chunks[2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: start + length // 2])  # the writer was killed inside chunk 2
    rec = Recording(cut, allow_partial=True)
    assert rec.partial and rec.integrity.usable_chunks == 2
    full = Recording(good)
    part = rec.series()
    n = len(part["/edt/tether/current"])
    assert 0 < n < len(full.series()["/edt/tether/current"])
    for topic, s in part.items():
        f = full.series([topic])[topic]
        assert np.array_equal(s.t_ns, f.t_ns[:n]) and np.array_equal(s.values, f.values[:n]), topic
    assert rec.scenario().name == "baseline"  # the metadata before the damage is kept
    # the report of the usable part says so, in its banner and its manifest
    code, stderr = cli(["report", str(cut), "--out", str(tmp_path / "rep"), "--allow-partial", "--quiet"])
    assert code == 0 and "warning:" in stderr and "truncated at" in stderr
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "The recording is damaged" in page and "truncated at" in page
    # a flipped byte in the middle: the chunks around it are still used
    b = bytearray(data)
    mid_start, mid_len = chunks[len(chunks) // 2]
    b[mid_start + mid_len - 40] ^= 0x5A
    flipped = tmp_path / "flip.mcap"
    flipped.write_bytes(bytes(b))
    rec = Recording(flipped, allow_partial=True)
    assert rec.integrity.usable_chunks == len(chunks) - 1 and rec.integrity.corrupt_chunks == 1
    assert "corrupt chunk at offset" in rec.damage_note()


def test_recover_writes_a_valid_indexed_file(good, tmp_path):
    data = good.read_bytes()
    chunks = chunk_offsets(good)
    start, length = chunks[-2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: start + 10])
    code, stderr = cli(["recover", str(cut)])
    assert code == 0 and "truncated at" in stderr and "recovered" in stderr, stderr
    fixed = tmp_path / "cut.recovered.mcap"
    info = mcap_check.check(fixed)
    assert info.ok and info.finalised and info.usable_chunks == len(chunks) - 2
    with open(fixed, "rb") as f:  # the library's indexed reader, CRCs checked
        reader = make_reader(f, validate_crcs=True)
        stats = reader.get_summary().statistics
        assert sum(1 for _ in reader.iter_messages()) == stats.message_count == info.usable_messages
        names = [m.name for m in reader.iter_metadata()]
    assert names[:2] == ["edtsim", "scenario"]
    with AnyReader([fixed]) as reader:  # rosbags
        assert sum(1 for _ in reader.messages()) == stats.message_count
    rec = Recording(fixed)
    assert not rec.partial and rec.time_base == "utc" and rec.attachment("scenario.yaml")
    assert np.array_equal(rec.series()["/edt/sim_time"].values, rec.series()["/edt/sim_time"].t_ns / S)
    # an intact file: nothing to do; nothing usable: exit 2
    assert cli(["recover", str(good), "--check"])[0] == 0
    (tmp_path / "empty.mcap").write_bytes(data[:20])
    code, stderr = cli(["recover", str(tmp_path / "empty.mcap")])
    assert code == 2 and "nothing in it can be recovered" in stderr and "Traceback" not in stderr


def test_a_sigkilled_run_is_recovered(tmp_path):
    """SIGKILL while stepping: the file has no summary; every complete chunk is recovered."""
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "edtsim", "run", "baseline", "--days", "1", "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )
    deadline = time.monotonic() + 120
    found: list[Path] = []
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            found = [p for p in tmp_path.rglob("*.mcap*") if p.is_file() and p.stat().st_size > 2_500_000]
            if found:  # at least two chunks on disk: stepping
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()[1]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    (killed,) = found
    with pytest.raises(RecordingDamaged, match="truncated at"):
        Recording(killed)
    fixed = tmp_path / "fixed.mcap"
    code, stderr = cli(["recover", str(killed), "--out", str(fixed)])
    assert code == 0, stderr
    rec = Recording(fixed)
    t = rec.signal("tether.current").t_ns
    assert len(t) > 100 and np.array_equal(t, np.arange(len(t)) * 10 * S)  # every step up to the last chunk
    with AnyReader([fixed]) as reader:
        assert reader.message_count == sum(1 for _ in reader.messages())
