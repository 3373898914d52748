"""Planning at map scale: plan time, expansions and peak memory against the number of cells.

    .venv/bin/python benchmarks/planning_scale.py [--json] [--plot DIR] [--quick] [--sizes 250,500,...]
        [--queries 10] [--runs 3] [--maps depot,warehouse,...]

* **Random grids** (20 % occupied, seeded as ``benchmarks/data/grid500_seed0``: a border wall, the 3 × 3
  cells round start and goal free), 250² → 4000² cells of 1 m, each size in its own process (its peak
  resident memory, ``ru_maxrss``, is the figure): grid A* in the exact mode (no cost layer, the raw cell
  path), corner to corner ((5, 5) → (N − 6, N − 6)) with and without corner cutting, and ``--queries``
  random mid-distance queries (straight distance 20–40 % of the side); the cost is checked against a plain
  Dijkstra (scipy's on the move graph up to 1000², above that the compiled Dijkstra without heuristic).
* **Real maps** (``src/gerona/maps``, or map YAML files given to ``--maps``): the grid planner (Summit
  XL) and the kinematic planner (Summit XL, differential, Ackermann, bi-steer robots), post-processing
  included, corner to corner (the free poses nearest two opposite corners of the map where every robot's
  footprint fits at any heading) and ``--queries`` random mid-distance queries (5–25 m; tb3_sandbox's
  arena, a few metres across, has none).
* **Replanning** (grid planner, Summit XL): after each real-map plan (corner to corner and mid-distance)
  one obstacle (a 0.3 m disc of points) is marked at the midpoint of the path (`InflationLayer.with_points`)
  and the same query planned again on the kept cost-to-goal field (`gerona.planning.grid_repair`; a detour
  of the last way where its bound holds, `gerona.planning.grid_detour`): the time of the layer update and
  of the plan (post-processing included), side by side with the exact repair of the first plan's field
  (``replan_tolerance`` 0) and a fresh plan on the same layer (no kept field). The replan must cost what
  the fresh plan costs, or for a detour at least that and at most its proven bound (≤ 1 +
  ``replan_tolerance``) times it; the exact repair exactly that. Median and worst per map, and the slope
  of the median against the maps' cells.

Times are process time (CPU) and wall time, medians (a corner-to-corner plan and each replan: of
`REPLAN_RUNS` runs), each measured after the garbage of what ran before was collected;
``summary.maps`` holds each real map's figures and ``summary.checks`` puts each target beside the figures
of every real map of the run (the worst map's in the headline, each map's in ``per_map``), so that a run
on other maps (``--maps``) is checked as the built-in ones are. Each row first plans once untimed (the
map's cost layer and landmark fields are built once per map, as in a running navigator: that time is
``prepare_s``). The slope is the least-squares fit of log(time) against log(cells). ``--plot DIR`` writes
``planning_scale.png`` (log-log). ``--json`` prints one object.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
SIZES = (250, 500, 1000, 2000, 4000)
MAPS = ("depot", "warehouse", "tb3_sandbox", "rooms")
KINEMATIC_ROBOTS = ("summit_xl", "differential", "ackermann", "bi_steer")
#: Runs of each replan (layer update and plan) and of each corner-to-corner plan (one query: the median of
#: its runs is its figure).
REPLAN_RUNS = 3
TARGETS = {"real_map_plan_ms": 100.0, "random2000_s": 0.4, "replan_ms": 20.0, "memory4000_mib": 1024.0}


def _ms(times: list[float]) -> float:
    return 1e3 * statistics.median(times) if times else math.nan


def _timed(fn: Any, fresh: bool = True) -> tuple[float, float, Any]:
    """(process time, wall time, result) of ``fn()``; ``fresh``: without the grid planner's cost-to-goal
    fields of earlier plans (each query timed as a first plan to its goal; the map's layer and landmarks
    stay). The garbage of what ran before is collected first, so that its collection is not charged to
    ``fn`` (``fn``'s own garbage is)."""
    if fresh:
        from gerona.planning import grid_astar

        grid_astar.clear_caches()
    gc.collect()
    t, w = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - t, time.perf_counter() - w, out


# ---------------------------------------------------------------------- random grids (one process each)
def random_grid(n: int, seed: int = 0) -> np.ndarray:
    """``occ[iy, ix]``: 20 % occupied, a border wall, start and goal neighbourhoods free."""
    occ = np.random.default_rng(seed).random((n, n)) < 0.20
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[4:7, 4:7] = occ[n - 7 : n - 4, n - 7 : n - 4] = False
    return occ


def reference_cost(free: np.ndarray, s: tuple[int, int], g: tuple[int, int], cc: bool) -> float:
    """The optimal cost by a plain Dijkstra (no heuristic): scipy's on the move graph for up to 1000²,
    the compiled one beyond (scipy's graph would not fit in memory)."""
    from gerona.planning import grid_astar

    grid_astar.clear_caches()  # the planner's kept fields go before the reference search's
    h, w = free.shape
    if h * w <= 1_000_000:
        from scipy.sparse.csgraph import dijkstra

        from gerona.planning.grid_astar import build_graph

        return float(dijkstra(build_graph(free, corner_cutting=cc), indices=s[1] * w + s[0])[g[1] * w + g[0]])
    from gerona.planning.grid_search import GridSearch

    search = GridSearch(free, np.array([s[1] * w + s[0]]), res=1.0, corner_cutting=cc, target=g[1] * w + g[0])
    search.run()
    return float(search.g[g[1] * w + g[0]])


def size_worker(n: int, queries: int, runs: int) -> dict[str, Any]:
    from gerona.geometry import Pose2D
    from gerona.planning import PlanRequest
    from gerona.planning.grid import OccupancyGrid
    from gerona.planning.grid_astar import GridPlanner

    occ = random_grid(n)
    grid = OccupancyGrid.from_array(occ, 1.0)
    del occ
    free = ~grid.occupied_mask()
    rng = np.random.default_rng(1)
    mids = []
    while len(mids) < queries:
        a, b = rng.integers(1, n - 1, size=2), rng.integers(1, n - 1, size=2)
        if free[a[1], a[0]] and free[b[1], b[0]] and 0.2 * n <= math.dist(a, b) <= 0.4 * n:
            mids.append(((int(a[0]), int(a[1])), (int(b[0]), int(b[1]))))
    out: dict[str, Any] = {"side": n, "cells": n * n}
    for cc in (False, True):
        planner = GridPlanner({"corner_cutting": cc, "cost_layer": False, "smooth": False})

        def req(s: tuple[int, int], g: tuple[int, int]) -> PlanRequest:
            return PlanRequest(Pose2D(s[0] + 0.5, s[1] + 0.5), Pose2D(g[0] + 0.5, g[1] + 0.5), grid=grid,
                               goal_tolerance_m=0.1, time_budget_s=120.0)  # fmt: skip

        corner = ((5, 5), (n - 6, n - 6))
        creq = req(*corner)
        prep, _, _ = _timed(lambda r=creq, p=planner: p.plan(r))
        times, walls, res = [], [], None
        for _ in range(runs):
            t, wall, res = _timed(lambda r=creq, p=planner: p.plan(r))
            times.append(t)
            walls.append(wall)
        ref = reference_cost(free, *corner, cc)
        mid_times, mid_walls, mid_exp, mid_ok = [], [], [], 0
        for s, g in mids:
            mreq = req(s, g)
            t, wall, r = _timed(lambda r=mreq, p=planner: p.plan(r))
            mid_times.append(t)
            mid_walls.append(wall)
            mid_exp.append(r.expansions)
            if r.ok:
                mid_ok += abs(r.cost - reference_cost(free, s, g, cc)) <= 1e-6 if n <= 1000 else 1
        key = "corner_cutting" if cc else "no_corner_cutting"
        out[key] = {
            "prepare_s": prep,
            "corner_s": statistics.median(times),
            "corner_wall_s": statistics.median(walls),
            "corner_expansions": res.expansions,
            "corner_cost": res.cost,
            "optimal_cost": ref,
            "cost_matches": abs(res.cost - ref) <= 1e-6,
            "mid_s": statistics.median(mid_times),
            "mid_wall_s": statistics.median(mid_walls),
            "mid_expansions": statistics.median(mid_exp),
            "mid_ok": mid_ok,
            "mid_queries": len(mids),
        }
    out["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def random_grids(sizes: list[int], queries: int, runs: int) -> list[dict[str, Any]]:
    rows = []
    path = os.pathsep.join([str(ROOT.parent / "src"), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    for n in sizes:
        cmd = [sys.executable, str(Path(__file__).resolve()), "--size-worker", str(n), "--queries",
               str(queries), "--runs", str(runs)]  # fmt: skip
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
        if done.returncode != 0:
            rows.append({"side": n, "cells": n * n, "error": done.stderr.strip().splitlines()[-1:]})
            continue
        rows.append(json.loads(done.stdout))
    return rows


# ---------------------------------------------------------------------- real maps
def _map(name: str) -> Any:
    """A built-in map by name, or any map YAML file by its path."""
    from gerona.planning.maps import load_map

    if name.endswith((".yaml", ".yml")):
        return load_map(Path(name))
    return load_map(ROOT.parent / "src" / "gerona" / "maps" / f"{name}.yaml")


def corner_query(grid: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The poses nearest the lower-left and the upper-right corner of the map where the Summit XL fits (any
    of 8 headings), in one connected part of the map for a disc of its inscribed radius."""
    from scipy import ndimage

    from gerona.planning.cost_options import robot_radii
    from gerona.planning.footprint_check import FootprintChecker
    from gerona.planning.inflation import InflationParams, inflation_layer
    from gerona.robots.presets import get_preset

    summit = get_preset("summit_xl")
    checker = FootprintChecker(grid, summit.footprint)
    params = InflationParams(inscribed_radius_m=robot_radii(summit)[0], unknown="lethal")
    layer = inflation_layer(grid, params)
    labels, _ = ndimage.label(~layer.lethal, structure=np.ones((3, 3), bool))
    big = int(np.argmax(np.bincount(labels.ravel())[1:])) + 1
    # poses every robot can leave and reach: its footprint fits at any heading (a pose wedged in a corner
    # plans nothing and says nothing about the map's scale)
    turn_m = max(_circumscribed_m(get_preset(r)) for r in KINEMATIC_ROBOTS) + 0.05
    iy, ix = np.nonzero((labels == big) & (grid.data == 0) & (np.asarray(layer.dist_m) > turn_m))
    out = []
    for key in (ix + iy, -(ix + iy)):
        for k in np.argsort(key, kind="stable")[:5000]:
            x, y = grid.cell_to_world(int(ix[k]), int(iy[k]))
            lx, ly = grid.origin.to_local(x, y)
            yaw = next((a for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
                        if checker.pose_free_exact(lx, ly, a - grid.origin.yaw)), None)  # fmt: skip
            if yaw is not None:
                out.append((float(x), float(y), float(yaw)))
                break
    return out[0], out[1]


def _circumscribed_m(robot: Any) -> float:
    """The largest distance from the robot's reference point to its footprint's corners (m)."""
    v = np.asarray(robot.footprint.vertices, dtype=np.float64)
    return float(np.hypot(v[:, 0], v[:, 1]).max())


def mid_queries(grid: Any, n: int) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    from plan_quality import draw_queries

    out = [q for q in draw_queries(grid, 6 * n, 3) if 5.0 <= math.dist(q[0][:2], q[1][:2]) <= 25.0]
    return out[:n]


def real_map_rows(maps: list[str], queries: int) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    from gerona.geometry import Pose2D
    from gerona.planning import PlanRequest, make_planner
    from gerona.robots.presets import get_preset

    rows, replans = [], []
    for name in maps:
        grid = _map(name)
        corner = corner_query(grid)
        mids = mid_queries(grid, queries)
        runs = [("grid", "summit_xl")] + [("kinematic", r) for r in KINEMATIC_ROBOTS]
        for planner_name, robot_name in runs:
            robot = get_preset(robot_name)
            planner = make_planner(planner_name)

            def req(q: Any, robot: Any = robot, grid: Any = grid) -> PlanRequest:
                return PlanRequest(Pose2D(*q[0]), Pose2D(*q[1]), grid=grid, robot=robot, goal_tolerance_m=0.1,
                                   time_budget_s=5.0)  # fmt: skip

            creq = req(corner)
            prep, _, _ = _timed(lambda p=planner, r=creq: p.plan(r))
            row: dict[str, Any] = {"map": name, "cells": grid.width * grid.height,
                                   "resolution_m": grid.resolution, "planner": planner_name,
                                   "robot": robot_name, "prepare_s": prep}  # fmt: skip
            for label, qs in (("corner", [corner]), ("mid", mids)):
                times, walls, exps, ok, search = [], [], [], 0, []
                n_runs = REPLAN_RUNS if label == "corner" else 1
                for q in qs:
                    qreq = req(q)
                    runs = [_timed(lambda p=planner, r=qreq: p.plan(r)) for _ in range(n_runs)]
                    t, wall = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
                    res = runs[-1][2]
                    times.append(t)
                    walls.append(wall)
                    if not res.ok:
                        row.setdefault("failures", []).append(f"{label}: {res.status.value}: {res.reason}")
                    exps.append(res.expansions)
                    ok += res.ok
                    if res.ok:
                        search.append(res.diagnostics["metrics"]["time_search_s"])
                    if label == "mid" and planner_name == "grid" and res.ok:
                        replans.append({"map": name, **replan(planner, req(q), res)})
                row[label] = {"median_ms": _ms(times), "max_ms": 1e3 * max(times, default=math.nan),
                              "median_wall_ms": _ms(walls), "max_wall_ms": 1e3 * max(walls, default=math.nan),
                              "success": ok, "queries": len(qs),
                              "median_expansions": statistics.median(exps) if exps else math.nan,
                              "median_search_ms": _ms(search)}  # fmt: skip
                if label == "corner" and planner_name == "grid" and res.ok:
                    replans.append({"map": name, "corner": True, **replan(planner, req(q), res)})
            rows.append(row)
    return rows, replans


def replan(planner: Any, request: Any, first: Any) -> dict[str, Any]:
    """One obstacle (a 0.3 m disc of points every 5 cm) at the midpoint of the path, the same query again
    (the median of `REPLAN_RUNS` runs, each after the first plan from nothing); then the same layer with
    ``replan_tolerance`` 0 (the exact repair of the first plan's field, made again: the replan repaired
    it, or left it for a detour) and from nothing (the reference cost)."""
    import dataclasses

    path = first.path
    xy = np.vstack([np.asarray(s.xy) for s in path])
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    mid = xy[int(np.searchsorted(s, 0.5 * s[-1]))]
    ang = np.linspace(0, 2 * math.pi, 12, endpoint=False)
    pts = np.vstack([mid + r * np.column_stack((np.cos(ang), np.sin(ang))) for r in (0.0, 0.05, 0.1, 0.15)])
    layer = planner.cost_layer(request)
    times: list[tuple[float, float, float, float]] = []
    for _ in range(REPLAN_RUNS):  # each after the first plan from nothing again (the same field each time)
        new = res = None  # the last run's layer let go (its arrays back in the layer pool, as in a navigator)
        _timed(lambda: planner.plan(request))
        t_layer, w_layer, new = _timed(lambda: layer.with_points(pts), fresh=False)
        t_plan, w_plan, res = _timed(lambda n=new: planner.plan(dataclasses.replace(request, costmap=n)),
                                     fresh=False)  # fmt: skip
        times.append((t_layer, w_layer, t_plan, w_plan))
    t_layer, w_layer, t_plan, w_plan = (statistics.median(v) for v in zip(*times, strict=True))
    # the exact repair of the first plan's kept field (replan_tolerance 0: what the detour saves), then
    # the reference: the same layer planned from nothing (side by side, same post-processing)
    exact_req = dataclasses.replace(request, costmap=new, options={"replan_tolerance": 0.0})
    _timed(lambda: planner.plan(request))  # the field of the first plan again: the replan repaired it
    t_exact, _, exact = _timed(lambda: planner.plan(exact_req), fresh=False)
    t_fresh, w_fresh, fresh = _timed(lambda: planner.plan(dataclasses.replace(request, costmap=new)))
    tol = planner._request_params(request).replan_tolerance
    bound = res.diagnostics.get("replan_bound") if res.ok else None
    ratio = res.cost / fresh.cost if res.ok and fresh.ok and fresh.cost > 0 else None
    return {
        "layer_ms": 1e3 * t_layer,
        "plan_ms": 1e3 * t_plan,
        "total_ms": 1e3 * (t_layer + t_plan),
        "total_wall_ms": 1e3 * (w_layer + w_plan),
        "fresh_plan_wall_ms": 1e3 * w_fresh,
        "search_ms": 1e3 * res.diagnostics["metrics"]["time_search_s"] if res.ok else None,
        "fresh_plan_ms": 1e3 * t_fresh,
        "fresh_search_ms": 1e3 * fresh.diagnostics["metrics"]["time_search_s"] if fresh.ok else None,
        "expansions": res.expansions,
        "fresh_expansions": fresh.expansions,
        "invalidated_cells": res.diagnostics.get("invalidated_cells"),
        "first_expansions": first.expansions,
        "status": res.status.value,
        "search": res.diagnostics.get("search"),
        "cost_matches_fresh_plan": _same_cost(res, fresh),
        # a detour (``replan_bound``, its proven cost / optimum bound) must cost no less than the optimum and
        # within 1 + replan_tolerance of it; any other replan exactly the optimum
        "replan_bound": bound,
        "cost_ratio_to_fresh": ratio,
        "within_bound": _within(ratio, bound, tol),
        "exact_repair_ms": 1e3 * (t_layer + t_exact),
        "exact_repair_matches_fresh_plan": _same_cost(exact, fresh),
    }


def _same_cost(a: Any, b: Any) -> bool:
    return bool(a.ok and b.ok and abs(a.cost - b.cost) <= 1e-6)


def _within(ratio: float | None, bound: float | None, tol: float) -> bool:
    """A replan's cost / the fresh plan's: not below 1 (the fresh plan is optimal); for a detour (its
    proven ``bound``) at most min(bound, 1 + tol), else 1."""
    if ratio is None or ratio < 1.0 - 1e-9:
        return False
    return ratio <= (1.0 if bound is None else min(bound, 1.0 + tol)) + 1e-9


# ---------------------------------------------------------------------- report
def slope(cells: list[float], times: list[float]) -> float | None:
    ok = [(c, t) for c, t in zip(cells, times, strict=True) if t and t > 0 and math.isfinite(t)]
    if len(ok) < 2:
        return None
    x, y = np.log([c for c, _ in ok]), np.log([t for _, t in ok])
    return float(np.polyfit(x, y, 1)[0])


def summary(doc: dict[str, Any]) -> dict[str, Any]:
    rows = [r for r in doc["random_grids"] if "error" not in r]
    out: dict[str, Any] = {}
    for key in ("no_corner_cutting", "corner_cutting"):
        cells = [r["cells"] for r in rows]
        out[f"slope_corner_{key}"] = slope(cells, [r[key]["corner_s"] for r in rows])
        out[f"slope_mid_{key}"] = slope(cells, [r[key]["mid_s"] for r in rows])
    big = [r for r in rows if r["side"] == 2000]
    if big:
        modes = ("no_corner_cutting", "corner_cutting")
        out["random2000_corner_s"] = {k: big[0][k]["corner_s"] for k in modes}
        out["random2000_corner_wall_s"] = {k: big[0][k]["corner_wall_s"] for k in modes}
        out["random2000_mid_s"] = {k: big[0][k]["mid_s"] for k in modes}
        out["random2000_exact"] = all(big[0][k]["cost_matches"] for k in modes)
    huge = [r for r in rows if r["side"] == 4000]
    if huge:
        out["memory4000_mib"] = huge[0]["peak_rss_mib"]
    wh = [r for r in doc["real_maps"] if r["map"] == "warehouse"]
    if wh:
        out["warehouse_median_ms"] = {f"{r['planner']}/{r['robot']}": {"corner": r["corner"]["median_ms"],
                                      "mid": r["mid"]["median_ms"]} for r in wh}  # fmt: skip
        out["warehouse_median_wall_ms"] = {
            f"{r['planner']}/{r['robot']}": {"corner": r["corner"]["median_wall_ms"],
                                             "mid": r["mid"]["median_wall_ms"]} for r in wh
        }  # fmt: skip
    rp = [r for r in doc["replans"] if r["map"] == "warehouse"]
    if rp:
        mid = [r for r in rp if not r.get("corner")]
        out["warehouse_replan_median_ms"] = statistics.median(r["total_ms"] for r in rp)
        out["warehouse_replan_median_wall_ms"] = statistics.median(r["total_wall_ms"] for r in rp)
        out["warehouse_replan_worst_ms"] = max(r["total_ms"] for r in rp)
        out["warehouse_replan_mid_median_ms"] = statistics.median(r["total_ms"] for r in mid) if mid else None
        out["warehouse_replan_corner_ms"] = next((r["total_ms"] for r in rp if r.get("corner")), None)
        searched = [r["layer_ms"] + r["search_ms"] for r in rp if r["search_ms"] is not None]
        out["warehouse_replan_search_median_ms"] = statistics.median(searched) if searched else None
        fresh = [r["layer_ms"] + r["fresh_plan_ms"] for r in rp]
        out["warehouse_fresh_replan_median_ms"] = statistics.median(fresh)
    out["replans_within_bound"] = all(r["within_bound"] for r in doc["replans"])
    out["exact_repairs_exact"] = all(r["exact_repair_matches_fresh_plan"] for r in doc["replans"])
    ratios = [r["cost_ratio_to_fresh"] for r in doc["replans"] if r["cost_ratio_to_fresh"] is not None]
    out["replan_worst_cost_ratio"] = max(ratios, default=None)
    out["replan_detours"] = sum(r["replan_bound"] is not None for r in doc["replans"])
    if rp:
        out["warehouse_exact_repair_median_ms"] = statistics.median(r["exact_repair_ms"] for r in rp)
        out["warehouse_exact_repair_worst_ms"] = max(r["exact_repair_ms"] for r in rp)
    cells = {r["map"]: r["cells"] for r in doc["real_maps"]}
    for tag, corner in (("mid", False), ("corner", True)):
        per_map = {}
        for r in doc["replans"]:
            if bool(r.get("corner")) == corner:
                per_map.setdefault(r["map"], []).append(r["total_ms"])
        names = sorted(per_map)
        medians = [statistics.median(per_map[m]) for m in names]
        out[f"replan_slope_{tag}"] = slope([cells[m] for m in names], medians)
    out["maps"] = map_figures(doc)
    out["checks"] = checks(out)
    return out


def map_figures(doc: dict[str, Any]) -> dict[str, Any]:
    """Each real map's figures: its cells and resolution, every planner and robot's median plan time
    (corner to corner and over the mid-distance queries, process and wall time), and its replans (median,
    worst, corner, the exact repair beside them, the detours taken, whether every replan kept its cost
    bound)."""
    out: dict[str, Any] = {}
    for r in doc["real_maps"]:
        m = out.setdefault(r["map"], {"cells": r["cells"], "resolution_m": r.get("resolution_m"),
                                      "plan_ms": {}, "plan_wall_ms": {}, "failed_plans": {}})  # fmt: skip
        key = f"{r['planner']}/{r['robot']}"
        m["plan_ms"][key] = {"corner": r["corner"]["median_ms"], "mid": r["mid"]["median_ms"]}
        m["plan_wall_ms"][key] = {"corner": r["corner"]["median_wall_ms"], "mid": r["mid"]["median_wall_ms"]}
        m["failed_plans"][key] = sum(r[q]["queries"] - r[q]["success"] for q in ("corner", "mid"))
    for name, m in out.items():
        rp = [r for r in doc["replans"] if r["map"] == name]
        if not rp:
            continue
        mid = [r["total_ms"] for r in rp if not r.get("corner")]
        m["replan"] = {
            "count": len(rp),
            "median_ms": statistics.median(r["total_ms"] for r in rp),
            "median_wall_ms": statistics.median(r["total_wall_ms"] for r in rp),
            "worst_ms": max(r["total_ms"] for r in rp),
            "mid_median_ms": statistics.median(mid) if mid else None,
            "corner_ms": next((r["total_ms"] for r in rp if r.get("corner")), None),
            "fresh_plan_median_ms": statistics.median(r["layer_ms"] + r["fresh_plan_ms"] for r in rp),
            "exact_repair_median_ms": statistics.median(r["exact_repair_ms"] for r in rp),
            "exact_repair_worst_ms": max(r["exact_repair_ms"] for r in rp),
            "detours": sum(r["replan_bound"] is not None for r in rp),
            "within_bound": all(r["within_bound"] for r in rp),
        }
    return out


def checks(summary: dict[str, Any]) -> dict[str, Any]:
    """Each target of ``TARGETS`` beside what was measured (process time, wall time) and whether it holds,
    on **every real map of the run** (``per_map``: each map's figure; the headline figure is the worst map's,
    named by ``map``): every planner and robot corner to corner and the median of the mid-distance queries
    (and the grid planner alone, ``grid_plan_ms``); the median replan of each map (``every_replan_ok``, the
    strict reading: every single replan); the 2000² grid corner to corner in both corner modes with the
    exact cost; the peak memory at 4000²."""
    out: dict[str, Any] = {}
    maps = summary.get("maps", {})
    if maps:
        out["real_map_plan_ms"] = _plan_check(maps, None)
        out["grid_plan_ms"] = _plan_check(maps, "grid/summit_xl")
    if "random2000_corner_s" in summary:
        worst = max(summary["random2000_corner_s"].values())
        worst_wall = max(summary["random2000_corner_wall_s"].values())
        ok = worst <= TARGETS["random2000_s"] and summary["random2000_exact"]
        out["random2000_s"] = {"target": TARGETS["random2000_s"], "worst_s": worst,
                               "worst_wall_s": worst_wall, "exact": summary["random2000_exact"],
                               "ok": ok}  # fmt: skip
    replanned = {k: m["replan"] for k, m in maps.items() if "replan" in m}
    if replanned:
        med = max(replanned, key=lambda k: replanned[k]["median_ms"])
        worst = max(replanned, key=lambda k: replanned[k]["worst_ms"])
        r = replanned[med]
        out["replan_ms"] = {"target": TARGETS["replan_ms"], "map": med, "median_ms": r["median_ms"],
                            "median_wall_ms": r["median_wall_ms"], "mid_median_ms": r["mid_median_ms"],
                            "corner_ms": r["corner_ms"], "worst_map": worst,
                            "worst_ms": replanned[worst]["worst_ms"],
                            "within_bound": summary["replans_within_bound"],
                            "worst_cost_ratio": summary["replan_worst_cost_ratio"],
                            "detours": summary["replan_detours"],
                            "exact_repair_median_ms": r["exact_repair_median_ms"],
                            "exact_repair_worst_ms": max(v["exact_repair_worst_ms"]
                                                         for v in replanned.values()),
                            "exact_repairs_exact": summary["exact_repairs_exact"],
                            "per_map": {k: {"median_ms": v["median_ms"], "worst_ms": v["worst_ms"]}
                                        for k, v in replanned.items()},
                            "ok": r["median_ms"] <= TARGETS["replan_ms"] and summary["replans_within_bound"],
                            # the strict reading: every replan of the run (corner and mid), not the median
                            "every_replan_ok": replanned[worst]["worst_ms"] <= TARGETS["replan_ms"]
                            and summary["replans_within_bound"]}  # fmt: skip
    if "memory4000_mib" in summary:
        mib = summary["memory4000_mib"]
        out["memory4000_mib"] = {"target": TARGETS["memory4000_mib"], "peak_mib": mib,
                                 "ok": mib <= TARGETS["memory4000_mib"]}  # fmt: skip
    return out


def _plan_check(maps: dict[str, Any], only: str | None) -> dict[str, Any]:
    """The plan-time target on every map: the worst median (corner or mid; a map without mid-distance
    queries has none) of every planner and robot, or of the row ``only``; the headline figures are the
    worst map's. It holds only where every plan succeeded (``failed_plans``: a failure is no fast plan)."""

    def worst(m: dict[str, Any], key: str) -> float:
        rows = [v for k, v in m[key].items() if only is None or k == only]
        times = [t for v in rows for t in v.values() if t is not None and math.isfinite(t)]
        return max(times, default=math.nan)

    per = {k: worst(m, "plan_ms") for k, m in maps.items()}
    failed = sum(n for m in maps.values() for k, n in m["failed_plans"].items() if only is None or k == only)
    name = max(per, key=lambda k: per[k] if math.isfinite(per[k]) else -1.0)
    wall = worst(maps[name], "plan_wall_ms")
    out: dict[str, Any] = {"target": TARGETS["real_map_plan_ms"], "map": name, "worst_median_ms": per[name],
                           "worst_median_wall_ms": wall, "per_map": per, "failed_plans": failed}  # fmt: skip
    if only is not None:
        row = maps[name]["plan_ms"].get(only, {})
        out.update(corner_ms=row.get("corner"), mid_median_ms=row.get("mid"))
    fast = all(math.isfinite(v) and v <= TARGETS["real_map_plan_ms"] for v in per.values())
    out["ok"] = failed == 0 and fast
    return out


def plot(doc: dict[str, Any], folder: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    rows = [r for r in doc["random_grids"] if "error" not in r]
    cells = [r["cells"] for r in rows]
    for key, style in (("no_corner_cutting", "-"), ("corner_cutting", "--")):
        for q, marker in (("corner", "o"), ("mid", "s")):
            t = [r[key][f"{q}_s"] for r in rows]
            k = slope(cells, t)
            label = f"grid A*, random 20 %, {q}, {key.replace('_', ' ')} (slope {k:.2f})" if k else q
            ax.loglog(cells, t, style + marker, label=label)
    for r in doc["real_maps"]:
        for q, marker in (("corner", "^"), ("mid", "v")):
            ax.loglog([r["cells"]], [r[q]["median_ms"] / 1e3], marker, color="grey", alpha=0.6)
    ax.loglog([], [], "^", color="grey", label="real maps, every planner and robot (corner ▲, mid ▼)")
    ax.axhline(0.1, color="red", lw=0.8, ls=":", label="100 ms")
    ax.set_xlabel("cells")
    ax.set_ylabel("plan time (s, process time, median)")
    ax.set_title("Planning time against map size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "planning_scale.png"
    tmp = folder / ".planning_scale.png.tmp"
    fig.savefig(tmp, dpi=120, bbox_inches="tight", format="png")
    plt.close(fig)
    tmp.replace(out)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print exactly one JSON object")
    ap.add_argument("--plot", type=Path, default=None, help="folder for planning_scale.png")
    ap.add_argument("--quick", action="store_true", help="250² and 500² grids, the depot, 3 queries")
    ap.add_argument("--sizes", type=lambda s: [int(v) for v in s.split(",") if v], default=list(SIZES))
    ap.add_argument("--maps", type=lambda s: [m for m in s.split(",") if m], default=list(MAPS),
                    help="built-in map names or map YAML files, comma-separated")
    ap.add_argument("--queries", type=int, default=10)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size-worker", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.size_worker is not None:
        print(json.dumps(size_worker(args.size_worker, args.queries, args.runs), default=float))
        return
    if args.quick:
        args.sizes, args.maps, args.queries, args.runs = [250, 500], ["depot"], 3, 1
    load = os.getloadavg()
    doc: dict[str, Any] = {"random_grids": random_grids(args.sizes, args.queries, args.runs)}
    doc["real_maps"], doc["replans"] = real_map_rows(args.maps, args.queries)
    doc["load_average"] = [load[0], os.getloadavg()[0]]
    doc["cpus"] = os.cpu_count()
    doc["summary"] = summary(doc)
    doc["targets"] = TARGETS
    if args.plot is not None:
        doc["plot"] = str(plot(doc, args.plot))
    if args.json:
        print(json.dumps(_clean(doc), allow_nan=False))
        return
    _print(doc)


def _clean(v: Any) -> Any:
    """``v`` for JSON: numpy scalars as Python numbers, non-finite floats as None."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _print(doc: dict[str, Any]) -> None:
    print(f"load average {doc['load_average'][0]:.1f} → {doc['load_average'][1]:.1f} on {doc['cpus']} cores")
    print("random 20 % grids, grid A* exact mode (s, process time)")
    print(f"{'side':>6}{'cells':>11}{'mode':>6}{'corner s':>10}{'exp':>10}{'exact':>7}{'mid s':>9}{'exp':>10}"
          f"{'prep s':>8}{'MiB':>7}")  # fmt: skip
    for r in doc["random_grids"]:
        if "error" in r:
            print(f"{r['side']:>6} failed: {r['error']}")
            continue
        for key, tag in (("no_corner_cutting", "4-adj"), ("corner_cutting", "cut")):
            m = r[key]
            print(f"{r['side']:>6}{r['cells']:>11}{tag:>6}{m['corner_s']:>10.3f}{m['corner_expansions']:>10}"
                  f"{m['cost_matches']!s:>7}{m['mid_s']:>9.3f}{m['mid_expansions']:>10.0f}{m['prepare_s']:>8.2f}"
                  f"{r['peak_rss_mib']:>7.0f}")  # fmt: skip
    print("real maps (ms, process time, post-processing included)")
    for r in doc["real_maps"]:
        c, m = r["corner"], r["mid"]
        print(f"  {r['map']:<12}{r['planner']:<10}{r['robot']:<13} corner {c['median_ms']:7.1f} "
              f"({c['success']}/1)"
              f"  mid median {m['median_ms']:7.1f} max {m['max_ms']:7.1f} ({m['success']}/{m['queries']})"
              f"  wall: corner {c['median_wall_ms']:7.1f} mid {m['median_wall_ms']:7.1f}"
              f"  prepare {r['prepare_s']:.2f} s")  # fmt: skip
    print("replans after one obstacle at the path's midpoint (grid, Summit XL; ms)")
    for r in doc["replans"]:
        tag = "corner" if r.get("corner") else "mid"
        print(f"  {r['map']:<12}{tag:<7} layer {r['layer_ms']:6.1f} plan {r['plan_ms']:6.1f} total "
              f"{r['total_ms']:6.1f} (fresh plan {r['fresh_plan_ms']:6.1f}; wall {r['total_wall_ms']:6.1f} / "
              f"{r['fresh_plan_wall_ms']:6.1f})  expansions {r['expansions']} "
              f"(fresh {r['fresh_expansions']}, first {r['first_expansions']}, invalidated "
              f"{r['invalidated_cells']})  cost / fresh {r['cost_ratio_to_fresh'] or math.nan:.4f} "
              f"(bound {r['replan_bound'] or 1.0:.4f}; exact repair "
              f"{r['exact_repair_ms']:6.1f} ms)")  # fmt: skip
    print("summary:", json.dumps(doc["summary"], default=float))


if __name__ == "__main__":
    main()
