"""Person following drives the follower's cycle (`Follower.drive` / `Follower.guard`), with the end of the
controller's path left to the caller: the follower's task ends there, person following holds; a speed
limit of the caller's applies after the obstacle factor of eq. (5.2) and before the collision avoider."""

import math

import numpy as np

from gerona.control import make_controller
from gerona.control.base import ControlOutput
from gerona.core import ControlStatus, Feedback, NavStatus
from gerona.following import FollowingParams, PersonFollowingSystem
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation import Follower
from gerona.observation import Observation
from gerona.path import straight
from gerona.robots import Command, RobotModel, VelocityCommand, get_preset, stop_command
from gerona.tracking import Detection

ROBOT = get_preset("summit_xl")


def at(
    x: float, y: float = 0.0, t: float = 0.0, cloud: np.ndarray | None = None, speed: float = 1.0
) -> Observation:
    pts = np.zeros((0, 2)) if cloud is None else cloud
    return Observation(t, Pose2D(x, y, 0.0), Twist2D(speed, 0.0, 0.0), obstacles=pts)


class SpyAvoider:
    """Records the commands it is given; stops the robot (OBSTACLE) while ``block`` is set."""

    def __init__(self, block: bool = False) -> None:
        self.block = block
        self.seen: list[Command] = []

    def filter(self, command: Command, obs: Observation, robot: RobotModel) -> tuple[Command, ControlStatus]:
        self.seen.append(command)
        if self.block:
            return stop_command(robot.kinematics), ControlStatus.OBSTACLE
        return command, ControlStatus.OKAY


def hbz(speed: float = 1.5):  # type: ignore[no-untyped-def]
    ctrl = make_controller("kinematic_hbz", ROBOT)
    ctrl.set_desired_speed(speed)
    return ctrl


def test_drive_returns_the_end_of_path_and_leaves_the_task_to_the_caller() -> None:
    """At the end of the path `drive` returns END_OF_PATH with a stop and ends nothing (the avoider is not
    asked); `step` on the same state ends the task (the follower's policy)."""
    avoider = SpyAvoider()
    fol = Follower(ROBOT, hbz(), avoider=avoider)
    fol.start(straight(length_m=5.0))
    events: list = []
    out = fol.drive(at(5.5), 0.02, events)
    assert out.status is ControlStatus.END_OF_PATH and out.command == stop_command(ROBOT.kinematics)
    assert fol.running and not events and not avoider.seen and not out.blocked
    fol.start(straight(length_m=5.0))
    fol.step(at(0.0), 0.02)  # the robot started at the path's start and drove it
    step = fol.step(at(5.02), 0.02)
    assert step.done and step.status is NavStatus.SUCCESS and not fol.running


def test_the_speed_limit_applies_after_the_obstacle_factor_and_before_the_avoider() -> None:
    """Eq. (5.2)'s factor, then the caller's limit (here: half), then the avoider sees the limited command;
    one ``obstacle`` event while the avoider holds the robot, again after it let go. The avoider's stop
    holds while the body still rolls (the avoider lets the command through, the body is not at rest)."""
    cloud = np.array([[2.0, 0.0]])
    path = straight(length_m=30.0)
    plain = Follower(ROBOT, hbz())
    plain.start(path)
    v_plain = plain.drive(at(1.0, cloud=cloud), 0.02, []).command
    avoider = SpyAvoider()
    fol = Follower(ROBOT, hbz(), avoider=avoider, obstacle_k_o=0.3)
    fol.start(path)
    limits: list[Command] = []

    def half(cmd: Command, obs: Observation) -> Command:
        limits.append(cmd)
        assert isinstance(cmd, VelocityCommand)
        return VelocityCommand(0.5 * cmd.v, 0.5 * cmd.omega)

    out = fol.drive(at(1.0, cloud=cloud), 0.02, [], speed_limit=half)
    assert isinstance(v_plain, VelocityCommand) and isinstance(out.command, VelocityCommand)
    assert limits[0].v < v_plain.v  # the obstacle factor came first
    assert out.command.v == 0.5 * limits[0].v and avoider.seen == [out.command]
    avoider.block = True
    events: list = []
    for k in range(3):
        out = fol.drive(at(1.0, t=0.02 * k, cloud=cloud), 0.02, events)
        assert out.blocked and out.command == stop_command(ROBOT.kinematics)
    assert [e.kind for e in events] == [Feedback.OBSTACLE]
    avoider.block = False
    out = fol.drive(at(1.0, cloud=cloud), 0.02, events)  # still rolling at 1 m/s: the stop holds
    assert out.blocked and out.command == stop_command(ROBOT.kinematics)
    out = fol.drive(at(1.0, cloud=cloud, speed=0.005), 0.02, events)  # at rest: the command passes
    assert not out.blocked and isinstance(out.command, VelocityCommand) and out.command.v > 0.0
    avoider.block = True
    fol.drive(at(1.0, cloud=cloud), 0.02, events)
    assert [e.kind for e in events] == [Feedback.OBSTACLE, Feedback.OBSTACLE]


def following(avoider: SpyAvoider | None = None, name: str = "kinematic_hbz_tt") -> PersonFollowingSystem:
    ctrl = make_controller(name, ROBOT)
    ctrl.set_desired_speed(1.5)
    return PersonFollowingSystem(
        ROBOT, ctrl, avoider=avoider, params=FollowingParams(planner="straight", predict_movers=False)
    )


def test_person_following_drives_the_followers_cycle() -> None:
    """Every cycle with a target goes through the system's `Follower.drive` (no copy of the cycle)."""
    system = following(SpyAvoider())
    assert isinstance(system.follower, Follower) and system.follower.controller is system.controller
    calls: list[Observation] = []
    drive = system.follower.drive

    def spy(obs: Observation, dt: float, events: list, **kw: object) -> object:
        calls.append(obs)
        return drive(obs, dt, events, **kw)  # type: ignore[arg-type]

    system.follower.drive = spy  # type: ignore[method-assign]
    n = 0
    for k in range(8):
        out = system.step(at(0.0, t=0.1 * k), Detection(0.1 * k, 6.0, 0.0), 0.1)
        n += out.estimate is not None and out.global_path is not None
    assert n > 0 and len(calls) == n
    assert all(c.target is not None for c in calls)  # the tracked person is the controller's target


def test_at_the_end_of_its_path_person_following_holds_through_the_avoider() -> None:
    """The controller at the end of its path (END_OF_PATH): the system commands a stop, still through the
    collision avoider (which reports the obstacle), and keeps following — nothing ends."""

    class AtEnd(type(make_controller("kinematic_hbz_tt", ROBOT))):  # type: ignore[misc]
        def step(self, obs: Observation, dt: float) -> ControlOutput:
            return ControlOutput(self._stop, ControlStatus.END_OF_PATH, "at the end of the path")

    avoider = SpyAvoider(block=True)
    ctrl = AtEnd(ROBOT)
    system = PersonFollowingSystem(
        ROBOT, ctrl, avoider=avoider, params=FollowingParams(planner="straight", predict_movers=False)
    )
    kinds = []
    for k in range(5):
        out = system.step(at(0.0, t=0.1 * k), Detection(0.1 * k, 6.0, 0.0), 0.1)
        kinds += [e.kind for e in out.events]
    assert out.command == stop_command(ROBOT.kinematics) and out.estimate is not None
    assert avoider.seen and all(c == stop_command(ROBOT.kinematics) for c in avoider.seen)
    assert out.reason == "obstacle in the collision box" and kinds.count(Feedback.OBSTACLE) == 1
    avoider.block = False
    out = system.step(at(0.0, t=0.5, speed=0.0), Detection(0.5, 6.0, 0.0), 0.1)
    assert out.reason == "at the end of the path" and math.isfinite(out.command.v)


def test_the_pipeline_reads_the_controllers_gap_and_local_planner_declarations() -> None:
    """The gap parameter the controller declares gets ``following.desired_distance_m``, and the local
    planner is kept as it declares — also when the controller is given by its family name."""
    from gerona.sim.person_agent import follow_pipeline
    from gerona.sim.runner import resolve_scenario

    base = resolve_scenario("jogger_park_loop")
    for name, gap, local in (("hbz_tt", "des_dist", True), ("kinematic_hbz_tt", "des_dist", True),
                             ("ofc", "goal_x", False)):  # fmt: skip
        scn = base.with_overrides(controller=name, following={**base.following, "desired_distance_m": 2.5})
        system = follow_pipeline(scn).agent.system  # type: ignore[attr-defined]
        assert getattr(system.controller.params, gap) == 2.5, name
        assert (system.local_planner is not None) is local, name
    kept = base.with_overrides(controller="ofc", controller_params={"goal_x": 3.0})
    assert follow_pipeline(kept).agent.system.controller.params.goal_x == 3.0  # type: ignore[attr-defined]
