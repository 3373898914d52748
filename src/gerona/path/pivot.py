"""The heading a robot with an off-centre pivot holds along a path: the preview curvature.

A skid-steered robot whose ICR lies x = x_ICR ahead of its reference point q (thesis eq. 4.3) moves q
sideways at −x·ω (eq. 4.8); its pivot P = q + R(θ)(x, 0) moves like a unicycle. For q to run exactly
along a path with tangent θ_t(s) and curvature κ(s), P must move along the body axis, which gives for the
body's offset θ_e = θ − θ_t (body frame of P′ = dP/ds: (cos θ_e, −sin θ_e + x θ′) with θ′ = κ + θ_e′)

    sin θ_e = x (κ + dθ_e/ds).

On a circle this is the steady state sin θ_e = x κ (HBZ's side-slip feed-forward, equations §3.3 REC). Where
κ changes, the local form lags: the body turns only when the curvature has changed, and the turn itself
moves q outwards by ≈ x·Δθ_e (0.3 m within a second for the RMP 440's x = 0.6 m, eq. 4.62, on an S-bend).
The bounded solution of the linearised equation θ_e′ = θ_e/x − κ is θ_e = x·K with

    K(s) = (1/|x|) ∫ exp(−|σ − s|/|x|) κ(σ) dσ   over σ ≥ s for x > 0 (over σ ≤ s for x < 0),

the curvature ahead averaged over the pivot's lever (behind it for a pivot behind the reference point):
the body anticipates a curve by about |x|. Its rate is K′ = (K − κ)/x, with no derivative of the sampled
curvature (which carries a planner's sample noise). :func:`preview_curvature` is K per sample (exact for κ
linear between samples), :func:`held_offset` the offset asin(x·K) the robot holds, :func:`held_heading` the
body heading on a segment (the tangent plus that offset: the heading a planner checks the footprint at and
HBZ's side-slip feed-forward holds), and :func:`pivot_segment` the path P(s) = q(s) + R(θ(s))(x, 0) the
pivot runs along at that heading — the path a unicycle law that steers the pivot (pure pursuit on a
skid-steered robot) must follow for the body to hold the heading the plan was checked at. On a reversed
segment the body is turned by π: the lever is −x in the frame of travel.
"""

from __future__ import annotations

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
    s = np.asarray(s, dtype=float)
    ds = np.maximum(np.diff(s), 1e-12)
    a = np.exp(-ds / lam)
    w = lam * (1.0 - a) - ds * a  # ∫₀^Δ τ e^{−τ/λ} dτ / λ
    ks, out = k.tolist(), [0.0] * len(k)
    al, wl, dl = a.tolist(), w.tolist(), ds.tolist()
    n = len(k)
    if x_m > 0.0:  # look ahead: from the end backwards
        acc = ks[-1]
        out[-1] = acc
        for i in range(n - 2, -1, -1):
            acc = al[i] * acc + (1.0 - al[i]) * ks[i] + (ks[i + 1] - ks[i]) / dl[i] * wl[i]
            out[i] = acc
    else:  # look behind: from the start forwards
        acc = ks[0]
        out[0] = acc
        for i in range(1, n):
            j = i - 1
            acc = al[j] * acc + (1.0 - al[j]) * ks[i] + (ks[j] - ks[i]) / dl[j] * wl[j]
            out[i] = acc
    return np.asarray(out)


def held_offset(k_preview: np.ndarray, x_m: float, sin_max: float = HELD_SIN_MAX) -> np.ndarray:
    """The body's heading off the tangent (rad), asin(x·K) with |x·K| clamped at ``sin_max``."""
    return np.arcsin(np.clip(x_m * np.asarray(k_preview, dtype=float), -sin_max, sin_max))


def preview_rate(kappa: np.ndarray, k_preview: np.ndarray, x_m: float) -> np.ndarray:
    """K′ = (K − κ)/x per sample (1/m²); zeros where ``x_m`` is 0."""
    if x_m == 0.0:
        return np.zeros(len(kappa))
    return (np.asarray(k_preview, dtype=float) - np.asarray(kappa, dtype=float)) / x_m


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
