"""Reading run logs written by :mod:`gerona.io.mcap_log`, :mod:`gerona.io.mcap_bridge` (or any ROS 2 MCAP
file with the same topics) back into a trajectory, the global path(s), events and metrics — complete files
and files cut off mid-write alike. Times read back are relative to the log's start (`read_run`'s
``t0_s``), so a simulator log (its run starts at a fixed epoch) and a bridge log (absolute ROS time) read
alike. Logs of the first format (topic ``/path``, a simulator log's times from 0) read as well."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from mcap.records import Channel, Message, Metadata, Schema

from gerona.errors import ConfigError, PathError
from gerona.io import ros2_msgs as rm
from gerona.io import topics as T
from gerona.io.mcap_file import ScanState, scan_file

_ODOMETRY = (T.GROUND_TRUTH, T.ODOM)
#: topics whose message bytes `read_run` keeps (others are only counted)
_KEEP = (T.TRAJECTORY, T.GROUND_TRUTH, T.ODOM, T.PLAN, T.EVENTS, T.METRICS)


def _trajectory_from_rows(raw: list[bytes]) -> dict[str, np.ndarray]:
    """The columns of ``/gerona/trajectory`` messages (all of one layout: decoded in one numpy step)."""
    labels, first = rm.decode_float64_array(raw[0])
    cols = labels[0].split(",") if labels and labels[0] else [f"c{j}" for j in range(first.size)]
    size = len(raw[0])
    if all(len(b) == size for b in raw):
        off = size - 8 * first.size
        table = np.frombuffer(b"".join(raw), dtype=np.uint8).reshape(len(raw), size)[:, off:]
        table = np.ascontiguousarray(table).view("<f8").reshape(len(raw), first.size)
    else:
        table = np.array([rm.decode_float64_array(b)[1] for b in raw])
    return {c: np.ascontiguousarray(table[:, j], dtype=float) for j, c in enumerate(cols)}


def _trajectory_from_odometry(raw: list[bytes], t0_ns: int) -> dict[str, np.ndarray]:
    """t, x, y, yaw, vx, vy, omega, speed of Odometry messages (a log without ``/gerona/trajectory``);
    ``t`` is the message stamp less ``t0_ns``, the log's start."""
    rows = []
    for b in raw:
        stamp, _, _, pose, twist = rm.decode_odometry(b)
        t = (stamp - t0_ns) * 1e-9
        rows.append((t, pose[0], pose[1], float(rm.yaw_of(pose[5], pose[6])), twist[0], twist[1], twist[5]))
    a = np.array(rows, dtype=float).reshape(-1, 7)
    out = {
        k: np.ascontiguousarray(a[:, j]) for j, k in enumerate(("t", "x", "y", "yaw", "vx", "vy", "omega"))
    }
    out["speed"] = np.hypot(out["vx"], out["vy"])
    return out


def _path_from(raw: bytes, info: dict[str, Any]) -> Any:
    """A PathSequence from a ``nav_msgs/Path`` and the segment table of the run's metadata."""
    from gerona.path import Path as GPath
    from gerona.path import PathSequence

    frame, xy, _ = rm.decode_path(raw)
    whole = [{"points": len(xy), "forward": True}]
    segs, i = [], 0
    try:
        segs_info = info.get("path_segments") or whole
        if sum(int(s["points"]) for s in segs_info) != len(xy):
            segs_info = whole  # a replanned path: the table describes the first one only
        for s in segs_info:
            n = int(s["points"])
            segs.append(GPath(xy[i : i + n], forward=bool(s.get("forward", True)), frame=frame or "map"))
            i += n
        return PathSequence(segs)
    except (PathError, KeyError, TypeError, ValueError):
        return None


def _relative_event(event: Any, shift_s: float) -> Any:
    """An event with its numeric ``t`` made relative to the log's start (``t + shift_s``)."""
    t = event.get("t") if isinstance(event, dict) else None
    if isinstance(t, int | float) and not isinstance(t, bool):
        event["t"] = t + shift_s
    return event


def _run_start_s(info: dict[str, Any]) -> float:
    """The log time of t = 0 of a simulator log's trajectory rows and events (its ``start_time_s``);
    0 for a bridge log (absolute times) and a log of the first format (times from 0)."""
    t = info.get("start_time_s")
    return float(t) if isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t) else 0.0


def read_run(file: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a run log.

    Returns a dict: ``trajectory`` (column → array; exact from ``/gerona/trajectory``, else t, x, y, yaw,
    vx, vy, omega, speed from ``/ground_truth/odom`` or ``/odom``), ``path`` (the first ``/plan``
    message — ``/path`` in a log of the first format — as a ``PathSequence``, None if there is none or it
    holds no path: the plan the run started with), ``paths`` (every such message that holds a path, as
    ``(t_s, PathSequence)`` in time order:
    a navigation run that replans has several, the last one is what the robot ended up following),
    ``events`` (list of dicts), ``metrics`` (dict or None), ``info`` (the ``gerona`` metadata), ``topics``
    (topic → ``{"type", "count"}``), ``message_count``, ``t0_s``, ``start_s``, ``end_s``,
    ``duration_s``, ``complete`` (the file has its footer), ``truncated`` and ``warning`` (why reading
    stopped early, or None). A file cut off mid-write reads up to its last complete chunk.

    Times are relative to the log's start, ``t0_s`` = the log time of its earliest message (absolute, s;
    ≈ 1.7e9 for a ROS bridge log, the start time — by default 2000-01-01T00:00:00Z, 946684800 — for a
    simulator log, 0 for a simulator log of the first format): the trajectory's ``t``, the ``t_s`` of
    ``paths``, each event's ``t``, ``start_s`` (so 0.0) and ``end_s`` (= ``duration_s``). A simulator
    run's times read back exactly as the run had them.

    Raises:
        ConfigError: the file is missing, not an MCAP file, or holds no readable message.
    """
    p = Path(file)
    state = ScanState()
    sc = _scan(p, state)
    if not sc.counts:
        why = f" ({state.error})" if state.error else ""
        raise ConfigError(f"{p}: the log holds no readable message{why}")
    kept, t_lo, t_hi = sc.kept, sc.t_lo, sc.t_hi
    # rows and events hold the run's time (from start_time_s) in a simulator log, absolute time in a
    # bridge log: shift both to the log's start (exactly 0 for a simulator log that starts at t = 0)
    shift_s = (round(_run_start_s(sc.info) * 1e9) - int(t_lo)) * 1e-9
    traj = _trajectory(kept, int(t_lo), shift_s)
    order = sorted(range(len(sc.path_ns)), key=sc.path_ns.__getitem__)  # stable: file order at equal times
    paths = [((sc.path_ns[k] - t_lo) * 1e-9, _path_from(kept[T.PLAN][k], sc.info)) for k in order]
    events = [_relative_event(json.loads(rm.decode_string(b)), shift_s) for b in kept[T.EVENTS]]
    warning = None
    if not state.complete:
        warning = f"{p}: the log is cut off (no footer); read up to its last complete chunk" + (
            f" ({state.error})" if state.error else ""
        )
    return {
        "file": str(p),
        "trajectory": traj,
        "path": paths[0][1] if paths else None,
        "paths": [(t, ps) for t, ps in paths if ps is not None],
        "events": events,
        "metrics": json.loads(rm.decode_string(kept[T.METRICS][-1])) if kept[T.METRICS] else None,
        "info": sc.info,
        "topics": {
            ch.topic: {"type": sc.schemas.get(ch.schema_id, ""), "count": sc.counts.get(cid, 0)}
            for cid, ch in sorted(sc.channels.items())
        },
        "message_count": sum(sc.counts.values()),
        "t0_s": t_lo * 1e-9,
        "start_s": 0.0,
        "end_s": (t_hi - t_lo) * 1e-9,
        "duration_s": (t_hi - t_lo) * 1e-9,
        "complete": state.complete,
        "truncated": not state.complete,
        "warning": warning,
    }


@dataclass
class _Scanned:
    """What one pass over a log's records keeps: schema names, channels, message counts per channel, the
    messages of the `_KEEP` topics (and the log time of each plan), the run's metadata, the time span."""

    schemas: dict[int, str] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    kept: dict[str, list[bytes]] = field(default_factory=lambda: {t: [] for t in _KEEP})
    path_ns: list[int] = field(default_factory=list)  # the log time of each kept /path message
    info: dict[str, Any] = field(default_factory=dict)
    t_lo: float = math.inf
    t_hi: float = -math.inf


def _scan(p: Path, state: ScanState) -> _Scanned:
    """One pass over the records of the log ``p`` (what `read_run` needs of them)."""
    sc = _Scanned()
    kept = sc.kept
    for rec in scan_file(p, state):
        if isinstance(rec, Message):
            ch = sc.channels.get(rec.channel_id)
            if ch is None:
                continue
            sc.counts[ch.id] = sc.counts.get(ch.id, 0) + 1
            sc.t_lo, sc.t_hi = min(sc.t_lo, rec.log_time), max(sc.t_hi, rec.log_time)
            topic = T.LEGACY.get(ch.topic, ch.topic)
            if topic in kept and not (topic in _ODOMETRY and kept[T.TRAJECTORY]):
                kept[topic].append(rec.data)  # odometry only while there is no exact trajectory
                if topic == T.PLAN:
                    sc.path_ns.append(rec.log_time)
        elif isinstance(rec, Channel):
            sc.channels.setdefault(rec.id, rec)
        elif isinstance(rec, Schema):
            sc.schemas.setdefault(rec.id, rec.name)
        elif isinstance(rec, Metadata) and rec.name == "gerona" and "run" in rec.metadata:
            try:
                sc.info = json.loads(rec.metadata["run"])
            except json.JSONDecodeError:
                sc.info = {}
    return sc


def _trajectory(kept: dict[str, list[bytes]], t_lo_ns: int, shift_s: float) -> dict[str, np.ndarray]:
    """The trajectory: exact from the trajectory rows (shifted to the log's start), else from the ground
    truth's or the odometry's messages, else empty."""
    if kept[T.TRAJECTORY]:
        traj = _trajectory_from_rows(kept[T.TRAJECTORY])
        if "t" in traj and shift_s:
            traj["t"] = traj["t"] + shift_s
        return traj
    if kept[T.GROUND_TRUTH] or kept[T.ODOM]:
        return _trajectory_from_odometry(kept[T.GROUND_TRUTH] or kept[T.ODOM], t_lo_ns)
    return {}


class _Disc:
    """A logged circular obstacle (what `gerona.viz.plot_run` draws)."""

    def __init__(self, x: float, y: float, radius: float) -> None:
        self.x, self.y, self.radius = x, y, radius


class _Outline:
    """A logged box / polygon obstacle: its world-frame outline."""

    def __init__(self, vertices: np.ndarray) -> None:
        self.vertices = np.asarray(vertices, dtype=float)

    def polygon(self) -> np.ndarray:
        return self.vertices

    def to_shapely(self) -> Any:
        import shapely

        return shapely.Polygon(self.vertices)


def _obstacles(info: dict[str, Any]) -> tuple[Any, ...]:
    out: list[Any] = []
    for d in info.get("obstacles", []):
        if d.get("type") == "circle":
            out.append(_Disc(d["x"], d["y"], d["radius"]))
        elif d.get("type") == "box":
            c, s = math.cos(d["yaw"]), math.sin(d["yaw"])
            hl, hw = 0.5 * d["length"], 0.5 * d["width"]
            local = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
            out.append(
                _Outline(np.array([(d["x"] + c * a - s * b, d["y"] + s * a + c * b) for a, b in local]))
            )
        elif d.get("type") == "polygon":
            out.append(_Outline(np.asarray(d["vertices"])))
    return tuple(out)


def _summary_metrics(traj: dict[str, np.ndarray]) -> dict[str, float]:
    """The error and speed figures from the trajectory, for a log without ``/gerona/metrics``."""
    e = np.asarray(traj.get("error", []), dtype=float)
    e = e[np.isfinite(e)]
    v = np.asarray(traj.get("speed", []), dtype=float)
    t = np.asarray(traj.get("t", [0.0]), dtype=float)
    return {
        "max_error_m": float(np.max(np.abs(e))) if e.size else math.nan,
        "mean_error_m": float(np.mean(e)) if e.size else math.nan,
        "mean_abs_error_m": float(np.mean(np.abs(e))) if e.size else math.nan,
        "std_error_m": float(np.std(e)) if e.size else math.nan,
        "max_speed_mps": float(np.max(v)) if v.size else math.nan,
        "mean_speed_mps": float(np.mean(v)) if v.size else math.nan,
        "duration_s": float(t[-1] - t[0]) if t.size else 0.0,
    }


@dataclass
class LoggedRun:
    """A run read back from a log, with the attributes `gerona.viz.plot_run` uses: ``scenario`` (``name,
    controller.name, speed``), ``metrics`` (attributes as ``Metrics``), ``trajectory``, ``path`` (the
    first global path), ``paths`` (every global path as ``(t_s, PathSequence)``, in time order: more
    than one when the run replanned), ``obstacles``, ``footprint``; plus ``events`` and the raw
    `read_run` dict as ``log``. Times are relative to the log's start (``log["t0_s"]``)."""

    scenario: Any
    metrics: Any
    trajectory: dict[str, np.ndarray]
    path: Any
    events: list[dict[str, Any]] = field(default_factory=list)
    paths: list[tuple[float, Any]] = field(default_factory=list)
    obstacles: tuple[Any, ...] = ()
    footprint: Any = None
    log: dict[str, Any] = field(default_factory=dict, repr=False)


def load_run(file: str | os.PathLike[str]) -> LoggedRun:
    """`read_run` as a `LoggedRun` (for plotting). A trajectory without ``s`` / ``error`` (a log
    without ``/gerona/trajectory``) gets ``s`` = distance driven and ``error`` = NaN.

    Raises:
        ConfigError: as `read_run`, or the log has no trajectory.
    """
    from gerona.robots.footprint import Footprint

    log = read_run(file)
    traj = dict(log["trajectory"])
    if "x" not in traj or not len(traj["x"]):
        raise ConfigError(f"{file}: the log has no trajectory (no /gerona/trajectory or odometry messages)")
    if "s" not in traj:
        traj["s"] = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(traj["x"]), np.diff(traj["y"])))])
    if "error" not in traj:
        traj["error"] = np.full(len(traj["x"]), math.nan)
    if "speed" not in traj:
        traj["speed"] = np.hypot(traj.get("vx", 0.0 * traj["x"]), traj.get("vy", 0.0 * traj["x"]))
    info = log["info"]
    metrics = {**_summary_metrics(traj), **(log["metrics"] or {})}
    scenario = SimpleNamespace(
        name=info.get("scenario") or Path(file).stem,
        controller=SimpleNamespace(name=info.get("controller") or "?"),
        speed=float(info.get("speed_mps") or 0.0),
    )
    fp = info.get("footprint")
    return LoggedRun(
        scenario=scenario,
        metrics=SimpleNamespace(**{k: (math.nan if v is None else v) for k, v in metrics.items()}),
        trajectory=traj,
        path=log["path"],
        events=log["events"],
        paths=log["paths"],
        obstacles=_obstacles(info),
        footprint=Footprint(np.asarray(fp, dtype=float)) if fp else None,
        log=log,
    )
