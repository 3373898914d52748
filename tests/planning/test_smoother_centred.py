"""The smoother's cross-section targets (`gerona.planning.smoother.centred`, compiled in
`gerona.planning.line_checks.cross_section_picks`) against the array formulation they replace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.geometry import Pose2D
from gerona.planning.grid import OccupancyGrid
from gerona.planning.inflation import InflationParams, inflation_layer
from gerona.planning.smoother import centred


def _reference(p: np.ndarray, layer, low_m: float, high_m: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Every sample of every cross-section, then the free run round the point, its best and nearest."""
    tang = np.gradient(p, axis=0)
    tang /= np.maximum(np.hypot(tang[:, 0], tang[:, 1]), 1e-12)[:, None]
    normal = np.column_stack((-tang[:, 1], tang[:, 0]))
    h = 0.5 * layer.resolution
    m = max(1, math.ceil(high_m / h))
    offs = np.arange(-m, m + 1) * h
    pts = p[:, None, :] + offs[None, :, None] * normal[:, None, :]
    d = layer.clearance_at(pts.reshape(-1, 2)).reshape(len(p), -1)
    open_ = d > h
    right = np.cumprod(open_[:, m::-1], axis=1)[:, ::-1].astype(bool)
    left = np.cumprod(open_[:, m:], axis=1).astype(bool)
    free = np.concatenate((right[:, :-1], left), axis=1)
    best = np.where(free, d, -np.inf)
    narrow = best.max(axis=1) < high_m
    ok = free & (d >= low_m)
    pick = np.where(~narrow & ok.any(axis=1), np.argmin(np.where(ok, np.abs(offs)[None, :], np.inf), axis=1),
                    np.argmax(best, axis=1))  # fmt: skip
    pick = np.where(free[:, m], pick, m)
    return p + offs[pick][:, None] * normal


def test_centred_equals_the_array_formulation() -> None:
    rng = np.random.default_rng(3)
    occ = rng.random((120, 160)) < 0.04
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[40:80, 70:74] = True
    grid = OccupancyGrid.from_array(occ, 0.05, Pose2D(-1.0, 2.0, 0.3))
    layer = inflation_layer(grid, InflationParams(inscribed_radius_m=0.2))
    for _ in range(60):
        start = np.array([-1.0, 2.0]) + rng.uniform(0.5, 5.5, 2)
        p = start + np.cumsum(rng.normal(0.0, 0.08, (150, 2)), axis=0)
        low, high = float(rng.uniform(0.05, 0.5)), float(rng.uniform(0.2, 1.0))
        np.testing.assert_array_equal(centred(p, layer, low, high), _reference(p, layer, low, high))
        only = rng.random(len(p)) < 0.3
        got = centred(p, layer, low, high, only=only)
        np.testing.assert_array_equal(got[only], _reference(p, layer, low, high)[only])
        np.testing.assert_array_equal(got[~only], p[~only])


def test_a_fit_that_keeps_losing_clearance_stops_early(monkeypatch: pytest.MonkeyPatch) -> None:
    """A floor no point can keep (every point below it, every round): the rounds stop after
    `STUCK_ROUNDS` instead of running the fit's 60 (a car's refused fit took 54 ms on the warehouse)."""
    from gerona.planning import smoother
    from gerona.planning.smoother import STUCK_ROUNDS, SmootherParams, SmoothingTask, _rounds

    occ = np.zeros((80, 80), dtype=bool)
    occ[38:42, 20:60] = True
    layer = inflation_layer(OccupancyGrid.from_array(occ, 0.05), InflationParams(inscribed_radius_m=0.1))
    q = np.column_stack((np.linspace(0.5, 3.5, 61), np.full(61, 1.5)))
    fixed = np.zeros(len(q), dtype=bool)
    fixed[0] = fixed[-1] = True
    rounds = []
    real = smoother._stiffen
    monkeypatch.setattr(smoother, "_stiffen", lambda *a: rounds.append(1) or real(*a))  # once per round
    task = SmoothingTask(layer, 0.3, kappa_max=2.0)
    _rounds(q, fixed, np.full(len(q), 5.0), task, SmootherParams(0.05, 0.5, 4.0, 60), 1e3)
    assert len(rounds) == STUCK_ROUNDS < 60
