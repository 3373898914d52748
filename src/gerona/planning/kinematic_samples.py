"""The kinematic planner's path from its search's samples: a `PathSequence` split where the robot stops
(cusps, turns on the spot). Internal to the planning package."""

from __future__ import annotations

import math

import numpy as np

from gerona.geometry import Pose2D, wrap_angle
from gerona.path import Path, PathSequence

#: A heading change between consecutive path chords above this (rad) is a turn on the spot, and splits
#: the path there (the robot stops, turns and drives on; the post-processor keeps the point).
TURN_SPLIT_RAD = math.radians(40.0)
#: Samples nearer than this (m) are one point of the path.
_SAME_POINT_M = 1e-6


def to_sequence(
    samples: tuple[list[float], list[float], list[float], list[int]], origin: Pose2D, frame: str,
    split_turns_rad: float | None = None,
) -> PathSequence | None:  # fmt: skip
    """Local-frame samples (x, y, yaw, direction into the sample) → a `PathSequence` in the grid's frame,
    split at cusps and where the chords turn by more than :data:`TURN_SPLIT_RAD` (near-duplicate samples
    dropped), and at every turn on the spot of more than ``split_turns_rad`` (rad; None: none besides):
    a robot that turns about a point off its reference point (`gerona.planning.footprint_plan.
    plan_at_pivot`) must not have such a turn rounded into a curve. None if the samples do not move."""
    xs, ys, ts, dirs = samples
    kx, ky, kd, spot = [xs[0]], [ys[0]], [dirs[0]], [0.0]
    arrived = ts[0]  # the heading with which the path reached its last point
    for x, y, t, d in zip(xs[1:], ys[1:], ts[1:], dirs[1:], strict=True):
        if math.hypot(x - kx[-1], y - ky[-1]) > _SAME_POINT_M:
            kx.append(x)
            ky.append(y)
            kd.append(d)
            spot.append(0.0)
            arrived = t
        else:  # a turn on the spot at the last point
            spot[-1] = max(spot[-1], abs(wrap_angle(t - arrived)))
    if len(kx) < 2:
        return None
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    lx, ly = np.asarray(kx), np.asarray(ky)
    pts = np.column_stack([origin.x + c * lx - s * ly, origin.y + s * lx + c * ly])
    chord = np.arctan2(np.diff(ly), np.diff(lx))
    turn = np.abs(np.remainder(np.diff(chord) + math.pi, 2 * math.pi) - math.pi)  # at points 1 .. n − 2
    split = math.inf if split_turns_rad is None else split_turns_rad
    segments, first = [], 0
    for k in range(1, len(kx)):
        last = k == len(kx) - 1
        if last or kd[k + 1] != kd[k] or turn[k - 1] > TURN_SPLIT_RAD or spot[k] > split:
            segments.append(Path(pts[first : k + 1], forward=kd[k] > 0, frame=frame))
            first = k
    return PathSequence(segments)


__all__ = ["TURN_SPLIT_RAD", "to_sequence"]
