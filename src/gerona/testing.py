"""Conformance helpers: run any registered controller in ideal conditions and measure it; and a
target-tracking closed loop (:func:`follow_target`) for the person-following controllers.

Ideal conditions: no noise, no roughness, ground-truth pose, no actuator lag, and the true vehicle equals
the controller's model (a skid-steered robot's true ICR set is the one the controller assumes; laws that
know no ICR model drive an ideal differential base). Used by the test suite; public so that users can
check their own controllers the same way (compare gymnasium's ``check_env``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.control import ControlStatus, make_controller, resolve
from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.robots import Kinematics, get_preset
from gerona.sim.lidar import LidarConfig
from gerona.sim.runner import RunResult, simulate
from gerona.sim.scenario import Scenario, parse_scenario
from gerona.sim.simulator import Simulator, Terrain
from gerona.sim.world import BoxObstacle, World

IDEAL_ROBOT: dict[Kinematics, str] = {
    Kinematics.DIFFERENTIAL: "differential",
    Kinematics.SKID_STEER: "summit_xl",
    Kinematics.ACKERMANN: "ackermann",
    Kinematics.BI_STEER: "bi_steer",
    Kinematics.OMNI: "omni",
}
IDEAL_SPEED: dict[Kinematics, float] = {
    Kinematics.DIFFERENTIAL: 0.8,
    Kinematics.SKID_STEER: 1.0,
    Kinematics.ACKERMANN: 0.6,
    Kinematics.BI_STEER: 0.6,
    Kinematics.OMNI: 1.0,
}
#: The three test paths of the conformance check.
PATHS: dict[str, tuple[str, dict[str, float]]] = {
    "line": ("straight", {"length_m": 20.0}),
    "circle": ("circle", {"radius_m": 3.0}),
    "lemniscate": ("lemniscate", {"a": 6.0, "laps": 1}),
}


def ideal_scenario(
    controller: str,
    kinematics: Kinematics,
    path: str = "line",
    *,
    reverse: bool = False,
    lateral_offset_m: float = 0.5,
    heading_offset_rad: float = math.radians(30.0),
    speed: float | None = None,
    params: dict[str, Any] | None = None,
    speed_law: dict[str, Any] | None = None,
    duration_s: float | None = None,
) -> Scenario:
    """A scenario in ideal conditions that starts ``lateral_offset_m`` left of the path's start and
    ``heading_offset_rad`` askew of the driving direction."""
    robot = get_preset(IDEAL_ROBOT[kinematics])
    cls = resolve(controller, robot)
    gen, gparams = PATHS[path]
    robot_spec: dict[str, Any] = {
        "preset": robot.name,
        "actuator_time_constant_s": 0.0,
        "steer_time_constant_s": 0.0,
    }
    if kinematics is Kinematics.SKID_STEER:
        robot_spec["controller_icr"] = "grass" if cls.uses_icr else "differential"
    data: dict[str, Any] = {
        "name": f"ideal_{controller}_{kinematics.value}_{path}{'_reverse' if reverse else ''}",
        "robot": robot_spec,
        "terrain": {"name": "ideal", "roughness": 0.0},
        "path": {"generator": gen, "params": gparams, "reverse": reverse},
        "controller": {"name": controller, "params": params or {}, "speed_law": speed_law or {}},
        "speed": speed or IDEAL_SPEED[kinematics],
        "sensors": {"pose_source": {"mode": "ground_truth", "encoder_noise_mps": 0.0, "gyro_noise_rps": 0.0}},
        "sim": {"duration_s": duration_s or 200.0, "max_error_m": 5.0},
    }
    scn = parse_scenario(data, source="ideal scenario")
    # start pose: offset to the left of the first pose, rotated by the heading offset
    from gerona.sim.build import build_path

    seq = build_path(scn)
    xy, yaw = seq.to_poses()
    x0, y0 = float(xy[0, 0]), float(xy[0, 1])
    theta0 = float(seq[0].theta[0])
    start = {
        "x": x0 - math.sin(theta0) * lateral_offset_m,
        "y": y0 + math.cos(theta0) * lateral_offset_m,
        "yaw": float(yaw[0]) + heading_offset_rad,
    }
    return scn.with_overrides(start=start)


def ideal_run(controller: str, kinematics: Kinematics, path: str = "line", **kwargs: Any) -> RunResult:
    """Run :func:`ideal_scenario`."""
    return simulate(ideal_scenario(controller, kinematics, path, **kwargs))


def settled_error(result: RunResult, *, after_m: float = 8.0) -> float:
    """Max |lateral error| (m) once the robot has covered ``after_m`` of the path (inf if it never did)."""
    s = result.trajectory["s"]
    mask = s >= after_m
    if not np.any(mask):
        return math.inf
    return float(np.max(np.abs(result.trajectory["error"][mask])))


def goal_distance(result: RunResult) -> float:
    """Distance (m) from the robot's final true position to the end of the path."""
    end = result.path[-1]
    return math.hypot(
        float(result.trajectory["x"][-1] - end.x[-1]), float(result.trajectory["y"][-1] - end.y[-1])
    )


# -- target tracking: a person walking along +x ahead, the path replanned to them every 0.5 s ----------
@dataclass
class TargetRun:
    """A target-tracking closed loop (:func:`follow_target`): true robot states and the person's x."""

    t: np.ndarray
    x: np.ndarray  # robot (true), m
    y: np.ndarray
    v: np.ndarray  # robot's true forward speed, m/s
    tx: np.ndarray  # person, m
    clearance: np.ndarray  # footprint → obstacles, m (inf without obstacles)
    status: list[ControlStatus]
    reason: list[str]
    collided: bool

    @property
    def gap(self) -> np.ndarray:
        return np.hypot(self.tx - self.x, self.y)

    def window(self, t0: float, t1: float = math.inf) -> np.ndarray:
        return (self.t >= t0) & (self.t < t1)


def follow_target(
    controller: str,
    robot: str,
    speed: Callable[[float], float],
    *,
    duration_s: float,
    start_gap_m: float = 2.0,
    box: BoxObstacle | None = None,
    desired_speed: float | None = None,
    with_velocity: bool = False,
    lost: tuple[float, float] | None = None,
    params: dict | None = None,
) -> TargetRun:
    """Target-tracking ``controller`` on ``robot`` (a preset name): the robot starts at rest at the origin
    facing +x, the person ``start_gap_m`` ahead walks along +x at ``speed(t)``, and the path to the person
    is replanned every 0.5 s. With ``box`` the world holds it and a lidar sees it (the person is not in the
    world, so the cloud has no person points). ``lost`` = (t0, t1): no target then; ``with_velocity``:
    the person's velocity is given (as a tracker would), else the controller estimates it."""
    rb = get_preset(robot)
    ctrl = make_controller(controller, rb, params)
    ctrl.set_desired_speed(desired_speed if desired_speed is not None else rb.limits.max_speed_mps)
    terrain = Terrain("grass" if rb.kinematics is Kinematics.SKID_STEER else "flat")
    world = World((box,)) if box is not None else None
    sim = Simulator(rb, terrain=terrain, world=world, lidar=LidarConfig() if box is not None else None)
    obs = sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    tx = start_gap_m
    rows, status, reason = [], [], []
    for k in range(round(duration_s / sim.control_dt)):
        t, p = obs.t, obs.pose
        seen = lost is None or not lost[0] <= t < lost[1]
        if k % 25 == 0 and seen:
            ctrl.set_path(PathSequence.single(Path([[p.x, p.y], [tx, 0.0]])))  # ends at the person
        o = obs._replace(
            target=Pose2D(tx, 0.0, 0.0) if seen else None,
            target_velocity=(speed(t), 0.0) if with_velocity and seen else None,
        )
        out = ctrl.step(o, sim.control_dt)
        veh = sim.vehicle
        rows.append((t, veh.x, veh.y, veh.vx, tx, sim.clearance() if box is not None else math.inf))
        status.append(out.status)
        reason.append(out.reason)
        obs = sim.step(out.command)
        tx += speed(t) * sim.control_dt
    a = np.array(rows)
    return TargetRun(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5], status, reason, sim.collided)


def walking(robot: str) -> float:
    """The person's pace: 80 % of the robot's top speed (2.4 m/s for the Summit XL, 0.96 m/s differential)."""
    return 0.8 * get_preset(robot).limits.max_speed_mps


def slows_and_stops(v: float, t_stop: float = 8.0) -> Callable[[float], float]:
    """Speed v, then a stop at 1 m/s² from ``t_stop``."""
    return lambda t: v if t < t_stop else max(0.0, v - (t - t_stop))
