"""``edtsim run``: run a scenario, show progress, print the summary, write the run files."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from edtsim.commands.ros import add_run_arguments, run_transport_options
from edtsim.exitcodes import EXIT_INTERRUPTED, EXIT_OK
from edtsim.runtypes import MASTERS, ConfigurationError
from edtsim.transports.registry import DEFAULT_TRANSPORT, available_transports

DESCRIPTION = """Run a scenario (default: the thesis baseline, scenarios/baseline.yaml) and write
OUT/scenario.yaml (canonical), OUT/run.mcap (ROS 2 MCAP recording of every output at every
step) and OUT/summary.json.  OUT defaults to runs/<scenario-name>-<UTC timestamp>/.
SCENARIO is a path (relative to the current folder) or a library name (`edtsim scenarios`).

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

    add_run_arguments(p)
    p.set_defaults(func=main)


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
    from edtsim.design_point import has_target, run_design_point  # lazy: CLI start-up (edtsim --help)
    from edtsim.runner import default_out_dir, run_scenario  # lazy: CLI start-up (edtsim --help)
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

        scenario = Recording(replay).scenario(overrides=scenario_overrides(args))  # the recorded scenario
    else:
        scenario = load_scenario(find_scenario(args.scenario), overrides=scenario_overrides(args))
    out_dir = args.out or default_out_dir(scenario)
    record = False if args.no_record else None
    bag = getattr(args, "bag", False)
    if bag and (args.no_record or not scenario.record):

        raise ConfigurationError(
            "--bag describes the recording, but this run writes none (--no-record / record: false)"
        )

    transport, options = args.transport, run_transport_options(args)
    if replay:
        transport, options = "replay", {"replay": replay, "replace": replace, "base": args.transport}
        if not args.quiet:
            print(f"replaying {', '.join(replace)} from {replay}", file=sys.stderr)
    runner = run_design_point if has_target(scenario) else run_scenario  # target: solve the set point first
    try:
        result = runner(
            scenario,
            out_dir,
            transport=transport,
            record=record,
            progress=not args.quiet,
            transport_options=options,
        )
    finally:
        if bag:
            _write_bag(out_dir)
    if not args.quiet:
        print(format_summary(result.summary, full=args.full_summary))
        print(f"\nrun files: {result.out_dir}", file=sys.stderr)
    if result.interrupted:
        print(
            f"edtsim: interrupted at t = {result.status.t_end_s:.0f} s; recording and summary were finalised",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    return EXIT_OK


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
