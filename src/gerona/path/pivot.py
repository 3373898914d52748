"""The heading a robot with an off-centre pivot holds along a path: the preview curvature.

A skid-steered robot whose ICR lies x = x_ICR ahead of its reference point q (thesis eq. 4.3) moves q
sideways at −x·ω (eq. 4.8); its pivot P = q + R(θ)(x, 0) moves like a unicycle. For q to run exactly
along a path with tangent θ_t(s) and curvature κ(s), P must move along the body axis, which gives for the
body's offset θ_e = θ − θ_t (body frame of P′ = dP/ds: (cos θ_e, −sin θ_e + x θ′) with θ′ = κ + θ_e′)

    sin θ_e = x (κ + dθ_e/ds).

On a circle this is the steady state sin θ_e = x κ (HBZ's side-slip feed-forward, equations §3.3 REC). Where
κ changes, the local form lags: the body turns only when the curvature has changed, and the turn itself
moves q outwards by ≈ x·Δθ_e (0.3 m within a second for the RMP 440's x = 0.6 m, eq. 4.62, on an S-bend).
The equation, θ_e′ = sin θ_e / x − κ, is unstable in the direction of travel for x > 0 and stable against
it: its bounded solution is found by integrating from the path's end backwards (from its start forwards for
x < 0), dθ_e/dσ = (x κ − sin θ_e)/|x| with σ the arc length in that direction, from the steady state at
that end. Linearised (sin θ_e ≈ θ_e) the solution is θ_e = x·K with

    K(s) = (1/|x|) ∫ exp(−|σ − s|/|x|) κ(σ) dσ   over σ ≥ s for x > 0 (over σ ≤ s for x < 0),

the curvature ahead averaged over the pivot's lever (behind it for a pivot behind the reference point):
the body anticipates a curve by about |x|. The linearised form turns the body early where x κ is not
small: on the reference path of a pivot plan's arcs of radius 2 x (x κ ≈ 0.45) the pivot it implies lay
up to 1.2 cm off the plan's pivot path, 4.7 cm on arcs of radius 1.25 x (0.5 and 1.7 cm with the full
equation). So the full equation is integrated (the midpoint rule, steps of at most |x|/4, κ linear
between samples) and K = sin θ_e / x is returned, the curvature whose steady offset asin(x·K) is θ_e.
Its rate along s is K′ = (K − κ) cos θ_e / x (from θ_e′ = K − κ), with no derivative of the sampled
curvature (which carries a planner's sample noise); |x·K| is held within `HELD_SIN_MAX`.
:func:`preview_curvature` is K per sample, :func:`held_offset` the offset asin(x·K) the robot holds,
:func:`held_heading` the body heading on a segment (the tangent plus that offset: the heading a planner
checks the footprint at and HBZ's side-slip feed-forward holds), and :func:`pivot_segment` the path
P(s) = q(s) + R(θ(s))(x, 0) the pivot runs along at that heading — the path a unicycle law that steers
the pivot (pure pursuit on a skid-steered robot) must follow for the body to hold the heading the plan
was checked at. On a reversed segment the body is turned by π: the lever is −x in the frame of travel.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gerona.path.core import Path

#: Clamp on |x·K| in asin(x·K) (HBZ's side-slip feed-forward clamps at 0.9).
HELD_SIN_MAX = 0.9


def preview_curvature(s: np.ndarray, kappa: np.ndarray, x_m: float) -> np.ndarray:
    """K(s) per sample (module docstring) for a pivot ``x_m`` ahead of the reference point; κ where
    ``x_m`` is 0. Beyond the path's end (start, for x < 0) the curvature counts as the end sample's."""
    k = np.asarray(kappa, dtype=float)
    if x_m == 0.0 or len(k) < 2:
        return k.copy()
    lam = abs(x_m)
    lim = math.asin(HELD_SIN_MAX)
    ks = k.tolist()
    ss = np.asarray(s, dtype=float).tolist()
    n = len(ks)
    order = range(n - 1, -1, -1) if x_m > 0.0 else range(n)  # against the unstable direction
    idx = list(order)
    th = max(-lim, min(lim, math.asin(max(-HELD_SIN_MAX, min(HELD_SIN_MAX, x_m * ks[idx[0]])))))
    out = [0.0] * n
    out[idx[0]] = math.sin(th) / x_m
    for a, b in itertools.pairwise(idx):
        length = abs(ss[b] - ss[a])
        m = max(1, math.ceil(length / (0.25 * lam)))
        h = length / m
        ka, dk = ks[a], (ks[b] - ks[a]) / m
        for j in range(m):  # the midpoint rule on dθ/dσ = (x κ − sin θ)/|x|, κ linear over the step
            f1 = (x_m * (ka + j * dk) - math.sin(th)) / lam
            th = th + h * (x_m * (ka + (j + 0.5) * dk) - math.sin(th + 0.5 * h * f1)) / lam
            th = -lim if th < -lim else (lim if th > lim else th)
        out[b] = math.sin(th) / x_m
    return np.asarray(out)


def held_offset(k_preview: np.ndarray, x_m: float, sin_max: float = HELD_SIN_MAX) -> np.ndarray:
    """The body's heading off the tangent (rad), asin(x·K) with |x·K| clamped at ``sin_max``."""
    return np.arcsin(np.clip(x_m * np.asarray(k_preview, dtype=float), -sin_max, sin_max))


def preview_rate(kappa: np.ndarray, k_preview: np.ndarray, x_m: float) -> np.ndarray:
    """K′ = (K − κ) cos θ_e / x per sample (1/m², θ_e = asin(x·K)); zeros where ``x_m`` is 0."""
    if x_m == 0.0:
        return np.zeros(len(kappa))
    kp = np.asarray(k_preview, dtype=float)
    cos_e = np.sqrt(np.clip(1.0 - (x_m * kp) ** 2, 0.0, 1.0))
    return (kp - np.asarray(kappa, dtype=float)) * cos_e / x_m


def held_heading(segment: Path, pivot_x_m: float, sin_max: float = HELD_SIN_MAX) -> np.ndarray:
    """Per sample of ``segment``: the heading of travel (rad) the body holds, θ_t + asin(x·K) with x the
    pivot's lever in the frame of travel (``pivot_x_m``, or −``pivot_x_m`` on a reversed segment)."""
    x = pivot_x_m if segment.forward else -pivot_x_m
    if x == 0.0:
        return np.asarray(segment.theta, dtype=float).copy()
    return segment.theta + held_offset(preview_curvature(segment.s, segment.kappa, x), x, sin_max)


def pivot_segment(segment: Path, pivot_x_m: float) -> Path:
    """The path of the pivot, P(s) = q(s) + R(θ(s))(x, 0) with θ = :func:`held_heading` and x the lever in
    the frame of travel, for a robot whose reference point runs along ``segment`` (module docstring);
    ``segment`` itself where the pivot is the reference point. Same direction and frame."""
    from gerona.path.core import Path

    x = pivot_x_m if segment.forward else -pivot_x_m
    if x == 0.0:
        return segment
    th = held_heading(segment, pivot_x_m)
    xy = segment.xy + x * np.column_stack((np.cos(th), np.sin(th)))
    return Path(xy, forward=segment.forward, frame=segment.frame)


__all__ = [
    "HELD_SIN_MAX",
    "held_heading",
    "held_offset",
    "pivot_segment",
    "preview_curvature",
    "preview_rate",
]
