"""The sweep cache: one ``OUT/cache/<scenario digest>.json`` per successful point."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from edtsim.runner import jsonable
from edtsim.sweep.spec import CACHE_DIR, OK, Item, plain


def cache_path(out_dir: Path, digest: str) -> Path:
    return out_dir / CACHE_DIR / f"{digest}.json"


def read_cache(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("status") == OK else None


def write_cache(path: Path, item: Item, result: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "status": result["status"],
        "digest": item.digest,
        "kind": item.kind,
        "columns": plain(item.columns),
        "wall_time_s": result.get("wall_time_s"),
        "summary": jsonable(result.get("summary")),
        "scenario": item.scenario.canonical() if item.scenario is not None else None,
    }
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(plain(doc), indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)
