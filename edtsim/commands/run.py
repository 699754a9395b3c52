"""``edtsim run``: run a scenario, show progress, print the summary, write the run files."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from edtsim.commands._recording_options import add_allow_partial, add_live
from edtsim.commands.ros import add_run_arguments, run_transport_options
from edtsim.exitcodes import EXIT_OK, exit_status_for_signal
from edtsim.runtypes import MASTERS, STOP, ConfigurationError
from edtsim.transports.registry import DEFAULT_TRANSPORT, available_transports

DESCRIPTION = """Run a scenario (default: the thesis baseline, scenarios/baseline.yaml) and write
OUT/scenario.yaml (canonical), OUT/run.mcap (ROS 2 MCAP recording of every output at every
step) and OUT/summary.json.  OUT defaults to runs/<scenario-name>-<UTC timestamp>/.
SCENARIO is a path (relative to the current folder) or a library name (`edtsim scenarios`).

OUT must not hold files (an earlier run) unless --overwrite: then that run's folder is
replaced as a whole before the new run starts.  Files appear under their names only when
complete (the recording streams to OUT/.partial/run.mcap until finalised).  A run refused
before it starts creates no folder.

SIGINT (Ctrl-C), SIGTERM and SIGHUP stop the run at the next step boundary with the recording
finalised and summary.json saying "interrupted" and which signal; a second signal forces the
stop.  Exit status: 0 completed (also a run ended by re-entry: status "reentered", when the
altitude falls below orbit.reentry_altitude_km), 1 failed, 2 invalid input, 128 + N after
signal N (130 SIGINT, 143 SIGTERM, 129 SIGHUP).

--bag also writes OUT/metadata.yaml (rosbag2 metadata version 9), so that OUT is a rosbag2
bag that `ros2 bag info OUT` / `ros2 bag play OUT` accept.  --replay RUN.mcap --replace NAME
[NAME ...] plays the named components back from a recording instead of computing them (the
others run on --transport); without SCENARIO the scenario recorded in RUN.mcap is used."""

EPILOG = """examples:
  edtsim run
  edtsim run --days 0.1 --dt 5 --out /tmp/run1
  edtsim run baseline --set tether.length_km=15 --set controller.strategy=limited
  edtsim run --transport fmu --master jacobi --no-record
  edtsim run short --bag --out /tmp/run2
  edtsim run --replay /tmp/run2/run.mcap --replace environment --set controller.strategy=limited"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        help="run a scenario",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO", help="scenario file or name (default: baseline)")
    p.add_argument("--days", type=float, metavar="N", help="simulated days (overrides duration_*)")
    p.add_argument("--dt", type=float, metavar="SECONDS", help="macro step in s (overrides dt_s)")
    p.add_argument("--out", metavar="DIR", help="output directory (default: runs/<name>-<UTC timestamp>/)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field, dotted path (tether.length_km=15); repeatable",
    )
    p.add_argument("--master", choices=MASTERS, help="master algorithm (default: the scenario's)")
    p.add_argument(
        "--transport",
        choices=available_transports(),
        default=DEFAULT_TRANSPORT,
        help=f"how components are reached (default: {DEFAULT_TRANSPORT})",
    )
    p.add_argument("--overwrite", action="store_true", help="replace the earlier run in --out DIR (refused otherwise)")
    p.add_argument("--no-record", action="store_true", help="do not write run.mcap")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary table")
    p.add_argument(
        "--full-summary", action="store_true", help="print every summary field, not only the headline figures"
    )
    p.add_argument("--bag", action="store_true", help="also write OUT/metadata.yaml: OUT becomes a rosbag2 bag")
    p.add_argument("--replay", metavar="RUN.mcap", help="recording to play the --replace components back from")
    p.add_argument(
        "--replace",
        nargs="+",
        default=[],
        metavar="NAME",
        help="components played back from the --replay recording instead of computed (e.g. environment)",
    )
    add_allow_partial(p, "replay")
    add_live(p, "the run while it steps")
    p.add_argument("--rate", type=float, metavar="R", help="with --live: run at R x real time (default: full speed)")

    p.add_argument(
        "--fmu",
        action="append",
        default=[],
        metavar="NAME=PATH.fmu",
        help="run component NAME as this FMI 2.0 co-simulation FMU, made by any tool: its variables carry "
        "NAME's declared names (vectors as name[1..3]); repeatable (docs/fmu.md)",
    )

    add_run_arguments(p)
    p.set_defaults(func=main)


def foreign_fmus(specs: list[str]) -> dict[str, str]:
    """``--fmu NAME=PATH`` options → ``{NAME: PATH}``; a malformed or repeated NAME is a ConfigurationError."""
    out: dict[str, str] = {}
    for spec in specs:
        name, sep, path = spec.partition("=")
        if not sep or not name or not path:
            raise ConfigurationError(f"--fmu {spec!r}: expected NAME=PATH.fmu (e.g. controller=my_controller.fmu)")
        if name in out:
            raise ConfigurationError(f"--fmu {name}: given twice")
        out[name] = path
    return out


def scenario_overrides(args) -> list[str]:
    """The ``--set`` list with ``--days``/``--dt``/``--master`` appended."""
    overrides = list(args.overrides)
    if args.days is not None:
        overrides.append(f"duration_days={args.days!r}")
    if args.dt is not None:
        overrides.append(f"dt_s={args.dt!r}")
    if args.master is not None:
        overrides.append(f"master={args.master}")
    return overrides


def main(args) -> int:
    # the stop signals are handled for the whole command: a signal during the FMU build, the
    # ROS 2 start-up or between design-point runs unwinds through every clean-up (RunInterrupted)
    with STOP.installed():
        return _run(args)


def _run(args) -> int:
    from edtsim.design_point import has_target, run_design_point  # lazy: CLI start-up (edtsim --help)
    from edtsim.runner import RunFolder, default_out_dir, run_scenario  # lazy: CLI start-up (edtsim --help)
    from edtsim.scenario import find_scenario, load_scenario  # lazy: CLI start-up (edtsim --help)

    replay, replace = getattr(args, "replay", None), list(getattr(args, "replace", None) or [])
    if replay or replace:
        from edtsim.transports.replay import ReplayError  # lazy: CLI start-up (edtsim --help)

        if not replay:
            raise ReplayError("--replace needs --replay RUN.mcap (the recording to play the components back from)")
        if not replace:
            raise ReplayError("--replay needs --replace NAME [NAME ...] (the components to play back from the log)")
    if args.scenario is None and replay:
        from edtsim.replay import Recording  # lazy: CLI start-up (edtsim --help)

        recording = Recording(replay, allow_partial=getattr(args, "allow_partial", False))
        scenario = recording.scenario(overrides=scenario_overrides(args))  # the recorded scenario
    else:
        scenario = load_scenario(find_scenario(args.scenario), overrides=scenario_overrides(args))
    out_dir = args.out or default_out_dir(scenario)
    overwrite = bool(getattr(args, "overwrite", False))
    RunFolder(out_dir, overwrite).check()  # before any solving or building
    record = False if args.no_record else None
    bag = getattr(args, "bag", False)
    if bag and (args.no_record or not scenario.record):
        raise ConfigurationError(
            "--bag describes the recording, but this run writes none (--no-record / record: false)"
        )

    transport, options = args.transport, run_transport_options(args)
    if replay:
        transport, options = "replay", {"replay": replay, "replace": replace, "base": args.transport}
        options["allow_partial"] = getattr(args, "allow_partial", False)
        if not args.quiet:
            print(f"replaying {', '.join(replace)} from {replay}", file=sys.stderr)
    fmus = foreign_fmus(args.fmu)
    if fmus:
        options = {**options, "foreign_fmus": fmus}
    runner = run_design_point if has_target(scenario) else run_scenario  # target: solve the set point first
    observers = _live_observers(args)
    try:
        result = runner(
            scenario,
            out_dir,
            transport=transport,
            record=record,
            progress=not args.quiet,
            transport_options=options,
            overwrite=overwrite,
            observers=observers,
        )
    finally:
        for obs in observers:
            obs.close()  # the --live server
        if bag:
            _write_bag(out_dir)
    if not args.quiet:
        print(format_summary(result.summary, full=args.full_summary))
        print(f"\nrun files: {result.out_dir}", file=sys.stderr)
    status = result.status
    if result.interrupted:
        how = "forced stop" if status.forced else "stopped at a step boundary"
        print(
            f"edtsim: interrupted by {status.signal} at t = {status.t_end_s:.0f} s ({how}); "
            "recording and summary were finalised",
            file=sys.stderr,
        )
        return exit_status_for_signal(STOP.signum)
    if status.event:
        print(
            f"edtsim: the run ended as an event at t = {status.event_t_s:.0f} s: {status.event} "
            f"(status '{status.status}'); the summary and the recording cover the run up to "
            f"t = {status.t_end_s:.0f} s",
            file=sys.stderr,
        )
    return EXIT_OK


def _live_observers(args) -> list:
    """``--live [PORT]`` (and ``--rate``): the Foxglove WebSocket server, started before the run."""
    live, rate = getattr(args, "live", None), getattr(args, "rate", None)
    if live is None:
        if rate is not None:
            raise ConfigurationError("--rate paces the live view: give --live [PORT] too")
        return []
    from edtsim.live import LiveObserver  # lazy: CLI start-up (edtsim --help)

    observer = LiveObserver(live, rate)
    if not args.quiet:
        print(f"live: {observer.server.url} (Foxglove: Open connection → Foxglove WebSocket)", file=sys.stderr)
    return [observer]


def _write_bag(out_dir) -> None:
    """``OUT/metadata.yaml`` beside ``OUT/run.mcap`` (after a completed, failed or interrupted run)."""
    from edtsim.bag import BagError, write_bag_metadata  # lazy: CLI start-up (edtsim --help)
    from edtsim.runner import MCAP_FILE  # lazy: CLI start-up (edtsim --help)

    mcap = Path(out_dir) / MCAP_FILE
    if not mcap.is_file():
        return  # the run stopped before recording started
    try:
        write_bag_metadata(mcap)
    except BagError as exc:
        print(f"edtsim: warning: no rosbag2 metadata.yaml: {exc}", file=sys.stderr)


def _flatten(prefix: str, value: Any, rows: list[tuple[str, str]]) -> None:
    if isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, rows)
    elif value is None:
        return  # not applicable to this run (see summary.json)
    elif isinstance(value, bool) or isinstance(value, str):
        rows.append((prefix, str(value)))
    elif isinstance(value, (int, float)):
        rows.append((prefix, f"{value:.6g}" if isinstance(value, float) and math.isfinite(value) else str(value)))
    # lists (time series, per-orbit tables) are left to summary.json


#: The headline figures printed after a run (issue 2's summary fields; the rest is in summary.json).
HEADLINE = (
    "run.status", "run.steps_completed", "run.simulated_s", "run.real_time_factor", "strategy",
    "power.mean_load_W", "power.max_load_W", "power.min_load_W", "power.delivered_W",
    "current.mean_A", "current.max_A", "current.min_A",
    "induced_voltage.mean_V", "induced_voltage.max_V", "induced_voltage.min_V", "efficiency.mean",
    "environment.b_mean_T", "environment.b_max_T", "environment.b_min_T",
    "environment.n_e_mean_m3", "environment.n_e_max_m3", "environment.n_e_min_m3",
    "thrust.mean_N", "thrust.max_N", "thrust.min_N",
    "supply_power.mean_W", "supply_power.max_W", "supply_power.min_W",
    "mass.tether_kg", "mass.regulator_kg", "mass.battery_kg", "mass.anode_contactor_kg", "mass.cathode_kg",
    "mass.misc_kg", "mass.solar_array_kg", "mass.total_kg",
    "specific_power_W_per_kg", "drag_makeup_fuel_kg_per_day", "breakeven_days", "semimajor_axis_rate_km_per_day",
    "mass_per_thrust_kg_per_N", "power_per_thrust_W_per_N",
    "design_point.parameter", "design_point.value", "design_point.residual",
)  # fmt: skip


def format_summary(summary: Mapping[str, Any], full: bool = False) -> str:
    """The summary as a two-column table: the headline figures, or (``full``) every
    applicable scalar except the scenario echo. Fields that do not apply (null) are omitted."""
    rows: list[tuple[str, str]] = []
    for key, value in summary.items():
        if key in ("scenario", "scenario_digest"):
            continue
        if key == "run":
            value = {k: v for k, v in value.items() if k not in ("timings_s", "time_convention")}
        _flatten(key, value, rows)
    if not full:
        by_key = dict(rows)
        rows = [(k, by_key[k]) for k in HEADLINE if k in by_key]
    if not rows:
        return ""
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
