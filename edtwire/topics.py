"""The topic map: one ROS 2 topic (and one MCAP channel) per declared output signal.

Derived from the component declarations, never written by hand:

* component ``tether``, output ``current``  →  topic ``/edt/tether/current``;
* real scalar → ``std_msgs/msg/Float64`` (``data``, SI unit of the declaration);
* integer     → ``std_msgs/msg/Int32`` (``data``);
* boolean     → ``std_msgs/msg/Bool`` (``data``);
* 3-vector    → ``geometry_msgs/msg/Vector3Stamped`` (``header.stamp`` = simulation time,
  ``header.frame_id`` = the declared frame, ``vector.x/y/z`` in the declared unit);
* simulation time → ``/clock`` as ``rosgraph_msgs/msg/Clock``.

Parameters are not topics: they are stored once per run as MCAP metadata and, in the ROS 2
graph, as ROS parameters of each node.

``docs/topics.md`` is generated from this module (``edtsim topics --markdown``).
"""

from __future__ import annotations

from dataclasses import dataclass

from components.contract import Component, Kind, Signal
from components.registry import component_classes

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

TYPE_FLOAT64 = "std_msgs/msg/Float64"
TYPE_INT32 = "std_msgs/msg/Int32"
TYPE_BOOL = "std_msgs/msg/Bool"
TYPE_VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"


@dataclass(frozen=True)
class TopicSpec:
    """Where one declared output signal travels."""

    component: str
    signal: Signal
    topic: str
    msg_type: str

    @property
    def key(self) -> str:
        """``"component.signal"`` — the name used in summaries, comparisons and FMUs."""
        return f"{self.component}.{self.signal.name}"


def msg_type_for(sig: Signal) -> str:
    if sig.is_vector:
        return TYPE_VECTOR3_STAMPED
    if sig.kind is Kind.BOOLEAN:
        return TYPE_BOOL
    if sig.kind is Kind.INTEGER:
        return TYPE_INT32
    if sig.kind is Kind.REAL:
        return TYPE_FLOAT64
    raise ValueError(f"signal {sig.name} of kind {sig.kind} has no topic type")


def topic_name(component: str, signal: str) -> str:
    return f"/edt/{component}/{signal}"


def topics_for(cls: type[Component]) -> list[TopicSpec]:
    """Topic specs of every output of one component class, in declaration order."""
    return [
        TopicSpec(cls.name, s, topic_name(cls.name, s.name), msg_type_for(s)) for s in cls.output_signals().values()
    ]


def topic_map(classes: dict[str, type[Component]] | None = None) -> list[TopicSpec]:
    """Topic specs of every output of every component, in the default component order."""
    if classes is None:
        classes = component_classes()
    specs: list[TopicSpec] = []
    for cls in classes.values():
        specs.extend(topics_for(cls))
    return specs


def markdown_table(classes: dict[str, type[Component]] | None = None) -> str:
    """The topic map as a Markdown table (for docs/topics.md)."""
    rows = ["| topic | type | unit | frame | description |", "| --- | --- | --- | --- | --- |"]
    rows.append(f"| `{CLOCK_TOPIC}` | `{CLOCK_TYPE}` | s | — | simulation time (log time of every message) |")
    for spec in topic_map(classes):
        s = spec.signal
        rows.append(
            f"| `{spec.topic}` | `{spec.msg_type}` | {s.unit or '—'} | {s.frame or '—'} | {s.description} |"
        )
    return "\n".join(rows) + "\n"
