"""Every scenario of the library gives the results it gave before (tests/digests.py).

A refactoring must not change a single result: each scenario's ``summary.json`` (less the
fields that time the machine) equals the stored digest within 1e-12 relative, the sweeps
expand to the same points, and the baseline's recording decodes — with the library reader
``mcap_ros2``, not edtsim's — to the same messages.  A change meant to alter results
regenerates the file (``python tests/digests.py --write``) and says so in its commit.
"""

from __future__ import annotations

import json

import digests
import pytest

STORED = json.loads(digests.DIGEST_FILE.read_text(encoding="utf-8"))
SCENARIOS = [p.relative_to(digests.SCENARIOS).as_posix() for p in digests.scenario_files()]
SWEEPS = [p.relative_to(digests.SCENARIOS).as_posix() for p in digests.sweep_files()]


def test_the_digest_file_covers_the_whole_library():
    assert sorted(STORED["scenarios"]) == sorted(SCENARIOS)
    assert sorted(STORED["sweeps"]) == sorted(SWEEPS)
    assert len(SCENARIOS) >= 45 and len(SWEEPS) >= 18
    assert all(e.get("exit", 0) == 0 for e in STORED["scenarios"].values())


@pytest.mark.parametrize("rel", SCENARIOS)
def test_scenario_results_are_unchanged(rel):
    path = digests.SCENARIOS / rel
    actual = digests.run_one(path, STORED["days"], mcap=(rel == "baseline.yaml"))
    diffs = digests.differences(STORED["scenarios"][rel], actual, rel)
    assert not diffs, "\n".join(diffs[:40])


@pytest.mark.parametrize("rel", SWEEPS)
def test_sweep_points_are_unchanged(rel):
    diffs = digests.differences(STORED["sweeps"][rel], digests.sweep_points(digests.SCENARIOS / rel), rel)
    assert not diffs, "\n".join(diffs[:40])


def test_the_comparison_sees_a_change():
    stored = STORED["scenarios"]["baseline.yaml"]
    changed = json.loads(json.dumps(stored))
    changed["summary"]["power"]["mean_load_W"] *= 1 + 1e-9
    assert digests.differences(stored, changed)
    assert not digests.differences(stored, json.loads(json.dumps(stored)))
