"""Car-like plans made curvature-continuous in the heading (:func:`heading_smoothed`: clothoid-like
transitions, the curvature bounded by the plan's) and the choices round it: the windows tried, the local
repairs where a point would lose clearance, the raw lattice's fallback, and :func:`weave_count`, the
wiggle criterion the post-processor compares its fits by. The fit itself (window, box-filter passes,
integration, end correction) is compiled (numba) with the arithmetic of the numpy formulation it replaced."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numba import njit
from scipy import ndimage

from gerona.path import Path
from gerona.planning.smoothing_task import (
    FloatArray,
    SmootherParams,
    SmoothingTask,
    arc_lengths,
    clearance_tolerance_m,
    end_tangents,
    floor_cap_m,
    path_ok,
    resample,
)

#: The heading window (m) of a car's raw fallback (`raw_fallback`).
RAW_WINDOW_M = 0.3
#: Wider windows (× the usual) of a car's heading fit, tried where the curvature still changes sign more than
#: once in 2 m.
WIDER_WINDOWS = (2.0, 3.0)
#: Solve rounds at least of a car's least-squares fit (each may stiffen the bends above the curvature limit).
CAR_FIT_ROUNDS = 60
#: Rounds of :func:`smooth_segment`'s local repair of a car's pruned plan (the window narrowed where the
#: smoothed path lost clearance) before it tries less smoothing.
CAR_REPAIR_ROUNDS = 8


def heading_smoothed(
    xy: FloatArray,
    window_m: float,
    spacing_m: float,
    passes: int = 3,
    hold_at: FloatArray | None = None,
    narrow_at: FloatArray | None = None,
) -> FloatArray:
    """A curvature-continuous version of a car's plan with the same end poses (clothoid-like transitions).

    The heading θ(s) is averaged over ``window_m`` of arc length ``passes`` times (a box filter repeated:
    nearly Gaussian, it removes a lattice's steering zig-zag; the window shrinks to nothing at the ends, so
    the end headings and curvatures stay); the positions are integrated from it, and the small end offset
    is spread with a smootherstep (zero slope and second derivative at both ends, so the end headings and
    curvatures stay). Each pass makes the
    curvature a window mean of the one before: continuous, and never larger in magnitude than the plan's
    largest (up to the tiny curvature of the end correction). Points every ``spacing_m`` (the last gap
    equal), exactly on the integrated curve. ``hold_at``: arc lengths (fractions of the total) where the
    window shrinks to nothing as at the ends (the plan is kept there, e.g. where it passes an obstacle
    close). ``narrow_at``: arc lengths (fractions of the total) where the window is halved (each repeated
    entry within a quarter window halves it again) and from where it grows by half the distance: a corner
    there is cut less, and the curvature stays continuous."""
    return _smoothed(heading_samples(xy, spacing_m), window_m, passes, hold_at, narrow_at)


def heading_samples(xy: FloatArray, spacing_m: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The plan's heading θ(u) at the fine arc lengths u of :func:`heading_smoothed` (four per output
    point), and the plan's end points: what every fit of one plan shares (its repair rounds differ only
    in the window)."""
    d = np.diff(xy, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    ok = lengths > 1e-9
    d, lengths = d[ok], lengths[ok]
    nodes = np.concatenate(([0.0], np.cumsum(lengths)))
    total = float(nodes[-1])
    chord = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    t0, t1 = end_tangents(xy)
    th0 = chord[0] + math.remainder(math.atan2(t0[1], t0[0]) - chord[0], 2 * math.pi)
    th1 = chord[-1] + math.remainder(math.atan2(t1[1], t1[0]) - chord[-1], 2 * math.pi)
    knots = np.concatenate(([0.0], 0.5 * (nodes[:-1] + nodes[1:]), [total]))
    heads = np.concatenate(([th0], chord, [th1]))
    n_out = max(2, math.ceil(total / spacing_m - 1e-9) + 1)
    fine = 4 * (n_out - 1) + 1
    u = np.linspace(0.0, total, fine)
    return u, np.interp(u, knots, heads), np.vstack((xy[:1], xy[-1:]))


def _smoothed(
    samples: tuple[FloatArray, FloatArray, FloatArray], window_m: float, passes: int,
    hold_at: FloatArray | None, narrow_at: FloatArray | None,
) -> FloatArray:  # fmt: skip
    """:func:`heading_smoothed` from the plan's :func:`heading_samples` (compiled: `_smoothed_kernel`)."""
    u, theta, ends = (np.ascontiguousarray(a, dtype=np.float64) for a in samples)
    none = np.zeros(0)
    hold = np.asarray(hold_at, dtype=np.float64).reshape(-1) if hold_at is not None else none
    narrow = np.asarray(narrow_at, dtype=np.float64).reshape(-1) if narrow_at is not None else none
    return _smoothed_kernel(u, theta, ends, float(window_m), int(passes), hold, narrow)


@njit(cache=True, nogil=True)
def _smoothed_kernel(
    u: np.ndarray, theta: np.ndarray, ends: np.ndarray, window_m: float, passes: int, hold_at: np.ndarray,
    narrow_at: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """The heading θ(u) averaged ``passes`` times over a window of half-width min(window/2, the distance to
    either end; at a ``narrow_at`` place (a fraction of the length) 2^−k × window/2 — k entries within a
    quarter window — growing by half the distance from it; half the distance to a ``hold_at`` place), the
    positions integrated from it (midpoint headings), the end offset spread by a smootherstep; every
    fourth point. The arithmetic of the numpy formulation, in its order."""
    n = u.shape[0]
    total = u[n - 1]
    half = np.empty(n)
    for k in range(n):
        half[k] = min(0.5 * window_m, min(u[k], total - u[k]))
    m = narrow_at.shape[0]
    if m:
        at = narrow_at * total
        base = np.empty(m)
        for j in range(m):
            count = 0
            for i in range(m):
                count += abs(at[j] - at[i]) <= 0.25 * window_m
            base[j] = 0.5**count * 0.5 * window_m
        for k in range(n):
            cap = np.inf
            for j in range(m):
                cap = min(cap, base[j] + 0.5 * abs(u[k] - at[j]))
            half[k] = min(half[k], cap)
    if hold_at.shape[0]:
        held = hold_at * total
        for k in range(n):
            near = np.inf
            for j in range(held.shape[0]):
                near = min(near, abs(u[k] - held[j]))
            half[k] = min(half[k], 0.5 * near)
    v = _box_passes(theta, u, half, passes)
    p = np.empty((n, 2))
    p[0, 0], p[0, 1] = ends[0, 0], ends[0, 1]
    cx = cy = 0.0
    for k in range(1, n):
        mid = 0.5 * (v[k] + v[k - 1])
        step = u[k] - u[k - 1]
        cx += step * math.cos(mid)
        cy += step * math.sin(mid)
        p[k, 0], p[k, 1] = ends[0, 0] + cx, ends[0, 1] + cy
    ox, oy = ends[1, 0] - p[n - 1, 0], ends[1, 1] - p[n - 1, 1]
    for k in range(n):
        t = u[k] / total
        f = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
        p[k, 0] += f * ox
        p[k, 1] += f * oy
    return p[::4].copy()


@njit(cache=True, nogil=True)
def _interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:
    """``np.interp`` of one point (its rules: the end values outside, the knot's value on a knot)."""
    n = xp.shape[0]
    if x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1  # the largest j with xp[j] <= x
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    j = hi if xp[hi] <= x else lo
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    out = slope * (x - xp[j]) + fp[j]
    if out != out:
        out = slope * (x - xp[j + 1]) + fp[j + 1]
        if out != out and fp[j] == fp[j + 1]:
            out = fp[j]
    return out


@njit(cache=True, nogil=True)
def _box_passes(v: np.ndarray, u: np.ndarray, half: np.ndarray, passes: int) -> np.ndarray:
    """``v`` (sampled at increasing ``u``) averaged ``passes`` times over [u − half, u + half] (the mean of
    the linear interpolant; points with no width keep their value)."""
    n = u.shape[0]
    integral = np.empty(n)
    for _ in range(passes):
        integral[0] = 0.0
        acc = 0.0
        for k in range(1, n):
            acc += 0.5 * (v[k] + v[k - 1]) * (u[k] - u[k - 1])
            integral[k] = acc
        mean = v.copy()
        for k in range(n):
            a, b = u[k] - half[k], u[k] + half[k]
            if b - a > 1e-9:
                mean[k] = (_interp(b, u, integral) - _interp(a, u, integral)) / (b - a)
        v = mean
    return v


def weave_count(xy: FloatArray) -> int:
    """The most curvature sign changes (where |κ| > 0.05 1/m, `gerona.planning.metrics`) in any 2 m of the
    path through ``xy``, its first and last half metre (where cusps are) left out."""
    from gerona.planning.metrics import CUSP_MARGIN_M, WINDOW_M, sign_change_positions

    path = Path(xy)
    if path.n < 3:
        return 0
    pos = np.asarray(sign_change_positions(path.s, path.kappa, CUSP_MARGIN_M, path.length - CUSP_MARGIN_M))
    if not len(pos):
        return 0
    return int((np.searchsorted(pos, pos + WINDOW_M, side="left") - np.arange(len(pos))).max())


def heading_fits(
    xy: FloatArray, q: FloatArray, task: SmoothingTask, params: SmootherParams, raw: FloatArray | None,
    scales: tuple[float, ...] = (1.0, 0.5, 0.25, 0.05),
) -> tuple[FloatArray, str]:  # fmt: skip
    """A car's plan smoothed in the heading (:func:`heading_smoothed`) over a window of 3 turning radii
    (1–4 m) × each of ``scales`` in turn until one passes the checks: on the pruned plan ``xy`` with the
    first two, then on the ``raw`` one with all, the plan kept (raw) or the window narrowed (pruned) where a
    point would lose clearance; ``q`` (the resampled plan) and why if none passes."""
    why = ""
    window = min(4.0, max(1.0, 3.0 / task.kappa_max)) if task.kappa_max else 1.0
    # the last try, a window of a few centimetres, leaves the plan where it is but for its curvature jumps
    plans = [(xy, scale) for scale in scales]
    if raw is not None and raw is not xy:  # the pruned plan (less smoothing if need be), then the search's
        plans = plans[:2] + [(raw, scale) for scale in scales]
    for plan, scale in plans:
        pruned = plan is not raw or raw is None
        p, lost, hold, narrow = _heading_fit(plan, scale * window, task, params, pruned)
        if lost:
            why = "refused: a smoothed point lost clearance"
            continue
        why = path_ok(Path(p), task)
        if not why:
            note = "" if scale == 1.0 else f" (window ×{scale:g})"
            note += f" (the plan kept at {hold} points)" if hold else ""
            note += f" (the window narrowed at {narrow} places)" if narrow else ""
            return p, "applied" + note + (" (on the unpruned plan)" if plan is raw and raw is not xy else "")
    return q, why


def _heading_fit(
    plan: FloatArray, window_m: float, task: SmoothingTask, params: SmootherParams, pruned: bool
) -> tuple[FloatArray, bool, int, int]:
    """One :func:`heading_smoothed` fit of ``plan`` with local repairs where a point loses clearance
    against its floor (the smallest of the plan within 0.3 m of arc length of the point at the same
    fraction of the length: the two curves are not parametrised alike): a pruned plan's window narrowed
    round the worst point of each run (:data:`CAR_REPAIR_ROUNDS`), a raw plan kept at those points (4
    rounds, while they are at most 5 %). Returns (points, whether some point still lost clearance, points
    held, places narrowed)."""
    layer, ds = task.layer, params.spacing_m
    even = resample(plan, ds)
    run = ndimage.minimum_filter1d(
        np.minimum(layer.clearance_at(even), floor_cap_m(task)) - clearance_tolerance_m(layer),
        2 * round(0.3 / ds) + 1,
    )
    hold: list[float] = []
    narrow: list[float] = []
    lost = np.zeros(0, dtype=np.int64)
    samples = heading_samples(plan, ds)
    for _ in range(CAR_REPAIR_ROUNDS if pruned else 4):
        p = _smoothed(samples, window_m, 3, np.asarray(hold), np.asarray(narrow))
        s = arc_lengths(p)
        frac = s / max(float(s[-1]), 1e-9)
        floor = run[np.clip(np.round(frac * (len(even) - 1)).astype(np.int64), 0, len(even) - 1)]
        short = floor - layer.clearance_at(p)
        lost = np.flatnonzero(short > 0)
        if not len(lost):
            break
        if pruned:  # cut the corners there less: the window narrowed round the worst point of each run
            runs = np.split(lost, np.flatnonzero(np.diff(lost) > 1) + 1)
            narrow += [float(frac[r[np.argmax(short[r])]]) for r in runs]
            continue
        if len(lost) > 0.05 * len(p):
            break
        hold += frac[lost].tolist()
    return p, bool(len(lost)), len(hold), len(narrow)


def raw_fallback(seg: Path, task: SmoothingTask, params: SmootherParams) -> Path:
    """The search's own segment where nothing smoother passed; for a car whose lattice points make the
    path's spline overshoot the curvature limit (arcs of different curvature meet there: up to 1.7 × on
    tb3_sandbox), its heading averaged over a few centimetres instead (:data:`RAW_WINDOW_M`: the curvature
    jumps become ramps, the points stay within millimetres), when that keeps the limit and every
    clearance floor, and the footprint free if the raw segment's is (posed every half cell along it; the
    search checked its own arcs)."""
    if task.kappa_max is None or seg.n < 5 or float(np.abs(seg.kappa).max()) <= task.kappa_max:
        return seg
    raw = np.asarray(seg.xy)
    p, lost, _, _ = _heading_fit(raw, RAW_WINDOW_M, task, params, pruned=False)
    fit = Path(p, forward=seg.forward, frame=seg.frame)
    if lost or float(np.abs(fit.kappa).max()) > task.kappa_max:
        return seg
    if path_ok(seg, replace(task, kappa_max=None)):  # the raw one fails the dense footprint check too
        return fit
    return fit if not path_ok(fit, task) else seg


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the heading smoothing's kernels once per process, before a plan's time runs."""
    if _READY:
        return
    u = np.linspace(0.0, 1.0, 9)
    _smoothed_kernel(u, np.zeros(9), np.array([[0.0, 0.0], [1.0, 0.0]]), 0.5, 1, np.zeros(1), np.zeros(1))
    _READY.append(True)
