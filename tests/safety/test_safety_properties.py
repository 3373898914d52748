"""Property tests of the safety layer on degenerate but legal inputs — clouds with points at (or 1e-9 m from)
the robot, duplicates, a thousand identical points, points 1e6 m away, empty clouds; zero, negative and huge
speeds; repeated and tiny time steps: the cloud checker against an independent clearance, the collision box,
the supervisors and the moving-obstacle tracker — and the regressions found so."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from gerona.convex import convex_hull, points_in_convex_polygon
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import circle, straight
from gerona.robots import (
    AckermannCommand,
    BiSteerCommand,
    Kinematics,
    OmniCommand,
    TrackCommand,
    VelocityCommand,
    get_preset,
)
from gerona.robots.footprint import Footprint
from gerona.safety import (
    CloudChecker,
    CollisionAvoider,
    PathState,
    SupervisorEvent,
    first_event,
    make_supervisors,
    sweep_poses,
)
from gerona.safety import collision as collision_module
from gerona.safety import moving_obstacles as mo_module
from gerona.safety.collision_box import command_motion
from gerona.safety.moving_obstacles import MovingObstacleTracker
from gerona.safety.swept_box import command_twist
from gerona.testing import degenerate_clouds

CLOUDS = degenerate_clouds(  # degenerate robot-frame clouds (gerona.testing)
    span_m=3.0,
    far_m=(1e3, 1e6, 1e7),
    far_angles=(0.0, 0.7, -math.pi / 2),
    line_points=100,
    line_x_m=(-3.0, 3.0),
)

FOOTPRINTS = [
    Footprint.rectangle(0.73, 0.61),
    Footprint.rectangle(0.5, 0.3, center_x_m=0.17),
    Footprint.circle(0.26),
]
ROBOTS = ["summit_xl", "rmp440", "differential", "omni", "ackermann", "bi_steer"]
SPEEDS = st.sampled_from([0.0, 1e-12, -1e-12, 0.5, -0.5, 3.0, -3.0, 1e3, -1e6])


def clearance(fp: Footprint, x: float, y: float, yaw: float, cloud: np.ndarray) -> float:
    """Distance (m) from a convex footprint at a pose to the cloud, 0 inside (independent code)."""
    if not len(cloud):
        return math.inf
    v = np.asarray(fp.vertices, dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    qx, qy = cloud[:, 0] - x, cloud[:, 1] - y
    u, w = qx * c + qy * s, -qx * s + qy * c
    e = np.roll(v, -1, axis=0) - v
    rx, ry = u[:, None] - v[:, 0], w[:, None] - v[:, 1]
    inside = (e[:, 0] * ry - e[:, 1] * rx >= 0.0).all(axis=1)
    t = np.clip((rx * e[:, 0] + ry * e[:, 1]) / (e[:, 0] ** 2 + e[:, 1] ** 2), 0.0, 1.0)
    d = np.hypot(rx - t * e[:, 0], ry - t * e[:, 1]).min(axis=1)
    return float(np.where(inside, 0.0, d).min())


# ---------------------------------------------------------------------------------------------- checker
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cloud=CLOUDS,
    k=st.integers(0, len(FOOTPRINTS) - 1),
    backend=st.sampled_from(["grid", "kdtree"]),
    pose=st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-4, 4)),
    margin=st.sampled_from([0.0, 1e-9, 0.05, 0.3]),
    kappa=st.sampled_from([0.0, 1e-10, 0.5, -2.0, 50.0]),
    length=st.sampled_from([0.0, 1e-9, 0.5, -2.0]),
)
def test_cloud_checker_is_exact_on_degenerate_clouds(cloud, k, backend, pose, margin, kappa, length) -> None:  # type: ignore[no-untyped-def]
    fp = FOOTPRINTS[k]
    checker = CloudChecker(cloud, backend=backend)
    ref = clearance(fp, *pose, cloud)
    d = checker.distance(fp, *pose)
    assert d == pytest.approx(ref, rel=1e-12, abs=1e-9) if math.isfinite(ref) else d == math.inf
    if abs(ref - margin) > 1e-9:  # (exactly on the margin: either answer)
        assert checker.collides(fp, *pose, margin_m=margin) == (ref <= margin)
    m = max(margin, 0.05)  # swept queries need a margin > 0
    hit = checker.collides_swept(fp, *pose, kappa=kappa, length_m=length, margin_m=m)
    free = checker.free_length_swept(fp, *pose, kappa=kappa, length_m=length, margin_m=m)
    lower = checker.distance_swept(fp, *pose, kappa=kappa, length_m=length, tol_m=m)
    assert 0.0 <= free <= abs(length) and (hit or free == abs(length))
    if len(cloud):
        poses = sweep_poses(*pose, kappa=kappa, length_m=length, spacing_m=0.01)
        exact = min(clearance(fp, *p, cloud) for p in poses)  # within 1 cm of the exact sweep
        assert hit or exact > 0.0  # never misses a point of the sweep
        assert not hit or exact <= m + 0.01  # never reports one farther than the margin
        assert exact - m - 0.01 <= lower <= exact + 1e-9 + 1e-12 * exact


# ---------------------------------------------------------------------------------------------- box
def _command(kin: Kinematics, v: float, w: float, steer: float):  # type: ignore[no-untyped-def]
    if kin is Kinematics.ACKERMANN:
        return AckermannCommand(v, steer)
    if kin is Kinematics.BI_STEER:
        return BiSteerCommand(v, steer, -0.5 * steer)
    if kin is Kinematics.OMNI:
        return OmniCommand(v, w, 0.3)
    return TrackCommand(v, w) if kin is Kinematics.SKID_STEER else VelocityCommand(v, w)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cloud=CLOUDS,
    robot_name=st.sampled_from(ROBOTS),
    v=SPEEDS,
    w=SPEEDS,
    steer=st.floats(-1.6, 1.6),
    v_meas=SPEEDS,
    growth=st.sampled_from(["braking", "original"]),
    goal=st.sampled_from([None, 0.0, 1e-9, 0.5, 1e6]),
)
def test_the_collision_box_stops_exactly_for_points_inside(
    cloud, robot_name, v, w, steer, v_meas, growth, goal
) -> None:  # type: ignore[no-untyped-def]
    robot = get_preset(robot_name)
    cmd = _command(robot.kinematics, v, w, steer)
    obs = Observation(0.0, Pose2D(), Twist2D(v_meas, 0.0, 0.0), obstacles=cloud)
    avoider = CollisionAvoider({"growth": growth})
    out, status = avoider.filter(cmd, obs, robot, goal_distance_m=goal)
    box = avoider.last_box
    assert box.shape[1] == 2 and len(box) >= 3 and np.all(np.isfinite(box)) and out.is_finite()
    swing = avoider.swing_pieces(cmd, obs, robot)  # a skid-steered body's whole sweep (its last pieces)
    pieces = avoider.last_pieces[: len(avoider.last_pieces) - len(swing)]  # the footprint's sweep ahead
    inside = bool(len(cloud)) and any(bool(points_in_convex_polygon(cloud, b).any()) for b in pieces)
    if swing and len(cloud):  # … and the points of the swing beside the body where it stands
        beside = cloud[~points_in_convex_polygon(cloud, convex_hull(robot.footprint.vertices))]
        inside = inside or any(bool(points_in_convex_polygon(beside, b).any()) for b in swing)
    assert (status is ControlStatus.OBSTACLE) == inside
    if inside:
        assert command_motion(out, robot)[0] == 0.0  # a stop (a steered robot keeps its steering)
    else:
        assert out is cmd
    speed, course = command_motion(cmd, robot)
    if growth == "braking" and speed > 0.0 and course == 0.0 and command_twist(cmd, robot)[2] == 0.0:
        # straight ahead the box reaches at least the stopping distance beyond the front (module doc)
        reach = float(box[:, 0].max())
        front = float(robot.footprint.vertices[:, 0].max())
        need = front + avoider.stopping_distance(max(speed, abs(v_meas)), robot)
        assert reach >= need - 1e-9 * max(1.0, need)


# ---------------------------------------------------------------------------------------------- supervisors
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cloud=CLOUDS,
    pose=st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-4, 4)),
    s=st.sampled_from([-5.0, 0.0, 1.0, 1e6]),
    t0=st.floats(0.0, 100.0),
    dt=st.sampled_from([0.0, 1e-9, 0.1, 0.4]),
    ahead=st.booleans(),
    curved=st.booleans(),
)
def test_supervisors_take_any_cloud_and_progress(cloud, pose, s, t0, dt, ahead, curved) -> None:  # type: ignore[no-untyped-def]
    sups = make_supervisors(
        [
            {"name": "path_lookout", "ahead_only": ahead},
            {"name": "distance_to_path", "max_dist_m": 2.0},
            {"name": "waypoint_timeout", "time_limit_s": 0.5},
        ]
    )
    path = circle(radius_m=3.0) if curved else straight(length_m=10.0)
    for sup in sups:
        sup.reset(path)
    obs = Observation(t0, Pose2D(*pose), Twist2D(1.0, 0.0, 0.0), obstacles=cloud)
    for k in range(4):
        ev = first_event(sups, t0 + k * dt, obs, PathState(path[0], s, obs.pose, 0))
        assert ev is None or (isinstance(ev, SupervisorEvent) and ev.reason)
        if ev is not None:
            assert all(math.isfinite(v) for v in ev.details.values())
    lookout = sups[0]
    assert all(math.isfinite(o.weight) and o.radius >= 0.0 for o in lookout.obstacles)


# ---------------------------------------------------------------------------------------------- movers
def dense_labels(cloud: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, int]:
    """The reference: the points' cells and their 8-connected component labels on the dense grid
    (`scipy.ndimage.label`)."""
    idx = np.floor((cloud - cloud.min(axis=0)) / cell).astype(np.int64)
    occ = np.zeros((int(idx[:, 1].max()) + 1, int(idx[:, 0].max()) + 1), dtype=bool)
    occ[idx[:, 1], idx[:, 0]] = True
    labels, n = ndimage.label(occ, structure=np.ones((3, 3), dtype=bool))
    return idx, labels[idx[:, 1], idx[:, 0]], n


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    pts=st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=1, max_size=60),
    snap=st.booleans(),
    dup=st.integers(1, 3),
)
def test_tracker_clusters_from_occupied_cells_are_the_dense_grid_components(pts, snap, dup) -> None:  # type: ignore[no-untyped-def]
    cloud = np.repeat(np.array(pts, dtype=float), dup, axis=0)
    if snap:  # on the cell borders
        cloud = np.round(cloud * 4.0) / 4.0
    trk = MovingObstacleTracker()
    idx, ref, n = dense_labels(cloud, trk.params.cell_m)
    lab, n_sparse = mo_module._sparse_labels(idx)  # the far-point path (a huge bounding box)
    assert n_sparse == n and np.array_equal(lab, ref)  # same components, same numbering
    clusters = trk.clusters(cloud)
    want = [cloud[ref == k] for k in range(1, n + 1)]
    want = [c for c in want if math.hypot(*(c.max(axis=0) - c.min(axis=0))) <= trk.params.max_extent_m]
    assert len(clusters) == len(want) and all(
        np.array_equal(a, b) for a, b in zip(clusters, want, strict=True)
    )


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    clouds=st.lists(CLOUDS, min_size=1, max_size=3),
    dts=st.lists(st.sampled_from([0.0, 1e-9, 0.1, -0.05]), min_size=5, max_size=5),
)
def test_tracker_takes_any_scan_sequence(clouds, dts) -> None:  # type: ignore[no-untyped-def]
    trk = MovingObstacleTracker()
    t = 0.0
    for k, dt in enumerate(dts):
        t += dt
        tracks = trk.update(t, clouds[k % len(clouds)] + 0.3 * k)
        assert all(math.isfinite(tr.vx) and math.isfinite(tr.vy) for tr in tracks)
        pred = trk.predicted_points(t)
        assert pred.ndim == 2 and pred.shape[1] == 2 and np.all(np.isfinite(pred))


# ---------------------------------------------------------------------------------------------- regressions
def test_a_far_point_keeps_the_grid_small() -> None:
    """Two points, one 10⁶ m along x: the grid's cells were 0.3 m along the cloud's length (3.3 million
    cells for a line of two points, 33 million at 10⁷ m: 0.9 GB)."""
    fp = FOOTPRINTS[0]
    checker = CloudChecker(np.array([[1.0, 0.0], [1e6, 0.0]]))
    grid = checker._index
    assert grid.nx * grid.ny <= 3 * 4096 + 1
    assert checker.distance(fp, 0.0, 0.0, 0.0) == pytest.approx(1.0 - 0.365)
    assert checker.collides(fp, 1.2, 0.0, 0.0) and not checker.collides(fp, 0.0, 0.0, 0.0)


def test_a_sweep_needing_too_many_poses_is_refused_and_long_sweeps_are_chunked(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """margin 1e-5 m over 10 m asks for 500 000 poses (1e-9 m: 5·10⁹, a hang): a ConfigError naming the
    margin instead; the (point, pose) pairs are measured in chunks with the same answers."""
    fp = FOOTPRINTS[0]
    checker = CloudChecker(np.array([[3.0, 0.0]]))
    with pytest.raises(ConfigError, match="margin_m"):
        checker.collides_swept(fp, 0.0, 0.0, 0.0, kappa=0.0, length_m=10.0, margin_m=1e-5)
    rng = np.random.default_rng(5)
    cloud = rng.uniform([0.0, -3.0], [3.0, 3.0], (300, 2))  # ahead of the start only
    whole = CloudChecker(cloud)
    args = {"kappa": 0.4, "length_m": 4.0}
    before = (
        whole.free_length_swept(fp, -2.0, 0.5, 0.2, margin_m=0.02, **args),
        whole.distance_swept(fp, -2.0, 0.5, 0.2, tol_m=0.02, **args),
    )
    monkeypatch.setattr(collision_module, "_PAIR_CHUNK", 64)  # a few poses per chunk
    after = (
        whole.free_length_swept(fp, -2.0, 0.5, 0.2, margin_m=0.02, **args),
        whole.distance_swept(fp, -2.0, 0.5, 0.2, tol_m=0.02, **args),
    )
    assert after == before and 0.0 < before[0] < 4.0


def test_a_far_point_does_not_make_the_tracker_grid_huge() -> None:
    """A scan with one point 10⁴ km away: the clustering grid over the bounding box was (4·10⁷)² cells
    (a MemoryError; 30 km away already asked for 107 GiB)."""
    trk = MovingObstacleTracker()
    cloud = np.array([[0.0, 0.0], [0.1, 0.05], [1e7, 1e7]])
    clusters = trk.clusters(cloud)
    assert [len(c) for c in clusters] == [2, 1]
    assert len(trk.update(0.0, cloud)) == 2


def test_many_small_clusters_are_each_associated_with_their_own_track() -> None:
    """2 000 scattered points (≈ 1 400 clusters and tracks), all shifted by (5, 5) cm: every track is
    matched to its own cluster (the time per scan is measured by ``benchmarks/moving_obstacles.py``)."""
    rng = np.random.default_rng(0)
    pts = rng.uniform(-20.0, 20.0, (2000, 2))
    trk = MovingObstacleTracker()
    trk.update(0.0, pts)
    tracks = trk.update(0.1, pts + 0.05)
    assert len(tracks) > 1000 and all(tr.hits == 2 for tr in tracks)
    assert all(tr.vx == pytest.approx(0.5) and tr.vy == pytest.approx(0.5) for tr in tracks)
