"""Restructuring of the search tree (thesis §5.3.3, original-framework §6.1 step 5).

After the initial search only the leaves are kept; each is reconnected to the root by **one
constant-curvature arc** of the car-like model, re-scored, and discarded if the arc violates a
constraint; the best valid one wins, and if none is valid the best non-restructured path is used. Every
restructured local path therefore has constant curvature (thesis Fig. 5.9). "Best" (``rank``): the
original takes the lowest score of the new leaf (``"score"``); the default takes the leaf with the best
search value h + score whose arc is valid (``"value"``), since the arc score alone prefers straight arcs
that leave the path (see the planner's module notes).

Geometry (rear-axle points, original-framework §6.1; with the default zero offset the rear axle is the
reference point): with the leaf's rear axle at (a_x, a_y) in the root's rear-axle frame, a = |(a_x, a_y)|, h =
a_y, the circle through both tangent to the root heading has R = a²/(2h), i.e. κ = 2h/a²; the arc turns by
θ_n = 2·atan2(h, a_x) (= sign(R)·acos(1 − a²/(2R²)), the original's form).
Rejected: leaves more than π/2 off the root heading (a_x ≤ 0) and arcs with atan(L|κ|) > TH.

Leaves are measured lazily — in value order, or ("score") best lower bound first (the level,
curvature and curvature-change scorers need no measurement) — so only a few chunks are ever measured.
An arc longer than the look-ahead ends at the look-ahead.

Deviations from the original (original-framework §6.1):
- the constraints are checked along the whole arc (poses every ``check_step_m``, heading included), not
  only at the new leaf and at ¼, ½, ¾ of the root–leaf *chord*; a straight reconnection is checked too;
- a leaf whose reconnection fails is left untouched (the original leaves it pointing at a discarded
  copy of its parent, then reads invalid memory if it is the best node);
- *new*: points of the global path may compete as extra leaves (``targets``), and the "value" ranking may
  add a consistency term, the distance of a candidate's end from the previous local path (``previous``,
  ``consistency``); see the planner's module notes for why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gerona.local.tree import Batch, NodeTree, arc_poses

if TYPE_CHECKING:
    from gerona.local.variants import Evaluator


@dataclass(frozen=True, slots=True)
class Reconnection:
    """The winning single-arc path root → leaf: ``kappa`` (rear-axle curvature, 1/m), ``length_m`` (rear-axle
    arc length), the new leaf pose (m, m, rad), its ``score``, the tree ``leaf`` it replaces, whether it
    was an existing root child (``direct``) and the least obstacle distance of the poses checked along it."""

    kappa: float
    length_m: float
    x: float
    y: float
    th: float
    score: float
    leaf: int
    direct: bool
    min_clearance_m: float


def restructure(
    tree: NodeTree,
    leaves: np.ndarray,
    ev: Evaluator,
    *,
    offset_m: float,
    step_m: float,
    kappa_max: float,
    check_step_m: float,
    path_ds_m: float,
    rank: str = "score",
    max_length_m: float = math.inf,
    chunk: int = 0,
    targets: np.ndarray | None = None,
    previous: np.ndarray | None = None,
    consistency: float = 0.0,
) -> Reconnection | None:
    """Reconnect ``leaves`` (tree indices, root excluded) to the root; the best valid arc or None.

    ``offset_m``: reference point ahead of the rear axle (see :mod:`gerona.local.tree`); an arc longer
    than ``max_length_m`` (the look-ahead) ends there. ``rank``: ``"score"`` (the original: the valid
    reconnection with the lowest score wins) or ``"value"`` (the leaf with the best search value whose
    reconnection is valid wins, its search value = h + score of the branch it replaces; a branch that is
    already one constant-curvature arc is taken as it is, unmeasured). The candidates are measured
    lazily in chunks of ``chunk`` (0: 4 for "value", 16 for "score"): for "score" in the order of a lower
    bound of their score that needs no measurement (``ev.score_floor``: level, curvature and
    curvature-change terms), only while that bound is below the best valid score so far. Leaves whose
    parent is the root compete with their own score.

    ``targets`` (K×2, world frame; *new*, see the module notes): points of the global path that compete as
    extra leaves of level ``max_depth`` (rear-axle points; leaf index −1). For "value" they are measured
    first and rank by the value h + score of their arc's end; for "score" like the other leaves.
    ``previous`` (M×2, world frame; *new*): the previous local path, extended along its end tangent; with
    "value", ``consistency`` × the distance (m) of a candidate's end from it is added to its key, so that
    successive local paths keep to one side of an obstacle instead of flipping between near-equal ones.
    """
    n_tg = 0 if targets is None else len(targets)
    if leaves.size == 0 and n_tg == 0:
        return None
    is_direct = tree.parent[leaves] == 0
    direct = leaves[is_direct]
    arcs = _Arcs.of(
        tree, leaves[~is_direct], ev, targets, offset_m=offset_m, kappa_max=kappa_max,
        max_length_m=max_length_m, check_step_m=check_step_m, path_ds_m=path_ds_m,
    )  # fmt: skip
    chunk = chunk or (4 if rank == "value" else 16)  # "value": the first few candidates usually win
    if rank == "value":  # the best leaf of the search whose single arc is valid
        return _best_by_value(arcs, direct, step_m, chunk, previous, consistency)
    return _best_by_score(arcs, direct, step_m, chunk)


@dataclass
class _Arcs:
    """The reconnection candidates: for each (``cand``: tree index, −1 a global-path target) the arc
    root → its rear-axle point (``kappa``, ``length``), its new leaf pose (``nx``, ``ny``, ``th_new``) and
    its level; ``u`` the fractions of the arc at which its poses are checked."""

    tree: NodeTree
    ev: Evaluator
    offset_m: float
    path_ds_m: float
    cand: np.ndarray
    levels: np.ndarray
    kappa: np.ndarray
    length: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    th_new: np.ndarray
    half_width: int
    u: np.ndarray

    @classmethod
    def of(
        cls, tree: NodeTree, cand: np.ndarray, ev: Evaluator, targets: np.ndarray | None, *,
        offset_m: float, kappa_max: float, max_length_m: float, check_step_m: float, path_ds_m: float,
    ) -> _Arcs:  # fmt: skip
        """The arcs to the leaves ``cand`` (parent not the root) and the ``targets``; the arcs of leaves more
        than π/2 off the root heading or steeper than ``kappa_max`` are left out (module doc)."""
        rx, ry, rth = float(tree.x[0]), float(tree.y[0]), float(tree.th[0])
        rc, rs = math.cos(rth), math.sin(rth)
        # rear-axle point of each leaf in the root's rear-axle frame
        lth = tree.th[cand]
        olx = tree.x[cand] - offset_m * np.cos(lth)
        oly = tree.y[cand] - offset_m * np.sin(lth)
        levels = tree.level[cand]
        if targets is not None and len(targets):
            n_tg = len(targets)
            olx, oly = np.concatenate((olx, targets[:, 0])), np.concatenate((oly, targets[:, 1]))
            cand = np.concatenate((cand, np.full(n_tg, -1, dtype=np.int64)))
            levels = np.concatenate((levels, np.full(n_tg, ev.max_depth, dtype=np.int64)))
        ex, ey = olx - (rx - offset_m * rc), oly - (ry - offset_m * rs)
        ax, ay = rc * ex + rs * ey, -rs * ex + rc * ey
        a2 = ax * ax + ay * ay
        kappa = 2.0 * ay / np.maximum(a2, 1e-18)
        ok = (ax > 0.0) & (np.abs(kappa) <= kappa_max * (1.0 + 1e-9))
        cols = (cand, olx, oly, kappa, ax, ay, a2, levels)
        cand, olx, oly, kappa, ax, ay, a2, levels = (v[ok] for v in cols)
        straight = np.abs(kappa) < 1e-9
        kappa = np.where(straight, 0.0, kappa)
        theta_n = 2.0 * np.arctan2(ay, ax)
        length = np.where(straight, np.sqrt(a2), theta_n / np.where(straight, 1.0, kappa))
        th_new = rth + theta_n
        nx, ny = olx + offset_m * np.cos(th_new), oly + offset_m * np.sin(th_new)
        long = np.flatnonzero(length > max_length_m)
        if long.size:  # keep the local path within the look-ahead: end the arc there
            n = long.size
            xs, ys, ths = arc_poses(
                np.full(n, rx), np.full(n, ry), np.full(n, rth), kappa[long], np.full(n, max_length_m),
                offset_m, np.ones(1),
            )  # fmt: skip
            nx[long], ny[long], th_new[long], length[long] = xs[:, 0], ys[:, 0], ths[:, 0], max_length_m
        half_width = math.ceil((0.5 * float(length.max(initial=0.0)) + 0.5) / path_ds_m) + 2
        n_check = max(1, math.ceil(float(length.max(initial=0.0)) / check_step_m))
        u = np.arange(1, n_check + 1) / n_check  # poses along each arc, the new leaf last
        return cls(tree, ev, offset_m, path_ds_m, cand, levels, kappa, length, nx, ny, th_new, half_width, u)

    def measured(self, sel: np.ndarray) -> tuple[Batch, np.ndarray, np.ndarray]:
        """Measure and constrain every pose along the reconnections ``sel`` (one batch) and score their
        new leaves; (leaf rows, mask of the valid arcs, minimal obstacle distance along each arc)."""
        tree, ev, u, kappa, length = self.tree, self.ev, self.u, self.kappa, self.length
        e, n_check = sel.size, self.u.size
        rx, ry, rth = float(tree.x[0]), float(tree.y[0]), float(tree.th[0])
        xs, ys, ths = arc_poses(
            np.full(e, rx), np.full(e, ry), np.full(e, rth), kappa[sel], length[sel], self.offset_m, u
        )
        q = Batch.new(
            xs.size, x=xs.ravel(), y=ys.ravel(), th=ths.ravel(), kappa=np.repeat(kappa[sel], n_check),
            level=np.repeat(self.levels[sel], n_check),
            seg=(tree.seg[0] + np.round(length[sel][:, None] * u / self.path_ds_m).astype(np.int64)).ravel(),
        )  # fmt: skip
        ev.measure(q, self.half_width)
        good = np.all(ev.feasible(q).reshape(e, n_check), axis=1)
        leaf = q.take(np.arange(e) * n_check + n_check - 1)
        ev.score(leaf, np.full(e, tree.d2p[0]), np.full(e, tree.kappa[0]))
        return leaf, good, q["d2o"].reshape(e, n_check).min(axis=1)

    def reconnection(self, i: int, c: Batch, w: int, clear: np.ndarray) -> Reconnection:
        """Candidate ``i`` as measured in row ``w`` of ``c`` (`measured`)."""
        return Reconnection(
            float(self.kappa[i]), float(self.length[i]), float(c["x"][w]), float(c["y"][w]),
            float(c["th"][w]), float(c["score"][w]), int(self.cand[i]), False, float(clear[w]),
        )  # fmt: skip


def _as_is(tree: NodeTree, j: int, step_m: float, length_m: float | None = None,
           kappa: float | None = None, clear: float | None = None) -> Reconnection:  # fmt: skip
    """The branch root → ``j`` as it stands (a root child: one step; else the arc found by `_one_arc`)."""
    return Reconnection(
        float(tree.kappa[j]) if kappa is None else kappa, step_m if length_m is None else length_m,
        float(tree.x[j]), float(tree.y[j]), float(tree.th[j]), float(tree.score[j]), j, True,
        float(tree.d2o[j]) if clear is None else clear,
    )  # fmt: skip


def _one_arc(
    kap_l: list[float], par_l: list[int], d2o_l: list[float], j: int
) -> tuple[float, int, float] | None:
    """The branch root → j, if it is one constant-curvature arc (nothing to measure): its curvature, its
    number of steps and its least obstacle distance; else None."""
    k0, clear, n = kap_l[j], math.inf, 0
    while j > 0:
        if kap_l[j] != k0:
            return None
        clear, n, j = min(clear, d2o_l[j]), n + 1, par_l[j]
    return None if n == 0 else (k0, n, clear)


def _best_by_value(
    arcs: _Arcs,
    direct: np.ndarray,
    step_m: float,
    chunk: int,
    previous: np.ndarray | None,
    consistency: float,
) -> Reconnection | None:
    """``rank="value"``: the leaf with the best search value whose reconnection is valid (`restructure`)."""
    tree, cand = arcs.tree, arcs.cand
    is_tg = cand < 0
    keys = np.concatenate((tree.value[np.maximum(cand, 0)], tree.value[direct]))
    kinds = np.concatenate((np.arange(cand.size), -1 - np.arange(direct.size)))
    tg_rec: dict[int, Reconnection] = {}
    if is_tg.any():  # the global-path targets: measured at once, ranked by their own value
        sel = np.flatnonzero(is_tg)
        c, good, clear = arcs.measured(sel)
        keys[sel] = np.where(good, c["value"], np.inf)
        tg_rec = {int(i): arcs.reconnection(int(i), c, w, clear) for w, i in enumerate(sel) if good[w]}
        keep = np.isfinite(keys)
        keys, kinds = keys[keep], kinds[keep]
    if previous is not None and consistency > 0.0 and keys.size:
        ends = np.vstack(
            (np.column_stack((arcs.nx, arcs.ny)), np.column_stack((tree.x[direct], tree.y[direct])))
        )
        keys = keys + consistency * _distance_to_polyline(ends[kinds_index(kinds, cand.size)], previous)
    order_l = kinds[np.argsort(keys, kind="stable")].tolist()
    n_tree = tree.n
    kap_l, par_l, d2o_l = (a[:n_tree].tolist() for a in (tree.kappa, tree.parent, tree.d2o))
    start = 0
    while start < len(order_l):
        if order_l[start] in tg_rec:  # a valid global-path target (measured already) ranks here
            return tg_rec[order_l[start]]
        end = start + 1  # a block: up to `chunk` leaves, not beyond the next target
        while end < len(order_l) and end - start < chunk and order_l[end] not in tg_rec:
            end += 1
        block = order_l[start:end]
        start = end
        leaf = [int(direct[-1 - k]) if k < 0 else int(cand[k]) for k in block]
        block_arcs = [k for k in block if k >= 0]
        bc, bgood, bclear = (
            (None, None, None) if block_arcs else (Batch.new(0), np.zeros(0, bool), np.zeros(0))
        )
        valid: dict[int, int] = {}
        for pos, k in enumerate(block):
            one = _one_arc(kap_l, par_l, d2o_l, leaf[pos])
            if one is not None:  # valid as it stands: every node of the arc passed the constraints
                k0, n, clear_one = one
                return _as_is(tree, leaf[pos], step_m, n * step_m, k0, clear_one)
            if bc is None:  # measure the rest of the block once
                rest = np.array([a for a in block_arcs if block.index(a) >= pos], dtype=np.int64)
                bc, bgood, bclear = arcs.measured(rest)
                valid = {int(i): w for w, i in enumerate(rest) if bgood[w]}
            if k in valid and bclear is not None:
                return arcs.reconnection(k, bc, valid[k], bclear)
    return None


def _best_by_score(arcs: _Arcs, direct: np.ndarray, step_m: float, chunk: int) -> Reconnection | None:
    """``rank="score"`` (the original): the valid reconnection with the lowest score, measured in the order
    of a lower bound of the score while that bound is below the best so far (`restructure`)."""
    tree = arcs.tree
    best: Reconnection | None = (
        _as_is(tree, int(direct[np.argmin(tree.score[direct])]), step_m) if direct.size else None
    )
    floor = arcs.ev.score_floor(arcs.kappa, arcs.levels, float(tree.d2p[0]), float(tree.kappa[0]))
    order = np.argsort(floor, kind="stable")
    for start in range(0, order.size, chunk):
        sel = order[start : start + chunk]
        if best is not None and floor[sel[0]] >= best.score:
            break
        c, good, clear = arcs.measured(sel)
        if best is not None:
            good &= c["score"] < best.score
        k = np.flatnonzero(good)
        if k.size:
            w = int(k[np.argmin(c["score"][k])])
            best = arcs.reconnection(int(sel[w]), c, w, clear)
    return best


def kinds_index(kinds: np.ndarray, n_cand: int) -> np.ndarray:
    """Row of each ranked entry (``kinds``: k ≥ 0 a reconnection candidate, −1 − j the direct leaf j) in
    the stacked [candidates; direct leaves] arrays."""
    return np.where(kinds >= 0, kinds, n_cand - 1 - kinds)


def _distance_to_polyline(pts: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance (m) from each point (P×2) to the polyline ``line`` (M×2, M ≥ 2), vectorised."""
    a, b = line[:-1], line[1:]
    d = b - a
    len2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    r = pts[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("pmj,mj->pm", r, d) / len2, 0.0, 1.0)
    e = r - t[..., None] * d[None, :, :]
    return np.sqrt(np.einsum("pmj,pmj->pm", e, e).min(axis=1))
