"""Comparison helpers shared by the transport-equivalence tests (FMU, ROS 2 vs in-process)."""

from __future__ import annotations

import math

#: relative tolerance of every transport comparison (issues 3 and 4: 1e-9)
REL = 1e-9
#: summary fields that describe the run itself, not the simulated numbers
RUN_ONLY = {"transport", "wall_time_s", "real_time_factor", "timings_s"}


def close(a, b) -> bool:
    """Equal within REL (tuples element-wise; integers and booleans exactly; NaN equals NaN)."""
    if isinstance(a, tuple) or isinstance(b, tuple):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    if isinstance(a, (str, bytes)) or isinstance(b, (str, bytes)) or a is None or b is None:
        return a == b
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, int) and isinstance(b, int):
        return a == b
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b))


def compare_json(a, b, path="") -> list[str]:
    """Every difference between two summary.json documents, ignoring the RUN_ONLY fields."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{path}: keys differ {sorted(set(a) ^ set(b))}"]
        return [p for k in a if k not in RUN_ONLY for p in compare_json(a[k], b[k], f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: lengths {len(a)} != {len(b)}"]
        return [p for i, (x, y) in enumerate(zip(a, b)) for p in compare_json(x, y, f"{path}[{i}]")]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return [] if close(a, b) else [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]
