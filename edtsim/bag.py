"""rosbag2 compatibility: type hashes, the ``rosbag2`` MCAP metadata record, ``metadata.yaml`` v9.

What ``ros2 bag record -s mcap`` (rosbag2 Jazzy/Kilted, ``rosbag2_storage_mcap``) writes and
``ros2 bag info`` / ``ros2 bag play`` read, besides the messages:

* channel metadata ``offered_qos_profiles`` (a YAML list of QoS profiles, version-9 form:
  enum names such as ``keep_last`` / ``reliable``, durations as ``{sec, nsec}``; written by
  :mod:`edtsim.recorder`) and ``topic_type_hash`` (the RIHS01 type-description hash,
  :func:`type_hash`);
* an MCAP metadata record named ``rosbag2`` whose key ``serialized_metadata`` holds the bag
  metadata (:func:`bag_metadata`) as YAML;
* in a bag *directory*, ``metadata.yaml`` = ``{rosbag2_bagfile_information: <the same
  metadata>}`` with ``relative_file_paths`` naming the storage files
  (:func:`write_bag_metadata`).  ``edtsim run --bag`` writes it into the run directory, so
  that the run directory itself is a rosbag2 bag (``ros2 bag info runs/<run>/``); the other
  run files (``summary.json``, ``scenario.yaml``) are ignored by rosbag2.

Type hashes are computed with ``rosbags``' implementation of REP-2011 (RIHS01: SHA-256 of
the canonical JSON type description) from the very ``.msg`` texts embedded in
:mod:`edtwire.msgdefs` (the MCAP schemas), so hash and schema always describe the same type.
The tests check them against the hashes shipped by the installed ROS 2 message packages
(``share/<pkg>/msg/<Type>.json``, ``type_hashes``) and against rosbags' Kilted type store.

``custom_data`` of the bag metadata carries edtsim's identification (``edtsim.*`` keys:
software version, scenario name and digest, run status, time convention), all strings as
rosbag2 requires.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from components.contract import EdtsimError
from edtsim import yamldump
from edtwire.msgdefs import MSG_TEXT

#: rosbag2 metadata version written (Jazzy and later)
BAG_VERSION = 9
#: ROS 2 distribution whose interfaces, QoS serialisation and hashes the files follow
ROS_DISTRO = "kilted"
METADATA_FILE = "metadata.yaml"
STORAGE_IDENTIFIER = "mcap"
#: name and key of the MCAP metadata record rosbag2's MCAP storage plugin reads
ROSBAG2_RECORD = "rosbag2"
SERIALIZED_METADATA = "serialized_metadata"


class BagError(EdtsimError, ValueError):
    """The MCAP file cannot be described as a rosbag2 bag (unreadable, no summary, …)."""


@cache
def _typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # lazy: heavy, only for --bag

    store = get_typestore(Stores.EMPTY)
    types: dict[str, Any] = {}
    for name, text in MSG_TEXT.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


@cache
def type_hash(msg_type: str) -> str:
    """RIHS01 type-description hash (REP-2011) of ``msg_type`` (``pkg/msg/Type``).

    Computed from the ``.msg`` text embedded in :mod:`edtwire.msgdefs`; raises
    :class:`BagError` for a type edtsim does not record.
    """
    store = _typestore()
    if msg_type not in store.fielddefs:
        raise BagError(f"no message definition for {msg_type!r}; known: {sorted(store.fielddefs)}")
    return store.hash_rihs01(msg_type)


@dataclass(frozen=True)
class BagTopic:
    """One topic as rosbag2 lists it in ``topics_with_message_count``."""

    name: str
    type: str
    offered_qos_profiles: tuple[Mapping[str, Any], ...]
    message_count: int
    type_description_hash: str = ""
    serialization_format: str = "cdr"


@dataclass(frozen=True)
class BagInfo:
    """Everything :func:`bag_metadata` needs."""

    file_name: str
    topics: tuple[BagTopic, ...]
    start_ns: int
    end_ns: int
    custom_data: Mapping[str, str] = field(default_factory=dict)

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics)


def bag_metadata(info: BagInfo) -> dict[str, Any]:
    """The rosbag2 ``BagMetadata`` node (version 9), as a plain dict in rosbag2's key order.

    ``starting_time`` is the first log time, ``duration`` = last − first log time (ns), both
    in edtsim's simulation time (see :mod:`edtsim.recorder`).
    """
    count = info.message_count
    start = int(info.start_ns) if count else 0
    duration = max(0, int(info.end_ns) - int(info.start_ns)) if count else 0
    return {
        "version": BAG_VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": [dict(p) for p in t.offered_qos_profiles],
                    "type_description_hash": t.type_description_hash,
                },
                "message_count": int(t.message_count),
            }
            for t in info.topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [info.file_name],
        "files": [
            {
                "path": info.file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        # rosbag2 decodes custom_data as map<string, string>: never null, never non-strings
        "custom_data": {str(k): str(v) for k, v in info.custom_data.items()},
        "ros_distro": ROS_DISTRO,
    }


def dump_yaml(node: Mapping[str, Any]) -> str:
    """rosbag2's YAML text of ``node`` (key order kept; libyaml where it writes the same, :mod:`edtsim.yamldump`)."""
    return yamldump.safe_dump(dict(node), sort_keys=False, default_flow_style=False, width=1000)


def rosbag2_record(info: BagInfo) -> dict[str, str]:
    """Content of the ``rosbag2`` MCAP metadata record (``serialized_metadata`` = YAML)."""
    return {SERIALIZED_METADATA: dump_yaml(bag_metadata(info))}


def metadata_yaml(info: BagInfo) -> str:
    """Text of ``metadata.yaml``."""
    return dump_yaml({"rosbag2_bagfile_information": bag_metadata(info)})


def custom_data(
    software_version: str,
    *,
    scenario: str | None = None,
    scenario_digest: str | None = None,
    status: str | None = None,
    time_convention: str | None = None,
    start: str | None = None,
) -> dict[str, str]:
    """edtsim's ``custom_data`` keys (only those given)."""
    items = {
        "edtsim.software_version": software_version,
        "edtsim.scenario": scenario,
        "edtsim.scenario_digest": scenario_digest,
        "edtsim.start": start,
        "edtsim.run_status": status,
        "edtsim.time_convention": time_convention,
    }
    return {k: str(v) for k, v in items.items() if v is not None}


def info_from_mcap(path: str | Path) -> BagInfo:
    """:class:`BagInfo` of a finalised MCAP file, from its summary section.

    The ``custom_data`` of the file's own ``rosbag2`` record is kept when there is one;
    otherwise it is rebuilt from the ``edtsim`` / ``run`` metadata records.
    """
    from mcap.exceptions import McapError  # lazy: only when checking a bag
    from mcap.reader import make_reader  # lazy: only when checking a bag

    path = Path(path)
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    except (OSError, McapError, ValueError, EOFError) as exc:
        raise BagError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
    if summary is None or summary.statistics is None:
        raise BagError(f"{path}: the MCAP file has no summary section (not finalised?)")
    stats = summary.statistics
    topics = []
    for cid, ch in sorted(summary.channels.items()):
        schema = summary.schemas.get(ch.schema_id)
        qos_text = ch.metadata.get("offered_qos_profiles", "")
        qos = tuple(yaml.safe_load(qos_text) or ()) if qos_text else ()
        topics.append(
            BagTopic(
                name=ch.topic,
                type=schema.name if schema is not None else "",
                offered_qos_profiles=qos,
                message_count=int(stats.channel_message_counts.get(cid, 0)),
                type_description_hash=ch.metadata.get("topic_type_hash", ""),
                serialization_format=ch.message_encoding,
            )
        )
    custom: dict[str, str] = {}
    own = records.get(ROSBAG2_RECORD, {}).get(SERIALIZED_METADATA)
    if own:
        custom = dict((yaml.safe_load(own) or {}).get("custom_data") or {})
    elif "edtsim" in records:
        ed = records["edtsim"]
        custom = custom_data(
            ed.get("software_version", "unknown"),
            scenario=ed.get("scenario"),
            status=records.get("run", {}).get("status"),
            time_convention=ed.get("time_convention"),
            start=ed.get("start"),
        )
    return BagInfo(
        file_name=path.name,
        topics=tuple(topics),
        start_ns=int(stats.message_start_time),
        end_ns=int(stats.message_end_time),
        custom_data=custom,
    )


def write_bag_metadata(mcap_path: str | Path) -> Path:
    """Write ``metadata.yaml`` (version 9) beside ``mcap_path``; return its path.

    The directory holding the MCAP file becomes a rosbag2 bag with that one storage file.
    """
    mcap_path = Path(mcap_path)
    info = info_from_mcap(mcap_path)
    out = mcap_path.parent / METADATA_FILE
    tmp = out.with_suffix(".yaml.tmp")
    tmp.write_text(metadata_yaml(info), encoding="utf-8")
    tmp.replace(out)
    return out


def bag_topics(
    channels: Sequence[tuple[str, str, Sequence[Mapping[str, Any]]]], counts: Mapping[str, int]
) -> tuple[BagTopic, ...]:
    """``(topic, type, qos profiles)`` triples and per-topic counts → :class:`BagTopic` tuple (with hashes)."""
    out = []
    for topic, msg_type, qos in channels:
        try:
            digest = type_hash(msg_type)
        except BagError:
            digest = ""
        out.append(BagTopic(topic, msg_type, tuple(qos), int(counts.get(topic, 0)), digest))
    return tuple(out)
