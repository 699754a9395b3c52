"""``edtsim cache info|clear``: the persistent cache of the environment's day grids (edtsim/gridcache.py)."""

from __future__ import annotations

import argparse
import json


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "cache",
        help="show or empty the environment grid cache",
        description=(
            "The PyIRI/NRLMSIS day-grid nodes persist between runs in $EDTSIM_GRID_CACHE, else "
            "$XDG_CACHE_HOME/edtsim/grids (default ~/.cache/edtsim/grids); EDTSIM_GRID_CACHE=off "
            "disables it, EDTSIM_GRID_CACHE_MAX_MB bounds its size (default 512)."
        ),
        epilog="examples:\n  edtsim cache info\n  edtsim cache info --json\n  edtsim cache clear",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("action", choices=("info", "clear"), help="info: folder, files, size; clear: delete the files")
    p.add_argument("--json", action="store_true", help="info as JSON")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from edtsim import gridcache  # lazy: CLI start-up (edtsim --help)

    if args.action == "clear":
        n = gridcache.clear()
        print(f"deleted {n} grid file(s) from {gridcache.cache_dir() or '(cache disabled)'}")
        return 0
    info = gridcache.info()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    if not info["enabled"]:
        print("grid cache: disabled (EDTSIM_GRID_CACHE=off)")
        return 0
    libs = ", ".join(f"{k} {v}" for k, v in info["libraries"].items())
    print(f"grid cache: {info['folder']}")
    print(f"  {info['files']} file(s), {info['bytes'] / 1e6:.1f} MB of {info['max_bytes'] / 1e6:.0f} MB")
    print(f"  keyed with {libs}")
    return 0
