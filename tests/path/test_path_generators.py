"""Reference path generators and the static planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.geometry import Pose2D
from gerona.path import (
    PathError,
    circle,
    highest_curvature_point,
    lemniscate,
    oval,
    rectangle_field,
    static_segments,
    straight,
    u_curve,
)


def test_lemniscate_five_laps_matches_the_thesis_length() -> None:
    seq = lemniscate(a=4.22, laps=5)
    assert len(seq) == 1 and seq[0].forward
    assert seq.total_length == pytest.approx(110.77, rel=0.01)  # thesis §4.9.1
    one = lemniscate(a=4.22)
    assert seq.total_length == pytest.approx(5.0 * one.total_length, rel=1e-9)
    assert one.total_length == pytest.approx(5.2441 * 4.22, rel=1e-3)


def test_lemniscate_shape_start_and_spacing() -> None:
    p = lemniscate(a=4.22, laps=2)[0]
    np.testing.assert_allclose(p.xy[0], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p.xy[-1], [0.0, 0.0], atol=1e-12)
    assert p.theta[0] == pytest.approx(-math.pi / 4, abs=1e-3)
    assert p.x.max() == pytest.approx(4.22, abs=1e-3) and p.x.min() == pytest.approx(-4.22, abs=1e-3)
    steps = np.diff(p.s)
    assert steps.max() <= 0.05 + 1e-9 and steps.min() > 0.049
    # Right lobe is a left turn, left lobe a right turn; the peak curvature is 3/a at the lobe tips.
    assert p.kappa[p.x > 3.0].min() > 0.0 and p.kappa[p.x < -3.0].max() < 0.0
    assert np.abs(p.kappa).max() == pytest.approx(3.0 / 4.22, rel=0.01)


def test_u_curve_geometry_and_obstacle_point() -> None:
    seq = u_curve(straight_m=3.0, radius_m=1.0)
    p = seq[0]
    assert seq.total_length == pytest.approx(6.0 + math.pi, rel=1e-3)
    np.testing.assert_allclose(p.xy[-1], [0.0, 2.0], atol=1e-9)
    assert seq.end_pose().yaw == pytest.approx(math.pi, abs=1e-3) or seq.end_pose().yaw == pytest.approx(
        -math.pi, abs=1e-3
    )
    assert highest_curvature_point(seq) == pytest.approx((4.0, 1.0), abs=0.03)  # apex of the arc
    assert highest_curvature_point(p) == pytest.approx((4.0, 1.0), abs=0.03)


def test_oval_and_rectangle_lengths_and_closure() -> None:
    o = oval(laps=3)
    assert o.total_length == pytest.approx(3.0 * (40.0 + 12.0 * math.pi), rel=1e-3)
    r = rectangle_field()
    assert 150.0 <= r.total_length <= 160.0  # thesis: 159.83 m
    assert r.total_length == pytest.approx(150.0 + 2.0 * math.pi, rel=1e-3)
    for seq in (o, r):
        np.testing.assert_array_equal(seq[0].xy[0], seq[0].xy[-1])
        assert seq[0].kappa.min() > -0.2  # only left turns (up to spline ripple)
    sharp = rectangle_field(width_m=4.0, height_m=3.0, corner_radius_m=0.0)
    assert sharp.total_length == pytest.approx(14.0)


def test_circle_and_straight() -> None:
    c = circle(radius_m=2.0, laps=2)
    assert c.total_length == pytest.approx(8.0 * math.pi, rel=1e-3)
    assert c[0].y.max() == pytest.approx(4.0, abs=1e-3)
    s = straight(length_m=3.0, ds=0.1)
    assert s[0].n == 31 and s.total_length == pytest.approx(3.0)


def test_start_pose_places_the_path() -> None:
    start = Pose2D(1.0, -2.0, math.pi / 2, "odom")
    seq = u_curve(start=start)
    assert seq.frame == "odom"
    np.testing.assert_allclose(seq[0].xy[0], [1.0, -2.0])
    np.testing.assert_allclose(seq[0].xy[-1], [-1.0, -2.0], atol=1e-9)  # (0, 2) rotated by 90°
    assert seq.start_pose().yaw == pytest.approx(math.pi / 2, abs=1e-6)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: lemniscate(a=-1.0), "a must be a positive finite number, got -1.0"),
        (lambda: lemniscate(laps=0), "laps must be a positive integer, got 0"),
        (lambda: oval(ds=0.0), "ds must be a positive"),
        (lambda: circle(radius_m=float("nan")), "radius_m must be a positive"),
        (lambda: rectangle_field(corner_radius_m=-1.0), "corner_radius_m must be a finite number >= 0"),
        (lambda: straight(length_m=0.0), "length_m must be a positive"),
    ],
)
def test_generator_parameter_errors(call: object, match: str) -> None:
    with pytest.raises(PathError, match=match):
        call()  # type: ignore[operator]


# ---------------------------------------------------------------------- static planner
def test_static_straight_then_left_arc_ends_at_the_expected_pose() -> None:
    seq = static_segments([[2.0], [1.5708, 1.0]])
    assert len(seq) == 1 and seq[0].forward
    end = seq.end_pose()
    assert (end.x, end.y) == pytest.approx((3.0, 1.0), abs=1e-4)
    assert end.yaw == pytest.approx(1.5708, abs=2e-3)
    assert seq[0].n == 1 + 20 + 16  # ceil(2/0.1) straight steps, ceil(1.5708/0.1) arc steps
    assert seq.total_length == pytest.approx(2.0 + 1.5708, abs=2e-3)


def test_static_launch_example_drives_in_reverse() -> None:
    seq = static_segments([[-4.0], [1.57, -4.0]])
    assert len(seq) == 1 and not seq[0].forward
    end = seq.end_pose()
    # Back 4 m, then back along a quarter circle whose centre is on the robot's left.
    assert (end.x, end.y) == pytest.approx((-8.0, 4.0), abs=0.01)
    assert end.yaw == pytest.approx(-1.57, abs=2e-3)
    # Samples of the arc lie on the circle around (−4, 4).
    arc = seq[0].xy[40:]
    np.testing.assert_allclose(np.hypot(arc[:, 0] + 4.0, arc[:, 1] - 4.0), 4.0, atol=1e-9)


def test_static_direction_changes_start_new_segments() -> None:
    start = Pose2D(1.0, 1.0, math.pi, "map")
    seq = static_segments([[1.0], [-0.5], [-0.7854, -1.0], [2.0]], start=start, resolution=0.05)
    assert [seg.forward for seg in seq] == [True, False, True]
    np.testing.assert_array_equal(seq[0].xy[-1], seq[1].xy[0])
    np.testing.assert_allclose(seq[0].xy[-1], [0.0, 1.0], atol=1e-12)
    assert seq[0].n == 21


@pytest.mark.parametrize(
    ("segments", "match"),
    [
        ([], "list is empty"),
        ([[1.0], []], r"segment 1 must have 1 \(\[length\]\) or 2"),
        ([[1.0, 2.0, 3.0]], r"segment 0 must have 1"),
        ([[1.0], ["x"]], r"segment 1 must be \[length\] or \[angle, radius\] of numbers, got \['x'\]"),
        ([[float("nan")]], r"segment 0 has a non-finite value: \[nan\]"),
        ([[2.0], [0.0]], r"segment 1 is a straight of zero length: \[0.0\]"),
        ([[0.0, 1.0]], "segment 0 is an arc of zero angle"),
        ([[1.0, 0.0]], r"segment 0 is an arc of zero radius: \[1.0, 0.0\]"),
        ([[1.0], [-1e-10]], r"segment 1 is 1e-10 m long, shorter than 1e-06 m"),
        ([[1e-7, 2.0]], r"segment 0 is 2e-07 m long"),
        (5, "must be a list"),
    ],
)
def test_static_segments_errors_name_the_item(segments: object, match: str) -> None:
    with pytest.raises(PathError, match=match):
        static_segments(segments)  # type: ignore[arg-type]


def test_static_segments_rejects_bad_resolution() -> None:
    with pytest.raises(PathError, match="resolution must be a positive"):
        static_segments([[1.0]], resolution=0.0)
