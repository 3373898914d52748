"""The occlusion-aware speed limit (`gerona.safety.occlusion`): edges of the sensed cloud beside the path
ahead limit the speed to the stopping law's value; no edge, a far edge or one behind the robot do not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.core import make_params
from gerona.errors import ConfigError
from gerona.following import FollowingParams
from gerona.robots import presets
from gerona.safety.collision_box import CollisionAvoider
from gerona.safety.occlusion import OcclusionParams, OcclusionSpeedLimit, occluding_edges

ROBOT = presets.summit_xl()
PATH = np.column_stack((np.linspace(0.0, 20.0, 201), np.zeros(201)))  # straight ahead, robot frame


def _wall(x0: float, x1: float, y: float) -> np.ndarray:
    """A wall parallel to the path from x0 to x1 at lateral offset y, sampled every 5 cm."""
    xs = np.arange(x0, x1 + 1e-9, 0.05)
    return np.column_stack((xs, np.full_like(xs, y)))


def _limiter(**kw: float) -> OcclusionSpeedLimit:
    return OcclusionSpeedLimit(OcclusionParams(**{"enabled": True, **kw}), ROBOT)


def test_a_wall_edge_beside_the_path_limits_the_speed_to_the_stopping_law() -> None:
    lim = _limiter()
    cloud = _wall(-2.0, 2.5, -1.0)  # ends 2.5 m ahead, 1 m to the right: a pedestrian may step out there
    out = lim.limit(2.5, cloud, PATH)
    # the crossing line: the edge's arc less the pedestrian's radius, the front overhang and the margin
    front = float(np.max(ROBOT.footprint.vertices[:, 0]))
    s_c = 2.5 - 0.3 - front - 0.1
    t = 0.3 + CollisionAvoider().latency(ROBOT)  # confirmation + the collision box's reaction
    a = ROBOT.limits.decel_mps2
    v = out.speed_mps
    assert v < 2.5
    assert v * t + v * v / (2.0 * a) == pytest.approx(s_c, abs=1e-6)  # stops exactly at the line
    assert out.edge_xy == pytest.approx((2.5, -1.0))
    # nearer the edge, slower; never below the creep speed
    assert lim.limit(2.5, _wall(-2.0, 1.8, -1.0), PATH).speed_mps < v
    creep = OcclusionParams().min_speed_mps
    assert lim.limit(2.5, _wall(-2.0, 1.0, -1.0), PATH).speed_mps == pytest.approx(creep)


@pytest.mark.parametrize(
    "cloud",
    [
        np.zeros((0, 2)),  # nothing sensed
        _wall(-2.0, 12.0, -1.0),  # a wall along the path with no end near: nowhere to step out from
        _wall(-2.0, 2.5, -4.0),  # an edge 4 m to the side: a pedestrian there is seen long enough
        _wall(-6.0, -1.0, -1.0),  # the edge is behind the robot
        _wall(-2.0, 12.0, -1.0)[::4] * [1.0, 1.0] + [0.0, 0.0],  # sparse but still one wall (20 cm gaps)
    ],
    ids=["empty", "no-edge-ahead", "far-to-the-side", "behind", "sparse-wall"],
)
def test_no_edge_near_the_path_ahead_leaves_the_speed_alone(cloud: np.ndarray) -> None:
    assert math.isinf(_limiter().limit(2.5, cloud, PATH).speed_mps)


def test_far_edges_and_slow_or_reverse_commands_are_not_limited() -> None:
    lim = _limiter()
    cloud = _wall(-2.0, 6.0, -1.0)  # 6 m ahead: beyond the stopping distance from 2.5 m/s
    assert math.isinf(lim.limit(2.5, cloud, PATH).speed_mps)
    near = _wall(-2.0, 2.5, -1.0)
    assert math.isinf(lim.limit(-1.0, near, PATH).speed_mps)
    assert math.isinf(_limiter().limit(0.5, near, PATH).speed_mps)  # stops within the line from 0.5
    off = OcclusionSpeedLimit(OcclusionParams(enabled=False), ROBOT)
    assert math.isinf(off.limit(2.5, near, PATH).speed_mps)


def test_edges_are_the_nearer_side_of_a_gap_a_person_fits_through() -> None:
    post = np.array([[5.0, 1.0], [5.0, 1.05]])  # 5 cm wide: hides nobody
    box = _wall(4.0, 4.6, -1.0)
    background = _wall(3.0, 8.0, -3.0)
    edges = occluding_edges(np.vstack((box, background, post)), min_gap_m=0.6, min_width_m=0.3)
    got = {tuple(np.round(e, 2)) for e in edges}
    assert (4.6, -1.0) in got and (4.0, -1.0) in got  # the box's ends in front of the far wall
    assert not any(abs(y - 1.0) < 0.1 for _, y in got)  # the thin post is no occluder


def test_the_parameters_are_checked_by_name() -> None:
    with pytest.raises(ConfigError, match="walk_speed_mps"):
        OcclusionParams(walk_speed_mps=0.0)
    with pytest.raises(ConfigError, match=r"following\.occlusion\.min_speed_mps"):
        make_params(FollowingParams, {"occlusion": {"min_speed_mps": -1.0}})
    with pytest.raises(ConfigError, match=r"following\.occlusion\.walking"):
        make_params(FollowingParams, {"occlusion": {"walking": 1.0}})
    p = make_params(FollowingParams, {"occlusion": {"walk_speed_mps": "1.2"}})
    assert p.occlusion == OcclusionParams(walk_speed_mps=1.2)
    assert not FollowingParams().occlusion.enabled  # opt-in (docs/vehicle-model.md: measured costs)
    assert make_params(FollowingParams, {"occlusion": {"enabled": True}}).occlusion.enabled


def _pedestrian(x: float, y: float) -> np.ndarray:
    """The near half of a 0.3 m pedestrian at (x, y), as the lidar sees it from the origin."""
    a = np.linspace(math.pi / 2, 3 * math.pi / 2, 9) + math.atan2(y, x)
    return np.column_stack((x + 0.3 * np.cos(a), y + 0.3 * np.sin(a)))
