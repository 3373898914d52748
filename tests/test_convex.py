"""The compiled convex-polygon helpers against the interpreted algorithms they replace."""

from __future__ import annotations

import numpy as np
import pytest

from gerona.convex import (
    any_point_inside,
    clip_ahead,
    convex_hull,
    hulls_of_consecutive,
    points_in_convex_polygon,
)


def _hull_reference(points: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain over sorted unique points rounded to 12 decimals (interpreted)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=float), 12))))
    if len(pts) <= 2:
        return np.asarray(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, ...], a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, ...]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, ...]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1], dtype=float)


def _inside_reference(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    e = np.roll(poly, -1, axis=0) - poly
    c = e[:, 0] * (pts[:, 1:2] - poly[:, 1]) - e[:, 1] * (pts[:, 0:1] - poly[:, 0])
    return np.all(c > 0.0, axis=1) | np.all(c < 0.0, axis=1)


@pytest.mark.parametrize("n", [1, 2, 3, 8, 40])
def test_hull_matches_the_monotone_chain_on_random_and_degenerate_sets(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(50):
        pts = rng.normal(size=(n, 2))
        if n > 3:  # duplicates, collinear points and integer grids
            pts[1] = pts[0]
            pts[2] = 0.5 * (pts[3] + pts[4])
        grid = np.round(rng.uniform(0, 3, size=(n, 2)))
        for p in (pts, grid):
            assert np.array_equal(convex_hull(p), _hull_reference(p))


def test_hull_is_counter_clockwise_and_holds_every_point() -> None:
    pts = np.random.default_rng(1).uniform(-1, 1, size=(200, 2))
    h = convex_hull(pts)
    e = np.roll(h, -1, axis=0) - h
    c = e[:, 0] * (pts[:, 1:2] - h[:, 1]) - e[:, 1] * (pts[:, 0:1] - h[:, 0])
    assert np.all(c >= -1e-12)
    area = 0.5 * np.sum(h[:, 0] * np.roll(h[:, 1], -1) - np.roll(h[:, 0], -1) * h[:, 1])
    assert area > 0


def test_clip_keeps_the_half_ahead_and_drops_zero_edges() -> None:
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    c = clip_ahead(square, (1.0, 0.0))
    assert np.allclose(sorted(map(tuple, c)), sorted([(0.0, -1.0), (1.0, -1.0), (1.0, 1.0), (0.0, 1.0)]))
    touching = clip_ahead(square + np.array([1.0, 0.0]), (1.0, 0.0))  # an edge on the line
    assert len(touching) == 4
    assert len(clip_ahead(square - np.array([5.0, 0.0]), (1.0, 0.0))) == 0


def test_points_inside_either_orientation_and_any() -> None:
    rng = np.random.default_rng(2)
    poly = convex_hull(rng.normal(size=(9, 2)))
    pts = rng.normal(size=(500, 2))
    expect = _inside_reference(pts, poly)
    assert points_in_convex_polygon(pts, poly).tolist() == expect.tolist()
    assert points_in_convex_polygon(pts, poly[::-1]).tolist() == expect.tolist()
    assert any_point_inside(pts, [poly[:2], poly]) == bool(expect.any())
    assert not any_point_inside(pts[~expect], [poly])
    assert not any_point_inside(np.zeros((0, 2)), [poly])


def test_hulls_of_consecutive_poses_match_hull_then_clip_of_each_pair() -> None:
    rng = np.random.default_rng(3)
    box = np.array([[0.4, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.4, -0.3]])
    for _ in range(30):
        th = np.cumsum(rng.normal(0, 0.2, size=6))
        px, py = np.cumsum(rng.normal(0.2, 0.1, size=6)), np.cumsum(rng.normal(0, 0.1, size=6))
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        xs = px[:, None] + c * box[:, 0] - s * box[:, 1]
        ys = py[:, None] + s * box[:, 0] + c * box[:, 1]
        u = (float(np.cos(th[0])), float(np.sin(th[0])))
        expect = []
        for k in range(5):
            pair = np.column_stack((xs[k : k + 2].ravel(), ys[k : k + 2].ravel()))
            piece = clip_ahead(convex_hull(pair), u)
            if len(piece) >= 3:
                expect.append(piece)
        got = hulls_of_consecutive(xs, ys, u)
        assert len(got) == len(expect)
        assert all(np.array_equal(a, b) for a, b in zip(got, expect, strict=True))
