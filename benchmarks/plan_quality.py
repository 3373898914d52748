"""Plan quality and plan time on real maps: the grid and kinematic planners for every robot preset on the
built-in Nav2 maps (depot, warehouse, tb3_sandbox), plus the kinematic planner on walls60 / walls100.

    .venv/bin/python benchmarks/plan_quality.py [--json] [--queries 30] [--seed 0] [--maps depot,...]
        [--robots summit_xl,...] [--planners kinematic,grid] [--no-walls]

Queries: on the depot, the reference query (3, 12, 0) → (27.5, 8.5, 0) and ``--queries`` random start/goal
pairs per map (seeded), each pose drawn uniformly over the free cells with a random heading where the
Summit XL's footprint fits (the exact footprint test; start and goal ≥ 2 m apart and connected for a disc of
the Summit's inscribed radius). Every robot plans the same queries (a smaller robot fits wherever the Summit
does). Times are process time (CPU), the median over the queries after one warm-up plan per map and robot
(the per-map cost layer, distance fields and heuristic graphs are built once and cached, as in a running
navigator).

Per row (map, robot, planner): success rate; median / 90th percentile plan time and its split into search
and post-processing; **clearance**: the share of plans whose every point keeps ≥ r + 0.1 m from obstacles
wherever the corridor across the path (measured along the path's normal, obstacle to obstacle) is at least
the footprint width + 0.2 m (r: half the footprint width), with the worst shortfall; where the corridor is
narrower, the smallest clearance there; **wiggle**: the share of plans with at most one curvature sign change
(|κ| > 0.05 1/m) in any 2 m away from cusps, and the largest count; the largest |κ| against the robot's limit
(car-like: 1/r_min) and the largest |dκ/ds|; the median length against the grid optimum with the same
lethal zone pulled taut (computed outside the timing); the smallest clearance of any plan (m, from the
path points), curvature sign changes per metre (largest), and with ``--planners grid_footprint`` how many
grid plans the footprint check replanned. ``--json`` prints one object with ``rows`` (each with
``per_plan``: length against the optimum, min clearance, sign changes per metre and in any 2 m, max
|dκ/ds| of every plan) and the ``walls`` figures.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))

MAPS = ("depot", "warehouse", "tb3_sandbox")
ROBOTS = ("summit_xl", "differential", "ackermann", "bi_steer", "omni")
PLANNERS = ("kinematic", "grid")
#: Also accepted by ``--planners``: ``grid_footprint``, the grid planner with the navigation planner's
#: footprint check (`gerona.planning.footprint_plan.with_footprint`: replanned by the kinematic planner where
#: the footprint posed along the grid plan meets the map).
DEPOT_QUERY = ((3.0, 12.0, 0.0), (27.5, 8.5, 0.0))
TARGET_MS = 100.0


def _map(name: str) -> Any:
    from gerona.planning.maps import load_map

    return load_map(ROOT.parent / "src" / "gerona" / "maps" / f"{name}.yaml")


def draw_queries(grid: Any, n: int, seed: int) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    """``n`` seeded (start, goal) pose pairs where the Summit XL's footprint fits (see the module doc)."""
    from scipy import ndimage

    from gerona.planning.cost_options import robot_radii
    from gerona.planning.footprint_check import FootprintChecker
    from gerona.planning.inflation import InflationParams, inflation_layer
    from gerona.robots.presets import get_preset

    summit = get_preset("summit_xl")
    checker = FootprintChecker(grid, summit.footprint)
    layer = inflation_layer(
        grid, InflationParams(inscribed_radius_m=robot_radii(summit)[0], unknown="lethal")
    )
    labels, _ = ndimage.label(~layer.lethal, structure=np.ones((3, 3), bool))
    free = np.flatnonzero((grid.data.ravel() == 0) & ~layer.lethal.ravel())
    rng = np.random.default_rng(seed)

    def pose() -> tuple[tuple[float, float, float], int]:
        while True:
            cell = int(rng.choice(free))
            iy, ix = divmod(cell, grid.width)
            x, y = grid.cell_to_world(ix + rng.uniform(-0.5, 0.5), iy + rng.uniform(-0.5, 0.5))
            yaw = float(rng.uniform(-math.pi, math.pi))
            lx, ly = grid.origin.to_local(x, y)
            if checker.pose_free_exact(lx, ly, yaw - grid.origin.yaw):
                return (float(x), float(y), yaw), int(labels[iy, ix])

    out = []
    while len(out) < n:
        (s, ls), (g, lg) = pose(), pose()
        if ls == lg and math.hypot(g[0] - s[0], g[1] - s[1]) >= 2.0:
            out.append((s, g))
    return out


def corridor_check(seq: Any, layer: Any, robot: Any) -> dict[str, Any]:
    """The clearance criterion of the module doc for one path."""
    half = 0.5 * robot.footprint.width
    need, wide = half + 0.1, robot.footprint.width + 0.2
    xy = np.vstack([np.asarray(s.xy) for s in seq])
    theta = np.concatenate([np.asarray(s.theta) for s in seq])
    d = layer.clearance_at(xy)
    normal = np.column_stack((-np.sin(theta), np.cos(theta)))
    step = 0.5 * layer.resolution
    offsets = np.arange(1, math.ceil(3.0 / step) + 1) * step
    width = np.zeros(len(xy))
    for sign in (1.0, -1.0):
        pts = xy[:, None, :] + sign * offsets[None, :, None] * normal[:, None, :]
        cells = layer.grid.world_to_cells(pts.reshape(-1, 2))
        ix, iy = cells[:, 0], cells[:, 1]
        inside = (ix >= 0) & (ix < layer.grid.width) & (iy >= 0) & (iy < layer.grid.height)
        hit = ~inside
        hit[inside] = layer.obstacles[iy[inside], ix[inside]]
        hit = hit.reshape(len(xy), -1)
        first = np.where(hit.any(axis=1), hit.argmax(axis=1), len(offsets) - 1)
        width += offsets[first]
    in_wide = width >= wide
    short = (need - d)[in_wide]
    return {
        "ok": bool((short <= 1e-9).all()) if in_wide.any() else True,
        "worst_shortfall_m": float(max(short.max(), 0.0)) if in_wide.any() else 0.0,
        "narrow_min_clearance_m": float(d[~in_wide].min()) if (~in_wide).any() else None,
    }


def run_row(grid: Any, layer_cache: dict, robot_name: str, planner: str, queries: list) -> dict[str, Any]:
    from gerona.geometry import Pose2D
    from gerona.planning import PlanRequest, make_planner
    from gerona.planning.footprint_plan import with_footprint
    from gerona.robots.presets import get_preset

    robot = get_preset(robot_name)
    footprint = planner == "grid_footprint"  # the grid plan checked with the footprint, replanned if need be
    planner_obj = make_planner("grid" if footprint else planner)
    reqs = [
        PlanRequest(Pose2D(*s), Pose2D(*g), grid=grid, robot=robot, goal_tolerance_m=0.1, time_budget_s=5.0)
        for s, g in queries
    ]

    def plan(req: Any) -> Any:
        res = planner_obj.plan(req)
        return with_footprint(res, req) if footprint else res

    plan(reqs[0])  # warm-up: the map's layer, distance fields and heuristic graphs
    times, per_plan, failures, extra = [], [], [], []
    for i, req in enumerate(reqs):
        t = time.process_time()
        res = plan(req)
        times.append(time.process_time() - t)
        if not res.ok or res.path is None:
            failures.append(res.status.value)
            per_plan.append({"query": i, "ok": False, "status": res.status.value})
            continue
        figures, more = _plan_figures(res, req, planner_obj.cost_layer(req), robot)
        per_plan.append({"query": i, "ok": True, **figures})
        extra.append(more)
    return _row_summary(robot_name, planner, len(reqs), times, failures, per_plan, extra)


def _plan_figures(res: Any, req: Any, layer: Any, robot: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the per-plan figures of the JSON, the rest a row needs) of one successful plan."""
    from gerona.planning.grid_astar import optimum_length_m

    m = res.diagnostics["metrics"]
    c = corridor_check(res.path, layer, robot)
    opt = optimum_length_m(req, layer)
    ratio = m["length_m"] / opt if math.isfinite(opt) and opt > 0 else None
    figures = {
        "length_m": m["length_m"],
        "length_ratio": ratio,
        "min_clearance_m": m["min_clearance_m"],
        "sign_changes_per_m": m["kappa_sign_changes_per_m"],
        "sign_changes_max_2m": m["kappa_sign_changes_max_2m"],
        "max_abs_dkappa_ds": m["max_abs_dkappa_ds"],
        "clearance_ok": c["ok"],
    }
    limit = res.diagnostics.get("min_turning_radius_m")
    more = {
        "search": m["time_search_s"],
        "post": m["time_postprocess_s"],
        "corridor": c,
        "max_abs_kappa": m["max_abs_kappa"],
        "kappa_limit": 1.0 / limit if limit else None,
        "replanned": res.diagnostics.get("footprint", {}).get("status") == "replanned",
    }
    return figures, more


def _row_summary(
    robot_name: str, planner: str, plans: int, times: list[float], failures: list[str], per_plan: list[dict],
    extra: list[dict],
) -> dict[str, Any]:  # fmt: skip
    """The row of one (map, robot, planner) from its plans' figures (module doc)."""
    ok = [pp for pp in per_plan if pp["ok"]]
    ms = sorted(1e3 * t for t in times)
    ratios = [pp["length_ratio"] for pp in ok if pp["length_ratio"] is not None]
    narrow = [e["corridor"]["narrow_min_clearance_m"] for e in extra]
    narrow = [v for v in narrow if v is not None]
    limits = [e["kappa_limit"] for e in extra if e["kappa_limit"] is not None]
    sc_per_m = [pp["sign_changes_per_m"] for pp in ok]
    median_ms = statistics.median(ms)
    return {
        "robot": robot_name,
        "planner": planner,
        "plans": plans,
        "success": len(ok),
        "failures": failures,
        "median_ms": median_ms,
        "p90_ms": ms[min(len(ms) - 1, math.ceil(0.9 * len(ms)) - 1)],
        "median_search_ms": 1e3 * statistics.median(e["search"] for e in extra) if extra else None,
        "median_postprocess_ms": 1e3 * statistics.median(e["post"] for e in extra) if extra else None,
        "clearance_ok": sum(pp["clearance_ok"] for pp in ok),
        "clearance_worst_shortfall_m": max((e["corridor"]["worst_shortfall_m"] for e in extra), default=0.0),
        "narrow_min_clearance_m": min(narrow) if narrow else None,
        "wiggle_ok": sum(pp["sign_changes_max_2m"] <= 1 for pp in ok),
        "max_sign_changes_2m": max((pp["sign_changes_max_2m"] for pp in ok), default=0),
        "max_abs_kappa": max((e["max_abs_kappa"] for e in extra), default=0.0),
        "kappa_limit": limits[-1] if limits else None,
        "max_abs_dkappa_ds": max((pp["max_abs_dkappa_ds"] for pp in ok), default=0.0),
        "median_length_ratio": statistics.median(ratios) if ratios else None,
        "max_length_ratio": max(ratios) if ratios else None,
        "within_target": median_ms <= TARGET_MS,
        "min_clearance_m": min((pp["min_clearance_m"] for pp in ok), default=None),
        "median_sign_changes_per_m": statistics.median(sc_per_m) if sc_per_m else None,
        "max_sign_changes_per_m": max(sc_per_m) if sc_per_m else None,
        "footprint_replanned": sum(e["replanned"] for e in extra),
        "per_plan": per_plan,
    }


def walls_figures() -> dict[str, Any]:
    """The kinematic planner on walls60 / walls100 with the benchmark car (process time, median of 5)."""
    from gerona.geometry import Pose2D
    from gerona.planning import PlanRequest, make_planner
    from planning import KINEMATIC_CASES, benchmark_car

    car, out = benchmark_car(), {}
    for name, (s, g, ref) in KINEMATIC_CASES.items():
        grid = _map_file(ROOT / "data" / f"{name}.yaml")
        req = PlanRequest(
            Pose2D(s[0], s[1], math.radians(s[2])), Pose2D(g[0], g[1], math.radians(g[2])), grid=grid,
            robot=car, goal_tolerance_m=0.5, time_budget_s=60.0,
        )  # fmt: skip
        planner = make_planner("kinematic")
        planner.plan(req)
        times = []
        for _ in range(5):
            t = time.process_time()
            res = planner.plan(req)
            times.append(time.process_time() - t)
        m = res.diagnostics.get("metrics", {})
        out[name] = {
            "status": res.status.value,
            "median_ms": 1e3 * statistics.median(times),
            "length_m": res.length_m,
            "smoothing": res.diagnostics.get("smoothing"),
            "max_abs_kappa": m.get("max_abs_kappa"),
            "kappa_limit": 1.0 / res.diagnostics["min_turning_radius_m"],
            "within_target": 1e3 * statistics.median(times) <= TARGET_MS,
            **ref,
        }
    return out


def _map_file(path: Path) -> Any:
    from gerona.planning.maps import load_map

    return load_map(path)


def run(args: argparse.Namespace) -> dict[str, Any]:
    rows = []
    for map_name in args.maps:
        grid = _map(map_name)
        queries = draw_queries(grid, args.queries, args.seed)
        if map_name == "depot":
            queries = [DEPOT_QUERY, *queries]
        for robot in args.robots:
            for planner in args.planners:
                row = run_row(grid, {}, robot, planner, queries)
                rows.append({"map": map_name, **row})
                if not args.json:
                    _print_row(rows[-1])
    doc: dict[str, Any] = {"rows": rows, "queries_per_map": args.queries, "seed": args.seed}
    doc["walls"] = walls_figures() if not args.no_walls else None
    return doc


HEADER = (
    f"{'map':<12}{'robot':<13}{'planner':<10}{'ok':>6}{'med ms':>8}{'p90 ms':>8}{'srch':>6}{'post':>6}"
    f"{'clear':>7}{'short m':>8}{'narrow':>7}{'wiggle':>7}{'max/2m':>7}{'κmax':>7}{'limit':>7}{'len×':>6}"
    f"{'minclr':>7}{'sc/m':>6}{'dκ/ds':>7}{'repl':>5}"
)


def _fmt(v: Any, f: str) -> str:
    return "-" if v is None else format(v, f)


def _print_row(r: dict[str, Any]) -> None:
    if not getattr(_print_row, "done", False):
        print(HEADER)
        _print_row.done = True  # type: ignore[attr-defined]
    print(
        f"{r['map']:<12}{r['robot']:<13}{r['planner']:<10}{r['success']:>3}/{r['plans']:<2}"
        f"{r['median_ms']:>8.1f}{r['p90_ms']:>8.1f}{_fmt(r['median_search_ms'], '.0f'):>6}"
        f"{_fmt(r['median_postprocess_ms'], '.0f'):>6}{r['clearance_ok']:>4}/{r['success']:<2}"
        f"{r['clearance_worst_shortfall_m']:>8.3f}{_fmt(r['narrow_min_clearance_m'], '.2f'):>7}"
        f"{r['wiggle_ok']:>4}/{r['success']:<2}{r['max_sign_changes_2m']:>7}{r['max_abs_kappa']:>7.2f}"
        f"{_fmt(r['kappa_limit'], '.2f'):>7}{_fmt(r['median_length_ratio'], '.3f'):>6}"
        f"{_fmt(r['min_clearance_m'], '.2f'):>7}{_fmt(r['max_sign_changes_per_m'], '.2f'):>6}"
        f"{r['max_abs_dkappa_ds']:>7.1f}{r['footprint_replanned']:>5}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print exactly one JSON object")
    ap.add_argument("--queries", type=int, default=30, help="random start/goal pairs per map")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--maps", type=lambda s: s.split(","), default=list(MAPS))
    ap.add_argument("--robots", type=lambda s: s.split(","), default=list(ROBOTS))
    ap.add_argument("--planners", type=lambda s: s.split(","), default=list(PLANNERS))
    ap.add_argument("--no-walls", action="store_true", help="skip walls60 / walls100")
    ap.add_argument("--quick", action="store_true", help="a smoke test: two depot queries, no walls maps")
    args = ap.parse_args()
    if args.quick:
        args.queries, args.maps, args.no_walls = 2, ["depot"], True
    doc = run(args)
    if args.json:
        print(json.dumps(doc, allow_nan=False, default=float))
    elif doc["walls"]:
        print("kinematic planner, benchmark car (process time, median of 5)")
        for name, w in doc["walls"].items():
            print(
                f"  {name:<9} {w['status']:<8} {w['median_ms']:.1f} ms, {w['length_m']:.1f} m, "
                f"|κ| ≤ {w['max_abs_kappa']:.3f} (limit {w['kappa_limit']:.3f}), smoothing {w['smoothing']}"
            )


if __name__ == "__main__":
    main()
