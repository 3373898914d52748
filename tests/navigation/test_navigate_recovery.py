"""`gerona navigate` in the simulator: the start rotation (each kinematics), a goal behind the robot, the
goal heading, an unmapped box on the path (recovered) and a blocked door (a named failure, soon)."""

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from gerona.bench.nav_measures import run_lengths
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.navigation.motion import rotation_pivot_x
from gerona.planning import OccupancyGrid, save_map
from gerona.robots import get_preset
from gerona.sim.navigate import navigate
from gerona.sim.scenario import Scenario

CONTROLLER = {"differential": "pure_pursuit", "summit_xl": "pure_pursuit", "omni": "orthexp",
              "ackermann": "pure_pursuit", "bi_steer": "pure_pursuit", "rmp440": "hbz"}  # fmt: skip
ROOMS = Path(__file__).resolve().parents[2] / "src/gerona/scenarios/summit_rooms_navigate.yaml"


def room_map(folder: Path, name: str, boxes: tuple[tuple[float, float, float, float], ...] = ()) -> str:
    """An 8 m × 5 m walled room (0.1 m cells) with boxes (x0, y0, x1, y1), written as a ROS map."""
    a = np.zeros((50, 80), bool)
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = True
    for x0, y0, x1, y1 in boxes:
        a[round(y0 * 10) : round(y1 * 10), round(x0 * 10) : round(x1 * 10)] = True
    f = folder / f"{name}.yaml"
    save_map(OccupancyGrid.from_array(a, 0.1), f)
    return str(f)


def scenario(preset: str, start: tuple[float, float, float], map_file: str, **extra: Any) -> Scenario:
    d = {
        "name": f"{preset}_room",
        "robot": {"preset": preset},
        "terrain": {"name": "flat"},
        "map": {"file": map_file},
        "start": dict(zip(("x", "y", "yaw"), start, strict=True)),
        "controller": CONTROLLER[preset],
        "speed": 0.8,
        "sensors": {"lidar": {"range_max_m": 8.0, "fov_deg": 270, "resolution_deg": 1.0, "rate_hz": 10}},
        "collision_avoider": {},
        "sim": {"duration_s": 60},
        **extra,
    }
    return Scenario.model_validate(d)


def heading_error(run: Any) -> float:
    return abs(math.remainder(run.goal.yaw - run.trajectory["yaw"][-1], 2 * math.pi))


def events(run: Any, kind: str) -> list[dict[str, Any]]:
    return [e for e in run.summary["recovery_events"] if e["type"] == kind]


@pytest.mark.parametrize("preset", ["differential", "summit_xl", "omni"])
def test_a_robot_facing_furniture_turns_on_the_spot_before_it_follows(preset: str, tmp_path: Path) -> None:
    """A cupboard 0.8 m ahead, the goal behind: the robot turns first (the Summit XL, which turns about
    its ICR 0.28 m ahead, backs off a little to make room), then drives; it never touches anything (the
    old navigator drove off forwards into the cupboard's collision box and stood there)."""
    m = room_map(tmp_path, "cupboard", ((5.0, 1.0, 5.4, 4.0),))
    run = navigate(scenario(preset, (4.2, 2.5, 0.0), m), Pose2D(1.5, 2.5, math.pi))
    s = run.summary
    assert s["status"] == "success" and s["collisions"] == 0 and s["min_clearance_m"] > 0.03, s["reason"]
    rot = events(run, "rotating")
    assert rot[0]["t"] == 0.0 and "done" in rot[1]["reason"], rot
    tr = run.trajectory
    k = int(np.searchsorted(tr["t"], rot[1]["t"]))
    assert abs(math.remainder(tr["yaw"][k] - math.pi, 2 * math.pi)) < 0.25  # facing the path
    assert math.hypot(tr["x"][k] - 4.2, tr["y"][k] - 2.5) < 0.7  # turned where it stood
    assert s["final_heading_error_rad"] <= 0.1 + 1e-3 and s["recoveries"] == 0


def test_a_robot_turning_about_an_icr_ahead_starts_facing_away_beside_a_wall(tmp_path: Path) -> None:
    """The RMP 440 (ICRs 0.6 m ahead of its centre: a turn on the spot sweeps a 1.26 m circle) 0.5 m from
    a wall, facing away from its goal: the short turn does not fit; the long way round fits only under the
    tight check, else a manoeuvre for its pivot is planned; either way no collision, goal reached (before:
    the start turn was given up and HBZ swung its rear into the wall at t = 0.56 s)."""
    m = room_map(tmp_path, "wallroom")
    run = navigate(scenario("rmp440", (4.0, 1.0, math.pi), m), Pose2D(6.0, 3.0, 0.0), time_budget_s=20.0)
    s = run.summary
    assert s["status"] == "success" and s["collisions"] == 0, s["reason"]
    rot = events(run, "rotating")
    turned = "done" in rot[1]["reason"] and abs(rot[0]["heading_error_rad"]) > 2.0  # the whole turn, made
    assert turned or ("no room" in rot[1]["reason"] and len(run.paths) >= 2), rot  # or the manoeuvre's plan
    assert s["min_clearance_m"] > 0.02
    assert s["final_heading_error_rad"] <= 0.1 + 1e-3


@pytest.mark.parametrize("preset", ["ackermann", "bi_steer"])
def test_a_car_facing_furniture_reaches_the_goal_with_a_manoeuvre(preset: str, tmp_path: Path) -> None:
    m = room_map(tmp_path, "cupboard", ((5.0, 1.0, 5.4, 4.0),))
    scn = scenario(preset, (4.2, 2.5, 0.0), m)
    run = navigate(scn, Pose2D(1.5, 2.5, math.pi))
    s = run.summary
    assert s["planner"] == "kinematic" and s["status"] == "success" and s["collisions"] == 0, s["reason"]
    assert any(not seg.forward for seg in run.paths[0])  # backs out, then drives off: a cusp
    assert not events(run, "rotating")  # a car does not turn on the spot
    assert s["final_heading_error_rad"] == pytest.approx(heading_error(run))
    assert s["final_heading_error_rad"] < 0.35
    assert run.result is not None and run.result.final_heading_error_rad is not None
    with pytest.raises(ConfigError, match="point robot"):
        navigate(scn, Pose2D(1.5, 2.5, math.pi), planner="grid")


@pytest.mark.parametrize("preset", ["differential", "summit_xl", "ackermann"])
def test_a_goal_behind_the_robot(preset: str, tmp_path: Path) -> None:
    """The goal 2.5 m behind, facing the robot's own heading: turn, drive, turn back at the goal (a car
    reverses)."""
    run = navigate(scenario(preset, (5.0, 2.5, 0.0), room_map(tmp_path, "empty")), Pose2D(2.5, 2.5, 0.0))
    s = run.summary
    assert s["status"] == "success" and s["collisions"] == 0 and s["final_goal_distance_m"] < 0.35, s
    if preset == "ackermann":
        assert not run.paths[0][0].forward and s["final_heading_error_rad"] < 0.35
    else:
        assert events(run, "rotating") and events(run, "aligning")
        assert s["final_heading_error_rad"] <= 0.1 + 1e-3
        # the last move's straight part, counted as planned: from the pivot to the goal pose's pivot, which
        # is the reference point's distance for a robot that turns about it, and within 2·x_p of it else
        px = rotation_pivot_x(get_preset(preset))
        approach = events(run, "aligning")[0]
        drive, d = approach["drive_m"], approach["distance_m"]
        assert drive == pytest.approx(d) if px == 0.0 else 0.0 < drive <= d + 2 * px
        lengths = run_lengths(run, px)
        assert lengths["driven_ratio"] is not None and lengths["driven_ratio"] <= 1.15


def test_the_goal_heading_between_the_rooms() -> None:
    run = navigate(ROOMS, Pose2D(17.0, 4.0, 1.57))  # the path arrives heading ≈ east
    s = run.summary
    assert s["status"] == "success" and s["final_heading_error_rad"] <= 0.1 + 1e-3
    assert s["final_heading_error_rad"] == pytest.approx(heading_error(run))
    assert s["result"]["final_heading_error_rad"] <= 0.1


def rooms_with(obstacles: list[dict[str, Any]], **extra: Any) -> Scenario:
    d = yaml.safe_load(ROOMS.read_text())
    return Scenario.model_validate({**d, "obstacles": obstacles, **extra})


def test_an_unmapped_box_on_the_path_is_recovered_by_a_replan() -> None:
    """A box the map does not have, on the planned path beyond the door (out of the lidar's sight when the
    robot plans): the collision box stops the robot, the navigator says so, replans around what the lidar
    saw, and arrives (the old navigator stood still until the run's time limit)."""
    goal = Pose2D(17.0, 4.0, 0.0)
    free = np.vstack([seg.xy for seg in navigate(rooms_with([]), goal).paths[0]])
    y_on_path = float(free[np.argmin(np.abs(free[:, 0] - 13.8)), 1])  # where the plan crosses x = 13.8 m
    box = {"type": "box", "x": 13.8, "y": y_on_path, "length": 0.6, "width": 2.5}
    run = navigate(rooms_with([box]), goal)
    s = run.summary
    assert s["status"] == "success" and s["collisions"] == 0, s["reason"]
    assert s["recoveries"] >= 1 and s["result"]["recovery_log"][0]["behaviour"] == "replan"
    assert events(run, "blocked") and "collision box" in events(run, "blocked")[0]["reason"]
    assert len(run.paths) >= 2
    xy = np.vstack([seg.xy for seg in run.paths[-1]])  # the last plan goes round the box
    inside = (np.abs(xy[:, 0] - 13.8) < 0.3 + 0.3) & (np.abs(xy[:, 1] - y_on_path) < 1.25 + 0.3)
    assert not inside.any()


def test_a_blocked_door_ends_stuck_after_recovery_well_before_the_time_limit() -> None:
    door = {"type": "box", "x": 10.5, "y": 7.0, "length": 0.4, "width": 3.0}
    scn = rooms_with([door])
    run = navigate(scn, Pose2D(17.0, 4.0, 0.0))
    s = run.summary
    assert s["status"] == "blocked" and s["reason"].startswith("stuck after recovery"), s["reason"]
    assert s["recoveries"] == 10 and s["collisions"] == 0  # 2 rounds of the 5 behaviours
    blocked = events(run, "blocked")
    first = blocked[0]["t"]
    assert s["duration_s"] - first <= 90.0 and s["duration_s"] < 0.75 * scn.sim.duration_s
    behaviours = {e["behaviour"] for e in events(run, "recovery")}
    assert behaviours == {"replan", "rotate", "retrace", "backup", "wait"}
    assert s["steps"] == len(run.trajectory["t"]) - 1  # the run ended with the task


def test_the_scenario_navigator_section(tmp_path: Path) -> None:
    m = room_map(tmp_path, "cupboard", ((5.0, 1.0, 5.4, 4.0),))
    with pytest.raises(ConfigError, match=r"navigator\.recovery\.rounds"):
        navigate(scenario("differential", (4.2, 2.5, 0.0), m, navigator={"recovery": {"rounds": 0}}),
                 Pose2D(1.5, 2.5, math.pi))  # fmt: skip
    off = {"start_rotation": False, "align_goal_heading": False, "recovery": {"enabled": False}}
    run = navigate(scenario("differential", (4.2, 2.5, 0.0), m, navigator=off), Pose2D(1.5, 2.5, math.pi))
    assert not events(run, "rotating") and run.summary["status"] != "success"  # the old behaviour, named


def test_a_goal_walled_in_by_unmapped_obstacles_ends_stuck_with_the_default_recovery() -> None:
    """A pen of boxes the map does not have round the goal: every way in is blocked. With the default
    recovery settings the task ends "stuck after recovery" (move_base's ABORTED) instead of driving round
    the pen until the time limit: the recovery count starts afresh only on progress towards the goal, not
    on metres driven round it."""
    pen = [
        {"type": "box", "x": 14.8, "y": 4.0, "length": 0.2, "width": 2.6},
        {"type": "box", "x": 17.2, "y": 4.0, "length": 0.2, "width": 2.6},
        {"type": "box", "x": 16.0, "y": 5.2, "length": 2.6, "width": 0.2},
        {"type": "box", "x": 16.0, "y": 2.8, "length": 2.6, "width": 0.2},
    ]
    scn = rooms_with(pen)
    scn = scn.with_overrides(sim={**scn.sim.model_dump(), "duration_s": 400.0})
    run = navigate(scn, Pose2D(16.0, 4.0, 0.0))
    s = run.summary
    assert s["collisions"] == 0
    assert s["status"] in ("blocked", "no_path_found"), (s["status"], s["reason"])
    assert s["duration_s"] < 400.0 and not s["reached_goal"]
