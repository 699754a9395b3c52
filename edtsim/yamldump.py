"""YAML text of plain data, with libyaml's emitter where it writes the very same text.

PyYAML's pure-Python emitter costs about 0.5 ms per hundred scalars; the rosbag2 metadata of a
recording (113 topics, each with its QoS profile) took 0.1 s per run.  libyaml's emitter
(``yaml.CSafeDumper``) is seven times faster and writes the same text, except where a scalar
is folded at ``width`` (the two fold double-quoted strings differently: libyaml keeps the
space at the end of the line, PyYAML escapes it).  :func:`safe_dump` therefore uses libyaml
only when no scalar can reach the line width — every string short enough even with every
character escaped, no line breaks or control characters — and PyYAML otherwise, so the text
is always PyYAML's (``tests/test_yamldump.py`` compares the two on the scenario library and
the rosbag2 metadata).
"""

from __future__ import annotations

from typing import Any

import yaml

_C_DUMPER = getattr(yaml, "CSafeDumper", None)
#: room left on a line for the indentation and the key in front of a scalar
_MARGIN = 200
#: keys longer than this are written as complex keys (``? key``): left to PyYAML
_SIMPLE_KEY = 100


def safe_dump(data: Any, *, width: int = 80, **options: Any) -> str:
    """``yaml.safe_dump(data, width=width, **options)``, the same text, faster when it can be."""
    if _C_DUMPER is not None and _unfoldable(data, width):
        return yaml.dump(data, Dumper=_C_DUMPER, width=width, **options)
    return yaml.safe_dump(data, width=width, **options)


def _unfoldable(data: Any, width: int) -> bool:
    """No scalar of ``data`` can be folded or broken at ``width``, and every one is plain data.

    A walk with a stack of its own, stopping at the first scalar that fails (recursive
    generators took 1.7 ms on a one-day recording's rosbag2 metadata, ≈ 4000 nodes; this 1.0)."""
    stack: list[tuple[Any, bool]] = [(data, False)]
    pop, push = stack.pop, stack.append
    while stack:
        item, is_key = pop()
        if isinstance(item, str):
            if not item.isprintable() or (is_key and len(item) > _SIMPLE_KEY):
                return False
            # escaped, a printable ASCII character takes at most 2 columns (\"), any other at most 10 (\U0001F600)
            if len(item) * (2 if item.isascii() else 10) + _MARGIN >= width:
                return False
        elif isinstance(item, dict):
            for k, v in item.items():
                push((k, True))
                push((v, False))
        elif isinstance(item, (list, tuple)):
            stack.extend((v, False) for v in item)
        elif item is not None and not isinstance(item, (bool, int, float)):
            return False
    return True
