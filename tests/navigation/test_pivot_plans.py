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
