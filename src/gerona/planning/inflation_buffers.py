"""Reused arrays of the inflation layers updated by marking obstacles (`InflationLayer.with_points`).

A layer updated in a window differs from its parent only there, but each is immutable and owns full arrays
(the distance field and the cost: 8 bytes per cell each). Allocating and filling them anew took ≈ 5 ms per
update on a 1.7 M-cell map (fresh pages are faulted in and zeroed by the kernel, then copied over). The pool
keeps the arrays of layers that are gone and hands them to the next update of the same shape and type:

* an array is free when nothing but the pool refers to it (its reference count; every view of it, e.g. the
  flat read-only views the grid planner keeps, refers to it, so an array still read anywhere is never
  reused);
* each array remembers which layer's array it copied (``source``, a weak reference) and the windows where it
  was changed since: the next copy of the same source restores those windows only, so an update costs its
  window, not the map. Any other source is copied whole (into pages already in memory). A pooled array that
  is reused changes, so the arrays copied from it forget it as their source.

Arrays of grids below :data:`POOL_MIN_CELLS` are allocated as before; at most :data:`POOL_MAX_IDLE_BYTES`
of free arrays are kept.
"""

from __future__ import annotations

import sys
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np

#: Grids of fewer cells allocate their arrays (the pool's book-keeping would cost more than it saves).
POOL_MIN_CELLS = 100_000
#: The free arrays kept, all shapes and types together (bytes); the oldest beyond it are let go.
POOL_MAX_IDLE_BYTES = 256 * 2**20
#: (y0, x0, y1, x1) windows.
Window = tuple[int, int, int, int]


def _dead() -> None:
    return None


class _Entry:
    """One pooled array: its ``source`` (a weak reference to the array it copies, None-returning when that
    is gone) and the ``windows`` where it differs from it."""

    __slots__ = ("array", "source", "windows")

    def __init__(self, array: np.ndarray) -> None:
        self.array = array
        self.source: Callable[[], Any] = _dead
        self.windows: list[Window] = []


#: Pooled arrays per (shape, dtype), oldest first.
_POOL: dict[tuple[tuple[int, ...], str], list[_Entry]] = {}


def _free(entry: _Entry) -> bool:
    """Nothing but the pool refers to the array (the entry's slot and this call's argument)."""
    return sys.getrefcount(entry.array) <= 2


def copy_with_window(parent: np.ndarray, window: Window) -> np.ndarray:
    """A writable copy of ``parent`` ((h, w) array) that the caller changes inside ``window`` only, then
    makes read-only: from the pool where an array of this shape and type is free (the windows it differs
    from ``parent`` in restored, or all of it copied), else a new one."""
    if parent.size < POOL_MIN_CELLS:
        return np.array(parent)
    key = (parent.shape, parent.dtype.str)
    entries = _POOL.setdefault(key, [])
    _trim()
    free = [e for e in entries if _free(e)]
    same = next((e for e in free if e.source() is parent), None)
    entry = same if same is not None else (free[0] if free else None)
    if entry is None:
        entry = _Entry(np.array(parent))
        entries.append(entry)
    else:
        _forget_copies_of(entry.array)  # it changes: arrays copied from it copy it no longer
        entry.array.setflags(write=True)
        if same is not None:
            for y0, x0, y1, x1 in entry.windows:
                entry.array[y0:y1, x0:x1] = parent[y0:y1, x0:x1]
        else:
            np.copyto(entry.array, parent)
    entry.source = weakref.ref(parent)
    entry.windows = [window]
    return entry.array


def reserve(parents: list[np.ndarray]) -> None:
    """A free copy of each of ``parents`` (of at least `POOL_MIN_CELLS` cells) in the pool, as their copy:
    the first update of the layer that holds them then takes pages already in memory (an array the pool
    does not have is allocated during the update, its pages faulted in and zeroed: ≈ 11 ms on the
    warehouse)."""
    for parent in parents:
        if parent.size < POOL_MIN_CELLS:
            continue
        entries = _POOL.setdefault((parent.shape, parent.dtype.str), [])
        if any(e.source() is parent for e in entries):
            continue
        entry = _Entry(np.array(parent))
        entry.source = weakref.ref(parent)
        entries.append(entry)
    _trim()


def _forget_copies_of(array: np.ndarray) -> None:
    """The pooled arrays copied from ``array`` (itself pooled, about to be reused) lose their source."""
    for entries in _POOL.values():
        for e in entries:
            if e.source() is array:
                e.source = _dead


def _trim() -> None:
    """Let go of the oldest free arrays beyond :data:`POOL_MAX_IDLE_BYTES`."""
    idle = sum(e.array.nbytes for entries in _POOL.values() for e in entries if _free(e))
    if idle <= POOL_MAX_IDLE_BYTES:
        return
    for entries in _POOL.values():
        for e in list(entries):
            if idle <= POOL_MAX_IDLE_BYTES:
                return
            if _free(e):
                idle -= e.array.nbytes
                entries.remove(e)


def clear() -> None:
    """Let go of every pooled array (those still in use stay with their layers)."""
    _POOL.clear()
