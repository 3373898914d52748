"""``gerona plan MAP.yaml --start X,Y,YAW --goal X,Y,YAW``: plan a global path on a ROS map.

Registered by ``plan.register(app)``. ``--json`` prints exactly one JSON object: ``PlanResult.to_dict()``
plus ``request`` (the echo of what was asked), ``out`` (the path file) and ``plot`` (the figure, written
into the ``--plot`` folder as ``<map>_<planner>_plan.png``). Exit status 0 when a path was found, 1 when
the planner answered with another status (the reason is printed), 2 for bad input. The planners are
deterministic: ``plan`` has no ``--seed``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.text import Text

from gerona.cli.common import command, fail, print_json, print_out
from gerona.cli.options import JsonOpt, PlotOpt, parse_pose
from gerona.cli.outputs import Outputs
from gerona.core import PlanStatus

#: Suffixes of ``--out`` (`gerona.path.save_path`).
PATH_SUFFIXES = (".json", ".csv")


#: The planner of ``gerona plan`` without ``--planner``: it plans for every kinematics (a unicycle motion
#: model for robots that turn on the spot); a navigation task's default is
#: :func:`gerona.navigation.default_planner`.
PLAN_DEFAULT_PLANNER = "kinematic"


# the options of `gerona plan`
_MapArg = Annotated[
    Path,
    typer.Argument(help="The map: a map_server YAML file (PGM/PNG image) or a built-in map (depot, …)."),
]
_StartOpt = Annotated[str, typer.Option("--start", help="Start pose X,Y,YAW (m, m, rad).")]
_GoalOpt = Annotated[
    str | None, typer.Option("--goal", help="Goal pose X,Y,YAW (m, m, rad); not used by 'static'.")
]
_PlannerOpt = Annotated[
    str | None, typer.Option("--planner", help="kinematic (default), grid, static, course.")
]
_RobotOpt = Annotated[
    str, typer.Option("--robot", help="Robot preset or robot file (footprint, wheelbase, steering).")
]
_ReverseOpt = Annotated[bool, typer.Option("--reverse/--no-reverse", help="Allow reverse motions.")]
_ToleranceOpt = Annotated[float, typer.Option("--tolerance", help="Goal tolerance in m.")]
_TimeBudgetOpt = Annotated[float, typer.Option("--time-budget", help="Search time limit in s.")]
_SegmentsOpt = Annotated[
    str | None,
    typer.Option("--segments", help='Static planner items as JSON, e.g. "[[2.0], [1.57, 1.0]]".'),
]
_CourseOpt = Annotated[Path | None, typer.Option("--course", help="Course planner: the lane graph YAML.")]
_CostLayerOpt = Annotated[
    bool,
    typer.Option(
        "--cost-layer/--no-cost-layer",
        help="Grid and kinematic planners: plan on the inflation cost layer (off: plain shortest path).",
    ),
]
_OptimumOpt = Annotated[
    bool, typer.Option("--optimum", help="Also report the length against the grid optimum (metrics).")
]
_OutOpt = Annotated[Path | None, typer.Option("--out", help="Write the path here (.json or .csv).")]


def plan_command(
    map_file: _MapArg,
    start: _StartOpt,
    goal: _GoalOpt = None,
    planner: _PlannerOpt = None,
    robot: _RobotOpt = "ackermann",
    reverse: _ReverseOpt = True,
    tolerance: _ToleranceOpt = 0.1,
    time_budget: _TimeBudgetOpt = 5.0,
    segments: _SegmentsOpt = None,
    course: _CourseOpt = None,
    cost_layer: _CostLayerOpt = True,
    optimum: _OptimumOpt = False,
    out: _OutOpt = None,
    plot: PlotOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Plan a path from --start to --goal on MAP.yaml and print the result."""
    from gerona.geometry import Pose2D
    from gerona.planning import PlanRequest
    from gerona.planning.maps import builtin_map, load_map
    from gerona.robots import load_robot

    start_xyz = parse_pose(start, "--start")
    goal_xyz = parse_pose(goal, "--goal") if goal is not None else None
    name = planner or PLAN_DEFAULT_PLANNER
    options = _planner_options(name, goal_xyz is not None, segments, course, cost_layer, optimum)
    builtin = builtin_map(str(map_file)) if not map_file.exists() else None
    if builtin is not None:
        map_file = builtin
    grid = load_map(map_file)
    model = load_robot(robot)
    start_pose, goal_pose = Pose2D(*start_xyz, grid.frame), Pose2D(*(goal_xyz or start_xyz), grid.frame)

    def request() -> PlanRequest:  # made once the outputs are checked (their errors are reported first)
        return PlanRequest(start_pose, goal_pose, grid=grid, robot=model, goal_tolerance_m=tolerance,
                           allow_reverse=reverse, time_budget_s=time_budget, options=options)  # fmt: skip

    shown_goal = goal_pose if goal_xyz is not None else None
    result, written, figure = _plan_and_write(name, request, map_file, out, plot, start_pose, shown_goal)
    doc = result.to_dict()
    doc["request"] = {
        "map": str(map_file),
        "planner": name,
        "robot": robot,
        "start": list(start_xyz),
        "goal": list(goal_xyz) if goal_xyz is not None else None,
        "allow_reverse": reverse,
        "tolerance_m": tolerance,
        "time_budget_s": time_budget,
        "options": dict(options),
    }
    doc["out"] = written
    doc["plot"] = figure
    if as_json:
        print_json(doc)
    else:
        _print(doc)
    if not result.ok:
        raise typer.Exit(1)


def _planner_options(
    name: str, has_goal: bool, segments: str | None, course: Path | None, cost_layer: bool, optimum: bool
) -> dict[str, Any]:
    """The planner's options from the command line, each refused by name where the planner takes none."""
    if not has_goal and name != "static":
        fail(f"--goal is required for the {name!r} planner")
    if segments is not None and name != "static":
        fail("--segments is only used by --planner static")
    if course is not None and name != "course":
        fail("--course is only used by --planner course")
    options: dict[str, Any] = {}
    if segments is not None:
        try:
            options["segments"] = json.loads(segments)
        except json.JSONDecodeError as exc:
            fail(f"--segments: not valid JSON ({exc.msg}): {segments!r}")
    if name == "static" and "segments" not in options:
        fail("--planner static needs --segments")
    if course is not None:
        options["course"] = str(course)
    if name == "course" and "course" not in options:
        fail("--planner course needs --course FILE")
    if name in ("grid", "kinematic"):
        if not cost_layer:
            options["cost_layer"] = False
        if optimum:
            options["report_optimum"] = True
    return options


def _plan_and_write(
    name: str, request: Callable[[], Any], map_file: Path, out: Path | None, plot: Path | None,
    start: Any, goal: Any,
) -> tuple[Any, str | None, str | None]:  # fmt: skip
    """Plan, and write the path (``--out``) and the figure (``--plot``): the result, the path file and the
    figure written (None: not asked for, or no path to write)."""
    from gerona.io.atomic import safe_stem
    from gerona.planning import make_planner

    figure_name = f"{safe_stem(map_file.stem, 'map')}_{safe_stem(name)}_plan.png"
    with Outputs() as outs:
        figures = outs.folder("--plot", plot, names=(figure_name,))
        path_tmp = outs.file("--out", out, PATH_SUFFIXES)
        req = request()
        result = make_planner(name).plan(req)
        written = None
        if path_tmp is not None and result.path is not None:
            from gerona.path import save_path

            save_path(result.path, path_tmp)
            written = str(out)
        figure = None
        if figures is not None:
            from gerona.viz.plan_plot import plot_plan

            staged = plot_plan(result, figures.dir / figure_name, grid=req.grid, robot=req.robot, start=start,
                               goal=goal)  # fmt: skip
            figure = str(figures.written([staged])[0])
        outs.commit()
    return result, written, figure


def _print(doc: dict[str, Any]) -> None:
    req = doc["request"]
    line = f" on {req['map']}: {doc['status']} — {doc['reason']}"
    print_out(Text(str(req["planner"]), style="bold") + Text(line))
    if doc["status"] == PlanStatus.SUCCESS:
        dirs = "".join("F" if s["forward"] else "R" for s in doc["segments"])
        cost = "n/a" if doc["cost"] is None else f"{doc['cost']:.3f}"
        print_out(
            f"length {doc['length_m']:.3f} m, cost {cost}, {len(doc['segments'])} segment(s) [{dirs}], "
            f"{doc['expansions']} expansions, {doc['time_s']:.3f} s"
        )


def register(app: typer.Typer) -> None:
    """Add ``gerona plan`` to the CLI application."""
    app.command("plan")(command(plan_command))
