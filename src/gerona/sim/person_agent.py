"""The person-following agent of `gerona follow` and its pipeline (`gerona.sim.loop`): the system of
Fig. 5.2 with the simulated person and detector.

The scenario's ``target:`` section is the person: a route (default: the scenario's ``path``) walked and
jogged with a pace programme (`gerona.sim.person.PacedRoute`), a circle the lidar sees and the robot can
hit — a mover of the engine's world. The detector (`gerona.sim.detector.PersonDetector`: noise, range,
field of view, missed detections, occlusion) reports the person at its own rate, relative to the robot's
true pose and expressed in the frame of the robot's pose source (so drifting odometry shifts detections
like it shifts the obstacle cloud). `gerona.following.PersonFollowingSystem` tracks, replans, plans
locally and controls. The engine honours the scenario's engine-level fields (`gerona.sim.engine`);
``supervisors`` watch a path-following task and are refused here by name.

Figures (`gerona.sim.result.FollowMetrics`), all from ground truth:

- ``gap_m``: the straight-line distance robot → person (reference point to centre); the gap error is
  gap − l (l = ``following.desired_distance_m``), averaged (``mean_abs_gap_error_m``) and maximised over
  the samples after the robot first came within 0.5 m of l (``acquired_at_s``; the approach from the start
  pose is not an error of following).
- ``min_gap_m``: the closest the robot came to the person; ``collisions`` counts contacts with anything,
  the person included; ``min_clearance_m`` is the clearance to everything but the person.
- ``time_lost_s``: time without a target estimate after the first detection; ``detection_rate``.
- ``mean_speed_mps`` (robot, over the whole run) against ``target_mean_speed_mps`` (the person's).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gerona.control.registry import resolve
from gerona.core import Feedback
from gerona.errors import ConfigError, GeronaError
from gerona.following import FollowingParams, PersonFollowingSystem
from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import RobotModel
from gerona.sim.agents import map_of
from gerona.sim.build import build_controller, build_follower, build_path, build_robot, build_world
from gerona.sim.detector import PersonDetector
from gerona.sim.engine import build_engine, check_terrains
from gerona.sim.loop import AgentStep, Pipeline, run_metadata
from gerona.sim.person import PacedRoute, PaceLeg, person
from gerona.sim.result import Figures, FollowMetrics, RunResult
from gerona.sim.scenario import Scenario
from gerona.sim.world import World
from gerona.tracking import KalmanTracker, TrackerParams

__all__ = ["JOGGER_ACCEL_PSD", "PersonFollowingAgent", "build_person", "follow_pipeline"]

#: the tracker's acceleration spectral density for a jogger (m²/s³; `TrackerParams.accel_psd`)
JOGGER_ACCEL_PSD = 0.3
#: the agent's trajectory columns
COLUMNS = ("target_x", "target_y", "target_speed", "est_x", "est_y", "gap", "detected", "lost")


def _route(scn: Scenario) -> PathSequence:
    tgt = scn.target
    assert tgt is not None
    if tgt.route is None:
        if scn.path is None:
            raise ConfigError(f"{scn.source}: target.route: no route and no scenario path for the person")
        return build_path(scn)
    return build_path(scn.model_copy(update={"path": tgt.route}))


def build_person(scn: Scenario) -> tuple[PacedRoute, np.ndarray]:
    """The person's motion and its route polyline (N×2) from the scenario's ``target:``."""
    motion, xy, _ = _person(scn)
    return motion, xy


def _person(scn: Scenario) -> tuple[PacedRoute, np.ndarray, PathSequence]:
    tgt = scn.target
    if tgt is None:
        raise ConfigError(
            f"{scn.source}: target: this scenario has no person to follow (add a target: section)"
        )
    route = _route(scn)
    xy = np.vstack([seg.xy if k == 0 else seg.xy[1:] for k, seg in enumerate(route)])
    if tgt.loop and len(xy) > 2 and math.hypot(*(xy[-1] - xy[0])) < 1e-6:
        xy = xy[:-1]  # a closed route: the loop closes it again
    legs = tuple(
        PaceLeg(
            speed_mps=leg.speed_mps,
            duration_s=leg.duration_s,
            distance_m=leg.distance_m,
            turn_back=leg.turn_back,
            accel_mps2=leg.accel_mps2 if leg.accel_mps2 is not None else tgt.accel_mps2,
        )
        for leg in tgt.legs
    )
    try:
        motion = PacedRoute(
            points=tuple(map(tuple, xy)),
            legs=legs,
            loop=tgt.loop,
            repeat=tgt.repeat,
            start_s=tgt.start_s,
            start_delay_s=tgt.start_delay_s,
        )
    except GeronaError as exc:
        raise ConfigError(f"{scn.source}: target: {exc}") from None
    return motion, xy, route


def _start_behind(motion: PacedRoute, gap: float) -> Pose2D:
    x, y, yaw = motion.pose(0.0)
    yaw = 0.0 if yaw is None else yaw
    back = gap + 1.0
    return Pose2D(x - back * math.cos(yaw), y - back * math.sin(yaw), yaw)


class PersonFollowingAgent:
    """`gerona follow`: detector + tracker + `PersonFollowingSystem` + the person's motion (module doc)."""

    mode = "follow"
    columns: tuple[str, ...] = COLUMNS
    timeout_status = "completed"  # followed for the whole duration
    path: PathSequence | None = None

    def __init__(
        self, scn: Scenario, system: PersonFollowingSystem, detector: PersonDetector, motion: PacedRoute,
        params: FollowingParams, engine: Any, *, route: PathSequence, route_xy: np.ndarray,
        obstacles: tuple[Any, ...], footprint: Any,
    ) -> None:  # fmt: skip
        self.scenario = scn
        self.system = system
        self.detector = detector
        self.motion = motion
        self.params = params
        self._engine = engine
        self.route = route
        self.route_xy = route_xy
        self._scene = (obstacles, footprint)
        tgt = scn.target
        assert tgt is not None
        self._radius = tgt.radius_m
        self._det_every = max(1, round(1.0 / (tgt.detector.rate_hz * engine.control_dt)))
        self._person_index = len(engine.world.movers) - 1  # the person is the world's last mover

    def reset(self, obs: Observation) -> None:
        self.system.reset()
        self._k = 0
        self.reasons: dict[str, int] = {}
        self._last_path: Any = None
        self._t_path = -math.inf

    def step(self, obs: Observation, dt: float) -> AgentStep:
        veh, motion = self._engine.vehicle, self.motion
        t = obs.t
        px, py, _ = motion.pose(t)
        det = None
        detected = 0.0
        if self._k % self._det_every == 0:
            truth = Pose2D(veh.x, veh.y, veh.yaw)
            det, why = self.detector.detect_ex(
                t, truth, (px, py), target_radius_m=self._radius, exclude_mover=self._person_index
            )
            self.reasons[why] = self.reasons.get(why, 0) + 1
            if det is not None:
                lx, ly = truth.to_local(det.x, det.y)
                wx, wy = obs.pose.to_world(lx, ly)  # in the pose source's frame
                det = det._replace(x=wx, y=wy)
                detected = 1.0
        self._k += 1
        out = self.system.step(obs, det, dt)
        est = out.estimate
        gp, new_path = out.global_path, None
        if gp is not None and gp is not self._last_path and t - self._t_path >= 1.0:  # logged once a second
            new_path = gp
            self._last_path, self._t_path = gp, t
        nan = math.nan
        values = (
            px,
            py,
            motion.speed(t),
            est.x if est is not None else nan,
            est.y if est is not None else nan,
            math.hypot(px - veh.x, py - veh.y),
            detected,
            1.0 if est is None else 0.0,
        )
        events = [ev.to_dict() for ev in out.events]
        target = est.pose if est is not None else None
        return AgentStep(out.command, False, None, "", events, values, nan, out.local_path, new_path, target)

    def finish(
        self,
        fig: Figures,
        traj: dict[str, np.ndarray],
        events: list[dict[str, Any]],
        paths: list[PathSequence],
    ) -> RunResult:
        scn = self.scenario
        t, gap, lost, speed = traj["t"], traj["gap"], traj["lost"], traj["speed"]
        dt = self._engine.control_dt
        l_des = self.params.desired_distance_m
        err = gap - l_des
        near = np.flatnonzero(np.abs(err) <= 0.5)
        after = err[near[0] :] if len(near) else err[:0]
        first_seen = np.flatnonzero(lost < 0.5)
        lost_after = lost[first_seen[0] :] if len(first_seen) else lost
        reasons = self.reasons
        n_det = sum(reasons.values())
        n = len(t)
        metrics = FollowMetrics(
            status=str(fig.status),
            reason=fig.reason,
            desired_distance_m=l_des,
            duration_s=fig.duration_s,
            distance_m=fig.distance_m,
            mean_speed_mps=float(np.mean(speed)) if n else 0.0,
            max_speed_mps=float(np.max(speed)) if n else 0.0,
            target_mean_speed_mps=float(np.mean(traj["target_speed"])) if n else 0.0,
            target_distance_m=float(np.sum(traj["target_speed"][:-1]) * dt) if n > 1 else 0.0,
            acquired_at_s=float(t[near[0]]) if len(near) else math.nan,
            mean_abs_gap_error_m=float(np.mean(np.abs(after))) if len(after) else math.nan,
            max_abs_gap_error_m=float(np.max(np.abs(after))) if len(after) else math.nan,
            mean_gap_m=float(np.mean(gap)) if n else math.nan,
            min_gap_m=float(np.min(gap)) if n else math.nan,
            collisions=fig.collisions,
            min_clearance_m=fig.min_clearance_m,
            time_lost_s=float(np.sum(lost_after) * dt),
            detection_rate=reasons.get("seen", 0) / n_det if n_det else 0.0,
            detections=dict(sorted(reasons.items())),
            steps=fig.steps,
            wall_time_s=fig.wall_time_s,
            lost_events=sum(1 for e in events if e.get("type") == Feedback.TARGET_LOST),
            replans=self.system.plans,
            failed_replans=self.system.failed_plans,
            physics_steps=fig.physics_steps,
        )
        summary: dict[str, Any] = {
            "scenario": scn.name,
            "controller": scn.controller.name,
            "local_planner": scn.local_planner.name if scn.local_planner is not None else None,
            **metrics.to_dict(),
        }
        obstacles, footprint = self._scene
        return RunResult(
            scn, metrics, traj, self.route, fig.status, events, obstacles, footprint,
            mode=self.mode, paths=paths, summary=summary, route=self.route_xy,
        )  # fmt: skip


def _following_params(scn: Scenario) -> FollowingParams:
    """The scenario's ``following:`` section (k_o of eq. (5.2) defaults to the local planner's)."""
    fparams = dict(scn.following)
    fparams.setdefault("obstacle_k_o", scn.local_planner.k_o if scn.local_planner is not None else 0.3)
    try:
        return FollowingParams(**fparams)
    except TypeError as exc:
        raise ConfigError(f"{scn.source}: following: {exc}") from None


def _with_follower_settings(
    scn: Scenario, robot: RobotModel, fp: FollowingParams, local_planner: bool | None
) -> Scenario:
    """``scn`` with what the target-tracking controller declares: its gap parameter set to the desired
    distance (unless the scenario gives it) and the local planner kept or dropped (``local_planner``; None:
    as the controller's ``uses_local_planner`` says)."""
    try:
        cls = resolve(scn.controller.name, robot)
    except GeronaError as exc:
        raise ConfigError(f"{scn.source}: controller.name: {exc}") from None
    if not cls.target_tracking:
        raise ConfigError(
            f"{scn.source}: controller: {scn.controller.name!r} is a path follower; person following needs a "
            "target-tracking controller (see `gerona controllers`, column target)"
        )
    if cls.gap_param is not None and cls.gap_param not in scn.controller.params:
        scn = scn.with_overrides(controller_params={cls.gap_param: fp.desired_distance_m})
    use_local = local_planner if local_planner is not None else cls.uses_local_planner
    if not use_local and scn.local_planner is not None:
        scn = scn.model_copy(update={"local_planner": None})
    return scn


def _tracker(scn: Scenario) -> KalmanTracker:
    """The person's tracker: the scenario's ``target.tracker`` over the jogger's acceleration density."""
    tgt = scn.target
    assert tgt is not None
    # a jogger changes pace at ~1.5 m/s²: a livelier acceleration density than the tracker's default, so the
    # estimate does not run ahead of a person who stops (measured: closest approach 1.36 m → 1.63 m, l = 2 m)
    try:
        return KalmanTracker(TrackerParams(**{"accel_psd": JOGGER_ACCEL_PSD, **tgt.tracker}))
    except (TypeError, GeronaError, ValueError) as exc:
        raise ConfigError(f"{scn.source}: target.tracker: {exc}") from None


def follow_pipeline(scn: Scenario, *, local_planner: bool | None = None) -> Pipeline:
    """`gerona follow`'s pipeline of ``scn`` (with a ``target:``). ``local_planner=False`` drops the
    scenario's local planner (reactive methods follow the global path), True keeps it; None: kept for
    the controllers that declare ``uses_local_planner`` (HBZ-TT), dropped for the others."""
    motion, route_xy, route = _person(scn)
    tgt = scn.target
    assert tgt is not None
    if scn.supervisors:
        raise ConfigError(
            f"{scn.source}: supervisors: person following replans its path to the person every cycle, "
            "there is no path task to supervise; remove the section (the collision_avoider and "
            "local_planner are honoured)"
        )
    fp = _following_params(scn)
    robot = build_robot(scn.robot)
    check_terrains(scn, robot)
    scn = _with_follower_settings(scn, robot, fp, local_planner)
    ctrl = build_controller(scn, robot)
    base = build_follower(scn, robot, ctrl)
    others = build_world(scn, route)  # everything but the person: the clearance figure
    world = World(others.obstacles, movers=(*others.movers, person(motion, radius_m=tgt.radius_m)),
                  grid=others.grid_layer)  # fmt: skip
    tracker = _tracker(scn)
    grid = map_of(others)
    system = PersonFollowingSystem(robot, ctrl, tracker=tracker, local_planner=base.local_planner,
                                   avoider=base.avoider, static_map=grid, params=fp)  # fmt: skip
    engine = build_engine(scn, robot, world)
    detector = PersonDetector(tgt.detector, world, seed=scn.seed + 104729)
    start = (
        Pose2D(scn.start.x, scn.start.y, scn.start.yaw)
        if scn.start
        else _start_behind(motion, fp.desired_distance_m)
    )
    obstacles = tuple(others.obstacles)
    agent = PersonFollowingAgent(scn, system, detector, motion, fp, engine, route=route, route_xy=route_xy,
                                 obstacles=obstacles, footprint=robot.footprint)  # fmt: skip
    footprint = robot.footprint

    def clearance() -> float:
        if others.is_empty:
            return math.inf
        v = engine.vehicle
        return others.clearance_at(footprint, v.x, v.y, v.yaw, engine.t)

    meta = run_metadata(scn, mode="follow")
    return Pipeline(scn, robot, engine, agent, start, obstacles, grid, clearance, meta)
