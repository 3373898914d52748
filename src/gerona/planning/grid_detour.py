"""A replan that detours round what changed on the last way, with a proven bound on its cost (numba).

When obstacles are added to the layer of a kept cost-to-goal field (`gerona.planning.grid_repair`) and
the start has not moved, the exact repair must settle every cell whose old cost lies within the detour's
slack of the new optimum: a thin ellipse round the whole way, whatever the heuristic (an exact search
cannot know that the cells behind the obstacle now cost more until it has looked at them). On the
warehouse map (3 cm cells) a 0.3 m obstacle half-way along a 46 m way costs it ≈ 120 k expansions. A
**detour** keeps the last way where none of its moves changed and searches only round the part that did:

* every move of the last way is costed on the new graph (`_way_costs`, the moves over the start's pads by
  their own rules) and compared with its cost when the way was planned; the moves whose cost changed (or
  that are no longer allowed) make the affected spans (those more than five margins apart each its own),
  and a span grown by `DETOUR_MARGIN_M` along the way at each end gives the cells a and b;
* an A* from a to b on the new graph, inside the box of the way's cells from a to b grown by the same
  margin (`_window_astar`, at most `DETOUR_BUDGET` expansions, once more at twice the margin if the box
  holds no way);
* the new way is the old one to a, the detour, the old one from b. Its cost C is exact: the new graph's
  costs of its moves.

**The bound.** Since the field's last exact plan from this start, of cost C₀ (`RepairField.cref`), the
layer's costs have only risen, so every way costs at least what it did and the new optimum is ≥ C₀: the
detour costs at most C / C₀ times the optimum. It is taken only when C / C₀ ≤ 1 + ``tolerance`` (the grid
planner's ``replan_tolerance``, reported as ``replan_bound``). Otherwise — and wherever a condition fails:
a cost fell (a cleared obstacle), the start moved, the span reaches into the start's pads, no way within
the budget — the exact repair runs. An accepted detour leaves the field as it was (its update waits for
the next exact plan, which compares its layer with that plan's) and never changes C₀.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.grid_lpa import _move_cost
from gerona.planning.grid_search import DX, DY, SQRT2, _alt, _octile

#: Way (m) kept clear of the affected span at each end, and margin of the search box round the way.
DETOUR_MARGIN_M = 1.0
#: Expansions a detour may take (each try).
DETOUR_BUDGET = 60_000
_NO_ALT = (np.zeros((0, 1)), np.zeros(0), np.zeros(1))
#: Largest search box (cells) of a detour: a bigger change is left to the exact repair.
DETOUR_MAX_BOX_CELLS = 1_000_000


@dataclass
class LastWay:
    """The way a field's last query returned: its cells (start first), the index ``xi`` of the first cell
    past the start's pads, the start it was planned from ((flat cell, the start disc's bytes)) and the cost
    of each of its moves on the graph it was planned on (None: the field's graph, an exact query's)."""

    cells: np.ndarray
    xi: int
    start: tuple[int, bytes]
    moves: np.ndarray | None = None


@dataclass
class Detour:
    """An accepted detour: the new way's cells, its cost, the proven lower bound of the optimum (the last
    exact optimum, C₀), the bound cost / C₀ and the expansions of its search."""

    cells: np.ndarray
    cost: float
    lower_bound: float
    bound: float
    expansions: int


@njit(cache=True, nogil=True)
def _h(
    v: Any, vx: Any, vy: Any, bx: Any, by: Any, scale: Any, free: Any, lm: Any, sgn: Any, const: Any
) -> Any:  # fmt: skip
    """The window A*'s heuristic of cell v towards b = (bx, by) (`_window_astar`)."""
    hv = _octile(vx - bx, vy - by) * scale
    if lm.shape[0] > 0 and free[v]:
        hv = max(hv, _alt(v, lm, sgn, const))
    return hv


@njit(cache=True, nogil=True)
def _push(hf: Any, hn: Any, size: Any, f: Any, j: Any) -> Any:
    """(f, j) onto the binary heap ``hf``/``hn`` of ``size`` entries (room for one more); the new size."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if hf[p] <= f:
            break
        hf[i], hn[i] = hf[p], hn[p]
        i = p
    hf[i], hn[i] = f, j
    return size + 1


@njit(cache=True, nogil=True)
def _pop(hf: Any, hn: Any, size: Any) -> Any:
    """The root of the heap removed; (its node, the new size)."""
    top = hn[0]
    size -= 1
    f, j = hf[size], hn[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and hf[c + 1] < hf[c]:
            c += 1
        if hf[c] >= f:
            break
        hf[i], hn[i] = hf[c], hn[c]
        i = c
    if size > 0:
        hf[i], hn[i] = f, j
    return top, size


@njit(cache=True, nogil=True)
def _window_astar(
    a: Any, b: Any, box: Any, w: Any, h: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any,
    gdisc: Any, cc: Any, res: Any, lm: Any, sgn: Any, const: Any, budget: Any, limit: Any,
) -> Any:  # fmt: skip
    """A* from flat cell a to flat cell b over the field's graph (`_move_cost` with no start pads), inside
    ``box`` = x0, x1, y0, y1: (the cells a … b, the cost from a at each, expansions); empty if the box holds
    no way of cost ≤ ``limit`` (cells whose f = g + h exceeds it are never queued) or ``budget`` ran out.
    The heuristic: octile distance × resolution × the smallest factor, and on passable cells the landmark
    bounds towards b (``lm``, ``sgn``, ``const`` of `Landmarks.bounds`; none where ``lm`` has no rows).
    Moves between passable cells are costed inline (`_move_cost`'s rules), others by `_move_cost`."""
    x0, x1, y0, y1 = box[0], box[1], box[2], box[3]
    bw = x1 - x0
    n = bw * (y1 - y0)
    dist = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    cap = 8 * min(n, budget) + 8
    hf, hn = np.empty(cap), np.empty(cap, dtype=np.int64)
    has_cost = cost.shape[0] > 0
    scale = res
    if has_cost:
        scale = res * fab[0] if fab[0] > 0.0 and fab[1] >= 0.0 else 0.0
    bx, by = b % w, b // w
    ia = (a // w - y0) * bw + (a % w - x0)
    dist[ia] = 0.0
    size = _push(hf, hn, 0, _h(a, a % w, a // w, bx, by, scale, free, lm, sgn, const), ia)
    expanded, found = 0, -1
    while size > 0:
        i, size = _pop(hf, hn, size)
        if closed[i]:
            continue
        closed[i] = True
        expanded += 1
        ux, uy = i % bw + x0, i // bw + y0
        u = uy * w + ux
        if u == b:
            found = i
            break
        if expanded >= budget or size + 8 > cap:
            break
        gu = dist[i]
        for k in range(8):
            vx, vy = ux + DX[k], uy + DY[k]
            if vx < x0 or vy < y0 or vx >= x1 or vy >= y1:
                continue
            j = (vy - y0) * bw + (vx - x0)
            if closed[j]:
                continue
            v = vy * w + vx
            if free[u] and free[v] and (k < 4 or cc or (free[uy * w + vx] and free[vy * w + ux])):
                c = (SQRT2 * res if k >= 4 else res) * (fab[0] + fab[1] * cost[v] if has_cost else 1.0)
            else:
                c = _move_cost(u, v, k, w, free, obst, cost, fab, sdisc, gdisc, -1, cc, res)
            cand = gu + c
            if cand < dist[j]:
                f = cand + _h(v, vx, vy, bx, by, scale, free, lm, sgn, const)
                if f > limit:
                    continue
                dist[j] = cand
                parent[j] = i
                size = _push(hf, hn, size, f, j)
    if found < 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0), expanded
    m, i = 0, found
    while i >= 0:
        m += 1
        i = parent[i]
    cells, g = np.empty(m, dtype=np.int64), np.empty(m)
    i = found
    for t in range(m - 1, -1, -1):
        cells[t] = (i // bw + y0) * w + (i % bw + x0)
        g[t] = dist[i]
        i = parent[i]
    return cells, g, expanded


@njit(cache=True, nogil=True)
def _way_costs(
    cells: Any, xi: Any, start: Any, w: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any,
    gdisc: Any, cc: Any, res: Any,
) -> Any:  # fmt: skip
    """The cost of each move of the way ``cells`` on the graph (`_move_cost`: over the start's pads for the
    moves before index ``xi``, the field's graph after); inf where a move is no longer allowed."""
    out = np.empty(cells.shape[0] - 1)
    for i in range(cells.shape[0] - 1):
        a, b = cells[i], cells[i + 1]
        dx, dy = b % w - a % w, b // w - a // w
        c = np.inf
        for k in range(8):
            if DX[k] == dx and DY[k] == dy:
                by_pads = start if i < xi else -1
                c = _move_cost(a, b, k, w, free, obst, cost, fab, sdisc, gdisc, by_pads, cc, res)
                break
        out[i] = c
    return out


def detour(
    field: Any, graph: tuple[np.ndarray, ...], changed: np.ndarray, start: int, sdisc: np.ndarray,
    tolerance: float, bounds_to: Callable[[int], Any] | None = None,
) -> Detour | None:  # fmt: skip
    """The detour of ``field``'s last way on ``graph`` (free, obstacles, cost, factor: the field's graph but
    at the flat ``changed`` cells) from flat cell ``start`` (``sdisc``: its pads' disc), or None where it
    does not apply or its bound exceeds 1 + ``tolerance`` (module doc); ``bounds_to(b)``: the landmark
    bounds towards cell b, or None. An accepted detour becomes the field's last way."""
    way: LastWay | None = field.last_way
    key = (int(start), sdisc.tobytes())
    if tolerance <= 0.0 or way is None or field.cref is None or not field.cref > 0.0:
        return None
    if way.start != key or field.ref_start != key or not np.array_equal(sdisc, field.sdisc):
        return None
    if not field.costs_rose(graph, np.asarray(changed, dtype=np.int64)):
        return None
    cells, w, free, obst, cost = way.cells, field.w, graph[0], graph[1], graph[2]
    costs = _way_costs(cells, way.xi, start, w, free, obst, cost, field.fab, sdisc, field.gdisc, field.cc,
                       field.res)  # fmt: skip
    before = way.moves
    if before is None:
        before = _way_costs(cells, way.xi, start, w, field.free, field.obst, field.cost, field.fab, sdisc,
                            field.gdisc, field.cc, field.res)  # fmt: skip
    bad = np.flatnonzero(costs != before)  # the moves that changed since the way was planned
    if not len(bad):  # no move of the way changed: it costs what it did
        return _accept(field, way, cells, costs, 0, tolerance)
    if bad[0] < way.xi:  # changed among the start's pads
        return None
    ix, iy = cells % w, cells // w
    s = np.concatenate(([0.0], np.cumsum(np.where((np.diff(ix) != 0) & (np.diff(iy) != 0), SQRT2, 1.0))))
    s *= field.res
    # spans of changed moves further apart than their search boxes reach get a detour each, the last first
    # (the way before a span is still the old one while it is searched)
    cut = np.flatnonzero(s[bad[1:]] - s[bad[:-1] + 1] > 5.0 * DETOUR_MARGIN_M) + 1
    way_cells, expansions = cells, 0
    spans = np.split(bad, cut)
    # one span: the rest of the new way is the old way's moves, which cost what they did (a cost limit for
    # its detour); with more, the other spans' detours may cost less than the moves they replace
    rest = before if len(spans) == 1 else None
    for span in reversed(spans):
        i1, i2 = int(span[0]), int(span[-1]) + 1
        found = _detour_span(field, graph, cells, s, i1, i2, way.xi, sdisc, bounds_to, rest, tolerance)
        if found is None:
            return None
        ia, got, ib, n = found
        way_cells = np.concatenate((way_cells[:ia], got, way_cells[ib + 1 :]))
        expansions += n
    total = _way_costs(way_cells, way.xi, start, w, free, obst, cost, field.fab, sdisc, field.gdisc, field.cc,
                       field.res)  # fmt: skip
    if not np.isfinite(total).all():
        return None
    return _accept(field, way, way_cells, total, expansions, tolerance)


def _detour_span(
    field: Any, graph: tuple[np.ndarray, ...], cells: np.ndarray, s: np.ndarray, i1: int, i2: int, xi: int,
    sdisc: np.ndarray, bounds_to: Callable[[int], Any] | None, rest: np.ndarray | None, tolerance: float,
) -> tuple[int, np.ndarray, int, int] | None:  # fmt: skip
    """The detour round the changed moves i1 … i2 − 1 of the way ``cells`` (arc lengths ``s``): (a's index,
    the cells a … b, b's index, expansions), or None if neither margin's box holds one that can pass the
    bound. ``rest``: the cost of each move of the way, where the new way keeps every move outside this
    span's box and those cost what they did (one span of changes): then a detour a … b dearer than
    (1 + ``tolerance``) × C₀ less the moves kept would fail the bound, and the search never queues a cell
    past it (a failing detour ends early; the same detours pass, at the same cost). None: no limit."""
    w, h = field.w, field.h
    ix, iy = cells % w, cells // w
    expansions = 0
    for margin in (DETOUR_MARGIN_M, 2.0 * DETOUR_MARGIN_M):
        ia = max(xi, int(np.searchsorted(s, s[i1] - margin, side="right")) - 1)
        ib = min(len(cells) - 1, int(np.searchsorted(s, s[i2] + margin, side="left")))
        box = _box(ix[ia : ib + 1], iy[ia : ib + 1], math.ceil(margin / field.res), w, h)
        if (box[1] - box[0]) * (box[3] - box[2]) > DETOUR_MAX_BOX_CELLS:
            return None
        b = int(cells[ib])
        alt = bounds_to(b) if bounds_to is not None else None
        lm, sgn, const = alt if alt is not None else _NO_ALT
        limit = math.inf
        if rest is not None:  # (1 + 1e-9): a slack for rounding, not for the bound
            kept = float(rest[:ia].sum() + rest[ib:].sum())
            limit = (1.0 + tolerance) * float(field.cref) * (1.0 + 1e-9) - kept
        got, _, n = _window_astar(int(cells[ia]), b, box, w, h, graph[0], graph[1], graph[2], field.fab,
                                  sdisc, field.gdisc, field.cc, field.res, lm, sgn, const, DETOUR_BUDGET,
                                  limit)  # fmt: skip
        expansions += int(n)
        if len(got):
            return ia, got, ib, expansions
    return None


def _box(xs: np.ndarray, ys: np.ndarray, pad: int, w: int, h: int) -> np.ndarray:
    """x0, x1, y0, y1 of the cells (xs, ys) grown by ``pad`` cells, within the grid."""
    x0, x1 = max(0, int(xs.min()) - pad), min(w, int(xs.max()) + pad + 1)
    y0, y1 = max(0, int(ys.min()) - pad), min(h, int(ys.max()) + pad + 1)
    return np.array([x0, x1, y0, y1], dtype=np.int64)


def _accept(
    field: Any, way: LastWay, cells: np.ndarray, moves: np.ndarray, expansions: int, tolerance: float
) -> Detour | None:
    """The way ``cells`` (``moves``: the cost of each move) if its bound (module doc) is within
    1 + ``tolerance``: then the field's last way."""
    low, cost = float(field.cref), float(moves.sum())
    bound = cost / low
    if not bound <= 1.0 + tolerance:
        return None
    field.last_way = LastWay(cells, way.xi, way.start, moves)
    return Detour(cells, cost, low, bound, expansions)


_READY: list[bool] = []


def ready() -> None:
    """Load the compiled kernels once per process."""
    if _READY:
        return
    free = np.ones(9, dtype=bool)
    free.setflags(write=False)
    obst = np.zeros(9, dtype=bool)
    obst.setflags(write=False)
    for cost in (np.zeros(0), np.zeros(9)):
        cost.setflags(write=False)
        _way_costs(np.array([0, 4, 8], dtype=np.int64), 1, 0, 3, free, obst, cost, np.array([1.0, 0.0]),
                   np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, -1.0]), False, 1.0)  # fmt: skip
        disc = np.array([0.0, 0.0, -1.0])
        _window_astar(0, 8, np.array([0, 3, 0, 3], dtype=np.int64), 3, 3, free, obst, cost,
                      np.array([1.0, 0.0]), disc, disc, False, 1.0, *_NO_ALT, 100, np.inf)  # fmt: skip
    _READY.append(True)


__all__ = ["DETOUR_BUDGET", "DETOUR_MARGIN_M", "Detour", "LastWay", "detour", "ready"]
