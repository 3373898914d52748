"""MCAP logs of a live ROS bridge (``gerona ros-node --record``), message by message, with the topics and
ROS 2 schemas of the simulator's run logs (:mod:`gerona.io.mcap_log`; the table of
:mod:`gerona.io.topics`, whose names the node also uses live), so that Foxglove, ``rosbags``,
`gerona.io.mcap_read.read_run` and ``gerona plot`` read both alike.

Topics (log time = the node's clock when the message was received or sent; ``header.stamp`` = the
message's own stamp where it has one):

- ``/tf_static`` (``tf2_msgs/msg/TFMessage``): ``map → odom`` identity at the start (the bridge takes
  them as one frame), and ``map → F`` for any other odometry frame F when it first appears;
- ``/odom`` (``nav_msgs/msg/Odometry``): every odometry message received, and with each one ``/tf``
  (``odom → base_link`` = the odometry pose; ``map → base_link`` for a map-frame pose source);
- ``/cmd_vel`` (``geometry_msgs/msg/Twist``): every command published; ``/ackermann_cmd``
  (``ackermann_msgs/msg/AckermannDriveStamped``) for each one sent as such;
- ``/gerona/trajectory`` (``std_msgs/msg/Float64MultiArray``): one row per control cycle with new
  odometry, in the order of `BridgeRecorder.begin`'s ``columns``;
- ``/plan`` and ``/local_plan`` (``nav_msgs/msg/Path``): each global plan and each new local path;
- ``/obstacle_cloud`` (``sensor_msgs/msg/PointCloud2``, x, y, z float32, in ``base_link``): at most one
  per ``cloud_period_s``; ``/map`` (``nav_msgs/msg/OccupancyGrid``) when a map arrives;
- ``/markers`` (``visualization_msgs/msg/MarkerArray``): the footprint (locked to ``base_link``) at the
  start and the goal of each task;
- ``/gerona/events`` (``std_msgs/msg/String``, JSON with ``t``): the node's status messages (tasks
  accepted, the Navigator's feedback and results); ``/gerona/metrics`` at the end.

Chunks hold ``chunk_period_s`` of log time and are flushed to the OS when complete: a node killed
mid-run loses at most its last chunk, and `read_run` reads the file up to there (`repair` completes it
for other readers).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gerona.errors import ConfigError
from gerona.io import ros2_msgs as rm
from gerona.io import topics as T
from gerona.io.log_files import open_log_file
from gerona.io.log_scene import GOAL_RGBA, dumps, marker, scene_markers
from gerona.io.mcap_file import message_header, message_header_slots
from gerona.io.mcap_log import FORMAT_VERSION, REQUIRED_COLUMNS, RecorderStreams, _ns

_STRING = "std_msgs/msg/String"
_MARKERS = "visualization_msgs/msg/MarkerArray"
#: A chunk is also written once it holds this many bytes (a large map or many clouds).
MAX_CHUNK_BYTES = 4 << 20
#: Part of ``cloud_period_s`` after which the next cloud is recorded.
CLOUD_SLACK = 0.75


def _planar(values: Sequence[float], what: str) -> tuple[float, float, float]:
    v = tuple(float(a) for a in values)
    if len(v) != 3 or not all(math.isfinite(a) for a in v):
        raise ConfigError(f"{what} must be three finite numbers, got {values!r}")
    return v


class BridgeRecorder(RecorderStreams):
    """Writes the MCAP log of a ROS bridge, one message at a time (see the module docstring).

    Lifecycle: ``BridgeRecorder(file)`` → `begin` → ``record_*`` as messages come and go → `finish`
    (or `close`). A context manager: leaving the ``with`` block closes the file. Not thread-safe: call it
    from one thread (the node's control loop).

    Args:
        file: the ``.mcap`` file to write (its directory must exist).
        chunk_period_s: log time per chunk (s): what a killed process can lose at most. Default 1 s.
        cloud_period_s: time between two recorded obstacle clouds (s; 0: every one; see `record_cloud`).
        compression: ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
        map_frame / base_frame: the tf root and the robot frame.

    Raises:
        ConfigError: a bad period or compression, or the file cannot be created.
    """

    def __init__(
        self,
        file: str | os.PathLike[str],
        *,
        chunk_period_s: float = 1.0,
        cloud_period_s: float = 0.1,
        compression: str = "zstd",
        map_frame: str = T.MAP_FRAME,
        base_frame: str = T.BASE_FRAME,
    ) -> None:
        if not (math.isfinite(chunk_period_s) and chunk_period_s > 0):
            raise ConfigError(f"chunk_period_s must be > 0, got {chunk_period_s}")
        if not (math.isfinite(cloud_period_s) and cloud_period_s >= 0):
            raise ConfigError(f"cloud_period_s must be ≥ 0, got {cloud_period_s}")
        self._file = open_log_file(file, compression=compression)
        self.path = self._file.path
        self._period_ns = round(chunk_period_s * 1e9)
        self._cloud_period = cloud_period_s
        self.map_frame, self.base_frame = map_frame, base_frame
        self._blocks: dict[tuple[str, Any], tuple[rm.RecordBlock, int]] = {}
        self._chunk_t0: int | None = None
        self._cloud_t = -math.inf
        self._t_last = 0.0
        self._begun = False
        self.columns: list[str] = []
        self._static_frames: set[str] = set()

    # -- lifecycle ----------------------------------------------------------------------------------
    def begin(
        self,
        t_s: float,
        *,
        columns: Sequence[str] = REQUIRED_COLUMNS,
        footprint: Any = None,
        metadata: dict[str, Any] | None = None,
        odom_frame: str = T.ODOM_FRAME,
    ) -> None:
        """Declare the log: the trajectory ``columns`` (at least ``t, x, y, yaw``), the robot's
        ``footprint`` (``vertices``, body frame: a marker and the metadata) and JSON ``metadata`` (the
        ``gerona`` record, as a run log's; e.g. ``topics``, the live names). Written at once, at time
        ``t_s``, with ``map → odom_frame`` (identity) on ``/tf_static``.

        Raises:
            ConfigError: a required column is missing, or `begin` was already called.
        """
        cols = self._begin_columns(columns)
        info: dict[str, Any] = {
            "format": FORMAT_VERSION,
            "columns": cols,
            "obstacles": [],
            **(metadata or {}),
        }
        if footprint is not None:
            info["footprint"] = np.asarray(footprint.vertices, dtype=float).tolist()
        self._file.add_metadata("gerona", {"run": dumps(info)})
        self._static_frame(t_s, odom_frame)
        markers = scene_markers(footprint, (), None)
        if markers:
            t_ns = _ns(t_s)
            self._message(T.MARKERS, _MARKERS, t_ns, rm.encode_marker_array(t_ns, markers))
        self._file.flush_chunk()

    def _static_frame(self, t_s: float, frame: str) -> None:
        """``map → frame`` (identity) on ``/tf_static``, once per frame."""
        if frame == self.map_frame or frame in self._static_frames:
            return
        self._static_frames.add(frame)
        self.record_static_transforms(t_s, [(self.map_frame, frame, 0.0, 0.0, 0.0)])

    def finish(self, metrics: dict[str, Any] | None = None) -> Path:
        """The ``metrics`` (JSON) on ``/gerona/metrics``, then close. Returns the file."""
        if metrics is not None and self._begun:
            t_ns = _ns(self._t_last)
            self._message(T.METRICS, _STRING, t_ns, rm.encode_string(dumps(metrics)))
        self.close()
        return self.path

    def close(self) -> None:
        """Write the pending chunk, the summary and the footer; close the file (idempotent)."""
        self._file.close()

    # -- streams ------------------------------------------------------------------------------------
    def record_odometry(
        self,
        t_s: float,
        pose: Sequence[float],
        twist: Sequence[float],
        *,
        stamp_s: float | None = None,
        frame: str = "odom",
        child_frame: str | None = None,
    ) -> None:
        """One odometry message: ``pose`` (x, y, yaw) in ``frame``, ``twist`` (vx, vy, ω) in the body
        frame, stamped ``stamp_s`` (default ``t_s``); with it ``/tf`` (frame → child)."""
        x, y, yaw = _planar(pose, "odometry pose")
        vx, vy, w = _planar(twist, "odometry twist")
        frame = frame or T.ODOM_FRAME
        child = child_frame or self.base_frame
        self._require_begun()
        self._static_frame(t_s, frame)
        t_ns = _ns(t_s)
        st = _ns(stamp_s) if stamp_s is not None and math.isfinite(stamp_s) and stamp_s > 0 else t_ns
        sec, nsec = rm.split_ns(st)
        qz, qw = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
        self._fixed(
            T.ODOM,
            T.TYPES[T.ODOM],
            (frame, child),
            lambda: rm.odometry_layout(frame, child),
            t_ns,
            sec=sec,
            nsec=nsec,
            x=x,
            y=y,
            qz=qz,
            qw=qw,
            vx=vx,
            vy=vy,
            wz=w,
        )
        pairs = [(frame, child)]
        tf = {"sec0": sec, "nsec0": nsec, "x0": x, "y0": y, "qz0": qz, "qw0": qw}
        self._fixed(T.TF, T.TYPES[T.TF], tuple(pairs), lambda: rm.tf_layout(pairs), t_ns, **tf)

    def record_command(
        self, t_s: float, twist: Sequence[float], ackermann: tuple[float, float] | None = None
    ) -> None:
        """One command published: the body ``twist`` (vx, vy, ω) on ``/cmd_vel`` and, if it went out as
        an AckermannDriveStamped too, ``ackermann`` = (speed, steering angle) on ``/ackermann_cmd``."""
        vx, vy, w = _planar(twist, "command twist")
        t_ns = _ns(t_s)
        self._fixed(T.CMD_VEL, T.TYPES[T.CMD_VEL], None, rm.twist_layout, t_ns, vx=vx, vy=vy, wz=w)
        if ackermann is not None:
            speed, steer = (float(a) for a in ackermann)
            if not (math.isfinite(speed) and math.isfinite(steer)):
                raise ConfigError(f"ackermann command must be finite, got {ackermann!r}")
            sec, nsec = rm.split_ns(t_ns)
            base = self.base_frame
            self._fixed(
                T.ACKERMANN_CMD,
                T.TYPES[T.ACKERMANN_CMD],
                base,
                lambda: rm.ackermann_layout(base),
                t_ns,
                sec=sec,
                nsec=nsec,
                steer=steer,
                speed=speed,
            )

    def record_cycle(self, row: Sequence[float]) -> None:
        """One control cycle's trajectory row (the order of `begin`'s ``columns``; NaN for a value the
        cycle does not have) on ``/gerona/trajectory``, at the row's ``t``."""
        self._require_begun()
        data = np.asarray(row, dtype=float).reshape(1, -1)
        n = len(self.columns)
        if data.shape[1] != n:
            raise ConfigError(
                f"{self.path}: a trajectory row needs {n} values {self.columns}, got {data.shape[1]}"
            )
        label = ",".join(self.columns)
        t_ns = _ns(float(data[0, self.columns.index("t")]))
        self._fixed(
            T.TRAJECTORY,
            T.TYPES[T.TRAJECTORY],
            label,
            lambda: rm.float64_array_layout(label, n),
            t_ns,
            data=data,
        )

    # -- occasional messages ------------------------------------------------------------------------
    def record_cloud(self, t_s: float, points: np.ndarray, frame: str | None = None) -> bool:
        """An obstacle cloud (N×2, robot frame) on ``/obstacle_cloud``, unless one was recorded less than
        ``cloud_period_s`` ago (less 25 %: a sensor at exactly that rate, seen through the jitter of the
        control loop, is not halved). Returns whether it was recorded."""
        if 0.0 <= t_s - self._cloud_t < CLOUD_SLACK * self._cloud_period:
            return False
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        self._cloud_t = t_s
        t_ns = _ns(t_s)
        data = rm.encode_point_cloud(t_ns, frame or self.base_frame, xy)
        self._message(T.OBSTACLE_CLOUD, T.TYPES[T.OBSTACLE_CLOUD], t_ns, data)
        return True

    def record_goal(self, t_s: float, goal: Sequence[float], frame: str | None = None) -> None:
        """A task's goal (x, y[, yaw]) as the ``goal`` SPHERE marker on ``/markers``."""
        x, y = float(goal[0]), float(goal[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ConfigError(f"goal must be finite, got {goal!r}")
        t_ns = _ns(t_s)
        f = frame or self.map_frame
        m = marker("goal", 0, rm.MARKER_SPHERE, f, (x, y, 0.0), (0.3, 0.3, 0.3), GOAL_RGBA, z=0.15)
        self._message(T.MARKERS, _MARKERS, t_ns, rm.encode_marker_array(t_ns, [m]))

    # -- writing ------------------------------------------------------------------------------------
    def _require_begun(self) -> None:
        if not self._begun:
            raise ConfigError(f"{self.path}: call begin() before recording")

    def _message(self, topic: str, msgtype: str, t_ns: int, data: bytes) -> None:
        self._require_begun()
        cid = self._file.channel(topic, msgtype)
        self._next_chunk(t_ns)
        self._file.add_message(cid, t_ns, data)

    def _fixed(
        self, topic: str, msgtype: str, key: Any, make: Callable[[], rm.FixedLayout], t_ns: int, **values: Any
    ) -> None:
        """One message of a fixed layout (built once per topic and ``key``), its slots set to ``values``."""
        self._require_begun()
        hit = self._blocks.get((topic, key))
        if hit is None:
            cid = self._file.channel(topic, msgtype)
            layout = make()
            head = message_header(cid, layout.size)
            block = rm.RecordBlock([(topic, layout.with_prefix(head, message_header_slots()))])
            hit = self._blocks[(topic, key)] = (block, cid)
        block, cid = hit
        v = {f"{topic}.{k}": val for k, val in values.items()}
        v[f"{topic}.log"] = v[f"{topic}.pub"] = t_ns
        self._next_chunk(t_ns)
        self._file.add_block(block.encode(1, v), [(cid, 0)], np.array([t_ns], dtype=np.uint64))

    def _next_chunk(self, t_ns: int) -> None:
        """Before a message at ``t_ns``: write the pending chunk if the message would make it span
        ``chunk_period_s`` of log time (or it grew large). Messages of one time share a chunk."""
        self._t_last = max(self._t_last, t_ns * 1e-9)
        t0 = self._chunk_t0
        if t0 is not None and (
            abs(t_ns - t0) >= self._period_ns or self._file.pending_bytes > MAX_CHUNK_BYTES
        ):
            self._file.flush_chunk()
            t0 = None
        self._chunk_t0 = t_ns if t0 is None else t0


__all__ = ["CLOUD_SLACK", "MAX_CHUNK_BYTES", "BridgeRecorder"]
