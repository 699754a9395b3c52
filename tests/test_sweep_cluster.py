"""A sweep on a Dask cluster started the way a user spreads one over machines: ``dask scheduler``
and two ``dask worker`` processes (here on 127.0.0.1 only), then ``edtsim sweep --scheduler``.
The results equal the serial run's exactly (edtsim/sweep/execution.py)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed")

from edtsim.cli import main as cli_main  # noqa: E402

pytestmark = pytest.mark.slow

DASK = Path(sys.executable).with_name("dask")
REPO = Path(__file__).resolve().parent.parent


def _start(argv: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(argv, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)


def _stop(procs: list[subprocess.Popen]) -> None:
    """End the processes this test started, by their ids (process groups of their own)."""
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


@pytest.fixture
def cluster(tmp_path):
    assert DASK.is_file() and shutil.which(str(DASK)), f"dask's command line is missing beside {sys.executable}"
    info = tmp_path / "scheduler.json"
    procs = [
        _start(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(info)],
            tmp_path / "scheduler.log",
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not info.is_file() or not info.read_text().strip():
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            assert time.monotonic() < deadline, "the scheduler did not start within 120 s"
            time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            procs.append(
                _start(
                    [str(DASK), "worker", "--scheduler-file", str(info), "--host", "127.0.0.1", "--nthreads", "1",
                     "--nworkers", "1", "--no-dashboard", "--name", f"w{k}"],
                    tmp_path / f"worker{k}.log",
                )
            )  # fmt: skip
        yield address
    finally:
        _stop(procs)


def test_a_sweep_on_separate_dask_processes_equals_the_serial_run(cluster, tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text((REPO / "scenarios" / "baseline.yaml").read_text(), encoding="utf-8")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        yaml.safe_dump(
            {
                "name": "cluster",
                "base": "base.yaml",
                "set": {"duration_days": 0.01},
                "parameters": {"tether.length_km": [10, 15, 20, 25]},
            }
        ),
        encoding="utf-8",
    )
    common = ["sweep", str(sweep), "--quiet", "--force"]
    assert cli_main([*common, "--serial", "--out", str(tmp_path / "serial")]) == 0
    assert cli_main([*common, "--scheduler", cluster, "--out", str(tmp_path / "cluster")]) == 0
    serial = pd.read_csv(tmp_path / "serial" / "results.csv")
    remote = pd.read_csv(tmp_path / "cluster" / "results.csv")
    assert list(remote["status"]) == ["ok"] * 4
    timing = [c for c in serial.columns if "wall_time" in c or "real_time" in c or "timings" in c]  # the machine's
    pd.testing.assert_frame_equal(serial.drop(columns=timing), remote.drop(columns=timing), check_exact=True)
