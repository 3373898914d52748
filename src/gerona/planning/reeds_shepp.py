"""Reeds–Shepp and Dubins shortest paths for a car with a minimum turning radius, and their sampling.

Reeds–Shepp (reverse allowed): the CSC, CCC, CCCC, CCSC and CCSCC families of Reeds & Shepp 1990
("Optimal paths for a car that goes both forwards and backwards", Pacific J. Math. 145(2), formulas
8.1–8.11, with the typo corrections of OMPL's ``ReedsSheppStateSpace``), each evaluated under the
time-flip, reflection and (for CCC, CCSC) backwards transforms: 44 candidate words.
Dubins (forward only): the six words LSL, RSR, LSR, RSL, LRL, RLR (Dubins 1957; Shkel & Lumelsky 2001).

A path is a :class:`CurvePath`: segment kinds ``"L"`` (left arc), ``"R"`` (right arc), ``"S"`` (straight)
and *normalised* signed lengths (radians of turn for arcs, multiples of the radius for straights;
negative = driven in reverse), plus the turning radius (m). Poses are ``(x, y, yaw)`` tuples of floats
(m, m, rad) — the hot loop of the kinematic planner calls these functions, so no objects are built for a
length query.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from gerona.errors import ConfigError

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
#: Tolerance on the sign conditions of the formulas (OMPL's ZERO is 10·eps; a little looser here so that
#: exact boundary cases such as a straight line are not lost to rounding).
_ZERO = 1e-10

Pose = tuple[float, float, float]
Triple = tuple[float, float, float]


def _mod2pi(x: float) -> float:
    """x wrapped to [−π, π] (OMPL's ``mod2pi``; the IEEE remainder, one C call)."""
    return math.remainder(x, _TWO_PI)


def _mod2pi_pos(x: float) -> float:
    """x wrapped to [0, 2π)."""
    v = x % _TWO_PI
    return 0.0 if v >= _TWO_PI - 1e-12 else v


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + _PI) if t2 < 0 else _mod2pi(t1)
    return tau, _mod2pi(tau - u + v - phi)


# ---------------------------------------------------------------------------- the base formulas
# Each takes the normalised goal (x, y, φ) and sp = sin φ, cp = cos φ (shared by the symmetric variants)
# and returns (t, u, v) or None. _rem(a, 2π) is OMPL's mod2pi.
_rem = math.remainder
_R2PI = _TWO_PI


def _lp_sp_lp(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.1 (L+ S+ L+)."""
    xi, eta = x - sp, y - 1.0 + cp
    u, t = math.hypot(xi, eta), math.atan2(eta, xi)
    if t >= -_ZERO:
        v = _rem(phi - t, _R2PI)
        if v >= -_ZERO:
            return t, u, v
    return None


def _lp_sp_rp(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.2 (L+ S+ R+)."""
    xi, eta = x + sp, y - 1.0 - cp
    u1 = xi * xi + eta * eta
    if u1 >= 4.0:
        t1 = math.atan2(eta, xi)
        u = math.sqrt(u1 - 4.0)
        t = _rem(t1 + math.atan2(2.0, u), _R2PI)
        v = _rem(t - phi, _R2PI)
        if t >= -_ZERO and v >= -_ZERO:
            return t, u, v
    return None


def _lp_rm_l(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formulas 8.3/8.4 (L+ R− L), as corrected in OMPL."""
    xi, eta = x - sp, y - 1.0 + cp
    u1 = math.hypot(xi, eta)
    if u1 <= 4.0:
        theta = math.atan2(eta, xi)
        u = -2.0 * math.asin(0.25 * u1)
        t = _rem(theta + 0.5 * u + _PI, _R2PI)
        v = _rem(phi - t + u, _R2PI)
        if t >= -_ZERO and u <= _ZERO:
            return t, u, v
    return None


def _lp_rup_lum_rm(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.7 (L+ R+ L− R−)."""
    xi, eta = x + sp, y - 1.0 - cp
    rho = 0.25 * (2.0 + math.hypot(xi, eta))
    if rho <= 1.0:
        u = math.acos(rho)
        t, v = _tau_omega(u, -u, xi, eta, phi)
        if t >= -_ZERO and v <= _ZERO:
            return t, u, v
    return None


def _lp_rum_lum_rp(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.8 (L+ R− L− R+)."""
    xi, eta = x + sp, y - 1.0 - cp
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if 0.0 <= rho <= 1.0:
        u = -math.acos(rho)
        if u >= -_HALF_PI:
            t, v = _tau_omega(u, u, xi, eta, phi)
            if t >= -_ZERO and v >= -_ZERO:
                return t, u, v
    return None


def _lp_rm_sm_lm(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.9 (L+ R−π/2 S− L−)."""
    xi, eta = x - sp, y - 1.0 + cp
    rho, theta = math.hypot(xi, eta), math.atan2(eta, xi)
    if rho >= 2.0:
        r = math.sqrt(rho * rho - 4.0)
        u = 2.0 - r
        t = _rem(theta + math.atan2(r, -2.0), _R2PI)
        v = _rem(phi - _HALF_PI - t, _R2PI)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return t, u, v
    return None


def _lp_rm_sm_rm(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.10 (L+ R−π/2 S− R−)."""
    xi, eta = x + sp, y - 1.0 - cp
    rho, theta = math.hypot(-eta, xi), math.atan2(xi, -eta)
    if rho >= 2.0:
        t = theta
        u = 2.0 - rho
        v = _rem(t + _HALF_PI - phi, _R2PI)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return t, u, v
    return None


def _lp_rm_s_lm_rp(x: float, y: float, phi: float, sp: float, cp: float) -> Triple | None:
    """Formula 8.11 (L+ R−π/2 S− L−π/2 R+), as corrected in OMPL."""
    xi, eta = x + sp, y - 1.0 - cp
    rho = math.hypot(xi, eta)
    if rho >= 2.0:
        u = 4.0 - math.sqrt(rho * rho - 4.0)
        if u <= _ZERO:
            t = _rem(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta), _R2PI)
            v = _rem(t - phi, _R2PI)
            if t >= -_ZERO and v >= -_ZERO:
                return t, u, v
    return None


Builder = Callable[[float, float, float], tuple[float, ...]]

#: (formula, base word, normalised segment lengths from (t, u, v), has a "backwards" variant,
#: length of the word from (t, u, v)).
_FAMILIES: tuple[tuple[Callable[..., Triple | None], str, Builder, bool], ...] = (
    (_lp_sp_lp, "LSL", lambda t, u, v: (t, u, v), False),
    (_lp_sp_rp, "LSR", lambda t, u, v: (t, u, v), False),
    (_lp_rm_l, "LRL", lambda t, u, v: (t, u, v), True),
    (_lp_rup_lum_rm, "LRLR", lambda t, u, v: (t, u, -u, v), False),
    (_lp_rum_lum_rp, "LRLR", lambda t, u, v: (t, u, u, v), False),
    (_lp_rm_sm_lm, "LRSL", lambda t, u, v: (t, -_HALF_PI, u, v), True),
    (_lp_rm_sm_rm, "LRSR", lambda t, u, v: (t, -_HALF_PI, u, v), True),
    (_lp_rm_s_lm_rp, "LRSLR", lambda t, u, v: (t, -_HALF_PI, u, -_HALF_PI, v), False),
)
_REFLECT = str.maketrans("LR", "RL")


@dataclass(frozen=True, slots=True)
class CurvePath:
    """A Reeds–Shepp or Dubins word: ``kinds`` (``"L"``, ``"R"``, ``"S"``), normalised signed ``lengths``
    (rad for arcs, radius units for straights; < 0 = reverse) and the turning ``radius`` (m)."""

    kinds: str
    lengths: tuple[float, ...]
    radius: float

    @property
    def length(self) -> float:
        """Total length (m)."""
        return self.radius * sum(abs(v) for v in self.lengths)

    @property
    def segment_lengths_m(self) -> tuple[float, ...]:
        """Signed segment lengths (m; < 0 = reverse)."""
        return tuple(self.radius * v for v in self.lengths)

    @property
    def cusps(self) -> int:
        """Number of direction changes between non-empty segments."""
        dirs = [v > 0 for v in self.lengths if abs(v) > 1e-12]
        return sum(1 for a, b in itertools.pairwise(dirs) if a != b)


def _normalise(start: Pose, goal: Pose, radius: float) -> Triple:
    if not (math.isfinite(radius) and radius > 0):
        raise ConfigError(f"turning radius must be a positive number of metres, got {radius!r}")
    x0, y0, th0 = start
    dx, dy = goal[0] - x0, goal[1] - y0
    c, s = math.cos(th0), math.sin(th0)
    return (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, _mod2pi(goal[2] - th0)


def _rs_variants(
    x: float, y: float, phi: float, sp: float, cp: float
) -> tuple[tuple[float, float, float, float, float, float, bool], ...]:
    """(x, y, φ, sin φ, cos φ, sign, reflect) of the four symmetric evaluations: plain, time-flip,
    reflect, both (Reeds & Shepp 1990 §8)."""
    return (
        (x, y, phi, sp, cp, 1.0, False),
        (-x, y, -phi, -sp, cp, -1.0, False),
        (x, -y, -phi, -sp, cp, 1.0, True),
        (-x, -y, phi, sp, cp, -1.0, True),
    )


def reeds_shepp_paths(start: Pose, goal: Pose, radius: float) -> list[CurvePath]:
    """All valid Reeds–Shepp candidate words from ``start`` to ``goal`` (poses (x, y, yaw) in m, rad).

    Raises:
        ConfigError: ``radius`` (m) is not positive and finite.
    """
    x, y, phi = _normalise(start, goal, radius)
    cp, sp = math.cos(phi), math.sin(phi)
    xb, yb = x * cp + y * sp, x * sp - y * cp
    out: list[CurvePath] = []
    for formula, word, build, has_back in _FAMILIES:
        for backwards in (False, True) if has_back else (False,):
            bx, by = (xb, yb) if backwards else (x, y)
            for vx, vy, vphi, vs, vc, sign, reflect in _rs_variants(bx, by, phi, sp, cp):
                r = formula(vx, vy, vphi, vs, vc)
                if r is None:
                    continue
                lengths = tuple(sign * v for v in build(*r))
                kinds = word
                if backwards:
                    lengths, kinds = lengths[::-1], kinds[::-1]
                if reflect:
                    kinds = kinds.translate(_REFLECT)
                out.append(CurvePath(kinds, lengths, float(radius)))
    return out


def reeds_shepp_length(start: Pose, goal: Pose, radius: float) -> float:
    """Length (m) of the shortest Reeds–Shepp path (reverse allowed) — the non-holonomic-without-obstacles
    heuristic of Hybrid A* (Dolgov et al. 2010). Equals ``reeds_shepp_path(...).length`` without building
    the paths (the planner's hot loop calls it)."""
    x, y, phi = _normalise(start, goal, radius)
    cp, sp = math.cos(phi), math.sin(phi)
    xb, yb = x * cp + y * sp, x * sp - y * cp
    best = math.inf
    for vx, vy, vphi, vs, vc, _, _ in _rs_variants(x, y, phi, sp, cp):
        for formula, extra in ((_lp_sp_lp, 0.0), (_lp_sp_rp, 0.0), (_lp_rm_s_lm_rp, _PI)):
            r = formula(vx, vy, vphi, vs, vc)
            if r is not None:
                best = min(best, abs(r[0]) + abs(r[1]) + abs(r[2]) + extra)
        for formula in (_lp_rup_lum_rm, _lp_rum_lum_rp):
            r = formula(vx, vy, vphi, vs, vc)
            if r is not None:
                best = min(best, abs(r[0]) + 2.0 * abs(r[1]) + abs(r[2]))
    for bx, by in ((x, y), (xb, yb)):
        for vx, vy, vphi, vs, vc, _, _ in _rs_variants(bx, by, phi, sp, cp):
            for formula, extra in ((_lp_rm_l, 0.0), (_lp_rm_sm_lm, _HALF_PI), (_lp_rm_sm_rm, _HALF_PI)):
                r = formula(vx, vy, vphi, vs, vc)
                if r is not None:
                    best = min(best, abs(r[0]) + abs(r[1]) + abs(r[2]) + extra)
    return best * radius


def reeds_shepp_path(start: Pose, goal: Pose, radius: float) -> CurvePath:
    """The shortest Reeds–Shepp path (ties: the first word found)."""
    return min(reeds_shepp_paths(start, goal, radius), key=lambda p: p.length)


# ---------------------------------------------------------------------------------------- Dubins
def _dubins_lsl(x: float, y: float, phi: float) -> list[Triple]:
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    t = _mod2pi_pos(math.atan2(eta, xi))
    return [(t, math.hypot(xi, eta), _mod2pi_pos(phi - t))]


def _dubins_lsr(x: float, y: float, phi: float) -> list[Triple]:
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    u1 = xi * xi + eta * eta
    if u1 < 4.0:
        return []
    u = math.sqrt(u1 - 4.0)
    t = _mod2pi_pos(math.atan2(eta, xi) + math.atan2(2.0, u))
    return [(t, u, _mod2pi_pos(t - phi))]


def _dubins_lrl(x: float, y: float, phi: float) -> list[Triple]:
    # Centres of the first and last left circles are 4·sin(p/2) apart (p = the middle right turn).
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    d = math.hypot(xi, eta)
    if d > 4.0:
        return []
    theta = math.atan2(eta, xi)
    half = math.asin(0.25 * d)
    out = []
    for p in (2.0 * half, _TWO_PI - 2.0 * half):
        t = _mod2pi_pos(theta + 0.5 * p)
        out.append((t, p, _mod2pi_pos(phi - t + p)))
    return out


def dubins_paths(start: Pose, goal: Pose, radius: float) -> list[CurvePath]:
    """All valid Dubins (forward-only) candidate words; lengths are all ≥ 0.

    Raises:
        ConfigError: ``radius`` (m) is not positive and finite.
    """
    x, y, phi = _normalise(start, goal, radius)
    out: list[CurvePath] = []
    for fn, word in ((_dubins_lsl, "LSL"), (_dubins_lsr, "LSR"), (_dubins_lrl, "LRL")):
        for vx, vy, vphi, reflect in ((x, y, phi, False), (x, -y, -phi, True)):
            kinds = word.translate(_REFLECT) if reflect else word
            for r in fn(vx, vy, vphi):
                out.append(CurvePath(kinds, r, float(radius)))
    return out


def dubins_length(start: Pose, goal: Pose, radius: float) -> float:
    """Length (m) of the shortest Dubins path (forward only); ``dubins_path(...).length`` without building
    the paths."""
    x, y, phi = _normalise(start, goal, radius)
    best = math.inf
    for fn in (_dubins_lsl, _dubins_lsr, _dubins_lrl):
        for vx, vy, vphi in ((x, y, phi), (x, -y, -phi)):
            for t, u, v in fn(vx, vy, vphi):
                best = min(best, t + u + v)
    return best * radius


def dubins_path(start: Pose, goal: Pose, radius: float) -> CurvePath:
    """The shortest Dubins path."""
    return min(dubins_paths(start, goal, radius), key=lambda p: p.length)


# -------------------------------------------------------------------------------------- sampling
def _advance(x: float, y: float, th: float, kind: str, v: float, radius: float) -> Pose:
    """The pose after normalised signed length ``v`` of one segment (closed form, OMPL ``interpolate``)."""
    if kind == "L":
        return (
            x + radius * (math.sin(th + v) - math.sin(th)),
            y + radius * (math.cos(th) - math.cos(th + v)),
            th + v,
        )
    if kind == "R":
        return (
            x + radius * (math.sin(th) - math.sin(th - v)),
            y + radius * (math.cos(th - v) - math.cos(th)),
            th - v,
        )
    return x + radius * v * math.cos(th), y + radius * v * math.sin(th), th


def end_pose(path: CurvePath, start: Pose) -> Pose:
    """The pose (x, y, yaw wrapped to (−π, π]) reached by driving ``path`` from ``start``."""
    x, y, th = start
    for kind, v in zip(path.kinds, path.lengths, strict=True):
        x, y, th = _advance(x, y, th, kind, v, path.radius)
    return x, y, _mod2pi(th)


def sample_path(
    path: CurvePath, start: Pose, step_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Poses along ``path`` driven from ``start``, at most ``step_m`` apart and including the start and
    every segment end (so cusps are exact samples); closed-form arcs (compiled: :func:`_sample_kernel`).

    Returns:
        ``(x, y, yaw, direction)`` arrays: position (m), car heading (rad, unwrapped), and the direction of
        the motion *into* each sample (+1 forward, −1 reverse; the start gets the first segment's).

    Raises:
        ConfigError: ``step_m`` is not a positive number.
    """
    if not (math.isfinite(step_m) and step_m > 0):
        raise ConfigError(f"sampling step_m must be a positive number of metres, got {step_m!r}")
    x, y, th = (float(v) for v in start)
    codes = np.array([_KIND_CODES[k] for k in path.kinds], dtype=np.int64)
    lengths = np.array(path.lengths, dtype=np.float64)
    return _sample_kernel(codes, lengths, float(path.radius), x, y, th, float(step_m))


#: The segment kinds' codes in :func:`_sample_kernel`.
_KIND_CODES = {"L": 0, "R": 1, "S": 2}


@njit(cache=True, nogil=True, inline="always")
def _segment_pose(
    kind: int, r: float, x: float, y: float, th: float, sin0: float, cos0: float, t: float
) -> tuple[float, float, float]:
    """The pose after normalised length ``t`` along a segment of kind 0 L, 1 R, 2 S that starts at (x, y,
    th) (sin0, cos0: of th), as `_advance` computes it."""
    if kind == 0:
        return x + r * (math.sin(th + t) - sin0), y + r * (cos0 - math.cos(th + t)), th + t
    if kind == 1:
        return x + r * (sin0 - math.sin(th - t)), y + r * (math.cos(th - t) - cos0), th - t
    return x + r * t * cos0, y + r * t * sin0, th


@njit(cache=True, nogil=True)
def _sample_kernel(
    codes: np.ndarray, lengths: np.ndarray, r: float, x: float, y: float, th: float, step: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`sample_path` of the segments ``codes`` (0 L, 1 R, 2 S) of normalised signed ``lengths``: n =
    max(1, ⌈|v|·r / step⌉) samples per segment at t = v·k / n, k = 1 … n, numerically empty segments
    (≤ 1e-7 m) dropped; each segment starts at the previous one's closed-form end, not its last sample."""
    total = 1
    for i in range(codes.shape[0]):
        seg_m = abs(lengths[i]) * r
        if seg_m > 1e-7:
            total += max(1, math.ceil(seg_m / step - 1e-9))
    xs, ys, ths = np.empty(total), np.empty(total), np.empty(total)
    ds = np.empty(total, dtype=np.int64)
    xs[0], ys[0], ths[0], ds[0] = x, y, th, 0
    j = 1
    for i in range(codes.shape[0]):
        v, kind = lengths[i], codes[i]
        seg_m = abs(v) * r
        if seg_m <= 1e-7:
            continue
        n = max(1, math.ceil(seg_m / step - 1e-9))
        d = 1 if v > 0 else -1
        sin0, cos0 = math.sin(th), math.cos(th)
        for k in range(1, n + 1):
            xs[j], ys[j], ths[j] = _segment_pose(kind, r, x, y, th, sin0, cos0, v * k / n)
            ds[j] = d
            j += 1
        # the segment end from the closed form (as `_advance`), not the last sample: errors do not accumulate
        x, y, th = _segment_pose(kind, r, x, y, th, sin0, cos0, v)
    ds[0] = ds[1] if total > 1 else 1
    return xs, ys, ths, ds


def polyline_curvature(xy: np.ndarray) -> np.ndarray:
    """|κ| (1/m) of the circle through each three consecutive points of an (N, 2) polyline (N − 2 values;
    0 where the points are collinear) — exact on sampled circular arcs, unlike a spline's curvature at a
    curvature jump."""
    xy = np.asarray(xy, dtype=float)
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T)
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    den = ab * bc * ca
    return np.where(den > 1e-12, 2.0 * np.abs(cross) / np.maximum(den, 1e-300), 0.0)


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the sampling kernel once per process, before a plan's time runs."""
    if _READY:
        return
    _sample_kernel(np.zeros(1, dtype=np.int64), np.ones(1), 1.0, 0.0, 0.0, 0.0, 0.5)
    _READY.append(True)
