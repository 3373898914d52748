"""Seeded start/goal queries of ``gerona bench navigate`` on a map, the same for every robot.

How they are drawn (:func:`candidate_pairs`): the map's known-free cells (value 0) farther than
`DRAW_CLEARANCE_M` from every occupied or unknown cell are the free space of the inflated map; a pose is one
of them drawn uniformly (a uniform offset within the cell) with a uniform heading in [−π, π); a pair is two
such poses at least `MIN_DISTANCE_M` apart (straight line). The stream of pairs depends on the map and the
seed only, never on a robot.

A robot uses the first ``n`` pairs of that stream that suit it (:func:`robot_queries`): at both poses its
footprint, grown by `FIT_MARGIN_M`, fits at the drawn heading (the exact rectangle test on the map, unknown
cells blocking) and a disc of its circumscribed radius about its reference point is free (it is not boxed
in: it could turn there); and the goal is reachable **for the footprint** — start and goal poses lie in one
connected component of the free configuration space (x, y, heading) of the footprint grown by
`REACH_MARGIN_M` (`gerona.planning.footprint_space`: every pose of a free voxel keeps the grown footprint
off the map, so a chain of them is a collision-free way every kinematics can drive; it never counts a query
only a disc of the inscribed radius could drive, as the lethal zone of the cost layer would). So a smaller
robot sees every query a larger one sees that lies early in the stream, and a few more where only it fits.

A query's route (:func:`route_length_m`, for the run's time limit): the shortest 8-connected way between its
two poses over the cells farther than `ROUTE_CLEARANCE_M` from every occupied or unknown cell, where no preset
is narrower — a lower bound of every robot's way that still sees the detours the map forces (a goal behind
a wall is 17 m away in a straight line and 60 m by the only way round on the warehouse).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import ndimage

from gerona.planning.grid import OccupancyGrid
from gerona.robots import RobotModel

#: Distance (m) from occupied and unknown cells below which no pose is drawn (the inflated map).
DRAW_CLEARANCE_M = 0.2
#: Margin (m) the footprint keeps from the map at a drawn pose: more than the kinematic planner's footprint
#: check keeps (`gerona.navigation.plan.KINEMATIC_COLLISION_MARGIN_M`), so every planner accepts the pose.
FIT_MARGIN_M = 0.2
#: Margin (m) round the footprint of the reachability test: the navigation planner's smallest margin
#: (`gerona.planning.footprint_plan.FALLBACK_MARGINS_M`, the bare footprint), so that every drawn query has a
#: plan. The voxels add their own growth (half a cell diagonal and the turn within a heading bin: ≈ 5 cm for
#: the Summit XL on a 5 cm map), so a way through voxel centres keeps about that much room.
REACH_MARGIN_M = 0.0
#: Smallest straight-line distance (m) between start and goal.
MIN_DISTANCE_M = 2.0
#: Candidate pairs looked at per robot before giving up (a robot that fits almost nowhere).
MAX_CANDIDATES = 20_000
#: Clearance (m) of the cells a query's route runs through: the smallest inscribed radius of the presets.
ROUTE_CLEARANCE_M = 0.15


@dataclass(frozen=True)
class Query:
    """One start/goal pair: its index in the map's stream of pairs, start and goal (x, y, yaw) in m, rad."""

    index: int
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    @property
    def distance_m(self) -> float:
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])


class RouteGraph:
    """The 8-connected graph of a map's cells farther than `ROUTE_CLEARANCE_M` from occupied and unknown
    cells (built once per map, searched once per query)."""

    def __init__(self, grid: OccupancyGrid) -> None:
        from gerona.planning.heuristics import distance_graph

        blocked = grid.occupied_mask(unknown_is_occupied=True)
        free = ndimage.distance_transform_edt(~blocked) * grid.resolution > ROUTE_CLEARANCE_M
        self.grid = grid
        self.free = free
        self.graph = distance_graph(free, grid.resolution)

    def _cell(self, pose: tuple[float, float, float]) -> int | None:
        ix, iy = self.grid.world_to_cell(pose[0], pose[1])
        if not self.grid.in_bounds(ix, iy) or not self.free[iy, ix]:
            return None
        return int(iy) * self.grid.width + int(ix)

    def length_m(self, start: tuple[float, float, float], goal: tuple[float, float, float]) -> float:
        """The route between two poses (m, at least the straight line); the straight line where either pose
        lies off the route cells or no route joins them."""
        from gerona.planning.grid_fields import bounded_field

        straight = math.hypot(goal[0] - start[0], goal[1] - start[1])
        a, b = self._cell(start), self._cell(goal)
        if a is None or b is None:
            return straight
        _, d = bounded_field(
            self.graph, self.grid.width, self.grid.resolution, np.array([a]), b, alpha=1.0, beta=0.0
        )
        return max(straight, d) if math.isfinite(d) else straight


def route_length_m(grid: OccupancyGrid, query: Query) -> float:
    """``query``'s route on ``grid`` (module docstring; one `RouteGraph`, built for each call — use a
    `RouteGraph` for many queries)."""
    return RouteGraph(grid).length_m(query.start, query.goal)


def _free_cells(grid: OccupancyGrid) -> np.ndarray:
    blocked = grid.occupied_mask(unknown_is_occupied=True)
    dist = ndimage.distance_transform_edt(~blocked) * grid.resolution
    return np.flatnonzero((grid.data.ravel() == 0) & (dist.ravel() > DRAW_CLEARANCE_M))


def candidate_pairs(grid: OccupancyGrid, seed: int) -> Iterator[Query]:
    """The map's seeded stream of start/goal pairs (module docstring); endless."""
    free = _free_cells(grid)
    rng = np.random.default_rng(seed)

    def pose() -> tuple[float, float, float]:
        cell = int(free[rng.integers(len(free))])
        iy, ix = divmod(cell, grid.width)
        x, y = grid.cell_to_world(ix + rng.uniform(-0.5, 0.5), iy + rng.uniform(-0.5, 0.5))
        return float(x), float(y), float(rng.uniform(-math.pi, math.pi))

    index = 0
    while True:
        s, g = pose(), pose()
        if math.hypot(g[0] - s[0], g[1] - s[1]) >= MIN_DISTANCE_M:
            yield Query(index, s, g)
            index += 1


class _RobotFit:
    """Whether a pose suits ``robot`` on ``grid``: footprint fit and the component of its configuration
    space."""

    def __init__(self, grid: OccupancyGrid, robot: RobotModel) -> None:
        from gerona.planning.footprint_check import FootprintChecker
        from gerona.planning.footprint_space import FootprintSpace
        from gerona.planning.inflation import InflationParams, inflation_layer

        self.grid = grid
        self.checker = FootprintChecker(grid, robot.footprint, margin_m=FIT_MARGIN_M)
        r_out = float(robot.footprint.radius)
        self.boxed_in = inflation_layer(grid, InflationParams(r_out, r_out, unknown="lethal")).lethal
        self.space = FootprintSpace.build(grid, robot.footprint, margin_m=REACH_MARGIN_M)

    def component(self, pose: tuple[float, float, float]) -> int:
        """The component of the pose in the footprint's configuration space (0: the pose does not suit the
        robot)."""
        x, y, yaw = pose
        ix, iy = self.grid.world_to_cell(x, y)
        if not self.grid.in_bounds(ix, iy) or self.boxed_in[iy, ix]:
            return 0
        lx, ly = self.grid.origin.to_local(x, y)
        if not self.checker.pose_free_exact(lx, ly, yaw - self.grid.origin.yaw):
            return 0
        return self.space.component(x, y, yaw)


def robot_queries(grid: OccupancyGrid, robot: RobotModel, n: int, seed: int) -> list[Query]:
    """The first ``n`` pairs of the map's stream (seed ``seed``) that suit ``robot`` (module docstring);
    fewer if `MAX_CANDIDATES` pairs are not enough."""
    fit = _RobotFit(grid, robot)
    out: list[Query] = []
    for q in candidate_pairs(grid, seed):
        if len(out) >= n or q.index >= MAX_CANDIDATES:
            break
        a = fit.component(q.start)
        if a and a == fit.component(q.goal):
            out.append(q)
    return out


@cache
def cached_queries(map_name: str, robot_name: str, n: int, seed: int) -> tuple[Query, ...]:
    """`robot_queries` for a built-in map and robot preset by name (cached per process)."""
    from gerona.planning.maps import builtin_map, load_map
    from gerona.robots import get_preset

    f = builtin_map(map_name)
    assert f is not None, map_name
    return tuple(robot_queries(load_map(f), get_preset(robot_name), n, seed))
