"""What the Map and 3-D panels of Foxglove show: position, frames and scene markers of a run.

Built from the recorded outputs (positions and frames computed in
:mod:`components.models.geodesy`), every :data:`SCENE_PERIOD_S` of simulated time (every step
if the step is longer), as ROS 2 messages of the recording's profile:

=========================  ============================  ============================================
topic                      type                          content
=========================  ============================  ============================================
``/edt/scene/navsat``      ``sensor_msgs/NavSatFix``     geodetic latitude, longitude (deg) and WGS-84
                                                         height (m) of the vehicle (frame ``orbit``)
``/tf``                    ``tf2_msgs/TFMessage``        ``eci`` → ``earth_fixed`` (rotation Θ about
                                                         Z) and ``eci`` → ``orbit`` (the vehicle:
                                                         x up, y along-track, z orbit normal)
``/edt/scene/markers``     ``visualization_msgs/         the Earth (sphere, ``earth_fixed``), the
                           MarkerArray``                 orbit trail (last orbit, a point every
                                                         :data:`TRAIL_EVERY` samples, ``eci``), the tether
                                                         (a line up from the vehicle, length ×
                                                         :data:`TETHER_SCALE`), B and F_em as arrows
=========================  ============================  ============================================

Positions are in metres; the tether (20 km against an Earth of 6378 km) is drawn
:data:`TETHER_SCALE` times longer, the arrows with a fixed length of :data:`ARROW_M` × |value| /
its largest value so far.  The payloads are serialised by rosbags' CDR serialiser from the
Kilted type store, whose definitions are those of :mod:`edtwire.msgdefs` (same RIHS01 hashes,
``tests/test_bag.py``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence

import numpy as np

from components.constants import R_EARTH
from components.models.geodesy import earth_rotation_quaternion, eci_to_geodetic, orbit_frame, rotation_quaternion
from edtwire import cdr

NAVSAT_TOPIC = "/edt/scene/navsat"
TF_TOPIC = "/tf"
MARKERS_TOPIC = "/edt/scene/markers"
TYPE_NAVSAT = "sensor_msgs/msg/NavSatFix"
TYPE_TF = "tf2_msgs/msg/TFMessage"
TYPE_MARKERS = "visualization_msgs/msg/MarkerArray"
#: (topic, type) of the scene channels, in recording order
SCENE_TOPICS = ((NAVSAT_TOPIC, TYPE_NAVSAT), (TF_TOPIC, TYPE_TF), (MARKERS_TOPIC, TYPE_MARKERS))
#: the outputs the scene is computed from
NEEDS = (
    "orbit.r_eci",
    "orbit.v_eci",
    "orbit.earth_rotation_angle",
    "orbit.orbital_period",
    "environment.b_eci",
    "tether.f_em_eci",
    "tether.length_actual",
)
#: simulated time between two scene samples (s)
SCENE_PERIOD_S = 60.0
#: the orbit trail keeps every TRAIL_EVERY-th scene sample (5 min at 60 s) of the last orbit, and the current one
TRAIL_EVERY = 5
#: the tether is drawn this many times longer than it is
TETHER_SCALE = 50.0
#: length of the B and F_em arrows at their largest value so far (m)
ARROW_M = 1.5e6
FRAME_ECI, FRAME_EARTH, FRAME_ORBIT = "eci", "earth_fixed", "orbit"


def _types():
    from rosbags.typesys import Stores, get_typestore  # lazy: only runs with an orbit record scenes

    return get_typestore(Stores.ROS2_KILTED)


class SceneBuilder:
    """Scene messages of successive samples (keeps the orbit trail and the arrow scales)."""

    def __init__(self, dt_ns: int) -> None:
        self.every = max(1, round(SCENE_PERIOD_S * cdr.NS_PER_S / dt_ns))
        self.every_s = self.every * dt_ns / cdr.NS_PER_S  # simulated s between two scene samples
        self._store = _types()
        self._trail: deque[tuple[float, float, float]] = deque()
        self._samples = 0
        self._b_max = 0.0
        self._f_max = 0.0

    def wanted(self, k: int) -> bool:
        """Whether step ``k`` carries a scene sample."""
        return k % self.every == 0

    def messages(self, t_ns: int, v: Mapping[str, object]) -> list[tuple[str, bytes]]:
        """``(topic, CDR payload)`` of the scene at log time ``t_ns`` from the outputs ``v`` (keys of :data:`NEEDS`).

        Empty when the state has no position or orbit plane (r = 0, v ∥ r, non-finite).
        """
        T = self._store.types
        sec, nanosec = cdr.split_time(t_ns)
        stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

        def header(frame: str):
            return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

        r, vel, theta = v["orbit.r_eci"], v["orbit.v_eci"], float(v["orbit.earth_rotation_angle"])
        if not _drawable(r, vel):
            return []  # no position or no orbit plane (r = 0, v ∥ r, NaN): nothing to show
        lat, lon, h = eci_to_geodetic(r, theta)
        navsat = T[TYPE_NAVSAT](
            header=header(FRAME_ORBIT),
            status=T["sensor_msgs/msg/NavSatStatus"](status=0, service=0),
            latitude=math.degrees(lat),
            longitude=math.degrees(lon),
            altitude=h,
            position_covariance=np.zeros(9),
            position_covariance_type=0,
        )
        axes = orbit_frame(r, vel)
        q_orbit = rotation_quaternion(*axes)
        tf = T[TYPE_TF](
            transforms=[
                self._transform(header(FRAME_ECI), FRAME_EARTH, (0.0, 0.0, 0.0), earth_rotation_quaternion(theta)),
                self._transform(header(FRAME_ECI), FRAME_ORBIT, r, q_orbit),
            ]
        )
        period = float(v["orbit.orbital_period"])
        here = tuple(float(c) for c in r)
        if self._samples % TRAIL_EVERY == 0:
            self._trail.append(here)
        self._samples += 1
        while len(self._trail) > 1 and (len(self._trail) - 1) * TRAIL_EVERY * self.every_s > period:
            self._trail.popleft()
        b, f = v["environment.b_eci"], v["tether.f_em_eci"]
        self._b_max = max(self._b_max, _norm(b))
        self._f_max = max(self._f_max, _norm(f))
        length = float(v["tether.length_actual"]) * TETHER_SCALE
        markers = [
            self._marker(header(FRAME_EARTH), "earth", 2, (0.0, 0.0, 0.0), (2 * R_EARTH,) * 3, (0.2, 0.4, 0.8, 0.6)),
            self._marker(
                header(FRAME_ECI), "orbit trail", 4, None, (2e4, 0, 0), (1.0, 1.0, 1.0, 0.8), [*self._trail, here]
            ),
            self._marker(
                header(FRAME_ORBIT), "tether", 4, None, (1e4, 0, 0), (1.0, 0.8, 0.2, 1.0), [(0, 0, 0), (length, 0, 0)]
            ),
            self._arrow(header(FRAME_ECI), "B", r, b, self._b_max, (0.2, 0.9, 0.3, 1.0)),
            self._arrow(header(FRAME_ECI), "F_em", r, f, self._f_max, (0.9, 0.2, 0.2, 1.0)),
        ]
        serialize = self._store.serialize_cdr
        return [
            (NAVSAT_TOPIC, bytes(serialize(navsat, TYPE_NAVSAT))),
            (TF_TOPIC, bytes(serialize(tf, TYPE_TF))),
            (MARKERS_TOPIC, bytes(serialize(T[TYPE_MARKERS](markers=markers), TYPE_MARKERS))),
        ]

    def _transform(self, header, child: str, translation, q):
        T = self._store.types
        return T["geometry_msgs/msg/TransformStamped"](
            header=header,
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](
                    x=float(translation[0]), y=float(translation[1]), z=float(translation[2])
                ),
                rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
            ),
        )

    def _arrow(self, header, ns: str, origin, vector, largest: float, color):
        n = _norm(vector)
        scale = ARROW_M / largest if largest > 0 else 0.0
        tip = tuple(float(o) + scale * float(c) for o, c in zip(origin, vector))
        start = tuple(float(o) for o in origin)
        alpha = color if n > 0 else (*color[:3], 0.0)
        return self._marker(header, ns, 0, None, (3e4, 6e4, 1e5), alpha, [start, tip])

    def _marker(self, header, ns: str, kind: int, position, scale, color, points: Sequence = ()):
        T = self._store.types
        pos = position or (0.0, 0.0, 0.0)
        return T["visualization_msgs/msg/Marker"](
            header=header,
            ns=ns,
            id=0,
            type=kind,
            action=0,
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=pos[0], y=pos[1], z=pos[2]),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            scale=T["geometry_msgs/msg/Vector3"](x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
            color=T["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=color[3]),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=[T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points],
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](header=header, format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False,
        )


def _drawable(r, v) -> bool:
    h = (r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0])
    return all(math.isfinite(float(c)) for c in (*r, *v)) and _norm(r) > 0.0 and _norm(h) > 0.0


def _norm(v) -> float:
    return math.sqrt(sum(float(c) * float(c) for c in v))
