"""The ``edtsim`` command line (edtsim/cli.py, edtsim/commands/)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import edtsim.cli as cli
from edtsim import __version__
from edtsim.commands.topics import markdown_page
from edtsim.runtypes import RunError

REPO = Path(__file__).resolve().parent.parent
BAD = """name: bad
dt_s: -5
orbit:
  initial_altitude_km: 10
  inclination_deg: 1
tether:
  length_km: 0.01
controller:
  strategy: warp
"""


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    from components import kernels
    from edtsim import kernels as app_kernels

    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"edtsim {__version__}"
    assert lines[1:] == [f"  kernel {n}: {why}" for n, why in app_kernels.all_status().items()]
    assert len(lines) == 1 + len(kernels.NAMES) + len(app_kernels.NAMES)


def test_the_version_is_the_installed_one():
    """``edtsim.__version__`` is the one place the version is written; the package metadata reads it."""
    from importlib.metadata import version

    assert version("edtsim") == __version__


def test_a_command_line_builds_only_its_command_and_parses_the_same():
    argv = ["run", "scenarios/baseline.yaml", "--days", "0.5", "--set", "tether.length_km=15", "--no-record"]
    lean, full = cli.build_parser(argv), cli.build_parser()
    sub = lean._subparsers._group_actions[0].choices  # noqa: SLF001
    assert set(sub) == {"run"}
    assert vars(lean.parse_args(argv)) == vars(full.parse_args(argv))
    # a command registered by a module of another name, and no command: every module
    assert "export-ssp" in cli.build_parser(["export-ssp", "--help"])._subparsers._group_actions[0].choices  # noqa: SLF001
    assert len(cli.build_parser(["--version"])._subparsers._group_actions[0].choices) > 5  # noqa: SLF001


def test_subcommands_are_discovered():
    assert {"run", "topics", "validate"} <= set(cli.command_modules())
    parser = cli.build_parser()
    choices = parser._subparsers._group_actions[0].choices  # noqa: SLF001
    assert {"run", "topics", "validate"} <= set(choices)


def test_a_broken_command_module_does_not_break_the_cli(monkeypatch, capsys):
    monkeypatch.setattr(cli, "command_modules", lambda: ["topics", "zz_broken"])
    real_import = cli.importlib.import_module

    def fake_import(name, *args):
        if name.endswith("zz_broken"):
            raise ImportError("No module named 'rclpy'")
        return real_import(name, *args)

    monkeypatch.setattr(cli.importlib, "import_module", fake_import)
    assert cli.main(["zz-broken", "x"]) == cli.EXIT_BAD_INPUT
    assert "No module named 'rclpy'" in capsys.readouterr().err
    assert cli.main(["topics"]) == 0


def test_no_command_prints_help(capsys):
    assert cli.main([]) == cli.EXIT_BAD_INPUT
    assert "run" in capsys.readouterr().err


def test_bad_scenario_exit_2_every_problem_no_traceback(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(BAD)
    for argv in (["validate", str(path)], ["run", str(path), "--quiet", "--out", str(tmp_path / "out")]):
        assert cli.main(argv) == cli.EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert "Traceback" not in err
        for field in (
            "dt_s",
            "orbit.initial_altitude_km",
            "orbit.inclination_deg",
            "tether.length_km",
            "controller.strategy",
        ):
            assert field in err
        assert "did you mean 'initial_inclination_deg'" in err
    assert not (tmp_path / "out").exists()


def test_bad_scenario_through_the_console_script(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(BAD)
    proc = subprocess.run(
        [sys.executable, "-m", "edtsim", "validate", str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "invalid scenario" in proc.stderr and "tether.length_km" in proc.stderr


def test_bad_override_and_unknown_scenario(capsys):
    assert cli.main(["validate", "baseline", "--set", "tether.length"]) == cli.EXIT_BAD_INPUT
    assert "key=value" in capsys.readouterr().err
    assert cli.main(["run", "no-such-scenario", "--quiet"]) == cli.EXIT_BAD_INPUT
    assert "no library scenario of that name" in capsys.readouterr().err


def test_validate_prints_what_would_run(capsys):
    assert cli.main(["validate", "baseline", "--set", "dt_s=20"]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "4320 steps of 20 s" in out and "1980-04-15T00:00:00Z" in out


def test_validate_canonical(capsys):
    assert cli.main(["validate", "baseline", "--canonical"]) == 0
    assert "drag_area: 40.0" in capsys.readouterr().out


def test_run_failure_exit_1_readable_message(monkeypatch, tmp_path, capsys):
    def failing_run(*args, **kwargs):
        raise RunError("tether", 1230 * 10**9, "no operating point", 123)

    monkeypatch.setattr("edtsim.runner.run_scenario", failing_run)
    assert cli.main(["run", "--days", "0.01", "--quiet", "--out", str(tmp_path / "o")]) == cli.EXIT_RUN_FAILED
    err = capsys.readouterr().err
    assert "run failed in 'tether' at t = 1230.000 s (step 123): no operating point" in err
    assert "Traceback" not in err


def test_run_overrides_from_flags():
    parser = cli.build_parser()
    args = parser.parse_args(["run", "--days", "0.5", "--dt", "5", "--master", "jacobi", "--set", "tether.length_km=9"])
    from edtsim.commands.run import scenario_overrides

    assert scenario_overrides(args) == ["tether.length_km=9", "duration_days=0.5", "dt_s=5.0", "master=jacobi"]
    assert args.transport == "inprocess" and not args.no_record and not args.quiet


def test_topics(capsys):
    assert cli.main(["topics"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:2] == ["/clock", "rosgraph_msgs/msg/Clock"]
    assert any(line.split()[:2] == ["/edt/tether/current", "std_msgs/msg/Float64"] for line in out)
    assert any(line.split()[:2] == ["/edt/orbit/r_eci", "geometry_msgs/msg/Vector3Stamped"] for line in out)


def test_docs_topics_md_is_generated():
    doc = (REPO / "docs" / "topics.md").read_text()
    assert doc == markdown_page(), "regenerate with: edtsim topics --markdown > docs/topics.md"


@pytest.mark.parametrize("argv", [["--version"], ["topics"]])
def test_a_reader_that_went_away_is_no_error(argv):
    """`edtsim --version | head -1`: stdout closed before edtsim writes: exit 0, no traceback."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "edtsim", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    proc.stdout.close()  # long before the interpreter has started
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_an_edtsim_process_gets_its_settings_unless_told_otherwise():
    """edtsim.cli sets the process settings (one BLAS thread, no huge-page advice, no pydantic
    plugins) before NumPy or pydantic loads (the same bits, less CPU, steadier); a value in the
    environment is kept."""
    import json
    import os
    import subprocess
    import sys

    from edtsim.process_env import PROCESS_ENV

    assert PROCESS_ENV == {
        "OPENBLAS_NUM_THREADS": "1",
        "NUMPY_MADVISE_HUGEPAGE": "0",
        "PYDANTIC_DISABLE_PLUGINS": "__all__",
    }
    code = (
        "import json, os, sys, edtsim.cli, numpy, pydantic; print(json.dumps({k: os.environ[k] for k in sys.argv[1:]}))"
    )
    env = {k: v for k, v in os.environ.items() if k not in PROCESS_ENV}
    out = subprocess.run(
        [sys.executable, "-c", code, *PROCESS_ENV], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(out.stdout) == PROCESS_ENV
    mine = {"OPENBLAS_NUM_THREADS": "2", "NUMPY_MADVISE_HUGEPAGE": "1", "PYDANTIC_DISABLE_PLUGINS": "logfire"}
    out = subprocess.run(
        [sys.executable, "-c", code, *PROCESS_ENV], env={**env, **mine}, capture_output=True, text=True, check=True
    )
    assert json.loads(out.stdout) == mine
    # NumPy read its setting when it loaded: no huge-page advice in an edtsim process
    code = "import edtsim.cli, numpy; print(numpy._core.multiarray._get_madvise_hugepage())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_console_entry_exits_with_the_code_and_keeps_what_was_written(tmp_path):
    """``edtsim.cli.entry`` (the console script, ``python -m edtsim``) exits with ``main``'s code,
    runs the atexit handlers, and a file held open by a reference cycle keeps its data, although
    the cycles are left to the system at exit (gc.freeze)."""
    import os

    code = (
        "import atexit, sys, edtsim.cli as cli\n"
        "class Holder: pass\n"
        "held = Holder(); held.me = held; held.f = open(sys.argv[1], 'w'); held.f.write('written by a cycle')\n"
        "atexit.register(lambda path=sys.argv[2]: open(path, 'w').write('atexit ran'))\n"
        "sys.argv = ['edtsim', 'validate', sys.argv[3]]\n"
        "cli.entry()\n"
    )
    held, hook = tmp_path / "held.txt", tmp_path / "atexit.txt"
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nduration_days: -1\n")
    env = {k: v for k, v in os.environ.items() if k != "EDTSIM_DEBUG"}
    out = subprocess.run(
        [sys.executable, "-c", code, str(held), str(hook), str(bad)], capture_output=True, text=True, env=env
    )
    assert out.returncode == 2, out.stderr
    assert "duration_days" in out.stderr and "Traceback" not in out.stderr
    assert held.read_text() == "written by a cycle"
    assert hook.read_text() == "atexit ran"
    out = subprocess.run([sys.executable, "-m", "edtsim", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("edtsim ")
