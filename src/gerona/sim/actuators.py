"""Actuator dynamics shared by every true vehicle: a first-order lag with a rate limit (and saturation).

All functions are scalar ``math`` for the simulator's hot loop.
"""

from __future__ import annotations

import math

from gerona.sim.components import ActuatorConfig

__all__ = ["ActuatorConfig", "clamp", "lag_factor", "lag_step"]


def lag_factor(dt_s: float, tau_s: float) -> float:
    """Discrete first-order lag factor ``1 - exp(-dt/τ)`` (1 for τ = 0: no lag)."""
    return 1.0 if tau_s <= 0.0 else 1.0 - math.exp(-dt_s / tau_s)


def lag_step(current: float, target: float, k: float, max_delta: float) -> float:
    """One step of a lagged, rate-limited actuator: move ``k`` of the way, at most ``max_delta``."""
    d = (target - current) * k
    if d > max_delta:
        d = max_delta
    elif d < -max_delta:
        d = -max_delta
    return current + d


def clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)
