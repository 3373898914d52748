"""The grid planner's cost-to-goal field, kept per goal and repaired where the layer changed (numba).

A :class:`RepairField` is a search from the goal cells that lives across plans (Lifelong Planning A*:
Koenig, Likhachev & Furcy 2004; rooted at the goal as D* Lite, Koenig & Likhachev 2002, so that the start
may move). It searches the layer's graph *without the start's pads* — the moves of
`gerona.planning.grid_search` (length × resolution × the factor of the cell entered; corner rule; goal pads
left only into goal pads) — so that its values do not depend on the start. Per cell it holds

* ``g``: the cost to the goal (inf where not settled) and ``gcame``, the move g was set through;
* ``rhs``: min over the moves of move cost + g of the cell moved into (0 at goal cells), ``came`` its move;
* an open list (indexed heap) of the cells with rhs < g, on (rhs + h, rhs), ties to the larger rhs; h is a
  consistent lower bound of the cost from the start (octile distance, landmark bounds).

Invariants between runs: rhs as defined for the graph the field was last brought to; no cell has rhs > g
(no *underconsistent* cell); every finite g is the cost of a way to the goal on that graph (an upper bound
of the true cost). A run then is A* on overconsistent cells only, and any tie order keeps it exact.

The start enters the graph through a virtual cell S*: a small Dijkstra from the start over its pads finds
the *exits* (free cells it reaches, each at its cost ``o_e``), and a run expands until the smallest key is
≥ R = min_e (o_e + g(e)): R is then the optimal cost, and the path the start's pads to the best exit, then
``came`` to the goal (each cell on it consistent, so exact).

A new layer (:meth:`RepairField.update`): the cells whose passability, obstacle flag or cost differ
(compared in the windows `InflationLayer.with_points` recomputed) change the moves of the cells round them.
Moves that got dearer invalidate the cells whose g was set through them and every cell whose g was set
through one of those (the ``gcame`` tree): their g becomes inf (g never stays below the new cost). Then
rhs is recomputed round the changed and the invalidated cells and those with rhs < g queued: the next run
re-expands the invalidated region and whatever the detour needs, not the map. A moved start re-keys the
open list (its heuristic changed).

`field_search` first offers a changed layer to `gerona.planning.grid_detour` (a detour of the field's last
way, `RepairField.last_way`, with a proven bound): when it is taken, the field is not updated (it still
holds the graph it was last brought to, which the next exact plan compares its own layer with).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.core import PlanStatus
from gerona.planning import grid_detour
from gerona.planning.grid_detour import LastWay, detour
from gerona.planning.grid_lpa import (
    _DROP,
    _EXIT,
    _GOAL,
    _NO_DISC,
    _SEEN,
    _TOUCHED,
    _clear_marks,
    _exits,
    _rekey,
    _run,
    _trace,
    _update,
)
from gerona.planning.grid_search import _EMPTY_F8, EXHAUSTED, FOUND, RUNNING


@dataclass
class RepairResult:
    """One query of a `RepairField`: ``status`` (FOUND, EXHAUSTED, RUNNING), the cells of the path
    (start first), the cost R, expansions of this query, cells invalidated, whether the open list was
    re-keyed, and whether the start's pads touch the goal's (``clash``: plan without the field)."""

    status: int
    cells: np.ndarray
    cost: float
    expansions: int
    invalidated: int
    rekeyed: bool
    clash: bool = False


#: The landmark bounds of the kernels: (fields, signs, constants) of `Landmarks.bounds`.
AltBounds = tuple[np.ndarray, np.ndarray, np.ndarray]


def _no_layer() -> None:
    return None


class RepairField:
    """The field of one goal (module doc). Build with the graph of a first layer, then :meth:`query`
    (after :meth:`update` for a new layer)."""

    g: np.ndarray
    rhs: np.ndarray
    gref: np.ndarray
    came: np.ndarray
    gcame: np.ndarray
    pos: np.ndarray
    mark: np.ndarray
    touched: np.ndarray
    queue: np.ndarray

    def __init__(
        self,
        shape: tuple[int, int],
        goals: np.ndarray,
        *,
        res: float,
        corner_cutting: bool,
        goal_disc: tuple[float, float, float] | None,
        graph: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        spare: RepairField | None = None,
    ) -> None:
        self.h, self.w = shape
        n = self.h * self.w
        self.res, self.cc = float(res), bool(corner_cutting)
        self.gdisc = (
            np.array([goal_disc[0], goal_disc[1], goal_disc[2] ** 2 + 1e-9]) if goal_disc else _NO_DISC.copy()
        )
        if spare is not None and spare.w * spare.h == n and spare.w == self.w:
            spare._reset()
            self.g, self.rhs, self.gref, self.came, self.gcame, self.pos = (
                spare.g, spare.rhs, spare.gref, spare.came, spare.gcame, spare.pos
            )  # fmt: skip
            self.mark, self.touched, self.queue = spare.mark, spare.touched, spare.queue
            spare.g = spare.g[:0]
        else:
            # gref too, though only an update writes it: allocated (paged in) with the field, so that the
            # field's first update — a replan while the robot drives — does not pay for it
            self.g, self.rhs, self.gref = np.full(n, np.inf), np.full(n, np.inf), np.full(n, np.inf)
            self.came, self.gcame = np.full(n, -1, dtype=np.int8), np.full(n, -1, dtype=np.int8)
            self.pos = np.full(n, -1, dtype=np.int32)
            self.mark = np.zeros(n, dtype=np.uint8)
            self.touched = np.empty(n, dtype=np.int32)  # written where touched (pages on demand)
            self.queue = np.empty(n, dtype=np.int32)
        self.free, self.obst, self.cost, self.fab = graph
        self.goals = np.unique(np.asarray(goals, dtype=np.int64))
        self.hf, self.hg, self.hn = np.empty(4096), np.empty(4096), np.empty(4096, dtype=np.int64)
        #: [heap size, expansions, status, touched, box x0, x1, y0, y1, invalidated]
        self.state = np.array([0, 0, RUNNING, 0, self.w, 0, self.h, 0, 0], dtype=np.int64)
        #: the layer the field was last brought to (a weak reference; calling it gives None before that)
        self.layer: Callable[[], Any] = _no_layer
        self.heuristic: tuple[np.ndarray, tuple[Any, Any, Any]] | None = None
        self.sdisc = _NO_DISC
        #: cells invalidated since the last query (`update`, moved pads)
        self.invalidated = 0
        #: the optimal cost of the last finished query and its start (start cell, start disc), kept while
        #: the layer's costs only rise (the heuristic's C, `_h`); cells whose gref holds a g since then
        self.cref: float | None = None
        self.ref_start: tuple | None = None
        self._gref_cells: list[np.ndarray] = []
        #: whether queued keys were made with such a C (a lowered cost makes them re-keyed)
        self.keys_h2 = False
        self.need_rekey = False
        self.xcells = np.zeros(0, dtype=np.int64)
        self._pending_goals = True
        #: the way the last query returned (`gerona.planning.grid_detour`: a replan may detour round it)
        self.last_way: LastWay | None = None

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        """Every array back to its initial values where this field touched it (cost ∝ the field's size)."""
        t = self.touched[: int(self.state[3])]
        self.g[t], self.rhs[t] = np.inf, np.inf
        if self.gref.shape[0]:
            self.gref[t] = np.inf
        self.came[t], self.gcame[t], self.pos[t] = -1, -1, -1
        self.mark[t] = 0
        self.mark[self.goals] = 0
        self.mark[self.xcells] = 0
        self.state[3] = 0

    def _seed_goals(self, hc: np.ndarray, alt: tuple) -> None:
        """The goal cells at rhs 0 in the open list (the first query)."""
        size = 0
        for c in self.goals:
            c = int(c)
            self.rhs[c] = 0.0
            if not self.mark[c] & _TOUCHED:
                self.touched[int(self.state[3])] = c
                self.state[3] += 1
            self.mark[c] |= _GOAL | _TOUCHED
            self.hf[size], self.hg[size], self.hn[size] = 0.0, 0.0, c
            self.pos[c] = size
            size += 1
        self.state[0] = size
        self._rekey(hc, alt)
        self._pending_goals = False

    def _rekey(self, hc: np.ndarray, alt: tuple[Any, Any, Any]) -> None:
        _rekey(self.w, self.free, hc, *alt, self.g, self.rhs, self.gref, self.hf, self.hg, self.hn, self.pos,
               int(self.state[0]))  # fmt: skip
        self.keys_h2 = hc[3] > -math.inf
        self.need_rekey = False

    def update(self, graph: tuple[np.ndarray, ...], changed: np.ndarray) -> int:
        """Bring the field to a new graph (free, obstacles, cost flat arrays, factor (a, b)) that differs from
        the current one at most at the flat ``changed`` cells; returns the number of cells invalidated."""
        cost1, fab1 = graph[2], graph[3]
        if not np.array_equal(fab1, self.fab) or (cost1.shape[0] == 0) != (self.cost.shape[0] == 0):
            raise ValueError("a field's cost factor setting cannot change")
        c = np.asarray(changed, dtype=np.int64)
        rose = self.costs_rose(graph, c)
        if not rose:  # a cost went down: the heuristic's C no longer bounds
            self.cref = None
            self.need_rekey = self.need_rekey or self.keys_h2
        return self._apply(graph, self.sdisc, c, rose)

    def costs_rose(self, graph: tuple[np.ndarray, ...], changed: np.ndarray) -> bool:
        """No move of ``graph`` (free, obstacles, cost, factor) is cheaper than on the field's graph, which
        it differs from at most at the flat ``changed`` cells: no cell became passable, no obstacle went, no
        cost fell."""
        free1, obst1, cost1 = graph[0], graph[1], graph[2]
        c = changed
        rose = not (free1[c] & ~self.free[c]).any() and not (self.obst[c] & ~obst1[c]).any()
        if rose and cost1.shape[0]:
            rose = bool((cost1[c] >= self.cost[c]).all())
        return rose

    def _apply(
        self, graph: tuple[np.ndarray, ...], sdisc: np.ndarray, changed: np.ndarray, rose: bool = False
    ) -> int:
        """`update` to ``graph`` with the start's pads in ``sdisc`` (they let diagonal moves pass); ``rose``:
        no move got cheaper (the kernel then skips the cells whose rhs cannot change)."""
        if self._pending_goals or not len(changed):
            self.free, self.obst, self.cost, self.fab = graph
            self.sdisc = sdisc
            return 0
        assert self.heuristic is not None  # a field that has seen a query
        hc, alt = self.heuristic
        if self.cref is None:
            hc = np.array([hc[0], hc[1], hc[2], -math.inf])
        free1, obst1, cost1, _ = graph
        changed = np.asarray(changed, dtype=np.int64)
        self.hf, self.hg, self.hn, tails = _update(
            self.w, self.h, changed, self.free, self.obst, self.cost, self.sdisc, free1, obst1, cost1, sdisc,
            self.fab, self.gdisc, self.cc, self.res, hc, *alt, self.g, self.rhs, self.gref, self.came,
            self.gcame, self.pos, self.hf, self.hg, self.hn, self.mark, self.touched, self.queue, self.state,
            bool(rose),
        )  # fmt: skip
        nq = int(self.state[8])
        _clear_marks(self.mark, tails, self.w, self.h, _SEEN, False)
        _clear_marks(self.mark, self.queue[:nq], self.w, self.h, _SEEN | _DROP, True)
        self.free, self.obst, self.cost, self.sdisc = free1, obst1, cost1, sdisc
        self.invalidated += nq
        if nq:
            self._gref_cells.append(self.queue[:nq].copy())
        return nq

    def _disc_cells(self, sdisc: np.ndarray) -> np.ndarray:
        """The flat lethal cells of the box round a start disc (its pads among them)."""
        if sdisc[2] < 0:
            return np.zeros(0, dtype=np.int64)
        r = math.sqrt(sdisc[2])
        x0, x1 = max(0, math.floor(sdisc[0] - r) - 1), min(self.w, math.ceil(sdisc[0] + r) + 2)
        y0, y1 = max(0, math.floor(sdisc[1] - r) - 1), min(self.h, math.ceil(sdisc[1] + r) + 2)
        yy, xx = np.mgrid[y0:y1, x0:x1]
        cells = (yy * self.w + xx).reshape(-1)
        return cells[~self.free[cells]]

    # ------------------------------------------------------------------ queries
    def query(
        self,
        start: int,
        start_disc: tuple[float, float, float] | None,
        alt: AltBounds | Callable[[np.ndarray, np.ndarray], AltBounds | None] | None,
        *,
        budget: int,
        deadline: Any = None,
    ) -> RepairResult:
        """The optimal way from flat cell ``start`` (its pads in ``start_disc``) to the goal; ``alt``: the
        landmark bounds of the cost from the start (`Landmarks.bounds`) or None. ``deadline()`` (True when
        the time is up) is asked every ``budget`` expansions: then the status is RUNNING (the field stays
        valid for the next query). ``alt`` may also be a function of the start's exits (flat cells, the cost
        of the way from the start to each over its pads) that gives those bounds: every way from the start
        leaves its pads by an exit, so bounds towards the exits at their exact costs are as tight as bounds
        towards the start itself (bounds towards every cell round the pads, at a lower bound of their
        costs, lose up to the pads' width on every cell)."""
        sx, sy = start % self.w, start // self.w
        hc = np.array([float(sx), float(sy), self.res, -math.inf])
        sdisc, box = self._start_box(start, start_disc)
        xcells, xoff, xprev, prev, clash = _exits(
            self.w, self.h, self.free, self.obst, self.cost, self.fab, sdisc, self.gdisc, start, self.cc,
            self.res, box,
        )  # fmt: skip
        if clash:
            return RepairResult(EXHAUSTED, np.zeros(0, np.int64), math.inf, 0, 0, False, clash=True)
        if callable(alt):  # bounds towards the exits at their exact costs
            alt = alt(xcells, xoff)
        alt_args: tuple[Any, Any, Any] = alt if alt is not None else (np.zeros((0, 1)), _EMPTY_F8, _EMPTY_F8)
        rekeyed = self._prepare(start, sdisc, hc, alt_args, xcells)
        e0 = int(self.state[1])
        status = self._expand_until(hc, alt_args, xcells, xoff, budget, deadline)
        expansions = int(self.state[1]) - e0
        inv, self.invalidated = self.invalidated, 0
        total = xoff + self.g[xcells]
        if status == RUNNING or not len(xcells) or not np.isfinite(total).any():
            self.last_way = None
            return RepairResult(status, np.zeros(0, np.int64), math.inf, expansions, inv, rekeyed)
        j = int(np.argmin(total))
        cells, xi = self._way(start, box, int(xcells[j]), int(xprev[j]), prev)
        self.cref, self.ref_start = float(total[j]), (start, sdisc.tobytes())  # the heuristic's C next time
        self.last_way = LastWay(cells, xi, self.ref_start)
        for c in self._gref_cells:
            self.gref[c] = np.inf
        self._gref_cells.clear()
        return RepairResult(FOUND, cells, float(total[j]), expansions, inv, rekeyed)

    def start_disc(self, start: int, start_disc: tuple[float, float, float] | None) -> np.ndarray:
        """The kernels' disc of the start's pads (as a query from ``start`` makes it)."""
        return self._start_box(start, start_disc)[0]

    def _start_box(
        self, start: int, start_disc: tuple[float, float, float] | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(the kernels' disc of the start's pads, the box x0, x1, y0, y1 of the start and its pads)."""
        w, h = self.w, self.h
        sx, sy = start % w, start // w
        if start_disc is None:
            return _NO_DISC, np.array([sx, sx + 1, sy, sy + 1], dtype=np.int64)
        cx, cy, r = start_disc
        x0, x1 = max(0, math.floor(cx - r) - 1), min(w, math.ceil(cx + r) + 2)
        y0, y1 = max(0, math.floor(cy - r) - 1), min(h, math.ceil(cy + r) + 2)
        box = np.array([min(x0, sx), max(x1, sx + 1), min(y0, sy), max(y1, sy + 1)], dtype=np.int64)
        return np.array([cx, cy, r * r + 1e-9]), box

    def _prepare(
        self, start: int, sdisc: np.ndarray, hc: np.ndarray, alt: tuple[Any, Any, Any], xcells: np.ndarray
    ) -> bool:
        """The field made ready for a query from ``start``: the moves past moved pads changed, the heuristic's
        C set (``hc[3]``) where it bounds, the exits marked, the goals seeded or the open list re-keyed for a
        new heuristic. Returns whether it was re-keyed."""
        if not np.array_equal(sdisc, self.sdisc):  # the pads moved with the start: diagonals past them
            moved = np.union1d(self._disc_cells(self.sdisc), self._disc_cells(sdisc))
            self.cref = None
            self._apply((self.free, self.obst, self.cost, self.fab), sdisc, moved)
        if self.cref is not None and self.ref_start == (start, sdisc.tobytes()):
            hc[3] = self.cref
        self.mark[self.xcells] &= np.uint8(~_EXIT & 0xFF)
        self.xcells = xcells
        self.mark[xcells] |= _EXIT
        rekeyed = False
        if self._pending_goals:
            self._seed_goals(hc, alt)
        elif self.need_rekey or not self._same_heuristic(hc, alt):
            self._rekey(hc, alt)
            rekeyed = True
        self.keys_h2 = self.keys_h2 or hc[3] > -math.inf
        self.heuristic = (hc, alt)
        return rekeyed

    def _expand_until(
        self, hc: np.ndarray, alt: tuple[Any, Any, Any], xcells: np.ndarray, xoff: np.ndarray, budget: int,
        deadline: Any,
    ) -> int:  # fmt: skip
        """Runs the kernel (`gerona.planning.grid_lpa._run`) in chunks of ``budget`` expansions until the
        way from the exits is settled, the open list is empty or ``deadline()``; the status."""
        w, h = self.w, self.h
        fstate = np.array([float(np.min(xoff + self.g[xcells], initial=np.inf))])
        self.state[4:8] = (w, 0, h, 0)
        self.state[2] = RUNNING
        while True:
            if deadline is not None and deadline():
                return RUNNING
            self.hf, self.hg, self.hn = _run(
                w, h, self.free, self.obst, self.cost, self.fab, self.sdisc, self.gdisc, self.cc, self.res,
                hc, *alt,
                self.g, self.rhs, self.gref, self.came, self.gcame, self.pos, self.hf, self.hg, self.hn,
                self.mark, xcells, xoff, self.touched, self.state, fstate, int(budget),
            )  # fmt: skip
            status = int(self.state[2])
            if status != RUNNING:
                return status

    def _way(
        self, start: int, box: np.ndarray, exit_cell: int, exit_prev: int, prev: np.ndarray
    ) -> tuple[np.ndarray, int]:
        """The cells start → ``exit_cell`` over the start's pads (``prev`` of `_exits`), then along ``came``
        to the goal, and the index of ``exit_cell`` among them."""
        w = self.w
        tail = _trace(exit_cell, w, self.rhs, self.came, w * self.h + 1)
        if not len(tail):
            raise RuntimeError("grid repair: the cost-to-goal field lost its way to the goal")
        head = [exit_cell]
        a = exit_prev
        bw = int(box[1] - box[0])
        while a >= 0:
            head.append(a)
            a = int(prev[(a // w - box[2]) * bw + (a % w - box[0])]) if a != start else -1
        return np.concatenate((np.array(head[::-1][:-1], dtype=np.int64), tail)), len(head) - 1

    def _same_heuristic(self, hc: np.ndarray, alt: tuple) -> bool:
        if self.heuristic is None:
            return False
        hc0, alt0 = self.heuristic
        if not np.array_equal(hc0[:3], hc[:3]) or alt0[0] is not alt[0]:
            return False
        return bool(np.array_equal(alt0[1], alt[1]) and np.array_equal(alt0[2], alt[2]))

    @property
    def expansions(self) -> int:
        return int(self.state[1])

    def settled_box(self) -> tuple[int, int, int, int]:
        """(x0, x1, y0, y1): the box of the cells the last query expanded."""
        x0, x1, y0, y1 = (int(v) for v in self.state[4:8])
        return (x0, x1, y0, y1) if x1 > x0 else (0, 0, 0, 0)


def changed_cells(
    old: tuple[np.ndarray, np.ndarray, np.ndarray], new: tuple[np.ndarray, np.ndarray, np.ndarray],
    boxes: list[tuple[int, int, int, int]] | None, shape: tuple[int, int],
) -> np.ndarray:
    """Flat cells where (free, obstacles, cost) (flat arrays; cost may be empty) of ``old`` and ``new``
    differ, looked for in ``boxes`` ((y0, x0, y1, x1); None: everywhere)."""
    h, w = shape
    if boxes is None:
        boxes = [(0, 0, h, w)]
    out = []
    for y0, x0, y1, x1 in boxes:
        if y1 <= y0 or x1 <= x0:
            continue
        views = [(a.reshape(h, w)[y0:y1, x0:x1], b.reshape(h, w)[y0:y1, x0:x1])
                 for a, b in zip(old, new, strict=True) if a.shape[0] and a is not b]  # fmt: skip
        if not views:
            continue
        diff = np.zeros((y1 - y0, x1 - x0), dtype=bool)
        for a, b in views:
            diff |= a != b
        yy, xx = np.nonzero(diff)
        out.append((yy + y0) * w + (xx + x0))
    if len(out) == 1:  # one box: its cells in row-major order, each once
        return out[0].astype(np.int64, copy=False)
    return np.unique(np.concatenate(out)) if out else np.zeros(0, dtype=np.int64)


#: Grids up to this many cells keep a goal's cost-to-goal field (`field_search`; ≈ 23 bytes per cell on top
#: of the layer's 20: the 16 M cells of a 4000² grid plan without it, within 1 GiB).
FIELD_MAX_CELLS = 5_000_000
#: The kept field of the last goal planned to, per root layer of a lineage, and the arrays of fields let go
#: (`clear_fields`), per cell count: the next field reuses them.
_FIELDS: weakref.WeakKeyDictionary[Any, tuple[tuple, RepairField]] = weakref.WeakKeyDictionary()
_SPARE_FIELDS: dict[int, RepairField] = {}


def clear_fields() -> None:
    """Forget the kept fields (the next plan to every goal starts from nothing)."""
    for _, field in list(_FIELDS.values()):
        _SPARE_FIELDS[field.w * field.h] = field
    _FIELDS.clear()


def field_search(
    layer: Any,
    graph: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    goals: np.ndarray,
    discs: list[tuple[float, float, float] | None],
    start: int,
    alt: AltBounds | Callable[[np.ndarray, np.ndarray], AltBounds | None] | None,
    corner_cutting: bool,
    cost_weight: float,
    late: Any,
    budget: int,
    tolerance: float = 0.0,
    bounds_to: Callable[[int], AltBounds | None] | None = None,
) -> tuple[PlanStatus, np.ndarray, dict[str, Any]] | None:
    """The grid planner's search on the kept field of the goal cells ``goals`` (flat) on ``layer`` (an
    `InflationLayer`; ``graph`` its flat cells, `gerona.planning.grid_cells._flat_graph`): the field of the
    last plan to them on the layer's lineage brought to this layer where the two differ, or a new one,
    then queried from flat cell ``start`` (``discs``: the start's and the goal's pads; ``alt``: landmark
    bounds of the cost from the start, or a function of the start's exits that gives them,
    `RepairField.query`; ``tolerance``: a changed layer may be answered by a detour of the last way whose
    cost is proven within 1 + tolerance of the optimum, `gerona.planning.grid_detour`, whose search takes
    the landmark bounds towards a cell from ``bounds_to``). Returns (a `PlanStatus`: SUCCESS, TIMEOUT or
    NO_PATH_FOUND; the path's cells; diagnostics), or None where the field does not apply (a grid above
    `FIELD_MAX_CELLS`, goal cells among the start's pads, the start's pads touching the goal's)."""
    grid = layer.grid
    shape = (grid.height, grid.width)
    if shape[0] * shape[1] > FIELD_MAX_CELLS:
        return None
    if discs[0] is not None:
        cx, cy, r = discs[0]
        if (np.hypot(goals % grid.width + 0.5 - cx, goals // grid.width + 0.5 - cy) <= r + 2.0).any():
            return None
    goal_disc = discs[1] if len(discs) > 1 else None
    key = (goals.tobytes(), goal_disc, corner_cutting, cost_weight, graph[2].shape[0] == 0)
    root = layer.lineage()[-1]
    entry = _FIELDS.get(root)
    changed = 0
    if entry is not None and entry[0] == key:
        field = entry[1]
        old = field.layer()
        if old is not layer:
            boxes = old.changed_boxes(layer, costs_only=True) if old is not None else None
            cells = changed_cells((field.free, field.obst, field.cost), graph[:3], boxes, shape)
            changed = len(cells)
            way = detour(field, graph, cells, start, field.start_disc(start, discs[0]), tolerance, bounds_to)
            if way is not None:  # the field is brought to this layer by the next exact plan (module doc)
                return PlanStatus.SUCCESS, way.cells, _detour_diag(way, changed, grid.width)
            field.update(graph, cells)
            field.layer = weakref.ref(layer)
        how = "incremental repair of the cached cost-to-goal field (LPA*)"
    else:
        spare = entry[1] if entry is not None else _SPARE_FIELDS.pop(shape[0] * shape[1], None)
        field = RepairField(shape, goals, res=grid.resolution, corner_cutting=corner_cutting,
                            goal_disc=goal_disc, graph=graph, spare=spare)  # fmt: skip
        field.layer = weakref.ref(layer)
        _FIELDS[root] = (key, field)
        how = "reverse A* (goal to start), kept as a cost-to-goal field"
    if alt is not None:
        how += ", landmark heuristic"
    found = field.query(start, discs[0], alt, budget=budget, deadline=late)
    if found.clash:
        return None
    diag: dict[str, Any] = {"expansions": found.expansions}
    if found.status == RUNNING:
        return PlanStatus.TIMEOUT, np.empty(0, np.int64), diag
    if not len(found.cells):
        return PlanStatus.NO_PATH_FOUND, np.empty(0, np.int64), diag
    cells, w = found.cells, grid.width
    diag = {"search": how, "rounds": 1, "window": list(field.settled_box()),
            "goal_cell": [int(cells[-1] % w), int(cells[-1] // w)], "cells": len(cells),
            "expansions": found.expansions, "changed_cells": changed, "invalidated_cells": found.invalidated,
            "rekeyed": found.rekeyed}  # fmt: skip
    return PlanStatus.SUCCESS, cells, diag


def _detour_diag(found: grid_detour.Detour, changed: int, w: int) -> dict[str, Any]:
    return {
        "search": "detour of the last way round the change (gerona.planning.grid_detour)",
        "rounds": 1,
        "goal_cell": [int(found.cells[-1] % w), int(found.cells[-1] // w)],
        "cells": len(found.cells),
        "expansions": found.expansions,
        "changed_cells": changed,
        "invalidated_cells": 0,
        "replan_bound": found.bound,
        "replan_lower_bound": found.lower_bound,
    }


_READY: list[bool] = []


def ready() -> None:
    """Load the compiled kernels once per process (see `gerona.planning.grid_search.ready`)."""
    if _READY:
        return

    def ro(a: np.ndarray) -> np.ndarray:  # the planner's arrays are read-only views (one compiled variant)
        a.setflags(write=False)
        return a

    grid_detour.ready()
    free, free2 = np.ones(9, dtype=bool), np.ones(9, dtype=bool)
    free2[4] = False
    for cost in (np.zeros(0), np.zeros(9)):
        graph = (ro(free.copy()), ro(np.zeros(9, dtype=bool)), ro(cost), np.array([1.0, 0.0]))
        field = RepairField((3, 3), np.array([8]), res=1.0, corner_cutting=False, goal_disc=None, graph=graph)
        field.query(0, (0.5, 0.5, 1.0), None, budget=100)
        field.update((ro(free2.copy()), graph[1], graph[2], graph[3]), np.array([4]))
        field.query(0, None, None, budget=100)
    _READY.append(True)


__all__ = ["FOUND", "RepairField", "RepairResult", "changed_cells", "clear_fields", "field_search", "ready"]
