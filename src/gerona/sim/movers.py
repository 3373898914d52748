"""Moving obstacles of the simulated world: circles and boxes that follow waypoints or drift at a constant
velocity.

Frames and units: world (``map``) frame, REP-103, m, rad, s. A motion is an exact function of the
simulation time t — nothing is integrated — so a mover's pose is the same bit for bit whenever and however
often it is asked for: runs are deterministic and a mover never drifts from its waypoints.

- :class:`WaypointMotion`: along the polyline ``points`` at ``speed_mps``, starting at the first point at
  t = 0; ``loop=True`` closes the polyline (last point back to the first) and goes round for ever,
  ``loop=False`` stops at the last point and stays there.
- :class:`ConstantVelocity`: from (``x_m``, ``y_m``) at t = 0 with velocity (``vx_mps``, ``vy_mps``).

A box's yaw follows its direction of motion (the current leg, or the velocity); while it stands still
(a finished, non-looping waypoint motion keeps its last leg's direction; a zero velocity) it keeps its
given ``yaw``. The :class:`~gerona.sim.world.World` holds the movers; the simulator tests the robot's
footprint against their poses at every physics step and the lidar sees them at the scan's time like any
other obstacle (occlusion included).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypeAlias, runtime_checkable

import numpy as np

from gerona.errors import ConfigError
from gerona.sim.obstacles import BoxObstacle, CircleObstacle
from gerona.sim.shapes import (
    CONTACT_TOL_M,
    _edges,
    _FootprintData,
    _point_polygon,
    _polygon_distance,
    _to_body,
)

__all__ = ["ConstantVelocity", "Motion", "MoverSet", "MovingObstacle", "TimedMotion", "WaypointMotion"]


def _finite(owner: str, name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{owner}.{name} must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class WaypointMotion:
    """Along ``points`` ((x, y) pairs, m, world frame, at least two) at ``speed_mps`` (m/s, > 0); see the
    module notes for ``loop``.

    Raises:
        ConfigError: fewer than two points, a non-finite coordinate, two consecutive equal points (a leg of
            zero length has no direction), or a speed that is not a positive finite number.
    """

    points: tuple[tuple[float, float], ...]
    speed_mps: float
    loop: bool = False
    _cum: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _legs: tuple[tuple[float, float, float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            pts = tuple((float(x), float(y)) for x, y in self.points)
        except (TypeError, ValueError):
            raise ConfigError(f"WaypointMotion.points must be (x, y) pairs, got {self.points!r}") from None
        if len(pts) < 2:
            raise ConfigError(f"WaypointMotion.points needs at least 2 points, got {len(pts)}")
        if not all(math.isfinite(c) for p in pts for c in p):
            raise ConfigError(f"WaypointMotion.points must be finite, got {self.points!r}")
        speed = _finite("WaypointMotion", "speed_mps", self.speed_mps)
        if not speed > 0.0:
            raise ConfigError(f"WaypointMotion.speed_mps must be positive, got {self.speed_mps!r}")
        if not isinstance(self.loop, bool):
            raise ConfigError(f"WaypointMotion.loop must be true or false, got {self.loop!r}")
        chain = (*pts, pts[0]) if self.loop and pts[-1] != pts[0] else pts
        legs, cum = [], [0.0]
        for i in range(len(chain) - 1):
            (ax, ay), (bx, by) = chain[i], chain[i + 1]
            length = math.hypot(bx - ax, by - ay)
            if not length > 0.0:
                raise ConfigError(
                    f"WaypointMotion.points[{i}] and [{i + 1}] are the same point {chain[i]}: "
                    "a leg needs a length"
                )
            legs.append((ax, ay, (bx - ax) / length, (by - ay) / length, math.atan2(by - ay, bx - ax)))
            cum.append(cum[-1] + length)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "speed_mps", speed)
        object.__setattr__(self, "_cum", tuple(cum))
        object.__setattr__(self, "_legs", tuple(legs))

    @property
    def length_m(self) -> float:
        """Length of the polyline (m), with the closing leg when looping."""
        return self._cum[-1]

    def pose(self, t: float) -> tuple[float, float, float | None]:
        """Position (m) and direction of motion (rad) at time ``t`` (s; t < 0 counts as 0)."""
        d = self.speed_mps * t if t > 0.0 else 0.0
        total = self._cum[-1]
        if self.loop:
            d %= total
        elif d >= total:
            ax, ay, ux, uy, heading = self._legs[-1]
            x, y = self.points[-1]
            return x, y, heading
        i = min(bisect.bisect_right(self._cum, d) - 1, len(self._legs) - 1)
        ax, ay, ux, uy, heading = self._legs[i]
        s = d - self._cum[i]
        return ax + s * ux, ay + s * uy, heading


@dataclass(frozen=True)
class ConstantVelocity:
    """From (``x_m``, ``y_m``) (m, world frame) at t = 0 with the velocity (``vx_mps``, ``vy_mps``) (m/s).

    Raises:
        ConfigError: a field is not a finite number.
    """

    x_m: float
    y_m: float
    vx_mps: float = 0.0
    vy_mps: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "vx_mps", "vy_mps"):
            object.__setattr__(self, name, _finite("ConstantVelocity", name, getattr(self, name)))

    def pose(self, t: float) -> tuple[float, float, float | None]:
        """Position (m) and direction of motion (rad; None when not moving) at time ``t`` (s)."""
        vx, vy = self.vx_mps, self.vy_mps
        heading = math.atan2(vy, vx) if (vx != 0.0 or vy != 0.0) else None
        return self.x_m + vx * t, self.y_m + vy * t, heading


@runtime_checkable
class TimedMotion(Protocol):
    """Any exact motion: ``pose(t) -> (x, y, yaw | None)`` (e.g. `gerona.sim.person.PacedRoute`)."""

    def pose(self, t: float) -> tuple[float, float, float | None]: ...


Motion: TypeAlias = WaypointMotion | ConstantVelocity | TimedMotion


@dataclass(frozen=True)
class MovingObstacle:
    """A circle (``radius``) or a box (``length`` along its heading, ``width`` across; m) moved by
    ``motion``. Build with :meth:`circle` or :meth:`box`. ``yaw`` (rad) is a box's heading while it is
    not moving.

    Raises:
        ConfigError: an unknown kind, a size that is not a positive finite number, or a motion that is not
            a :data:`Motion`.
    """

    kind: str
    motion: Motion
    radius: float = 0.0
    length: float = 0.0
    width: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("circle", "box"):
            raise ConfigError(f"MovingObstacle.kind must be 'circle' or 'box', got {self.kind!r}")
        if not isinstance(self.motion, TimedMotion):
            raise ConfigError(
                "MovingObstacle.motion must be a motion with pose(t) (WaypointMotion, ConstantVelocity, "
                f"PacedRoute), got {self.motion!r}"
            )
        sizes = ("radius",) if self.kind == "circle" else ("length", "width")
        for name in sizes:
            v = _finite("MovingObstacle", name, getattr(self, name))
            if not v > 0.0:
                raise ConfigError(f"MovingObstacle.{name} must be positive, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "yaw", _finite("MovingObstacle", "yaw", self.yaw))

    @classmethod
    def circle(cls, radius: float, motion: Motion) -> MovingObstacle:
        return cls("circle", motion, radius=radius)

    @classmethod
    def box(cls, length: float, width: float, motion: Motion, *, yaw: float = 0.0) -> MovingObstacle:
        return cls("box", motion, length=length, width=width, yaw=yaw)

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the circle about the centre that contains the obstacle."""
        return self.radius if self.kind == "circle" else 0.5 * math.hypot(self.length, self.width)

    def pose(self, t: float) -> tuple[float, float, float]:
        """Centre (m) and yaw (rad) at time ``t`` (s)."""
        x, y, heading = self.motion.pose(t)
        return x, y, self.yaw if heading is None else heading

    def at(self, t: float) -> CircleObstacle | BoxObstacle:
        """The obstacle at time ``t`` as a static shape (for plots, exports and tests)."""
        x, y, yaw = self.pose(t)
        if self.kind == "circle":
            return CircleObstacle(x, y, self.radius)
        return BoxObstacle(x, y, self.length, self.width, yaw)


def _box_corners(x: float, y: float, hl: float, hw: float, yaw: float) -> list[tuple[float, float]]:
    """Counter-clockwise corners of a box (rear-right first), as :func:`gerona.sim.world.make_box_polygon`."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [
        (x + c * lx - s * ly, y + s * lx + c * ly) for lx, ly in ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))
    ]


class MoverSet:
    """The moving obstacles of a world and the queries on their poses at a time t (used by `World`)."""

    def __init__(self, movers: Sequence[MovingObstacle]) -> None:
        ms = tuple(movers)
        for i, m in enumerate(ms):
            if not isinstance(m, MovingObstacle):
                raise ConfigError(f"World.movers[{i}] must be a MovingObstacle, got {m!r}")
        self.movers = ms
        # per mover: is it a circle, its radius or half length / half width, its bounding radius
        self._shape = tuple(
            (m.kind == "circle", m.radius, 0.5 * m.length, 0.5 * m.width, m.bounding_radius) for m in ms
        )
        self._n_circles = sum(1 for m in ms if m.kind == "circle")

    def __len__(self) -> int:
        return len(self.movers)

    def _distance(
        self, fd: _FootprintData, i: int, x: float, y: float, c: float, s: float, t: float, stop_m: float
    ) -> float:
        """Footprint (at x, y with c, s = cos, sin yaw) to mover ``i`` at time t (m), 0 on overlap or
        contact, ``inf`` when its bounding circle is farther than ``stop_m`` (when ``stop_m`` ≥ 0)."""
        is_circle, r, hl, hw, rb = self._shape[i]
        mx, my, myaw = self.movers[i].pose(t)
        dx, dy = mx - x, my - y
        if stop_m >= 0.0 and math.hypot(dx, dy) - rb - fd.radius > stop_m:
            return math.inf
        inside, d2 = _point_polygon(c * dx + s * dy, -s * dx + c * dy, fd.edges)
        if is_circle:
            return 0.0 if inside else max(0.0, math.sqrt(d2) - r)
        if stop_m >= 0.0 and not inside and math.sqrt(d2) - rb > stop_m:
            return math.inf  # the footprint misses the box's bounding circle by more than stop_m
        edges = _edges(_box_corners(mx, my, hl, hw, myaw))
        return _polygon_distance(fd.edges, _to_body(edges, x, y, c, s), -1.0)

    def collides(self, fd: _FootprintData, x: float, y: float, yaw: float, t: float) -> bool:
        """Does the footprint at (x, y, yaw) overlap or touch a mover at time t?"""
        c, s = math.cos(yaw), math.sin(yaw)
        for i in range(len(self.movers)):
            if self._distance(fd, i, x, y, c, s, t, CONTACT_TOL_M) <= CONTACT_TOL_M:
                return True
        return False

    def clearance(
        self, fd: _FootprintData, x: float, y: float, yaw: float, t: float, horizon_m: float
    ) -> float:
        """Distance (m) from the footprint to the nearest mover at time t; 0 on contact, inf beyond the
        horizon (m)."""
        c, s = math.cos(yaw), math.sin(yaw)
        best = math.inf
        for i in range(len(self.movers)):
            d = self._distance(fd, i, x, y, c, s, t, horizon_m)
            if d <= CONTACT_TOL_M:
                return 0.0
            if d < best:
                best = d
        return best if best <= horizon_m else math.inf

    def ray_segments(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The movers' lidar primitives at time t: box edges (E, 4) ``(x1, y1, x2, y2)`` counter-clockwise
        per box, and circles (C, 3) ``(cx, cy, r)`` (m, world frame)."""
        edges = np.empty((4 * (len(self.movers) - self._n_circles), 4))
        circles = np.empty((self._n_circles, 3))
        ie = ic = 0
        for m, (is_circle, r, hl, hw, _) in zip(self.movers, self._shape, strict=True):
            x, y, yaw = m.pose(t)
            if is_circle:
                circles[ic] = (x, y, r)
                ic += 1
            else:
                p = _box_corners(x, y, hl, hw, yaw)
                for k in range(4):
                    edges[ie + k] = (*p[k], *p[(k + 1) % 4])
                ie += 4
        return edges, circles

    def obstacles_at(self, t: float) -> tuple[CircleObstacle | BoxObstacle, ...]:
        """Every mover at time t as a static shape."""
        return tuple(m.at(t) for m in self.movers)
