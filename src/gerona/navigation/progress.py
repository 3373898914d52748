"""Progress along the followed path, blocked-progress detection, and the memory of sensed obstacles.

`ProgressMonitor` projects the pose onto the path (segment by segment, as the follower does:
`gerona.path.sequence_projector`) and says when progress stopped: the collision box held the robot for
``obstacle_stop_s`` without a break, or the arc length along the path grew by less than
``progress_min_m`` in ``no_progress_timeout_s``.
`ObstacleMemory` keeps the world-frame obstacle points of the last ``memory_s`` (one point per 5 cm cell),
so that a replan after a rotation sees what the lidar saw all round, not only its last scan.

A recovery must change something. Points of a mapped obstacle are not marked into a plan (the map has
them), so a robot whose collision box stopped it beside a mapped pillar would get the same plan again and
again. :func:`blocker_points` therefore takes the points that stopped it — the sensed points in the
corridor ahead of the footprint (behind, when reversing) — with a ring of `BLOCKER_HALO_M` round each,
which lies off the mapped cells and is marked: the next plan keeps that much farther from what blocked
it. :func:`same_way` tells whether a new plan still takes the way that was blocked (the Navigator then
goes on with the next recovery step instead of following it).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from gerona.control.base import CUSP_END_TOLERANCE_M, SEGMENT_END_TOLERANCE_M
from gerona.geometry import inverse_transform_points, transform_points
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.path.sequence_projector import SequenceProjector

#: Cell (m) of the obstacle memory's deduplication.
MEMORY_CELL_M = 0.05
#: The memory holds at most this many points (the oldest scans go first).
MEMORY_MAX_POINTS = 50_000
#: Radius (m) of the ring of points marked round each point that stopped the robot.
BLOCKER_HALO_M = 0.25
#: Marked blocker points keep this much (m) beyond the footprint's radius from the robot when it plans (the
#: planner's footprint margin and a cell).
BLOCKER_CLEAR_M = 0.25
#: How far (m) beyond the footprint's front, and aside of its sides, a sensed point counts as a blocker.
BLOCKER_AHEAD_M = 1.0
BLOCKER_ASIDE_M = 0.3
#: A new plan whose points (from `SAME_WAY_FROM_M` to `SAME_WAY_TO_M` along it) all lie within
#: `SAME_WAY_TOL_M` of the blocked path takes the same way.
SAME_WAY_FROM_M, SAME_WAY_TO_M, SAME_WAY_TOL_M = 0.5, 4.0, 0.15
_HALO = BLOCKER_HALO_M * np.column_stack(
    (np.cos(np.arange(8) * np.pi / 4.0), np.sin(np.arange(8) * np.pi / 4.0))
)


def blocker_points(obs: Observation, footprint: Any, *, forward: bool = True) -> np.ndarray:
    """The world points (N×2) that stopped the robot (module docstring): the sensed points (robot frame)
    within `BLOCKER_AHEAD_M` ahead of the footprint's front (behind its back when not ``forward``) and
    `BLOCKER_ASIDE_M` aside of its sides, each with its ring of `BLOCKER_HALO_M`."""
    pts = np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)
    if not len(pts):
        return pts
    v = np.asarray(footprint.vertices, dtype=float)
    x = pts[:, 0] if forward else -pts[:, 0]
    front = float(v[:, 0].max()) if forward else -float(v[:, 0].min())
    aside = 0.5 * (float(v[:, 1].max()) - float(v[:, 1].min())) + BLOCKER_ASIDE_M
    near = pts[(x >= 0.0) & (x <= front + BLOCKER_AHEAD_M) & (np.abs(pts[:, 1]) <= aside)]
    if not len(near):
        return np.zeros((0, 2))
    ring = (near[:, None, :] + _HALO[None, :, :]).reshape(-1, 2)
    return _one_per_cell(transform_points(np.concatenate((near, ring)), obs.pose))


def same_way(new: PathSequence, old: PathSequence) -> bool:
    """Whether plan ``new`` takes the way of ``old`` (module docstring)."""
    pts = []
    for seg in new:
        s = np.arange(0.0, seg.length, 0.1)
        pts.append(np.column_stack((np.interp(s, seg.s, seg.x), np.interp(s, seg.s, seg.y))))
    xy = np.concatenate(pts)
    along = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    xy = xy[(along >= SAME_WAY_FROM_M) & (along <= SAME_WAY_TO_M)]
    if not len(xy):
        return False
    ref = np.concatenate([seg.resample(0.05).xy if seg.length > 0.05 else seg.xy for seg in old])
    d2 = ((xy[:, None, :] - ref[None, :, :]) ** 2).sum(axis=2).min(axis=1)
    return bool(np.sqrt(d2.max()) <= SAME_WAY_TOL_M)


def planning_observation(obs: Observation, memory_xy: np.ndarray, blockers: np.ndarray, radius_m: float
                         ) -> Observation:  # fmt: skip
    """``obs`` with the remembered obstacle points and the blockers' rings (world frame) added to its
    cloud, for the planner of a blocked episode: the remembered points under the footprint's circle
    (``radius_m``) left out (a passing obstacle may have been there), the rings within ``radius_m`` +
    `BLOCKER_CLEAR_M` too (they never enclose the robot itself, the planner's margin round it included)."""
    if not len(memory_xy) and not len(blockers):
        return obs
    local, ring = inverse_transform_points(memory_xy, obs.pose), inverse_transform_points(blockers, obs.pose)
    local = local[np.hypot(local[:, 0], local[:, 1]) > radius_m]
    ring = ring[np.hypot(ring[:, 0], ring[:, 1]) > radius_m + BLOCKER_CLEAR_M]
    cloud = np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)
    return obs._replace(obstacles=np.concatenate((cloud, local, ring)))


class ProgressMonitor:
    """Arc length along a `PathSequence` and the blocked test (module docstring)."""

    def __init__(self, path: PathSequence, t: float, *, obstacle_stop_s: float, no_progress_s: float,
                 progress_min_m: float) -> None:  # fmt: skip
        self.path = path
        self.obstacle_stop_s = obstacle_stop_s
        self.no_progress_s = no_progress_s
        self.progress_min_m = progress_min_m
        self._proj = SequenceProjector(path, segment_end_tolerance_m=SEGMENT_END_TOLERANCE_M,
                                       cusp_end_tolerance_m=CUSP_END_TOLERANCE_M)  # fmt: skip
        self.s = 0.0
        self._ref_s = -np.inf
        self._ref_t = t
        self._obstacle_t: float | None = None
        self.travelled_m = 0.0  # progress (m) since the monitor started

    @property
    def segment_index(self) -> int:
        """The path segment the robot is on."""
        return self._proj.index

    def update(self, obs: Observation, t: float, *, obstacle: bool) -> str | None:
        """Update with the cycle's pose; ``obstacle``: the collision box holds the robot this cycle.
        Returns why progress is blocked, or None."""
        p = obs.pose
        proj = self._proj.update(p.x, p.y, p.yaw)
        self.s = self._proj.s_total_of(proj, self._proj.index)
        if self._ref_s == -np.inf:
            self._ref_s = self.s
        if self.s >= self._ref_s + self.progress_min_m:
            self.travelled_m += self.s - self._ref_s
            self._ref_s, self._ref_t = self.s, t
        if not obstacle:
            self._obstacle_t = None
        elif self._obstacle_t is None:
            self._obstacle_t = t
        if self._obstacle_t is not None and t - self._obstacle_t >= self.obstacle_stop_s:
            return f"the collision box stopped the robot for {t - self._obstacle_t:.1f} s"
        if t - self._ref_t >= self.no_progress_s:
            dt = t - self._ref_t
            return f"less than {self.progress_min_m:g} m of progress along the path in {dt:.1f} s"
        return None


class ObstacleMemory:
    """World-frame obstacle points of the last ``memory_s`` seconds, one per `MEMORY_CELL_M` cell."""

    def __init__(self, memory_s: float) -> None:
        self.memory_s = memory_s
        self._scans: deque[tuple[float, np.ndarray]] = deque()
        self._last: np.ndarray | None = None
        self._n = 0

    def clear(self) -> None:
        self._scans.clear()
        self._last = None
        self._n = 0

    def add(self, obs: Observation, t: float) -> None:
        """Remember the observation's cloud (once per new cloud array)."""
        cloud = obs.obstacles
        if self.memory_s <= 0 or cloud is self._last:
            return
        self._last = cloud
        self._forget(t)
        if not len(cloud):
            return
        world = transform_points(np.asarray(cloud, dtype=float), obs.pose)
        pts = _one_per_cell(world)
        self._scans.append((t, pts))
        self._n += len(pts)
        while self._n > MEMORY_MAX_POINTS and len(self._scans) > 1:
            self._n -= len(self._scans.popleft()[1])

    def _forget(self, t: float) -> None:
        while self._scans and t - self._scans[0][0] > self.memory_s:
            self._n -= len(self._scans.popleft()[1])

    def points(self, t: float) -> np.ndarray:
        """The remembered points (N×2, world frame, deduplicated)."""
        self._forget(t)
        if not self._scans:
            return np.zeros((0, 2))
        return _one_per_cell(np.concatenate([p for _, p in self._scans]))


def _one_per_cell(pts: np.ndarray) -> np.ndarray:
    """The first point of each `MEMORY_CELL_M` cell (one int64 key per cell: a 1-D unique is fast)."""
    cells = np.floor(pts / MEMORY_CELL_M).astype(np.int64)
    keys = (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)
    _, first = np.unique(keys, return_index=True)
    return pts[np.sort(first)]


__all__ = [
    "BLOCKER_CLEAR_M",
    "MEMORY_CELL_M",
    "ObstacleMemory",
    "ProgressMonitor",
    "blocker_points",
    "planning_observation",
    "same_way",
]
