"""The compiled successor step of the Hybrid-A* lattice (`gerona.planning.hybrid_kernels`) against the
Python loop it replaces: every primitive's end pose, direction, bin key and cost (steering change,
direction switch, cost layer) bit for bit, the same kind (skipped, proven free by the look-up, to check),
and an arc proven free exactly when `FootprintChecker.arc_free` says so — for the car and the unicycle
primitive sets, forward and reverse, near obstacles and the grid's edge."""

from __future__ import annotations

import math
from array import array

import numpy as np
import pytest

from gerona.planning import hybrid_kernels as hk
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.grid import OccupancyGrid
from gerona.planning.kinematic_params import KinematicParams
from gerona.planning.motion_models import MotionSet, car_primitives, unicycle_primitives
from gerona.robots.footprint import Footprint

CELL_M, BINS = 0.1, 72


def _reference(ch: FootprintChecker, motion: MotionSet, cost: tuple, node: tuple) -> list[tuple]:
    """(kind, x, y, θ, cost, direction, key) per primitive, as the Python loop computed them."""
    x, y, th, g, pd, last = node
    costs, cost_inv, cost_w = cost
    binv, two_pi = 1.0 / CELL_M, 2.0 * math.pi
    nxb, hb = math.ceil(ch.size_x * binv) + 1, BINS / two_pi
    c, s = math.cos(th), math.sin(th)
    out = []
    for prim in motion.prims:
        d, si, _, ex, ey, eth, bx, by, sweep, _, pcost, sw_extra, _, plen, rot, _ = prim
        nx, ny, nth = x + c * ex - s * ey, y + s * ex + c * ey, th + eth
        if (rot and last >= motion.n_steer) or not (0.0 <= nx < ch.size_x and 0.0 <= ny < ch.size_y):
            out.append((hk.SKIP,))
            continue
        nd = d or pd
        cell = int(ny * binv) * nxb + int(nx * binv)
        key = (cell * BINS + int((nth % two_pi) * hb) % BINS) * 2 + (nd < 0)
        g2 = g + pcost + motion.steer_change[last][si] + (sw_extra if pd and d and d != pd else 0.0)
        if plen:
            g2 += plen * costs[int(ny * cost_inv) * cost_w + int(nx * cost_inv)]
        fx, fy = (
            (x + c * bx - s * by) * ch.clear_inv_res + 1.0,
            (y + s * bx + c * by) * ch.clear_inv_res + 1.0,
        )
        free = (
            0.0 <= fx < ch.clear_w
            and 0.0 <= fy < ch.clear_h
            and ch.clear[int(fy) * ch.clear_w + int(fx)] >= sweep
        )
        out.append((hk.FREE if free else hk.CHECK, nx, ny, nth, g2, nd, key))
    return out


@pytest.mark.parametrize("model", ["car", "unicycle"])
def test_successors_and_arcs_equal_the_python_loop(model: str) -> None:
    rng = np.random.default_rng(5)
    occ = rng.random((80, 100)) < 0.02
    occ[:, 50:] = False  # open space on the right: motions the look-up proves free
    occ[30:34, 10:60] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    ch = FootprintChecker(grid, Footprint.rectangle(0.6, 0.4))
    p = KinematicParams()
    motion = (
        car_primitives(p, ch, 1.0, 0.5, 0.3, 0.1, True)
        if model == "car"
        else unicycle_primitives(p, ch, 0.5, 0.3, 0.1, True)
    )
    flat = rng.uniform(0.0, 2.0, grid.width * grid.height)
    cost = (array("d", flat.tobytes()), 1.0 / grid.resolution, grid.width)
    pack = hk.PackedPrims.of(motion.prims, motion.steer_change)
    kf, ki, values = hk.expansion_consts(ch, CELL_M, BINS, cost)
    rot = [bool(prim[14]) for prim in motion.prims]
    kinds_seen = set()
    for _ in range(400):
        node = (float(rng.uniform(-0.1, ch.size_x + 0.1)), float(rng.uniform(-0.1, ch.size_y + 0.1)),
                float(rng.uniform(-7.0, 7.0)), float(rng.uniform(0.0, 30.0)), int(rng.integers(-1, 2)),
                int(rng.integers(0, len(motion.steer_change))))  # fmt: skip
        x, y, th, g, pd, last = node
        turned = last >= motion.n_steer
        hk.successors(x, y, th, g, pd, turned, pack.steer_change[last], pack.pf, pack.pi, kf, ki, ch.clear_np,
                      values, pack.out_f, pack.out_i)  # fmt: skip
        want = _reference(ch, motion, cost, node)
        todo = []
        for k, ref in enumerate(want):
            kind = int(pack.out_i[k, 0])
            assert kind == ref[0]
            kinds_seen.add(kind)
            if kind == hk.SKIP:
                continue
            assert tuple(pack.out_f[k].tolist()) == ref[1:5]
            assert (int(pack.out_i[k, 1]), int(pack.out_i[k, 2])) == ref[5:7]
            if kind == hk.CHECK and not rot[k]:
                todo.append(k)
        pack.todo[: len(todo)] = todo
        hk.arcs_free(
            *ch.kernel_arrays, x, y, th, pack.todo, len(todo), pack.pf, pack.pi, pack.samples, pack.ok
        )
        for j, k in enumerate(todo):
            assert bool(pack.ok[j]) == ch.arc_free(x, y, th, motion.prims[k][9])
    assert kinds_seen == {hk.SKIP, hk.FREE, hk.CHECK}
