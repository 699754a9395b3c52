"""A sweep on a Dask cluster started the way a user spreads one over machines: ``dask scheduler``
and two ``dask worker`` processes (here on 127.0.0.1 only), then ``edtsim sweep --scheduler``.
The results equal the serial run's exactly (edtsim/sweep/execution.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed")

from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.sweep.execution import dask_processes  # noqa: E402

pytestmark = pytest.mark.slow

DASK = Path(sys.executable).with_name("dask")
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def cluster(tmp_path):
    with dask_processes(tmp_path, workers=2) as address:
        assert address.startswith("tcp://127.0.0.1:")
        yield address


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
