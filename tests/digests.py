"""Result digests of the whole scenario library: the proof that a refactoring changed nothing.

Every scenario file under ``scenarios/`` (baseline, examples, the thesis library, its fixed-
condition cases and the expansion of every sweep) is run through the ``edtsim`` command line,
in-process, for a short duration (``--days``); the ``summary.json`` of each run, without the
fields that measure the machine (wall time, real-time factor, timings), is stored as canonical
JSON in ``tests/data/digests.json``.  For the baseline, the recording is decoded with the
*library* reader (``mcap`` + ``mcap_ros2``, independent of edtsim's own reader) and every
decoded message folded into one SHA-256 per topic.

``tests/test_digests.py`` recomputes them and compares: numbers within ``REL_TOL`` relative
(1e-12; in practice they are bit-identical), everything else exactly, message digests exactly.

Regenerate after a change that is *meant* to change results (and say which in the commit)::

    .venv/bin/python tests/digests.py --write          # short runs (what the test checks)
    .venv/bin/python tests/digests.py --days 1.006 --out /tmp/full.json   # full-length check by hand
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import math
import struct
import sys
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "scenarios"
DIGEST_FILE = REPO / "tests" / "data" / "digests.json"
DAYS = 0.07  # 6048 s, 605 steps at dt = 10 s: one orbit with its eclipse; design points converge on it
REL_TOL = 1e-12

#: summary fields that measure the machine, not the model
VOLATILE = {
    ("run", "wall_time_s"),
    ("run", "real_time_factor"),
    ("run", "timings_s"),
}


def scenario_files() -> list[Path]:
    """Every runnable scenario file of the library (sweeps are expanded separately)."""
    files = sorted(p for p in SCENARIOS.rglob("*.yaml") if "sweeps" not in p.parts)
    return files


def sweep_files() -> list[Path]:
    return sorted((SCENARIOS / "thesis" / "sweeps").glob("*.yaml"))


def _strip(summary: Mapping[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(summary))
    for section, key in VOLATILE:
        if isinstance(out.get(section), dict):
            out[section].pop(key, None)
    return out


def _cli(argv: list[str]) -> tuple[int, str]:
    from edtsim.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue()


def _decoded_digest(mcap_path: Path) -> dict[str, str]:
    """Topic → SHA-256 of every decoded message (library reader), in log order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    hashes: dict[str, Any] = {}
    counts: dict[str, int] = {}
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            h = hashes.setdefault(channel.topic, hashlib.sha256())
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            h.update(struct.pack("<q", message.log_time))
            h.update(_fold(decoded).encode())
    return {t: f"{counts[t]}:{h.hexdigest()}" for t, h in sorted(hashes.items())}


def _fold(msg: Any) -> str:
    """A canonical text of a decoded ROS message (floats as their exact hex)."""
    if isinstance(msg, float):
        return msg.hex()
    if isinstance(msg, (int, bool, str)) or msg is None:
        return repr(msg)
    if isinstance(msg, (bytes, bytearray)):  # uint8[] fields (the scene markers' empty texture)
        return msg.hex()
    if hasattr(msg, "tolist") and not hasattr(msg, "__slots__"):  # arrays: float64[9] covariance
        return _fold(msg.tolist())
    if isinstance(msg, (list, tuple)):
        return "[" + ",".join(_fold(m) for m in msg) + "]"
    slots = getattr(msg, "__slots__", None) or sorted(vars(msg))
    return "{" + ",".join(f"{s}={_fold(getattr(msg, s))}" for s in slots if not s.startswith("_")) + "}"


def run_one(path: Path, days: float, mcap: bool = False) -> dict[str, Any]:
    from edtsim.fixed_condition import evaluate, is_fixed_condition, load_fixed_condition
    from edtsim.scenario import read_yaml

    if is_fixed_condition(read_yaml(path)):  # a fixed-condition study: no orbit, no run length
        return {"fixed_condition": json.loads(json.dumps(evaluate(load_fixed_condition(path)), default=str))}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        argv = ["run", str(path), "--days", repr(days), "--out", str(out), "--quiet"]
        if not mcap:
            argv.append("--no-record")
        code, err = _cli(argv)
        entry: dict[str, Any] = {"exit": code}
        summary = out / "summary.json"
        if summary.is_file():
            entry["summary"] = _strip(json.loads(summary.read_text(encoding="utf-8")))
        else:
            entry["stderr"] = err.strip().splitlines()[-1:] if err.strip() else []
        if mcap and (out / "run.mcap").is_file():
            entry["messages"] = _decoded_digest(out / "run.mcap")
        return entry


def sweep_points(path: Path) -> Any:
    """The expansion of a sweep file: each point's columns and scenario digest (not run here)."""
    from edtsim.sweep import load_sweep, sweep_items

    try:
        items = sweep_items(load_sweep(path))
    except Exception as exc:  # noqa: BLE001 - the digest records whatever happens
        return {"error": f"{type(exc).__name__}: {exc}"}
    return [
        {
            "columns": json.loads(json.dumps(i.columns, default=str)),
            "scenario": i.scenario.canonical() if i.scenario else None,
            "error": i.error,
        }
        for i in items
    ]


def compute(days: float = DAYS, only: Iterable[str] = ()) -> dict[str, Any]:
    only = set(only)
    result: dict[str, Any] = {"days": days, "scenarios": {}, "sweeps": {}}
    for path in scenario_files():
        rel = path.relative_to(SCENARIOS).as_posix()
        if only and rel not in only:
            continue
        result["scenarios"][rel] = run_one(path, days, mcap=(rel == "baseline.yaml"))
    for path in sweep_files():
        rel = path.relative_to(SCENARIOS).as_posix()
        if only and rel not in only:
            continue
        result["sweeps"][rel] = sweep_points(path)
    return result


def differences(expected: Any, actual: Any, where: str = "", rel_tol: float = REL_TOL) -> list[str]:
    """Every difference between two digest trees (numbers within ``rel_tol``)."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = []
        for k in sorted(set(expected) | set(actual)):
            if k not in actual:
                out.append(f"{where}.{k}: missing (expected {_short(expected[k])})")
            elif k not in expected:
                out.append(f"{where}.{k}: new ({_short(actual[k])})")
            else:
                out.extend(differences(expected[k], actual[k], f"{where}.{k}", rel_tol))
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: length {len(actual)} != {len(expected)}"]
        out = []
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            out.extend(differences(e, a, f"{where}[{i}]", rel_tol))
        return out
    num = (int, float)
    if isinstance(expected, num) and isinstance(actual, num) and not isinstance(expected, bool):
        if isinstance(actual, bool):
            return [f"{where}: {actual!r} != {expected!r}"]
        if math.isclose(expected, actual, rel_tol=rel_tol, abs_tol=0.0) or expected == actual:
            return []
        return [f"{where}: {actual!r} != {expected!r}"]
    return [] if expected == actual else [f"{where}: {_short(actual)} != {_short(expected)}"]


def _short(v: Any) -> str:
    text = json.dumps(v, default=str)
    return text if len(text) < 120 else text[:117] + "..."


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--days", type=float, default=DAYS)
    ap.add_argument("--write", action="store_true", help=f"store the digests in {DIGEST_FILE.relative_to(REPO)}")
    ap.add_argument("--out", type=Path, help="write the digests to this file instead")
    ap.add_argument("--compare", type=Path, help="compare against this digest file and list the differences")
    ap.add_argument("--only", nargs="*", default=(), help="scenario paths relative to scenarios/")
    args = ap.parse_args(argv)
    result = compute(args.days, args.only)
    text = json.dumps(result, indent=1, sort_keys=True) + "\n"
    if args.write:
        DIGEST_FILE.parent.mkdir(parents=True, exist_ok=True)
        DIGEST_FILE.write_text(text, encoding="utf-8")
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    if args.compare:
        diffs = differences(json.loads(args.compare.read_text(encoding="utf-8")), result)
        print("\n".join(diffs) or "identical")
        return 1 if diffs else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
