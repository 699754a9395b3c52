"""The FMUs under a host that has no Python of its own (tests/c_host/host.c).

A plain C program against the FMI 2.0 co-simulation API — compiled here with the system C
compiler — loads each of the five FMUs the way fmusim, OMSimulator or Simulink do: dlopen the
binary, instantiate, set up, step, free, dlclose, exit.  It runs with a clean environment
(no LD_PRELOAD, PYTHONHOME, PYTHONPATH or ROS bootstrap variable): the FMU must find its
Python itself (fmus/native).  Each FMU runs 20 times: exit status 0 every time (the
unload crash is gone), the same numbers every time, and the same numbers as fmpy's stand-alone
run of the same FMU within 1e-9.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.fmu, pytest.mark.slow]

fmpy = pytest.importorskip("fmpy")  # CI: conftest fails the session instead when fmpy is missing

HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "host.c"
RUNS = 20
STOP_S = 3600.0  # one hour of 10 s steps per run (the day is run once, against fmpy)
DAY_S = 86400.0
STEP_S = 10.0
NAMES = ("Orbit", "Environment", "Controller", "Tether", "Power")


def clean_env(home: Path) -> dict[str, str]:
    """What a freshly logged-in user of a C tool has: no Python variable at all."""
    return {"PATH": "/usr/bin:/bin", "HOME": str(home), "LANG": "C.UTF-8"}


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler (cc) is needed to build the test host"
    out = tmp_path_factory.mktemp("c-host") / "host"
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    subprocess.run(
        [cc, "-O1", "-Wall", "-Werror", f"-I{headers}", "-o", str(out), str(HOST_SOURCE), "-ldl"], check=True
    )
    return out


@pytest.fixture(scope="module")
def unpacked(fmu_dir, tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("fmus-unpacked")
    out = {}
    for name in NAMES:
        with zipfile.ZipFile(Path(fmu_dir) / f"{name}.fmu") as z:
            z.extractall(root / name)
        out[name] = root / name
    return out


def real_outputs(md) -> list:
    return [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


def run_host(host: Path, folder: Path, stop: float, out_csv: Path, home: Path) -> subprocess.CompletedProcess:
    md = fmpy.read_model_description(str(folder))
    vrs = ",".join(str(v.valueReference) for v in real_outputs(md))
    binary = folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    argv = [
        str(host),
        str(binary),
        md.guid,
        (folder / "resources").as_uri(),
        "0",
        repr(stop),
        repr(STEP_S),
        vrs,
        str(out_csv),
    ]
    return subprocess.run(argv, env=clean_env(home), capture_output=True, text=True, timeout=600)


def read_csv(path: Path) -> np.ndarray:
    with open(path, newline="") as f:
        return np.array([[float(x) for x in row] for row in csv.reader(f)])


def fmpy_run(fmu: Path, names: list[str], stop: float) -> np.ndarray:
    result = fmpy.simulate_fmu(
        str(fmu), start_time=0.0, stop_time=stop, step_size=STEP_S, output_interval=STEP_S, output=names
    )
    return np.column_stack([result["time"], *[result[n] for n in names]])


@pytest.mark.parametrize("name", NAMES)
def test_each_fmu_runs_20_times_in_a_c_host_and_exits_cleanly(host, unpacked, tmp_path, name):
    first = None
    for k in range(RUNS):
        out = tmp_path / f"run{k}.csv"
        done = run_host(host, unpacked[name], STOP_S, out, tmp_path)
        assert done.returncode == 0, f"{name}.fmu run {k + 1}/{RUNS}: exit {done.returncode}\n{done.stderr[-3000:]}"
        values = read_csv(out)
        assert values.shape[0] == int(STOP_S / STEP_S) + 1 and np.isfinite(values).all()
        if first is None:
            first = values
        else:
            assert np.array_equal(values, first), f"{name}.fmu run {k + 1} differs from run 1"


@pytest.mark.parametrize("name", NAMES)
def test_a_day_in_the_c_host_equals_fmpy(host, unpacked, fmu_dir, tmp_path, name):
    out = tmp_path / "day.csv"
    done = run_host(host, unpacked[name], DAY_S, out, tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    ours = read_csv(out)
    md = fmpy.read_model_description(str(unpacked[name]))
    reference = fmpy_run(Path(fmu_dir) / f"{name}.fmu", [v.name for v in real_outputs(md)], DAY_S)
    assert ours.shape == reference.shape
    np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=0.0)


def test_a_missing_python_is_reported_through_the_fmi_logger_without_debug_logging(host, unpacked, tmp_path):
    env = clean_env(tmp_path) | {"EDTSIM_FMU_LIBPYTHON": str(tmp_path / "no-such-libpython.so")}
    md = fmpy.read_model_description(str(unpacked["Power"]))
    folder = unpacked["Power"]
    argv = [
        str(host), str(folder / "binaries" / "linux64" / "Power.so"), md.guid, (folder / "resources").as_uri(),
        "0", "10", "10", str(real_outputs(md)[0].valueReference), str(tmp_path / "x.csv"),
    ]  # fmt: skip
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 3  # fmi2Instantiate returned NULL
    assert "cannot load the Python library" in done.stderr and "EDTSIM_FMU_LIBPYTHON" in done.stderr
    assert "no-such-libpython.so" in done.stderr
