"""Run logs as MCAP files with ROS 2 messages: a run opens in Foxglove as it is, and any ROS 2 tool (or
``rosbags``) reads it.

Topics (the project's table, :mod:`gerona.io.topics`; frames ``map`` → ``odom`` → ``base_link`` →
``laser``). Times: the run's time t plus the log's start ``start_time_s`` (default
`~gerona.io.topics.DEFAULT_START_TIME_S`, 2000-01-01T00:00:00Z), in ``header.stamp`` and the MCAP log
time; the trajectory rows and the events' ``t`` keep the run's time.

- every control cycle: ``/ground_truth/odom`` (``nav_msgs/msg/Odometry``, map → base_link: the true
  state), ``/odom`` (``nav_msgs/msg/Odometry``, odom → base_link: the pose source and the measured
  twist), ``/tf`` (``tf2_msgs/msg/TFMessage``: map → odom = the pose source's error — unless it is
  fixed, see ``/tf_static`` — and odom → base_link = the pose source), ``/cmd_vel``
  (``geometry_msgs/msg/Twist``: the command as body velocity), ``/ackermann_cmd``
  (``ackermann_msgs/msg/AckermannDriveStamped``, steering robots only) and ``/gerona/trajectory``
  (``std_msgs/msg/Float64MultiArray``: the exact trajectory row; the column names are the label of its
  one dimension);
- at the start: ``/tf_static`` (base_link → laser at the lidar's mount; map → odom, identity, when the
  pose source is the truth), ``/plan`` (``nav_msgs/msg/Path``, the global path), ``/markers``
  (``visualization_msgs/msg/MarkerArray``: footprint, obstacles, goal) and ``/map``
  (``nav_msgs/msg/OccupancyGrid``) when the run has a map;
- as they happen: ``/plan`` again for each replan, ``/local_plan`` (``nav_msgs/msg/Path``) when the
  local planner's path changes, ``/scan`` (``sensor_msgs/msg/LaserScan`` in ``laser``: the lidar's
  ranges, REP-117) and ``/obstacle_cloud`` (``sensor_msgs/msg/PointCloud2``, x, y, z float32 in
  base_link) for each scan, the tracked target on ``/markers`` (≤ 10 Hz), ``/gerona/events``
  (``std_msgs/msg/String``, JSON);
- at the end: ``/gerona/metrics`` (``std_msgs/msg/String``, JSON).

An MCAP metadata record ``gerona`` (key ``run``, JSON) carries the columns, the path's segments, the
footprint, the obstacles, the scenario and ``start_time_s``. Data is written in chunks of
``chunk_period_s`` of log time, each one flushed to the OS when complete: a run killed mid-write loses at
most its last chunk, and `read_run` reads such a file up to there (with a warning).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gerona.errors import ConfigError
from gerona.io import ros2_msgs as rm
from gerona.io import topics as T
from gerona.io.log_files import open_log_file
from gerona.io.log_scene import dumps, obstacle_dict, path_arrays, scene_markers, target_marker
from gerona.io.mcap_file import McapFile, message_header, message_header_slots, repair
from gerona.io.mcap_read import LoggedRun, load_run, read_run
from gerona.io.trajectory import _run_metadata

REQUIRED_COLUMNS = ("t", "x", "y", "yaw")
#: 2: the topic table of `gerona.io.topics` and a real start time (1: ``/path``, times from 0)
FORMAT_VERSION = 2
_STRING = "std_msgs/msg/String"
_MARKERS = "visualization_msgs/msg/MarkerArray"


def _ns(t_s: float) -> int:
    """A time in s as integer ns (not below 0).

    Raises:
        ConfigError: a non-finite time.
    """
    if not math.isfinite(t_s):
        raise ConfigError(f"log time must be finite, got {t_s}")
    return max(0, round(t_s * 1e9))


def start_ns(start_time_s: float | None) -> int:
    """A log's start time (s since the Unix epoch; None: `~gerona.io.topics.DEFAULT_START_TIME_S`) in ns.

    Raises:
        ConfigError: a start time that is not finite or not in [0, 2³¹ − 1] s (ROS time's range).
    """
    t = T.DEFAULT_START_TIME_S if start_time_s is None else start_time_s
    if isinstance(t, bool) or not isinstance(t, int | float) or not (0.0 <= t <= T.MAX_LOG_TIME_S):
        raise ConfigError(
            f"start_time_s must be a time in [0, {T.MAX_LOG_TIME_S:.0f}] s, got {start_time_s!r}"
        )
    return round(t * 1e9)


def _fields(topic: str, **values: Any) -> dict[str, Any]:
    """`RecordBlock` field names of one topic's slots."""
    return {f"{topic}.{k}": v for k, v in values.items()}


class RecorderStreams:
    """The occasional streams both recorders write (`RunRecorder`, `gerona.io.mcap_bridge.BridgeRecorder`):
    events, paths, the map; and the context-manager protocol. A subclass provides ``_file`` (an
    `McapFile`, a ROS 1 `~gerona.io.bag_file.BagFile` or a live sink: `gerona.io.log_files`),
    ``_t_last`` (s), ``close()`` and ``_message(topic, msgtype, t_ns, data)``; ``map_frame``
    (default "map") is the frame of a grid that names none."""

    map_frame = T.MAP_FRAME
    _file: McapFile
    _t_last: float
    _start_ns = 0
    path: Path
    _begun: bool
    columns: list[str]

    def _begin_columns(self, columns: Sequence[str]) -> list[str]:
        """The first step of ``begin``: once only, with the `REQUIRED_COLUMNS`; the trajectory's columns.

        Raises:
            ConfigError: a required column is missing, or ``begin`` was already called.
        """
        if self._begun:
            raise ConfigError(f"{self.path}: begin() was already called")
        cols = list(columns)
        missing = [c for c in REQUIRED_COLUMNS if c not in cols]
        if missing:
            raise ConfigError(f"{self.path}: columns {missing} are required, got {cols}")
        self._begun = True
        self.columns = cols
        return cols

    def _stamp(self, t_s: float) -> int:
        """The log time (ns) of time ``t_s``: the log's start plus ``t_s``.

        Raises:
            ConfigError: a non-finite time, or one past what ROS time holds (2³¹ − 1 s).
        """
        t_ns = self._start_ns + _ns(t_s)
        if t_ns > T.MAX_LOG_TIME_S * 1e9:
            raise ConfigError(
                f"log time {t_ns * 1e-9:.0f} s is past ROS time's range ({T.MAX_LOG_TIME_S:.0f} s)"
            )
        return t_ns

    def _message(self, topic: str, msgtype: str, t_ns: int, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def topics(self) -> dict[str, int]:
        """Messages per topic so far (a run log's buffered cycles count once their chunk is built)."""
        return self._file.topics

    def record_event(self, event: dict[str, Any]) -> None:
        """An event (a dict with ``t`` in s) on ``/gerona/events`` as JSON."""
        t = float(event.get("t", self._t_last))
        self._message(T.EVENTS, _STRING, self._stamp(t), rm.encode_string(dumps(event)))

    def record_local_path(self, t_s: float, path: Any) -> None:
        """The local path (a PathSequence, a Path or N×2 points) on ``/local_plan``."""
        xy, yaw, _, frame = path_arrays(path)
        t_ns = self._stamp(t_s)
        self._message(T.LOCAL_PLAN, T.TYPES[T.LOCAL_PLAN], t_ns, rm.encode_path(t_ns, frame, xy, yaw))

    def record_global_path(self, t_s: float, path: Any) -> None:
        """A (re)planned global path (a PathSequence, a Path or N×2 points) on ``/plan``."""
        xy, yaw, _, frame = path_arrays(path)
        t_ns = self._stamp(t_s)
        self._message(T.PLAN, T.TYPES[T.PLAN], t_ns, rm.encode_path(t_ns, frame, xy, yaw))

    def record_static_transforms(
        self, t_s: float, transforms: Sequence[tuple[str, str, float, float, float]]
    ) -> None:
        """Transforms that do not change, ``(parent, child, x, y, yaw)``, on ``/tf_static``."""
        if transforms:
            t_ns = self._stamp(t_s)
            self._message(T.TF_STATIC, T.TYPES[T.TF_STATIC], t_ns, rm.encode_tf(t_ns, transforms))

    def record_map(self, t_s: float, grid: Any) -> None:
        """An occupancy grid (``data[iy, ix]``, ``resolution``, ``origin`` pose, ``frame``) on ``/map``."""
        o = grid.origin
        t_ns = self._stamp(t_s)
        frame = getattr(grid, "frame", self.map_frame)
        data = rm.encode_occupancy_grid(t_ns, frame, grid.data, grid.resolution, (o.x, o.y, o.yaw))
        self._message(T.MAP, T.TYPES[T.MAP], t_ns, data)


class RunRecorder(RecorderStreams):
    """Records one run into an MCAP log, live (one `record_cycle` per control cycle) or from arrays.

    Lifecycle: ``RunRecorder(file)`` → `begin` (or `begin_setup`) → `record_cycle` per cycle (and
    `record_event`, `record_local_path`, … as they happen) → `finish` (or `close`). A context manager:
    leaving the ``with`` block closes the file, also on an exception (the log then ends where the run
    stopped).

    Args:
        file: the ``.mcap`` file to write (its directory must exist); a ``.bag`` writes a ROS 1 bag with
            the same topics, and a live target (`gerona.io.live`) serves the run to Foxglove
            (`gerona.io.log_files.open_log_file`).
        chunk_period_s: log time per chunk (s): what a killed process can lose at most. Default 1 s.
        compression: chunk compression, ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
        start_time_s: the absolute time (s since the Unix epoch) of the run's t = 0; None: the fixed
            `~gerona.io.topics.DEFAULT_START_TIME_S` (2000-01-01T00:00:00Z), so that a run's log is the
            same bytes every time.

    Raises:
        ConfigError: a bad ``chunk_period_s``, start time or compression, or the file cannot be created.
    """

    def __init__(
        self,
        file: str | os.PathLike[str],
        *,
        chunk_period_s: float = 1.0,
        compression: str = "zstd",
        start_time_s: float | None = None,
    ) -> None:
        if not (math.isfinite(chunk_period_s) and chunk_period_s > 0):
            raise ConfigError(f"chunk_period_s must be > 0, got {chunk_period_s}")
        self._start_ns = start_ns(start_time_s)
        #: the log time (s since the Unix epoch) of the run's t = 0
        self.start_time_s = T.DEFAULT_START_TIME_S if start_time_s is None else float(start_time_s)
        self._file = open_log_file(file, compression=compression)
        self.path = self._file.path
        self._period = chunk_period_s
        self._rows: list[Sequence[float]] = []
        self._twists: list[Sequence[float]] = []
        self._flush_at = -math.inf
        self._cycles = 0
        self._t_last = 0.0
        self._events = 0
        self._begun = False
        self._cloud_obj: Any = None
        self._target_obj: Any = None
        self._target_t = -math.inf
        self._local_obj: Any = None
        self._scanner: Any = None
        self._static_map_odom = False

    # -- lifecycle ----------------------------------------------------------------------------------
    def begin(
        self,
        *,
        columns: Sequence[str],
        path: Any = None,
        footprint: Any = None,
        obstacles: Sequence[Any] = (),
        wheelbase_m: float | None = None,
        grid: Any = None,
        metadata: dict[str, Any] | None = None,
        t_s: float = 0.0,
        simulator: Any = None,
        static_map_odom: bool | None = None,
    ) -> None:
        """Declare the run: its trajectory ``columns`` (the order of each `record_cycle` row; at least
        ``t, x, y, yaw``; ``vx, vy, omega``, ``obs_x, obs_y, obs_yaw`` and ``cmd_*`` are used when
        present), the global ``path``, the robot's ``footprint`` (body-frame polygon with ``vertices``),
        the ``obstacles``, ``wheelbase_m`` (for a steering robot's ``/cmd_vel``), an occupancy ``grid``
        (``data, resolution, origin, frame``) and JSON ``metadata``. Written at once, at time ``t_s``.

        ``simulator`` (duck-typed, optional): its ``lidar`` (``angles``, ``config``, ``last_scan``; read
        again at each new cloud) gives ``/scan`` and the base_link → laser transform, and its
        ``pose_is_truth`` the default of ``static_map_odom``: map → odom is the identity for good, on
        ``/tf_static`` (else it is on ``/tf`` every cycle).

        Raises:
            ConfigError: a required column is missing, or `begin` was already called.
        """
        cols = self._begin_columns(columns)
        self._ix = {c: i for i, c in enumerate(cols)}
        self._it = self._ix["t"]
        self._wheelbase = float(wheelbase_m) if wheelbase_m else math.nan
        self._scanner = simulator
        if static_map_odom is None:
            static_map_odom = bool(getattr(simulator, "pose_is_truth", False))
        self._static_map_odom = static_map_odom
        self._build_block()
        t_ns = self._stamp(t_s)
        info: dict[str, Any] = {
            "format": FORMAT_VERSION,
            "columns": cols,
            "start_time_s": self.start_time_s,
            **(metadata or {}),
        }
        if footprint is not None:
            info["footprint"] = np.asarray(footprint.vertices, dtype=float).tolist()
        info["obstacles"] = [obstacle_dict(o) for o in obstacles]
        if path is not None:
            _, _, segs, frame = path_arrays(path)
            info["path_segments"], info["path_frame"] = segs, frame
        self._file.add_metadata("gerona", {"run": dumps(info)})
        static = [(T.MAP_FRAME, T.ODOM_FRAME, 0.0, 0.0, 0.0)] if static_map_odom else []
        lidar = getattr(simulator, "lidar", None)
        if lidar is not None:
            static.append((T.BASE_FRAME, T.LASER_FRAME, lidar.config.mount_x_m, lidar.config.mount_y_m, 0.0))
        self.record_static_transforms(t_s, static)
        if path is not None:
            self.record_global_path(t_s, path)
        markers = scene_markers(footprint, obstacles, path)
        if markers:
            self._message(T.MARKERS, _MARKERS, t_ns, rm.encode_marker_array(t_ns, markers))
        if grid is not None:
            self.record_map(t_s, grid)
        self._file.flush_chunk()

    def begin_setup(self, setup: Any, columns: Sequence[str]) -> None:
        """`begin` from a simulator ``RunSetup`` (duck-typed: ``path``, ``robot.footprint``,
        ``robot.wheelbase_m``, ``world.obstacles``, ``scenario``, ``simulator``; a ``grid`` /
        ``world.grid`` if any)."""
        world = getattr(setup, "world", None)
        robot = getattr(setup, "robot", None)
        grid = getattr(setup, "grid", None) or getattr(world, "grid", None)
        grid = getattr(grid, "grid", grid)  # a simulator GridLayer holds its OccupancyGrid
        self.begin(
            columns=columns,
            path=getattr(setup, "path", None),
            footprint=getattr(robot, "footprint", None),
            obstacles=tuple(getattr(world, "obstacles", ())),
            wheelbase_m=getattr(robot, "wheelbase_m", None),
            grid=grid,
            metadata=_run_metadata(setup),
            simulator=getattr(setup, "simulator", None),
        )

    def finish(self, result: Any = None, *, metrics: dict[str, Any] | None = None) -> Path:
        """Write what is buffered, the events of ``result.events`` not yet recorded (they follow the
        ones given to `record_event`, in order), the metrics (``result.metrics`` or ``metrics``) on
        ``/gerona/metrics``, and close. Returns the file."""
        self._flush_rows()
        if result is not None:
            for ev in list(getattr(result, "events", ()))[self._events :]:
                self.record_event(ev)
            m = getattr(result, "metrics", None)
            if metrics is None and m is not None:
                metrics = m.to_dict() if hasattr(m, "to_dict") else dict(vars(m))
        if metrics is not None:
            t_ns = self._stamp(self._t_last)
            self._message(T.METRICS, _STRING, t_ns, rm.encode_string(dumps(metrics)))
        self.close()
        return self.path

    def close(self) -> None:
        """Write what is buffered, the summary and the footer; close the file (idempotent)."""
        self._flush_rows()
        self._file.close()

    # -- per cycle ----------------------------------------------------------------------------------
    def record_cycle(self, row: Sequence[float], obs: Any = None, local_path: Any = None) -> None:
        """One control cycle: ``row`` in the order of `begin`'s ``columns``; optionally the cycle's
        ``Observation`` (its measured twist goes to ``/odom``; a new obstacle cloud object to
        ``/obstacle_cloud``, and the lidar's scan behind it to ``/scan``; a tracked target to
        ``/markers``) and the local path in use (recorded
        when it is a new object). Pass ``obs`` every cycle or never. Buffered: the cycles of one
        ``chunk_period_s`` are encoded together with numpy; ~10 µs per cycle in all (measured)."""
        self._rows.append(row)
        if obs is not None:
            self._twists.append(obs.twist)
            if obs.obstacles is not self._cloud_obj:
                self._cloud(row[self._it], obs.obstacles)
            if obs.target is not None and obs.target is not self._target_obj:
                self._target(row[self._it], obs.target)
        if local_path is not None and local_path is not self._local_obj:
            self._local_obj = local_path
            self.record_local_path(row[self._it], local_path)
        if row[self._it] >= self._flush_at:
            self._flush_rows()

    def record_table(self, table: np.ndarray) -> None:
        """Many cycles at once: an n × len(columns) array (rows in time order), split into chunks."""
        table = np.asarray(table, dtype=float)
        if table.ndim != 2 or table.shape[1] != len(self.columns):
            raise ConfigError(f"{self.path}: expected an n × {len(self.columns)} table, got {table.shape}")
        self._flush_rows()
        t = table[:, self._it]
        i = 0
        while i < len(table):
            j = max(i + 1, int(np.searchsorted(t, t[i] + self._period, side="right")))
            self._write_cycles(table[i:j], None)
            self._file.flush_chunk()
            i = j

    # -- occasional messages ------------------------------------------------------------------------
    def record_event(self, event: dict[str, Any]) -> None:
        """A run / navigator event (a dict with ``t`` in s) on ``/gerona/events`` as JSON."""
        super().record_event(event)
        self._events += 1

    def _cloud(self, t_s: float, cloud: np.ndarray) -> None:
        first = self._cloud_obj is None
        self._cloud_obj = cloud
        t_ns = self._stamp(t_s)
        lidar: Any = getattr(self._scanner, "lidar", None)
        ranges = getattr(lidar, "last_scan", None)
        if ranges is not None:
            cfg = lidar.config
            data = rm.encode_laser_scan(
                t_ns, T.LASER_FRAME, lidar.angles, ranges, cfg.range_min_m, cfg.range_max_m, cfg.period_s
            )
            self._message(T.SCAN, T.TYPES[T.SCAN], t_ns, data)
        if first and not len(cloud):
            return  # no sensor (yet): nothing to show
        pc = rm.encode_point_cloud(t_ns, T.BASE_FRAME, cloud)
        self._message(T.OBSTACLE_CLOUD, T.TYPES[T.OBSTACLE_CLOUD], t_ns, pc)

    def _target(self, t_s: float, target: Any) -> None:
        if t_s - self._target_t < 0.1:
            return  # at most 10 Hz
        self._target_obj, self._target_t = target, t_s
        t_ns = self._stamp(t_s)
        self._message(T.MARKERS, _MARKERS, t_ns, rm.encode_marker_array(t_ns, [target_marker(target)]))

    def _message(self, topic: str, msgtype: str, t_ns: int, data: bytes) -> None:
        self._file.add_message(self._file.channel(topic, msgtype), t_ns, data)

    # -- the per-cycle block ------------------------------------------------------------------------
    def _build_block(self) -> None:
        """The fixed-layout message records of one cycle, concatenated (see the module table)."""
        cols = self.columns
        has = set(cols)
        kinds = {
            "omni": {"cmd_vx", "cmd_vy", "cmd_omega"},
            "unicycle": {"cmd_v", "cmd_omega"},
            "ackermann": {"cmd_v", "cmd_steer"},
            "bi_steer": {"cmd_v", "cmd_steer_front", "cmd_steer_rear"},
        }
        self._cmd_kind = next((k for k, need in kinds.items() if need <= has), None)
        m, o, b = T.MAP_FRAME, T.ODOM_FRAME, T.BASE_FRAME
        frames = [(o, b)] if self._static_map_odom else [(m, o), (o, b)]
        parts: list[tuple[str, str, rm.FixedLayout]] = [
            (T.GROUND_TRUTH, T.TYPES[T.GROUND_TRUTH], rm.odometry_layout(m, b)),
            (T.ODOM, T.TYPES[T.ODOM], rm.odometry_layout(o, b)),
            (T.TF, T.TYPES[T.TF], rm.tf_layout(frames)),
        ]
        if self._cmd_kind is not None:
            parts.append((T.CMD_VEL, T.TYPES[T.CMD_VEL], rm.twist_layout()))
        if self._cmd_kind in ("ackermann", "bi_steer"):
            parts.append((T.ACKERMANN_CMD, T.TYPES[T.ACKERMANN_CMD], rm.ackermann_layout(b)))
        label = ",".join(cols)
        parts.append((T.TRAJECTORY, T.TYPES[T.TRAJECTORY], rm.float64_array_layout(label, len(cols))))
        self._parts = parts
        records: list[tuple[str, rm.FixedLayout]] = []
        cids = []
        for topic, msgtype, layout in parts:
            cids.append(self._file.channel(topic, msgtype))
            head = message_header(cids[-1], layout.size)
            records.append((topic, layout.with_prefix(head, message_header_slots())))
        self._block = rm.RecordBlock(records)
        self._block_parts = [
            (cid, self._block.offsets[t]) for cid, (t, _, _) in zip(cids, parts, strict=True)
        ]

    def _flush_rows(self) -> None:
        if not self._begun:
            return
        if self._rows:
            table = np.asarray(self._rows, dtype=float)
            tw = np.asarray(self._twists, dtype=float) if len(self._twists) == len(self._rows) else None
            self._rows, self._twists = [], []
            self._write_cycles(table, tw)
            self._flush_at = self._t_last + self._period
        self._file.flush_chunk()

    def _write_cycles(self, tab: np.ndarray, twist: np.ndarray | None) -> None:
        """Encode n cycles (``tab`` n × columns; measured ``twist`` n × 3 or None) into the chunk."""
        n = len(tab)
        ix = self._ix

        def col(name: str, default: np.ndarray | float = 0.0) -> np.ndarray:
            j = ix.get(name)
            return tab[:, j] if j is not None else np.broadcast_to(default, (n,))

        self._stamp(float(tab[:, self._it].max()))  # within ROS time's range (and finite)
        t_ns = np.maximum(np.rint(tab[:, self._it] * 1e9), 0).astype(np.uint64) + np.uint64(self._start_ns)
        sec, nsec = t_ns // 1_000_000_000, t_ns % 1_000_000_000
        x, y, yaw = col("x"), col("y"), col("yaw")
        vx, vy, w = col("vx"), col("vy"), col("omega")
        ox, oy, oyaw = col("obs_x", x), col("obs_y", y), col("obs_yaw", yaw)
        if twist is not None:
            mvx, mvy, mw = twist[:, 0], twist[:, 1], twist[:, 2]
        else:
            mvx, mvy, mw = vx, vy, w
        # map → odom = T(truth) · T(pose source)⁻¹: the pose source's error, as a localisation would publish
        d = yaw - oyaw
        c, s = np.cos(d), np.sin(d)
        half = 0.5 * np.stack([yaw, oyaw, d])
        qz, qw = np.sin(half), np.cos(half)
        v: dict[str, Any] = {}
        for topic, _, _ in self._parts:
            v.update(_fields(topic, log=t_ns, pub=t_ns))
        gt = _fields(T.GROUND_TRUTH, sec=sec, nsec=nsec, x=x, y=y, qz=qz[0], qw=qw[0], vx=vx, vy=vy, wz=w)
        odom = _fields(T.ODOM, sec=sec, nsec=nsec, x=ox, y=oy, qz=qz[1], qw=qw[1], vx=mvx, vy=mvy, wz=mw)
        tf: dict[str, Any] = {}
        j = 0  # the transform odom → base_link: after map → odom unless that one is static
        if not self._static_map_odom:
            tx, ty = x - (c * ox - s * oy), y - (s * ox + c * oy)
            tf = {"sec0": sec, "nsec0": nsec, "x0": tx, "y0": ty, "qz0": qz[2], "qw0": qw[2]}
            j = 1
        tf.update({f"sec{j}": sec, f"nsec{j}": nsec, f"x{j}": ox, f"y{j}": oy})
        tf.update({f"qz{j}": qz[1], f"qw{j}": qw[1]})
        v.update(**gt, **odom, **_fields(T.TF, **tf), **{f"{T.TRAJECTORY}.data": tab})
        if self._cmd_kind is not None:
            cvx, cvy, cw = self._command_twist(col)
            v.update(_fields(T.CMD_VEL, vx=cvx, vy=cvy, wz=cw))
        if self._cmd_kind in ("ackermann", "bi_steer"):
            steer = col("cmd_steer") if self._cmd_kind == "ackermann" else col("cmd_steer_front")
            v.update(_fields(T.ACKERMANN_CMD, sec=sec, nsec=nsec, steer=steer, speed=col("cmd_v")))
        self._file.add_block(self._block.encode(n, v), self._block_parts, t_ns)
        self._cycles += n
        self._t_last = float(tab[-1, self._it])

    def _command_twist(self, col: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The command as body velocity (vx, vy, ω); steering robots through their kinematics."""
        if self._cmd_kind == "omni":
            return col("cmd_vx"), col("cmd_vy"), col("cmd_omega")
        v = col("cmd_v")
        if self._cmd_kind == "unicycle":
            return v, np.zeros_like(v), col("cmd_omega")
        L = self._wheelbase
        if self._cmd_kind == "ackermann":  # rear-axle reference point
            return v, np.zeros_like(v), v * np.tan(col("cmd_steer")) / L
        tf, tr = np.tan(col("cmd_steer_front")), np.tan(col("cmd_steer_rear"))
        beta = np.arctan(0.5 * (tf + tr))  # side-slip of the centre point
        return v * np.cos(beta), v * np.sin(beta), v * np.cos(beta) * (tf - tr) / L


def record_run(
    result: Any,
    file: str | os.PathLike[str],
    *,
    wheelbase_m: float | None = None,
    compression: str = "zstd",
    start_time_s: float | None = None,
) -> Path:
    """Write the MCAP log of a finished ``RunResult`` (trajectory, path, footprint, obstacles, events,
    metrics) and return its path. Without live recording there is no scan, obstacle cloud or local
    path, and ``/odom`` carries the true twist. ``wheelbase_m`` (for a steering robot's ``/cmd_vel``)
    defaults to the scenario robot's, ``start_time_s`` (the log time of t = 0) to the scenario's
    ``sim.log_start_time_s`` or the fixed default. map → odom is static when the trajectory's pose
    source (``obs_x, obs_y, obs_yaw``) is the truth throughout.

    Raises:
        ConfigError: the file cannot be written, or the trajectory lacks ``t, x, y, yaw``.
    """
    traj = result.trajectory
    columns = list(traj)
    scn = getattr(result, "scenario", None)
    if wheelbase_m is None:
        wheelbase_m = _scenario_wheelbase(scn)
    if start_time_s is None:
        start_time_s = getattr(getattr(scn, "sim", None), "log_start_time_s", None)
    truth = all(
        k not in traj or np.array_equal(np.asarray(traj[k]), np.asarray(traj[t]))
        for k, t in (("obs_x", "x"), ("obs_y", "y"), ("obs_yaw", "yaw"))
    )
    with RunRecorder(file, compression=compression, start_time_s=start_time_s) as rec:
        rec.begin(
            columns=columns,
            path=getattr(result, "path", None),
            footprint=getattr(result, "footprint", None),
            obstacles=tuple(getattr(result, "obstacles", ())),
            wheelbase_m=wheelbase_m,
            metadata=_run_metadata(result),
            static_map_odom=truth,
        )
        n = len(traj["t"])
        rec.record_table(np.column_stack([np.asarray(traj[c], dtype=float) for c in columns]).reshape(n, -1))
        return rec.finish(result)


def _scenario_wheelbase(scn: Any) -> float | None:
    robot = getattr(scn, "robot", None)
    if robot is None:
        return None
    wb = getattr(robot, "wheelbase_m", None)
    if wb is None and getattr(robot, "preset", None):
        from gerona.errors import GeronaError
        from gerona.robots import load_robot

        try:
            wb = load_robot(robot.preset).wheelbase_m
        except (GeronaError, KeyError, AttributeError):
            wb = None
    return wb


__all__ = ["LoggedRun", "RunRecorder", "load_run", "read_run", "record_run", "repair", "start_ns"]
