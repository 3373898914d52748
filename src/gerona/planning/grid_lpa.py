"""The compiled kernels of `gerona.planning.grid_repair` (numba): the moves of the field's graph, its
heuristic, the indexed heap's extra operations, the run (expansions of overconsistent cells), the update of
the field to a changed graph (invalidation along the ``gcame`` tree, rhs anew), the start's pads (exits) and
the trace of the way to the goal. The heap is `gerona.planning.grid_heap` (ties to the larger rhs)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.grid_heap import _grow, _note_box, _pop_root, _quantum, _remove, _sift_down, _sift_up
from gerona.planning.grid_search import (
    DX,
    DY,
    EXHAUSTED,
    FOUND,
    REOPEN_M,
    RUNNING,
    SQRT2,
    _alt,
    _corners_free,
    _kind,
    _octile,
    _pads_allow,
)

#: The move opposite to each of `gerona.planning.grid_search.DX`/``DY``.
OPP = np.array([1, 0, 3, 2, 7, 6, 5, 4], dtype=np.int64)
_NO_DISC = np.array([0.0, 0.0, -1.0])
#: Bits of the per-cell mark array.
_GOAL, _EXIT, _SEEN, _DROP, _TOUCHED = 1, 2, 4, 8, 16


@njit(cache=True, nogil=True)
def _move_cost(
    a: Any, b: Any, k: Any, w: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any, gdisc: Any,
    start: Any, cc: Any, res: Any,
) -> Any:  # fmt: skip
    """The cost of the driving move a → b (b = a + move k, inside the grid): the rules of
    `gerona.planning.grid_search` (pads, the corner rule, the factor of the cell entered); inf if the move
    is not allowed. ``start`` < 0: the field's graph, whose cells are not the start's pads (they still
    let diagonal moves past them, as in the full graph)."""
    pads = sdisc[2] >= 0.0 or gdisc[2] >= 0.0
    ka = 0
    if not free[a]:
        if not pads:
            return np.inf
        ka = _kind(a, w, free, obst, sdisc, gdisc)
        if ka == 1:
            return np.inf
    kb = 0
    if not free[b]:
        if not pads:
            return np.inf
        kb = _kind(b, w, free, obst, sdisc, gdisc)
        if kb == 1:
            return np.inf
    if ka or kb:
        if start < 0 and (ka == 2 or ka == 4 or kb == 2 or kb == 4):  # the field's graph: no start pads
            return np.inf
        if not _pads_allow(a, ka, kb, start):
            return np.inf
    step = res
    if k >= 4:
        if not cc and not _corners_free(a % w, a // w, b % w, b // w, w, free, obst, sdisc, gdisc, pads):
            return np.inf
        step = SQRT2 * res
    if cost.shape[0] > 0:
        step *= fab[0] + fab[1] * cost[b]
    return step


@njit(cache=True, nogil=True)
def _h(v: Any, w: Any, free: Any, hc: Any, lm: Any, lo: Any, hi: Any, g: Any, rhs: Any, gref: Any) -> Any:
    """The heuristic of cell v, a lower bound of the cost from the start to v: the octile distance to the
    start × resolution, the landmark bounds on free cells, and with hc[3] = C > −inf (the optimal cost of
    an earlier query from this start, the layer's costs no lower since) C − an upper bound of v's cost to
    the goal then (its g, rhs or g before it was invalidated): d(start, goal) ≤ d(start, v) + d(v, goal)."""
    hv = _octile(v % w - hc[0], v // w - hc[1]) * hc[2]
    if lm.shape[0] > 0 and free[v]:
        hv = max(hv, _alt(v, lm, lo, hi))
    if hc[3] > -np.inf:
        up = min(g[v], rhs[v])
        if gref.shape[0] > 0:
            up = min(up, gref[v])
        if up < np.inf:
            hv = max(hv, hc[3] - up)
    return hv


@njit(cache=True, nogil=True, inline="always")
def _key(r: float, hv: float) -> float:
    f = r + hv
    return f if f == np.inf else _quantum(f)


@njit(cache=True, nogil=True)
def _rekey(
    w: Any, free: Any, hc: Any, lm: Any, lo: Any, hi: Any, g: Any, rhs: Any, gref: Any, hf: Any, hg: Any,
    hn: Any, pos: Any, size: Any,
) -> Any:  # fmt: skip
    """Every queued cell's key for a new heuristic, then the heap rebuilt."""
    for i in range(size):
        hf[i] = _key(hg[i], _h(hn[i], w, free, hc, lm, lo, hi, g, rhs, gref))
    for i in range(size // 2 - 1, -1, -1):
        _sift_down(hf, hg, hn, pos, i, size)


@njit(cache=True, nogil=True)
def _queue_rhs(
    v: Any, vx: Any, vy: Any, kv: Any, cand: Any, hc: Any, lm: Any, lo: Any, hi: Any, g: Any, gref: Any,
    pos: Any, hf: Any, hg: Any, hn: Any, size: Any,
) -> Any:  # fmt: skip
    """Cell v's rhs dropped to ``cand`` below its g: queued on (rhs + h, rhs) (the heap has room), or moved
    up if queued. Returns the heap's size."""
    i = pos[v]
    if i < 0:
        i = size
        size += 1
        ax, ay = abs(vx - hc[0]), abs(vy - hc[1])
        hv = (max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)) * hc[2]
        if lm.shape[0] > 0 and kv == 0:
            hv = max(hv, _alt(v, lm, lo, hi))
        if hc[3] > -np.inf:
            up = min(cand, g[v], gref[v]) if gref.shape[0] > 0 else min(cand, g[v])
            if up < np.inf:
                hv = max(hv, hc[3] - up)
        hf[i] = _key(cand, hv)
    elif hf[i] < np.inf:
        hf[i] = _quantum(hf[i] + (cand - hg[i]))
    hg[i], hn[i] = cand, v
    _sift_up(hf, hg, hn, pos, i)
    return size


@njit(cache=True, nogil=True)
def _run(
    w: Any, h: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any, gdisc: Any, cc: Any, res: Any,
    hc: Any, lm: Any, lo: Any, hi: Any, g: Any, rhs: Any, gref: Any, came: Any, gcame: Any, pos: Any,
    hf: Any, hg: Any, hn: Any, mark: Any, xcells: Any, xoff: Any, touched: Any, state: Any, fstate: Any,
    budget: Any,
) -> Any:  # fmt: skip
    """Expands up to ``budget`` cells, or until the smallest key is ≥ R (``fstate[0]``, lowered as exits
    settle); ``state`` = [heap size, expansions, status, touched count, box x0, x1, y0, y1]. The moves
    v → u (driving) into an expanded cell u are `_move_cost`'s on the field's graph, inlined (u's kind and
    factor once per expansion; a kernel call per expansion cost a fifth of the run)."""
    size, expanded, nt = state[0], state[1], state[3]
    stop = expanded + budget
    R = fstate[0]
    rq = np.inf if math.isinf(R) else _quantum(R)
    status = RUNNING
    goal_pads = gdisc[2] >= 0.0
    pads = goal_pads or sdisc[2] >= 0.0
    has_cost = cost.shape[0] > 0
    while True:
        if size == 0:
            status = EXHAUSTED
            break
        if hf[0] >= rq:
            status = EXHAUSTED if math.isinf(R) else FOUND  # inf keys: unreachable (landmark bounds)
            break
        if expanded >= stop:
            break
        u = hn[0]
        size = _pop_root(hf, hg, hn, pos, size)
        gu = rhs[u]
        g[u] = gu
        gcame[u] = came[u]
        expanded += 1
        uy = u // w
        ux = u - uy * w
        _note_box(state, ux, uy)
        if mark[u] & _EXIT:
            R = _exit_bound(u, gu, xcells, xoff, R)
            rq = _quantum(R)
        if size + 8 > hf.shape[0]:
            hf, hg, hn = _grow(hf, hg, hn, size)
        ku = 0 if free[u] else _kind(u, w, free, obst, sdisc, gdisc)
        fu = fab[0] + fab[1] * cost[u] if has_cost else 1.0
        for k in range(8):
            vx, vy = ux + DX[k], uy + DY[k]
            if vx < 0 or vy < 0 or vx >= w or vy >= h:
                continue
            v = vy * w + vx
            kv = 0
            if not free[v]:
                if not goal_pads:
                    continue
                kv = _kind(v, w, free, obst, sdisc, gdisc)
                if kv != 3 or ku != 3:  # blocked or a start pad (not in the field's graph); a goal pad is
                    continue  # left only into a goal pad
            cand = gu + (SQRT2 * res if k >= 4 else res) * fu
            if cand >= rhs[v]:  # no better: the corner rule need not be looked at
                continue
            if k >= 4 and not cc and not _corners_free(ux, uy, vx, vy, w, free, obst, sdisc, gdisc, pads):
                continue
            if not mark[v] & _TOUCHED:
                mark[v] |= _TOUCHED
                touched[nt] = v
                nt += 1
            rhs[v] = cand
            came[v] = OPP[k]
            if cand < g[v] - REOPEN_M:
                size = _queue_rhs(v, vx, vy, kv, cand, hc, lm, lo, hi, g, gref, pos, hf, hg, hn, size)
    state[0], state[1], state[2], state[3] = size, expanded, status, nt
    fstate[0] = R
    return hf, hg, hn


@njit(cache=True, nogil=True)
def _exit_bound(u: Any, gu: Any, xcells: Any, xoff: Any, R: Any) -> Any:
    """R lowered by the exit u settled at ``gu``: min(R, its offset + gu)."""
    for j in range(xcells.shape[0]):
        if xcells[j] == u and xoff[j] + gu < R:
            R = xoff[j] + gu
    return R


@njit(cache=True, nogil=True)
def _recompute(
    a: Any, w: Any, h: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any, gdisc: Any, cc: Any,
    res: Any, g: Any, rhs: Any, came: Any,
) -> Any:  # fmt: skip
    """rhs and came of cell a from its moves and the g of the cells they enter."""
    ax, ay = a % w, a // w
    best, bk = np.inf, -1
    for k in range(8):
        bx, by = ax + DX[k], ay + DY[k]
        if bx < 0 or by < 0 or bx >= w or by >= h:
            continue
        b = by * w + bx
        if g[b] == np.inf:
            continue
        c = _move_cost(a, b, k, w, free, obst, cost, fab, sdisc, gdisc, -1, cc, res)
        if c + g[b] < best:
            best, bk = c + g[b], k
    rhs[a] = best
    came[a] = bk


@njit(cache=True, nogil=True)
def _tails(changed: Any, w: Any, h: Any, mark: Any) -> Any:
    """The cells whose moves may differ: the changed ones and their neighbours (the tails of the changed
    moves), each once (marked ``_SEEN``; the caller clears it)."""
    tails = np.empty(9 * changed.shape[0], dtype=np.int64)
    nts = 0
    for j in range(changed.shape[0]):
        c = changed[j]
        cx, cy = c % w, c // w
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                x, y = cx + dx, cy + dy
                if x < 0 or y < 0 or x >= w or y >= h:
                    continue
                a = y * w + x
                if not mark[a] & _SEEN:
                    mark[a] |= _SEEN
                    tails[nts] = a
                    nts += 1
    return tails[:nts]


@njit(cache=True, nogil=True)
def _invalidate(
    tails: Any, w: Any, h: Any, free0: Any, obst0: Any, cost0: Any, sdisc0: Any, free1: Any, obst1: Any,
    cost1: Any, sdisc1: Any, fab: Any, gdisc: Any, cc: Any, res: Any, g: Any, gref: Any, gcame: Any,
    mark: Any, queue: Any,
) -> Any:  # fmt: skip
    """The cells whose g was set through a move that got dearer from graph 0 to graph 1, and their
    ``gcame`` subtrees, into ``queue`` (marked ``_DROP``): their g goes to ``gref`` (if lower) and becomes
    inf. Returns their count."""
    nq = 0
    for j in range(tails.shape[0]):
        a = tails[j]
        k = gcame[a]
        if g[a] == np.inf or k < 0 or mark[a] & _GOAL:
            continue
        b = a + DY[k] * w + DX[k]
        c0 = _move_cost(a, b, k, w, free0, obst0, cost0, fab, sdisc0, gdisc, -1, cc, res)
        c1 = _move_cost(a, b, k, w, free1, obst1, cost1, fab, sdisc1, gdisc, -1, cc, res)
        if c1 > c0 and not mark[a] & _DROP:
            mark[a] |= _DROP
            queue[nq] = a
            nq += 1
    head = 0
    while head < nq:
        x = queue[head]
        head += 1
        xx, xy = x % w, x // w
        for k in range(8):
            yx, yy = xx + DX[k], xy + DY[k]
            if yx < 0 or yy < 0 or yx >= w or yy >= h:
                continue
            y = yy * w + yx
            if gcame[y] == OPP[k] and g[y] < np.inf and not mark[y] & _DROP:
                mark[y] |= _DROP
                queue[nq] = y
                nq += 1
    for j in range(nq):
        x = queue[j]
        if g[x] < gref[x]:
            gref[x] = g[x]
        g[x] = np.inf
        gcame[x] = -1
    return nq


@njit(cache=True, nogil=True)
def _renew(
    a: Any, w: Any, h: Any, free1: Any, obst1: Any, cost1: Any, sdisc1: Any, fab: Any, gdisc: Any, cc: Any,
    res: Any, hc: Any, lm: Any, lo: Any, hi: Any, g: Any, rhs: Any, gref: Any, came: Any, pos: Any, hf: Any,
    hg: Any, hn: Any, mark: Any, touched: Any, nt: Any, size: Any,
) -> Any:  # fmt: skip
    """Cell a's rhs anew on graph 1; queued if below its g (the heap has room for one more), else out of the
    open list. Returns the heap's size and the touched count."""
    _recompute(a, w, h, free1, obst1, cost1, fab, sdisc1, gdisc, cc, res, g, rhs, came)
    if rhs[a] < np.inf and not mark[a] & _TOUCHED:
        mark[a] |= _TOUCHED
        touched[nt] = a
        nt += 1
    i = pos[a]
    if rhs[a] < g[a] - REOPEN_M:
        if i < 0:
            i = size
            size += 1
        hf[i] = _key(rhs[a], _h(a, w, free1, hc, lm, lo, hi, g, rhs, gref))
        hg[i], hn[i] = rhs[a], a
        _sift_up(hf, hg, hn, pos, i)
        _sift_down(hf, hg, hn, pos, pos[a], size)
    elif i >= 0:
        size = _remove(hf, hg, hn, pos, i, size)
    return size, nt


@njit(cache=True, nogil=True)
def _rhs_kept(
    a: Any, w: Any, free0: Any, obst0: Any, cost0: Any, sdisc0: Any, free1: Any, obst1: Any, cost1: Any,
    sdisc1: Any, fab: Any, gdisc: Any, cc: Any, res: Any, rhs: Any, came: Any, mark: Any,
) -> Any:  # fmt: skip
    """On a change where no move got cheaper, cell a's rhs (min over its moves of move cost + g of the cell
    entered) stays what it is: a was not invalidated (its g stands, so its place in the open list too) and
    either its rhs is inf (no term can fall) or the move it was set through costs the same and enters a
    cell that was not invalidated (that term stands, the others only rose)."""
    if mark[a] & _DROP:
        return False
    if rhs[a] == np.inf:
        return True
    k = came[a]
    if k < 0:
        return False
    b = a + DY[k] * w + DX[k]
    if mark[b] & _DROP:
        return False
    c0 = _move_cost(a, b, k, w, free0, obst0, cost0, fab, sdisc0, gdisc, -1, cc, res)
    return c0 < np.inf and _move_cost(a, b, k, w, free1, obst1, cost1, fab, sdisc1, gdisc, -1, cc, res) == c0


@njit(cache=True, nogil=True, inline="always")
def _cut_off(a: Any, w: Any, h: Any, g: Any, mark: Any) -> Any:
    """Cell a was invalidated and no neighbour kept a g: its rhs is inf without looking at its moves (most
    of an invalidated region; the general renewal of each such cell took half of an update)."""
    if not mark[a] & _DROP:
        return False
    ax, ay = a % w, a // w
    for k in range(8):
        bx, by = ax + DX[k], ay + DY[k]
        if 0 <= bx < w and 0 <= by < h and g[by * w + bx] < np.inf:
            return False
    return True


@njit(cache=True, nogil=True, inline="always")
def _drop_rhs(a: Any, rhs: Any, came: Any, pos: Any, hf: Any, hg: Any, hn: Any, size: Any) -> Any:
    """Cell a's rhs set to inf (`_cut_off`) and a out of the open list; the heap's size."""
    rhs[a], came[a] = np.inf, -1
    if pos[a] >= 0:
        size = _remove(hf, hg, hn, pos, pos[a], size)
    return size


@njit(cache=True, nogil=True)
def _update(
    w: Any, h: Any, changed: Any, free0: Any, obst0: Any, cost0: Any, sdisc0: Any, free1: Any, obst1: Any,
    cost1: Any, sdisc1: Any, fab: Any, gdisc: Any, cc: Any, res: Any, hc: Any, lm: Any, lo: Any, hi: Any,
    g: Any, rhs: Any, gref: Any, came: Any, gcame: Any, pos: Any, hf: Any, hg: Any, hn: Any, mark: Any,
    touched: Any, queue: Any, state: Any, rose: Any,
) -> Any:  # fmt: skip
    """Brings the field from graph 0 to graph 1, which differ at most at the ``changed`` cells (see the
    module doc); returns the heap arrays and the tails, and fills state[0] (heap size), state[3]
    (touched), state[8] (cells invalidated). With ``rose`` (no move is cheaper on graph 1) a cell keeps
    its rhs, and is not renewed, where `_rhs_kept` shows it."""
    size, nt = state[0], state[3]
    tails = _tails(changed, w, h, mark)
    nq = _invalidate(tails, w, h, free0, obst0, cost0, sdisc0, free1, obst1, cost1, sdisc1, fab, gdisc, cc,
                     res, g, gref, gcame, mark, queue)  # fmt: skip
    # rhs anew at the tails and round the invalidated cells (each once: ``_SEEN``, cleared by the caller)
    for j in range(tails.shape[0]):
        a = tails[j]
        if _cut_off(a, w, h, g, mark):
            size = _drop_rhs(a, rhs, came, pos, hf, hg, hn, size)
            continue
        if rose and _rhs_kept(a, w, free0, obst0, cost0, sdisc0, free1, obst1, cost1, sdisc1, fab, gdisc, cc,
                              res, rhs, came, mark):  # fmt: skip
            continue
        if not mark[a] & _GOAL:
            if size >= hf.shape[0]:
                hf, hg, hn = _grow(hf, hg, hn, size)
            size, nt = _renew(a, w, h, free1, obst1, cost1, sdisc1, fab, gdisc, cc, res, hc, lm, lo, hi, g,
                              rhs, gref, came, pos, hf, hg, hn, mark, touched, nt, size)  # fmt: skip
    for j in range(nq):
        cx, cy = queue[j] % w, queue[j] // w
        for d in range(9):
            x, y = cx + d % 3 - 1, cy + d // 3 - 1
            if x < 0 or y < 0 or x >= w or y >= h:
                continue
            a = y * w + x
            if mark[a] & _SEEN:
                continue
            mark[a] |= _SEEN
            if _cut_off(a, w, h, g, mark):
                size = _drop_rhs(a, rhs, came, pos, hf, hg, hn, size)
                continue
            if rose and _rhs_kept(a, w, free0, obst0, cost0, sdisc0, free1, obst1, cost1, sdisc1, fab, gdisc,
                                  cc, res, rhs, came, mark):  # fmt: skip
                continue
            if not mark[a] & _GOAL:
                if size >= hf.shape[0]:
                    hf, hg, hn = _grow(hf, hg, hn, size)
                size, nt = _renew(a, w, h, free1, obst1, cost1, sdisc1, fab, gdisc, cc, res, hc, lm, lo, hi,
                                  g, rhs, gref, came, pos, hf, hg, hn, mark, touched, nt, size)  # fmt: skip
    state[0], state[3], state[8] = size, nt, nq
    return hf, hg, hn, tails


@njit(cache=True, nogil=True)
def _clear_marks(mark: Any, cells: Any, w: Any, h: Any, bits: Any, ring: Any) -> Any:
    """Clears ``bits`` of the cells (and, with ``ring``, their neighbours)."""
    keep = ~np.uint8(bits)
    for j in range(cells.shape[0]):
        c = cells[j]
        if not ring:
            mark[c] &= keep
            continue
        cx, cy = c % w, c // w
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                x, y = cx + dx, cy + dy
                if 0 <= x < w and 0 <= y < h:
                    mark[y * w + x] &= keep


@njit(cache=True, nogil=True)
def _exits(
    w: Any, h: Any, free: Any, obst: Any, cost: Any, fab: Any, sdisc: Any, gdisc: Any, start: Any, cc: Any,
    res: Any, box: Any,
) -> Any:  # fmt: skip
    """Dijkstra from the start over itself and its pads (cells in ``box`` = x0, x1, y0, y1): (exit cells,
    their costs, each exit's previous cell, the pad cells' previous cells in the box, a flag set when a goal
    pad was met (the start's and the goal's pads touch: the caller plans without the field))."""
    x0, x1, y0, y1 = box[0], box[1], box[2], box[3]
    bw, bh = x1 - x0, y1 - y0
    n = bw * bh
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.uint8)
    xs = np.empty(8 * n + 1, dtype=np.int64)
    xc = np.empty(8 * n + 1)
    xp = np.empty(8 * n + 1, dtype=np.int64)
    nx = 0
    clash = False
    sx, sy = start % w, start // w
    dist[(sy - y0) * bw + (sx - x0)] = 0.0
    if free[start]:
        xs[0], xc[0], xp[0] = start, 0.0, -1
        nx = 1
    while True:
        best, bi = np.inf, -1
        for i in range(n):
            if not done[i] and dist[i] < best:
                best, bi = dist[i], i
        if bi < 0:
            break
        done[bi] = 1
        a = (bi // bw + y0) * w + (bi % bw + x0)
        ax, ay = a % w, a // w
        for k in range(8):
            bx, by = ax + DX[k], ay + DY[k]
            if bx < 0 or by < 0 or bx >= w or by >= h:
                continue
            b = by * w + bx
            c = _move_cost(a, b, k, w, free, obst, cost, fab, sdisc, gdisc, start, cc, res)
            if c == np.inf:
                continue
            kb = 0 if free[b] else _kind(b, w, free, obst, sdisc, gdisc)
            if kb == 3 or kb == 4:
                clash = True
                continue
            if kb == 0:
                if b == start:
                    continue
                xs[nx], xc[nx], xp[nx] = b, best + c, a
                nx += 1
                continue
            if not (x0 <= bx < x1 and y0 <= by < y1):
                clash = True
                continue
            j = (by - y0) * bw + (bx - x0)
            if best + c < dist[j]:
                dist[j] = best + c
                prev[j] = a
    return xs[:nx], xc[:nx], xp[:nx], prev, clash


@njit(cache=True, nogil=True)
def _trace(start_cell: Any, w: Any, rhs: Any, came: Any, limit: Any) -> Any:
    """Cells from ``start_cell`` along ``came`` to a goal cell (rhs 0); empty if the way breaks off."""
    out = np.empty(limit, dtype=np.int64)
    n = 0
    c = start_cell
    while True:
        out[n] = c
        n += 1
        k = came[c]
        if k < 0:
            break
        if n >= limit:
            return out[:0]
        c = c + DY[k] * w + DX[k]
    if rhs[c] != 0.0:
        return out[:0]
    return out[:n]
