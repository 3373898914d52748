"""The log conventions of `gerona.io.topics`, read back with ``rosbags`` (an independent reader): the topic
names and types of a simulator log and of a bridge log, ``/scan`` as a REP-117 LaserScan, ``/tf_static``,
a real start time (fixed by default, configurable), and logs of the first format (``/path``, times from
0) still read by ``read_run`` and ``gerona plot``. That the bridge's live topics carry its log's names is
checked on a real rosmaster in ``tests/ros/test_ros_integration.py``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import gerona
from gerona.errors import ConfigError, GeronaError
from gerona.io import topics as T
from gerona.io.mcap_bridge import BridgeRecorder
from gerona.io.mcap_log import RunRecorder, read_run, record_run
from gerona.path import Path as GPath
from gerona.path import PathSequence
from gerona.sim.lidar import LidarConfig, _beam_angles
from gerona.sim.runner import resolve_scenario

rosbags_highlevel = pytest.importorskip("rosbags.highlevel")

LOGS = Path(__file__).resolve().parents[1] / "data" / "logs"
START_NS = 946_684_800 * 10**9  # 2000-01-01T00:00:00Z
T0 = 1_700_000_000.0  # a ROS clock


def _bag(path: Path) -> tuple[dict[str, str], dict[str, list[tuple[int, Any]]]]:
    types: dict[str, str] = {}
    msgs: dict[str, list[tuple[int, Any]]] = {}
    with rosbags_highlevel.AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, ts, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append((ts, reader.deserialize(raw, conn.msgtype)))
    return types, msgs


def _frames(tf_msg: Any) -> list[tuple[str, str, float, float]]:
    return [
        (t.header.frame_id, t.child_frame_id, t.transform.translation.x, t.transform.translation.y)
        for t in tf_msg.transforms
    ]


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    """A live-recorded car run with a lidar (``gerona run ackermann_u_curve --record``)."""
    f = tmp_path_factory.mktemp("conv") / "car.mcap"
    return f, gerona.simulate("ackermann_u_curve", duration_s=3.0, record=f)


def test_a_simulator_log_has_the_table_names_and_types(sim_log: tuple[Path, Any]) -> None:
    f, res = sim_log
    types, msgs = _bag(f)
    assert {t: T.TYPES.get(t) for t in types} == types  # every topic is in the table, with its type
    assert set(types) == {
        T.GROUND_TRUTH, T.ODOM, T.TF, T.TF_STATIC, T.CMD_VEL, T.ACKERMANN_CMD, T.TRAJECTORY,
        T.PLAN, T.MARKERS, T.SCAN, T.OBSTACLE_CLOUD, T.METRICS,
    }  # fmt: skip
    assert not {"/path", "/local_path", "/cmd_ackermann"} & set(types)
    # the first message is at the fixed start time, 2000-01-01T00:00:00Z; stamps are absolute too
    first = min(ts for items in msgs.values() for ts, _ in items)
    assert first == START_NS
    odom = msgs[T.ODOM]
    stamp = odom[-1][1].header.stamp
    assert stamp.sec * 10**9 + stamp.nanosec == odom[-1][0] == START_NS + round(res.trajectory["t"][-1] * 1e9)
    # static: map → odom (a ground-truth pose source) and base_link → laser; /tf the moving part only
    assert len(msgs[T.TF_STATIC]) == 1
    assert _frames(msgs[T.TF_STATIC][0][1]) == [("map", "odom", 0.0, 0.0), ("base_link", "laser", 0.0, 0.0)]
    assert {tuple(f[:2] for f in _frames(m)) for _, m in msgs[T.TF]} == {(("odom", "base_link"),)}


def test_the_scan_is_a_laser_scan_of_the_lidar(sim_log: tuple[Path, Any]) -> None:
    _, msgs = _bag(sim_log[0])
    lidar = resolve_scenario("ackermann_u_curve").sensors.lidar
    assert lidar is not None
    angles = _beam_angles(math.radians(lidar.fov_deg), math.radians(lidar.resolution_deg))
    scans, clouds = msgs[T.SCAN], msgs[T.OBSTACLE_CLOUD]
    assert len(scans) == len(clouds) == 3.0 * 10 + 1  # 10 Hz, and the first one at t = 0
    for (ts, sc), (tc, pc) in zip(scans, clouds, strict=True):
        assert ts == tc and sc.header.frame_id == "laser" and len(sc.ranges) == len(angles)
        assert (sc.angle_min, sc.angle_max, sc.angle_increment) == pytest.approx(
            (angles[0], angles[-1], angles[1] - angles[0]), abs=1e-6
        )
        assert (sc.range_min, sc.range_max) == pytest.approx((lidar.range_min_m, lidar.range_max_m))
        # the scan's returns are the cloud's points (laser at the base's origin), the rest +inf
        hit = np.isfinite(sc.ranges)
        assert np.isposinf(sc.ranges[~hit]).all() and hit.any() and not hit.all()
        a = sc.angle_min + sc.angle_increment * np.flatnonzero(hit)
        xy = np.column_stack([sc.ranges[hit] * np.cos(a), sc.ranges[hit] * np.sin(a)])
        pts = np.frombuffer(pc.data.tobytes(), dtype="<f4").reshape(-1, 3)[:, :2]
        np.testing.assert_allclose(xy, pts, atol=1e-5)


def test_a_laser_scan_keeps_rep117_infinities(tmp_path: Path) -> None:
    """-inf (a surface nearer than range_min) and +inf (no return) survive; the angles are the beams'."""
    cfg = LidarConfig(
        range_min_m=0.1, range_max_m=8.0, fov_deg=270, rate_hz=20.0, mount_x_m=0.3
    )
    angles = _beam_angles(cfg.fov_rad, cfg.resolution_rad)
    ranges = np.full(len(angles), np.inf)
    ranges[:3] = -np.inf
    ranges[100:110] = 2.5
    lidar = SimpleNamespace(angles=angles, config=cfg, last_scan=ranges)
    fake = SimpleNamespace(lidar=lidar, pose_is_truth=False)
    with RunRecorder(tmp_path / "scan.mcap") as rec:
        rec.begin(columns=("t", "x", "y", "yaw"), simulator=fake)
        cloud = np.array([[2.5, 0.0]])
        obs = SimpleNamespace(twist=(0.0, 0.0, 0.0), obstacles=cloud, target=None)
        rec.record_cycle((0.0, 0.0, 0.0, 0.0), obs)
    _, msgs = _bag(tmp_path / "scan.mcap")
    (_, sc), = msgs[T.SCAN]
    np.testing.assert_array_equal(sc.ranges, ranges.astype(np.float32))
    assert (sc.angle_min, sc.angle_max) == pytest.approx((-math.radians(135), math.radians(135)))
    assert sc.angle_increment == pytest.approx(math.radians(1.0)) and sc.scan_time == pytest.approx(0.05)
    assert (sc.range_min, sc.range_max) == pytest.approx((0.1, 8.0)) and len(sc.intensities) == 0
    assert _frames(msgs[T.TF_STATIC][0][1]) == [("base_link", "laser", pytest.approx(0.3), 0.0)]


def test_the_start_time_is_configurable_and_checked(tmp_path: Path) -> None:
    scn = resolve_scenario("summit_vinyl_lemniscate")
    sim = {**scn.sim.model_dump(), "log_start_time_s": 1_750_000_000.5}
    later = scn.with_overrides(sim=sim, duration_s=1.0)
    res = gerona.simulate(later, record=tmp_path / "later.mcap")
    d = read_run(tmp_path / "later.mcap")
    assert d["t0_s"] == pytest.approx(1_750_000_000.5, abs=1e-9)
    assert d["info"]["start_time_s"] == 1_750_000_000.5
    np.testing.assert_array_equal(d["trajectory"]["t"], res.trajectory["t"])  # the run's times, exactly
    _, msgs = _bag(tmp_path / "later.mcap")
    assert min(ts for items in msgs.values() for ts, _ in items) == 1_750_000_000_500_000_000
    # the library argument, and record_run taking the scenario's
    with RunRecorder(tmp_path / "zero.mcap", start_time_s=0.0) as rec:
        rec.begin(columns=("t", "x", "y", "yaw"))
        rec.record_cycle((0.0, 0.0, 0.0, 0.0))
        rec.record_cycle((0.5, 0.0, 0.0, 0.0))
    assert read_run(tmp_path / "zero.mcap")["t0_s"] == 0.0
    post = read_run(record_run(res, tmp_path / "post.mcap"))
    assert post["t0_s"] == pytest.approx(1_750_000_000.5, abs=1e-9)
    for bad in (-1.0, math.nan, math.inf, 2.0**31, True, "2000"):
        with pytest.raises(ConfigError, match="start_time_s"):
            RunRecorder(tmp_path / "bad.mcap", start_time_s=bad)  # type: ignore[arg-type]
    assert not (tmp_path / "bad.mcap").exists()  # refused before the file is created
    with pytest.raises(GeronaError, match="log_start_time_s"):
        scn.with_overrides(sim={**scn.sim.model_dump(), "log_start_time_s": -5})
    # a run that would end past ROS time's range (2038) is refused by name
    with RunRecorder(tmp_path / "late.mcap", start_time_s=2.0**31 - 2) as rec:
        rec.begin(columns=("t", "x", "y", "yaw"))
        with pytest.raises(ConfigError, match="ROS time"):
            rec.record_table(np.array([[0.0, 0, 0, 0], [5.0, 0, 0, 0]]))


def test_a_simulator_log_is_the_same_bytes_every_run(sim_log: tuple[Path, Any], tmp_path: Path) -> None:
    """No wall clock in the log: every message of a second run is the same (the metrics hold its wall
    time, so they are compared without it)."""
    f, _ = sim_log
    again = tmp_path / "again.mcap"
    gerona.simulate("ackermann_u_curve", duration_s=3.0, record=again)
    a, b = _raw(f), _raw(again)
    assert len(a) == len(b) > 900
    for (ta, topic_a, da), (tb, topic_b, db) in zip(a, b, strict=True):
        assert (ta, topic_a) == (tb, topic_b)
        if topic_a == T.METRICS:
            ma, mb = json.loads(da[8:-1]), json.loads(db[8:-1])
            ma.pop("wall_time_s"), mb.pop("wall_time_s")
            assert ma == mb
        else:
            assert da == db, topic_a


def _raw(path: Path) -> list[tuple[int, str, bytes]]:
    from mcap.reader import make_reader

    with path.open("rb") as fh:
        it = make_reader(fh).iter_messages(log_time_order=True)
        return [(m.log_time, c.topic, m.data) for _, c, m in it]


def test_a_bridge_log_has_the_table_names_and_its_clock(tmp_path: Path) -> None:
    f = tmp_path / "bridge.mcap"
    plan = PathSequence([GPath(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]]), frame="odom")])
    with BridgeRecorder(f) as rec:
        rec.begin(T0, columns=("t", "x", "y", "yaw"), metadata={"topics": {T.PLAN: "/robot/plan"}})
        rec.record_global_path(T0, plan)
        rec.record_local_path(T0, plan[0])
        for k in range(20):
            t = T0 + 0.05 * k
            rec.record_odometry(t, (0.05 * k, 0.0, 0.0), (1.0, 0.0, 0.0))
            rec.record_command(t, (1.0, 0.0, 0.1), (1.0, 0.1))
            rec.record_cycle((t, 0.05 * k, 0.0, 0.0))
        rec.record_cloud(T0 + 1.0, np.array([[1.0, 0.5]]))
        rec.record_odometry(T0 + 1.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), frame="odom_combined")
        rec.record_event({"t": T0 + 1.0, "kind": "result", "status": "success"})
        rec.finish({"results": {"success": 1}})
    types, msgs = _bag(f)
    assert {t: T.TYPES.get(t) for t in types} == types
    assert set(types) == {
        T.TF_STATIC, T.PLAN, T.LOCAL_PLAN, T.ODOM, T.TF, T.CMD_VEL, T.ACKERMANN_CMD, T.TRAJECTORY,
        T.OBSTACLE_CLOUD, T.EVENTS, T.METRICS,
    }  # fmt: skip
    assert min(ts for items in msgs.values() for ts, _ in items) == round(T0 * 1e9)  # the node's clock
    # map → odom (the bridge takes them as one frame) once at the start, another odometry frame when seen
    assert [_frames(m) for _, m in msgs[T.TF_STATIC]] == [
        [("map", "odom", 0.0, 0.0)],
        [("map", "odom_combined", 0.0, 0.0)],
    ]
    assert {tuple(f[:2] for f in _frames(m)) for _, m in msgs[T.TF]} == {
        (("odom", "base_link"),),
        (("odom_combined", "base_link"),),
    }
    d = read_run(f)
    assert d["info"]["topics"] == {T.PLAN: "/robot/plan"} and len(d["paths"]) == 1
    assert d["t0_s"] == pytest.approx(T0) and d["trajectory"]["t"][-1] == pytest.approx(0.95, abs=1e-6)


@pytest.mark.parametrize("name", ["sim_v1.mcap", "bridge_v1.mcap"])
def test_logs_of_the_first_format_still_read_and_plot(name: str, tmp_path: Path) -> None:
    """Logs written by the project before these conventions (tests/data/logs/README.md): the plan on
    ``/path``, a simulator log's times from 0, ``/cmd_ackermann``."""
    from gerona.cli.main import app

    d = read_run(LOGS / name)
    assert d["complete"] and "/path" in d["topics"] and "/plan" not in d["topics"]
    assert d["path"] is not None and d["path"].total_length > 1.0
    t = d["trajectory"]["t"]
    if name == "sim_v1.mcap":
        assert d["t0_s"] == 0.0 and len(d["paths"]) == 1 and "/cmd_ackermann" in d["topics"]
        np.testing.assert_allclose(t, 0.02 * np.arange(len(t)), rtol=0, atol=1e-12)
        assert t[-1] == pytest.approx(4.0) and d["metrics"]["duration_s"] == pytest.approx(4.0)
    else:
        assert d["t0_s"] == pytest.approx(T0) and [pt for pt, _ in d["paths"]] == pytest.approx([0.0, 1.0])
        np.testing.assert_allclose(t, 0.02 * np.arange(100), atol=1e-6)
        assert [e["t"] for e in d["events"]] == [pytest.approx(2.0, abs=1e-6)]
    res = CliRunner().invoke(app, ["plot", str(LOGS / name), "--plot", str(tmp_path / "fig"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert len(out["plots"]) == 3 and out["paths"] == len(d["paths"]) and out["complete"]
