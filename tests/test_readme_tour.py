"""The README's "A short tour" runs as written: every ``$E …`` line, in order, exit code 0.

The lines are taken from README.md itself, never copied here, so the README cannot drift from
what works.  They run exactly as a user types them, in a temporary working directory that
holds only a symbolic link ``scenarios`` → the repository's ``scenarios/`` (so ``runs/…``,
``fmus-build`` and ``system.ssp`` land in the temporary directory, and the scenario paths
resolve as they do from the repository root).  ``$E`` is this interpreter's ``-m edtsim``
(the same entry point as ``.venv/bin/edtsim``), with the repository first on ``PYTHONPATH``.

Lines that wait for something outside the tour are not run to completion:
``--external`` (waits for the user's own node) is skipped; ``edtsim node NAME`` (a node that
runs until stopped) is started, must still be alive after a few seconds, and is then
terminated by its PID.  ROS 2 lines use the session's ROS_DOMAIN_ID and loopback discovery
(tests/conftest.py).  Lines that are not ``$E`` commands (``E=…``, ``make …``) are not run.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
#: generous per-line limit; the whole tour takes about two minutes on a quiet 2-core machine
LINE_TIMEOUT_S = 300
#: how long a stand-alone node must stay up before it is stopped
NODE_ALIVE_S = 5.0


def tour_lines(text: str) -> list[str]:
    """The lines of the first ``sh`` code block after the "A short tour" heading."""
    section = text.split("## A short tour", 1)
    assert len(section) == 2, "README.md has no '## A short tour' section"
    block = re.search(r"```sh\n(.*?)```", section[1], flags=re.S)
    assert block, "the tour section has no ```sh code block"
    return [line.strip() for line in block.group(1).splitlines() if line.strip()]


def tour_commands(lines: list[str]) -> list[list[str]]:
    """The ``$E`` lines as argument lists (shell comments removed); checks the other lines."""
    commands = []
    for line in lines:
        words = shlex.split(line, comments=True)
        if not words:
            continue  # a comment line
        if words[0] == "$E":
            commands.append(words[1:])
        else:
            # only the variable set-up and make targets are allowed besides $E commands
            assert words[0].startswith("E=") or words[0] == "make", f"unexpected tour line: {line!r}"
    return commands


def test_tour_parser_reads_the_readme() -> None:
    commands = tour_commands(tour_lines(README.read_text(encoding="utf-8")))
    verbs = [c[0] for c in commands]
    assert verbs[0] == "run" and {"validate", "report", "build-fmus", "node", "replay", "sweep"} <= set(verbs)
    assert ["analyze", "cooling"] in commands  # three separate analyze lines, no shell pipe
    assert all("|" not in word for c in commands for word in c)


def _env() -> dict[str, str]:
    env = dict(os.environ)  # ROS_DOMAIN_ID / discovery range of the test session (conftest)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    return env


def _tail(text: str, n: int = 25) -> str:
    return "\n".join(text.splitlines()[-n:])


def _check_node_stays_up(argv: list[str], cwd: Path, env: dict[str, str], line: str) -> None:
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(NODE_ALIVE_S)
        alive = proc.poll() is None
    finally:
        if proc.poll() is None:
            proc.terminate()  # this process only, by its PID
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
    assert alive, f"`{line}` exited with {proc.returncode} within {NODE_ALIVE_S} s:\n{_tail(out)}\n{_tail(err)}"


@pytest.mark.slow
def test_readme_tour_runs_as_written(tmp_path: Path) -> None:
    for module in ("pythonfmu", "fmpy", "rclpy", "dask.distributed"):
        pytest.importorskip(module)  # the tour needs every extra; in CI conftest makes a missing one fail
    commands = tour_commands(tour_lines(README.read_text(encoding="utf-8")))
    (tmp_path / "scenarios").symlink_to(REPO / "scenarios", target_is_directory=True)
    env = _env()
    ran = 0
    for words in commands:
        line = "$E " + shlex.join(words)
        if "--external" in words:
            continue  # waits for a node the user starts
        argv = [sys.executable, "-m", "edtsim", *words]
        if words[0] == "node":
            _check_node_stays_up(argv, tmp_path, env, line)
            ran += 1
            continue
        start = time.monotonic()
        result = subprocess.run(
            argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=LINE_TIMEOUT_S, check=False
        )
        elapsed = time.monotonic() - start
        assert result.returncode == 0, (
            f"`{line}` exited with {result.returncode} after {elapsed:.1f} s:\n"
            f"{_tail(result.stdout)}\n{_tail(result.stderr)}"
        )
        ran += 1
    assert ran == len(commands) - sum("--external" in c for c in commands)
    # what the tour says it writes is there
    assert (tmp_path / "runs" / "quarter" / "run.mcap").is_file()
    assert (tmp_path / "runs" / "quarter" / "report").is_dir()
    assert (tmp_path / "system.ssp").is_file()
    assert sorted(p.name for p in (tmp_path / "fmus-build").glob("*.fmu"))
