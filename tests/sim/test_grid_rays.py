"""The compiled grid queries (lidar rays; the footprint's collision and clearance) give the results of the
plain numpy sampling they replace."""

import math

import numpy as np

from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid
from gerona.sim.grid_world import GridLayer


def _cells(layer: GridLayer, xs: np.ndarray, ys: np.ndarray):  # type: ignore[no-untyped-def]
    """Map cells (ix, iy) of world points and whether they lie on the map (the former numpy version)."""
    o = layer.grid.origin
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    dx, dy = xs - o.x, ys - o.y
    ix = np.floor((c * dx + s * dy) / layer.res).astype(np.int64)
    iy = np.floor((-s * dx + c * dy) / layer.res).astype(np.int64)
    h, w = layer.occ.shape
    return ix, iy, (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)


def numpy_ranges(layer: GridLayer, x: float, y: float, yaw: float, angles: np.ndarray, r_max: float):  # type: ignore[no-untyped-def]
    """Every sample of every ray at once, the first occupied one per ray (the former implementation)."""
    step = 0.5 * layer.res
    r = np.arange(step, r_max + step, step)
    a = angles + yaw
    xs = x + np.cos(a)[:, None] * r[None, :]
    ys = y + np.sin(a)[:, None] * r[None, :]
    ix, iy, inside = _cells(layer, xs, ys)
    hit = np.zeros(xs.shape, dtype=bool)
    hit[inside] = layer.occ[iy[inside], ix[inside]]
    first = np.argmax(hit, axis=1)
    has = hit[np.arange(len(angles)), first]
    out = np.full(angles.shape, np.inf)
    out[has] = r[first[has]] - 0.5 * step
    return out


def test_the_compiled_rays_match_the_numpy_sampling_on_a_rotated_random_map() -> None:
    rng = np.random.default_rng(3)
    cells = rng.random((60, 80)) < 0.04
    grid = OccupancyGrid.from_array(cells, 0.05, origin=Pose2D(-1.0, 0.5, 0.3))
    layer = GridLayer(grid)
    angles = np.deg2rad(np.arange(-135.0, 135.5, 1.0))
    hits = 0
    for _ in range(40):
        x, y, yaw = rng.uniform(-2, 4), rng.uniform(-1, 4), rng.uniform(-math.pi, math.pi)
        got = layer.ray_ranges(x, y, yaw, angles, 6.0)
        want = numpy_ranges(layer, x, y, yaw, angles, 6.0)
        np.testing.assert_array_equal(got, want)
        hits += int(np.isfinite(got).sum())
    assert hits > 1000  # the rays met cells: the comparison is not one of empty scans


def test_the_compiled_footprint_queries_match_the_numpy_sampling() -> None:
    from gerona.robots import get_preset

    rng = np.random.default_rng(4)
    cells = rng.random((60, 80)) < 0.02
    grid = OccupancyGrid.from_array(cells, 0.05, origin=Pose2D(-1.0, 0.5, 0.3))
    layer = GridLayer(grid)
    fp = get_preset("summit_xl").footprint
    pts = layer._footprint_samples(fp)
    hits = free = 0
    for _ in range(300):
        x, y, yaw = rng.uniform(-1.5, 4), rng.uniform(0, 4.5), rng.uniform(-math.pi, math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        ix, iy, inside = _cells(layer, x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1])
        hit = bool(np.any(layer.occ[iy[inside], ix[inside]]))
        assert layer.collides(fp, x, y, yaw) == (hit and layer.distance_at(x, y) <= fp.radius + layer.res)
        want = math.inf
        if np.any(inside) and layer.distance_at(x, y) - fp.radius <= 50.0:  # (the centre off the map: inf)
            d = float(np.min(layer.dist[iy[inside], ix[inside]]))
            want = 0.0 if d == 0.0 else max(0.0, d - 0.5 * layer.res)
        assert layer.clearance(fp, x, y, yaw, horizon_m=50.0) == want
        hits += hit
        free += not hit
    assert hits > 20 and free > 20  # both outcomes met
