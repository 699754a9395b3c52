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

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from components.contract import EdtsimError
from edtsim import yamldump
from edtwire.msgdefs import MSG_TEXT, full_definition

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
    :class:`BagError` for a type edtsim does not record.  The hashes of the embedded texts are
    known (:data:`KNOWN_TYPE_HASHES`, checked against rosbags by ``tests/test_bag.py``): a run
    then needs neither rosbags nor its type store (0.1 s); a text that changed is hashed anew.
    """
    known = KNOWN_TYPE_HASHES.get(msg_type)
    if known is not None and msg_type in MSG_TEXT and known[0] == _definition_digest(msg_type):
        return known[1]
    return computed_type_hash(msg_type)


def _definition_digest(msg_type: str) -> str:
    return hashlib.sha256(full_definition(msg_type).encode()).hexdigest()[:16]


def computed_type_hash(msg_type: str) -> str:
    """:func:`type_hash` computed with rosbags' REP-2011 implementation from the embedded text."""
    store = _typestore()
    if msg_type not in store.fielddefs:
        raise BagError(f"no message definition for {msg_type!r}; known: {sorted(store.fielddefs)}")
    return store.hash_rihs01(msg_type)


#: ``type → (first 16 hex digits of the SHA-256 of its full definition, RIHS01 hash)`` of the
#: embedded message texts (:func:`type_hash`)
KNOWN_TYPE_HASHES: dict[str, tuple[str, str]] = {
    "builtin_interfaces/msg/Duration": (
        "6166c56092158cd9",
        "RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b",
    ),
    "builtin_interfaces/msg/Time": (
        "9420448e5944eea8",
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
    ),
    "geometry_msgs/msg/Point": (
        "eb4c07e591cf0269",
        "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
    ),
    "geometry_msgs/msg/Pose": (
        "c7ef6182cacaf9a3",
        "RIHS01_d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa",
    ),
    "geometry_msgs/msg/Quaternion": (
        "298495eb67a13964",
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
    ),
    "geometry_msgs/msg/Transform": (
        "928482aded45951a",
        "RIHS01_beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc",
    ),
    "geometry_msgs/msg/TransformStamped": (
        "a19bcfb923fd4b5d",
        "RIHS01_0a241f87d04668d94099cbb5ba11691d5ad32c2f29682e4eb5653424bd275206",
    ),
    "geometry_msgs/msg/Vector3": (
        "d8b9ea9aad1f424f",
        "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
    ),
    "geometry_msgs/msg/Vector3Stamped": (
        "5d2c00830070e59b",
        "RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a",
    ),
    "rosgraph_msgs/msg/Clock": (
        "39098dc16102124c",
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    "sensor_msgs/msg/CompressedImage": (
        "0bf82d95466c67d5",
        "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
    ),
    "sensor_msgs/msg/NavSatFix": (
        "725ae7298e4e8841",
        "RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404",
    ),
    "sensor_msgs/msg/NavSatStatus": (
        "f41663c70f192cfb",
        "RIHS01_d1ed3befa628e09571bd273b888ba1c1fd187c9a5e0006b385d7e5e9095a3204",
    ),
    "std_msgs/msg/Bool": (
        "d989b95f2ba14d15",
        "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9",
    ),
    "std_msgs/msg/ColorRGBA": (
        "6a2ce596d968f23d",
        "RIHS01_77a7a5b9ae477306097665106e0413ba74440245b1f3d0c6d6405fe5c7813fe8",
    ),
    "std_msgs/msg/Float64": (
        "b319b310779a5bc2",
        "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a",
    ),
    "std_msgs/msg/Header": (
        "5d7a9e9acbfa53ed",
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    ),
    "std_msgs/msg/Int32": (
        "4614a6d0154436fb",
        "RIHS01_b6578ded3c58c626cfe8d1a6fb6e04f706f97e9f03d2727c9ff4e74b1cef0deb",
    ),
    "tf2_msgs/msg/TFMessage": (
        "f105b0dadf8a9328",
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    ),
    "visualization_msgs/msg/Marker": (
        "67618c0099342567",
        "RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0",
    ),
    "visualization_msgs/msg/MarkerArray": (
        "d3de5c62596a2cf5",
        "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    ),
    "visualization_msgs/msg/MeshFile": (
        "6c5393590d3765a6",
        "RIHS01_7710ece15a148fb7c9b546364cfb215bb06098087bd6394fe5b73a493508f8c4",
    ),
    "visualization_msgs/msg/UVCoordinate": (
        "544f2580cfb42e1e",
        "RIHS01_f27f7ed21fe360c6066944f856b801a0c0d1e94e815b6886444b42d90b196a26",
    ),
}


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
