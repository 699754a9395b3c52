"""YAML text with limits (:class:`LimitedLoader`) and strict UTF-8 decoding, for every input file and ``--set``.

See :mod:`edtsim.scenario.loader` for the rules; the limits are module constants.
"""

from __future__ import annotations

from typing import Any

import yaml

#: largest input file read (scenario and sweep files are a few kB)
MAX_FILE_BYTES = 1 << 20
#: deepest nesting of mappings and lists
MAX_DEPTH = 32
#: most aliases (``*name``) in one file
MAX_ALIASES = 100
#: most nodes of a document once every alias is expanded
MAX_NODES = 100_000
#: longest integer literal converted (Python refuses more than 4300 digits)
MAX_INT_DIGITS = 400

_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32 (little-endian)"),
    (b"\x00\x00\xfe\xff", "UTF-32 (big-endian)"),
    (b"\xff\xfe", "UTF-16 (little-endian)"),
    (b"\xfe\xff", "UTF-16 (big-endian)"),
)


class InputLimitError(yaml.MarkedYAMLError):
    """A YAML document over one of the loader's limits (reported like a syntax error)."""


class LimitedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with limits (depth, aliases, expanded size) and strict keys."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent, index):  # noqa: ANN001 - PyYAML's signature
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise InputLimitError(
                    problem=f"more than {MAX_ALIASES} aliases", problem_mark=self.peek_event().start_mark
                )
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise InputLimitError(
                problem=f"nested deeper than {MAX_DEPTH} levels", problem_mark=self.peek_event().start_mark
            )
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self):
        node = super().compose_document()
        _check_expanded_size(node)
        return node

    def construct_mapping(self, node, deep=False):  # noqa: ANN001 - PyYAML's signature
        seen = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    "a mapping key must be a plain value (text or number), not a list or mapping",
                    key_node.start_mark,
                )
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_timestamp(self, node):  # noqa: ANN001 - PyYAML's signature
        try:
            return super().construct_yaml_timestamp(node)
        except ValueError:  # 1980-02-30, hour 25: the field's validator reports the text
            return self.construct_scalar(node)

    def construct_yaml_int(self, node):  # noqa: ANN001 - PyYAML's signature
        text = self.construct_scalar(node)
        if sum(c.isdigit() for c in text) > MAX_INT_DIGITS:
            return float("-inf") if text.lstrip().startswith("-") else float("inf")
        return super().construct_yaml_int(node)


LimitedLoader.add_constructor("tag:yaml.org,2002:map", LimitedLoader.construct_yaml_map)
LimitedLoader.add_constructor("tag:yaml.org,2002:timestamp", LimitedLoader.construct_yaml_timestamp)
LimitedLoader.add_constructor("tag:yaml.org,2002:int", LimitedLoader.construct_yaml_int)


def _check_expanded_size(root: yaml.Node | None) -> None:
    """Refuse a document whose alias-expanded node count exceeds :data:`MAX_NODES` (memoised: linear)."""
    sizes: dict[int, int] = {}

    def size(node: yaml.Node) -> int:
        known = sizes.get(id(node))
        if known is not None:
            return known
        sizes[id(node)] = 1  # a recursive alias counts once
        if isinstance(node, yaml.SequenceNode):
            total = 1 + sum(size(child) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            total = 1 + sum(size(k) + size(v) for k, v in node.value)
        else:
            total = 1
        if total > MAX_NODES:
            raise InputLimitError(
                problem=f"more than {MAX_NODES} values once aliases are expanded", problem_mark=node.start_mark
            )
        sizes[id(node)] = total
        return total

    if root is not None:
        size(root)


def parse_yaml_text(text: str) -> Any:
    """Parse one YAML document with :class:`LimitedLoader` (``yaml.YAMLError`` if invalid)."""
    loader = LimitedLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def decode_utf8(data: bytes) -> tuple[str | None, str | None]:
    """``(text, None)`` or ``(None, why)``: strict UTF-8 (a UTF-8 byte-order mark is dropped)."""
    for bom, name in _BOMS:
        if data.startswith(bom):
            return None, f"is {name} text (byte-order mark at byte offset 0); save it as UTF-8"
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        byte = data[exc.start : exc.start + 1].hex()
        return None, f"is not UTF-8 text: byte 0x{byte} at byte offset {exc.start} (line {line}); save it as UTF-8"
