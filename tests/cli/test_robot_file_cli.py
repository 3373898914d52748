"""A robot that is not a preset (examples/robots/field_skid.yaml) through every command that names a
robot: run, navigate, follow, plan, identify, tune, and the ROS node's configuration."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from gerona.cli.main import app
from gerona.core import NavStatus
from gerona.robots import load_robot
from gerona.ros.bridge import TaskSource
from gerona.sim.build import build
from gerona.sim.scenario import load_scenario
from gerona.sim.skid_fidelity import FidelitySkidSteerVehicle
from gerona.sim.vehicles import SkidSteerVehicle

runner = CliRunner()
ROBOTS = Path(__file__).resolve().parents[2] / "examples" / "robots"
FIELD_SKID = ROBOTS / "field_skid.yaml"
MAPS = Path(__file__).resolve().parents[2] / "src" / "gerona" / "maps"


def one_json(res: object) -> dict:
    assert res.exit_code == 0, res.output  # type: ignore[attr-defined]
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]  # type: ignore[attr-defined]
    assert len(lines) == 1, res.stdout  # type: ignore[attr-defined]
    return json.loads(lines[0])


def test_run_takes_the_robot_file_relative_to_the_scenario(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # the robot file is found beside the scenario, not in the working directory
    d = one_json(runner.invoke(app, ["run", str(ROBOTS / "field_skid_run.yaml"), "--json"]))
    assert d["completed"] and d["robot"] == str(FIELD_SKID)
    assert d["max_speed_mps"] <= 1.0 + 1e-9  # the file's top speed, not a preset's
    assert d["max_error_m"] < 0.1


def test_the_simulator_drives_the_files_vehicle_model(tmp_path: Path) -> None:
    setup = build(load_scenario(ROBOTS / "field_skid_run.yaml"))
    veh = setup.simulator.vehicle
    assert isinstance(veh, FidelitySkidSteerVehicle) and veh.model is setup.robot.vehicle
    assert setup.robot.name == "field_skid" and setup.robot.icr == setup.robot.icr_by_terrain["grass"]
    # a file without a vehicle section: the kinematic skid-steer vehicle
    data = yaml.safe_load(FIELD_SKID.read_text())
    del data["vehicle"]
    (tmp_path / "plain.yaml").write_text(yaml.safe_dump(data))
    scn = yaml.safe_load((ROBOTS / "field_skid_run.yaml").read_text())
    scn["robot"] = "plain.yaml"
    (tmp_path / "scn.yaml").write_text(yaml.safe_dump(scn))
    plain = build(load_scenario(tmp_path / "scn.yaml")).simulator.vehicle
    assert type(plain) is SkidSteerVehicle


def test_overrides_and_copies_of_the_scenario_keep_the_robot_file(tmp_path: Path) -> None:
    shutil.copy(FIELD_SKID, tmp_path / "r.yaml")
    scn_text = "robot: {preset: r.yaml, controller_icr: asphalt}\npath: {generator: u_curve}\n"
    (tmp_path / "s.yaml").write_text(scn_text)
    scn = load_scenario(tmp_path / "s.yaml")
    again = scn.with_overrides(speed=0.5).model_dump()  # what benchmark jobs re-parse, without base_dir
    assert again["robot"]["preset"] == str(tmp_path / "r.yaml")
    assert build(scn).robot.icr == load_robot(tmp_path / "r.yaml").icr_by_terrain["asphalt"]


def test_a_bad_robot_file_in_a_scenario_exits_2_naming_file_and_field(tmp_path: Path) -> None:
    data = yaml.safe_load(FIELD_SKID.read_text())
    data["limits"]["max_speed_mps"] = 0
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data, allow_unicode=True))
    (tmp_path / "s.yaml").write_text("robot: r.yaml\npath: {generator: u_curve}\n")
    res = runner.invoke(app, ["run", str(tmp_path / "s.yaml"), "--json"])
    assert res.exit_code == 2 and res.stdout == ""
    msg = " ".join(res.stderr.split())
    assert f"{tmp_path / 'r.yaml'}: invalid robot description: limits.max_speed_mps" in msg
    (tmp_path / "s2.yaml").write_text("robot: {preset: sumit_xl}\npath: {generator: u_curve}\n")
    res = runner.invoke(app, ["run", str(tmp_path / "s2.yaml")])
    assert res.exit_code == 2
    assert "robot.preset: unknown robot preset 'sumit_xl'" in " ".join(res.stderr.split())


def test_navigate_with_the_robot_file() -> None:
    args = ["navigate", str(ROBOTS / "field_skid_navigate.yaml"), "--goal", "17,4,0", "--json"]
    d = one_json(runner.invoke(app, args))
    assert d["status"] == "success" and d["collisions"] == 0 and d["max_speed_mps"] <= 1.0 + 1e-9


def test_follow_with_the_robot_file() -> None:
    d = one_json(runner.invoke(app, ["follow", str(ROBOTS / "field_skid_follow.yaml"), "--json"]))
    assert d["collisions"] == 0 and d["time_lost_s"] == 0.0
    assert d["min_gap_m"] > 1.0 and d["mean_abs_gap_error_m"] < 0.4


def test_plan_with_the_robot_file() -> None:
    args = ["plan", str(MAPS / "rooms.yaml"), "--start", "2,2,0", "--goal", "17,4,0"]
    args += ["--robot", str(FIELD_SKID)]
    d = one_json(runner.invoke(app, [*args, "--json"]))
    assert d["status"] == "success" and d["request"]["robot"] == str(FIELD_SKID)
    res = runner.invoke(app, [*args[:-1], str(ROBOTS / "missing.yaml")])
    assert res.exit_code == 2 and "missing.yaml: robot description file not found" in res.stderr


def test_identify_simulates_the_robot_file() -> None:
    args = ["identify", "--simulate", "--robot", str(FIELD_SKID), "--terrain", "grass", "--duration", "20"]
    d = one_json(runner.invoke(app, [*args, "--json", "--maxiter", "30"]))
    names = ("x_icr", "y_icr_l", "y_icr_r", "alpha_l", "alpha_r")
    assert d["true_icr"] == dict(zip(names, (0.12, 0.44, -0.47, 0.9, 0.92), strict=True))  # the file's
    assert abs(d["x_icr"] - 0.12) < 0.03 and abs(d["alpha_l"] - 0.9) < 0.03


def test_tune_the_robot_file() -> None:
    args = ["tune", str(FIELD_SKID), "--terrain", "grass", "--path", str(ROBOTS / "field_skid_run.yaml")]
    args += ["--max-error-m", "0.05", "--speeds", "0.5,1.0", "--seeds", "1", "--json"]
    d = one_json(runner.invoke(app, args))
    assert [r["speed_mps"] for r in d["rows"]] == [0.5, 1.0] and d["robot_name"] == "field_skid"
    assert d["recommended_speed_mps"] in (0.5, 1.0)
    assert d["settings"]["scenario"]["robot"] == {"preset": str(FIELD_SKID), "controller_icr": "grass"}
    assert d["check"]["within_bound"]
    assert d["icr_set"]["x_icr"] == 0.12 and d["provenance"]["log"] == "field_skid_grass.bag"  # the set used


def test_the_ros_node_configuration_takes_the_robot_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from gerona.ros.bridge import build_stack
    from gerona.ros.config import load_node_config

    cfg = load_node_config(overrides={"robot": str(FIELD_SKID)})
    stack = build_stack(cfg, plan=lambda *a, **k: None)
    assert stack.robot.name == "field_skid" and stack.robot.limits.max_speed_mps == 1.0
    # a relative file in a --config file is relative to that file, whatever the working directory
    shutil.copy(FIELD_SKID, tmp_path / "robot.yaml")
    node = "robot: {preset: robot.yaml, controller_icr: asphalt}\nspeed_mps: 0.6\n"
    (tmp_path / "node.yaml").write_text(node)
    monkeypatch.chdir(ROBOTS.parent)
    cfg = load_node_config(config_file=tmp_path / "node.yaml")
    assert cfg.robot.preset == str(tmp_path / "robot.yaml")
    robot = build_stack(cfg, plan=lambda *a, **k: None).robot
    assert robot.icr == robot.icr_by_terrain["asphalt"]


def test_the_ros_node_core_drives_the_robot_file_to_a_goal() -> None:
    from gerona.geometry import Pose2D
    from gerona.ros.node import Bridge, Task, load_node_config
    from gerona.sim import LidarConfig, Simulator

    bridge = Bridge(load_node_config(overrides={"robot": str(FIELD_SKID)}))
    sim = Simulator(bridge.robot, lidar=LidarConfig())
    obs = sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    bridge.set_odometry(obs.t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
    bridge.navigate_to(Pose2D(3.0, 1.0, 0.0, "map"), Task(TaskSource.TOPIC))
    result = None
    while obs.t < 60.0 and result is None:
        out = bridge.step(obs.t).output
        result = out.result
        obs = sim.step(out.command)
        bridge.set_odometry(obs.t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
        bridge.set_cloud(obs.obstacles, "base_link")
    assert result is not None and result.status is NavStatus.SUCCESS
    assert math.hypot(obs.pose.x - 3.0, obs.pose.y - 1.0) < 0.3
