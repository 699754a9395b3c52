"""Watching a run live: the recording's channels served over the Foxglove WebSocket protocol.

``edtsim run … --live [PORT]`` adds a :class:`LiveObserver` to the run (closed when the
command ends, after every run of a design point); ``edtsim replay
RUN.mcap --live [PORT]`` calls :func:`serve_recording`.  Both serve, with ``foxglove-sdk``
(:func:`foxglove.start_server`, its own :class:`foxglove.Context`), on ``127.0.0.1`` only, the
channels of ``run.mcap``: ``/clock``, ``/edt/sim_time``, every signal, and the scene channels
(:mod:`edtsim.scene`), as CDR with their ``ros2msg`` schemas, each message with its log time
(UTC, as in the recording).  Foxglove (``Open connection → ws://127.0.0.1:PORT``) or any
client of the ``foxglove.websocket.v1`` subprotocol subscribes to the channels it wants.

The run goes at its own pace; ``rate`` R > 0 throttles it (or the replay) to R × real time:
simulated second t is sent (t − t_first)/R wall seconds after the first.  A port that is in
use is a :class:`LiveError` before the first step.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from typing import Any

from components.contract import NS_PER_S, EdtsimError
from edtsim import scene
from edtsim.recorder import SIM_TIME_TOPIC, log_time_offset_ns
from edtsim.replay import Recording
from edtsim.runtypes import Observer, RunMeta, RunStatus
from edtwire import cdr
from edtwire.msgdefs import full_definition
from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, TYPE_FLOAT64, topic_map

HOST = "127.0.0.1"
DEFAULT_PORT = 8765


class LiveError(EdtsimError, ValueError):
    """The live view cannot be served (port in use, bad port or rate)."""


class LiveServer:
    """A Foxglove WebSocket server on 127.0.0.1 with CDR channels; :meth:`stop` when done."""

    def __init__(self, port: int = DEFAULT_PORT, rate: float | None = None) -> None:
        import foxglove  # lazy: optional dependency (the live view only)

        if not 0 <= int(port) <= 65535:
            raise LiveError(f"--live {port}: a TCP port is in [1, 65535] (0: any free port)")
        if rate is not None and not rate > 0:
            raise LiveError(f"--rate {rate}: give a real-time factor > 0")
        self._foxglove = foxglove
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name="edtsim", host=HOST, port=int(port), context=self._context)
        except RuntimeError as exc:
            why = "is in use" if "in use" in str(exc) else "cannot be opened"
            raise LiveError(f"--live {port}: port {port} on {HOST} {why} ({exc}); give another port") from None
        self.port = self._server.port
        self.rate = rate
        self._channels: dict[str, Any] = {}
        self._wall0: float | None = None
        self._t_first: int | None = None

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.port}"

    def channel(self, topic: str, schema_name: str, schema_data: bytes, encoding: str = "ros2msg") -> None:
        """Advertise ``topic`` (CDR messages of the ROS 2 type ``schema_name``)."""
        fg = self._foxglove
        if topic in self._channels:  # a later run of the same session (a design point's iterations)
            self._channels.pop(topic).close()
        schema = fg.Schema(name=schema_name, encoding=encoding, data=schema_data)
        self._channels[topic] = fg.Channel(topic, schema=schema, message_encoding="cdr", context=self._context)

    def pace(self, log_time_ns: int) -> None:
        """Wait until ``log_time_ns`` is due at :attr:`rate` × real time (no wait without a rate)."""
        if self.rate is None:
            return
        if self._t_first is None:
            self._t_first, self._wall0 = log_time_ns, time.perf_counter()
            return
        pause = self._wall0 + (log_time_ns - self._t_first) / NS_PER_S / self.rate - time.perf_counter()
        if pause > 0:
            time.sleep(pause)

    def restart_pacing(self) -> None:
        """The next message starts the real-time clock again (a replay loop)."""
        self._t_first = None

    def send(self, topic: str, payload: bytes, log_time_ns: int) -> None:
        self._channels[topic].log(payload, log_time=int(log_time_ns))

    def stop(self) -> None:
        for ch in self._channels.values():
            ch.close()
        self._server.stop()


class LiveObserver(Observer):
    """Serves every sample of the run as it is computed (the channels of the recorder)."""

    name = "live"

    def __init__(self, port: int = DEFAULT_PORT, rate: float | None = None) -> None:
        self.server = LiveServer(port, rate)  # before the run: a port in use stops it at once

    def on_start(self, meta: RunMeta) -> None:
        sc = meta.scenario
        self.offset_ns = log_time_offset_ns(sc.epoch_unix) if sc is not None else 0
        srv = self.server
        srv.channel(CLOCK_TOPIC, CLOCK_TYPE, full_definition(CLOCK_TYPE).encode())
        srv.channel(SIM_TIME_TOPIC, TYPE_FLOAT64, full_definition(TYPE_FLOAT64).encode())
        self._specs = [s for s in topic_map(meta.classes) if s.key in meta.output_keys]
        for s in self._specs:
            srv.channel(s.topic, s.msg_type, full_definition(s.msg_type).encode())
        self._scene = None
        if all(k in meta.output_keys for k in scene.NEEDS):
            self._scene = scene.SceneBuilder(meta.dt_ns)
            for topic, msg_type in scene.SCENE_TOPICS:
                srv.channel(topic, msg_type, full_definition(msg_type).encode())

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        srv = self.server
        t = self.offset_ns + t_ns
        srv.pace(t)
        srv.send(CLOCK_TOPIC, cdr.serialize_clock(t), t)
        srv.send(SIM_TIME_TOPIC, cdr.serialize_float64(t_ns / NS_PER_S), t)
        for s in self._specs:
            srv.send(s.topic, cdr.serialize(s.msg_type, t, values[s.key], s.signal.frame), t)
        if self._scene is not None and self._scene.wanted(k):
            for topic, payload in self._scene.messages(t, {key: values[key] for key in scene.NEEDS}):
                srv.send(topic, payload, t)

    def on_end(self, status: RunStatus) -> None:
        """The server stays up for a following run (a design point runs several); :meth:`close` stops it."""

    def close(self) -> None:
        self.server.stop()


def serve_recording(
    recording: Recording,
    server: LiveServer,
    topics: Iterable[str] | None = None,
    start_s: float | None = None,
    end_s: float | None = None,
) -> int:
    """Send the recording's messages (log-time order) to ``server``'s clients; the number sent."""
    chosen = recording.select(topics)
    for t in chosen:
        name, encoding, data = recording.schema(t)
        server.channel(t, name, data, encoding)
    off = recording.log_offset_ns
    start_ns = None if start_s is None else off + int(round(start_s * NS_PER_S))
    end_ns = None if end_s is None else off + int(round(end_s * NS_PER_S))
    n = 0
    for topic, t_ns, data in recording.messages(chosen, start_ns, end_ns):
        server.pace(t_ns)
        server.send(topic, data, t_ns)
        n += 1
    return n
