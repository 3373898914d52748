"""The compiled steps of a smoothing round (`gerona.planning.smoother_kernels`) against the numpy round they
replace: the same targets, weights, strengths, floor test and movement, bit for bit, on rotated grids with
points in the open, near walls, inside obstacles and off the grid."""

from __future__ import annotations

import math

import numpy as np

from gerona.geometry import Pose2D
from gerona.planning.grid import OccupancyGrid
from gerona.planning.inflation import InflationLayer, InflationParams, inflation_layer
from gerona.planning.smoother import centred
from gerona.planning.smoother_kernels import round_check, round_targets


def _numpy_targets(
    p: np.ndarray, layer: InflationLayer, fixed: np.ndarray, floor: np.ndarray, tol: float, centre: float,
    low: float, reach: np.ndarray, strength: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The targets and weights of one round as the smoother computed them with numpy."""
    d = layer.clearance_at(p)
    back = (d < floor + tol) & ~fixed
    pull = ~back & ~fixed & (reach > 0) & (d < centre - tol)
    t = p.copy()
    beta = np.zeros(len(p))
    if back.any():
        g = layer.clearance_gradient(p[back])
        t[back] = p[back] + (floor[back] + 2.0 * tol - d[back])[:, None] * g
        beta[back] = strength[back]
    if pull.any():
        aim = centred(p, layer, low, centre, only=pull)
        pull &= np.hypot(*(aim - p).T) > tol
        t[pull] = aim[pull]
        beta[pull] = 6.0 * reach[pull]
    return t, beta


def _layer(seed: int) -> InflationLayer:
    rng = np.random.default_rng(seed)
    occ = rng.random((100, 140)) < 0.03
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[30:70, 60:64] = True
    grid = OccupancyGrid.from_array(occ, 0.05, Pose2D(-2.0, 1.0, 0.4 * seed))
    return inflation_layer(grid, InflationParams(inscribed_radius_m=0.2))


def test_round_targets_and_check_equal_the_numpy_round() -> None:
    rng = np.random.default_rng(11)
    for seed in range(4):
        layer = _layer(seed)
        o = layer.grid.origin
        args = (layer.dist_m, layer.obstacles, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw), layer.resolution)
        for _ in range(25):
            n = int(rng.integers(5, 160))
            start = np.array([o.x, o.y]) + rng.uniform(-0.5, 6.5, 2)  # some runs leave the grid
            p = start + np.cumsum(rng.normal(0.0, 0.08, (n, 2)), axis=0)
            fixed = rng.random(n) < 0.1
            floor = rng.uniform(0.0, 0.4, n)
            reach = np.where(rng.random(n) < 0.2, 0.0, rng.uniform(0.1, 4.0, n))
            strength = rng.uniform(1.0, 50.0, n)
            tol, centre, low = 0.01, float(rng.uniform(0.2, 1.0)), float(rng.uniform(0.05, 0.5))
            want_t, want_beta = _numpy_targets(p, layer, fixed, floor, tol, centre, low, reach, strength)
            t, beta = np.full((n, 2), np.nan), np.full(n, np.nan)
            round_targets(*args, p, fixed, floor, tol, centre, low, reach, strength, t, beta)
            np.testing.assert_array_equal(t, want_t)
            np.testing.assert_array_equal(beta, want_beta)

            new = p + rng.normal(0.0, 0.05, (n, 2))
            big = 1e6
            want_bad = (layer.clearance_at(new) < floor) & ~fixed
            want_strength = strength.copy()
            want_strength[want_bad] = np.minimum(want_strength[want_bad] * 4.0, big)
            bad, moved = round_check(*args, new, p, fixed, floor, strength, big)
            assert bad == bool(want_bad.any())
            assert moved == float(np.abs(new - p).max())
            np.testing.assert_array_equal(strength, want_strength)
