"""``gerona bench navigate``: navigate-to-goal on real maps — every robot preset with its family's default
controllers, seeded start/goal queries with random headings, the whole navigator (plan, start rotation,
follow, recover, goal heading) in the built-in simulator (`gerona.sim.navigate.navigate`).

Maps: the built-in Nav2 maps ``depot``, ``warehouse`` and ``tb3_sandbox`` (any other map YAML file too).
Queries: `gerona.bench.nav_queries` (the same seeded stream of start/goal pairs for every robot; each robot
uses the first ``queries`` pairs where its footprint fits and the goal is reachable). Rows (:data:`ROWS`):
differential — pure pursuit, orthexp, input scaling; skid-steer (Summit XL) — HBZ, PBR, pure pursuit, and
the RMP 440 with HBZ; Ackermann and bi-steer — pure pursuit, Stanley, orthexp; omni — orthexp. Every run:
v_n = :data:`SPEED_MPS`, flat ground (roughness 0.02), unknown map cells are walls, the lidar, collision
box and path supervisor of ``summit_rooms_navigate``, the navigator's defaults (its planner by kinematics,
its goal tolerance), a planning time budget of :data:`PLAN_BUDGET_S`, a time limit of :func:`time_limit_s`.

Per run (`gerona.bench.nav_measures`): reached the goal (the navigator's success: within its xy goal
tolerance and goal-heading tolerance, no collision), collisions, time to goal, mean speed, driven and
planned length and their ratio, the footprint's smallest clearance to the map, recoveries used, final
position and heading error. Per row (map, robot, controller): success rate, collisions, means, the worst
driven/planned ratio, the smallest clearance, recoveries, the largest final errors.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from gerona.bench.jobs import Job, run_jobs
from gerona.bench.nav_measures import finite_or_none, run_lengths
from gerona.errors import ConfigError

MAPS = ("depot", "warehouse", "tb3_sandbox")
#: (robot preset, controller family) rows of the table.
ROWS: tuple[tuple[str, str], ...] = (
    ("summit_xl", "hbz"),
    ("summit_xl", "pbr"),
    ("summit_xl", "pure_pursuit"),
    ("rmp440", "hbz"),
    ("differential", "pure_pursuit"),
    ("differential", "orthexp"),
    ("differential", "input_scaling"),
    ("ackermann", "pure_pursuit"),
    ("ackermann", "stanley"),
    ("ackermann", "orthexp"),
    ("bi_steer", "pure_pursuit"),
    ("bi_steer", "stanley"),
    ("bi_steer", "orthexp"),
    ("omni", "orthexp"),
)
#: Rows of the modern baselines, run when ``--controllers`` names them (``mppi``, ``regulated_pure_pursuit``).
BASELINE_ROWS: tuple[tuple[str, str], ...] = (
    ("summit_xl", "mppi"),
    ("summit_xl", "regulated_pure_pursuit"),
    ("differential", "mppi"),
    ("differential", "regulated_pure_pursuit"),
)
SPEED_MPS = 1.0
#: The planners' time budget (s, wall clock) in the bench: generous, so that a loaded machine does not turn
#: a plan into a failure (the bench measures navigation; plan times have `benchmarks/plan_quality.py`).
PLAN_BUDGET_S = 20.0
QUERIES = 30
#: ``--quick``: this many queries per map and row.
QUICK_QUERIES = 1
#: The success criteria the table is checked against (``passed`` per row).
MIN_SUCCESS_RATE = 0.95
MAX_DRIVEN_RATIO = 1.15

#: The keys that name a run in ``worst_runs`` and ``failed_runs``.
RUN_KEYS = ("map_label", "robot", "controller", "seed", "query", "start", "goal")
COLUMNS = (
    ("map", "map", 1.0, -1),
    ("robot", "robot", 1.0, -1),
    ("controller", "controller", 1.0, -1),
    ("runs", "runs", 1.0, -1),
    ("success_rate", "success", 1.0, 2),
    ("collisions", "coll.", 1.0, -1),
    ("time_to_goal_s", "time [s]", 1.0, 1),
    ("mean_speed_mps", "v̄ [m/s]", 1.0, 2),
    ("driven_ratio_mean", "driven/plan", 1.0, 3),
    ("driven_ratio_max", "worst", 1.0, 3),
    ("min_clearance_m", "min clear. [m]", 1.0, 2),
    ("recoveries", "recov.", 1.0, -1),
    ("final_distance_max_m", "pos. err max [m]", 1.0, 3),
    ("final_heading_max_rad", "yaw err max [rad]", 1.0, 3),
    ("passed", "ok", 1.0, -1),
)


def select_rows(
    robots: Sequence[str] | None = None, controllers: Sequence[str] | None = None
) -> tuple[tuple[str, str], ...]:
    """The rows of :data:`ROWS` with one of ``robots`` and one of ``controllers`` (None: all), and those of
    :data:`BASELINE_ROWS` whose controller ``controllers`` names; ConfigError naming ``--robots`` /
    ``--controllers`` for a name no row has, or when none is left."""
    every = ROWS + BASELINE_ROWS
    for flag, names, known in (
        ("--robots", robots, {r for r, _ in every}),
        ("--controllers", controllers, {c for _, c in every}),
    ):
        bad = sorted(set(names or ()) - known)
        if bad:
            names_txt, known_txt = ", ".join(map(repr, bad)), ", ".join(sorted(known))
            raise ConfigError(f"{flag}: no row has {names_txt} (rows: {known_txt})")
    out = tuple(
        (r, c)
        for r, c in every
        if (not robots or r in robots)
        and ((not controllers and (r, c) in ROWS) or (controllers and c in controllers))
    )
    if not out:
        raise ConfigError(f"--robots {robots} with --controllers {controllers}: no such row")
    return out


def time_limit_s(route_m: float, speed_mps: float) -> float:
    """A run's time limit (s): 60 s plus three times the query's route (`gerona.bench.nav_queries`: the
    shortest way the map allows, at least the straight line) at v_n."""
    return 60.0 + 3.0 * route_m / speed_mps


def map_file(name: str) -> str:
    """The YAML file of a built-in map name or a map file path; ConfigError naming ``--maps`` otherwise."""
    from gerona.planning.maps import builtin_map

    f = builtin_map(name)
    if f is not None:
        return str(f)
    p = FsPath(name)
    if p.suffix.lower() in (".yaml", ".yml") and p.is_file():
        return str(p.resolve())
    raise ConfigError(f"--maps: {name!r} is neither a built-in map nor a map YAML file")


def map_label(name: str) -> str:
    return FsPath(name).stem if name.lower().endswith((".yaml", ".yml")) else name


def scenario_data(
    map_name: str, robot: str, controller: str, start: Sequence[float], route_m: float, seed: int
) -> dict[str, Any]:
    """The scenario of one run (module docstring); ``route_m`` the query's route (its time limit)."""
    x, y, yaw = start
    return {
        "name": f"navigate_{map_label(map_name)}_{robot}",
        "description": "gerona bench navigate",
        "robot": {"preset": robot},
        "terrain": {"name": "flat", "roughness": 0.02},
        "map": {"file": map_file(map_name), "unknown_is_occupied": True},
        "start": {"x": x, "y": y, "yaw": yaw},
        "controller": controller,
        "speed": SPEED_MPS,
        "sensors": {
            "lidar": {
                "range_max_m": 8.0,
                "fov_deg": 270,
                "resolution_deg": 1.0,
                "noise_std_m": 0.01,
                "rate_hz": 10,
            }
        },
        "collision_avoider": {},
        "supervisors": [{"name": "distance_to_path", "max_dist_m": 2.0}],
        "sim": {"duration_s": time_limit_s(route_m, SPEED_MPS)},
        "seed": seed,
    }


def _trace(xs: np.ndarray, ys: np.ndarray, step: int) -> list[list[float]]:
    idx = np.unique(np.r_[np.arange(0, len(xs), step), len(xs) - 1]) if len(xs) else np.array([], int)
    return [[round(float(xs[i]), 3), round(float(ys[i]), 3)] for i in idx]


def run_navigate_job(job: Job) -> dict[str, Any]:
    """One navigate-to-goal run of the bench: the job's labels plus the run's figures (a plain dict; its
    ``trace`` and ``plans`` are the driven and planned paths, thinned, for the figures)."""
    from gerona.geometry import Pose2D
    from gerona.navigation.motion import rotation_pivot_x
    from gerona.robots import get_preset
    from gerona.sim.navigate import navigate
    from gerona.sim.scenario import parse_scenario

    lab = job.labels
    data = scenario_data(
        lab["map"], lab["robot"], lab["controller"], lab["start"], lab.get("route_m", lab["distance_m"]),
        lab["seed"],
    )
    scn = parse_scenario(data, source=f"bench navigate {lab['map']} query {lab['query']}")
    wall0, cpu0 = time.perf_counter(), time.process_time()
    run = navigate(scn, Pose2D(*lab["goal"]), time_budget_s=PLAN_BUDGET_S)
    s = run.summary
    lengths = run_lengths(run, rotation_pivot_x(get_preset(lab["robot"])))
    reached = bool(s["reached_goal"]) and int(s["collisions"]) == 0
    row = dict(lab)
    row.update(
        status=s["status"],
        reason=s["reason"],
        planner=s["planner"],
        reached_goal=reached,
        collisions=int(s["collisions"]),
        duration_s=float(s["duration_s"]),
        time_to_goal_s=float(s["duration_s"]) if reached else None,
        mean_speed_mps=float(s["mean_speed_mps"]),
        min_clearance_m=finite_or_none(s["min_clearance_m"]),
        recoveries=int(s["recoveries"]),
        final_distance_m=finite_or_none(s["final_goal_distance_m"]),
        final_heading_error_rad=finite_or_none(s["final_heading_error_rad"]),
        plans=len(run.paths),
        wall_s=time.perf_counter() - wall0,
        process_s=time.process_time() - cpu0,
        **{k: finite_or_none(v) for k, v in lengths.items()},
    )
    tr = run.trajectory
    row["trace"] = _trace(tr["x"], tr["y"], 10)
    row["plans_xy"] = [
        _trace(np.concatenate([seg.x for seg in p]), np.concatenate([seg.y for seg in p]), 3)
        for p in run.paths
    ]
    return row


def jobs(
    *,
    maps: Sequence[str] = MAPS,
    rows: Sequence[tuple[str, str]] = ROWS,
    queries: int = QUERIES,
    seeds: Sequence[int] = (0,),
) -> list[Job]:
    """The runs: map × seed × row × query (queries per map and robot: `gerona.bench.nav_queries`)."""
    from gerona.bench.nav_queries import RouteGraph, robot_queries
    from gerona.planning.maps import load_map
    from gerona.robots import get_preset

    out: list[Job] = []
    for m in maps:
        grid = load_map(map_file(m))
        label = map_label(m)
        routes = RouteGraph(grid)
        for seed in seeds:
            cache: dict[str, list[Any]] = {}
            for robot, ctrl in rows:
                if robot not in cache:
                    cache[robot] = robot_queries(grid, get_preset(robot), queries, seed)
                for q in cache[robot]:
                    labels = {
                        "map": m,
                        "map_label": label,
                        "robot": robot,
                        "controller": ctrl,
                        "seed": seed,
                        "query": q.index,
                        "start": list(q.start),
                        "goal": list(q.goal),
                        "distance_m": q.distance_m,
                        "route_m": routes.length_m(q.start, q.goal),
                    }
                    out.append(Job(label, {}, labels))
    return out


def _mean(vals: list[Any]) -> float | None:
    v = [float(x) for x in vals if x is not None and math.isfinite(float(x))]
    return float(np.mean(v)) if v else None


def _max(vals: list[Any]) -> float | None:
    v = [float(x) for x in vals if x is not None and math.isfinite(float(x))]
    return max(v) if v else None


def table(
    runs: list[dict[str, Any]],
    *,
    maps: Sequence[str],
    rows: Sequence[tuple[str, str]],
    queries: int,
    seeds: int,
) -> list[dict[str, Any]]:
    """One row per (map, robot, controller) (module docstring), maps in order, then :data:`ROWS`' order; a
    row whose robot fits the map nowhere has 0 runs and ``passed`` None."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {
        (map_label(m), robot, ctrl): [] for m in maps for robot, ctrl in rows
    }
    for r in runs:
        groups.setdefault((r["map_label"], r["robot"], r["controller"]), []).append(r)
    out = []
    for (m, robot, ctrl), members in groups.items():
        ok = [r for r in members if r["reached_goal"]]
        n = len(members)
        rate = len(ok) / n if n else 0.0
        worst = _max([r["driven_ratio"] for r in ok])
        collisions = sum(r["collisions"] for r in members)
        clear = [r["min_clearance_m"] for r in members if r["min_clearance_m"] is not None]
        out.append(
            {
                "map": m,
                "robot": robot,
                "controller": ctrl,
                "runs": n,
                "queries_wanted": queries * seeds,
                "success": len(ok),
                "success_rate": rate,
                "collisions": collisions,
                "time_to_goal_s": _mean([r["time_to_goal_s"] for r in ok]),
                "mean_speed_mps": _mean([r["mean_speed_mps"] for r in members]),
                "driven_ratio_mean": _mean([r["driven_ratio"] for r in ok]),
                "driven_ratio_max": worst,
                "min_clearance_m": min(clear) if clear else None,
                "recoveries": sum(r["recoveries"] for r in members),
                "final_distance_mean_m": _mean([r["final_distance_m"] for r in ok]),
                "final_distance_max_m": _max([r["final_distance_m"] for r in ok]),
                "final_heading_mean_rad": _mean([r["final_heading_error_rad"] for r in ok]),
                "final_heading_max_rad": _max([r["final_heading_error_rad"] for r in ok]),
                "failures": sorted(
                    {f"{r['status']}: {r['reason']}" for r in members if not r["reached_goal"]}
                ),
                "passed": None  # the robot fits the map nowhere: no query, nothing to pass
                if not n
                else bool(
                    rate >= MIN_SUCCESS_RATE
                    and collisions == 0
                    and all((r["driven_ratio"] or 0.0) <= MAX_DRIVEN_RATIO for r in ok)
                ),
            }
        )
    return out


def _run_key(r: dict[str, Any]) -> str:
    return json.dumps([r["map_label"], r["robot"], r["controller"], r["seed"], r["query"],
                       [round(float(v), 9) for v in (*r["start"], *r["goal"])]])  # fmt: skip


def read_journal(path: FsPath) -> dict[str, dict[str, Any]]:
    """The runs of a journal file (none if it does not exist) by their key; a line cut by an interruption
    or not a run is skipped."""
    out: dict[str, dict[str, Any]] = {}
    if not path.is_file():
        return out
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            row = json.loads(line)
            out[_run_key(row)] = row
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            continue
    return out


@contextmanager
def _no_file() -> Iterator[None]:
    yield None


def _pick(r: dict[str, Any], *keys: str) -> dict[str, Any]:
    return {k: r[k] for k in (*RUN_KEYS, *keys)}


def run(
    *,
    maps: Sequence[str] = MAPS,
    rows: Sequence[tuple[str, str]] = ROWS,
    queries: int = QUERIES,
    seeds: int = 1,
    first_seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[float], None] | None = None,
    quick: bool = False,
    jobs_list: Sequence[Job] | None = None,
    journal: FsPath | None = None,
) -> dict[str, Any]:
    """Run the benchmark (module docstring): ``rows`` the table, ``runs`` every run (with its paths);
    ``jobs_list``: the runs when already drawn (`jobs` of the same settings). ``journal``: a JSON-lines
    file that gets every run as it finishes; the runs it already holds (the same map, robot, controller,
    seed, query, start and goal) are taken from it instead of run again, so an interrupted bench resumes
    (``resumed``: how many; ``wall_time_s`` is this invocation's)."""
    if quick:
        queries, seeds = min(queries, QUICK_QUERIES), 1
    seed_list = tuple(range(first_seed, first_seed + seeds))
    if jobs_list is None:
        jobs_list = jobs(maps=maps, rows=rows, queries=queries, seeds=seed_list)
    done = read_journal(journal) if journal is not None else {}
    have = [done.get(_run_key(j.labels)) for j in jobs_list]
    todo = [j for j, r in zip(jobs_list, have, strict=True) if r is None]
    wall0 = time.perf_counter()
    if journal is not None and journal.is_file() and journal.stat().st_size:
        with open(journal, "rb+") as f:
            f.seek(-1, 2)
            if f.read(1) != b"\n":  # a line cut by an interruption: the next run starts a line of its own
                f.write(b"\n")
    with open(journal, "a", encoding="utf-8") if journal is not None else _no_file() as jf:

        def record(_i: int, row: dict[str, Any]) -> None:
            if jf is not None:
                jf.write(json.dumps(row) + "\n")
                jf.flush()

        fresh = iter(
            run_jobs(
                todo, workers=workers, progress=progress, scheduler=scheduler, fn=run_navigate_job,
                on_result=record,
            )
        )  # fmt: skip
    runs = [r if r is not None else next(fresh) for r in have]
    wall = time.perf_counter() - wall0
    tab = table(runs, maps=maps, rows=rows, queries=queries, seeds=seeds)
    ok = [r for r in runs if r["reached_goal"] and r["driven_ratio"] is not None]
    worst = sorted(ok, key=lambda r: -r["driven_ratio"])[:5]
    return {
        "benchmark": "navigate",
        "quick": quick,
        "queries": queries,
        "seeds": list(seed_list),
        "speed_mps": SPEED_MPS,
        "maps": [map_label(m) for m in maps],
        "map_files": list(maps),
        "wall_time_s": wall,
        "process_time_s": float(sum(r.get("process_s", 0.0) for r in runs)),
        "resumed": len(runs) - len(todo),
        "passed": all(r["passed"] is not False for r in tab),
        "rows": tab,
        "worst_runs": [_pick(r, "driven_ratio", "driven_m", "planned_m") for r in worst],
        "failed_runs": [_pick(r, "status", "reason", "collisions") for r in runs if not r["reached_goal"]],
        "runs": runs,
    }


def plot(result: dict[str, Any], out_dir: Any, progress: Callable[[int], None] | None = None) -> list[Any]:
    """The paths over the map, one figure per row (`gerona.viz.nav_plot.plot_bench`)."""
    from gerona.planning.maps import load_map
    from gerona.viz.nav_plot import plot_bench

    grids = {map_label(m): load_map(map_file(m)) for m in result["map_files"]}
    return plot_bench(result, grids, out_dir, progress)
