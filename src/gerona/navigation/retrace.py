"""Out of a tight spot the way the robot came in: the recorded trail of driven poses, and the `Retrace`
recovery behaviour that drives it back.

A robot can drive into a place it cannot plan from or turn in: between two posts with its body turned a
little off the channel (the Summit XL on tb3_sandbox: 0.73 × 0.61 m between pillars 0.75 m apart, its
body 0.29 rad off the channel), the collision box stops it there, the planner's start is invalid at its
margins, there is no room to turn on the spot and none straight behind. Yet the poses it occupied in the
last seconds are a known free way back. `Trail` records them (world frame, one every `TRAIL_STEP_M` of the
pivot's travel or `TRAIL_STEP_RAD` of turning, the last ``recovery.retrace_distance_m`` of travel kept;
a jump of the pose of more than `TRAIL_JUMP_M` in one cycle, or a pose in another frame, starts it
afresh; it is kept from one task to the next: it is where the robot drove), and `Retrace` drives them
back in reverse order until the footprint has room again, then the Navigator plans from there.

Where it stops: at the first recorded pose (going back) where the footprint keeps
``recovery.retrace_clearance_m`` (the planner's smaller footprint margin, 5 cm) from the map's occupied
cells (their squares) and from the sensed and remembered points the map does not explain: the planner's
start is valid there. With no such pose it drives the whole trail back. A recorded pose that a sensed or
remembered point (not the map's) now lies inside ends the way before it. Going back farther, until the
rings the Navigator marks round what stopped the robot (`gerona.navigation.progress.blocker_points`) lie
beyond the footprint's radius plus `BLOCKER_CLEAR_M` and so enter the next plan, was measured worse: on
tb3_sandbox the Summit XL then retraced 0.9–2 m and the rings round two pillars closed every channel beside
them (no path at all, 3 of 3 queries), while from the nearer pose the kinematic planner found manoeuvres.
A plan from the freed pose that takes the way that was blocked is followed once, as after a replan (the
Navigator's same-way rule), then the next recovery runs.

How it drives: a creeping tracker at ``recovery.retrace_speed_mps`` (slowing over the last 10 cm): the
path of the pivot (`rotation_pivot_x`: a skid-steered robot's ICR, whose point does not slip sideways; the
reference point of the others) in the direction of each recorded step reversed (a step driven forwards is
retraced in reverse, a car's cusps included), on the recorded turn of each step with feedback on the
lateral and heading errors (`Retrace._curvature`: pure pursuit cut the recorded turns and swung the
Summit XL's body into the collision box's swing check 1.5 cm from a post); an omni robot moves towards the
point `LOOKAHEAD_M` back on the trail and turns to its heading; a recorded turn on the spot is turned back
on the spot. Every command passes the follower's collision avoider (the collision box), its stops held
until the body stands still (`gerona.navigation.held_stop`): a sensed obstacle that appeared since stops
it, and a stop held for `HOLD_S` ends the behaviour. The points under
the footprint where it stands are left out of the box's cloud (a contact, or the lidar's noise beside a
post a centimetre away: they stopped the Summit XL's retrace on tb3_sandbox after 5–9 cm; no stop avoids
them, and the way back leads away from them).
"""

from __future__ import annotations

import math

import numpy as np

from gerona.convex import convex_hull, points_in_convex_polygon
from gerona.core import ControlStatus
from gerona.geometry import Pose2D, inverse_transform_points, wrap_angle
from gerona.navigation.held_stop import HeldStop
from gerona.navigation.motion import (
    arc_command,
    can_turn_in_place,
    map_cells_near,
    rotation_pivot_x,
    spin_command,
    unexplained_points,
    yaw_rate_towards,
)
from gerona.navigation.recovery import Behaviour, BehaviourStep, Outcome, RecoveryContext
from gerona.observation import Observation
from gerona.robots import Command, OmniCommand
from gerona.robots.kinematics import Kinematics
from gerona.robots.saturation import limit_command
from gerona.safety.collision import CloudChecker

#: The trail records a pose every this much travel of the pivot (m) or turning (rad).
TRAIL_STEP_M = 0.02
TRAIL_STEP_RAD = 0.05
#: A pose this far (m) from the last record in one step is a jump (a localisation correction): the trail
#: starts afresh.
TRAIL_JUMP_M = 0.5
#: At most this many records (turns on the spot add records without travel).
TRAIL_MAX_RECORDS = 2000
#: Less driven way than this (m) is nothing to retrace; a retrace goes at least this far back.
MIN_RETRACE_M = 0.05
#: An omni robot's lookahead (m) on the trail.
LOOKAHEAD_M = 0.1
#: The tracker's gains on the lateral error (1/m²) and the heading error (1/m): 0.2 m to converge,
#: damping 0.9.
K_LATERAL, K_THETA = 25.0, 9.0
#: The end of the way is reached within this distance (m); a turn on the spot within this angle (rad).
ARRIVE_M = 0.02
ARRIVE_RAD = 0.05
#: The collision box holding the robot this long (s) ends the retrace.
HOLD_S = 1.0
#: Recorded steps of the pivot shorter than this (m) are turns on the spot.
SPIN_STEP_M = 0.005
#: The projection onto the trail looks this many records ahead.
PROJECTION_WINDOW = 12


class Trail:
    """The recently driven poses (world frame; module docstring): ``add`` each cycle's pose, ``back`` the
    records newest first, ``drop_newest`` the part driven back."""

    def __init__(self, pivot_x_m: float, length_m: float) -> None:
        self.pivot_x_m, self.length_m = pivot_x_m, length_m
        self._poses: list[tuple[float, float, float]] = []
        self._steps: list[float] = []  # pivot travel from each record to the next
        self._driven = 0.0
        self._frame = ""

    def clear(self) -> None:
        self._poses, self._steps, self._driven = [], [], 0.0

    def _pivot(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        return x + self.pivot_x_m * math.cos(yaw), y + self.pivot_x_m * math.sin(yaw)

    @property
    def driven_m(self) -> float:
        """The pivot's travel along the recorded poses (m)."""
        return self._driven

    def __len__(self) -> int:
        return len(self._poses)

    def add(self, pose: Pose2D) -> None:
        rec = (pose.x, pose.y, pose.yaw)
        if pose.frame != self._frame:  # poses of another frame: a new trail
            self.clear()
            self._frame = pose.frame
        if not self._poses:
            self._poses.append(rec)
            return
        last = self._poses[-1]
        (ax, ay), (bx, by) = self._pivot(*last), self._pivot(*rec)
        d = math.hypot(bx - ax, by - ay)
        if d > TRAIL_JUMP_M:
            self.clear()
            self._poses.append(rec)
            return
        if d < TRAIL_STEP_M and abs(wrap_angle(pose.yaw - last[2])) < TRAIL_STEP_RAD:
            return
        self._poses.append(rec)
        self._steps.append(d)
        self._driven += d
        while self._steps and (self._driven - self._steps[0] >= self.length_m
                               or len(self._poses) > TRAIL_MAX_RECORDS):  # fmt: skip
            self._driven -= self._steps.pop(0)
            self._poses.pop(0)

    def back(self) -> np.ndarray:
        """The records (N×3: x, y, yaw), newest first."""
        return np.asarray(self._poses[::-1], dtype=float).reshape(-1, 3)

    def drop_newest(self, n: int) -> None:
        """Forget the ``n`` newest records (the way driven back)."""
        for _ in range(min(n, len(self._poses))):
            self._poses.pop()
            if self._steps:
                self._driven -= self._steps.pop()
        self._driven = max(self._driven, 0.0)


class Retrace(Behaviour):
    """Drive the recorded trail back until the footprint has room (module docstring)."""

    name = "retrace"

    def __init__(self, ctx: RecoveryContext) -> None:
        super().__init__(ctx)
        r = ctx.options.recovery
        self.speed_mps, self.clearance_m = r.retrace_speed_mps, r.retrace_clearance_m
        self.px = rotation_pivot_x(self.robot)
        self._hull = convex_hull(np.asarray(self.robot.footprint.vertices, dtype=float))
        self._way = np.zeros((0, 3))  # the poses to drive back to, in order (world frame)
        self._piv = np.zeros((0, 2))  # their pivots
        self._cum = np.zeros(0)  # the pivot's travel along the way up to each pose
        self._yaw = np.zeros(0)  # their headings, unwrapped
        self._k = 0  # the step (way[k] → way[k+1]) the robot is on
        self._held: float | None = None
        #: the avoider with its stops held until the body stands still (as the follower's cycle)
        self._latch = HeldStop(ctx.avoider) if ctx.avoider is not None else None
        self._s = 0.0  # the pivot's travel along the way so far
        self._why = ""
        self._timeout_s = 0.0
        self._records = 0  # trail records the way covers

    # -- where to go -------------------------------------------------------------------------------------
    def _checkers(self, obs: Observation, reach: float) -> tuple[list[CloudChecker], CloudChecker]:
        """The room checks (the map's cells as squares, the unexplained sensed and remembered points) and the
        check of new obstacles (those points alone), robot frame."""
        c = self.ctx
        pts = [np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)]
        if c.memory_xy is not None and len(c.memory_xy):
            pts.append(inverse_transform_points(np.asarray(c.memory_xy, dtype=float), obs.pose))
        cloud = np.concatenate(pts)
        cloud = cloud[np.hypot(cloud[:, 0], cloud[:, 1]) <= reach] if len(cloud) else cloud
        if c.grid is not None and len(cloud):
            cloud = unexplained_points(cloud, obs.pose, c.grid)
        points = CloudChecker(cloud)
        room = [points]
        if c.grid is not None:
            cells, _ = map_cells_near(c.grid, obs.pose, reach, outline=True)
            room.append(CloudChecker(cells))
        return room, points

    def _plan_way(self, obs: Observation, trail_back: np.ndarray) -> tuple[int, str]:
        """How many poses of ``trail_back`` (newest first, the current pose prepended) to drive back to, and
        what ends the way there."""
        reach = float(self.ctx.trail.driven_m if self.ctx.trail is not None else 0.0)
        reach += self.robot.footprint.radius + self.clearance_m + 0.2
        room, points = self._checkers(obs, reach)
        local = inverse_transform_points(trail_back[:, :2], obs.pose)
        yaws = trail_back[:, 2] - obs.pose.yaw
        fp = self.robot.footprint
        for i in range(len(local)):
            x, y, a = float(local[i, 0]), float(local[i, 1]), float(yaws[i])
            if i > 0 and points.collides(fp, x, y, a, margin_m=0.0):
                return i - 1, "an obstacle on the way back"
            if any(ch.collides(fp, x, y, a, margin_m=self.clearance_m) for ch in room):
                continue
            if i > 0 and float(np.hypot(*local[i])) < MIN_RETRACE_M:  # room already: at least this far back
                continue
            return i, f"room: {self.clearance_m:g} m clear"
        return len(local) - 1, "the whole way recorded"

    def _start(self, obs: Observation, t: float) -> BehaviourStep | None:
        trail = self.ctx.trail
        if trail is None or trail.driven_m < MIN_RETRACE_M:
            driven = trail.driven_m if trail is not None else 0.0
            return self._end(Outcome.FAILED, f"no driven way to retrace ({driven:.2f} m recorded)")
        back = np.vstack(([[obs.pose.x, obs.pose.y, obs.pose.yaw]], trail.back()))
        n, why = self._plan_way(obs, back)
        if n == 0:
            what = "room where it stands" if why.startswith("room") else why
            return self._end(Outcome.FAILED, f"nothing to retrace: {what}")
        self._way = back[: n + 1]
        self._records = n
        yaw = self._way[:, 2]
        self._piv = self._way[:, :2] + self.px * np.column_stack((np.cos(yaw), np.sin(yaw)))
        steps = np.hypot(*np.diff(self._piv, axis=0).T)
        self._cum = np.concatenate(([0.0], np.cumsum(steps)))
        self._yaw = np.unwrap(yaw)
        if self._cum[-1] < MIN_RETRACE_M and not self._turns():
            return self._end(Outcome.FAILED, f"nothing to retrace: {why} after {self._cum[-1]:.2f} m")
        self._why = why
        spins = float(np.sum(np.abs(np.diff(self._yaw))))
        self._timeout_s = 2.0 * self._cum[-1] / self.speed_mps + 2.0 * spins + 5.0
        return None

    def _turns(self) -> bool:
        return bool(np.any(np.abs(np.diff(self._yaw)) >= ARRIVE_RAD))

    # -- driving -----------------------------------------------------------------------------------------
    def _end(self, status: Outcome, reason: str) -> BehaviourStep:
        if self.ctx.trail is not None and self._records:  # the way driven back is no longer behind
            self.ctx.trail.drop_newest(min(self._records, self._k + 1))
        return super()._end(status, reason)

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        moved = self._project(obs)
        if elapsed_s > self._timeout_s:
            ok = Outcome.SUCCEEDED if moved >= MIN_RETRACE_M else Outcome.FAILED
            return self._end(ok, f"retraced {moved:.2f} of {self._cum[-1]:.2f} m in {self._timeout_s:.0f} s")
        cmd = self._track(obs)
        if cmd is None:
            turned = abs(wrap_angle(obs.pose.yaw - float(self._way[0, 2])))
            ok = Outcome.SUCCEEDED if moved >= MIN_RETRACE_M or turned >= ARRIVE_RAD else Outcome.FAILED
            return self._end(ok, f"retraced {moved:.2f} m of the way it came ({self._why})")
        if self._latch is None:
            return BehaviourStep(cmd)
        guarded, status = self._latch.filter(cmd, self._beside(obs), self.robot)
        if status is not ControlStatus.OBSTACLE:
            self._held = None
            return BehaviourStep(guarded)
        self._held = t if self._held is None else self._held
        if t - self._held >= HOLD_S:
            ok = Outcome.SUCCEEDED if moved >= MIN_RETRACE_M else Outcome.FAILED
            return self._end(ok, f"retraced {moved:.2f} m: the collision box stopped it")
        return BehaviourStep(guarded)

    def _beside(self, obs: Observation) -> Observation:
        """``obs`` without the points under the footprint where it stands: a contact or the lidar's noise
        beside a post a centimetre or two away, which no stop avoids (the collision box leaves them out of
        its swing check for the same reason) and which driving the way back moves away from."""
        pts = np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)
        if not len(pts):
            return obs
        under = points_in_convex_polygon(pts, self._hull)
        return obs._replace(obstacles=pts[~under]) if bool(np.any(under)) else obs

    def _pivot_of(self, obs: Observation) -> np.ndarray:
        p = obs.pose
        return np.array([p.x + self.px * math.cos(p.yaw), p.y + self.px * math.sin(p.yaw)])

    def _project(self, obs: Observation) -> float:
        """Move the step index to the nearest step ahead (within `PROJECTION_WINDOW`); the travel so far."""
        q, piv = self._pivot_of(obs), self._piv
        best, best_d, best_s = self._k, math.inf, 0.0
        for j in range(self._k, min(self._k + PROJECTION_WINDOW, len(piv) - 1)):
            a, b = piv[j], piv[j + 1]
            ab = b - a
            n2 = float(ab @ ab)
            u = 0.0 if n2 < 1e-12 else min(1.0, max(0.0, float((q - a) @ ab) / n2))
            d = float(np.hypot(*(a + u * ab - q)))
            if d < best_d - 1e-9:
                best, best_d, best_s = j, d, u * math.sqrt(n2)
        self._k = best
        self._s = float(self._cum[best]) + best_s
        return self._s

    def _direction(self, j: int) -> float:
        """+1 / −1: the way's step j driven forwards / in reverse (0: a turn on the spot)."""
        a, b, yaw = self._piv[j], self._piv[j + 1], self._way[j, 2]
        d = b - a
        if math.hypot(*d) < SPIN_STEP_M:
            return 0.0
        return 1.0 if d[0] * math.cos(yaw) + d[1] * math.sin(yaw) >= 0.0 else -1.0

    def _track(self, obs: Observation) -> Command | None:
        """The command of this cycle, or None at the end of the way."""
        n = len(self._way) - 1
        q, yaw = self._pivot_of(obs), obs.pose.yaw
        k = self._k
        while k < n and self._direction(k) == 0.0:  # a recorded turn on the spot: turn it back
            left = wrap_angle(float(self._way[k + 1, 2]) - yaw)
            if abs(left) > ARRIVE_RAD and can_turn_in_place(self.robot):
                o = self.ctx.options
                w_max = min(o.rotate_speed_rps, self.robot.limits.max_yaw_rate_rps)
                return spin_command(self.robot, yaw_rate_towards(left, w_max, o.rotate_accel_rps2))
            k += 1
        self._k = k
        to_end = float(np.hypot(*(self._piv[-1] - q)))
        if k >= n or (to_end <= ARRIVE_M and self._s >= self._cum[-1] - ARRIVE_M):
            return None
        direction = self._direction(k)
        target, piece_left, end = self._piece(k, direction)
        if piece_left <= ARRIVE_M and end + 1 < n:  # at a cusp (or a turn): on with the next piece
            self._k = end + 1
            return self._track(obs)
        v = direction * min(self.speed_mps, max(0.03, 1.5 * piece_left))
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = float(target[0] - q[0]), float(target[1] - q[1])
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        if self.robot.kinematics is Kinematics.OMNI:
            norm = max(math.hypot(ex, ey), 1e-6)
            j = min(k + 1, n)
            w = 1.5 * wrap_angle(float(self._way[j, 2]) - yaw)
            return limit_command(OmniCommand(abs(v) * ex / norm, abs(v) * ey / norm, w), self.robot)
        return arc_command(self.robot, v, self._curvature(obs, q, k, direction))

    def _curvature(self, obs: Observation, q: np.ndarray, k: int, direction: float) -> float:
        """The arc (1/m) that drives step k's recorded turn back (its Δθ/Δs, signed with the direction), with
        the lateral error ``e_y`` and the heading error ``e_θ`` of the pivot from its projection on the trail:
        κ = d·Δθ/Δs + d·K_θ·e_θ + K_y·e_y (stable driven either way: the error dynamics are
        λ² + |v|·K_θ·λ + v²·K_y)."""
        c, s = math.cos(obs.pose.yaw), math.sin(obs.pose.yaw)
        rx = float(np.interp(self._s, self._cum, self._piv[:, 0])) - float(q[0])
        ry = float(np.interp(self._s, self._cum, self._piv[:, 1])) - float(q[1])
        e_y = -s * rx + c * ry
        e_th = wrap_angle(float(np.interp(self._s, self._cum, self._yaw)) - obs.pose.yaw)
        ds = float(self._cum[k + 1] - self._cum[k])
        turn = float(self._yaw[k + 1] - self._yaw[k]) / ds if ds > SPIN_STEP_M else 0.0
        return direction * (turn + K_THETA * e_th) + K_LATERAL * e_y

    def _piece(self, k: int, direction: float) -> tuple[np.ndarray, float, int]:
        """The point `LOOKAHEAD_M` ahead of the projection on the steps driven in ``direction`` from step k,
        the travel left to the end of those steps (m), and the last of them."""
        n = len(self._way) - 1
        end = k
        while end + 1 < n and self._direction(end + 1) == direction:
            end += 1
        piece_end_s = float(self._cum[end + 1])
        s = min(self._s + LOOKAHEAD_M, piece_end_s)
        x = float(np.interp(s, self._cum, self._piv[:, 0]))
        y = float(np.interp(s, self._cum, self._piv[:, 1]))
        return np.array([x, y]), piece_end_s - self._s, end


__all__ = ["Retrace", "Trail"]
