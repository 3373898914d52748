"""Compiled searches on 8-connected grids (numba): the exact A* of the grid planner.

:class:`GridSearch` is one A* / Dijkstra run over the cells of a grid, on flat arrays (cell iy·W + ix):

* moves to the 8 neighbours cost their length (1 or √2 cells × ``res``) × ``factor`` of the cell entered
  (1 without a factor array); a cell is passable where ``free`` is True; without ``corner_cutting`` a
  diagonal move needs both orthogonal neighbours passable;
* *pads*: lethal (not free) cells that are not obstacles, within a disc round the start or the goal, are
  passable under one rule each — a start pad is entered only from the start or another start pad, a goal
  pad is left only into another goal pad (a robot by a wall can leave it and arrive by one; the shortest
  way between two other cells never runs through them, so a distance to the goal does not depend on the
  start);
* ``reverse`` searches from the goal cells towards the start (the distances to the goal: each move costs
  the factor of the cell it enters in the driving direction, the cell the search comes from);
* the heuristic is max(octile distance to a centre cell − slack, a cached field) × its scale: the octile
  distance is the exact 8-connected distance on an empty grid, so with factors ≥ 1 it is consistent; a
  field from an earlier search (:class:`FieldHint`) may be inconsistent, so a cell whose cost drops after
  it was expanded is expanded again (A* stays exact with any admissible heuristic);
* f is rounded to 2⁻³⁰ m and ties go to the larger g (the deeper node): among the many equally short
  ways of open space (octile distances tie), the search follows one instead of expanding them all;
* the search runs in chunks of expansions so that the caller can check its time budget between them.

Memory: the cost-to-come (float64), the move into each cell and a settled flag (one byte each), plus a
binary heap that grows as needed — about 10 bytes per cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.grid_heap import (
    _INV_QUANTUM,
    F_QUANTUM,
    _grow,
    _note_box,
    _pop_root,
    _quantum,
    _sift_up,
)

#: The kernels' arrays (numba compiles a kernel for the dtypes it is called with).
Arr = np.ndarray
SQRT2 = math.sqrt(2.0)
#: The 8 moves (dx, dy) in cells, straight first (as `gerona.planning.grid_astar.MOVES`).
DX = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
DY = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
_EMPTY_F8 = np.zeros(0, dtype=np.float64)
_EMPTY_U1 = np.zeros(0, dtype=np.uint8)

#: An expanded cell is expanded again only if its cost drops by more than this (m): rounding of a
#: heuristic (≈ 1e-12 m) must not set off a wave of re-expansions.
REOPEN_M = 1e-9
#: Kernel states.
RUNNING, FOUND, EXHAUSTED, LIMIT = 0, 1, 2, 3
#: The arrays (g, came, closed, pos) of the last released search, per cell count (`GridSearch.release`).
_SPARE: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}


@njit(cache=True, nogil=True)
def _octile(ax: float, ay: float) -> float:
    ax, ay = abs(ax), abs(ay)
    return max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)


@njit(cache=True, nogil=True)
def _seed(hf: Arr, hg: Arr, hn: Arr, pos: Arr, g: Arr, cells: Arr, fvals: Arr) -> int:
    """The sources at cost 0 with their f values (the heap is empty and large enough)."""
    size = 0
    for j in range(cells.shape[0]):
        c = cells[j]
        g[c] = 0.0
        hf[size], hg[size], hn[size] = fvals[j], 0.0, c
        _sift_up(hf, hg, hn, pos, size)
        size += 1
    return size


@njit(cache=True, nogil=True)
def _in_disc(ix: int, iy: int, d: np.ndarray) -> bool:
    """Cell centre within the disc d = (cx, cy, r²) (continuous cell coordinates)."""
    ex, ey = ix + 0.5 - d[0], iy + 0.5 - d[1]
    return ex * ex + ey * ey <= d[2]


@njit(cache=True, nogil=True)
def _kind(c: int, w: int, free: Arr, obst: Arr, sdisc: Arr, gdisc: Arr) -> int:
    """0 passable, 1 blocked, 2 start pad, 3 goal pad, 4 both pads."""
    if free[c]:
        return 0
    if obst[c]:
        return 1
    ix, iy = c % w, c // w
    s = sdisc[2] >= 0.0 and _in_disc(ix, iy, sdisc)
    g = gdisc[2] >= 0.0 and _in_disc(ix, iy, gdisc)
    if s and g:
        return 4
    if s:
        return 2
    if g:
        return 3
    return 1


@njit(cache=True, nogil=True)
def _corners_free(ux: int, uy: int, vx: int, vy: int, w: int, free: Arr, obst: Arr, sdisc: Arr, gdisc: Arr,
                  pads: bool) -> bool:  # fmt: skip
    """Both orthogonal neighbours of the diagonal move u → v are passable (free, or a pad): the corner rule
    without corner cutting."""
    c1, c2 = uy * w + vx, vy * w + ux
    if not free[c1] and (not pads or _kind(c1, w, free, obst, sdisc, gdisc) == 1):
        return False
    return bool(free[c2] or (pads and _kind(c2, w, free, obst, sdisc, gdisc) != 1))


@njit(cache=True, nogil=True)
def _pads_allow(a: int, ka: int, kb: int, start: int) -> bool:
    """The pad rules on the driving move a → b of kinds ``ka``, ``kb`` (`_kind`): a start pad is entered
    only from the start or another start pad, a goal pad left only into another goal pad."""
    if (kb == 2 or kb == 4) and not (ka == 2 or ka == 4 or a == start):
        return False
    return not ((ka == 3 or ka == 4) and not (kb == 3 or kb == 4))


@njit(cache=True, nogil=True)
def _first_h(
    v: int, vx: int, vy: int, kv: int, hc: Arr, hfield: Arr, hclosed: Arr, hfc: Arr, hlo: Arr, hhi: Arr,
    lm: Arr, lo: Arr, hi: Arr,
) -> float:  # fmt: skip
    """The heuristic of a cell queued for the first time: max(octile − slack, the hint, landmark bounds)
    (the module doc); inf where the target cannot be reached from it."""
    hv = 0.0
    if hc[3] > 0.0:
        ax, ay = abs(vx - hc[0]), abs(vy - hc[1])
        hv = max(max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay) - hc[2], 0.0) * hc[3]
    if kv != 0:
        return hv
    hint = hfield.shape[0] > 0
    if hint and hclosed[v]:  # exact on a layer of no higher costs: above the landmark bound (of an older one)
        return max(hv, hfield[v])
    if hint:
        hv = max(hv, _hint(v, vx, vy, hfield, hclosed, hfc, lm, hlo, hhi))
    if lm.shape[0] > 0:
        hv = max(hv, _alt(v, lm, lo, hi))
    return hv


@njit(cache=True, nogil=True)
def _search(
    w: int, h: int, free: Arr, obst: Arr, factor: Arr, fab: Arr, sdisc: Arr, gdisc: Arr, start: int,
    corner_cutting: bool, reverse: bool, hc: Arr, hfield: Arr, hclosed: Arr, hfc: Arr, hlo: Arr, hhi: Arr,
    lm: Arr, lo: Arr, hi: Arr, target: int, tmask: Arr, need: int, flimit: float,
    g: Arr, came: Arr, closed: Arr, pos: Arr, hf: Arr, hg: Arr, hn: Arr, state: Arr, found: Arr, budget: int,
) -> tuple[Arr, Arr, Arr]:  # fmt: skip
    """Expands up to ``budget`` cells; ``state`` = [heap size, expansions, found count, status, and the
    box x0, x1, y0, y1 of the expanded cells]. An indexed binary heap (``pos``: each cell's heap slot, −1
    when not in it): a cell whose cost drops while queued moves up instead of being queued twice. The moves
    out of an expanded cell are inlined here (a kernel call per expansion cost a fifth of the search)."""
    size, expanded, nfound = state[0], state[1], state[2]
    status = RUNNING
    stop = expanded + budget
    has_factor = factor.shape[0] > 0
    fa, fb, res = fab[0], fab[1], hc[4]
    pads = sdisc[2] >= 0.0 or gdisc[2] >= 0.0
    single = tmask.shape[0] == 0
    while True:
        if size == 0 or expanded >= stop or hf[0] > flimit:
            status = EXHAUSTED if size == 0 else (RUNNING if expanded >= stop else LIMIT)
            break
        gu, u = hg[0], hn[0]
        size = _pop_root(hf, hg, hn, pos, size)
        closed[u] = 1
        expanded += 1
        ux, uy = u % w, u // w
        _note_box(state, ux, uy)
        if nfound < need and ((u == target) if single else (tmask[u] != 0)):
            found[nfound] = u
            nfound += 1
            if nfound >= need:
                status = FOUND
                break
        if size + 8 > hf.shape[0]:
            hf, hg, hn = _grow(hf, hg, hn, size)
        ku = 0 if free[u] else _kind(u, w, free, obst, sdisc, gdisc)
        fu = fa + fb * factor[u] if has_factor else 1.0
        for k in range(8):
            vx, vy = ux + DX[k], uy + DY[k]
            if vx < 0 or vy < 0 or vx >= w or vy >= h:
                continue
            v = vy * w + vx
            kv = 0
            if not free[v]:
                if not pads:
                    continue
                kv = _kind(v, w, free, obst, sdisc, gdisc)
                if kv == 1:
                    continue
            if kv or ku:  # the pad rules, on the move a → b in the driving direction
                a, ka, kb = (v, kv, ku) if reverse else (u, ku, kv)
                if not _pads_allow(a, ka, kb, start):
                    continue
            step = SQRT2 * res if k >= 4 else res
            if has_factor:
                step *= fu if reverse else fa + fb * factor[v]
            g2 = gu + step
            if not (g2 < g[v] and (not closed[v] or g2 < g[v] - REOPEN_M)):
                continue
            # the corner rule only for a move that would improve (most do not: fewer loads per expansion)
            cut = corner_cutting or k < 4
            if not cut and not _corners_free(ux, uy, vx, vy, w, free, obst, sdisc, gdisc, pads):
                continue
            g[v] = g2
            came[v] = k
            i = pos[v]
            if i < 0:
                hv = _first_h(v, vx, vy, kv, hc, hfield, hclosed, hfc, hlo, hhi, lm, lo, hi)
                if hv == np.inf:
                    continue  # the target cannot be reached from v
                i = size
                size += 1
                hf[i] = _quantum(g2 + hv)
            else:
                hf[i] = _quantum(hf[i] + (g2 - hg[i]))  # same heuristic, lower cost
            hg[i], hn[i] = g2, v
            _sift_up(hf, hg, hn, pos, i)
    state[0], state[1], state[2], state[3] = size, expanded, nfound, status
    return hf, hg, hn


@njit(cache=True, nogil=True)
def _alt(c: int, lm: Arr, sgn: Arr, const: Arr) -> float:
    """The landmark bound (`Landmarks.bounds`): max over columns r of sgn_r·field_r(c) + const_r (a term
    that is undefined, inf − inf, gives none), less the fields' rounding const[-1]; inf where the target
    set cannot be reached."""
    best = 0.0
    k = lm.shape[1]
    for r in range(k):  # a cell's fields lie side by side (one cache line); NaN (inf − inf) compares false
        t = sgn[r] * lm[c, r] + const[r]
        if t > best:
            best = t
    return max(best - const[k], 0.0)


@njit(cache=True, nogil=True)
def _hint(
    c: int, cx: float, cy: float, hfield: Arr, hclosed: Arr, hfc: Arr, lm: Arr, hlo: Arr, hhi: Arr
) -> float:
    """`FieldHint`: the exact cost of a settled cell, else the bound cost − the hint search's heuristic."""
    if hclosed[c]:
        return hfield[c]
    h = _octile(cx - hfc[1], cy - hfc[2]) * hfc[3]
    if hlo.shape[0] > 0:
        h = max(h, _alt(c, lm, hlo, hhi))
    return hfc[0] - h


@njit(cache=True, nogil=True)
def _trace(came: Arr, cell: int, w: int, limit: int) -> Arr:
    """Cells from ``cell`` back along the moves into each (to a cell without one)."""
    out = np.empty(limit, dtype=np.int64)
    n = 0
    c = cell
    while True:
        out[n] = c
        n += 1
        k = came[c]
        if k < 0 or n >= limit:
            break
        c = c - (DY[k] * w + DX[k])
    return out[:n]


@dataclass(frozen=True)
class CostFactor:
    """The move cost factor 1 + ``weight`` · ``cost`` of a cost layer's cells, evaluated where it is read
    (``factor[index]``): a layer updated in a window needs no new array of the grid's size."""

    cost: np.ndarray
    weight: float

    def __getitem__(self, index: Any) -> Any:
        return 1.0 + self.weight * np.asarray(self.cost)[index]

    def array(self) -> np.ndarray:
        """The factor of every cell."""
        return 1.0 + self.weight * np.asarray(self.cost)


def _factor_args(factor: np.ndarray | CostFactor | None) -> tuple[np.ndarray, np.ndarray]:
    """(flat array, (a, b)) of the kernels: the factor of cell c is a + b · array[c]."""
    if factor is None:
        return _EMPTY_F8, np.array([1.0, 0.0])
    if isinstance(factor, CostFactor):
        flat = np.ascontiguousarray(factor.cost, dtype=np.float64).reshape(-1)
        return flat, np.array([1.0, float(factor.weight)])
    return np.ascontiguousarray(factor, dtype=np.float64).reshape(-1), np.array([0.0, 1.0])


@dataclass(frozen=True)
class FieldHint:
    """What an earlier reverse search to the same goal cells knows, as a heuristic of a later one on a
    layer whose move costs are no lower: the exact cost to the goal of its settled cells (``g`` where
    ``closed``), and for the others the bound ``cost − h(cell)`` with h that search's heuristic (octile to
    its start × scale, and its landmark bounds ``alt``): it stopped at f = ``cost``, so an unsettled cell
    has g + h ≥ cost."""

    g: np.ndarray
    closed: np.ndarray
    cost: float
    start: tuple[int, int]
    scale: float
    alt: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None


class GridSearch:
    """One search over a grid's cells (see the module doc). Build, then :meth:`run` until it returns a
    status other than ``RUNNING``.

    Args:
        free: (h, w) bool, passable cells.
        obstacles: (h, w) bool, cells that are never pads (None: no pads).
        sources: flat cell indices the search starts from (cost 0).
        target: one flat cell index to reach, or ``target_mask`` ((h, w) bool) and ``need`` cells of it.
        res: move length of one cell (m); ``factor``: (h, w) float multipliers ≥ 1 of the cell entered, or
            a `CostFactor` (1 + weight · cost, evaluated by the kernel: no array of the grid's size).
        start_disc / goal_disc: (x, y, r) in continuous cell coordinates of the pads (None: none); the
            start cell (``start``) may enter a start pad.
        heuristic: (centre x, centre y, slack) in cells of the octile term, or None (Dijkstra).
        hint: a `FieldHint` from an earlier search (its scale must match ``res``).
        alt: (fields, signs, constants) of `Landmarks.bounds` for the target set (cells that are not
            pads).
        limit: stop (``LIMIT``) once the smallest f exceeds this.
    """

    def __init__(
        self,
        free: np.ndarray,
        sources: np.ndarray,
        *,
        res: float,
        obstacles: np.ndarray | None = None,
        factor: np.ndarray | None = None,
        corner_cutting: bool = False,
        reverse: bool = False,
        start: int = -1,
        start_disc: tuple[float, float, float] | None = None,
        goal_disc: tuple[float, float, float] | None = None,
        target: int = -1,
        target_mask: np.ndarray | None = None,
        need: int = 1,
        heuristic: tuple[float, float, float] | None = None,
        hint: FieldHint | None = None,
        alt: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        limit: float = math.inf,
    ) -> None:
        self.shape = free.shape
        self.h, self.w = free.shape
        n = self.h * self.w
        self.free = np.ascontiguousarray(free).reshape(-1)
        self.obst = (
            np.ascontiguousarray(obstacles).reshape(-1) if obstacles is not None else np.ones(n, dtype=bool)
        )
        self.factor, self.fab = _factor_args(factor)

        def disc(d: tuple[float, float, float] | None) -> np.ndarray:
            return np.array([d[0], d[1], d[2] ** 2 + 1e-9]) if d is not None else np.array([0.0, 0.0, -1.0])

        self.sdisc, self.gdisc = disc(start_disc), disc(goal_disc)
        self.start, self.corner_cutting, self.reverse = int(start), bool(corner_cutting), bool(reverse)
        hx, hy, slack = heuristic if heuristic is not None else (0.0, 0.0, 0.0)
        self.hc = np.array([hx, hy, slack, res if heuristic is not None else 0.0, res])
        self.lm, self.lo, self.hi = np.zeros((0, 1)), _EMPTY_F8, _EMPTY_F8
        if alt is not None:
            self.lm, self.lo, self.hi = alt
        self.hlo, self.hhi = _EMPTY_F8, _EMPTY_F8
        if hint is not None:
            self.hfield, self.hclosed = hint.g.reshape(-1), hint.closed.reshape(-1)
            self.hfc = np.array([hint.cost, hint.start[0], hint.start[1], hint.scale])
            if hint.alt is not None:
                if alt is None or hint.alt[0] is not alt[0]:
                    raise ValueError("a hint's landmark bounds need the same landmark fields")
                self.hlo, self.hhi = hint.alt[1], hint.alt[2]
        else:
            self.hfield, self.hclosed, self.hfc = _EMPTY_F8, _EMPTY_U1, np.zeros(4)
        self.target = int(target)
        self.tmask = _EMPTY_U1
        if target_mask is not None:
            self.tmask = np.ascontiguousarray(target_mask, dtype=np.uint8).reshape(-1)
        self.need, self.limit = int(need), float(limit)
        spare = _SPARE.pop(n, None)
        if spare is not None:  # a finished search's arrays, reset where it touched them
            self.g, self.came, self.closed, self.pos = spare
        else:
            self.g = np.full(n, np.inf)
            self.came = np.full(n, -1, dtype=np.int8)
            self.closed = np.zeros(n, dtype=np.uint8)
            self.pos = np.full(n, -1, dtype=np.int32)
        src = np.unique(np.asarray(sources, dtype=np.int64))
        self._sources = src
        cap = max(4096, 2 * len(src))
        self.hf, self.hg, self.hn = np.empty(cap), np.empty(cap), np.empty(cap, dtype=np.int64)
        self.state = np.array([0, 0, 0, RUNNING, self.w, 0, self.h, 0], dtype=np.int64)
        self.found = np.empty(max(1, self.need), dtype=np.int64)
        hv = np.array([self._h(int(c)) for c in src])
        src = src[np.isfinite(hv)]  # sources that cannot reach the target
        fvals = np.floor(hv[np.isfinite(hv)] * _INV_QUANTUM + 0.5) * F_QUANTUM
        self.state[0] = _seed(self.hf, self.hg, self.hn, self.pos, self.g, src, fvals)

    def _h(self, c: int) -> float:
        """The heuristic of cell ``c`` (as the kernel's)."""
        x, y = c % self.w, c // self.w
        hv = 0.0
        if self.hc[3] > 0:
            hv = max(float(_octile(x - self.hc[0], y - self.hc[1])) - self.hc[2], 0.0) * self.hc[3]
        if len(self.hfield) and self.free[c]:
            hint = _hint(c, x, y, self.hfield, self.hclosed, self.hfc, self.lm, self.hlo, self.hhi)
            hv = max(hv, float(hint))
        if len(self.lm) and self.free[c]:
            hv = max(hv, float(_alt(c, self.lm, self.lo, self.hi)))
        return hv

    @property
    def expansions(self) -> int:
        return int(self.state[1])

    @property
    def status(self) -> int:
        return int(self.state[3])

    @property
    def found_cells(self) -> np.ndarray:
        return self.found[: int(self.state[2])]

    def run(self, budget: int = 1 << 62) -> int:
        """Expand up to ``budget`` more cells; the status (``RUNNING`` if the budget ran out first)."""
        if self.state[3] != RUNNING:
            return int(self.state[3])
        self.hf, self.hg, self.hn = _search(
            self.w, self.h, self.free, self.obst, self.factor, self.fab, self.sdisc, self.gdisc, self.start,
            self.corner_cutting, self.reverse, self.hc, self.hfield, self.hclosed, self.hfc, self.hlo,
            self.hhi, self.lm, self.lo, self.hi, self.target,
            self.tmask, self.need, self.limit, self.g, self.came, self.closed, self.pos, self.hf, self.hg,
            self.hn,
            self.state, self.found, int(budget),
        )  # fmt: skip
        return int(self.state[3])

    def path_to(self, cell: int) -> np.ndarray:
        """Flat cells of the best way found: sources → ``cell`` (forward), ``cell`` → sources (reverse)."""
        cells = _trace(self.came, int(cell), self.w, self.h * self.w + 1)
        return cells if self.reverse else cells[::-1].copy()

    def extend(self, limit: float) -> int:
        """Go on after the target was found, settling every cell of f ≤ ``limit`` (for a `FieldHint` with a
        margin); the status (``LIMIT`` or ``EXHAUSTED``, ``RUNNING`` if the budget ran out)."""
        if self.state[3] == FOUND:
            self.state[3] = RUNNING
        self.limit = float(limit)
        return self.run()

    def front(self) -> float:
        """The smallest f in the open list (inf when it is empty): every unsettled cell has f ≥ this."""
        return float(self.hf[0]) if self.state[0] > 0 else math.inf

    def hint(self, start_cell: tuple[int, int]) -> FieldHint:
        """The `FieldHint` of this reverse search (stopped) for later searches to the same goal."""
        alt = (self.lm, self.lo, self.hi) if len(self.lo) else None
        return FieldHint(self.g, self.closed, self.front(), start_cell, float(self.hc[4]), alt)

    def release(self) -> None:
        """Hand this search's arrays to the next search of a grid of the same size, reset to their initial
        values where this one touched them (the box of its expanded cells and a cell round it, and its
        sources): a search on a big map then costs what it explores, not a fill of the map's arrays. The
        search (its ``g``, paths) must not be used afterwards; a search whose field a `FieldHint` keeps is
        never released."""
        h, w = self.shape
        x0, x1, y0, y1 = (int(v) for v in self.state[4:8])
        views = [a.reshape(h, w) for a in (self.g, self.came, self.closed, self.pos)]
        if x1 > x0:
            bx0, bx1, by0, by1 = max(0, x0 - 1), min(w, x1 + 1), max(0, y0 - 1), min(h, y1 + 1)
            for view, value in zip(views, (np.inf, -1, 0, -1), strict=True):
                view[by0:by1, bx0:bx1] = value
        src = self._sources
        self.g[src], self.came[src], self.closed[src], self.pos[src] = np.inf, -1, 0, -1
        self.state[3] = EXHAUSTED
        _SPARE[h * w] = (self.g, self.came, self.closed, self.pos)
        self.g = self.g[:0]

    def settled_box(self) -> tuple[int, int, int, int]:
        """(x0, x1, y0, y1): the bounding box of the expanded cells."""
        x0, x1, y0, y1 = (int(v) for v in self.state[4:8])
        return (x0, x1, y0, y1) if x1 > x0 else (0, 0, 0, 0)


_READY: list[bool] = []


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def ready() -> None:
    """Load (or compile, in a fresh clone) every signature of the kernels a plan calls, once per process
    (numba's start-up and the cached machine code: 0.3 s on an idle machine, seconds under load), so that
    a plan's time budget counts its search, not that. The signatures differ by the arrays' types: a
    layer's obstacles and costs are read-only, an inflated grid's obstacles and a factor array are not;
    with and without pads, a hint and landmark bounds, to one cell or a mask of goal cells."""
    if _READY:
        return
    free = np.ones((3, 3), bool)
    fields = np.zeros((9, 2))
    marks = (fields, np.array([1.0, -1.0]), np.array([0.0, 0.0, 0.0]))
    for obstacles in (_readonly(np.zeros((3, 3), bool)), np.zeros((3, 3), bool)):
        for factor in (None, CostFactor(_readonly(np.zeros((3, 3))), 1.0), np.ones((3, 3))):
            common: dict[str, Any] = {"res": 1.0, "obstacles": obstacles, "factor": factor,
                                      "heuristic": (2, 2, 0)}  # fmt: skip
            search = GridSearch(free, np.array([0]), target=8, start_disc=(0.5, 0.5, 0.7), alt=marks,
                                **common)  # fmt: skip
            search.run()
            search.path_to(8)
            hint = search.hint((0, 0))
            GridSearch(free, np.array([8]), target_mask=free, hint=hint, alt=marks, **common).run()
            search.release()
    _READY.append(True)
