"""``edtsim validate``: check a scenario (every problem at once) or describe the format."""

from __future__ import annotations

import argparse

from edtsim.exitcodes import EXIT_BAD_INPUT


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "validate",
        help="validate a scenario file",
        description="Validate a scenario and print what would run; with --describe print the scenario "
        "reference (docs/scenarios.md) generated from the component declarations.",
        epilog="examples:\n  edtsim validate scenarios/baseline.yaml\n"
        "  edtsim validate baseline --set tether.length_km=15 --canonical\n"
        "  edtsim validate --describe > docs/scenarios.md",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO", help="scenario file or name")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override")
    p.add_argument("--canonical", action="store_true", help="print the canonical scenario YAML")
    p.add_argument("--describe", action="store_true", help="print the scenario format reference (Markdown)")
    p.set_defaults(func=main)


def main(args) -> int:
    from edtsim.scenario import describe_page, find_scenario, load_scenario  # lazy: CLI start-up (edtsim --help)
    from edtsim.scenario.model import model_notes  # lazy: CLI start-up (edtsim --help)

    if args.describe:
        print(describe_page(), end="")
        return 0
    if args.scenario is None:
        print("edtsim validate: give a SCENARIO (or --describe)")
        return EXIT_BAD_INPUT
    path = find_scenario(args.scenario)
    scenario = load_scenario(path, overrides=args.overrides)
    if args.canonical:
        print(scenario.to_yaml(), end="")
        return 0
    print(f"{path}: valid")
    print(f"  name      {scenario.name}")
    print(f"  start     {scenario.start} (epoch_unix {scenario.epoch_unix:.0f} s)")
    print(f"  duration  {scenario.duration_s:g} s = {scenario.n_steps} steps of {scenario.dt_s:g} s")
    print(f"  master    {scenario.master}")
    print(f"  record    {scenario.record}")
    print(f"  digest    {scenario.digest()[:16]}")
    for note in model_notes(scenario):
        print(f"  note      {note}")
    return 0
