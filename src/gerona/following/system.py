"""The person-following system of thesis §5.2, Fig. 5.2, middleware-free and stepped once per control cycle.

Per cycle (:meth:`PersonFollowingSystem.step`):

1. **Tracking.** The detection (world frame, or None: nothing seen this cycle) updates the constant-velocity
   Kalman tracker (`gerona.tracking.KalmanTracker`), which predicts through short dropouts and declares the
   target lost after its timeout. Transitions are reported as events (``target_found`` / ``target_lost``).
2. **The person is not an obstacle.** Cloud points within ``exclusion_radius_m`` of the tracked person are
   removed before planning and control (the lidar sees the person like any other object). With a
   ``movers`` tracker (`gerona.safety.moving_obstacles`) the other moving obstacles are tracked from scan
   to scan and their predicted positions (1.5 s ahead) are added to the cloud that everything below
   plans, slows and stops for — an extension the thesis names in §5.8.
3. **Global path** (every ``replan_period_s``, 0.1 s): the straight line to the tracked person when it is
   free in a rolling window of the static map and the obstacle cloud, else grid A* on that window
   (`gerona.following.global_path`). The line to a person who turns a corner rotates as they walk: replanned
   only every 0.5 s the heading error jumps and HBZ's scheme (4.33) takes its slow large-error branch —
   measured on ``jogger_park_loop``: mean |gap error| 1.28 m at 0.5 s, 0.49 m at 0.2 s, 0.31 m at 0.1 s.
4. **Local path** (optional, with the local planner's own period): the high-speed local planner (§5.3)
   refines the global path cut ``desired_distance_m`` before the person — where the robot should be. When
   that is shorter than ``local_min_length_m`` (the robot is nearly where it should be) the controller
   follows the global path itself.
5. **Control**: the target-tracking controller (HBZ-TT by default: eqs. 5.3–5.4 inside the scheme of
   eq. 4.33, or OFC, PFM-TT, DWA-TT, EKM-TT …) gets the tracked pose and velocity in the observation;
   then the obstacle factor of eq. (5.2) (``obstacle_k_o``), the occlusion-aware speed limit
   (``occlusion``, `gerona.safety.occlusion`, opt-in: the robot can stop before a pedestrian stepping out
   from behind an edge of the sensed cloud beside the followed path reaches it), brake or pass for the
   tracked pedestrians (``crossing``, `gerona.safety.crossing`: the robot passes a crossing pedestrian
   with a margin in time or stops with its footprint outside the pedestrian's lane; the predicted
   positions of a pedestrian it passes are left out of the collision box's cloud) and the collision
   avoider as the last line. Steps 4–5 are the follower's cycle (`gerona.navigation.Follower`: ``plan_local``,
   ``use_path``, ``drive``; the occlusion limit is its ``speed_limit``), driven without a path task: at the
   end of the controller's path the robot holds (a stop, still through the avoider) instead of ending
   anything.
6. **Lost target** (``lost_behaviour``): by default (``"last_seen"``) the robot drives on to where the
   tracker last had the person (that estimate, held still, is the target: planning, the local planner,
   the obstacle factor and the collision avoider work as before, and the controller stops at its gap
   behind it), so a person who outran the detector's range while the robot waited for a crossing
   pedestrian comes back into view; measured on ``jogger_long_run``: lost 195 s of 850 when the robot
   stops on the spot (a jogger at 2.4 m/s is out of a 12 m range after 5 s, and only the next lap of the
   478 m loop brings them back). ``"stop"``: the robot is commanded to stop (the controller sees
   ``target=None`` and brakes; the command is forced to a stop as well) until the tracker has the person
   again. Following resumes in either case as soon as the tracker has the person.

Nothing here ends a task: person following runs until the caller stops it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gerona.control import Controller
from gerona.core import ControlStatus, Feedback, make_params
from gerona.errors import ConfigError, GeronaError
from gerona.following.give_way import GiveWayParams, give_way_command, give_way_goal
from gerona.following.global_path import RollingGridPlanner, straight_path, towards, truncate_path
from gerona.geometry import inverse_transform_points, transform_points
from gerona.navigation.follower import OBSTACLE_REASON, Follower, scale_command
from gerona.navigation.status import NavEvent
from gerona.observation import Observation
from gerona.path import Path, PathSequence
from gerona.protocols import CollisionAvoider, LocalPlanner
from gerona.robots import Command, RobotModel, stop_command
from gerona.safety.collision_box import command_motion
from gerona.safety.crossing import CrossingLimit, CrossingParams, CrossingRule, Pedestrian
from gerona.safety.moving_obstacles import MovingObstacleTracker
from gerona.safety.occlusion import OcclusionLimit, OcclusionParams, OcclusionSpeedLimit
from gerona.tracking import Detection, KalmanTracker, TargetEstimate, TrackerParams

__all__ = ["FollowingParams", "FollowingStep", "PersonFollowingSystem"]

#: what the system does while the tracker has lost the person (`FollowingParams.lost_behaviour`)
LOST_BEHAVIOURS = ("last_seen", "stop")
#: the length of the followed path ahead (m) the occlusion limit looks along (beyond the stopping distance
#: of every robot preset at its top speed)
OCCLUSION_HORIZON_M = 15.0
#: why the robot is moving aside (`FollowingStep.reason`)
GIVE_WAY_REASON = "giving way to a person walking at the robot"


@dataclass(frozen=True)
class FollowingParams:
    """Parameters of :class:`PersonFollowingSystem` (module doc).

    - ``desired_distance_m`` (l, m): the gap to keep; it cuts the local planner's path (the controller
      has its own copy: the runner sets both).
    - ``replan_period_s`` (s): global replanning period (0.1; module doc).
    - ``planner``: "grid" (A* on the rolling window; the straight line when that is free) or "straight"
      (always the line robot → person).
    - ``resolution_m``, ``window_margin_m`` (m): the rolling window (0.2, 6.0).
    - ``inflate_m`` (m): obstacle growth for the global path; None = the footprint's half width + 0.15.
    - ``exclusion_radius_m`` (m): cloud points this close to the tracked person are the person (0.7).
    - ``local_min_length_m`` (m): below this length of the cut path, no local planning (3.0).
    - ``obstacle_k_o`` (m): k_o of eq. (5.2) (0 = off).
    - ``predict_movers``: track the moving obstacles and add their predicted positions (module doc, 2.).
    - ``stitch_max_m`` (m): a local path is continued by the global path beyond its end (so the controller
      always has a path to the person); one that ends farther than this off the global path is ignored.
    - ``max_plan_distance_m`` (m): a person farther away gets a global path of this length towards them
      (50; a spurious far detection would otherwise cost a huge window or a line of 10⁷ samples).
    - ``lost_behaviour``: "last_seen" (drive on to the last estimate) or "stop" (module doc, 6.).
    - ``occlusion``: the occlusion-aware speed limit (module doc, 5.; `gerona.safety.occlusion`), a
      mapping of `OcclusionParams` fields (section ``following.occlusion``).
    - ``crossing``: brake or pass for tracked pedestrians (module doc, 5.; `gerona.safety.crossing`), a
      mapping of `CrossingParams` fields (section ``following.crossing``; needs ``predict_movers``).
    - ``give_way``: step out of the way of the person or a tracked pedestrian walking at the robot (module
      doc, 5.; `gerona.following.give_way`), a mapping of `GiveWayParams` fields.
    """

    desired_distance_m: float = 2.0
    replan_period_s: float = 0.1
    planner: str = "grid"
    resolution_m: float = 0.2
    window_margin_m: float = 6.0
    inflate_m: float | None = None
    exclusion_radius_m: float = 0.7
    local_min_length_m: float = 3.0
    obstacle_k_o: float = 0.3
    stitch_max_m: float = 1.0
    predict_movers: bool = True
    max_plan_distance_m: float = 50.0
    lost_behaviour: str = "last_seen"
    occlusion: OcclusionParams = field(default_factory=OcclusionParams)
    crossing: CrossingParams = field(default_factory=CrossingParams)
    give_way: GiveWayParams = field(default_factory=GiveWayParams)

    def __post_init__(self) -> None:
        for name, cls in (("crossing", CrossingParams), ("give_way", GiveWayParams)):
            value = getattr(self, name)
            if isinstance(value, Mapping):  # from a scenario's following: {crossing: {...}}
                object.__setattr__(self, name, make_params(cls, value, field=f"following.{name}"))
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"following.{name} must be a mapping of parameters, got {value!r}")
        if isinstance(self.occlusion, Mapping):  # from a scenario's following: {occlusion: {...}}
            object.__setattr__(
                self, "occlusion", make_params(OcclusionParams, self.occlusion, field="following.occlusion")
            )
        if not isinstance(self.occlusion, OcclusionParams):
            raise ConfigError(f"following.occlusion must be a mapping of parameters, got {self.occlusion!r}")
        if self.lost_behaviour not in LOST_BEHAVIOURS:
            raise ConfigError(
                f"following.lost_behaviour must be one of {list(LOST_BEHAVIOURS)}, "
                f"got {self.lost_behaviour!r}"
            )
        if not isinstance(self.predict_movers, bool):
            raise ConfigError(f"following.predict_movers must be true or false, got {self.predict_movers!r}")
        if self.planner not in ("grid", "straight"):
            raise ConfigError(f"following.planner must be 'grid' or 'straight', got {self.planner!r}")
        for name in ("desired_distance_m", "replan_period_s", "resolution_m", "max_plan_distance_m"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"following.{name} must be a positive number, got {v!r}")
        for name in (
            "window_margin_m",
            "exclusion_radius_m",
            "local_min_length_m",
            "obstacle_k_o",
            "stitch_max_m",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"following.{name} must be a non-negative number, got {v!r}")
        if self.inflate_m is not None and not (math.isfinite(self.inflate_m) and self.inflate_m >= 0):
            raise ConfigError(f"following.inflate_m must be a non-negative number, got {self.inflate_m!r}")


@dataclass
class FollowingStep:
    """One cycle's output: the command, the target estimate (None while lost), why the robot is stopped
    (empty when it is not), the events, and the paths in use."""

    command: Command
    estimate: TargetEstimate | None
    reason: str = ""
    events: list[NavEvent] = field(default_factory=list)
    global_path: PathSequence | None = None
    local_path: PathSequence | None = None


class PersonFollowingSystem:
    """Follow a tracked person with ``controller`` (a target-tracking controller); module doc."""

    def __init__(
        self,
        robot: RobotModel,
        controller: Controller,
        *,
        tracker: KalmanTracker | None = None,
        local_planner: LocalPlanner | None = None,
        avoider: CollisionAvoider | None = None,
        static_map: Any | None = None,
        params: FollowingParams | None = None,
        movers: MovingObstacleTracker | None = None,
    ) -> None:
        if not controller.target_tracking:
            raise ConfigError(
                f"person following needs a target-tracking controller, {controller.name!r} is a path follower"
            )
        self.params = p = params if params is not None else FollowingParams()
        self.robot = robot
        self.tracker = tracker if tracker is not None else KalmanTracker(TrackerParams())
        #: the follower's cycle (local plan → path → controller → eq. (5.2) → avoider), driven without a
        #: path task: the end of the controller's path means "hold" here, not the task's end
        self.follower = Follower(
            robot, controller, local_planner=local_planner, avoider=avoider, obstacle_k_o=p.obstacle_k_o
        )
        self.controller = controller
        self.local_planner = local_planner
        self.avoider = avoider
        if local_planner is not None:
            self.follower.tell_planner_speed()  # sized for the following speed (original-framework §8.4)
        #: moving-obstacle prediction (`gerona.safety.moving_obstacles`), None = every point is static
        self.movers = (
            movers if movers is not None else (MovingObstacleTracker() if p.predict_movers else None)
        )
        inflate = p.inflate_m if p.inflate_m is not None else 0.5 * robot.footprint.width + 0.15
        self.global_planner = RollingGridPlanner(
            inflate_m=inflate,
            resolution_m=p.resolution_m,
            margin_m=p.window_margin_m,
            static_map=static_map,
            max_distance_m=p.max_plan_distance_m,
        )
        self._stop = stop_command(robot.kinematics)
        #: the occlusion-aware speed limit (module doc, 5.), None when off
        self.occlusion = (
            OcclusionSpeedLimit(p.occlusion, robot, avoider=avoider) if p.occlusion.enabled else None
        )
        #: brake or pass for the tracked pedestrians (module doc, 5.), None when off or without movers
        self.crossing = (
            CrossingRule(p.crossing, robot, avoider=avoider, min_hits=self.movers.params.min_hits)
            if p.crossing.enabled and self.movers is not None
            else None
        )
        self.reset()

    def reset(self) -> None:
        self.tracker.reset()
        self.controller.reset()
        self.follower.reset()
        self.global_path: PathSequence | None = None
        self.local_path: PathSequence | None = None
        self._followed: PathSequence | None = None
        self._stitched: PathSequence | None = None
        self._local_active = False
        self._t_plan = -math.inf
        self._last_scan: object = None
        self._predicted = np.zeros((0, 2))  # world frame, from the last scan
        self._predicted_by_track: dict[int, np.ndarray] = {}  # the same, per mover
        self._cruise_mps = 0.0  # the speed the controller asked for last cycle (before the crossing rule)
        if self.movers is not None:
            self.movers.reset()
        self._had_target = False
        self._last_estimate: TargetEstimate | None = None
        self.plans = 0
        self.failed_plans = 0
        self.occlusion_limited_steps = 0  # cycles the occlusion limit slowed the command
        self.last_occlusion: OcclusionLimit | None = None
        self.crossing_limited_steps = 0  # cycles the crossing rule slowed the command
        self.give_way_steps = 0  # cycles the robot stepped out of someone's way
        self.last_crossing: CrossingLimit | None = None

    # ------------------------------------------------------------------ helpers
    def _without_person(self, cloud: np.ndarray, obs: Observation, est: TargetEstimate) -> np.ndarray:
        if not len(cloud):
            return cloud
        lx, ly = obs.pose.to_local(est.x, est.y)
        r = self.params.exclusion_radius_m
        keep = (cloud[:, 0] - lx) ** 2 + (cloud[:, 1] - ly) ** 2 > r * r
        return cloud if keep.all() else cloud[keep]

    def _with_predicted_movers(self, obs: Observation, cloud: np.ndarray) -> np.ndarray:
        """The cloud plus the predicted positions of the moving obstacles in it (robot frame)."""
        raw = obs.obstacles
        if raw is not self._last_scan:  # a new scan: track and predict (a scan is repeated until the next)
            self._last_scan = raw
            world = transform_points(cloud, obs.pose) if len(cloud) else cloud
            movers = self.movers
            assert movers is not None, "called only with a mover tracker"
            movers.update(obs.t, world)
            self._predicted_by_track = by_track = movers.predicted_by_track(obs.t)
            self._predicted = np.vstack(list(by_track.values())) if by_track else np.zeros((0, 2))
        pred = self._predicted
        if not len(pred):
            return cloud
        return np.vstack((cloud, inverse_transform_points(pred, obs.pose)))

    def _follow(self, path: PathSequence) -> None:
        if path is not self._followed:
            self.follower.use_path(path)
            self._followed = path

    def _replan(
        self, obs: Observation, est: TargetEstimate, cloud: np.ndarray, events: list[NavEvent]
    ) -> None:
        p = self.params
        goal = (est.x, est.y)
        if math.hypot(est.x - obs.pose.x, est.y - obs.pose.y) < 0.3:
            return  # the person is on top of the robot: keep the last path
        if p.planner == "straight":
            goal = towards(obs.pose, goal, p.max_plan_distance_m)
            self.global_path = straight_path(obs.pose, goal, frame=obs.pose.frame)
        else:
            world = transform_points(cloud, obs.pose) if len(cloud) else cloud
            plan = self.global_planner.plan(obs.pose, goal, world)
            self.global_path = plan.path
            if not plan.ok:
                self.failed_plans += 1
                events.append(NavEvent(obs.t, Feedback.REPLAN_FAILED, plan.reason))
        self.plans += 1
        self._t_plan = obs.t
        if self.local_planner is not None:
            seg = self.global_path[0]
            cut = truncate_path(seg, seg.length - p.desired_distance_m)
            if cut is not None and cut.length >= p.local_min_length_m:
                self.local_planner.set_global_path(PathSequence([cut]))
                self._local_active = True
            else:
                self._local_active = False
                self.local_path = None

    def _stitch(self, local: PathSequence) -> PathSequence | None:
        """The local path continued by the global path beyond the point the local path ends at (so the
        controller always has a path that reaches the person), or None when the local path ends more than
        ``stitch_max_m`` off the global path (it does not lead to the person: the global path is followed)."""
        gp = self.global_path
        if gp is None:
            return None
        seg = gp[0]
        end = local[-1].xy[-1]
        proj = seg.project(float(end[0]), float(end[1]))
        if proj.distance > self.params.stitch_max_m:
            return None
        rest = seg.xy[seg.s > proj.s + 0.3]
        xy = np.vstack([*(p.xy for p in local), rest]) if len(rest) else np.vstack([p.xy for p in local])
        try:
            return PathSequence([Path(xy, frame=seg.frame)])
        except GeronaError:
            return None

    def _give_way(self, obs: Observation, est: TargetEstimate) -> tuple[float, float] | None:
        """The step aside (robot frame) out of the way of the person or of a tracked pedestrian walking at
        the robot (`gerona.following.give_way`), None when nobody is."""
        p = self.params.give_way
        if not p.enabled:
            return None
        cos_y, sin_y = math.cos(obs.pose.yaw), math.sin(obs.pose.yaw)
        vel = (cos_y * est.vx + sin_y * est.vy, -sin_y * est.vx + cos_y * est.vy)
        walkers = [(obs.pose.to_local(est.x, est.y), vel)]
        if self.movers is not None:
            for ped in self._pedestrians(obs, self.movers.movers()):
                c = ped.points.mean(axis=0)
                walkers.append(((float(c[0]), float(c[1])), ped.velocity))
        best = None
        for xy, vel in walkers:
            goal = give_way_goal(self.robot, xy, vel, p)
            if goal is not None and (best is None or math.hypot(*goal) > math.hypot(*best)):
                best = goal
        return best

    def _path_ahead(self, obs: Observation) -> np.ndarray | None:
        """The followed path ahead (robot frame, from the robot), ``OCCLUSION_HORIZON_M`` long."""
        followed = self._followed
        if followed is None:
            return None
        seg = followed[0]
        s_r = seg.project(obs.pose.x, obs.pose.y).s
        ahead = seg.xy[(seg.s > s_r) & (seg.s < s_r + OCCLUSION_HORIZON_M)]
        return inverse_transform_points(np.vstack(((obs.pose.x, obs.pose.y), ahead)), obs.pose)

    def _pedestrians(self, obs: Observation, tracks: list[Any]) -> list[Pedestrian]:
        """The tracks now, robot frame: points moved on to ``obs.t`` along their velocity, the velocity."""
        cos_y, sin_y = math.cos(obs.pose.yaw), math.sin(obs.pose.yaw)
        out = []
        for tr in tracks:
            pts = tr.points + np.array([tr.vx, tr.vy]) * (obs.t - tr.t)
            vel = (cos_y * tr.vx + sin_y * tr.vy, -sin_y * tr.vx + cos_y * tr.vy)
            out.append(Pedestrian(inverse_transform_points(pts, obs.pose), vel, tr.track_id, tr.hits))
        return out

    def _cross(self, obs: Observation, ahead: np.ndarray | None, sensed: np.ndarray) -> np.ndarray | None:
        """The crossing rule's decision this cycle (kept in ``last_crossing``) and the cloud the collision
        box then checks: the sensed cloud with the predicted positions of the movers not passed (None: no
        rule, the cloud is unchanged)."""
        rule, movers = self.crossing, self.movers
        if rule is None or movers is None:
            return None
        lim = rule.limit(
            ahead,
            obs.twist.speed,
            self._cruise_mps,
            self._pedestrians(obs, movers.movers()),
            self._pedestrians(obs, movers.tentative()),
        )
        self.last_crossing = lim
        kept = [pts for tid, pts in self._predicted_by_track.items() if tid not in lim.passed]
        if not kept:
            return sensed
        return np.vstack((sensed, inverse_transform_points(np.vstack(kept), obs.pose)))

    def _limit(self, cmd: Command, obs: Observation, sensed: np.ndarray, ahead: np.ndarray | None) -> Command:
        """``cmd`` slowed to the occlusion-aware limit (`gerona.safety.occlusion`, on the ``sensed`` cloud)
        and the crossing rule's (`gerona.safety.crossing`) on the followed path ``ahead``."""
        speed, _ = command_motion(cmd, self.robot)
        self._cruise_mps = max(speed, 0.0)
        if speed <= 0.0:
            return cmd
        v = math.inf
        if self.occlusion is not None:
            self.last_occlusion = lim = self.occlusion.limit(speed, sensed, ahead)
            if lim.speed_mps < speed:
                self.occlusion_limited_steps += 1
                v = lim.speed_mps
        cross = self.last_crossing
        if self.crossing is not None and cross is not None and cross.speed_mps < speed:
            self.crossing_limited_steps += 1
            v = min(v, cross.speed_mps)
        return cmd if v >= speed else scale_command(cmd, v / speed)

    # ------------------------------------------------------------------ the cycle
    def step(self, obs: Observation, detection: Detection | None, dt: float) -> FollowingStep:
        """One control cycle (module doc). ``obs.target`` is ignored: the tracker's estimate replaces it."""
        events: list[NavEvent] = []
        est = self.tracker.update(obs.t, detection)
        last = self._last_estimate
        searching = est is None and last is not None and self.params.lost_behaviour == "last_seen"
        if est is None:
            if self._had_target:
                what = "driving to where it was last seen" if searching else "stopping"
                events.append(NavEvent(obs.t, Feedback.TARGET_LOST, f"target lost: {what}"))
                self._had_target = False
            if not searching:
                if self._followed is not None:
                    self.controller.step(obs._replace(target=None, target_velocity=None), dt)
                return FollowingStep(
                    self._stop, None, "target lost", events, self.global_path, self.local_path
                )
            assert last is not None
            est = last._replace(vx=0.0, vy=0.0)  # where the person was last seen, held still
        elif not self._had_target:
            events.append(NavEvent(obs.t, Feedback.TARGET_FOUND, f"target at ({est.x:.2f}, {est.y:.2f}) m"))
            self._had_target = True
            self._t_plan = -math.inf  # replan at once
        if not searching:
            self._last_estimate = est
        step = self._track(obs, est, dt, events, searching)
        if searching:
            step.estimate = None
            step.reason = step.reason or "target lost: driving to where it was last seen"
        return step

    def _track(
        self, obs: Observation, est: TargetEstimate, dt: float, events: list[NavEvent], searching: bool
    ) -> FollowingStep:
        """The cycle towards ``est`` (steps 2–5 of the module doc); ``searching``: ``est`` is where the
        person was last seen (no cloud points are the person there)."""
        cloud = np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)
        if not searching:
            cloud = self._without_person(cloud, obs, est)
        sensed = cloud  # what the lidar sees (the occlusion limit's input), before the predicted movers
        if self.movers is not None:
            cloud = self._with_predicted_movers(obs, cloud)
        obs = obs._replace(obstacles=cloud, target=est.pose, target_velocity=est.velocity)
        if obs.t - self._t_plan >= self.params.replan_period_s or self.global_path is None:
            self._local_active = False
            self._replan(obs, est, cloud, events)
        if self.global_path is None:
            return FollowingStep(self._stop, est, "no path to the target yet", events)
        if self.local_planner is not None and self._local_active:
            local = self.follower.plan_local(obs, events)
            if local.path is not None and local.path is not self.local_path:
                self.local_path = local.path
                self._stitched = self._stitch(local.path)
            if local.path is not None:
                self._follow(self._stitched if self._stitched is not None else self.global_path)
            else:  # at the end of the cut path, or no local path: the global path
                self._follow(self.global_path)
                if not local.goal_reached:
                    return FollowingStep(
                        self._stop, est, local.reason, events, self.global_path, self.local_path
                    )
        else:
            self._follow(self.global_path)
        return self._drive(obs, est, dt, events, sensed)

    def _drive(
        self,
        obs: Observation,
        est: TargetEstimate,
        dt: float,
        events: list[NavEvent],
        sensed: np.ndarray,
    ) -> FollowingStep:
        """The follower's drive on the path in use (step 5 of the module doc). At the end of that path the
        robot holds (a stop, still through the avoider): the person moves on and the next plan leads to
        them again. The speed limits on the command are the follower's (eq. (5.2)) and person following's
        occlusion limit and crossing rule (``speed_limit``; the occlusion limit on the ``sensed`` cloud: what
        the lidar sees, before the predicted movers)."""
        fol = self.follower
        aside = self._give_way(obs, est)
        if aside is not None:
            self.give_way_steps += 1
            cmd = give_way_command(self.robot, aside, self.params.give_way)
            out = fol.guard(cmd if cmd is not None else self._stop, obs, events, reason=GIVE_WAY_REASON)
            reason = OBSTACLE_REASON if out.blocked else GIVE_WAY_REASON
            return FollowingStep(out.command, est, reason, events, self.global_path, self.local_path)
        limit = None
        if self.occlusion is not None or self.crossing is not None:
            ahead = self._path_ahead(obs)
            box_cloud = self._cross(obs, ahead, sensed)
            if box_cloud is not None:
                obs = obs._replace(obstacles=box_cloud)

            def limit(cmd: Command, o: Observation) -> Command:
                return self._limit(cmd, o, sensed, ahead)
        out = fol.drive(obs, dt, events, speed_limit=limit)
        if out.status is ControlStatus.END_OF_PATH:  # hold
            out = fol.guard(self._stop, obs, events, status=out.status, reason=out.reason)
        elif out.status is ControlStatus.ERROR:
            return FollowingStep(self._stop, est, out.reason, events, self.global_path, self.local_path)
        reason = OBSTACLE_REASON if out.blocked else out.reason
        return FollowingStep(out.command, est, reason, events, self.global_path, self.local_path)
