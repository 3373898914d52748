"""The kinematic planner's 2-D heuristic field, settled lazily (numba): :class:`LazyGoalField`.

The holonomic-with-obstacles part of the Hybrid-A* heuristic (`gerona.planning.heuristics`) is the cost
from every heuristic cell to the goal on the heuristic graph. It is searched from the goal towards the
start (A* with the octile distance to the start cell, which is consistent on that graph: every edge is at
least its octile length), as reverse resumable A* (Silver 2005, "Cooperative pathfinding"): the first run
stops once the start cell is settled; a cell the kinematic search asks for later that is not settled yet
resumes the run until it is. A settled cell's cost is exact (consistency), so the cells the search does
not ask for are never settled: the work grows with the region the kinematic search explores, not with the
map nor with a fixed ellipse round start and goal. The run never settles a cell of f = g + octile·cell
beyond F = α·d(start) + β (``reach``, the bound of the eager field it replaces): past it, an unsettled
cell c gets F − octile(c, start)·cell (its optimal way leaves the settled set through an open cell of
f ≥ F) — the values of `gerona.planning.heuristics.goal_distance_field` with the same reach, cell by
cell, so plans are the same and only the time differs.

The values read by the search are already the heuristic (the field lowered by the cell diagonal, divided by
`~gerona.planning.heuristics.OCTILE_RATIO`, ≥ 0); unsettled cells read −1 (:data:`UNSETTLED`).
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.grid_heap import _pop_root, _push_or_lower, _sift_down, _sift_up
from gerona.planning.grid_search import _octile
from gerona.planning.heuristics import OCTILE_RATIO

Arr = np.ndarray
#: The value of a cell the field has not settled (every heuristic value is ≥ 0).
UNSETTLED = -1.0
_SQRT2 = math.sqrt(2.0)


@njit(cache=True, nogil=True)
def _settle(
    indptr: Arr, indices: Arr, data: Arr, width: int, cell_m: float, target: int, g: Arr, h: Arr, pos: Arr,
    hf: Arr, hg: Arr, hn: Arr, state: Arr, until: int, cap: float,
) -> None:  # fmt: skip
    """Resumes the A* of state = (open entries, settled cells) until cell ``until`` is settled (never for
    −1), the smallest f exceeds ``cap`` or the open list is empty. A settled cell u gets
    h[u] = max(g − cell·√2, 0) / OCTILE_RATIO (UNSETTLED before)."""
    size = int(state[0])
    tx, ty = target % width, target // width
    diag, inv = cell_m * 1.4142135623730951, 1.0 / OCTILE_RATIO
    settled = 0
    while size > 0 and (until < 0 or h[until] < 0.0):
        if hf[0] > cap:
            break
        gu, u = hg[0], hn[0]
        size = _pop_root(hf, hg, hn, pos, size)
        h[u] = max(gu - diag, 0.0) * inv
        settled += 1
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            g2 = gu + data[e]
            if g2 < g[v] and h[v] < 0.0:
                g[v] = g2
                h2 = _octile(v % width - tx, v // width - ty) * cell_m
                size = _push_or_lower(hf, hg, hn, pos, size, v, g2, h2)
    state[0] = size
    state[1] += settled


@njit(cache=True, nogil=True)
def _rekey(width: int, cell_m: float, target: int, hf: Arr, hg: Arr, hn: Arr, pos: Arr, size: int) -> None:
    """The open entries' f for a new ``target`` (g + octile to it), the heap rebuilt."""
    tx, ty = target % width, target // width
    for i in range(size):
        v = hn[i]
        hf[i] = hg[i] + _octile(v % width - tx, v // width - ty) * cell_m
    for i in range(size // 2 - 1, -1, -1):
        _sift_down(hf, hg, hn, pos, i, size)


class LazyGoalField:
    """The 2-D heuristic to the ``sources`` cells of a symmetric CSR ``graph`` (cells of ``cell_m``, node
    row·``width`` + column; :func:`~gerona.planning.heuristics.distance_graph` or
    :func:`~gerona.planning.heuristics.coarse_graph`), settled on demand towards ``start`` (a node index),
    at most to F = α·d(start) + β for ``reach`` = (α, β) (see the module doc).

    ``values`` is a memoryview of the values (``ndarray.data``: Python floats on indexing, the search's
    inner loop reads it as a list); :meth:`at` settles or bounds a cell that reads :data:`UNSETTLED`."""

    def __init__(
        self, graph: Any, width: int, cell_m: float, sources: np.ndarray, start: int,
        reach: tuple[float, float],
    ) -> None:  # fmt: skip
        n = graph.shape[0]
        self.graph, self.width, self.cell_m, self.start = graph, int(width), float(cell_m), int(start)
        self._csr = (graph.indptr, graph.indices, graph.data.astype(np.float64, copy=False))
        self.g = np.full(n, math.inf)
        self.h = np.full(n, UNSETTLED)
        self.pos = np.full(n, -1, dtype=np.int32)
        self.hf, self.hg, self.hn = np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
        #: (open entries, settled cells so far)
        self.state = np.zeros(2, dtype=np.int64)
        self._lock = threading.Lock()  # plans in two threads may share a kept field
        tx, ty = self.start % self.width, self.start // self.width
        size = 0
        for c in np.unique(np.asarray(sources, dtype=np.int64)):
            self.g[c] = 0.0
            self.hf[size] = _octile(float(c % self.width - tx), float(c // self.width - ty)) * self.cell_m
            self.hg[size], self.hn[size] = 0.0, c
            _sift_up(self.hf, self.hg, self.hn, self.pos, size)
            size += 1
        self.state[0] = size
        self.cap = math.inf
        self._run(self.start)
        if self.h[self.start] >= 0.0:
            self.cap = reach[0] * float(self.g[self.start]) + reach[1]
        self.values = self.h.data

    def _run(self, until: int) -> None:
        _settle(*self._csr, self.width, self.cell_m, self.start, self.g, self.h, self.pos, self.hf, self.hg,
                self.hn, self.state, int(until), self.cap)  # fmt: skip

    def retarget(self, start: int, reach: tuple[float, float]) -> None:
        """Settle towards another ``start`` (a replan to the same goal from elsewhere): the settled cells
        stay (their costs are exact whatever the target), the open list is keyed to the new start, and the
        bound F is that start's: α·d(start) + β."""
        with self._lock:
            if start == self.start:
                return
            self.start = int(start)
            _rekey(self.width, self.cell_m, self.start, self.hf, self.hg, self.hn, self.pos,
                   int(self.state[0]))  # fmt: skip
            self.cap = math.inf
            self._run(self.start)
            if self.h[self.start] >= 0.0:
                self.cap = reach[0] * float(self.g[self.start]) + reach[1]

    @property
    def settled(self) -> int:
        """The cells settled so far."""
        return int(self.state[1])

    def at(self, cell: int) -> float:
        """The heuristic value of ``cell``: exact once settled (resuming the run up to the bound F), the
        lower bound beyond F, inf where the goal cannot be reached."""
        v = self.h[cell]
        if v >= 0.0:
            return float(v)
        with self._lock:
            return self._settled_or_bound(cell)

    def _settled_or_bound(self, cell: int) -> float:
        v = self.h[cell]
        if v >= 0.0:
            return float(v)
        if self.state[0] > 0 and self.hf[0] <= self.cap:
            self._run(cell)
            v = self.h[cell]
            if v >= 0.0:
                return float(v)
        if self.state[0] == 0:  # every cell the goal reaches is settled
            return math.inf
        dx = abs(cell % self.width - self.start % self.width)
        dy = abs(cell // self.width - self.start // self.width)
        octile = max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy)
        bound = max(self.cap - octile * self.cell_m, 0.0)
        return max(bound - self.cell_m * _SQRT2, 0.0) / OCTILE_RATIO

    def full(self, shape: tuple[int, int]) -> np.ndarray:
        """Every cell's value as an array of ``shape`` (settling up to F first): the eager field."""
        with self._lock:
            self._run(-1)
        out = self.h.copy()
        todo = out < 0.0
        if self.state[0] == 0:
            out[todo] = math.inf
        else:
            cells = np.flatnonzero(todo)
            dx = np.abs(cells % self.width - self.start % self.width)
            dy = np.abs(cells // self.width - self.start // self.width)
            octile = np.maximum(dx, dy) + (_SQRT2 - 1.0) * np.minimum(dx, dy)
            bound = np.maximum(self.cap - octile * self.cell_m, 0.0)
            out[cells] = np.maximum(bound - self.cell_m * _SQRT2, 0.0) / OCTILE_RATIO
        return out.reshape(shape)


class FixedField:
    """A field computed in full (a goal map's), read as a :class:`LazyGoalField` is."""

    def __init__(self, field: np.ndarray) -> None:
        self.h = np.ascontiguousarray(field, dtype=np.float64).reshape(-1)
        self.width = int(field.shape[1])
        self.values = self.h.data

    def at(self, cell: int) -> float:
        return float(self.h[cell])


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the kernel once per process, for both index types of scipy's CSR graphs (see
    `gerona.planning.grid_search.ready`)."""
    if _READY:
        return
    from scipy.sparse import csr_matrix

    for itype in (np.int32, np.int64):
        graph = csr_matrix((np.ones(2), np.array([1, 0], itype), np.array([0, 1, 2], itype)), shape=(2, 2))
        graph.indices, graph.indptr = graph.indices.astype(itype), graph.indptr.astype(itype)
        field = LazyGoalField(graph, 2, 1.0, np.array([0]), 1, (1.5, 1.0))
        field.at(0)
        field.retarget(0, (1.5, 1.0))
    _READY.append(True)


__all__ = ["UNSETTLED", "FixedField", "LazyGoalField", "ready"]
