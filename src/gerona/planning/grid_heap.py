"""The indexed binary heap of the compiled grid searches (numba): entries (f, g, cell) in three arrays,
``pos[cell]`` the cell's slot (−1 when not queued), the smallest f first and among equal f the larger g
(the deeper cell: among the many equally short ways of open space the search follows one). f values are
rounded to :data:`F_QUANTUM` (`_quantum`) so that costs that differ only by rounding tie. Used by
`gerona.planning.grid_search`, `gerona.planning.grid_lpa` and `gerona.planning.grid_fields`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The kernels' arrays (numba compiles a kernel for the dtypes it is called with).
Arr = np.ndarray
#: The heap orders f rounded to this (m; 2⁻³⁰): the cost found is optimal to within it.
F_QUANTUM = 2.0**-30
_INV_QUANTUM = 2.0**30


@njit(cache=True, nogil=True)
def _sift_up(hf: Arr, hg: Arr, hn: Arr, pos: Arr, i: int) -> None:
    f, g, n = hf[i], hg[i], hn[i]
    while i > 0:
        p = (i - 1) >> 1
        if hf[p] < f or (hf[p] == f and hg[p] >= g):
            break
        hf[i], hg[i], hn[i] = hf[p], hg[p], hn[p]
        pos[hn[i]] = i
        i = p
    hf[i], hg[i], hn[i] = f, g, n
    pos[n] = i


@njit(cache=True, nogil=True)
def _sift_down(hf: Arr, hg: Arr, hn: Arr, pos: Arr, i: int, size: int) -> None:
    """Moves entry i of a heap of ``size`` entries down to its place."""
    f, g, n = hf[i], hg[i], hn[i]
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and (hf[c + 1] < hf[c] or (hf[c + 1] == hf[c] and hg[c + 1] > hg[c])):
            c += 1
        if f < hf[c] or (f == hf[c] and g >= hg[c]):
            break
        hf[i], hg[i], hn[i] = hf[c], hg[c], hn[c]
        pos[hn[i]] = i
        i = c
    hf[i], hg[i], hn[i] = f, g, n
    pos[n] = i


@njit(cache=True, nogil=True)
def _pop_root(hf: Arr, hg: Arr, hn: Arr, pos: Arr, size: int) -> int:
    """Removes the root of a heap of ``size`` entries (the caller read it); returns the new size."""
    pos[hn[0]] = -1
    size -= 1
    if size == 0:
        return 0
    hf[0], hg[0], hn[0] = hf[size], hg[size], hn[size]
    _sift_down(hf, hg, hn, pos, 0, size)
    return size


@njit(cache=True, nogil=True)
def _remove(hf: Arr, hg: Arr, hn: Arr, pos: Arr, i: int, size: int) -> int:
    """Takes entry i out of a heap of ``size`` entries; returns the new size."""
    pos[hn[i]] = -1
    size -= 1
    if i < size:
        moved = hn[size]
        hf[i], hg[i], hn[i] = hf[size], hg[size], moved
        pos[moved] = i
        _sift_up(hf, hg, hn, pos, i)
        _sift_down(hf, hg, hn, pos, pos[moved], size)
    return size


@njit(cache=True, nogil=True, inline="always")
def _push_or_lower(hf: Arr, hg: Arr, hn: Arr, pos: Arr, size: int, v: int, g: float, h: float) -> int:
    """Cell ``v`` at cost ``g`` (heuristic ``h``): pushed if not in the heap, else its key lowered by the
    cost it saved; the heap's new size."""
    i = pos[v]
    if i < 0:
        i = size
        size += 1
        hf[i] = g + h
    else:
        hf[i] += g - hg[i]
    hg[i], hn[i] = g, v
    _sift_up(hf, hg, hn, pos, i)
    return size


@njit(cache=True, nogil=True)
def _grow(hf: Arr, hg: Arr, hn: Arr, size: int) -> tuple[Arr, Arr, Arr]:
    """The heap's arrays twice as long, the first ``size`` entries kept."""
    n2 = 2 * hf.shape[0]
    nf, ng, nn = np.empty(n2), np.empty(n2), np.empty(n2, dtype=np.int64)
    nf[:size], ng[:size], nn[:size] = hf[:size], hg[:size], hn[:size]
    return nf, ng, nn


@njit(cache=True, nogil=True, inline="always")
def _quantum(f: float) -> float:
    """f rounded to :data:`F_QUANTUM`: costs that differ only by rounding tie, and ties go to the deeper
    cell (a perfect heuristic then leads straight along one of many equally short ways)."""
    return math.floor(f * _INV_QUANTUM + 0.5) * F_QUANTUM


@njit(cache=True, nogil=True)
def _note_box(state: Arr, x: int, y: int) -> None:
    """Grows the box state[4:8] = (x0, x1, y0, y1) of the expanded cells to hold cell (x, y)."""
    if x < state[4]:
        state[4] = x
    if x >= state[5]:
        state[5] = x + 1
    if y < state[6]:
        state[6] = y
    if y >= state[7]:
        state[7] = y + 1
