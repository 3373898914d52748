"""Moving obstacles (gerona.sim.movers): motions, world queries, lidar, collisions, scenarios, determinism."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gerona.core import RunStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.robots import Footprint, VelocityCommand, get_preset
from gerona.sim import Simulator, World, load_scenario, parse_scenario, simulate
from gerona.sim.build import build_world
from gerona.sim.lidar import Lidar, LidarConfig
from gerona.sim.movers import ConstantVelocity, MovingObstacle, WaypointMotion
from gerona.sim.world import BoxObstacle, CircleObstacle

RECT = Footprint.rectangle(1.0, 0.5)


# -- motions ------------------------------------------------------------------------------------------
def test_waypoint_motion_by_hand() -> None:
    m = WaypointMotion(((0.0, 0.0), (2.0, 0.0), (2.0, 1.0)), 1.0)
    assert m.pose(-1.0) == (0.0, 0.0, 0.0)
    assert m.pose(1.0) == pytest.approx((1.0, 0.0, 0.0))
    assert m.pose(2.5) == pytest.approx((2.0, 0.5, math.pi / 2))
    assert m.pose(100.0) == pytest.approx((2.0, 1.0, math.pi / 2))  # stays at the last point
    loop = WaypointMotion(((0.0, 0.0), (2.0, 0.0), (2.0, 1.0)), 2.0, loop=True)
    total = 3.0 + math.sqrt(5.0)
    assert loop.length_m == pytest.approx(total)
    x, y, h = loop.pose((3.0 + 0.5 * math.sqrt(5.0)) / 2.0)  # half way along the closing leg
    assert (x, y) == pytest.approx((1.0, 0.5))
    assert h == pytest.approx(math.atan2(-1.0, -2.0))
    assert loop.pose(total / 2.0 * 3) == pytest.approx(loop.pose(total / 2.0))  # periodic


def test_constant_velocity_and_box_yaw() -> None:
    cv = ConstantVelocity(1.0, 2.0, 0.5, -0.5)
    assert cv.pose(2.0) == pytest.approx((2.0, 1.0, -math.pi / 4))
    box = MovingObstacle.box(1.0, 0.4, cv, yaw=0.3)
    assert box.pose(2.0)[2] == pytest.approx(-math.pi / 4)  # yaw follows the direction of motion
    still = MovingObstacle.box(1.0, 0.4, ConstantVelocity(1.0, 2.0), yaw=0.3)
    assert still.pose(5.0) == (1.0, 2.0, 0.3)  # not moving: its own yaw
    snap = box.at(2.0)
    assert isinstance(snap, BoxObstacle)
    assert (snap.x, snap.y, snap.yaw) == pytest.approx((2.0, 1.0, -math.pi / 4))
    assert isinstance(MovingObstacle.circle(0.3, cv).at(0.0), CircleObstacle)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: WaypointMotion(((0.0, 0.0),), 1.0), "at least 2"),
        (lambda: WaypointMotion(((0.0, 0.0), (0.0, 0.0)), 1.0), "same point"),
        (lambda: WaypointMotion(((0.0, 0.0), (1.0, 0.0)), 0.0), "speed_mps"),
        (lambda: WaypointMotion(((0.0, math.nan), (1.0, 0.0)), 1.0), "finite"),
        (lambda: ConstantVelocity(0.0, 0.0, math.inf, 0.0), "vx_mps"),
        (lambda: MovingObstacle.circle(-1.0, ConstantVelocity(0.0, 0.0)), "radius"),
        (lambda: MovingObstacle.box(1.0, 0.0, ConstantVelocity(0.0, 0.0)), "width"),
        (lambda: MovingObstacle("disc", ConstantVelocity(0.0, 0.0), radius=1.0), "kind"),
        (lambda: World((), movers=[CircleObstacle(0.0, 0.0, 1.0)]), "MovingObstacle"),
    ],
)
def test_validation(make, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError, match=match):
        make()


# -- world queries ------------------------------------------------------------------------------------
def test_world_queries_match_a_static_snapshot() -> None:
    """collides_at / clearance_at equal the static World's queries on the movers frozen at t."""
    rng = np.random.default_rng(5)
    movers = [
        MovingObstacle.circle(0.4, WaypointMotion(((-3.0, -1.0), (3.0, 1.0), (0.0, 3.0)), 0.8, loop=True)),
        MovingObstacle.box(1.2, 0.4, ConstantVelocity(-2.0, 2.0, 0.3, -0.4)),
        MovingObstacle.box(0.6, 0.6, WaypointMotion(((2.0, -2.0), (-1.0, 0.5)), 0.5)),
    ]
    static = [BoxObstacle(4.0, 4.0, 1.0, 1.0)]
    world = World(static, movers=movers)
    assert world.has_movers and not world.is_empty and len(world.movers) == 3
    for _ in range(300):
        t = float(rng.uniform(0.0, 15.0))
        x, y, yaw = rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-math.pi, math.pi)
        frozen = World([*static, *(m.at(t) for m in movers)])
        assert world.collides_at(RECT, x, y, yaw, t) == frozen.collides(RECT, x, y, yaw)
        assert world.clearance_at(RECT, x, y, yaw, t, horizon_m=3.0) == pytest.approx(
            frozen.clearance(RECT, x, y, yaw, horizon_m=3.0), abs=1e-9
        )
    # the plain queries see the static obstacles only
    assert not world.collides(RECT, *movers[1].pose(0.0)[:2], 0.0)
    assert world.collides_at(RECT, *movers[1].pose(0.0)[:2], 0.0, 0.0)


def test_world_without_movers_is_unchanged() -> None:
    w = World([CircleObstacle(0.0, 0.0, 1.0)])
    assert not w.has_movers and w.movers == ()
    assert (
        World(()).is_empty
        and not World((), movers=[MovingObstacle.circle(1.0, ConstantVelocity(0, 0))]).is_empty
    )
    edges, circles = w.mover_ray_segments(3.0)
    assert edges.shape == (0, 4) and circles.shape == (0, 3)


# -- lidar ---------------------------------------------------------------------------------------------
def _quiet_lidar(world: World) -> Lidar:
    cfg = LidarConfig(noise_std_m=0.0, resolution_deg=0.5, range_max_m=10.0)
    return Lidar(cfg, world, rng=np.random.default_rng(0))


def test_lidar_sees_a_crossing_mover_where_it_is_at_t() -> None:
    """A disc (r = 0.3 m) crossing the x axis 3 m ahead at 1 m/s: at t its hits lie on its circle there."""
    mover = MovingObstacle.circle(0.3, ConstantVelocity(3.0, -2.0, 0.0, 1.0))
    lidar = _quiet_lidar(World((), movers=[mover]))
    for t in (0.5, 2.0, 3.2):
        pts = lidar.points(0.0, 0.0, 0.0, t)
        cx, cy = 3.0, -2.0 + t
        assert len(pts) > 5
        assert np.allclose(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy), 0.3, atol=1e-9)
        nearest = float(np.min(np.hypot(pts[:, 0], pts[:, 1])))
        assert nearest == pytest.approx(math.hypot(cx, cy) - 0.3, abs=3e-3)
    # robot turned by 90°: the same disc, now to its right, in the robot frame
    pts = lidar.points(0.0, 0.0, math.pi / 2, 2.0)
    assert np.allclose(np.hypot(pts[:, 0] - 0.0, pts[:, 1] + 3.0), 0.3, atol=1e-9)


def test_a_mover_occludes_a_static_box_behind_it() -> None:
    box = BoxObstacle(5.0, 0.0, 0.2, 4.0)  # a wall 5 m ahead, 4 m wide
    mover = MovingObstacle.box(0.4, 0.4, WaypointMotion(((2.0, -3.0), (2.0, 3.0)), 1.0))
    world = World([box], movers=[mover])
    lidar = _quiet_lidar(world)
    ahead = np.flatnonzero(np.abs(lidar.angles) < 0.05)
    free = lidar.scan(0.0, 0.0, 0.0, 0.0)  # the mover is at (2, −3), out of the way
    hidden = lidar.scan(0.0, 0.0, 0.0, 3.0)  # at (2, 0), right in front
    assert np.allclose(free[ahead], 4.9 / np.cos(lidar.angles[ahead]), atol=1e-9)
    assert np.all(hidden[ahead] < 2.0)  # the wall is hidden behind the box, which reads ≈ 1.8 m
    assert np.min(hidden[ahead]) == pytest.approx(1.8, abs=1e-9)


def test_lidar_of_the_simulator_follows_the_movers() -> None:
    """Scans taken by the simulator at its time t: a lidar at the control rate sees the disc move."""
    world = World((), movers=[MovingObstacle.circle(0.3, ConstantVelocity(3.0, -2.0, 0.0, 1.0))])
    sim = Simulator(
        get_preset("differential"),
        world=world,
        lidar=LidarConfig(noise_std_m=0.0, rate_hz=50.0),
        control_rate_hz=50.0,
    )
    obs = sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    for _ in range(100):  # 2 s standing still
        obs = sim.step(VelocityCommand(0.0, 0.0))
    assert obs.t == pytest.approx(2.0)
    pts = obs.obstacles
    assert np.allclose(np.hypot(pts[:, 0] - 3.0, pts[:, 1] - 0.0), 0.3, atol=1e-9)


# -- collisions -----------------------------------------------------------------------------------------
def _standing_sim(mover: MovingObstacle) -> Simulator:
    sim = Simulator(get_preset("differential"), world=World((), movers=[mover]), control_rate_hz=50.0)
    sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    return sim


def test_a_standing_robot_is_hit_by_a_mover() -> None:
    mover = MovingObstacle.box(0.6, 0.6, ConstantVelocity(3.0, 0.0, -1.0, 0.0))
    sim = _standing_sim(mover)
    hit_t = None
    for _ in range(200):
        sim.step(VelocityCommand(0.0, 0.0))
        if sim.collided and hit_t is None:
            hit_t = sim.t
    # contact when the box's rear face (x − 0.3) meets the footprint's front (0.25): t = 2.45 s
    assert hit_t == pytest.approx(2.45, abs=0.02 + 1e-9)
    assert sim.collision_count == 1  # one contact, however long the box takes to pass through
    assert (sim.vehicle.x, sim.vehicle.y) == (0.0, 0.0)
    assert sim.t == pytest.approx(4.0) and sim.clearance() == pytest.approx(0.45)  # it has gone by


def test_a_mover_that_passes_by_is_no_collision() -> None:
    """A disc crossing 1.5 m in front of a standing robot: no collision, the least clearance as expected."""
    mover = MovingObstacle.circle(0.3, ConstantVelocity(1.5, -3.0, 0.0, 1.0))
    sim = _standing_sim(mover)
    least = math.inf
    for _ in range(300):
        sim.step(VelocityCommand(0.0, 0.0))
        least = min(least, sim.clearance())
    assert not sim.collided and sim.collision_count == 0
    assert least == pytest.approx(1.5 - 0.3 - 0.25, abs=1e-3)  # footprint front at 0.25 m


def _crossing_scenario(**mover: object) -> dict:  # type: ignore[type-arg]
    return {
        "name": "mover",
        "robot": {"preset": "differential"},
        "path": {"generator": "straight", "params": {"length_m": 12.0}},
        "controller": "unicycle_purepursuit",
        "speed": 0.5,
        "obstacles": [{"type": "box", "length": 0.6, "width": 0.6, **mover}],
        "sensors": {"lidar": {"range_max_m": 6.0, "resolution_deg": 2.0}},
        "sim": {"duration_s": 40.0},
    }


def test_a_run_ends_in_a_collision_with_an_oncoming_mover() -> None:
    data = _crossing_scenario(x=8.0, y=0.0, motion={"type": "constant_velocity", "vx_mps": -1.0})
    r = simulate(parse_scenario(data))
    assert r.status is RunStatus.COLLISION
    assert r.metrics.collisions == 1
    assert r.metrics.min_clearance_m == 0.0


def test_a_mover_crossing_behind_the_robot_is_no_collision() -> None:
    data = _crossing_scenario(
        motion={"type": "waypoints", "points": [[1.0, -4.0], [1.0, 4.0]], "speed_mps": 1.0, "loop": False}
    )
    r = simulate(parse_scenario(data))  # it crosses x = 1 m at t = 4 s, when the robot is ≈ 2 m ahead
    assert r.status is RunStatus.COMPLETED, r.metrics.reason
    assert r.metrics.collisions == 0


# -- scenarios -------------------------------------------------------------------------------------------
def _obstacle_error(entry: dict) -> str:  # type: ignore[type-arg]
    data = _crossing_scenario()
    data["obstacles"] = [entry]
    with pytest.raises(ConfigError) as exc:
        parse_scenario(data)
    return str(exc.value)


@pytest.mark.parametrize(
    ("entry", "expected"),
    [
        (
            {"type": "circle", "radius": 0.3, "motion": {"type": "teleport"}},
            "obstacles.0.motion: Input tag 'teleport'",
        ),
        (
            {
                "type": "circle",
                "radius": 0.3,
                "motion": {"type": "waypoints", "points": [[0, 0], [1, 0]], "speed": 1},
            },
            "obstacles.0.motion.waypoints.speed: unknown field",
        ),
        (
            {
                "type": "circle",
                "radius": 0.3,
                "motion": {"type": "waypoints", "points": [[0, 0]], "speed_mps": 1},
            },
            "obstacles.0.motion.waypoints.points",
        ),
        (
            {
                "type": "circle",
                "radius": 0.3,
                "motion": {"type": "waypoints", "points": [[0, 0], [1, 0]], "speed_mps": 0},
            },
            "obstacles.0.motion.waypoints.speed_mps: Input should be greater than 0",
        ),
        (
            {
                "type": "box",
                "length": 1,
                "width": 1,
                "motion": {"type": "waypoints", "points": [[0, 0], [0, 0]], "speed_mps": 1},
            },
            "same point",
        ),
        (
            {
                "type": "circle",
                "x": 1,
                "radius": 0.3,
                "motion": {"type": "waypoints", "points": [[0, 0], [1, 0]], "speed_mps": 1},
            },
            "starts at its first point: remove x",
        ),
        (
            {"type": "circle", "radius": 0.3, "motion": {"type": "constant_velocity", "vx_mps": 1}},
            "a circle obstacle needs x, y",
        ),
        (
            {"type": "polygon", "points": [[0, 0], [1, 0], [0, 1]], "motion": {"type": "constant_velocity"}},
            "only circle and box obstacles can move",
        ),
        (
            {
                "type": "circle",
                "x": 0,
                "y": 0,
                "radius": 0.3,
                "motion": {"type": "constant_velocity", "vx_mps": "fast"},
            },
            "obstacles.0.motion.constant_velocity.vx_mps",
        ),
    ],
)
def test_scenario_errors_name_the_field(entry: dict, expected: str) -> None:  # type: ignore[type-arg]
    assert expected in _obstacle_error(entry)


def test_yaml_scenario_with_movers(tmp_path: Path) -> None:
    f = tmp_path / "movers.yaml"
    f.write_text(
        """
name: movers
robot: {preset: differential}
path: {generator: straight, params: {length_m: 10.0}}
obstacles:
  - {type: circle, x: 5.0, y: 3.0, radius: 0.3}
  - type: box
    length: 0.8
    width: 0.4
    motion: {type: waypoints, points: [[2, -2], [2, 2], [6, 2]], speed_mps: 1.0, loop: true}
  - type: circle
    x: 8.0
    y: -1.0
    radius: 0.2
    motion: {type: constant_velocity, vx_mps: -0.5, vy_mps: 0.25}
"""
    )
    scn = load_scenario(f)
    world = build_world(scn, None)  # type: ignore[arg-type]
    assert len(world.obstacles) == 1 and len(world.movers) == 2
    box, disc = world.movers
    assert box.pose(5.0) == pytest.approx((3.0, 2.0, 0.0))  # 4 m up, then 1 m along the top leg
    assert disc.pose(2.0)[:2] == pytest.approx((7.0, -0.5))
    again = scn.with_overrides(seed=3)  # the motion survives a dump and re-validation
    assert again.obstacles[1].motion == scn.obstacles[1].motion


# -- determinism -----------------------------------------------------------------------------------------
def test_runs_with_movers_are_deterministic() -> None:
    data = _crossing_scenario(
        motion={"type": "waypoints", "points": [[4.0, -2.0], [4.0, 2.0]], "speed_mps": 0.7, "loop": True}
    )
    data["controller"] = "dynamic_window"
    data["sensors"]["lidar"]["noise_std_m"] = 0.02
    data["sim"]["duration_s"] = 12.0
    a = simulate(parse_scenario(data))
    b = simulate(parse_scenario(data))
    for k in ("x", "y", "yaw", "cmd_v", "cmd_omega"):
        assert np.array_equal(a.trajectory[k], b.trajectory[k]), k
    assert a.metrics.min_clearance_m == b.metrics.min_clearance_m
    # the mover's pose is a pure function of time: asking in any order gives the same answer
    w = World(
        (), movers=[MovingObstacle.circle(0.3, WaypointMotion(((0, 0), (1, 1), (3, 0)), 0.9, loop=True))]
    )
    ts = np.linspace(0.0, 20.0, 101)
    forward = [w.movers[0].pose(t) for t in ts]
    backward = [w.movers[0].pose(t) for t in ts[::-1]][::-1]
    assert forward == backward
