"""The Follower with a local planner: the planner plans for the task's speed, and the controller's speed
law brakes for the goal of the global path, not for the end of every short local path."""

import numpy as np

from gerona.control import make_controller
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation import Follower
from gerona.observation import Observation
from gerona.path import PathSequence, straight
from gerona.robots import get_preset

ROBOT = get_preset("summit_xl")


class StubPlanner:
    """A local planner that returns the next ``length_m`` of a straight line ahead of the robot."""

    def __init__(self, length_m: float = 3.0, with_velocity: bool = True) -> None:
        self.length_m = length_m
        self.velocity: float | None = None
        self.global_path: PathSequence | None = None
        if not with_velocity:
            self.set_velocity = None  # type: ignore[assignment]

    def set_global_path(self, path: PathSequence) -> None:
        self.global_path = path

    def set_velocity(self, v: float) -> None:
        self.velocity = v

    def plan(self, obs: Observation, t: float) -> PathSequence:
        x0 = obs.pose.x
        xy = np.column_stack((np.linspace(x0, x0 + self.length_m, 61), np.zeros(61)))
        return PathSequence.from_poses(xy)


def hbz(speed: float = 2.5):  # type: ignore[no-untyped-def]
    ctrl = make_controller("kinematic_hbz", ROBOT)
    ctrl.set_desired_speed(speed)
    return ctrl


def test_start_gives_the_planner_the_tasks_speed() -> None:
    planner = StubPlanner()
    fol = Follower(ROBOT, hbz(2.5), local_planner=planner)
    fol.start(straight(length_m=40.0))
    assert planner.velocity == 2.5
    fol.start(straight(length_m=40.0), velocity_mps=1.2)
    assert planner.velocity == 1.2
    Follower(ROBOT, hbz(), local_planner=StubPlanner(with_velocity=False)).start(straight(length_m=9.0))


def test_the_speed_law_brakes_for_the_global_goal_not_the_local_paths_end() -> None:
    """20 m before the goal a 3 m local path commands the speed of the global path itself; with a planner
    whose path ends 3 m ahead the goal term alone would take ≈ 1 − e^(−0.4/3) = 12 % off."""
    obs = Observation(0.0, Pose2D(20.0, 0.0, 0.0), Twist2D(2.3, 0.0, 0.0), obstacles=np.zeros((0, 2)))
    path = straight(length_m=40.0)
    direct = Follower(ROBOT, hbz())
    direct.start(path)
    v_direct = direct.step(obs, 0.02).command.v
    local = Follower(ROBOT, hbz(), local_planner=StubPlanner(3.0))
    local.start(path)
    v_local = local.step(obs, 0.02).command.v
    assert abs(v_local - v_direct) < 0.01 * v_direct
    near = Observation(0.0, Pose2D(37.5, 0.0, 0.0), Twist2D(2.3, 0.0, 0.0), obstacles=np.zeros((0, 2)))
    v_near = local.step(near, 0.02).command.v  # 2.5 m before the goal: it does brake
    assert v_near < 0.9 * v_local
