"""The compiled kernels as a whole (components/kernels, edtsim/kernels): built where CI runs, switched off by
``EDTSIM_KERNELS=0``, and a run gives the same results bit for bit with and without them.

Each kernel's own file (``tests/test_kernel_<name>.py``) compares it with the pure-Python
function it stands behind on many random inputs.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from components import kernels
from edtsim import kernels as app_kernels

REPO = Path(__file__).resolve().parent.parent
IN_CI = bool(os.environ.get("CI"))


def test_every_kernel_is_compiled_where_ci_runs():
    """CI installs with the kernels (setup.py); a kernel missing there is a broken build, not a
    slower run to shrug at."""
    status = app_kernels.all_status()
    assert set(status) == set(kernels.NAMES) | set(app_kernels.NAMES)
    missing = {n: why for n, why in status.items() if not why.startswith("compiled")}
    if missing and not IN_CI:
        pytest.skip(f"kernels not built here: {missing}")
    assert not missing, f"CI must run the compiled kernels: {missing}"


def test_load_refuses_an_unknown_kernel():
    with pytest.raises(ValueError, match=re.escape(f"kernel name: 'fortran' is not one of {', '.join(kernels.NAMES)}")):
        kernels.load("fortran")


def _run(tmp_path: Path, label: str, kernels_on: bool) -> dict:
    out = tmp_path / label
    env = {**os.environ, "EDTSIM_KERNELS": "1" if kernels_on else "0"}
    argv = [sys.executable, "-m", "edtsim", "run", "scenarios/baseline.yaml", "--days", "0.05"]
    argv += ["--no-record", "--out", str(out), "--quiet"]
    subprocess.run(argv, cwd=REPO, env=env, check=True, timeout=600)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("wall_time_s", "real_time_factor", "timings_s"):
        summary["run"].pop(key, None)
    return summary


def test_a_run_is_the_same_with_and_without_the_kernels(tmp_path):
    """The baseline for 0.05 day (432 steps, eclipse exit included), once on the pure path and
    once on the kernels: every field of summary.json is the same, bit for bit."""
    if not IN_CI and all(kernels.load(n) is None for n in kernels.NAMES):
        pytest.skip("no kernel built here: both runs would take the pure path")
    pure = _run(tmp_path, "pure", kernels_on=False)
    compiled = _run(tmp_path, "compiled", kernels_on=True)
    assert compiled == pure


def test_the_switch_is_read_from_the_environment():
    code = (
        "from components import kernels; from edtsim.kernels import all_status; "
        "print(kernels.ENABLED, sorted(set(all_status().values())))"
    )
    env = {**os.environ, "EDTSIM_KERNELS": "0"}
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False ['pure path (EDTSIM_KERNELS=0)']"
