"""``gerona ros-node --record``: the node's traffic into an MCAP log (:mod:`gerona.io.mcap_bridge`, the
topics and ROS 2 schemas of the simulator's run logs, :mod:`gerona.io.topics`: the names the node uses
live).

`NodeRecorder` is called by the node's control loop only (one thread): the odometry callback queues
each message with its time of arrival, the loop hands them over here. Recorded: every odometry message
(``/odom``, ``/tf``), every command published (``/cmd_vel``, ``/ackermann_cmd``), one trajectory row per
control cycle with new odometry (``t, x, y, yaw, vx, vy, omega, speed, error`` — the controller's lateral
error, NaN without a task — and the command columns of the robot, NaN when none was published), each
global and local path (``/plan``, ``/local_plan``), the obstacle cloud (throttled), the map, the goal and
footprint markers and every ``gerona/events`` message. The metadata's ``topics`` maps each recorded
topic to the live (resolved) name it came from or went to. `close` writes the metrics (counts,
distance, results) and the footer.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from gerona.errors import GeronaError
from gerona.robots import AckermannCommand, Command
from gerona.ros.bridge import Bridge, StatusKind
from gerona.ros.config import NodeConfig

#: The trajectory columns before the robot's command columns.
STATE_COLUMNS = ("t", "x", "y", "yaw", "vx", "vy", "omega", "speed", "error")


class NodeRecorder:
    """The MCAP log of one ``gerona ros-node`` (see the module docstring); ``t_s``: the start time;
    ``live_topics``: log topic → live resolved name (the metadata's ``topics``).

    Raises:
        ConfigError: the log file cannot be created.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        bridge: Bridge,
        t_s: float,
        *,
        node_name: str = "gerona",
        live_topics: dict[str, str] | None = None,
    ) -> None:
        from gerona.io.mcap_bridge import BridgeRecorder
        from gerona.sim.runner import command_recorder

        spec = cfg.record
        if spec is None:
            raise ValueError("NodeRecorder needs cfg.record")
        self.bridge = bridge
        self.robot = bridge.robot
        fields, self._cmd_values = command_recorder(self.robot)
        self._n_cmd = len(fields)
        self.rec = BridgeRecorder(
            spec.file,
            chunk_period_s=spec.chunk_period_s,
            cloud_period_s=spec.cloud_period_s,
            compression=spec.compression,
            base_frame=cfg.frames.base,
        )
        self.path = self.rec.path
        stack = bridge.stack
        self.rec.begin(
            t_s,
            columns=(*STATE_COLUMNS, *(f"cmd_{f}" for f in fields)),
            footprint=self.robot.footprint,
            metadata={
                "mode": "ros-node",
                "node": node_name,
                "robot": self.robot.name,
                "kinematics": self.robot.kinematics.value,
                "wheelbase_m": self.robot.wheelbase_m,
                "controller": stack.follower.controller.name,
                "planner": stack.planner_name,
                "speed_mps": cfg.speed_mps,
                "control_rate_hz": cfg.control_rate_hz,
                "topics": dict(live_topics or {}),
            },
        )
        self.t0 = self._t = t_s
        self.counts: Counter[str] = Counter()
        self.results: Counter[str] = Counter()
        self.distance_m = 0.0
        self._xy: tuple[float, float] | None = None
        self._odom_t: float | None = None
        self._cycle_cmd: Command | None = None
        self.closed = False

    # -- inputs -------------------------------------------------------------------------------------
    def odometry(self, t_s: float, msg: Any) -> None:
        """One nav_msgs/Odometry received at ``t_s`` (a malformed one is skipped: the node warns)."""
        from gerona.ros.convert import odometry_to_state

        try:
            stamp, pose, twist = odometry_to_state(msg)
            self.rec.record_odometry(
                t_s,
                pose.as_tuple(),
                tuple(twist),
                stamp_s=stamp,
                frame=pose.frame,
                child_frame=msg.child_frame_id or None,
            )
        except GeronaError:
            return
        self._time(t_s)
        self.counts["odometry"] += 1
        if self._xy is not None:
            self.distance_m += math.hypot(pose.x - self._xy[0], pose.y - self._xy[1])
        self._xy = (pose.x, pose.y)

    def cloud(self, t_s: float) -> None:
        """The bridge's cloud (robot frame) after a new cloud message; throttled."""
        if self.rec.record_cloud(t_s, self.bridge.cloud):
            self.counts["clouds"] += 1

    def map(self, t_s: float, grid: Any) -> None:
        self.rec.record_map(t_s, grid)
        self.counts["maps"] += 1

    # -- outputs ------------------------------------------------------------------------------------
    def command(self, t_s: float, cmd: Command, *, ackermann_sent: bool) -> None:
        """A command published on ``cmd_vel`` (and as AckermannDriveStamped if ``ackermann_sent``)."""
        from gerona.ros.convert import command_body_velocity

        ack = (cmd.v, cmd.steer) if ackermann_sent and isinstance(cmd, AckermannCommand) else None
        self.rec.record_command(t_s, command_body_velocity(cmd, self.robot), ack)
        self._time(t_s)
        self.counts["commands"] += 1
        self._cycle_cmd = cmd

    def global_path(self, t_s: float, path: Any) -> None:
        self.rec.record_global_path(t_s, path)
        self.counts["global_paths"] += 1
        end = path[-1].xy[-1] if hasattr(path, "segments") else None
        if end is not None and self.bridge.task is not None and self.bridge.task.goal is None:
            self.rec.record_goal(t_s, end, path.frame)  # a path task: its end is the goal

    def local_path(self, t_s: float, path: Any) -> None:
        self.rec.record_local_path(t_s, path)
        self.counts["local_paths"] += 1

    def event(self, t_s: float, kind: StatusKind, payload: dict[str, Any]) -> None:
        """One ``gerona/events`` message (``kind`` + payload; its ``t`` if it has one, else ``t_s``)."""
        ev = {"kind": kind, **payload}
        ev.setdefault("t", t_s)
        self.rec.record_event(ev)
        self._time(t_s)
        self.counts["events"] += 1
        if kind is StatusKind.RESULT:
            self.results[str(payload.get("status"))] += 1
        elif kind is StatusKind.ACCEPTED and payload.get("goal") is not None:
            g = payload["goal"]
            self.rec.record_goal(t_s, g, self.bridge.frame)

    def cycle(self, t_s: float) -> None:
        """The end of a control cycle: a trajectory row if new odometry came in since the last one."""
        cmd, self._cycle_cmd = self._cycle_cmd, None
        odom = self.bridge.odom
        if odom is None or odom[0] == self._odom_t:
            return
        self._odom_t = odom[0]
        _, pose, twist = odom
        if self.bridge.pose is not None:  # the robot in the working frame (map, with tf)
            pose = self.bridge.pose.pose
        proj = getattr(self.bridge.stack.follower.controller, "last_projection", None)
        err = float(proj.lateral_error) if proj is not None and self.bridge.active else math.nan
        cmd_vals = tuple(self._cmd_values(cmd)) if cmd is not None else (math.nan,) * self._n_cmd
        speed = math.hypot(twist.vx, twist.vy)
        self.rec.record_cycle(
            (t_s, pose.x, pose.y, pose.yaw, twist.vx, twist.vy, twist.omega, speed, err, *cmd_vals)
        )
        self._time(t_s)
        self.counts["cycles"] += 1

    # -- end ----------------------------------------------------------------------------------------
    def _time(self, t_s: float) -> None:
        self._t = max(self._t, t_s)

    def metrics(self) -> dict[str, Any]:
        """What the log holds: duration, distance driven, message counts and task results."""
        return {
            "duration_s": self._t - self.t0,
            "distance_m": self.distance_m,
            "odometry_messages": self.counts["odometry"],
            "commands": self.counts["commands"],
            "cycles": self.counts["cycles"],
            "global_paths": self.counts["global_paths"],
            "results": dict(self.results),
        }

    def close(self) -> None:
        """Write the metrics, the summary and the footer (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self.rec.finish(self.metrics())


__all__ = ["STATE_COLUMNS", "NodeRecorder"]
