"""Our FMUs as other tools see them: the model description a host reads, and ``fmpy simulate``
with no options (fmus/build.py, fmus/modeldescription.py)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.fmu

fmpy = pytest.importorskip("fmpy")  # CI: conftest fails the session instead when fmpy is missing
pythonfmu = pytest.importorskip("pythonfmu")

NAMES = ("Orbit", "Environment", "Controller", "Tether", "Power")
FMPY_CLI = Path(sys.executable).with_name("fmpy")


@pytest.mark.parametrize("name", NAMES)
def test_model_description_names_edtsim_and_a_one_day_default_experiment(fmu_dir, name):
    md = fmpy.read_model_description(str(Path(fmu_dir) / f"{name}.fmu"))
    de = md.defaultExperiment
    assert (de.startTime, de.stopTime, de.stepSize) == ("0.0", "86400.0", "10.0")
    assert md.generationTool.startswith("edtsim ") and f"pythonfmu {pythonfmu.__version__}" in md.generationTool
    assert fmpy.validation.validate_fmu(str(Path(fmu_dir) / f"{name}.fmu")) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_fmpy_simulate_with_no_options_runs_the_default_day(fmu_dir, tmp_path, name):
    out = tmp_path / "out.csv"
    assert FMPY_CLI.is_file(), f"fmpy's command line is missing beside {sys.executable}"
    done = subprocess.run(
        [str(FMPY_CLI), "simulate", str(Path(fmu_dir) / f"{name}.fmu"), "--output-file", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    with open(out, newline="") as f:
        rows = list(csv.reader(row for row in f if not row.startswith("#")))
    header = rows[0]
    data = np.array([[float({"True": 1, "False": 0}.get(x, x)) for x in r] for r in rows[1:]])
    assert header[0].strip('"') == "time" and len(header) > 1
    assert data[0, 0] == 0.0 and data[-1, 0] == 86400.0
    d = np.diff(data[:, 0])  # fmpy records ~500 rows: every n-th 10 s communication step
    assert np.all(d == d[0]) and d[0] % 10.0 == 0.0
    assert np.isfinite(data).all()
