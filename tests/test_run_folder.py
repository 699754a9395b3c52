"""The output folder of ``edtsim run``: every problem refused before the first step, files
renamed into place, no mixing of two runs, no folder left by a refused run, a full disk a
clean stop.

The read-only and full-disk cases mount a small tmpfs (root only; skipped otherwise, and then
the full disk is still covered by an observer that raises ``OSError(ENOSPC)``).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from edtsim.cli import main as cli_main
from edtsim.runner import OutputPathError, RunFolder, run_scenario
from edtsim.runtypes import Observer, RunError
from edtsim.scenario import find_scenario, load_scenario

REPO = Path(__file__).resolve().parent.parent
RUN_FILES = ["run.mcap", "scenario.yaml", "summary.json"]


def edtsim(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", "edtsim", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


def short(*extra: str) -> list[str]:
    return ["run", "baseline", "--set", "duration_s=300", "--quiet", *extra]


def refused(capsys, argv, *words) -> str:
    assert cli_main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "output folder" in err, err
    for w in words:
        assert w in err, err
    return err


def test_a_file_as_out_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    refused(capsys, short("--out", str(f)), "it is a file, not a folder")
    assert f.read_text() == "x"


def test_below_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    refused(capsys, short("--out", str(f / "a" / "b")), f"{f} is a file")


def test_a_name_too_long_is_refused(tmp_path, capsys):
    refused(capsys, short("--out", str(tmp_path / ("n" * 300))), "300 bytes long", "allows 255")
    assert list(tmp_path.iterdir()) == []


def test_a_non_empty_folder_is_refused_unless_overwrite_and_runs_never_mix(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli_main(short("--set", "tether.length_km=10", "--bag", "--out", str(out))) == 0
    assert sorted(os.listdir(out)) == ["metadata.yaml", *RUN_FILES]
    before = (out / "summary.json").read_text()
    refused(capsys, short("--set", "tether.length_km=5", "--no-record", "--out", str(out)), "already holds files")
    assert (out / "summary.json").read_text() == before  # untouched
    assert cli_main(short("--set", "tether.length_km=5", "--no-record", "--overwrite", "--out", str(out))) == 0
    # the earlier run is gone as a whole: no run.mcap of 10 km, no stale metadata.yaml
    assert sorted(os.listdir(out)) == ["scenario.yaml", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"]["tether"]["length"] == 5000.0 and summary["run"]["mcap"] is None
    assert not [p for p in tmp_path.iterdir() if p.name != "run"]  # nothing set aside remains


def test_overwrite_only_replaces_a_run_folder(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    refused(capsys, short("--overwrite", "--out", str(out)), "holds no run")
    assert (out / "notes.txt").read_text() == "keep"


def test_a_run_refused_before_it_starts_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "run"
    # refused when the components are built (the orbit's own cross-field check), after the scenario loaded
    assert cli_main(short("--set", "orbit.reentry_altitude_km=400", "--out", str(out))) == 2
    assert "reentry_altitude" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_files_appear_only_when_complete(tmp_path):
    seen = []

    class Look(Observer):
        def on_step(self, k, t_ns, values):
            if k == 3:
                seen.append(sorted(os.listdir(out)))
                seen.append(sorted(os.listdir(out / ".partial")))

    out = tmp_path / "run"
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=100"])
    run_scenario(sc, out, observers=[Look()])
    assert seen == [[".partial", ".summary.json.tmp", "scenario.yaml"], ["run.mcap"]]
    assert sorted(os.listdir(out)) == RUN_FILES
    # an existing empty folder is used as it is, with the same temporary names
    seen.clear()
    (tmp_path / "empty").mkdir()
    out = tmp_path / "empty"
    run_scenario(sc, out, observers=[Look()])
    assert seen == [[".partial", ".summary.json.tmp", "scenario.yaml"], ["run.mcap"]]


def test_the_default_out_folder_still_works(tmp_path):
    res = edtsim("run", str(REPO / "scenarios" / "baseline.yaml"), "--set", "duration_s=60", "--quiet", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    (run,) = (tmp_path / "runs").iterdir()
    assert run.name.startswith("baseline-") and sorted(os.listdir(run)) == RUN_FILES


class FullDisk(Observer):
    """Raises ENOSPC at step ``at`` like a write to a full disk."""

    name = "disk"

    def __init__(self, at: int) -> None:
        self.at = at

    def on_step(self, k, t_ns, values):
        if k == self.at:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_mid_run_is_a_clean_stop_that_says_why(tmp_path):
    out = tmp_path / "run"
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=600"])
    with pytest.raises(RunError) as info:
        run_scenario(sc, out, observers=[FullDisk(20)])
    notes = "\n".join(info.value.__notes__)
    assert "the disk is full: the run stopped at t = 190 s after 19 steps" in notes
    assert sorted(os.listdir(out)) == RUN_FILES  # the recording was finalised: the disk is not really full
    run = json.loads((out / "summary.json").read_text())["run"]
    assert run["status"] == "failed" and run["steps_completed"] == 19 and run["mcap"] == "run.mcap"


@contextlib.contextmanager
def tmpfs(path: Path, options: str):
    path.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


def test_a_read_only_folder_is_refused(tmp_path):
    with tmpfs(tmp_path / "ro", "ro,size=1m") as ro:
        res = edtsim(*short("--out", str(ro / "run")))
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert "read-only" in res.stderr and "output folder" in res.stderr


def test_a_disk_that_fills_up_keeps_what_was_recorded_and_says_why(tmp_path):
    with tmpfs(tmp_path / "small", "size=2m") as small:
        out = small / "run"
        res = edtsim("run", "baseline", "--days", "1", "--quiet", "--out", str(out))
        assert res.returncode == 1 and "Traceback" not in res.stderr
        assert "the disk is full: the run stopped at t =" in res.stderr
        assert "run.mcap.incomplete" in res.stderr
        assert sorted(os.listdir(out)) == ["run.mcap.incomplete", "scenario.yaml", "summary.json"]
        run = json.loads((out / "summary.json").read_text())["run"]
        assert run["status"] == "failed" and run["mcap"] == "run.mcap.incomplete"
        assert "No space left" in run["error"]["message"]
        # the complete chunks are there to read (a streaming read, up to the cut)
        from mcap.exceptions import McapError
        from mcap.records import Message
        from mcap.stream_reader import StreamReader

        messages = 0
        with open(out / "run.mcap.incomplete", "rb") as f, contextlib.suppress(McapError, struct.error):
            for record in StreamReader(f, skip_magic=False).records:
                messages += isinstance(record, Message)
        assert messages > 1000


def test_a_full_disk_before_the_first_step_is_a_clear_error_and_leaves_nothing(tmp_path):
    with tmpfs(tmp_path / "full", "size=1m") as full:
        with contextlib.suppress(OSError), open(full / "filler", "wb") as f:
            while True:
                f.write(bytes(65536))
        res = edtsim(*short("--out", str(full / "run")))
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert "the disk is full" in res.stderr
        assert sorted(os.listdir(full)) == ["filler"]


def test_run_folder_check_has_no_side_effects(tmp_path):
    RunFolder(tmp_path / "x" / "y").check()
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "f").write_text("1")
    with pytest.raises(OutputPathError, match="already holds files"):
        RunFolder(tmp_path).check()


def test_overwrite_of_the_working_directory_clears_it_in_place(tmp_path):
    out = tmp_path / "run"
    assert edtsim(*short("--out", str(out))).returncode == 0
    res = edtsim(*short("--no-record", "--overwrite", "--out", "."), cwd=out)
    assert res.returncode == 0, res.stderr
    assert sorted(os.listdir(out)) == ["scenario.yaml", "summary.json"]
    assert sorted(os.listdir(tmp_path)) == ["run"]
