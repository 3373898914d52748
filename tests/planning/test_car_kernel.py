"""The compiled heading smoothing of a car's plan (`gerona.planning.car_smoothing._smoothed`) against the
numpy formulation it replaces: the same points (to 1e-12: numpy's vectorised sine and cosine may round
differently on some CPUs), with and without the places where the window narrows or the plan is held."""

from __future__ import annotations

import numpy as np

from gerona.planning.car_smoothing import _smoothed, heading_samples


def _numpy_box_passes(v: np.ndarray, u: np.ndarray, half: np.ndarray, passes: int) -> np.ndarray:
    a, b = u - half, u + half
    wide = b - a > 1e-9
    du = np.diff(u)
    for _ in range(passes):
        integral = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * du)))
        mean = v.copy()
        mean[wide] = (np.interp(b[wide], u, integral) - np.interp(a[wide], u, integral)) / (b - a)[wide]
        v = mean
    return v


def _numpy_smoothed(samples: tuple, window_m: float, passes: int, hold_at, narrow_at) -> np.ndarray:  # type: ignore[no-untyped-def, type-arg]
    u, theta, ends = samples
    total = float(u[-1])
    half = np.minimum(0.5 * window_m, np.minimum(u, total - u))
    if narrow_at is not None and len(narrow_at):
        at = np.asarray(narrow_at) * total
        count = (np.abs(at[:, None] - at[None, :]) <= 0.25 * window_m).sum(axis=1)
        cap = (0.5**count)[None, :] * 0.5 * window_m + 0.5 * np.abs(u[:, None] - at[None, :])
        half = np.minimum(half, cap.min(axis=1))
    if hold_at is not None and len(hold_at):
        near = np.min(np.abs(u[:, None] - np.asarray(hold_at)[None, :] * total), axis=1)
        half = np.minimum(half, 0.5 * near)
    theta = _numpy_box_passes(theta, u, half, passes)
    mid = 0.5 * (theta[1:] + theta[:-1])
    step = np.diff(u)
    moves = np.column_stack((step * np.cos(mid), step * np.sin(mid)))
    p = np.vstack((ends[:1], ends[0] + np.cumsum(moves, axis=0)))
    t = u / total
    p += (t * t * t * (10.0 - 15.0 * t + 6.0 * t * t))[:, None] * (ends[1] - p[-1])
    return p[::4]


def test_compiled_heading_smoothing_equals_the_numpy_formulation() -> None:
    rng = np.random.default_rng(8)
    for _ in range(80):
        n = int(rng.integers(3, 40))
        xy = np.cumsum(rng.normal(0.0, 0.4, (n, 2)), axis=0)
        xy[1:] += 1e-3 * np.arange(1, n)[:, None]  # no two points alike
        samples = heading_samples(xy, float(rng.uniform(0.05, 0.2)))
        window = float(rng.uniform(0.05, 4.0))
        hold = rng.uniform(0.0, 1.0, int(rng.integers(0, 4)))
        narrow = np.repeat(rng.uniform(0.0, 1.0, int(rng.integers(0, 3))), int(rng.integers(1, 3)))
        for h, nw in ((None, None), (hold, None), (None, narrow), (hold, narrow)):
            passes = int(rng.integers(1, 4))
            got, want = (
                _smoothed(samples, window, passes, h, nw),
                _numpy_smoothed(samples, window, passes, h, nw),
            )
            assert got.shape == want.shape
            np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
