"""A simulated person detector (issue #6): the target's position with noise, a limited field of view and
range, missed detections, and occlusion by the obstacles of the world.

Frames and units: the sensor sits ``sensor_offset_x_m`` ahead of the robot's reference point on its x
axis (REP-103) and looks along it; detections are world-frame (``map``) positions (m) as
:class:`gerona.tracking.kalman.Detection`, the input of :class:`~gerona.tracking.kalman.KalmanTracker`.

One call :meth:`PersonDetector.detect_ex` decides, in this order (the first failing test is the reason):

1. ``"range"``: the target's centre is nearer than ``min_range_m`` or farther than ``range_m``;
2. ``"fov"``: its bearing from the sensor is more than ``fov_rad`` / 2 off the robot's heading;
3. ``"occluded"`` (with ``occlusion``): the line of sight from the sensor to the target — its centre,
   less the ``target_radius_m`` at the target's end, the part inside the person — crosses a static
   obstacle (an edge of a box or polygon seen from outside, a circle, an occupied cell of the world's
   map) or a mover at time t, except the target's own mover (``exclude_mover``; a mover centred on the
   target within 1 µm is taken to be the target itself as well). A sensor inside a shape sees out of it,
   as the lidar does;
4. ``"missed"``: with probability ``miss_probability`` (independent per call);
5. ``"seen"``: the true centre plus isotropic Gaussian noise of std ``noise_std_m`` per axis.

Every call draws the same random numbers (two normals and one uniform), seen or not, so the sequence of
detections depends on the seed and the number of calls only — not on the geometry of earlier calls.
The occlusion test is one vectorised segment-crossing test (numpy) over all primitives.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import Pose2D, wrap_angle
from gerona.sim.components import DetectorParams
from gerona.sim.movers import MovingObstacle
from gerona.sim.world import World
from gerona.tracking.kalman import Detection

__all__ = ["DetectReason", "DetectorOutput", "DetectorParams", "PersonDetector"]

_TWO_PI = 2.0 * math.pi
_SELF_M = 1e-6  # a mover centred within this of the target is the target


class DetectReason(StrEnum):
    """Why :meth:`PersonDetector.detect_ex` did (not) report the target (module notes)."""

    SEEN = "seen"
    RANGE = "range"
    FOV = "fov"
    OCCLUDED = "occluded"
    MISSED = "missed"


class DetectorOutput(NamedTuple):
    """The detection (None unless ``reason`` is SEEN) and the reason."""

    detection: Detection | None
    reason: DetectReason


#: Below this many primitives the crossing tests are scalar python (numpy's per-call overhead dominates).
_NUMPY_MIN = 32


def _edges_cross(e: np.ndarray | list[list[float]], ox: float, oy: float, dx: float, dy: float) -> bool:
    """Does the segment (ox, oy) + u (dx, dy), u ∈ [0, 1], cross an edge of ``e`` (E, 4) rows
    ``(x1, y1, x2, y2)`` seen from outside (its right-hand side, polygons being counter-clockwise, faces
    the sensor, as for the lidar)? Solves o + u d = a + w (b − a) for (u, w) ∈ [0, 1]²."""
    if len(e) < _NUMPY_MIN:
        for x1, y1, x2, y2 in e.tolist() if isinstance(e, np.ndarray) else e:
            ax, ay, wx, wy = x1 - ox, y1 - oy, x2 - x1, y2 - y1
            den = dx * wy - dy * wx
            if wx * ay - wy * ax > 0.0 and den != 0.0:
                u, w = (ax * wy - ay * wx) / den, (ax * dy - ay * dx) / den
                if 0.0 <= u <= 1.0 and 0.0 <= w <= 1.0:
                    return True
        return False
    e = np.asarray(e, dtype=float)
    ax, ay = e[:, 0] - ox, e[:, 1] - oy
    wx, wy = e[:, 2] - e[:, 0], e[:, 3] - e[:, 1]
    den = dx * wy - dy * wx
    sgn = np.sign(den)
    u, w = (ax * wy - ay * wx) * sgn, (ax * dy - ay * dx) * sgn  # u·|den|, w·|den|
    ad = np.abs(den)
    hit = (wx * ay - wy * ax > 0.0) & (ad > 0.0) & (u >= 0.0) & (u <= ad) & (w >= 0.0) & (w <= ad)
    return bool(hit.any())


def _circles_cross(c: np.ndarray | list[list[float]], ox: float, oy: float, dx: float, dy: float) -> bool:
    """Does the segment pass through the interior of a circle of ``c`` (C, 3) rows ``(cx, cy, r)`` that
    does not contain its start?"""
    l2 = dx * dx + dy * dy
    if len(c) < _NUMPY_MIN:
        for cx, cy, r in c.tolist() if isinstance(c, np.ndarray) else c:
            wx, wy = cx - ox, cy - oy
            r2 = r * r
            if wx * wx + wy * wy > r2:
                tau = min(max((wx * dx + wy * dy) / l2, 0.0), 1.0)
                qx, qy = tau * dx - wx, tau * dy - wy
                if qx * qx + qy * qy < r2:
                    return True
        return False
    c = np.asarray(c, dtype=float)
    wx, wy = c[:, 0] - ox, c[:, 1] - oy
    r2 = c[:, 2] * c[:, 2]
    tau = np.clip((wx * dx + wy * dy) / l2, 0.0, 1.0)
    qx, qy = tau * dx - wx, tau * dy - wy
    return bool(np.any((qx * qx + qy * qy < r2) & (wx * wx + wy * wy > r2)))


class PersonDetector:
    """Detections of a target in ``world`` as seen from a robot (module notes).

    Args:
        params: the detector's parameters (None: the defaults).
        world: the obstacles that occlude (static shapes read once here, movers and map as they are).
        seed: seed of the detector's own random generator (noise and misses).
        rng: a generator to use instead of one made from ``seed``.

    ``counts`` holds how often each :class:`DetectReason` was returned (for metrics).
    """

    def __init__(
        self,
        params: DetectorParams | None = None,
        world: World | None = None,
        *,
        seed: int | None = 0,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.params = params if params is not None else DetectorParams()
        if not isinstance(self.params, DetectorParams):
            raise ConfigError(f"PersonDetector params must be DetectorParams, got {params!r}")
        self.world = world if world is not None else World()
        if not isinstance(self.world, World):
            raise ConfigError(f"PersonDetector world must be a World, got {world!r}")
        self._rng = rng if rng is not None else np.random.default_rng(seed)
        edges, circles = self.world.ray_segments()
        self._edges = np.asarray(edges, dtype=float).reshape(-1, 4)
        self._circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        self._grid = getattr(self.world, "grid_layer", None)
        # where each mover's primitives sit in World.mover_ray_segments(t): a circle row or 4 edge rows
        self._rows: list[tuple[bool, int]] = []
        nc = nb = 0
        for m in self.world.movers:
            if m.kind == "circle":
                self._rows.append((True, nc))
                nc += 1
            else:
                self._rows.append((False, 4 * nb))
                nb += 1
        self.counts: dict[DetectReason, int] = dict.fromkeys(DetectReason, 0)

    # ------------------------------------------------------------------ geometry
    def sensor_origin(self, robot_pose: Pose2D) -> tuple[float, float]:
        """World position (m) of the sensor for the robot at ``robot_pose``."""
        off = self.params.sensor_offset_x_m
        return robot_pose.x + off * math.cos(robot_pose.yaw), robot_pose.y + off * math.sin(robot_pose.yaw)

    def _mover_index(self, mover: int | MovingObstacle | None) -> int | None:
        if mover is None:
            return None
        movers = self.world.movers
        if isinstance(mover, MovingObstacle):
            for i, m in enumerate(movers):
                if m is mover:
                    return i
            raise ConfigError(f"PersonDetector exclude_mover {mover!r} is not a mover of the world")
        if isinstance(mover, bool) or not isinstance(mover, int) or not 0 <= mover < len(movers):
            raise ConfigError(
                f"PersonDetector exclude_mover must be a mover index in [0, {len(movers)}), got {mover!r}"
            )
        return mover

    def line_of_sight(
        self,
        t: float,
        sensor_xy: tuple[float, float],
        target_xy: tuple[float, float],
        *,
        target_radius_m: float = 0.25,
        exclude_mover: int | MovingObstacle | None = None,
    ) -> bool:
        """True if nothing of the world blocks the line from ``sensor_xy`` to the target's near side
        (its centre less ``target_radius_m``) at time ``t`` (s); module notes, step 3."""
        ox, oy = float(sensor_xy[0]), float(sensor_xy[1])
        px, py = float(target_xy[0]), float(target_xy[1])
        dist = math.hypot(px - ox, py - oy)
        if dist <= target_radius_m:
            return True  # the sensor is inside the person
        f = (dist - target_radius_m) / dist
        dx, dy = (px - ox) * f, (py - oy) * f
        if len(self._edges) and _edges_cross(self._edges, ox, oy, dx, dy):
            return False
        if len(self._circles) and _circles_cross(self._circles, ox, oy, dx, dy):
            return False
        if self._rows:
            me, mc = self.world.mover_ray_segments(t)
            excl = self._mover_index(exclude_mover)
            skip_c, skip_e = -1, -1
            if excl is not None:
                is_circle, row = self._rows[excl]
                skip_c, skip_e = (row, -1) if is_circle else (-1, row)
            # without the target: the excluded mover, and any mover centred on the target
            circles = [
                c
                for k, c in enumerate(mc.tolist())
                if k != skip_c and math.hypot(c[0] - px, c[1] - py) > _SELF_M
            ]
            if circles and _circles_cross(circles, ox, oy, dx, dy):
                return False
            if len(me):  # 4 edges per box, counter-clockwise
                rows = me.tolist()
                edges = []
                for k in range(0, len(rows), 4):
                    cx = 0.25 * (rows[k][0] + rows[k + 1][0] + rows[k + 2][0] + rows[k + 3][0])
                    cy = 0.25 * (rows[k][1] + rows[k + 1][1] + rows[k + 2][1] + rows[k + 3][1])
                    if k != skip_e and math.hypot(cx - px, cy - py) > _SELF_M:
                        edges.extend(rows[k : k + 4])
                if edges and _edges_cross(edges, ox, oy, dx, dy):
                    return False
        if self._grid is not None:
            los = dist - target_radius_m
            r = self._grid.ray_ranges(ox, oy, 0.0, np.array([math.atan2(dy, dx)]), los)
            if float(r[0]) < los:
                return False
        return True

    # ------------------------------------------------------------------ detections
    def detect_ex(
        self,
        t: float,
        robot_pose: Pose2D,
        target_xy: tuple[float, float],
        *,
        target_radius_m: float = 0.25,
        exclude_mover: int | MovingObstacle | None = None,
    ) -> DetectorOutput:
        """The detection of the target whose centre is at ``target_xy`` (m, world frame) at time ``t``
        (s) from the robot at ``robot_pose``, and why (module notes).

        Raises:
            ValueError: a non-finite time, pose or target position.
            ConfigError: ``exclude_mover`` is not a mover of the world.
        """
        p = self.params
        tx, ty = float(target_xy[0]), float(target_xy[1])
        if not (math.isfinite(t) and math.isfinite(tx) and math.isfinite(ty)):
            raise ValueError(
                f"PersonDetector.detect: t and target_xy must be finite, got {t!r}, {target_xy!r}"
            )
        if not (math.isfinite(target_radius_m) and target_radius_m >= 0.0):
            raise ValueError(f"PersonDetector.detect: target_radius_m must be ≥ 0, got {target_radius_m!r}")
        z = self._rng.standard_normal(2)
        u = self._rng.random()
        ox, oy = self.sensor_origin(robot_pose)
        dist = math.hypot(tx - ox, ty - oy)
        if not p.min_range_m <= dist <= p.range_m:
            reason = DetectReason.RANGE
        elif p.fov_rad < _TWO_PI and abs(wrap_angle(math.atan2(ty - oy, tx - ox) - robot_pose.yaw)) > (
            0.5 * p.fov_rad + 1e-12
        ):
            reason = DetectReason.FOV
        elif p.occlusion and not self.line_of_sight(
            t, (ox, oy), (tx, ty), target_radius_m=target_radius_m, exclude_mover=exclude_mover
        ):
            reason = DetectReason.OCCLUDED
        elif u < p.miss_probability:
            reason = DetectReason.MISSED
        else:
            reason = DetectReason.SEEN
        self.counts[reason] += 1
        if reason is not DetectReason.SEEN:
            return DetectorOutput(None, reason)
        s = p.noise_std_m
        det = Detection(float(t), tx + s * float(z[0]), ty + s * float(z[1]), s if s > 0.0 else None)
        return DetectorOutput(det, reason)

    def detect(
        self,
        t: float,
        robot_pose: Pose2D,
        target_xy: tuple[float, float],
        *,
        target_radius_m: float = 0.25,
        exclude_mover: int | MovingObstacle | None = None,
    ) -> Detection | None:
        """:meth:`detect_ex` without the reason."""
        return self.detect_ex(
            t, robot_pose, target_xy, target_radius_m=target_radius_m, exclude_mover=exclude_mover
        ).detection

    def detect_mover(self, t: float, robot_pose: Pose2D, mover: int | MovingObstacle) -> DetectorOutput:
        """:meth:`detect_ex` of one of the world's movers (index or object): its centre at ``t``, its
        bounding radius, itself excluded from the occluders."""
        i = self._mover_index(mover)
        assert i is not None
        m = self.world.movers[i]
        x, y, _ = m.pose(t)
        return self.detect_ex(t, robot_pose, (x, y), target_radius_m=m.bounding_radius, exclude_mover=i)
