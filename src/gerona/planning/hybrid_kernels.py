"""The compiled successor step of the Hybrid-A* lattice (numba), for `gerona.planning.hybrid_astar`.

A node's expansion first poses every primitive from the node (end pose, direction, search bin, cost with
the steering change, the direction switch and the cost layer) and tries the one look-up that proves a
whole motion free in open space (:func:`successors`); the search then drops the successors its bins already
hold cheaper, and the arcs left that the look-up did not prove free are checked pose by pose in one call
(:func:`arcs_free`, `gerona.planning.footprint_kernels.samples_free`). The arithmetic is the Python loop's,
in its order, so the lattice, its costs and its plans are the same, bit for bit.

The primitives travel packed (:class:`PackedPrims`): per primitive the floats of :data:`PRIM_FLOATS` and the
integers of :data:`PRIM_INTS`, the arcs' sample poses in one array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.footprint_kernels import samples_free

#: The float columns of :attr:`PackedPrims.pf`.
PRIM_FLOATS = ("ex", "ey", "eth", "bx", "by", "sweep", "cost", "sw_extra", "plen", "inflate")
#: The integer columns of :attr:`PackedPrims.pi` (``rot``: a turn on the spot; ``s0``, ``s1``: the rows of
#: its sample poses in :attr:`PackedPrims.samples`).
PRIM_INTS = ("d", "si", "rot", "s0", "s1")
#: Kinds of a successor in :func:`successors`' output.
SKIP, FREE, CHECK = 0, 1, 2


@dataclass
class PackedPrims:
    """A motion set's primitives as arrays, with the output buffers of one expansion."""

    pf: np.ndarray
    pi: np.ndarray
    samples: np.ndarray
    steer_change: np.ndarray
    out_f: np.ndarray
    out_i: np.ndarray
    todo: np.ndarray
    ok: np.ndarray

    @classmethod
    def of(cls, prims: list[tuple], steer_change: list[list[float]]) -> PackedPrims:
        """Pack the primitive tuples of `gerona.planning.motion_models` (d, si, κ, end dx, dy, dθ, box centre
        bx, by, sweep, probe, cost, switch extra, index, length, rot, output samples)."""
        n = len(prims)
        pf, pi = np.zeros((n, len(PRIM_FLOATS))), np.zeros((n, len(PRIM_INTS)), dtype=np.int64)
        rows, at = [], 0
        for k, prim in enumerate(prims):
            d, si, _, ex, ey, eth, bx, by, sweep, probe, cost, sw_extra, _, plen, rot, _ = prim
            samples = np.asarray(probe[3], dtype=np.float64).reshape(-1, 3)
            pf[k] = (ex, ey, eth, bx, by, sweep, cost, sw_extra, plen, probe[4])
            pi[k] = (d, si, bool(rot), at, at + len(samples))
            rows.append(samples)
            at += len(samples)
        samples = np.ascontiguousarray(np.vstack(rows) if rows else np.zeros((0, 3)))
        change = np.array(steer_change, dtype=np.float64).reshape(len(steer_change), -1)
        return cls(pf, pi, samples, change, np.zeros((n, 4)), np.zeros((n, 3), dtype=np.int64),
                   np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.bool_))  # fmt: skip


@njit(cache=True, nogil=True)
def successors(
    x: float, y: float, th: float, g: float, pd: int, after_turn: bool, sc_row: np.ndarray, pf: np.ndarray,
    pi: np.ndarray, kf: np.ndarray, ki: np.ndarray, clear: np.ndarray, costs: np.ndarray, out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:  # fmt: skip
    """Every primitive from the node (x, y, th) of cost ``g`` and direction ``pd``: ``out_f`` rows (x, y, θ,
    cost) of the end pose, ``out_i`` rows (kind, direction, bin key); kind :data:`SKIP` (a second turn on
    the spot after ``after_turn``, or off the field), :data:`FREE` (the look-up proves the motion free) or
    :data:`CHECK`. ``kf``: clear_inv_res, clear_w, clear_h, size_x, size_y, 1/bin, heading bins/2π, 1/cost
    cell; ``ki``: clear_w, bins per row, heading bins, cost row width, whether there is a cost layer."""
    c, s = math.cos(th), math.sin(th)
    two_pi = 2.0 * math.pi
    cinv, cw, chh, size_x, size_y, binv, hb, cost_inv = kf[0], kf[1], kf[2], kf[3], kf[4], kf[5], kf[6], kf[7]
    icw, nxb, nh, cost_w, has_cost = ki[0], ki[1], ki[2], ki[3], ki[4] != 0
    for k in range(pf.shape[0]):
        out_i[k, 0] = SKIP
        d, si, rot = pi[k, 0], pi[k, 1], pi[k, 2] != 0
        if rot and after_turn:
            continue
        ex, ey = pf[k, 0], pf[k, 1]
        nx, ny, nth = x + c * ex - s * ey, y + s * ex + c * ey, th + pf[k, 2]
        if not (0.0 <= nx < size_x and 0.0 <= ny < size_y):
            continue
        nd = d if d != 0 else pd
        cell = int(ny * binv) * nxb + int(nx * binv)
        key = (cell * nh + int((nth % two_pi) * hb) % nh) * 2 + (1 if nd < 0 else 0)
        g2 = g + pf[k, 6] + sc_row[si] + (pf[k, 7] if pd != 0 and d != 0 and d != pd else 0.0)
        plen = pf[k, 8]
        if has_cost and plen != 0.0:
            g2 += plen * costs[int(ny * cost_inv) * cost_w + int(nx * cost_inv)]
        bx, by = pf[k, 3], pf[k, 4]
        fx, fy = (x + c * bx - s * by) * cinv + 1.0, (y + s * bx + c * by) * cinv + 1.0
        free = 0.0 <= fx < cw and 0.0 <= fy < chh and clear[int(fy) * icw + int(fx)] >= pf[k, 5]
        out_f[k, 0], out_f[k, 1], out_f[k, 2], out_f[k, 3] = nx, ny, nth, g2
        out_i[k, 0], out_i[k, 1], out_i[k, 2] = (FREE if free else CHECK), nd, key


@njit(cache=True, nogil=True)
def arcs_free(
    clear: np.ndarray, blocked: np.ndarray, geo: np.ndarray, cover: np.ndarray, cover2: np.ndarray,
    inner: np.ndarray, x: float, y: float, th: float, todo: np.ndarray, n: int, pf: np.ndarray,
    pi: np.ndarray, samples: np.ndarray, ok: np.ndarray,
) -> None:  # fmt: skip
    """``ok[j]``: the arc of primitive ``todo[j]`` (j < ``n``) from pose (x, y, th) sweeps no blocked cell —
    every sample pose grown by the primitive's inflation free (`FootprintChecker.arc_free` past its
    look-up)."""
    for j in range(n):
        k = todo[j]
        poses, grow = samples[pi[k, 3] : pi[k, 4]], pf[k, 9]
        ok[j] = samples_free(clear, blocked, geo, cover, cover2, inner, x, y, th, poses, grow, -math.inf, 0.0)


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the kernels once per process, before a plan's time runs."""
    if _READY:
        return
    from gerona.planning.footprint_kernels import GEO

    pack = PackedPrims.of([(1, 0, 0.0, 0.1, 0.0, 0.0, 0.05, 0.0, 0.1, (0.05, 0.0, 0.1, np.zeros((1, 3)), 0.0),
                            0.1, 0.0, 0, 0.1, False, None)], [[0.0]])  # fmt: skip
    kf, ki, one = np.ones(8), np.ones(5, dtype=np.int64), np.zeros(4)
    successors(0.5, 0.5, 0.0, 0.0, 1, False, pack.steer_change[0], pack.pf, pack.pi, kf, ki, one, one,
               pack.out_f, pack.out_i)  # fmt: skip
    discs = np.zeros((1, 2))
    arcs_free(one, np.zeros((2, 2), dtype=np.bool_), np.ones(len(GEO)), discs, discs, discs, 0.5, 0.5, 0.0,
              pack.todo, 1, pack.pf, pack.pi, pack.samples, pack.ok)  # fmt: skip
    _READY.append(True)


def expansion_consts(checker: Any, cell_m: float, heading_bins: int, cost: tuple | None) -> tuple:
    """(kf, ki, cost values) of :func:`successors` for a search (see its doc)."""
    binv = 1.0 / cell_m
    nxb = math.ceil(checker.size_x * binv) + 1
    two_pi = 2.0 * math.pi
    costs, cost_inv, cost_w = cost if cost is not None else (None, 0.0, 0)
    kf = np.array([checker.clear_inv_res, checker.clear_w, checker.clear_h, checker.size_x, checker.size_y,
                   binv, heading_bins / two_pi, cost_inv], dtype=np.float64)  # fmt: skip
    ki = np.array([checker.clear_w, nxb, heading_bins, cost_w, costs is not None], dtype=np.int64)
    values = np.frombuffer(costs, dtype=np.float64) if costs is not None else np.zeros(1)
    return kf, ki, values
