"""``edtsim scenarios``: list the shipped scenario library (name and description)."""

from __future__ import annotations

import argparse

from edtsim.exitcodes import EXIT_OK


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "scenarios",
        help="list the shipped scenarios (names usable from any folder)",
        description="List the scenarios shipped with edtsim.  A name works from any folder in place "
        "of a path (`edtsim run thesis/contactor-1A-max`); a file of the same name in the current "
        "folder wins (with a note).",
        epilog="examples:\n  edtsim scenarios\n  edtsim scenarios thesis/bare*",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("patterns", nargs="*", metavar="PATTERN", help="only the names matching these globs")
    p.set_defaults(func=main)


def main(args) -> int:
    import fnmatch

    from edtsim.scenario import library_scenarios, read_yaml  # lazy: CLI start-up (edtsim --help)
    from edtsim.scenario.model import ScenarioError  # lazy: CLI start-up (edtsim --help)

    rows = []
    for name, path in library_scenarios().items():
        if args.patterns and not any(fnmatch.fnmatch(name, pat) for pat in args.patterns):
            continue
        try:
            raw = read_yaml(path)
            text = raw.get("description", "") if isinstance(raw, dict) else ""
        except ScenarioError as exc:
            text = f"(unreadable: {exc.problems[0].allowed})"
        rows.append((name, " ".join(str(text or "").split())))
    width = max((len(n) for n, _ in rows), default=0)
    for name, text in rows:
        print(f"{name:<{width}}  {text}".rstrip())
    return EXIT_OK
