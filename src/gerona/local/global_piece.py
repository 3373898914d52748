"""Pieces of the global path the local planner hands on as they are (its final approach and, on a clear
path, the global path itself; `gerona.local.planner` module notes), and their pose checks."""

from __future__ import annotations

import numpy as np

from gerona.local.scoring import ObstacleField, SafetyShape
from gerona.path import Path


def global_piece(gp: Path, s: float, s_end: float, max_ds: float) -> tuple[np.ndarray, ...] | None:
    """The global path from arc length ``s`` to ``s_end`` (m; a new first sample at ``s``) as arrays
    (xy, s from 0, θ, κ), None if no sample lies beyond ``s``.

    Samples farther apart than ``max_ds`` (a sparse global path, e.g. a two-point line) get points in
    between (x, y, θ, κ interpolated along s) and the piece then ends at ``s_end``: the pose checks of
    the caller see every ``max_ds`` of it, not only its far end."""
    i = int(np.searchsorted(gp.s, s + 1e-6, side="right"))  # first sample beyond the projection
    if i >= gp.n:
        return None
    j = max(int(np.searchsorted(gp.s, s_end, side="right")), i + 1)
    sk = np.concatenate(([s], gp.s[i:j]))
    if np.diff(sk).max() > max_ds:
        m = np.ceil(np.diff(sk) / max_ds).astype(np.int64)
        fill = [a + (b - a) * np.arange(1, k + 1) / k for a, b, k in zip(sk[:-1], sk[1:], m, strict=True)]
        sk = np.concatenate([sk[:1], *fill])
        sk = sk[: max(2, int(np.searchsorted(sk, s_end, side="right")))]
        xy = np.column_stack((np.interp(sk, gp.s, gp.x), np.interp(sk, gp.s, gp.y)))
        return xy, sk - s, np.interp(sk, gp.s, gp.theta), np.interp(sk, gp.s, gp.kappa)
    xy = np.vstack(([[np.interp(s, gp.s, gp.x), np.interp(s, gp.s, gp.y)]], gp.xy[i:j]))
    ss = np.concatenate(([0.0], gp.s[i:j] - s))
    theta = np.concatenate(([np.interp(s, gp.s, gp.theta)], gp.theta[i:j]))
    kappa = np.concatenate(([np.interp(s, gp.s, gp.kappa)], gp.kappa[i:j]))
    return xy, ss, theta, kappa

def poses_clear(xy: np.ndarray, theta: np.ndarray, field_: ObstacleField, shape: SafetyShape) -> bool:
    """Every pose (xy, θ) after the first keeps ``shape`` clear of the cloud (every 8th pose first: a
    blocked path is usually refused after those)."""
    if field_.empty:
        return True
    for sel in (slice(8, None, 8), slice(1, None)):
        d, _ = field_.clearance(xy[sel, 0], xy[sel, 1], theta[sel], shape)
        if (d <= 0.0).any():
            return False
    return True
