"""The compiled pose checks (`gerona.planning.footprint_kernels`): the exact test answers as a shapely
polygon of the box against every blocked cell square does (touching = collision), the faster levels never
accept what it refuses, a motion is free exactly when a Python loop of pose checks over its samples says
so, and a pose that is not a number is never free."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from gerona.planning import footprint_kernels
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.grid import OccupancyGrid
from gerona.planning.motion_models import _rotation_probe
from gerona.robots.footprint import Footprint

RES = 0.05


def _grid(seed: int) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    occ = rng.random((90, 110)) < 0.0015
    occ[:, :2] = occ[:, -2:] = occ[:2, :] = occ[-2:, :] = True
    occ[40:44, 20:70] = True
    return OccupancyGrid.from_array(occ, RES)


def _exact(ch: FootprintChecker, x: float, y: float, yaw: float, inflate: float) -> bool:
    """The box (grown by ``inflate``) as a shapely polygon: inside the grid, and touching no blocked cell
    square."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = ch.hl + inflate, ch.hw + inflate
    bx, by = x + c * ch.cx - s * ch.cy, y + s * ch.cx + c * ch.cy
    corners = [
        (bx + c * u - s * v, by + s * u + c * v) for u, v in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))
    ]
    rect = shapely.Polygon(corners)
    x0, y0, x1, y1 = rect.bounds
    if x0 < 0.0 or y0 < 0.0 or x1 > ch.size_x or y1 > ch.size_y:
        return False
    jj, ii = np.nonzero(ch.blocked)
    cells = shapely.box(ii * ch.res, jj * ch.res, (ii + 1) * ch.res, (jj + 1) * ch.res)
    return not bool(shapely.intersects(rect, cells).any())


def _checker(grid: OccupancyGrid, kind: str) -> FootprintChecker:
    if kind == "car":
        return FootprintChecker(grid, Footprint.rectangle(1.2, 0.6, center_x_m=0.4), margin_m=0.05)
    return FootprintChecker(grid, Footprint.rectangle(0.7, 0.55))


@pytest.mark.parametrize("kind", ["car", "skid"])
def test_pose_checks_agree_with_the_exact_rectangle_test(kind: str) -> None:
    grid = _grid(1)
    ch = _checker(grid, kind)
    rng = np.random.default_rng(7)
    n = 600
    xs, ys = rng.uniform(-0.2, grid.width * RES + 0.2, n), rng.uniform(-0.2, grid.height * RES + 0.2, n)
    ts, grow = rng.uniform(-math.pi, math.pi, n), rng.choice([0.0, 0.02, 0.1], n)
    exact = np.array([_exact(ch, *p) for p in zip(xs, ys, ts, grow, strict=True)])
    compiled = np.array([ch.pose_free_exact(*p) for p in zip(xs, ys, ts, grow, strict=True)])
    fast = np.array([ch.pose_free(*p) for p in zip(xs, ys, ts, grow, strict=True)])
    assert (compiled == exact).all()
    assert not (fast & ~exact).any()  # the disc levels never accept what the exact test refuses
    assert exact.sum() > 50 and (~exact).sum() > 50
    # the levels before the exact test decide most free poses in open space, and agree with it there
    assert (fast == exact).mean() > 0.95
    free = np.flatnonzero(fast & (grow == 0.0))
    assert ch.poses_free(xs[free], ys[free], ts[free])
    some = np.concatenate((free[:20], np.flatnonzero(~exact & (grow == 0.0))[:1]))
    assert not ch.poses_free(xs[some], ys[some], ts[some])


@pytest.mark.parametrize("kind", ["car", "skid"])
def test_motions_are_free_exactly_when_every_sample_pose_is(kind: str) -> None:
    grid = _grid(2)
    ch = _checker(grid, kind)
    rng = np.random.default_rng(11)
    probes = [ch.arc_probe(k, d, 0.06) for k in (0.0, 0.8, -1.5) for d in (0.3, -0.3)]
    turn = _rotation_probe(ch, 0.9, 0.06)
    seen = set()
    for _ in range(300):
        x, y, yaw = rng.uniform(0.5, 5.0), rng.uniform(0.5, 4.0), rng.uniform(-math.pi, math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        for probe in probes:
            centre = ch.clearance(x + c * probe[0] - s * probe[1], y + s * probe[0] + c * probe[1])
            want = centre >= probe[2] or all(
                ch.pose_free(x + c * dx - s * dy, y + s * dx + c * dy, yaw + dth, probe[4])
                for dx, dy, dth in probe[3]
            )
            assert ch.arc_free(x, y, yaw, probe) == want
            seen.add(want)
        known = rng.choice([0.0, 0.3, math.inf])
        half = abs(turn[3][0][2])
        want = all(
            ch.pose_free(x + c * dx - s * dy, y + s * dx + c * dy, yaw + dth, turn[4])
            for dx, dy, dth in turn[3]
            if abs(dth) + half > known
        )
        assert ch.turn_free(x, y, yaw, turn, known) == want
    assert seen == {True, False}


def test_a_pose_that_is_not_a_number_is_not_free() -> None:
    ch = _checker(_grid(3), "skid")
    for pose in ((math.nan, 1.0, 0.0), (1.0, math.nan, 0.0), (1.0, 1.0, math.nan), (math.inf, 1.0, 0.0)):
        assert not ch.pose_free(*pose) and not ch.pose_free_exact(*pose)
        assert not ch.poses_free(*(np.array([v]) for v in pose))


def test_integer_and_numpy_poses_are_checked_as_floats() -> None:
    ch = _checker(_grid(4), "skid")
    assert ch.pose_free(4.0, 1.0, 0.0) and ch.pose_free_exact(4.0, 1.0, 0.0)  # compiled for floats
    compiled = len(footprint_kernels.pose_free.signatures), len(footprint_kernels.pose_free_exact.signatures)
    for x, y in ((4, 1), (2, 2)):  # one pose free, one not
        fx, fy = float(x), float(y)
        for pose in ((x, y, 0), (np.float32(x), np.int64(y), 0.0)):
            assert ch.pose_free(*pose) == ch.pose_free(fx, fy, 0.0)
            assert ch.pose_free_exact(*pose) == ch.pose_free_exact(fx, fy, 0.0)
    assert not ch.pose_free_exact(2.0, 2.0, 0.0)
    # no new compiled signature for other number types (no compile inside a plan)
    assert (
        len(footprint_kernels.pose_free.signatures),
        len(footprint_kernels.pose_free_exact.signatures),
    ) == compiled


def _numpy_free_turns(table, x: float, y: float, yaw: float) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """`TurnTable.free_turns` as the numpy formulation computed it (every blocked cell of the window)."""
    ch = table.checker
    res, reach = ch.res, table.reach
    if x - reach < 0.0 or y - reach < 0.0 or x + reach > ch.size_x or y + reach > ch.size_y:
        return 0.0, 0.0
    i0, i1 = math.floor((x - reach) / res), math.floor((x + reach) / res) + 1
    j0, j1 = math.floor((y - reach) / res), math.floor((y + reach) / res) + 1
    jj, ii = np.nonzero(ch.blocked[j0:j1, i0:i1])
    if len(ii) == 0:
        return math.inf, math.inf
    dx, dy = (ii + (i0 + 0.5)) * res - x, (jj + (j0 + 0.5)) * res - y
    r = np.hypot(dx, dy)
    near = r < reach - table.dr
    if not near.any():
        return math.inf, math.inf
    ri = (r[near] / table.dr).astype(np.int64)
    bearing = np.mod(np.arctan2(dy[near], dx[near]) - yaw, 2.0 * math.pi)
    ai = np.minimum((bearing / table.da).astype(np.int64), table.ccw.shape[1] - 1)
    return (
        max(0.0, float(table.ccw[ri, ai].min()) - table.da),
        max(0.0, float(table.cw[ri, ai].min()) - table.da),
    )


def test_free_turns_equal_the_numpy_formulation() -> None:
    """The compiled turn bound (`footprint_kernels.free_turns`) is the numpy one's, bit for bit: near
    obstacles, in the open (inf) and by the grid's edge (0)."""
    rng = np.random.default_rng(7)
    ch = FootprintChecker(_grid(2), Footprint.rectangle(0.7, 0.5, center_x_m=0.1))
    table = ch.turn_table()
    seen = set()
    for _ in range(3000):
        x, y = float(rng.uniform(-0.2, ch.size_x + 0.2)), float(rng.uniform(-0.2, ch.size_y + 0.2))
        yaw = float(rng.uniform(-7.0, 7.0))
        got, want = table.free_turns(x, y, yaw), _numpy_free_turns(table, x, y, yaw)
        assert got == want
        seen.add("edge" if want == (0.0, 0.0) else "open" if math.isinf(want[0]) else "near")
    assert seen == {"edge", "open", "near"}
