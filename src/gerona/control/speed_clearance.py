"""Narrow-passage speed limit: the robot's speed capped by its footprint's clearance to the sensed obstacles.

The obstacle term of the thesis's speed law (eq. 3.7, weighted by max(0, cos α) as in eq. 5.2) looks at the
nearest obstacle point seen from the robot's centre: a post abeam of the robot (α ≈ ±π/2) does not slow it,
and its distance from the centre says little about the few centimetres left between the post and the
footprint's side. Between two posts the tracking error must stay well below that gap, and the tracking error
of every controller grows with the speed. This limit therefore measures the clearance of the footprint box
itself, stretched by ``lookahead_m`` in the direction of travel (so the robot has slowed when it enters a
gap), to the sensed obstacle points (robot frame), and caps the speed of the footprint's fastest point —
max(|v|, |ω|·ρ), ρ the distance of the farthest footprint corner from the reference point — at

``v_cap(c) = v_slow + (v_n − v_slow) · min(1, c / c_full)``

with ``v_n`` the speed asked for (defaults c_full = 0.25 m, v_slow = 0.12 m/s; measured on the depot,
the RMP 440 with HBZ passed a box its plan cleared by a few centimetres with these, and touched it with
c_full = 0.15 m, v_slow = 0.1 m/s). The command is scaled as a whole (its curvature kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gerona.errors import ConfigError


@dataclass(frozen=True, slots=True)
class NarrowSpeedParams:
    """Settings of the narrow-passage speed limit (module docstring).

    - ``clearance_full_m`` (c_full, m): the footprint clearance at and above which the limit is off.
    - ``slow_speed_mps`` (v_slow, m/s): the speed of the footprint's fastest point at zero clearance.
    - ``lookahead_m`` (m): how far the footprint box is stretched in the direction of travel.
    - ``enabled``: False switches the limit off.
    """

    clearance_full_m: float = 0.25
    slow_speed_mps: float = 0.12
    lookahead_m: float = 0.3
    enabled: bool = True

    def __post_init__(self) -> None:
        for name in ("clearance_full_m", "slow_speed_mps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ConfigError(f"narrow speed limit: {name} must be a positive number, got {v!r}")
        v = self.lookahead_m
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
            raise ConfigError(f"narrow speed limit: lookahead_m must be a number >= 0, got {v!r}")


def box_clearance(points_xy: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> float:
    """Distance (m) from the axis-aligned box [x0, x1] × [y0, y1] to the nearest of ``points_xy`` (N×2, the
    box's frame); 0 for a point inside, inf without points."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if not len(pts):
        return math.inf
    dx = np.maximum(np.maximum(x0 - pts[:, 0], pts[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - pts[:, 1], pts[:, 1] - y1), 0.0)
    return float(np.sqrt(np.min(dx * dx + dy * dy)))


def narrow_speed_cap(
    p: NarrowSpeedParams,
    points_xy: np.ndarray,
    vertices: np.ndarray,
    *,
    reverse: bool,
    desired_mps: float,
) -> tuple[float, float]:
    """The speed cap (m/s) of the footprint's fastest point and the clearance (m) it came from, for the
    sensed ``points_xy`` (robot frame) and the footprint ``vertices`` (body frame); ``reverse``: the box is
    stretched backwards. The cap is ``desired_mps`` or more when the clearance is at least ``c_full``."""
    v = np.asarray(vertices, dtype=float)
    x0, x1 = float(v[:, 0].min()), float(v[:, 0].max())
    y0, y1 = float(v[:, 1].min()), float(v[:, 1].max())
    if reverse:
        x0 -= p.lookahead_m
    else:
        x1 += p.lookahead_m
    c = box_clearance(points_xy, x0, x1, y0, y1)
    v_n = max(float(desired_mps), p.slow_speed_mps)
    return p.slow_speed_mps + (v_n - p.slow_speed_mps) * min(1.0, c / p.clearance_full_m), c


def fastest_point_speed(v_mps: float, omega_rps: float, rho_m: float) -> float:
    """The speed (m/s) of a footprint point at ``rho_m`` from the reference point: max(|v|, |ω|·ρ)."""
    return max(abs(v_mps), abs(omega_rps) * rho_m)


__all__ = ["NarrowSpeedParams", "box_clearance", "fastest_point_speed", "narrow_speed_cap"]
