"""What the Map and 3-D panels show (edtsim.scene) and the shipped Foxglove layout.

The scene channels decode with rosbags and with mcap + mcap_ros2; the position agrees with the
orbit's own latitude, longitude and altitude; the transforms are rotations that carry the
inertial axes to the Earth-fixed and orbit frames; the markers hold the Earth, the orbit trail,
the (scaled) tether and the two arrows; every topic of the layout exists in a baseline recording.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from components.contract import NS_PER_S
from components.models.geodesy import geodetic_to_geocentric, orbit_frame, rotation_quaternion
from edtsim import scene
from edtsim.replay import Recording
from edtsim.runner import run_scenario
from edtsim.scenario import find_scenario, load_scenario
from edtwire import cdr

S = NS_PER_S
LAYOUT = Path(__file__).resolve().parent.parent / "docs" / "foxglove" / "edtsim-layout.json"


@pytest.fixture(scope="module")
def baseline(tmp_path_factory) -> Path:
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=1800"])
    out = tmp_path_factory.mktemp("scene") / "run"
    run_scenario(sc, out)
    return out / "run.mcap"


def decoded(path: Path, topics) -> dict[str, list]:
    out: dict[str, list] = {t: [] for t in topics}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for _, channel, message, msg in reader.iter_decoded_messages(topics=list(topics), log_time_order=True):
            out[channel.topic].append((message.log_time, msg))
    return out


def rotate(q, v):
    """v rotated by the unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    return 2 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * v + 2 * w * np.cross(u, v)


def test_scene_channels_every_period_decoded_by_both_readers(baseline):
    topics = [t for t, _ in scene.SCENE_TOPICS]
    via_mcap = decoded(baseline, topics)
    rec = Recording(baseline)
    for topic, msg_type in scene.SCENE_TOPICS:
        assert rec.topics[topic].msg_type == msg_type
        times = [t - rec.log_offset_ns for t, _ in via_mcap[topic]]
        assert times == [k * 60 * S for k in range(31)], topic  # every 60 s of simulated time, t = 0 … 1800 s
    with AnyReader([baseline], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections if c.topic in topics]
        counts: dict[str, int] = {}
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    assert counts == {t: 31 for t in topics}


def test_navsat_position_is_the_orbit_position(baseline):
    rec = Recording(baseline)
    fixes = decoded(baseline, [scene.NAVSAT_TOPIC])[scene.NAVSAT_TOPIC]
    lat_c, lon, alt = (rec.signal(k) for k in ("orbit.latitude", "orbit.longitude", "orbit.altitude"))
    r_earth = 6378.137e3
    for t, fix in fixes:
        i = int(np.searchsorted(lat_c.t_ns, t - rec.log_offset_ns))
        assert fix.header.frame_id == "orbit" and fix.header.stamp.sec * S + fix.header.stamp.nanosec == t
        # geodetic → geocentric reproduces the orbit's geocentric latitude and radius
        lat_back, r_back = geodetic_to_geocentric(math.radians(fix.latitude), fix.altitude)
        assert lat_back == pytest.approx(lat_c.values[i], abs=1e-9)
        assert r_back == pytest.approx(alt.values[i] + r_earth, rel=1e-9)
        assert math.radians(fix.longitude) == pytest.approx(lon.values[i], abs=1e-9)


def test_transforms_carry_the_inertial_axes_to_the_earth_fixed_and_orbit_frames(baseline):
    rec = Recording(baseline)
    r, v, theta = (rec.signal(k) for k in ("orbit.r_eci", "orbit.v_eci", "orbit.earth_rotation_angle"))
    for t, msg in decoded(baseline, [scene.TF_TOPIC])[scene.TF_TOPIC]:
        i = int(np.searchsorted(r.t_ns, t - rec.log_offset_ns))
        earth, orbit = msg.transforms
        assert (earth.header.frame_id, earth.child_frame_id) == ("eci", "earth_fixed")
        assert (orbit.header.frame_id, orbit.child_frame_id) == ("eci", "orbit")
        q = earth.transform.rotation
        # Greenwich (x of the Earth-fixed frame) is at angle Θ from the inertial x axis
        x_ef = rotate((q.x, q.y, q.z, q.w), (1, 0, 0))
        assert math.atan2(x_ef[1], x_ef[0]) % (2 * math.pi) == pytest.approx(theta.values[i] % (2 * math.pi), abs=1e-12)
        tr = orbit.transform
        assert (tr.translation.x, tr.translation.y, tr.translation.z) == tuple(r.values[i])
        qo = (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w)
        assert math.fsum(c * c for c in qo) == pytest.approx(1.0, abs=1e-12)
        axes = orbit_frame(tuple(r.values[i]), tuple(v.values[i]))
        for unit, axis in zip(np.eye(3), axes):
            assert np.allclose(rotate(qo, unit), axis, atol=1e-12)  # x up, y along-track, z orbit normal


def test_rotation_quaternion_of_every_branch():
    rng = np.random.default_rng(11)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        cols = [rotate(q, e) for e in np.eye(3)]
        got = np.array(rotation_quaternion(*(tuple(c) for c in cols)))
        assert np.allclose(got, q, atol=1e-12) or np.allclose(got, -q, atol=1e-12)


def test_markers_earth_trail_tether_and_arrows(baseline):
    rec = Recording(baseline)
    length = rec.signal("tether.length_actual")
    msgs = decoded(baseline, [scene.MARKERS_TOPIC])[scene.MARKERS_TOPIC]
    for n, (t, msg) in enumerate(msgs):
        by_ns = {m.ns: m for m in msg.markers}
        assert list(by_ns) == ["earth", "orbit trail", "tether", "B", "F_em"]
        assert by_ns["earth"].type == 2 and by_ns["earth"].scale.x == pytest.approx(2 * 6378.137e3)
        assert len(by_ns["orbit trail"].points) == n // scene.TRAIL_EVERY + 2  # every 5th sample, and the vehicle
        tether = by_ns["tether"]
        assert tether.header.frame_id == "orbit" and tether.type == 4
        i = int(np.searchsorted(length.t_ns, t - rec.log_offset_ns))
        assert tether.points[1].x == pytest.approx(length.values[i] * scene.TETHER_SCALE)
        for arrow in (by_ns["B"], by_ns["F_em"]):
            assert arrow.type == 0 and len(arrow.points) == 2 and arrow.header.frame_id == "eci"


def layout_topics(node) -> set[str]:
    """Every topic a Foxglove layout refers to (message paths ``/topic.field`` and topic settings)."""
    found: set[str] = set()
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "topics" and isinstance(value, dict):
                found |= set(value)
            elif key == "value" and isinstance(value, str) and value.startswith("/"):
                found.add(value.split(".")[0])
            elif key == "topicColors":
                found |= set(value)
            else:
                found |= layout_topics(value)
    elif isinstance(node, list):
        for item in node:
            found |= layout_topics(item)
    return found


def panel_ids(tree) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    return panel_ids(tree["first"]) + panel_ids(tree["second"])


def test_the_foxglove_layout_refers_to_recorded_topics_only(baseline):
    doc = json.loads(LAYOUT.read_text(encoding="utf-8"))
    assert set(doc) >= {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"}
    ids = panel_ids(doc["layout"])
    assert sorted(ids) == sorted(doc["configById"])  # every panel placed once, every placed panel configured
    kinds = {i.split("!")[0] for i in ids}
    assert kinds == {"3D", "map", "Plot"}
    plots = {doc["configById"][i]["title"] for i in ids if i.startswith("Plot!")}
    assert plots == {"Power [W]", "Current [A]", "Induced voltage [V]", "Tether temperature [K]", "State of charge [1]"}
    topics = layout_topics(doc["configById"])
    recorded = set(Recording(baseline).topics)
    assert topics - recorded == set(), f"layout topics not in a baseline recording: {topics - recorded}"
    assert {scene.NAVSAT_TOPIC, scene.MARKERS_TOPIC, scene.TF_TOPIC} <= topics


def rosbags_scene(data) -> list[bytes]:
    """The reference: the same scene serialised by rosbags from its Kilted message classes."""
    ts = get_typestore(Stores.ROS2_KILTED)
    T = ts.types

    def header(stamp, frame):
        return T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]), frame_id=frame
        )

    def vec(name, *xyz):
        return T[name](**dict(zip("xyzw", xyz)))

    navsat, tf, markers = data
    stamp, frame, lat, lon, alt = navsat
    fix = T[scene.TYPE_NAVSAT](
        header=header(stamp, frame),
        status=T["sensor_msgs/msg/NavSatStatus"](status=0, service=0),
        latitude=lat,
        longitude=lon,
        altitude=alt,
        position_covariance=np.zeros(9),
        position_covariance_type=0,
    )
    transforms = [
        T["geometry_msgs/msg/TransformStamped"](
            header=header(st, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=vec("geometry_msgs/msg/Vector3", *t), rotation=vec("geometry_msgs/msg/Quaternion", *q)
            ),
        )
        for st, parent, child, t, q in tf
    ]
    marks = [
        T["visualization_msgs/msg/Marker"](
            header=header(st, frame),
            ns=ns,
            id=0,
            type=kind,
            action=0,
            pose=T["geometry_msgs/msg/Pose"](
                position=vec("geometry_msgs/msg/Point", *pos),
                orientation=vec("geometry_msgs/msg/Quaternion", 0, 0, 0, 1.0),
            ),
            scale=vec("geometry_msgs/msg/Vector3", *scale),
            color=T["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=color[3]),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=[vec("geometry_msgs/msg/Point", *p) for p in points],
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](
                header=header(st, frame), format="", data=np.zeros(0, np.uint8)
            ),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False,
        )
        for st, frame, ns, kind, pos, scale, color, points in markers
    ]
    return [
        bytes(ts.serialize_cdr(fix, scene.TYPE_NAVSAT)),
        bytes(ts.serialize_cdr(T[scene.TYPE_TF](transforms=transforms), scene.TYPE_TF)),
        bytes(ts.serialize_cdr(T[scene.TYPE_MARKERS](markers=marks), scene.TYPE_MARKERS)),
    ]


def baseline_scene_samples(baseline, every: int):
    """``(step, scene data)`` of every ``every``-th step of the baseline recording, as a run builds them."""
    rec = Recording(baseline)
    cols = {k: rec.signal(k).values for k in scene.NEEDS}
    builder = scene.SceneBuilder(10 * S)
    for i in range(0, len(cols["orbit.r_eci"]), every):
        values = {k: (tuple(v[i]) if np.ndim(v[i]) else float(v[i])) for k, v in cols.items()}
        yield i, builder.sample(rec.log_offset_ns + i * 10 * S, values)


def test_scene_payloads_are_byte_for_byte_rosbags(baseline):
    for i, data in baseline_scene_samples(baseline, 7):
        ours = [scene.encode(t, d) for (_, t), d in zip(scene.SCENE_TOPICS, data)]
        assert ours == rosbags_scene(data), i


def test_the_one_pack_encoder_writes_the_reference_bytes(baseline):
    """encode_fast (one struct pack per message shape) against encode (field by field), on the
    baseline's scene samples and on random ones of other shapes: trail lengths, frames, names."""
    for i, data in baseline_scene_samples(baseline, 3):
        for (_, t), d in zip(scene.SCENE_TOPICS, data):
            assert scene.encode_fast(t, d) == scene.encode(t, d), (i, t)
    rng = np.random.default_rng(7)

    def vec(n):
        return tuple(float(x) for x in rng.normal(size=n) * 10.0 ** rng.integers(-6, 7))

    for _ in range(200):
        stamp = (int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9)))
        name = "x" * int(rng.integers(0, 9))
        navsat = (stamp, name, *vec(3))
        tf = [(stamp, name, "c" * int(rng.integers(0, 5)), vec(3), vec(4)) for _ in range(int(rng.integers(0, 4)))]
        markers = [
            (stamp, name, "n" * int(rng.integers(0, 6)), int(rng.integers(0, 12)), vec(3), vec(3), vec(4),
             [vec(3) for _ in range(int(rng.integers(0, 30)))])
            for _ in range(int(rng.integers(0, 6)))
        ]  # fmt: skip
        for t, d in ((scene.TYPE_NAVSAT, navsat), (scene.TYPE_TF, tf), (scene.TYPE_MARKERS, markers)):
            assert scene.encode_fast(t, d) == scene.encode(t, d)
    with pytest.raises(cdr.CdrError, match="no scene encoder"):
        scene.encode_fast("std_msgs/msg/String", "x")
