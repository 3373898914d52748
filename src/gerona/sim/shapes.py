"""Exact planar geometry of polygons for the world's collision and clearance queries (package-internal).

Polygons are given by their closed edge lists ``(ax, ay, ex, ey, 1/|e|²)`` (:func:`_edges`); the helpers
test containment (even-odd rule), point–polygon and polygon–polygon distances (0.0 on overlap) and move
edges into a body frame, in pure python (faster than shapely for a few edges). Used by
:class:`gerona.sim.world.World` and :mod:`gerona.sim.movers`. Metres, radians, world frame unless noted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gerona.robots.footprint import Footprint

#: Distance (m) below which two shapes count as touching, i.e. colliding. It only absorbs the
#: floating-point rounding of the pose transform, so that "exactly touching" is a collision.
CONTACT_TOL_M = 1e-9

_Edge = tuple[float, float, float, float, float]  # ax, ay, ex, ey, 1/|e|²


def _edges(pts: Sequence[tuple[float, float]]) -> tuple[_Edge, ...]:
    """The closed polygon's edges ``(ax, ay, ex, ey, 1/|e|²)``: start, edge vector, inverse squared length."""
    out = []
    n = len(pts)
    for i in range(n):
        ax, ay = pts[i]
        bx, by = pts[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        l2 = ex * ex + ey * ey
        out.append((ax, ay, ex, ey, 1.0 / l2 if l2 > 0.0 else 0.0))
    return tuple(out)


def _point_polygon(px: float, py: float, edges: Sequence[_Edge]) -> tuple[bool, float]:
    """Is ``(px, py)`` inside the polygon (even-odd rule), and its squared distance (m²) to the boundary."""
    inside = False
    best = math.inf
    for ax, ay, ex, ey, inv_l2 in edges:
        wx, wy = px - ax, py - ay
        if (ay > py) != (ay + ey > py) and wx < (py - ay) * ex / ey:
            inside = not inside
        t = (wx * ex + wy * ey) * inv_l2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        qx, qy = wx - t * ex, wy - t * ey
        d2 = qx * qx + qy * qy
        if d2 < best:
            best = d2
    return inside, best


def _inside(px: float, py: float, edges: Sequence[_Edge]) -> bool:
    """Is ``(px, py)`` inside the polygon (even-odd rule; a point on the boundary may go either way)."""
    inside = False
    for ax, ay, ex, ey, _ in edges:
        if (ay > py) != (ay + ey > py) and px - ax < (py - ay) * ex / ey:
            inside = not inside
    return inside


def _polygon_distance(a: Sequence[_Edge], b: Sequence[_Edge], stop_m: float) -> float:
    """Distance (m) between two simple polygons (convex or not) given by their edges, 0.0 if they overlap.

    Once the distance is known to be <= ``stop_m`` the search stops and returns that upper bound
    (``stop_m < 0`` asks for the exact value).

    Two polygons overlap iff two edges cross, or (no edge crossing) one contains a vertex of the other,
    or their boundaries touch (distance 0). Disjoint polygons are nearest at a vertex of one and an
    edge of the other.
    """
    for ax, ay, ex, ey, _ in a:
        for bx, by, fx, fy, _ in b:
            k = ex * fy - ey * fx
            if k == 0.0:
                continue  # parallel: touching shows up in the vertex distances below
            wx, wy = ax - bx, ay - by
            d1 = fx * wy - fy * wx  # a's start vs b's line; a's end gives d1 - k
            if d1 * (d1 - k) < 0.0:
                d3 = ex * wy - ey * wx  # b's start vs a's line (sign flipped); b's end gives d3 - k
                if d3 * (d3 - k) < 0.0:
                    return 0.0
    if _inside(a[0][0], a[0][1], b) or _inside(b[0][0], b[0][1], a):
        return 0.0
    stop2 = stop_m * stop_m if stop_m >= 0.0 else -1.0
    best = math.inf
    for p, q in ((a, b), (b, a)):
        for vx, vy, _, _, _ in q:
            for ax, ay, ex, ey, inv_l2 in p:
                wx, wy = vx - ax, vy - ay
                t = (wx * ex + wy * ey) * inv_l2
                if t < 0.0:
                    t = 0.0
                elif t > 1.0:
                    t = 1.0
                qx, qy = wx - t * ex, wy - t * ey
                d2 = qx * qx + qy * qy
                if d2 < best:
                    best = d2
        if best <= stop2:
            break
    return math.sqrt(best)


def _to_body(edges: Sequence[_Edge], x: float, y: float, c: float, s: float) -> list[_Edge]:
    """World-frame edges seen from the body frame of pose ``(x, y)`` with ``c, s = cos, sin(yaw)``."""
    out = []
    for ax, ay, ex, ey, inv_l2 in edges:
        dx, dy = ax - x, ay - y
        out.append((c * dx + s * dy, -s * dx + c * dy, c * ex + s * ey, -s * ex + c * ey, inv_l2))
    return out


@dataclass(frozen=True, slots=True)
class _FootprintData:
    """What the queries need of a footprint, computed once per footprint object."""

    footprint: Footprint  # kept so that the id() key cannot be reused while cached
    radius: float  # circumscribed radius about the reference point (m)
    edges: tuple[_Edge, ...]  # body frame
    vertices: tuple[tuple[float, float], ...]  # body frame


def _footprint_data(footprint: Footprint) -> _FootprintData:
    v = tuple((float(px), float(py)) for px, py in np.asarray(footprint.vertices, dtype=float))
    return _FootprintData(footprint, footprint.radius, _edges(v), v)
