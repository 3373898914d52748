"""The simulated person detector (gerona.sim.detector): noise, range and field of view, misses, occlusion
by static shapes, maps and movers, the target not occluding itself, determinism, validation, and a Kalman
tracker fed by it on a jogger."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid
from gerona.sim.detector import DetectorParams, DetectReason, PersonDetector
from gerona.sim.grid_world import GridLayer
from gerona.sim.movers import ConstantVelocity, MovingObstacle, WaypointMotion
from gerona.sim.person import PacedRoute, PaceLeg, person
from gerona.sim.world import BoxObstacle, CircleObstacle, PolygonObstacle, World
from gerona.tracking import KalmanTracker, TrackStatus

ORIGIN = Pose2D(0.0, 0.0, 0.0)
CLEAN = DetectorParams(miss_probability=0.0)


def reason(det: PersonDetector, xy: tuple[float, float], pose: Pose2D = ORIGIN, t: float = 0.0) -> str:
    return det.detect_ex(t, pose, xy).reason


def test_noise_statistics() -> None:
    det = PersonDetector(DetectorParams(noise_std_m=0.08, miss_probability=0.0), World(), seed=4)
    n = 4000
    target = (4.0, -2.0)
    out = [det.detect(0.1 * k, ORIGIN, target) for k in range(n)]
    assert all(d is not None and d.std_m == 0.08 and d.t == pytest.approx(0.1 * k) for k, d in enumerate(out))
    xy = np.array([(d.x, d.y) for d in out if d is not None])
    err = xy - np.array(target)
    assert np.all(np.abs(err.mean(axis=0)) < 4 * 0.08 / math.sqrt(n))  # unbiased
    assert err.std(axis=0) == pytest.approx([0.08, 0.08], rel=0.05)
    assert abs(np.corrcoef(err.T)[0, 1]) < 0.06  # isotropic, independent axes
    exact = PersonDetector(DetectorParams(noise_std_m=0.0, miss_probability=0.0))
    d = exact.detect(1.0, ORIGIN, target)
    assert d is not None and (d.x, d.y) == target and d.std_m is None  # the tracker's default std then


def test_range_edges_with_sensor_offset() -> None:
    p = DetectorParams(range_m=12.0, min_range_m=0.3, miss_probability=0.0, sensor_offset_x_m=0.5)
    det = PersonDetector(p)
    assert reason(det, (12.49, 0.0)) == "seen"  # 11.99 m from the sensor
    assert reason(det, (12.51, 0.0)) == "range"
    assert reason(det, (0.81, 0.0)) == "seen"  # 0.31 m
    assert reason(det, (0.79, 0.0)) == "range"
    turned = Pose2D(1.0, 1.0, math.pi / 2)  # sensor at (1, 1.5)
    assert reason(det, (1.0, 13.49), turned) == "seen"
    assert reason(det, (1.0, 13.51), turned) == "range"
    assert det.counts[DetectReason.RANGE] == 3 and det.counts[DetectReason.SEEN] == 3


def test_field_of_view_edges() -> None:
    det = PersonDetector(CLEAN)  # 270°: ±135° about the heading
    r = 5.0
    for deg, expected in ((0.0, "seen"), (134.0, "seen"), (-134.0, "seen"), (136.0, "fov"), (-136.0, "fov")):
        a = math.radians(deg)
        assert reason(det, (r * math.cos(a), r * math.sin(a))) == expected, deg
    assert reason(det, (-5.0, 0.0)) == "fov"  # right behind
    heading_up = Pose2D(0.0, 0.0, math.pi / 2)
    assert reason(det, (0.0, -5.0), heading_up) == "fov"
    assert reason(det, (5.0, 0.0), heading_up) == "seen"  # 90° to the right
    narrow = PersonDetector(DetectorParams(fov_deg=60.0, miss_probability=0.0))
    assert reason(narrow, (5.0, 2.5)) == "seen" and reason(narrow, (5.0, 3.5)) == "fov"  # 26.6° / 35°
    full = PersonDetector(DetectorParams(fov_deg=360.0, miss_probability=0.0))
    assert reason(full, (-5.0, 0.0)) == "seen"


def test_miss_rate() -> None:
    det = PersonDetector(DetectorParams(miss_probability=0.2), seed=11)
    n = 5000
    reasons = [reason(det, (3.0, 1.0), t=0.1 * k) for k in range(n)]
    rate = reasons.count("missed") / n
    assert rate == pytest.approx(0.2, abs=0.02)  # ±3.5σ
    assert set(reasons) == {"missed", "seen"}
    never = PersonDetector(DetectorParams(miss_probability=1.0))
    assert never.detect(0.0, ORIGIN, (3.0, 0.0)) is None


def test_occlusion_by_static_shapes() -> None:
    world = World(
        [
            BoxObstacle(5.0, 0.0, 1.0, 1.0),
            CircleObstacle(0.0, 5.0, 0.5),
            PolygonObstacle(((-4.0, -1.0), (-3.0, -1.0), (-3.5, 1.0))),
        ]
    )
    det = PersonDetector(DetectorParams(miss_probability=0.0, fov_deg=360.0), world)
    assert reason(det, (10.0, 0.0)) == "occluded"  # behind the box
    assert reason(det, (10.0, 0.4)) == "occluded"  # the ray to its centre crosses the box's corner
    assert reason(det, (10.0, 1.6)) == "seen"  # passes beside the box
    assert reason(det, (4.0, 0.0)) == "seen"  # in front of it
    assert reason(det, (0.0, 9.0)) == "occluded" and reason(det, (1.5, 9.0)) == "seen"  # the circle
    assert reason(det, (-8.0, 0.0)) == "occluded" and reason(det, (-8.0, -3.0)) == "seen"  # the polygon
    blind = PersonDetector(DetectorParams(miss_probability=0.0, occlusion=False), world)
    assert reason(blind, (10.0, 0.0)) == "seen"
    # a sensor inside a shape sees out of it (as the lidar)
    assert reason(det, (8.0, 0.0), Pose2D(5.0, 0.0, 0.0)) == "seen"


def test_occlusion_ends_at_the_target_surface() -> None:
    # an obstacle touching the person's far side, or inside the person's radius, does not hide it
    world = World([BoxObstacle(6.15, 0.0, 0.2, 2.0)])  # spans x ∈ [6.05, 6.25]
    det = PersonDetector(CLEAN, world)
    assert det.detect_ex(0.0, ORIGIN, (6.2, 0.0), target_radius_m=0.25).reason == "seen"
    assert det.detect_ex(0.0, ORIGIN, (6.4, 0.0), target_radius_m=0.25).reason == "occluded"


def test_occlusion_by_a_map() -> None:
    occ = np.zeros((100, 100), dtype=bool)  # 10 m × 10 m at 0.1 m
    occ[:, 60:62] = True  # a wall at x ∈ [6.0, 6.2)
    occ[65:, 60:62] = False  # with a door above y = 6.5 m
    world = World(grid=GridLayer(OccupancyGrid.from_array(occ, 0.1)))
    det = PersonDetector(CLEAN, world)
    robot = Pose2D(3.0, 5.0, 0.0)
    assert reason(det, (8.0, 5.0), robot) == "occluded"
    assert reason(det, (5.5, 5.0), robot) == "seen"
    assert reason(det, (8.0, 8.5), robot) == "seen"  # through the door


def test_occlusion_by_a_crossing_mover() -> None:
    # a pedestrian crosses the line of sight (x = 3) from y = -3 to y = 3 at 1 m/s: on it at t = 3 s
    ped = MovingObstacle.circle(0.3, WaypointMotion(((3.0, -3.0), (3.0, 3.0)), 1.0))
    van = MovingObstacle.box(2.0, 1.0, ConstantVelocity(-20.0, 0.0), yaw=0.0)  # far away, behind
    world = World(movers=[ped, van])
    det = PersonDetector(CLEAN, world)
    target = (6.0, 0.0)
    seen = {t: reason(det, target, t=t) for t in (0.0, 2.0, 2.9, 3.0, 3.1, 4.0, 6.0)}
    assert seen == {
        0.0: "seen",
        2.0: "seen",
        2.9: "occluded",
        3.0: "occluded",
        3.1: "occluded",
        4.0: "seen",
        6.0: "seen",
    }
    # a moving box hides it too
    bus = MovingObstacle.box(4.0, 1.0, ConstantVelocity(3.0, -10.0, 0.0, 2.0))  # on the line at t = 5
    det2 = PersonDetector(CLEAN, World(movers=[bus]))
    assert reason(det2, target, t=5.0) == "occluded" and reason(det2, target, t=1.0) == "seen"


def test_the_target_does_not_occlude_itself() -> None:
    jog = PacedRoute(((6.0, -5.0), (6.0, 5.0)), (PaceLeg(2.5, duration_s=100.0),))
    me = person(jog, radius_m=0.4)  # wider than the default target radius 0.25
    other = MovingObstacle.circle(0.3, ConstantVelocity(4.0, 3.0))  # a person standing still
    world = World(movers=[other, me])
    det = PersonDetector(CLEAN, world)
    t = 2.0
    x, y, _ = jog.pose(t)
    assert det.detect_ex(t, ORIGIN, (x, y), exclude_mover=1).reason == "seen"
    assert det.detect_ex(t, ORIGIN, (x, y), exclude_mover=me).reason == "seen"
    assert det.detect_ex(t, ORIGIN, (x, y)).reason == "seen"  # centred on the target: itself
    assert det.detect_mover(t, ORIGIN, 1).reason == "seen"
    out = det.detect_mover(t, ORIGIN, me)
    assert out.detection is not None and math.hypot(out.detection.x - x, out.detection.y - y) < 0.3
    # excluding the target does not hide the others: the jogger behind the standing person
    t_behind = next(tt for tt in np.arange(0.0, 10.0, 0.01) if jog.pose(tt)[1] >= 3.0)
    assert det.detect_mover(t_behind, Pose2D(0.0, 3.0, 0.0), me).reason == "occluded"
    # a target box that is a mover of the world
    car = MovingObstacle.box(2.0, 1.0, ConstantVelocity(8.0, 0.0, 1.0, 0.0))
    det_car = PersonDetector(CLEAN, World(movers=[car]))
    assert det_car.detect_mover(1.0, ORIGIN, car).reason == "seen"
    assert det_car.detect_ex(1.0, ORIGIN, (9.0, 0.0), target_radius_m=0.5).reason == "seen"
    with pytest.raises(ConfigError, match="exclude_mover"):
        det.detect_ex(t, ORIGIN, (x, y), exclude_mover=5)
    with pytest.raises(ConfigError, match="exclude_mover"):
        det.detect_ex(t, ORIGIN, (x, y), exclude_mover=car)


def test_deterministic_given_the_seed() -> None:
    world = World([BoxObstacle(5.0, 0.0, 1.0, 1.0)])

    def run(seed: int) -> list:
        det = PersonDetector(DetectorParams(miss_probability=0.3), world, seed=seed)
        return [det.detect_ex(0.1 * k, ORIGIN, (8.0, -3.0 + 0.05 * k)) for k in range(120)]

    a, b, c = run(7), run(7), run(8)
    assert a == b and a != c
    assert {o.reason for o in a} == {"seen", "missed", "occluded"}
    # the random draws do not depend on the geometry: the seen detections of two different targets
    # carry the same noise at the same call
    d1 = PersonDetector(CLEAN, seed=3)
    d2 = PersonDetector(CLEAN, seed=3)
    for k in range(20):
        o1 = d1.detect(k, ORIGIN, (30.0, 0.0) if k % 2 else (3.0, 0.0))  # every other out of range
        o2 = d2.detect(k, ORIGIN, (3.0, 1.0))
        if o1 is not None:
            assert o2 is not None and (o1.x - 3.0, o1.y) == pytest.approx((o2.x - 3.0, o2.y - 1.0))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"noise_std_m": -0.1}, r"^noise_std_m: .*greater than or equal to 0 \(got -0\.1\)"),
        ({"range_m": 0.2}, r"^range_m: must exceed min_range_m \(0\.3\), got 0\.2"),
        ({"min_range_m": -1.0}, r"^min_range_m"),
        ({"fov_deg": 0.0}, r"^fov_deg: .*greater than 0"),
        ({"fov_deg": 400.0}, r"^fov_deg: .*less than or equal to 360"),
        ({"fov_rad": 1.0}, r"^fov_rad: unknown field"),  # radians are derived, not set
        ({"miss_probability": 1.5}, r"^miss_probability: .*less than or equal to 1"),
        ({"occlusion": 1}, r"^occlusion"),
        ({"sensor_offset_x_m": math.nan}, r"^sensor_offset_x_m: .*finite"),
    ],
)
def test_params_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        DetectorParams(**kwargs)


def test_bad_inputs() -> None:
    det = PersonDetector()
    with pytest.raises(ValueError, match="finite"):
        det.detect(0.0, ORIGIN, (math.nan, 1.0))
    with pytest.raises(ConfigError, match="world must be a World"):
        PersonDetector(CLEAN, "world")  # type: ignore[arg-type]


def test_kalman_tracker_converges_on_a_jogger() -> None:
    # walk, jog at 2.5 m/s, stop, and come back, past a robot at the origin; a pillar hides the jogger
    # for a moment; detections at 10 Hz
    route = PacedRoute(
        ((4.0, -8.0), (4.0, 8.0)),
        (
            PaceLeg(1.2, duration_s=3.0),
            PaceLeg(2.5, duration_s=4.0),
            PaceLeg(0.0, duration_s=2.0),
            PaceLeg(1.5, duration_s=4.0, turn_back=True),
        ),
    )
    jogger = person(route)
    world = World([CircleObstacle(2.0, -0.5, 0.3)], movers=[jogger])
    det = PersonDetector(DetectorParams(fov_deg=360.0), world, seed=5)
    tracker = KalmanTracker()
    errs, verrs, reasons = [], [], []
    for k in range(130):
        t = 0.1 * k
        out = det.detect_mover(t, ORIGIN, jogger)
        reasons.append(out.reason)
        est = tracker.update(t, out.detection)
        st = route.state(t)
        if est is not None and t > 2.0:
            errs.append(math.hypot(est.x - st.x, est.y - st.y))
            if st.speed > 2.4 and route.speed(t - 1.0) > 2.4:  # a steady jog for a second
                verrs.append(math.hypot(est.vx - st.vx, est.vy - st.vy))
    assert "occluded" in reasons and "seen" in reasons
    assert tracker.status is TrackStatus.TRACKING
    # measured over 20 seeds: worst position error 0.27 m, median 0.05 m, worst velocity error 0.19 m/s
    assert len(errs) > 100 and max(errs) < 0.4 and float(np.median(errs)) < 0.1
    assert len(verrs) >= 5 and max(verrs) < 0.35
