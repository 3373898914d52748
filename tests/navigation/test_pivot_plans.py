"""Plans for a robot that turns about a pivot ahead of its reference point (a skid-steered robot's ICR,
thesis eqs. 4.3, 4.8): the heading it holds on a curve, and a pivot path moved to the reference point."""

import math

import numpy as np
import pytest

from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning.footprint_plan import from_pivot_path, held_heading_offsets, pivot_robot, to_pivot
from gerona.robots import get_preset


def arc(radius_m: float, n: int = 400) -> Path:
    a = np.linspace(0.0, math.pi / 2, n)
    return Path(np.column_stack((radius_m * np.sin(a), radius_m * (1.0 - np.cos(a)))))


def test_the_held_heading_on_a_curve_is_asin_of_x_icr_times_curvature() -> None:
    seg = arc(2.0)
    s = np.linspace(0.3, seg.length - 0.3, 20)
    assert held_heading_offsets(seg, s, 0.6) == pytest.approx(np.full(20, math.asin(0.3)), abs=2e-3)
    assert not np.any(held_heading_offsets(seg, s, 0.0))
    rev = Path(seg.xy, forward=False)  # driven backwards the body is turned by π: the other side
    assert held_heading_offsets(rev, s, 0.6) == pytest.approx(np.full(20, -math.asin(0.3)), abs=2e-3)


def test_a_pivot_path_moved_to_the_reference_point() -> None:
    """P on a circle of radius R with the body along its tangent: the centre runs on the circle of radius
    √(R² + x²) about the same centre; the pose's pivot and the footprint seen from it."""
    px, r = 0.6, 2.0
    q = from_pivot_path(PathSequence([arc(r)]), px)[0]
    inner = (q.s > 0.5) & (q.s < q.length - 0.5)  # (the heading chord shortens at the ends)
    d = np.hypot(q.x[inner] - 0.0, q.y[inner] - r)
    assert d == pytest.approx(np.full(int(inner.sum()), math.hypot(r, px)), abs=5e-3)
    p = to_pivot(Pose2D(1.0, 2.0, math.pi / 2), px)
    assert (p.x, p.y, p.yaw) == pytest.approx((1.0, 2.6, math.pi / 2))
    rmp = get_preset("rmp440")
    v = pivot_robot(rmp, px).footprint.vertices
    assert v[:, 0].max() == pytest.approx(0.0) and v[:, 0].min() == pytest.approx(-1.2)


def test_the_start_heading_of_a_pivot_robot_is_the_one_it_finds_after_turning() -> None:
    """Turning on the spot about a pivot 0.6 m ahead moves the reference point: the heading to turn to is
    the one the path asks for from where the turn leaves the robot (warehouse query 1 of the bench: the
    path's own heading left it 0.6 rad off its next plan, and converging slid it into a shelf)."""
    from gerona.navigation.start import path_heading, pivot_path_heading

    path = PathSequence([Path(np.column_stack((np.linspace(0.0, 5.0, 51), np.zeros(51))))])
    pose, px = Pose2D(0.0, 0.0, math.pi / 2), 0.6
    pivot = (pose.x, pose.y + px)

    def turned(h: float) -> Pose2D:
        return Pose2D(pivot[0] - px * math.cos(h), pivot[1] - px * math.sin(h), h)

    plain = path_heading(path, pose, 0.8)
    assert abs(path_heading(path, turned(plain), 0.8) - plain) > 0.3  # the old target: 0.4 rad off after
    h = pivot_path_heading(path, pose, 0.8, px)
    assert path_heading(path, turned(h), 0.8) == pytest.approx(h, abs=1e-3)
    assert pivot_path_heading(path, pose, 0.8, 0.0) == pytest.approx(plain)
