"""Reading a robot's recorded log for the ICR identification: a ROS 1 ``.bag``, a ROS 2 bag (a folder with
``metadata.yaml``, or a bare ``.db3`` or ``.mcap`` file) or an MCAP file, through ``rosbags``'
``AnyReader``, with a :class:`~gerona.identification.mapping.TopicMapping`.

:func:`read_log` extracts the pose stream and the track-speed stream(s), checks each (its type, its
joints, its size, time strictly increasing, finite values), puts them on a common clock (the header
stamps, or the log time with ``stamps: log``, from the latest first sample to the earliest last one) and
resamples them at ``rate_hz`` by linear interpolation (the heading unwrapped first). Samples of the common
clock that fall into a gap of a stream (more than `MAX_GAP_S` between two of its messages) are marked
invalid (``LogData.valid``); the window selection leaves them out.

Every problem raises :class:`~gerona.errors.LogError` naming the file, the topic and what is wrong (the
topics the log has, the joint names a message has).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from gerona.errors import LogError
from gerona.identification.icr_objective import DriveSamples
from gerona.identification.mapping import TopicMapping

#: File suffixes of the logs read here (a ROS 2 bag may also be a folder).
LOG_SUFFIXES = (".bag", ".mcap", ".db3")
#: ROS 2 message type of each pose type.
POSE_MSGTYPES = {
    "odom": "nav_msgs/msg/Odometry",
    "pose": "geometry_msgs/msg/PoseStamped",
    "tf": "tf2_msgs/msg/TFMessage",
}
WHEEL_MSGTYPES = ("std_msgs/msg/Float64", "std_msgs/msg/Float32")
JOINT_MSGTYPE = "sensor_msgs/msg/JointState"
#: Fewest messages a stream must have.
MIN_MESSAGES = 20
#: Fewest samples on the common clock.
MIN_COMMON_SAMPLES = 100
#: Longest gap (s) between two messages of a stream that is interpolated over.
MAX_GAP_S = 0.25


@dataclass(frozen=True)
class LogData:
    """A log on its common clock: ``t`` (s from ``start_time_s``, the Unix time of its first sample), the
    pose ``x, y, yaw`` (m, m, rad; yaw unwrapped), the track speeds ``v_left, v_right`` (m/s) and
    ``valid`` (False where a stream had a gap); ``pose_type``: odom, pose or tf. ``topics``: every topic
    of the log → its type; ``messages``: the used topics → messages read."""

    source: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    v_left: np.ndarray
    v_right: np.ndarray
    valid: np.ndarray
    start_time_s: float
    mapping: TopicMapping
    pose_type: str = ""
    topics: dict[str, str] = field(default_factory=dict)
    messages: dict[str, int] = field(default_factory=dict)

    @property
    def date(self) -> str:
        """The UTC time of the first sample, ISO 8601 (``2026-12-23T19:35:49Z``)."""
        return datetime.fromtimestamp(self.start_time_s, UTC).strftime("%Y-%m-%dT%H:%M:%SZ")

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def samples(self) -> DriveSamples:
        """Time, pose and track speeds: what the identification fits."""
        return DriveSamples(self.t, self.x, self.y, self.yaw, self.v_left, self.v_right)

    def slice(self, keep: np.ndarray) -> LogData:
        """The samples where ``keep`` (a boolean mask or index array) holds."""
        return LogData(
            self.source,
            self.t[keep],
            self.x[keep],
            self.y[keep],
            self.yaw[keep],
            self.v_left[keep],
            self.v_right[keep],
            self.valid[keep],
            self.start_time_s,
            self.mapping,
            self.pose_type,
            self.topics,
            self.messages,
        )


def is_log_path(path: str | Path) -> bool:
    """Whether ``path`` names a log this module reads (by suffix, or a folder: a ROS 2 bag)."""
    p = Path(path)
    return p.suffix.lower() in LOG_SUFFIXES or p.is_dir()


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(header: Any) -> int:
    """A header's stamp in ns (integers: a Unix time in float s keeps only ~0.2 µs)."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class _Stream:
    """The samples of one topic: times (ns) and one or more value columns."""

    def __init__(self, topic: str, columns: tuple[str, ...]) -> None:
        self.topic = topic
        self.columns = columns
        self.t: list[int] = []
        self.rows: list[tuple[float, ...]] = []
        self.seen: set[str] = set()  # tf: the transforms of other frames (for the error message)

    def add(self, t: int, *values: float) -> None:
        self.t.append(t)
        self.rows.append(values)

    def check(self, source: str) -> None:
        """Enough samples, time strictly increasing, finite values (else a LogError naming the topic)."""
        n = len(self.t)
        if n < MIN_MESSAGES:
            raise LogError(
                f"{source}: {self.topic}: {n} samples, too few (at least {MIN_MESSAGES} are needed)"
            )
        t_ns = np.asarray(self.t, dtype=np.int64)
        t = 1e-9 * (t_ns - t_ns[0])
        vals = np.asarray(self.rows, dtype=float)
        for j, col in enumerate(self.columns):
            bad = np.flatnonzero(~np.isfinite(vals[:, j]))
            if bad.size:
                raise LogError(
                    f"{source}: {self.topic}: {col} is {vals[bad[0], j]} in message {bad[0]} "
                    f"(t = {t[bad[0]] - t[0]:.3f} s; {bad.size} non-finite value(s))"
                )
        back = np.flatnonzero(np.diff(t_ns) <= 0)
        if back.size:
            k = int(back[0])
            raise LogError(
                f"{source}: {self.topic}: time is not increasing at message {k + 1} ({t[k]:.6f} s, then "
                f"{t[k + 1]:.6f} s after its first; {back.size} such step(s)); fix the stamps or use "
                "stamps: log"
            )
        if t_ns[0] <= 0:
            raise LogError(f"{source}: {self.topic}: header stamps are zero; use stamps: log")

    def arrays(self, ref_ns: int) -> tuple[np.ndarray, np.ndarray]:
        """Times (s after ``ref_ns``) and values."""
        return 1e-9 * (np.asarray(self.t, dtype=np.int64) - ref_ns), np.asarray(self.rows, dtype=float)


def _open(path: Path) -> Any:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        need = "reading a ROS log needs the rosbags package: pip install 'gerona[ros]'"
        raise LogError(f"{path}: {need}") from None

    if not path.exists():
        raise LogError(f"{path}: log file not found")
    if path.is_file() and path.suffix.lower() not in LOG_SUFFIXES:
        raise LogError(f"{path}: not a log this reads (a .bag, .mcap, .db3 or a ROS 2 bag folder)")
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for unreadable files
        why = " ".join(str(exc).split()) or type(exc).__name__
        raise LogError(f"{path}: cannot read the log: {why}") from None
    return reader


def _connection(reader: Any, source: str, topic: str, allowed: tuple[str, ...], what: str) -> Any:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        ordered = sorted(reader.connections, key=lambda c: c.topic)
        there = ", ".join(f"{c.topic} ({c.msgtype})" for c in ordered)
        raise LogError(f"{source}: no topic {topic} for the {what} (the log has: {there or 'no topics'})")
    msgtype = conns[0].msgtype
    if msgtype not in allowed:
        raise LogError(f"{source}: {topic} is {msgtype}; the {what} needs {' or '.join(allowed)}")
    return conns


def _pose_type(spec_type: str | None, conns: Any, source: str, topic: str) -> str:
    msgtype = conns[0].msgtype
    if spec_type is None:
        for kind, mt in POSE_MSGTYPES.items():
            if mt == msgtype:
                return kind
        kinds = ", ".join(POSE_MSGTYPES.values())
        raise LogError(f"{source}: {topic} is {msgtype}; a pose needs one of {kinds}")
    if msgtype != POSE_MSGTYPES[spec_type]:
        need = POSE_MSGTYPES[spec_type]
        raise LogError(f"{source}: {topic} is {msgtype}; pose type {spec_type} needs {need}")
    return spec_type


def read_log(path: str | Path, mapping: TopicMapping, *, name: str | None = None) -> LogData:
    """Read ``path`` with ``mapping`` and resample it onto the common clock (module docstring); ``name``
    is the log's name in messages and in ``LogData.source`` (default: ``path``).

    Raises:
        LogError: a missing or unreadable file, a missing topic (the message lists the log's topics), a
            wrong message type, a joint not in the JointState message (the message lists its names),
            too few samples, time not increasing, a non-finite value, streams that do not overlap.
    """
    p = Path(path)
    source = str(p) if name is None else name
    reader = _open(p)
    try:
        return _read(reader, source, mapping)
    finally:
        reader.close()


def _read(reader: Any, source: str, mapping: TopicMapping) -> LogData:
    header = mapping.stamps == "header"
    ps = mapping.pose
    pose_conns = _connection(reader, source, ps.topic, tuple(POSE_MSGTYPES.values()), "pose")
    kind = _pose_type(ps.type, pose_conns, source, ps.topic)
    if kind == "tf" and (ps.parent_frame is None or ps.child_frame is None):
        raise LogError(
            f"{source}: {ps.topic} is a tf topic: give its parent_frame and child_frame (--pose-frames "
            "PARENT,CHILD, e.g. world,base_link)"
        )
    track_conns: dict[str, Any] = {}
    if mapping.joints is not None:
        js = mapping.joints
        track_conns[js.topic] = _connection(reader, source, js.topic, (JOINT_MSGTYPE,), "track speeds")
    else:
        assert mapping.wheels is not None
        for side in ("left", "right"):
            topic = getattr(mapping.wheels, side)
            track_conns[topic] = _connection(reader, source, topic, WHEEL_MSGTYPES, f"{side} wheel speed")
    pose = _Stream(ps.topic, ("x", "y", "yaw"))
    sides = {"left": _Stream("", ("velocity",)), "right": _Stream("", ("velocity",))}
    joint_index: dict[tuple[str, ...], tuple[list[int], list[int]]] = {}
    counts: dict[str, int] = {}
    conns = [c for cs in (pose_conns, *track_conns.values()) for c in cs]
    for conn, log_ns, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        counts[conn.topic] = counts.get(conn.topic, 0) + 1
        t_log = int(log_ns)
        if conn.topic == ps.topic:
            _add_pose(pose, kind, msg, t_log, header, ps)
            continue
        if mapping.joints is not None:
            _add_joints(sides, msg, t_log, header, mapping, joint_index, source)
        else:
            assert mapping.wheels is not None
            side = "left" if conn.topic == mapping.wheels.left else "right"
            scale = 1.0 if mapping.wheels.unit == "mps" else float(mapping.wheels.wheel_radius_m or 0.0)
            sides[side].topic = conn.topic
            sides[side].add(t_log, float(msg.data) * scale)
    if kind == "tf" and not pose.t:
        raise LogError(
            f"{source}: {ps.topic}: no transform {ps.parent_frame} → {ps.child_frame} "
            f"(its transforms: {', '.join(sorted(pose.seen)) or 'none'})"
        )
    if mapping.joints is not None:
        for s in sides.values():
            s.topic = mapping.joints.topic
    topics = {c.topic: c.msgtype for c in reader.connections}
    return _resample(source, mapping, kind, pose, sides["left"], sides["right"], topics, counts)


def _add_pose(stream: _Stream, kind: str, msg: Any, t_log: int, header: bool, spec: Any) -> None:
    if kind == "tf":
        seen = stream.seen
        for tr in msg.transforms:
            parent, child = tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/")
            if parent == spec.parent_frame.lstrip("/") and child == spec.child_frame.lstrip("/"):
                tl, q = tr.transform.translation, tr.transform.rotation
                stream.add(_stamp(tr.header) if header else t_log, float(tl.x), float(tl.y), _yaw(q))
            elif len(seen) < 20:
                seen.add(f"{parent} → {child}")
        return
    pose = msg.pose.pose if kind == "odom" else msg.pose
    pos, q = pose.position, pose.orientation
    stream.add(_stamp(msg.header) if header else t_log, float(pos.x), float(pos.y), _yaw(q))


def _add_joints(
    sides: dict[str, _Stream],
    msg: Any,
    t_log: int,
    header: bool,
    mapping: TopicMapping,
    cache: dict[tuple[str, ...], tuple[list[int], list[int]]],
    source: str,
) -> None:
    js = mapping.joints
    assert js is not None
    names = tuple(msg.name)
    idx = cache.get(names)
    if idx is None:
        where = {n: i for i, n in enumerate(names)}
        missing = [n for n in (*js.left, *js.right) if n not in where]
        if missing:
            raise LogError(
                f"{source}: {js.topic}: no joint {', '.join(repr(m) for m in missing)} in the message "
                f"(its joints: {', '.join(repr(n) for n in names) or 'none'})"
            )
        idx = ([where[n] for n in js.left], [where[n] for n in js.right])
        cache[names] = idx
    vel = np.asarray(msg.velocity, dtype=float)
    if vel.size != len(names):
        raise LogError(
            f"{source}: {js.topic}: the message has {vel.size} velocities for {len(names)} joints; the track "
            "speeds need the wheel joints' velocities"
        )
    t = _stamp(msg.header) if header else t_log
    r = js.wheel_radius_m
    sides["left"].add(t, float(np.mean(vel[idx[0]])) * r)
    sides["right"].add(t, float(np.mean(vel[idx[1]])) * r)


def _resample(
    source: str,
    mapping: TopicMapping,
    kind: str,
    pose: _Stream,
    left: _Stream,
    right: _Stream,
    topics: dict[str, str],
    counts: dict[str, int],
) -> LogData:
    for stream in (pose, left, right):
        stream.check(source)
    ref_ns = max(pose.t[0], left.t[0], right.t[0])  # the common clock starts at the latest first sample
    tp, pv = pose.arrays(ref_ns)
    tl, lv = left.arrays(ref_ns)
    tr, rv = right.arrays(ref_ns)
    t0 = 0.0
    t1 = min(tp[-1], tl[-1], tr[-1])
    dt = 1.0 / mapping.rate_hz
    n = math.floor((t1 - t0) / dt + 1e-9) + 1 if t1 > t0 else 0
    if n < MIN_COMMON_SAMPLES:
        raise LogError(
            f"{source}: the pose ({pose.topic}) and the track speeds overlap for {max(t1 - t0, 0.0):.3g} s, "
            f"{n} samples at {mapping.rate_hz:g} Hz; at least {MIN_COMMON_SAMPLES} are needed"
        )
    grid = t0 + dt * np.arange(n)
    yaw_u = np.unwrap(pv[:, 2])
    valid = np.ones(n, dtype=bool)
    for ts in (tp, tl, tr):
        k = np.clip(np.searchsorted(ts, grid), 1, ts.size - 1)
        valid &= (ts[k] - ts[k - 1]) <= MAX_GAP_S
    return LogData(
        source=source,
        t=grid,
        x=np.interp(grid, tp, pv[:, 0]),
        y=np.interp(grid, tp, pv[:, 1]),
        yaw=np.interp(grid, tp, yaw_u),
        v_left=np.interp(grid, tl, lv[:, 0]),
        v_right=np.interp(grid, tr, rv[:, 0]),
        valid=valid,
        start_time_s=1e-9 * ref_ns,
        mapping=mapping,
        pose_type=kind,
        topics=dict(sorted(topics.items())),
        messages=dict(sorted(counts.items())),
    )


__all__ = ["LOG_SUFFIXES", "MAX_GAP_S", "MIN_MESSAGES", "LogData", "is_log_path", "read_log"]
