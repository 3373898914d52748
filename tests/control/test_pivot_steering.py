"""A unicycle law that steers a skid-steered robot's pivot (pure pursuit on the ICR axis) holds the body at
the heading a plan's footprint is checked at: tangent + asin(x_ICR·K) (`gerona.path.pivot`).

The plan is made for the pivot P (arcs of 1 m, an S-bend) and handed over as the reference point's path
q(s) = P(s) − R(θ_P(s))(x_ICR, 0), as the navigation planner hands it. Steering P along q's own path held
the body on q's tangent, about asin(x_ICR·κ) short of the planned heading, and moved the reference point
off q: measured 3.8° and 4.2 cm on this path, the rear corner 5.4 cm off where the plan put it."""

import math

import numpy as np
import pytest

import gerona
from gerona.core import RunStatus
from gerona.navigation.motion import rotation_pivot_x
from gerona.path import Path, PathSequence
from gerona.path.pivot import held_offset, preview_curvature
from gerona.planning.footprint_plan import from_pivot_path
from gerona.robots import get_preset
from gerona.sim.scenario import parse_scenario

X_ICR = rotation_pivot_x(get_preset("summit_xl"))


def pivot_points(radius_m: float = 1.0, ds: float = 0.02) -> np.ndarray:
    """1 m straight, 90° left, 0.6 m straight, 90° right, 1 m straight (the pivot's path)."""
    quarter = round(0.5 * math.pi * radius_m / ds)
    pts, x, y, th = [[0.0, 0.0]], 0.0, 0.0, 0.0
    for k, n in ((0.0, 50), (1.0 / radius_m, quarter), (0.0, 30), (-1.0 / radius_m, quarter), (0.0, 50)):
        for _ in range(n):
            x, y, th = x + ds * math.cos(th), y + ds * math.sin(th), th + k * ds
            pts.append([x, y])
    return np.array(pts)


def reference_path(radius_m: float = 1.0) -> Path:
    """q(s) = P(s) − R(θ_P)(x_ICR, 0) as the planner hands it over (`from_pivot_path`)."""
    return from_pivot_path(PathSequence([Path(pivot_points(radius_m))]), X_ICR)[0]


def held_body_heading(q: Path) -> np.ndarray:
    """The heading the plan's footprint is checked at: tangent + asin(x_ICR·K)."""
    return q.theta + held_offset(preview_curvature(q.s, q.kappa, X_ICR), X_ICR)


def test_the_pivot_path_of_a_reference_path_is_the_pivot_s_path() -> None:
    from gerona.path.pivot import held_heading, pivot_segment

    q = reference_path()
    assert np.allclose(held_heading(q, X_ICR), held_body_heading(q))
    p = pivot_segment(q, X_ICR)
    d = [p.distance_to(x, y) for x, y in pivot_points()[::10]]
    assert max(d) < 0.03  # q is smoothed over ±0.2 m
    assert pivot_segment(q, 0.0) is q
    back = pivot_segment(q.with_direction(False), X_ICR)  # reversed: the body turned by π, the pivot behind
    assert np.allclose(held_heading(q.with_direction(False), X_ICR), held_heading(q, -X_ICR))
    assert np.allclose(back.xy[0], q.xy[0] - X_ICR * np.array([math.cos(q.theta[0]), math.sin(q.theta[0])]))


def follow(q: Path, controller: str) -> tuple[float, float]:
    """Worst |heading − held heading| (rad) and |lateral error| (m) following ``q`` at 0.5 m/s."""
    body = held_body_heading(q)
    data = {
        "name": "pivot_s_bend",
        "robot": {"preset": "summit_xl"},
        "terrain": {"name": "flat", "roughness": 0.0},
        "path": {"points": q.xy.tolist()},
        "controller": {"name": controller},
        "speed": 0.5,
        "start": {"x": float(q.x[0]), "y": float(q.y[0]), "yaw": float(body[0])},
        "sensors": {"pose_source": {"mode": "ground_truth", "encoder_noise_mps": 0.0, "gyro_noise_rps": 0.0}},
        "sim": {"duration_s": 40.0, "max_error_m": 3.0},
    }
    r = gerona.simulate(parse_scenario(data, source="pivot steering test"))
    assert r.status is RunStatus.COMPLETED, r.metrics.reason
    tr = r.trajectory
    heading_err, pos_err = [], []
    for x, y, yaw in zip(tr["x"], tr["y"], tr["yaw"], strict=True):
        pr = q.project(float(x), float(y), float(yaw))
        want = float(np.interp(pr.s, q.s, body))
        heading_err.append(abs(math.remainder(float(yaw) - want, 2.0 * math.pi)))
        pos_err.append(abs(pr.lateral_error))
    return max(heading_err), max(pos_err)


@pytest.mark.parametrize("controller", ["unicycle_purepursuit"])
def test_pivot_steering_holds_the_checked_heading(controller: str) -> None:
    heading_err, pos_err = follow(reference_path(), controller)
    assert math.degrees(heading_err) < 2.5  # 3.8° on q's own path
    assert pos_err < 0.025  # 4.2 cm on q's own path


def test_hbz_holds_a_tight_pivot_plan() -> None:
    """Pivot arcs of 0.35 m (1.25 x_ICR): on the linearised preview curvature the body turned early and
    the centre left the path by 4.2 cm; on the full pivot equation 1.9 cm."""
    _, pos_err = follow(reference_path(0.35), "kinematic_hbz")
    assert pos_err < 0.03
