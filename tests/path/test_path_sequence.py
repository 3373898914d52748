"""PathSequence: construction, splitting at cusps (from_poses), to_poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.path import Path, PathError, PathSequence


def forward_then_reverse() -> tuple[np.ndarray, np.ndarray]:
    """Drive +x to (2, 0), then back up to (1, −1) along a quarter circle, the yaw turning to +π/2."""
    fwd = np.column_stack((np.linspace(0.0, 2.0, 21), np.zeros(21)))
    phi = np.linspace(0.0, 0.5 * math.pi, 16)[1:]
    rev = np.column_stack((2.0 - np.sin(phi), -(1.0 - np.cos(phi))))
    xy = np.vstack((fwd, rev))
    yaw = np.concatenate((np.zeros(21), phi))  # the robot faces away from its motion when reversing
    return xy, yaw


def test_construction_and_container_protocol() -> None:
    a = Path([[0, 0], [1, 0]])
    b = Path([[1, 0], [0, 0]], forward=False)
    seq = PathSequence([a, b])
    assert len(seq) == 2 and seq[0] is a and seq[-1] is b and list(seq) == [a, b]
    assert seq.segments == (a, b)
    assert seq.total_length == pytest.approx(2.0)
    assert seq.frame == "map"
    assert "[FR]" in repr(seq)
    assert PathSequence.single(a).segments == (a,)


def test_construction_errors() -> None:
    with pytest.raises(PathError, match="at least one segment"):
        PathSequence([])
    with pytest.raises(PathError, match="segment 1 is not a Path but list"):
        PathSequence([Path([[0, 0], [1, 0]]), [[0, 0]]])  # type: ignore[list-item]
    with pytest.raises(PathError, match=r"share one frame, got \['map', 'odom'\]"):
        PathSequence([Path([[0, 0], [1, 0]]), Path([[1, 0], [2, 0]], frame="odom")])


def test_from_poses_with_yaw_splits_at_the_cusp_and_flags_reverse() -> None:
    xy, yaw = forward_then_reverse()
    seq = PathSequence.from_poses(xy, yaw, frame="odom")
    assert [seg.forward for seg in seq] == [True, False]
    assert seq.frame == "odom"
    np.testing.assert_array_equal(seq[0].xy[-1], seq[1].xy[0])  # the cusp belongs to both
    np.testing.assert_array_equal(seq[0].xy[-1], [2.0, 0.0])
    assert (seq[0].n, seq[1].n) == (21, 16)
    # A reversing robot's yaw is opposite to the tangent of the point order.
    np.testing.assert_allclose(seq[1].yaw_along()[1:-1], yaw[21:-1], atol=0.01)


def test_from_poses_reverse_first() -> None:
    xy = np.column_stack((np.linspace(0.0, -3.0, 7), np.zeros(7)))
    seq = PathSequence.from_poses(xy, np.zeros(7))
    assert len(seq) == 1 and not seq[0].forward


def test_from_poses_without_yaw_alternates_at_sharp_turns() -> None:
    xy = np.array([[0, 0], [1, 0], [2, 0], [1.5, 0.2], [1.0, 0.4], [1.5, 1.0], [2.0, 1.5]])
    seq = PathSequence.from_poses(xy)
    assert [seg.forward for seg in seq] == [True, False, True]
    assert [seg.n for seg in seq] == [3, 3, 3]
    # A 90° corner (dot = 0) is not a cusp.
    corner = PathSequence.from_poses([[0, 0], [1, 0], [1, 1], [1, 2]])
    assert len(corner) == 1 and corner[0].forward


def test_from_poses_zero_steps_inherit_the_direction() -> None:
    xy = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [2, 0], [1, 0]])
    yaw = np.zeros(6)
    seq = PathSequence.from_poses(xy, yaw)
    assert [seg.forward for seg in seq] == [True, False]
    np.testing.assert_allclose(seq[0].xy, [[0, 0], [1, 0], [2, 0]])


@pytest.mark.parametrize(
    ("xy", "yaw", "match"),
    [
        ([[0, 0]], None, "at least two poses, got 1"),
        ([[1, 1], [1, 1], [1, 1]], None, "fewer than two distinct points"),
        ([[0, 0], [1, 0]], [0.0], r"yaw must have shape \(2,\)"),
        ([[0, 0], [1, 0]], [0.0, float("nan")], "yaw: value 1 is not finite"),
        ([[0, 0], [float("inf"), 0]], None, "point 1 is not finite"),
    ],
)
def test_from_poses_errors(xy: object, yaw: object, match: str) -> None:
    with pytest.raises(PathError, match=match):
        PathSequence.from_poses(xy, yaw)  # type: ignore[arg-type]


def test_to_poses_round_trips_through_from_poses() -> None:
    xy, yaw = forward_then_reverse()
    seq = PathSequence.from_poses(xy, yaw)
    out_xy, out_yaw = seq.to_poses()
    np.testing.assert_allclose(out_xy, xy)  # the cusp appears once
    assert len(out_yaw) == len(xy)
    assert abs(out_yaw[5]) < 1e-6  # forward: yaw = tangent
    again = PathSequence.from_poses(out_xy, out_yaw)
    assert [seg.forward for seg in again] == [True, False]
    assert [seg.n for seg in again] == [seg.n for seg in seq]
    assert seq.start_pose().as_tuple() == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    end = seq.end_pose()
    assert (end.x, end.y) == pytest.approx((1.0, -1.0))
    assert end.yaw == pytest.approx(0.5 * math.pi, abs=0.05)


def test_the_sequence_projector_ends_a_segment_before_a_cusp_with_the_cusp_tolerance() -> None:
    """A segment with a cusp ahead ends within the cusp tolerance (2 cm, the controllers' rule), another
    one within the segment tolerance (5 cm); the ground-truth error once switched 5 cm early at a cusp."""
    from gerona.path.sequence_projector import SequenceProjector

    a = Path(np.column_stack((np.linspace(0.0, 1.0, 21), np.zeros(21))))
    b = Path(np.column_stack((np.linspace(1.0, 2.0, 21), np.zeros(21))))
    back = Path(np.column_stack((np.linspace(2.0, 1.0, 21), np.full(21, 0.0))), forward=False)
    cusp = PathSequence([a, back])
    plain = PathSequence([a, b])
    for seq, cusp_tol, index in ((cusp, 0.02, 0), (cusp, None, 1), (plain, 0.02, 1)):
        proj = SequenceProjector(seq, segment_end_tolerance_m=0.05, cusp_end_tolerance_m=cusp_tol)
        proj.update(0.97, 0.0, 0.0)  # 3 cm before the first segment's end
        assert proj.index == index, (seq, cusp_tol)
    proj = SequenceProjector(cusp, segment_end_tolerance_m=0.05, cusp_end_tolerance_m=0.02)
    proj.update(0.985, 0.0, 0.0)
    assert proj.index == 1
