"""The benchmark suite's own logic (benchmarks/suite.py): no timing is asserted, only that the
figures are read and judged correctly — TEMPEST's output parsed and its failed solves counted,
bad paths refused with a clear message, and every target of issue 12 given a verdict."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_environment  # noqa: E402
import suite  # noqa: E402

FAKE_TEMPEST = """#!/bin/sh
# a stand-in for TEMPEST: -f PARAMS -nopshow -o OUT; reports its data folder and two failed solves
[ "$1" = "-f" ] && [ -f "$2" ] && [ "$3" = "-nopshow" ] && [ "$4" = "-o" ] || exit 3
echo "BAD:  Bounds for convergence inadequate [400.0,-15.0]! @ 106/00:00:10.000" >&2
echo "BAD:  Bounds for convergence inadequate [400.0,-15.0]! @ 106/00:00:20.000" >&2
printf '! TEMPEST_DATA = %s\\n#  MET_(days)  P_load\\n' "$TEMPEST_DATA" > "$5"
printf '  0.0  1.5\\n  0.0001  1.6\\n  0.0002  1.7\\n' >> "$5"
"""


@pytest.fixture
def fake_tempest(tmp_path: Path) -> tuple[Path, Path]:
    binary = tmp_path / "bin" / "x86_64" / "tempest"
    binary.parent.mkdir(parents=True)
    binary.write_text(FAKE_TEMPEST)
    binary.chmod(0o755)
    data = tmp_path / "data"
    data.mkdir()
    (data / "CCIR10.ASC").write_text("coefficients\n")
    return binary, data


def test_tempest_day_counts_rows_and_failed_solves(fake_tempest, tmp_path: Path) -> None:
    binary, data = fake_tempest
    r = suite.tempest_day(binary, data, tmp_path)
    assert r["rows"] == 3
    assert r["failed_solves"] == 2
    assert r["wall_s"] > 0.0 and r["cpu_s"] >= 0.0
    assert f"TEMPEST_DATA = {data}{'/'}" in (tmp_path / "tempest.out").read_text()


def test_tempest_day_refuses_bad_paths(fake_tempest, tmp_path: Path) -> None:
    binary, data = fake_tempest
    with pytest.raises(FileNotFoundError, match="--tempest .*not an executable"):
        suite.tempest_day(tmp_path / "missing", data, tmp_path)
    with pytest.raises(FileNotFoundError, match="--tempest-data .*CCIR10.ASC"):
        suite.tempest_day(binary, tmp_path, tmp_path)


def test_timed_process_reports_a_failure_with_its_output(tmp_path: Path) -> None:
    cmd = [sys.executable, "-c", "import sys; print('the cause'); sys.exit(4)"]
    with pytest.raises(RuntimeError, match=r"exited 4:\nthe cause"):
        suite.timed_process(cmd, {}, tmp_path, tmp_path / "log")


def test_suite_refuses_unknown_sections_and_missing_tempest(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit):
        suite.main(["--skip", "day,nonsense"])
    assert "unknown ['nonsense']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        suite.main(["--tempest", str(tmp_path / "nope")])
    assert "no such file" in capsys.readouterr().err


def _long(cpu: list[float], rss: list[float]) -> dict:
    days = [
        {"day": k + 1, "wall_s": 4.0 * (k + 1), "cpu_s": c, "rss_mb": m, "mcap_mb": 25.0 * (k + 1)}
        for k, (c, m) in enumerate(zip(cpu, rss))
    ]
    return {"days": days, "run_s": days[-1]["wall_s"], "mcap_mb": 25.0 * len(days) + 1.0}


def test_long_figures() -> None:
    f = bench_environment.long_figures(_long([4.0, 7.5, 11.0], [140.0, 150.0, 153.0]))
    assert f["s_per_day"] == [4.0, 4.0, 4.0]
    assert f["cpu_per_day"] == [4.0, 3.5, 3.5]
    assert f["rss_growth"] == pytest.approx(0.02)
    assert f["mcap_mb_per_day"] == [25.0, 25.0, 25.0]


def test_day_trend_tells_a_slowing_run_from_noise() -> None:
    """Noise around a flat line (one slow day) is no slow-down; a rise that ends above the first
    day is, even when the median stays below it."""
    noisy = [0.43, 0.40, 0.37, 0.49, 0.38, 0.51, 0.40, 0.39, 0.45, 0.38, 0.41, 0.37, 0.40]
    t = bench_environment.day_trend(noisy)
    assert t["met"] and t["worst"] == pytest.approx(0.51 / 0.43) and t["median"] < 1.0 and t["end"] < 1.0
    rising = [0.40] + [0.30 + 0.02 * k for k in range(12)]  # 0.30 … 0.52 s: median 0.41, ends at 0.52
    t = bench_environment.day_trend(rising)
    assert t["end"] == pytest.approx(0.52 / 0.40) and t["growth"] == pytest.approx(0.22 / 0.40) and not t["met"]
    slight = [0.40] + [0.30 + 0.002 * k for k in range(12)]  # rises, stays below the first day
    assert bench_environment.day_trend(slight)["met"]
    assert bench_environment.day_trend([0.4, 0.5])["met"] is None  # too few days to judge


def test_targets_give_every_verdict() -> None:
    day = {
        "tempest": {"wall_s": 5.0},
        "cold": {"wall_s": 2.4, "stepping_s": 1.6},
        "cached": {"wall_s": 1.4, "stepping_s": 1.0},
    }
    res = {
        "day": day,
        "fmu": {"days": 1.0, "ratio_run": 1.4},
        "ros2": {"error": "rclpy missing\nmore"},
        "orbits": {
            "equator": {"cpu_s": 4.0, "peak_rss_mb": 150.0},
            "iss": {"cpu_s": 5.0, "peak_rss_mb": 180.0},
            "sso": {"cpu_s": 5.6, "peak_rss_mb": 190.0},
        },
        "long": _long([4.0, 7.5, 12.0], [140.0, 150.0, 160.0]),  # CPU per day 4.0, 3.5, 4.5 s
        "sweep": {"points": 16, "days": 1.0, "speedup_local": 1.85, "same": {"local": True, "processes": False}},
    }
    expected = {
        "day, whole process ≤ 0.5× TEMPEST": "met",
        "day, stepping ≤ 1.5 s": "NOT met",
        "cached re-run ≤ 0.3× TEMPEST": "met",
        "FMU ≤ 1.5× in-process (1 day)": "met",
        "ROS 2 ≥ 2000× real time (its own issue)": "NOT met",
        "day at 51.6° ≤ 1.3× equatorial (CPU)": "met",
        "day at 97.8° ≤ 1.3× equatorial (CPU)": "NOT met",
        "peak RSS ≤ 400 MB (1°, 51.6°, 97.8°)": "met",
        "3 days: CPU per day ≤ first day's": "NOT met",
        "3 days: wall per day ≤ first day's": "met",
        "3 days: RSS growth day 2 → last ≤ 5 %": "NOT met",
        "sweep ≥ 1.8× serial on 2 workers (16×1 d)": "met",
        "sweep: local and dask-process results = serial (16×1 d)": "NOT met",
    }
    verdicts = {t: ok for t, _, ok in suite.targets(res, quick=False)}
    assert {t: verdicts.get(t) for t in expected} == expected


def test_targets_without_tempest_are_not_measured() -> None:
    day = {"cold": {"wall_s": 2.4, "stepping_s": 1.2}, "cached": {"wall_s": 1.4, "stepping_s": 1.0}}
    rows = {t: (m, ok) for t, m, ok in suite.targets({"day": day}, quick=True)}
    assert rows["day, whole process ≤ 0.5× TEMPEST"] == ("not measured", "—")
    assert rows["day, stepping ≤ 1.5 s"] == ("1.20 s", "met")
