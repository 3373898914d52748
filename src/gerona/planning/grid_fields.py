"""Cost fields over grids (numba): the landmark fields of the grid planner's heuristic and the bounded
2-D field of the kinematic planner's heuristic. The heap is `gerona.planning.grid_search`'s."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from gerona.planning.grid_heap import _push_or_lower
from gerona.planning.grid_search import _EMPTY_F8, DX, DY, SQRT2, _octile, _pop_root, _sift_up


@njit(cache=True, nogil=True)
def _field(
    w: int, h: int, res: float, passable: np.ndarray, factor: np.ndarray, corner_cutting: bool,
    backward: bool, source: int, out: np.ndarray, pos: np.ndarray, hf: np.ndarray, hg: np.ndarray,
    hn: np.ndarray,
) -> None:  # fmt: skip
    """Dijkstra over ``passable`` cells: the cost from ``source`` to every cell (a move costs its length ×
    the factor of the cell entered), or with ``backward`` from every cell to ``source``, into ``out``
    (inf where unreached). The heap arrays must hold every cell."""
    has_factor = factor.shape[0] > 0
    g = np.full(w * h, np.inf)
    g[source] = 0.0
    hf[0], hg[0], hn[0] = 0.0, 0.0, source
    pos[source] = 0
    size = 1
    while size > 0:
        gu, u = hg[0], hn[0]
        size = _pop_root(hf, hg, hn, pos, size)
        out[u] = gu
        ux, uy = u % w, u // w
        fu = factor[u] if has_factor else 1.0
        for k in range(8):
            vx, vy = ux + DX[k], uy + DY[k]
            if vx < 0 or vy < 0 or vx >= w or vy >= h:
                continue
            v = vy * w + vx
            if not passable[v]:
                continue
            step = res
            if k >= 4:
                if not corner_cutting and (not passable[uy * w + vx] or not passable[vy * w + ux]):
                    continue
                step = SQRT2 * res
            if has_factor:
                step *= fu if backward else factor[v]
            g2 = gu + step
            if g2 < g[v]:
                g[v] = g2
                i = pos[v]
                if i < 0:
                    i = size
                    size += 1
                hf[i], hg[i], hn[i] = g2, g2, v
                _sift_up(hf, hg, hn, pos, i)



class Landmarks:
    """Cost fields from and to a few landmark cells (ALT: A*, landmarks and the triangle inequality;
    Goldberg & Harrelson 2005) on the passable cells of a layer: F_L(x) = d(L → x), B_L(x) = d(x → L),
    with the planner's directed move cost. By the triangle inequality, for any cell v and target set E,
    d(v → E) ≥ max_L max(min_E F_L − F_L(v), B_L(v) − max_E B_L) and d(E → v) ≥ max_L max(F_L(v) −
    max_E F_L, min_E B_L − B_L(v)): admissible, consistent heuristics — on this graph and on any with the
    same or fewer passable cells and the same or higher move costs (obstacles marked later). Landmarks: the
    passable cell farthest from the grid's centre, then each time the cell farthest (in cost from the
    landmarks) from the ones chosen. The bound is lowered by the fields' rounding; 16 bytes per cell and
    landmark.
    """

    def __init__(
        self, passable: np.ndarray, factor: np.ndarray | None, corner_cutting: bool, res: float, count: int
    ) -> None:
        h, w = passable.shape
        flat = np.ascontiguousarray(passable).reshape(-1)
        fac = np.ascontiguousarray(factor, dtype=np.float64).reshape(-1) if factor is not None else _EMPTY_F8
        n = h * w
        pos = np.full(n, -1, dtype=np.int32)
        hf, hg, hn = np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
        yy, xx = np.divmod(np.flatnonzero(flat), w)
        cells = yy * w + xx
        far = np.abs(xx - 0.5 * w) + np.abs(yy - 0.5 * h)
        self.cells: list[int] = []
        count = count if len(cells) else 0
        #: (cells, 2k): columns F_0 … F_{k−1}, B_0 … B_{k−1} (a cell's bounds lie in one cache line)
        self.fields = np.empty((n, 2 * count)) if count else np.zeros((0, 1))
        row = np.empty(n)
        nearest = np.full(len(cells), np.inf)
        pick = int(cells[int(np.argmax(far))]) if len(cells) else -1
        for k in range(count):
            self.cells.append(pick)
            row[:] = np.inf
            _field(w, h, res, flat, fac, corner_cutting, True, pick, row, pos, hf, hg, hn)
            self.fields[:, count + k] = row
            row[:] = np.inf
            _field(w, h, res, flat, fac, corner_cutting, False, pick, row, pos, hf, hg, hn)
            self.fields[:, k] = row
            d = row[cells]
            nearest = np.minimum(nearest, np.where(np.isfinite(d), d, -1.0))
            pick = int(cells[int(np.argmax(nearest))])
        top = self.fields[np.isfinite(self.fields)]
        #: the rounding allowance of the fields (m)
        self.tolerance = 1e3 * float(np.spacing(top.max())) if top.size else 0.0

    def bounds(
        self, targets: np.ndarray, to_targets: bool, offsets: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The kernel's (fields, signs, constants) of the bound on d(v → X) (``to_targets``) or d(X → v)
        where every way between X and the landmarks' graph passes one of the flat ``targets`` (passable
        cells of that graph) and costs at least ``offsets`` (per target, m; default 0) between it and X.
        None without landmarks or targets."""
        if not len(self.cells) or not len(targets):
            return None
        k = len(self.cells)
        o = np.zeros(len(targets)) if offsets is None else np.asarray(offsets, dtype=np.float64)
        d = self.fields[targets].T
        f, b = d[:k], d[k:]
        one = np.ones(k)
        with np.errstate(invalid="ignore"):
            if to_targets:  # min_E (F + o) − F(v); B(v) − max_E (B − o)
                sgn = np.concatenate((-one, one))
                const = np.concatenate(((f + o).min(axis=1), -(b - o).max(axis=1)))
            else:  # F(v) − max_E (F − o); min_E (B + o) − B(v)
                sgn = np.concatenate((one, -one))
                const = np.concatenate((-(f - o).max(axis=1), (b + o).min(axis=1)))
        return self.fields, sgn, np.append(const, self.tolerance)


@njit(cache=True, nogil=True)
def _csr_field(
    indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, width: int, cell_m: float,
    sources: np.ndarray, target: int, alpha: float, beta: float, out: np.ndarray,
) -> float:  # fmt: skip
    """A* on a symmetric CSR graph of grid cells (node row·``width`` + column, edges no shorter than the
    octile distance × ``cell_m``) from ``sources`` towards ``target``: exact distances into ``out`` for the
    cells settled before the smallest f = g + octile(·, target)·cell exceeds F = α·d(target) + β, and
    F − octile·cell (a lower bound: an unsettled cell has g + h ≥ F) for the others. Returns F (inf if the
    target was not reached: then every reachable cell is exact, the rest inf)."""
    n = indptr.shape[0] - 1
    tx, ty = target % width, target // width
    g = np.full(n, np.inf)
    pos = np.full(n, -1, dtype=np.int32)
    hf, hg, hn = np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
    size = 0
    for j in range(sources.shape[0]):
        c = sources[j]
        if g[c] == 0.0:
            continue
        g[c] = 0.0
        hf[size] = _octile(c % width - tx, c // width - ty) * cell_m
        hg[size], hn[size] = 0.0, c
        _sift_up(hf, hg, hn, pos, size)
        size += 1
    limit = np.inf
    while size > 0:
        if hf[0] > limit:
            break
        gu, u = hg[0], hn[0]
        size = _pop_root(hf, hg, hn, pos, size)
        out[u] = gu
        if u == target:
            limit = alpha * gu + beta
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            g2 = gu + data[e]
            if g2 < g[v] and out[v] == np.inf:
                g[v] = g2
                h2 = _octile(v % width - tx, v // width - ty) * cell_m
                size = _push_or_lower(hf, hg, hn, pos, size, v, g2, h2)
    if size > 0:
        for c in range(n):
            if out[c] == np.inf:
                out[c] = max(limit - _octile(c % width - tx, c // width - ty) * cell_m, 0.0)
    return limit


def bounded_field(
    graph: Any, width: int, cell_m: float, sources: np.ndarray, target: int, alpha: float, beta: float
) -> tuple[np.ndarray, float]:
    """(distances of a symmetric CSR ``graph`` of grid cells from the ``sources`` cells, the bound F):
    exact where the search towards ``target`` settled them, a lower bound beyond (see `_csr_field`)."""
    out = np.full(graph.shape[0], np.inf)
    # the graph's index arrays as they are (int32 below 2³¹ entries): a conversion to int64 copied the
    # ≈ 3 M edges of a warehouse heuristic graph on every plan
    limit = _csr_field(
        graph.indptr, graph.indices, graph.data.astype(np.float64, copy=False), int(width), float(cell_m),
        np.asarray(sources, dtype=np.int64), int(target), float(alpha), float(beta), out,
    )  # fmt: skip
    return out, float(limit)


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the kernels of the landmark fields and the bounded field once per process (see
    `gerona.planning.grid_search.ready`): with and without a cost factor, every corner rule."""
    if _READY:
        return
    from scipy.sparse import csr_matrix

    free = np.ones((3, 3), bool)
    for factor in (None, np.ones((3, 3))):
        Landmarks(free, factor, False, 1.0, 1)
    for itype in (np.int32, np.int64):  # scipy's index type: int32 below 2³¹ entries
        graph = csr_matrix((np.ones(2), np.array([1, 0], itype), np.array([0, 1, 2], itype)), shape=(2, 2))
        graph.indices, graph.indptr = graph.indices.astype(itype), graph.indptr.astype(itype)
        bounded_field(graph, 2, 1.0, np.array([0]), 1, 1.5, 1.0)
    _READY.append(True)
