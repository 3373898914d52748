"""The preview curvature of a robot with an off-centre pivot (`gerona.path.pivot`): the heading offset it
holds solves sin θ_e = x(κ + θ_e′) where the curvature changes, not only on a circle; where x κ is small
it is the exponential average of the curvature ahead (the linearised equation)."""

import math

import numpy as np
import pytest

from gerona.path.pivot import held_offset, preview_curvature, preview_rate


def step(n: int = 801, ds: float = 0.01, at_m: float = 4.0, k: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    s = np.arange(n) * ds
    return s, np.where(s >= at_m, k, 0.0)


def test_on_a_circle_it_is_the_curvature() -> None:
    s = np.linspace(0.0, 5.0, 101)
    k = np.full(101, 0.4)
    for x in (0.6, -0.6, 0.0):
        assert preview_curvature(s, k, x) == pytest.approx(k)
    assert preview_rate(k, k, 0.6) == pytest.approx(np.zeros(101))
    assert held_offset(k, 0.6) == pytest.approx(np.full(101, math.asin(0.24)))


def test_a_pivot_ahead_anticipates_a_curvature_step_by_its_lever() -> None:
    """K(s) = κ₁ exp(−(s_step − s)/x) before the step, κ₁ after it (the exponential average ahead)."""
    s, k = step()
    x = 0.6
    kp = preview_curvature(s, k, x)
    before = s < 3.99
    assert kp[before] == pytest.approx(0.1 * np.exp(-(4.0 - s[before]) / x), abs=1e-3)
    assert kp[s >= 4.0] == pytest.approx(0.1)
    # the local form sin θ_e = x κ turns the body only at the step; the preview starts ≈ x before it
    assert kp[np.searchsorted(s, 4.0 - x)] == pytest.approx(0.1 / math.e, abs=1e-3)


def test_a_pivot_behind_lags_the_step() -> None:
    s, k = step()
    kp = preview_curvature(s, k, -0.6)
    assert kp[s < 4.0] == pytest.approx(0.0)
    after = s >= 4.01
    assert kp[after] == pytest.approx(0.1 * (1.0 - np.exp(-(s[after] - 4.0) / 0.6)), abs=1e-3)


def test_the_offset_solves_the_pivot_equation_on_a_ramp() -> None:
    """θ_e = asin(x K) satisfies sin θ_e = x(κ + θ_e′) along a ramp in κ up to x κ = 0.6 (the linearised
    solution θ_e = x K of the exponential average leaves a residual of 0.018 there)."""
    s = np.linspace(0.0, 10.0, 2001)
    k = np.clip((s - 3.0) * 0.4, 0.0, 1.0)
    x = 0.6
    kp = preview_curvature(s, k, x)
    th = held_offset(kp, x)
    inner = (s > 0.5) & (s < 9.0)
    assert np.sin(th)[inner] == pytest.approx((x * (k + np.gradient(th, s)))[inner], abs=2e-3)
    assert preview_rate(k, kp, x)[inner] == pytest.approx(np.gradient(kp, s)[inner], abs=5e-3)
