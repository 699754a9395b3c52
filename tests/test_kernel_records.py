"""The compiled records kernel (edtsim/kernels/records.pyx) against the recorder's pure NumPy path, byte for byte.

* Random chunks of rows with odd values (int32 limits, bools and ints where floats are
  declared, NaN, ±inf, −0.0, subnormals, vectors as tuples and lists): the kernel's records
  equal :meth:`McapRecorder._block_records` (the pure path) byte for byte.
* Values the kernel does not encode (an int beyond int32 or beyond 2**53 in a float channel,
  a NumPy scalar, a string, a vector of two numbers): it declines, and the recorder's files
  and errors are the pure path's.
* Whole files: a short baseline run (scene channels included) written with the kernel, with the
  pure path and with the library's ``add_message`` (``vectorised=False``) is the same file;
  so is a run stopped mid-chunk by a failing component; rosbags reads the kernel's file.
"""

from __future__ import annotations

import math
import os
import random
import re
import time
from types import SimpleNamespace

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from toys import Acc, Alg, Faulty, Signals

from components.contract import NS_PER_S
from edtsim import kernels, recorder, scene
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import McapRecorder
from edtsim.runtypes import CollectingObserver, RunError, RunStatus
from edtsim.scenario import find_scenario, load_scenario
from edtsim.transports.inprocess import InProcessHandle
from edtwire import cdr
from edtwire.topics import TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32

S = NS_PER_S
_K = kernels.load("records")
needs_kernel = pytest.mark.skipif(recorder._RECORDS is None, reason=f"records kernel: {kernels.status()['records']}")  # noqa: SLF001


def test_the_kernel_is_compiled_in_ci():
    if os.environ.get("CI"):
        assert _K is not None, kernels.status()["records"]


class Spy:
    """The kernel module, its encoders counting what :meth:`Encoder.row` answered (True: written, False: declined)."""

    def __init__(self, module) -> None:
        self.module = module
        self.answers: list[bool] = []

    def __getattr__(self, name):
        return getattr(self.module, name)

    def Encoder(self, *args):  # noqa: N802 — stands for the class
        return SpyEncoder(self.module.Encoder(*args), self.answers)


class SpyEncoder:
    def __init__(self, encoder, answers: list[bool]) -> None:
        self.encoder, self.answers = encoder, answers

    @property
    def count(self) -> int:
        return self.encoder.count

    def row(self, *args) -> int:
        answer = self.encoder.row(*args)
        self.answers.append(bool(answer))
        return answer

    def reset(self):
        return self.encoder.reset()


@pytest.fixture
def spy(monkeypatch):
    if recorder._RECORDS is None:  # noqa: SLF001
        pytest.skip(f"records kernel: {kernels.status()['records']}")
    spy = Spy(recorder._RECORDS)  # noqa: SLF001
    monkeypatch.setattr(recorder, "_RECORDS", spy)
    monkeypatch.setattr(time, "time_ns", lambda: 1_700_000_000 * S)  # attachments' create time: comparable files
    return spy


#: how the replayed runs ended (in the run metadata of both files alike)
STATUS = RunStatus("completed", 10, 100 * S, 0.5)


def toy_meta():
    """RunMeta of the toy components: every value kind (float, int, bool, vectors in two frames)."""
    hs = {"sig": InProcessHandle(Signals()), "acc": InProcessHandle(Acc()), "alg": InProcessHandle(Alg())}
    return Orchestrator(hs, dt_ns=10 * S, n_steps=1000).meta


FLOATS = [0.0, -0.0, math.nan, -math.nan, math.inf, -math.inf, 5e-324, -1e-300, 1.7976931348623157e308, 0.1]
FLOATS += [3, -(2**53), 2**53, True, False, 0]  # what np.asarray(..., float64) converts exactly too
INTS = [cdr.INT32_MIN, cdr.INT32_MAX, 0, -1, 1, True, False, 2**31 - 2, -(2**31) + 1]


def odd_value(rng: random.Random, msg_type: str):
    if msg_type == TYPE_FLOAT64:
        return rng.choice(FLOATS) if rng.random() < 0.5 else rng.uniform(-1e9, 1e9)
    if msg_type == TYPE_INT32:
        return rng.choice(INTS) if rng.random() < 0.5 else rng.randint(cdr.INT32_MIN, cdr.INT32_MAX)
    if msg_type == TYPE_BOOL:
        return rng.random() < 0.5
    vector = [odd_value(rng, TYPE_FLOAT64) for _ in range(3)]
    return vector if rng.random() < 0.3 else tuple(vector)


def odd_rows(types: list[str], rng: random.Random, n: int, k0: int = 0) -> list:
    """``(k, t_ns, row)`` of odd values of the message types ``types``; times on and off the 10 s grid."""
    rows = []
    t0 = rng.choice([0, rng.randint(0, 10**17)])
    for k in range(k0, k0 + n):
        t = t0 + (k - k0) * 10 * S + rng.choice([0, rng.randint(0, S - 1)])
        rows.append((k, t, tuple(odd_value(rng, msg_type) for msg_type in types)))
    return rows


def output_types(meta) -> list[str]:
    """The message type of each output, in the order of the orchestrator's rows."""
    rec = McapRecorder(os.devnull)
    rec.on_start(meta)
    types = {p.key: p.msg_type for p in rec._value_plans}  # noqa: SLF001
    rec.on_end(STATUS)
    return [types[key] for key in meta.output_keys]


@needs_kernel
@pytest.mark.parametrize("offset_ns", [0, 1_748_781_000 * S])
def test_kernel_records_equal_the_pure_paths_for_odd_values(tmp_path, offset_ns):
    rec = McapRecorder(tmp_path / "run.mcap")
    rec.on_start(toy_meta())
    rec.offset_ns = offset_ns
    rng = random.Random(offset_ns + 1)
    types = [p.msg_type for p in rec._value_plans]  # noqa: SLF001
    tables = rec._kernel_tables(rec._plans)  # noqa: SLF001
    for trial in range(60):
        n = rng.randint(1, 40)
        k0 = rng.choice([0, 2**32 - 5, rng.randint(0, 10**6)])  # sequence numbers wrap at 2**32
        rows = odd_rows(types, rng, n, k0)
        image = np.repeat(rec._template, n).view(np.uint8)  # noqa: SLF001
        times = np.empty(n, dtype=np.int64)
        encoder = recorder._RECORDS.Encoder(image, times, offset_ns, rec._step_size, n, *tables, 0, ())  # noqa: SLF001
        assert [encoder.row(*r) for r in rows] == list(range(1, n + 1)), trial
        assert encoder.row(*rows[0]) == 0  # full
        ts = np.fromiter((r[1] for r in rows), dtype=np.int64, count=n) + np.int64(offset_ns)
        assert encoder.count == n and times.tolist() == ts.tolist()
        assert image.tobytes() == rec._block_records(rows, ts), trial  # noqa: SLF001
        assert rec._written_rows(0) == []  # noqa: SLF001
    rec.on_end(STATUS)


def replay(path, meta, rows, status, *, chunk_size=1500, vectorised=True):
    """The recorder fed ``rows`` as the orchestrator feeds it: an error ends the rows, then ``on_end``."""
    rec = McapRecorder(path, chunk_size=chunk_size, vectorised=vectorised)
    rec.on_start(meta)
    error = None
    try:
        for k, t, row in rows:
            rec.on_row(k, t, row)
    except Exception as exc:  # noqa: BLE001 — compared between the paths
        error = f"{type(exc).__name__}: {exc}"
    rec.on_end(status)
    return path.read_bytes(), error


def both_paths(tmp_path, monkeypatch, spy, meta, rows, status, **kw):
    """(kernel file, kernel error), (pure file, pure error)."""
    kernel = replay(tmp_path / "kernel" / "run.mcap", meta, rows, status, **kw)
    monkeypatch.setattr(recorder, "_RECORDS", None)
    pure = replay(tmp_path / "pure" / "run.mcap", meta, rows, status, **kw)
    monkeypatch.setattr(recorder, "_RECORDS", spy)
    return kernel, pure


def test_files_with_odd_values_are_the_pure_paths(tmp_path, monkeypatch, spy):
    meta = toy_meta()
    rows = odd_rows(output_types(meta), random.Random(7), 300)
    (kernel, k_error), (pure, p_error) = both_paths(tmp_path, monkeypatch, spy, meta, rows, STATUS)
    assert k_error is None and p_error is None
    assert kernel == pure
    assert len(spy.answers) > 5 and all(spy.answers)


@pytest.mark.parametrize(
    ("key", "value", "error"),
    [
        ("sig.n", 2**31, r"ValueError: recorder: sig\.n does not fit std_msgs/Int32"),
        ("sig.n", cdr.INT32_MIN - 1, r"ValueError: recorder: sig\.n does not fit std_msgs/Int32"),
        ("sig.n", 2**70, r"OverflowError"),
        ("sig.n", 2.5, None),  # NumPy's int64 conversion decides (the kernel declines)
        ("sig.r", 2**53 + 1, None),  # rounded by NumPy, not by the kernel
        ("sig.r", np.float64(0.25), None),
        ("sig.r", "0.5", None),
        ("sig.flag", 2, None),
        ("sig.v_eci", (1.0, 2.0), r"ValueError"),
        ("sig.v_eci", np.array([1.0, 2.0, 3.0]), None),
        ("acc.x", None, None),  # NaN by NumPy
        ("acc.x", {"a": 1}, r"TypeError"),
    ],
)
def test_values_the_kernel_declines_give_the_pure_paths_file_or_error(tmp_path, monkeypatch, spy, key, value, error):
    """The chunk holding the value is written by the pure path (or refused with its error), its
    steps before the value read back from the kernel's image, the chunks before it by the kernel;
    same file, same error."""
    read_back = []
    real = McapRecorder._written_rows  # noqa: SLF001

    def written_rows(self, n):
        read_back.append(n)
        return real(self, n)

    monkeypatch.setattr(McapRecorder, "_written_rows", written_rows)
    meta = toy_meta()
    where = meta.output_keys.index(key)
    probe = McapRecorder(os.devnull, chunk_size=1500)  # as replay()
    probe.on_start(meta)
    odd_k = 90 if 90 % probe._steps_per_chunk else 91  # noqa: SLF001 — not the first step of its chunk
    probe.on_end(STATUS)
    rows = []
    for k, t, row in odd_rows(output_types(meta), random.Random(3), 120):
        if k == odd_k:
            row = (*row[:where], value, *row[where + 1 :])
        rows.append((k, t, row))
    (kernel, k_error), (pure, p_error) = both_paths(tmp_path, monkeypatch, spy, meta, rows, STATUS)
    assert k_error == p_error
    if error is not None:
        assert k_error is not None and re.match(error, k_error), k_error
    assert kernel == pure
    assert spy.answers[0] and spy.answers.count(False) == 1  # the kernel declined the odd chunk only
    assert len(read_back) == 1 and read_back[0] > 0


def test_a_run_stopped_mid_chunk_writes_the_pure_paths_file(tmp_path, monkeypatch, spy):
    """A component fails at step 37: on_end writes the partial chunk (kernel and pure alike)."""
    col = CollectingObserver()
    hs = {
        "sig": InProcessHandle(Signals(scale=2.0)),
        "acc": InProcessHandle(Acc()),
        "alg": InProcessHandle(Alg()),
        "faulty": InProcessHandle(Faulty(fail_at_step=37)),
    }
    with pytest.raises(RunError):
        Orchestrator(hs, dt_ns=10 * S, n_steps=100, observers=[col]).run()
    rows = [(k, t, tuple(values[key] for key in col.meta.output_keys)) for k, t, values in col.samples]
    assert len(rows) == 38
    kw = {"chunk_size": 4000}
    (kernel, k_error), (pure, p_error) = both_paths(tmp_path, monkeypatch, spy, col.meta, rows, col.status, **kw)
    assert k_error is None and p_error is None
    assert kernel == pure and all(spy.answers)
    with open(tmp_path / "kernel" / "run.mcap", "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    per_chunk = [ci.message_end_time - ci.message_start_time for ci in summary.chunk_indexes]
    assert len(set(per_chunk)) == 2  # whole chunks, and the partial last one written by on_end
    assert summary.statistics.message_count == 38 * summary.statistics.channel_count


@pytest.fixture(scope="module")
def baseline_samples():
    """A short baseline run (300 steps: 50 scene samples), as the orchestrator gave it to the observers."""
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=3000"])
    col = CollectingObserver()
    Orchestrator.from_scenario(sc, observers=[col]).run()
    return col


def test_a_baseline_run_is_one_file_by_kernel_pure_path_and_add_message(tmp_path, monkeypatch, spy, baseline_samples):
    col = baseline_samples
    rows = [(k, t, tuple(values[key] for key in col.meta.output_keys)) for k, t, values in col.samples]
    kw = {"chunk_size": 60_000}  # ≈ 12 steps a chunk: chunks with and without scene samples
    (kernel, k_error), (pure, p_error) = both_paths(tmp_path, monkeypatch, spy, col.meta, rows, col.status, **kw)
    library, l_error = replay(tmp_path / "library" / "run.mcap", col.meta, rows, col.status, vectorised=False, **kw)
    assert k_error is p_error is l_error is None
    assert len(spy.answers) > 20 and all(spy.answers)
    assert kernel == pure == library
    path = tmp_path / "kernel" / "run.mcap"
    with open(path, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    stats = summary.statistics
    scene_ids = [cid for cid, ch in summary.channels.items() if ch.topic in dict(scene.SCENE_TOPICS)]
    assert sorted(stats.channel_message_counts[c] for c in scene_ids) == [51, 51, 51]
    counts = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    assert counts[scene.MARKERS_TOPIC] == 51 and counts["/clock"] == 301
    assert sum(counts.values()) == stats.message_count


@pytest.mark.parametrize(
    ("key", "value", "declined"),
    [
        ("tether.length_actual", 20000, False),  # the records kernel writes 20000.0, the scene's declines
        ("orbit.orbital_period", np.float64(5e3), True),
        ("orbit.orbital_period", "5400.0", True),  # NumPy and float() read it
    ],
)
def test_a_baseline_run_with_a_declined_value_is_the_pure_paths_file(
    tmp_path, monkeypatch, spy, baseline_samples, key, value, declined
):
    """A value the kernel declines in the middle of a chunk (scene samples before and after it):
    the chunk is the pure path's, the scene samples taken from the kernel's and the kept rows."""
    col = baseline_samples
    where = col.meta.output_keys.index(key)
    rows = []
    for k, t, values in col.samples:
        row = tuple(values[key] for key in col.meta.output_keys)
        if k == 40:
            row = (*row[:where], value, *row[where + 1 :])
        rows.append((k, t, row))
    kw = {"chunk_size": 120_000}  # ≈ 25 steps a chunk: step 40 in the middle of the second
    (kernel, k_error), (pure, p_error) = both_paths(tmp_path, monkeypatch, spy, col.meta, rows, col.status, **kw)
    library, l_error = replay(tmp_path / "library" / "run.mcap", col.meta, rows, col.status, vectorised=False, **kw)
    assert k_error is p_error is l_error is None
    assert spy.answers.count(False) == declined
    assert kernel == pure == library


def scene_messages(rng: random.Random):
    """Scene data of random shapes (trail lengths, frame and marker names) and numbers (NaN, ±inf, −0.0 …)."""

    def num():
        return rng.choice(FLOATS[:10]) if rng.random() < 0.3 else rng.uniform(-1e7, 1e7)

    def vec(n):
        return tuple(num() for _ in range(n))

    stamp = (rng.randint(0, 2**31 - 1), rng.randint(0, 10**9 - 1))
    name = "x" * rng.randint(0, 8)
    navsat = (stamp, name, *vec(3))
    tf = [(stamp, name, "c" * rng.randint(0, 4), vec(3), vec(4)) for _ in range(rng.randint(0, 3))]
    color = (rng.random(), -0.0, 1.0, rng.choice([0.0, math.nan, math.inf, 3.4e38]))  # float32 fields
    markers = [
        (stamp, name, "n" * rng.randint(0, 5), rng.randint(0, 11), vec(3), vec(3), color,
         [vec(3) for _ in range(rng.randint(0, 30))])
        for _ in range(rng.randint(0, 5))
    ]  # fmt: skip
    return [(scene.TYPE_NAVSAT, navsat), (scene.TYPE_TF, tf), (scene.TYPE_MARKERS, markers)]


def outcome(fn, *args):
    try:
        return fn(*args)
    except Exception as exc:  # noqa: BLE001 — compared between the paths
        return f"{type(exc).__name__}: {exc}"


@needs_kernel
def test_scene_payloads_filled_by_the_kernel_are_the_struct_encoders(monkeypatch):
    """encode_fast with the kernel's filler (asserted to have filled them) against encode (field by field)."""
    real = scene._K.fill_payload  # noqa: SLF001
    answers = []

    def fill(*args):
        payload = real(*args)
        answers.append(payload is not None)
        return payload

    monkeypatch.setattr(scene, "_K", SimpleNamespace(fill_payload=fill))
    monkeypatch.setattr(scene, "_PLANS", {})
    rng = random.Random(11)
    for _ in range(300):
        for msg_type, data in scene_messages(rng):
            assert scene.encode_fast(msg_type, data) == scene.encode(msg_type, data)
    assert len(answers) == 900 and all(answers)


@needs_kernel
@pytest.mark.parametrize(
    ("where", "value"),
    [
        ("lat", 3),  # an int where a float64 goes: struct converts it
        ("lat", True),
        ("lat", np.float64(0.5)),
        ("lat", 10**400),  # struct: int too large to convert to float
        ("lat", "north"),
        ("sec", -(2**31)),
        ("sec", 2**31),  # struct.error: out of int32
        ("nanosec", -1),
        ("nanosec", 2**32),
        ("nanosec", 7.0),
        ("color", 1e39),  # struct: float too large to pack with f format
        ("color", math.inf),
        ("color", -math.nan),
        ("kind", 2**40),
    ],
)
def test_scene_values_the_filler_declines_give_the_struct_encoders_bytes_or_error(where, value):
    stamp = (5, 6)
    navsat = [stamp, "orbit", 1.0, 2.0, 3.0]
    markers = [(stamp, "eci", "trail", 4, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.5, 0.5, 0.5, 1.0), [(1.0, 2.0, 3.0)])]
    if where == "lat":
        navsat[2] = value
    elif where in ("sec", "nanosec"):
        navsat[0] = (value, 6) if where == "sec" else (5, value)
    elif where == "color":
        markers[0] = (*markers[0][:6], (0.5, value, 0.5, 1.0), markers[0][7])
    else:
        markers[0] = (*markers[0][:3], value, *markers[0][4:])
    for msg_type, data in ((scene.TYPE_NAVSAT, tuple(navsat)), (scene.TYPE_MARKERS, markers)):
        assert outcome(scene.encode_fast, msg_type, data) == outcome(scene.encode, msg_type, data)


def scene_inputs(rng: random.Random) -> dict:
    """The outputs a scene sample reads, random: near-Earth and odd positions (polar, r = 0,
    v ∥ r), rotation angles about ±π, periods that trim the trail or never, zero and NaN fields,
    ints and lists where floats and tuples are usual."""

    def vec(size):
        return tuple(rng.uniform(-size, size) for _ in range(3))

    r = vec(7e6)
    case = rng.random()
    if case < 0.05:
        r = (0.0, 0.0, rng.choice([7e6, -7e6]))  # on the polar axis
    elif case < 0.08:
        r = (0.0, 0.0, 0.0)
    v = vec(8e3)
    if rng.random() < 0.04:
        v = tuple(2.0 * c for c in r)  # v ∥ r: no orbit plane
    b = rng.choice([vec(5e-5), (0.0, 0.0, 0.0), vec(1e-4)])
    f = rng.choice([vec(1.0), (0.0, -0.0, 0.0), vec(0.3)])
    theta = rng.choice([rng.uniform(-10.0, 10.0), math.pi, -math.pi, 0.0, rng.uniform(-1e4, 1e4)])
    values = {
        "orbit.r_eci": r,
        "orbit.v_eci": v,
        "orbit.earth_rotation_angle": theta,
        "orbit.orbital_period": rng.choice([5400.0, 600.0, 1e9, math.inf, 59.0]),
        "environment.b_eci": b,
        "tether.f_em_eci": f,
        "tether.length_actual": rng.choice([20e3, 0.0, rng.uniform(0.0, 5e4)]),
    }
    odd = rng.random()
    if odd < 0.03:
        values["environment.b_eci"] = (math.nan, 0.0, 1e-5)
    elif odd < 0.06:
        values["orbit.r_eci"] = list(r)  # a list: the kernel reads it too
    elif odd < 0.09:
        values["tether.length_actual"] = 20000  # an int: float() in the pure path, the kernel declines
    elif odd < 0.11:
        values["orbit.earth_rotation_angle"] = math.nan
    elif odd < 0.12:
        values["orbit.earth_rotation_angle"] = math.inf  # math.remainder refuses it
    elif odd < 0.14:
        values["orbit.v_eci"] = np.array(v)  # the pure path reads any sequence
    return values


def scene_state(builder) -> str:
    """The builder's state, NaN-comparable (repr: floats round-trip)."""
    return repr((list(builder._trail), builder._samples, builder._b_max, builder._f_max))  # noqa: SLF001


@needs_kernel
@pytest.mark.parametrize("dt_s", [10.0, 60.0, 7.0, 600.0])
def test_compiled_scene_samples_are_the_pure_samples(dt_s):
    """SceneBuilder.messages with the compiled scene against sample + encode_fast, sample after
    sample: the same payloads (or the same error) and the same state (trail, counts, largest fields)."""
    kernel = scene._scene_kernel()  # noqa: SLF001
    assert kernel is not None
    rng = random.Random(int(dt_s * 10))
    compiled, pure = scene.SceneBuilder(int(dt_s * S)), scene.SceneBuilder(int(dt_s * S))
    answered = 0
    for i in range(400):
        values = scene_inputs(rng)
        t_ns = 1_748_781_000 * S + i * compiled.every * int(dt_s * S) + rng.randint(0, S - 1)
        got = outcome(compiled.messages, t_ns, values)
        assert got == outcome(pure._messages_pure, t_ns, values), i  # noqa: SLF001
        assert scene_state(compiled) == scene_state(pure), i
        args = [values[k] for k in scene.NEEDS]
        probe = scene.SceneBuilder(int(dt_s * S))
        answered += kernel.messages(probe, 1, 2, *args) is not None
    assert answered > 250  # the compiled scene took most samples
