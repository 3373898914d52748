"""``gerona bench navigate``: the seeded queries (the same stream for every robot, drawn where the footprint
fits and the goal is reachable), the driven / planned measure, the table, and the command's ``--quick``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from gerona.bench import nav_queries as nq
from gerona.bench import navigate as nb
from gerona.bench.nav_measures import run_lengths
from gerona.cli.main import app
from gerona.errors import ConfigError
from gerona.path import Path as GPath
from gerona.path import PathSequence
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.maps import builtin_map, load_map
from gerona.robots import get_preset

runner = CliRunner()


@pytest.fixture(scope="module")
def depot():
    f = builtin_map("depot")
    assert f is not None
    return load_map(f)


def test_queries_are_seeded_and_the_same_for_every_robot(depot) -> None:
    small = nq.robot_queries(depot, get_preset("omni"), 8, seed=3)
    again = nq.robot_queries(depot, get_preset("omni"), 8, seed=3)
    big = nq.robot_queries(depot, get_preset("summit_xl"), 8, seed=3)
    other = nq.robot_queries(depot, get_preset("omni"), 8, seed=4)
    assert small == again and len(small) == 8 and len(big) == 8
    by_index = {q.index: q for q in small}
    shared = [q for q in big if q.index in by_index]
    assert shared and all(by_index[q.index] == q for q in shared)  # one stream, independent of the robot
    assert [q.start for q in other] != [q.start for q in small]
    headings = [q.start[2] for q in small] + [q.goal[2] for q in small]
    assert np.ptp(headings) > 2.0  # random headings, not all the same
    assert all(q.distance_m >= nq.MIN_DISTANCE_M for q in small)


def test_queries_fit_the_footprint_and_are_reachable(depot) -> None:
    from gerona.geometry import Pose2D, Twist2D
    from gerona.navigation import navigation_planner
    from gerona.observation import Observation

    robot = get_preset("summit_xl")
    qs = nq.robot_queries(depot, robot, 3, seed=0)
    check = FootprintChecker(depot, robot.footprint, margin_m=nq.FIT_MARGIN_M)
    plan = navigation_planner("grid", robot, depot, unknown_is_occupied=True)
    for q in qs:
        for x, y, yaw in (q.start, q.goal):
            lx, ly = depot.origin.to_local(x, y)
            assert check.pose_free_exact(lx, ly, yaw - depot.origin.yaw)
        obs = Observation(0.0, Pose2D(*q.start), Twist2D(0, 0, 0))
        res = plan(Pose2D(*q.start), Pose2D(*q.goal), {}, obs)
        assert res.ok, res.message


def test_the_time_limit_follows_the_way_round_a_wall_not_the_straight_line() -> None:
    """A goal behind a wall: the route goes round its end, and the run's time limit grows with it."""
    from gerona.geometry import Pose2D
    from gerona.planning import OccupancyGrid

    cells = np.zeros((100, 100), dtype=bool)  # 5 × 5 m at 0.05 m
    cells[0:80, 48:52] = True  # a wall x = 2.4..2.6 m from y = 0 to 4 m
    grid = OccupancyGrid.from_array(cells, 0.05, origin=Pose2D(0.0, 0.0, 0.0))
    routes = nq.RouteGraph(grid)
    a, b = (1.0, 1.0, 0.0), (4.0, 1.0, 0.0)
    d = routes.length_m(a, b)
    # round the wall's end at y ≈ 4.15 m (its end plus the route clearance): ≥ 2 · hypot(1.5, 3.15)
    assert 2 * math.hypot(1.4, 3.0) < d < 2 * math.hypot(1.6, 3.3) + 0.5
    assert routes.length_m((1.0, 4.6, 0.0), (4.0, 4.6, 0.0)) == pytest.approx(3.0, abs=0.06)  # above it
    assert routes.length_m((2.5, 1.0, 0.0), b) == pytest.approx(1.5)  # a pose in the wall: straight
    assert nb.time_limit_s(d, 1.0) > nb.time_limit_s(3.0, 1.0) + 3 * 3.0
    jobs = nb.jobs(maps=["tb3_sandbox"], rows=[("differential", "orthexp")], queries=3)
    assert all(j.labels["route_m"] >= j.labels["distance_m"] for j in jobs)


def test_unknown_rows_and_maps_are_named() -> None:
    with pytest.raises(ConfigError, match="--robots: no row has 'tank'"):
        nb.select_rows(["tank"], None)
    with pytest.raises(ConfigError, match="--controllers: no row has 'dwa'"):
        nb.select_rows(None, ["dwa"])
    with pytest.raises(ConfigError, match="no such row"):
        nb.select_rows(["omni"], ["hbz"])
    with pytest.raises(ConfigError, match="--maps: 'nowhere'"):
        nb.map_file("nowhere")
    assert nb.select_rows(["summit_xl"], None) == (
        ("summit_xl", "hbz"),
        ("summit_xl", "pbr"),
        ("summit_xl", "pure_pursuit"),
    )


def test_the_baseline_rows_run_only_when_named() -> None:
    assert not set(nb.BASELINE_ROWS) & set(nb.select_rows())
    assert nb.select_rows(None, ["mppi"]) == (("summit_xl", "mppi"), ("differential", "mppi"))
    assert nb.select_rows(["summit_xl"], ["hbz", "regulated_pure_pursuit"]) == (
        ("summit_xl", "hbz"),
        ("summit_xl", "regulated_pure_pursuit"),
    )


def _run(xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, events: list, paths: list) -> SimpleNamespace:
    t = np.arange(len(xs)) * 0.1
    return SimpleNamespace(trajectory={"t": t, "x": xs, "y": ys, "yaw": yaws}, events=events, paths=paths)


def test_driven_over_planned_is_one_for_a_path_driven_exactly_and_grows_with_a_zig_zag() -> None:
    path = PathSequence([GPath(np.c_[np.linspace(0, 10, 101), np.zeros(101)])])
    ready = [{"t": 0.0, "type": "path_ready"}]
    xs = np.linspace(0, 10, 201)
    exact = run_lengths(_run(xs, np.zeros(201), np.zeros(201), ready, [path]), 0.0)
    assert exact["driven_ratio"] == pytest.approx(1.0, abs=1e-6)
    zig = 0.3 * np.sign(np.sin(np.linspace(0, 20 * math.pi, 201)))
    wiggly = run_lengths(_run(xs, zig, np.zeros(201), ready, [path]), 0.0)
    assert wiggly["driven_ratio"] > 1.5
    # a replanned path counts only for the part driven on it
    half = PathSequence([GPath(np.c_[np.linspace(5, 10, 51), np.full(51, 1.0)])])
    two = [{"t": 0.0, "type": "path_ready"}, {"t": 10.0, "type": "path_ready"}]
    ys = np.where(xs < 5.0, 0.0, 1.0)
    r = run_lengths(_run(xs, ys, np.zeros(201), two, [path, half]), 0.0)
    assert r["planned_m"] == pytest.approx(10.0, abs=0.2)


def test_a_skid_steer_turn_on_the_spot_counts_its_pivot_arc_as_planned() -> None:
    """A robot turning half a turn about a pivot 0.3 m ahead moves its centre along a 0.3 m · π arc: that
    is what it was told to do, so it counts as planned (driven / planned stays 1)."""
    px = 0.3
    psi = np.linspace(0.0, math.pi, 50)
    cx, cy = px, 0.0  # the pivot stays put; the centre circles it
    xs, ys = cx - px * np.cos(psi), cy - px * np.sin(psi)
    events = [
        {"t": 0.0, "type": "path_ready"},
        {"t": 0.0, "type": "rotating", "heading_error_rad": math.pi},
        {"t": 4.9, "type": "rotating", "outcome": "succeeded"},
    ]
    path = PathSequence([GPath(np.c_[[0.0, 0.001], [0.0, 0.0]])])
    r = run_lengths(_run(xs, ys, psi, events, [path]), px)
    assert r["turn_arc_m"] == pytest.approx(px * math.pi, rel=0.02)
    assert r["driven_ratio"] == pytest.approx(1.0, rel=0.03)


def test_the_straight_drive_of_the_last_move_onto_the_goal_counts_as_planned() -> None:
    """At the end of a 5 m path a robot with its pivot 0.3 m ahead turns half a turn about it, drives its
    pivot 0.6 m to where the goal pose's pivot is and turns back: the navigator's own move (its
    ``aligning`` event says 0.6 m), not a detour."""
    px = 0.3
    s1 = np.linspace(0.0, 5.0, 51)
    psi = np.linspace(0.0, math.pi, 50)
    turn_x, turn_y = 5.0 + px - px * np.cos(psi), -px * np.sin(psi)
    back = np.linspace(5.0 + 2 * px, 5.0 + 2 * px - 0.6, 20)  # facing back: the pivot drives 0.6 m
    xs = np.concatenate((s1, turn_x, back))
    ys = np.concatenate((np.zeros(51), turn_y, np.zeros(20)))
    yaws = np.concatenate((np.zeros(51), psi, np.full(20, math.pi)))
    path = PathSequence([GPath(np.c_[s1, np.zeros(51)])])
    events = [{"t": 0.0, "type": "path_ready"},
              {"t": 5.0, "type": "aligning", "heading_error_rad": math.pi, "distance_m": 0.0, "drive_m": 0.6}]
    r = run_lengths(_run(xs, ys, yaws, events, [path]), px)
    assert r["planned_m"] == pytest.approx(5.0 + px * math.pi + 0.6, rel=0.03)
    assert r["driven_ratio"] == pytest.approx(1.0, rel=0.03)
    events[1].pop("drive_m")  # without it the same run reads as a 10 % detour
    assert run_lengths(_run(xs, ys, yaws, events, [path]), px)["driven_ratio"] > 1.08


def test_quick_runs_one_row_with_json_and_plot(tmp_path: Path) -> None:
    res = runner.invoke(
        app,
        ["bench", "navigate", "--quick", "--maps", "depot", "--robots", "omni", "--workers", "1", "--json",
         "--plot", str(tmp_path / "fig")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    d = json.loads(lines[0])
    assert d["quick"] is True and "runs" not in d
    (row,) = d["rows"]
    assert (row["map"], row["robot"], row["controller"], row["runs"]) == ("depot", "omni", "orthexp", 1)
    for key in ("success_rate", "collisions", "time_to_goal_s", "mean_speed_mps", "driven_ratio_mean",
                "driven_ratio_max", "min_clearance_m", "recoveries", "final_distance_max_m",
                "final_heading_max_rad"):  # fmt: skip
        assert key in row
    assert row["success_rate"] == 1.0 and row["collisions"] == 0, row["failures"]
    assert row["final_distance_max_m"] <= 0.25
    assert [Path(p).name for p in d["plots"]] == ["navigate_depot_omni_orthexp.png"]
    assert Path(d["plots"][0]).stat().st_size > 0


def test_bad_maps_option_is_one_line_exit_2() -> None:
    res = runner.invoke(app, ["bench", "navigate", "--quick", "--maps", "depot,nowhere"])
    assert res.exit_code == 2
    assert "--maps: 'nowhere'" in res.output


def test_the_journal_keeps_every_run_and_a_second_call_resumes_from_it(tmp_path: Path) -> None:
    """The first call runs the omni's depot query and journals it; the second, with one query more, takes
    that run from the journal (not run again: a marked copy comes back) and runs only the new one."""
    journal = tmp_path / "nav.jsonl"
    todo = nb.jobs(maps=["depot"], rows=[("omni", "orthexp")], queries=2)
    first = nb.run(maps=["depot"], rows=[("omni", "orthexp")], queries=1, workers=1,
                   jobs_list=todo[:1], journal=journal)  # fmt: skip
    assert first["resumed"] == 0 and first["process_time_s"] > 0
    (line,) = journal.read_text(encoding="utf-8").splitlines()
    kept = json.loads(line)
    assert kept["query"] == todo[0].labels["query"] and kept["reached_goal"]
    kept["status"] = "from the journal"
    journal.write_text(json.dumps(kept) + "\n" + '{"cut by an interrup', encoding="utf-8")
    second = nb.run(maps=["depot"], rows=[("omni", "orthexp")], queries=2, workers=1,
                    jobs_list=todo, journal=journal)  # fmt: skip
    assert second["resumed"] == 1 and second["runs"][0]["status"] == "from the journal"
    assert second["rows"][0]["runs"] == 2
    assert len(journal.read_text(encoding="utf-8").splitlines()) == 3  # the cut line stays, one run added


def test_a_journal_outside_an_existing_folder_is_named(tmp_path: Path) -> None:
    res = runner.invoke(app, ["bench", "navigate", "--quick", "--maps", "depot",
                              "--journal", str(tmp_path / "no" / "nav.jsonl")])  # fmt: skip
    assert res.exit_code == 2 and "--journal" in res.output
