"""Static obstacles of the simulated world: circles, boxes and polygons (validated, immutable).

Frame: every obstacle is given in the world (``map``) frame, REP-103 (x forward, y left, yaw
counter-clockwise), metres and radians. Each exposes a broad-phase centre and bounding radius for the
collision queries of :class:`gerona.sim.world.World` (which re-exports every name of this module).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TypeAlias

import numpy as np
import shapely

from gerona.errors import ConfigError

__all__ = [
    "BoxObstacle",
    "CircleObstacle",
    "Obstacle",
    "PolygonObstacle",
    "make_box_polygon",
]


def _as_float(owner: str, name: str, value: object) -> float:
    """``value`` as a finite float, or a :class:`ConfigError` naming ``owner.name``."""
    if isinstance(value, bool):
        raise ConfigError(f"{owner}.{name} must be a finite number, got {value!r}")
    try:
        f = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{owner}.{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(f):
        raise ConfigError(f"{owner}.{name} must be a finite number, got {value!r}")
    return f


def _as_positive(owner: str, name: str, value: object) -> float:
    f = _as_float(owner, name, value)
    if not f > 0.0:
        raise ConfigError(f"{owner}.{name} must be positive, got {value!r}")
    return f


def _signed_area(v: np.ndarray) -> float:
    """Shoelace signed area (m²) of a closed polygon given without its repeated first vertex."""
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def make_box_polygon(x: float, y: float, length: float, width: float, yaw: float) -> np.ndarray:
    """The 4×2 counter-clockwise corners (m, world frame) of a box centred at ``(x, y)``.

    ``length`` (m) is measured along the box's own x axis, which points at ``yaw`` (rad); ``width`` (m)
    along its y axis. Corners run counter-clockwise from the rear-right one (rear-right, front-right,
    front-left, rear-left).
    """
    hl, hw = 0.5 * length, 0.5 * width
    c, s = math.cos(yaw), math.sin(yaw)
    local = ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))
    return np.array([(x + c * lx - s * ly, y + s * lx + c * ly) for lx, ly in local])


class _CentredAtXY:
    """The broad-phase centre of a shape centred at its ``x``, ``y`` fields (m)."""

    x: float
    y: float

    @property
    def cx(self) -> float:
        """Broad-phase centre x (m): the shape's centre."""
        return self.x

    @property
    def cy(self) -> float:
        """Broad-phase centre y (m): the shape's centre."""
        return self.y

    @property
    def center(self) -> tuple[float, float]:
        """Broad-phase centre ``(cx, cy)`` (m)."""
        return (self.x, self.y)


@dataclass(frozen=True)
class CircleObstacle(_CentredAtXY):
    """A disc of ``radius`` (m) centred at ``(x, y)`` (m, world frame).

    Raises:
        ConfigError: a field is not finite, or ``radius`` is not positive.
    """

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _as_float("CircleObstacle", "x", self.x))
        object.__setattr__(self, "y", _as_float("CircleObstacle", "y", self.y))
        object.__setattr__(self, "radius", _as_positive("CircleObstacle", "radius", self.radius))

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of a circle about :attr:`center` that contains the obstacle (here exact)."""
        return self.radius

    def to_shapely(self, *, quad_segs: int = 16) -> shapely.Polygon:
        """A polygonal approximation (``4 * quad_segs`` vertices, inscribed) for plotting or export.

        The world's own queries use the exact circle, not this polygon.
        """
        return shapely.Point(self.x, self.y).buffer(self.radius, quad_segs=quad_segs)


@dataclass(frozen=True)
class BoxObstacle(_CentredAtXY):
    """A rectangle centred at ``(x, y)`` (m), ``length`` (m) along its heading ``yaw`` (rad), ``width`` (m)
    across it.

    Raises:
        ConfigError: a field is not finite, or ``length`` / ``width`` is not positive.
    """

    x: float
    y: float
    length: float
    width: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _as_float("BoxObstacle", "x", self.x))
        object.__setattr__(self, "y", _as_float("BoxObstacle", "y", self.y))
        object.__setattr__(self, "length", _as_positive("BoxObstacle", "length", self.length))
        object.__setattr__(self, "width", _as_positive("BoxObstacle", "width", self.width))
        object.__setattr__(self, "yaw", _as_float("BoxObstacle", "yaw", self.yaw))

    @property
    def bounding_radius(self) -> float:
        """Half the diagonal (m): the circumscribed circle about :attr:`center`."""
        return 0.5 * math.hypot(self.length, self.width)

    def polygon(self) -> np.ndarray:
        """The 4×2 counter-clockwise corners (m, world frame), see :func:`make_box_polygon`."""
        return make_box_polygon(self.x, self.y, self.length, self.width, self.yaw)

    def to_shapely(self) -> shapely.Polygon:
        """The box as a shapely polygon (world frame)."""
        return shapely.Polygon(self.polygon())


@dataclass(frozen=True)
class PolygonObstacle:
    """A simple polygon (convex or concave) with ``vertices`` ``((x, y), ...)`` in m, world frame.

    The vertices are stored as a tuple of float pairs, reordered counter-clockwise if given clockwise;
    do not repeat the first vertex at the end.

    Raises:
        ConfigError: fewer than 3 vertices, a non-finite coordinate, zero area, or self-intersection.
    """

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        try:
            v = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(
                f"PolygonObstacle.vertices must be a sequence of (x, y) pairs, got {self.vertices!r}"
            ) from None
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise ConfigError(
                "PolygonObstacle.vertices needs at least 3 (x, y) pairs, "
                f"got shape {v.shape}: {self.vertices!r}"
            )
        if not np.all(np.isfinite(v)):
            raise ConfigError(f"PolygonObstacle.vertices must be finite, got {self.vertices!r}")
        area = _signed_area(v)
        if abs(area) < 1e-12:
            raise ConfigError(f"PolygonObstacle.vertices enclose zero area: {self.vertices!r}")
        if area < 0.0:
            v = v[::-1]
        if not shapely.Polygon(v).is_valid:
            raise ConfigError(f"PolygonObstacle.vertices self-intersect: {self.vertices!r}")
        object.__setattr__(self, "vertices", tuple((float(px), float(py)) for px, py in v))

    @cached_property
    def _bounding_circle(self) -> tuple[float, float, float]:
        v = np.asarray(self.vertices)
        lo, hi = v.min(axis=0), v.max(axis=0)
        cx, cy = 0.5 * (lo + hi)
        r = float(np.max(np.hypot(v[:, 0] - cx, v[:, 1] - cy)))
        return float(cx), float(cy), r

    @property
    def cx(self) -> float:
        """Broad-phase centre x (m): the middle of the axis-aligned bounding box."""
        return self._bounding_circle[0]

    @property
    def cy(self) -> float:
        """Broad-phase centre y (m): the middle of the axis-aligned bounding box."""
        return self._bounding_circle[1]

    @property
    def center(self) -> tuple[float, float]:
        """Broad-phase centre ``(cx, cy)`` (m)."""
        return self._bounding_circle[:2]

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of a circle about :attr:`center` containing every vertex."""
        return self._bounding_circle[2]

    def polygon(self) -> np.ndarray:
        """The N×2 counter-clockwise vertices (m, world frame)."""
        return np.array(self.vertices)

    def to_shapely(self) -> shapely.Polygon:
        """The polygon as a shapely polygon (world frame)."""
        return shapely.Polygon(self.vertices)


Obstacle: TypeAlias = CircleObstacle | BoxObstacle | PolygonObstacle
