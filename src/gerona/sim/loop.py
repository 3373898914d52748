"""The one simulation loop of every mode: an engine, an agent, one `RunResult`.

A `Pipeline` is what a run is built into (`gerona.sim.pipeline.build_pipeline`): the scenario, the
robot, the engine (`gerona.sim.engine`), the agent (`gerona.sim.agents`, `gerona.sim.person_agent`), the
start pose and the scene the log and the figures show. `run_loop` closes it, per control cycle:

1. the agent steps on the observation (`Agent.step` → `AgentStep`: the command, whether it is done and
   how, its events, its own trajectory columns, the local path, a new global path, the tracked target);
2. the trajectory row (the true state, the agent's columns, the pose source, the encoders, the command)
   is kept and, with ``record``, logged (`gerona.io.mcap_log.RunRecorder`: opened here, closed in a
   ``finally``);
3. the ends: a collision (every new contact is an event; ``sim.stop_on_collision`` ends the run), the
   agent's end, a ground-truth lateral error beyond ``sim.max_error_m`` (agents that follow a path),
   ``sim.duration_s`` (the agent's ``timeout_status``);
4. the engine steps; terrain changes are events; ``progress`` gets the fraction of the duration done.

The common figures (`gerona.sim.result.Figures`) are measured here from ground truth; the agent adds its
mode's (`Agent.finish`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from pathlib import Path as FsPath
from typing import Any, NamedTuple, Protocol

import numpy as np

from gerona.core import RunStatus
from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import Command, Kinematics, OmniCommand, RobotModel, TrackCommand, VelocityCommand
from gerona.sim.result import Figures, RunResult
from gerona.sim.scenario import Scenario

__all__ = [
    "STATE_COLUMNS",
    "TAIL_COLUMNS",
    "Agent",
    "AgentStep",
    "Pipeline",
    "ProgressFn",
    "command_recorder",
    "run_loop",
    "run_metadata",
]

ProgressFn = Callable[[float], None]

#: The first columns of every trajectory (the true state); the agent's own columns follow them.
STATE_COLUMNS = ("t", "x", "y", "yaw", "vx", "vy", "omega", "speed")
#: The columns after the agent's (the pose source and the encoders); then one ``cmd_<field>`` per field.
TAIL_COLUMNS = ("obs_x", "obs_y", "obs_yaw", "wheel_left", "wheel_right")

_NO_EVENTS: tuple[dict[str, Any], ...] = ()


class AgentStep(NamedTuple):
    """What an agent did in one cycle: the ``command``; ``done`` with its run ``status`` and ``reason``;
    its ``events`` (dicts with ``t`` and ``type``); ``values`` of its own trajectory columns; ``error_m``
    the ground-truth lateral error to its path (NaN: no path to be lost from); the ``local_path`` in use;
    a new ``global_path`` (logged on ``/plan``, kept in `RunResult.paths`); the tracked ``target``."""

    command: Command
    done: bool = False
    status: str | None = None
    reason: str = ""
    events: Sequence[dict[str, Any]] = _NO_EVENTS
    values: tuple[float, ...] = ()
    error_m: float = math.nan
    local_path: Any = None
    global_path: PathSequence | None = None
    target: Pose2D | None = None


class Agent(Protocol):
    """The robot's side of a run: the path follower, the navigator, the person-following system.

    ``mode`` names it (``run``, ``navigate``, ``follow``); ``columns`` are its trajectory columns (the
    ``values`` of each step); ``timeout_status`` is the run's status when the duration elapses; ``path``
    the global path it starts with (None: it plans one)."""

    mode: str
    columns: tuple[str, ...]
    timeout_status: str
    path: PathSequence | None

    def reset(self, obs: Observation) -> None:
        """Start the task on the engine's first observation."""

    def step(self, obs: Observation, dt: float) -> AgentStep:
        """One control cycle of ``dt`` s."""
        ...

    def finish(
        self, figures: Figures, trajectory: dict[str, np.ndarray], events: list[dict[str, Any]],
        paths: list[PathSequence],
    ) -> RunResult:  # fmt: skip
        """The run's result: the common ``figures`` and the mode's own metrics and summary."""
        ...


@dataclass
class Pipeline:
    """A run built from a scenario: ``engine`` and ``agent`` and the ``start`` pose; the scene of the log
    and the figures (the static ``obstacles``, the map ``grid``); ``clearance`` (None: the engine's, to
    everything) and the log's ``metadata``."""

    scenario: Scenario
    robot: RobotModel
    engine: Any
    agent: Agent
    start: Pose2D
    obstacles: tuple[Any, ...] = ()
    grid: Any = None
    clearance: Callable[[], float] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)


def command_recorder(robot: RobotModel) -> tuple[tuple[str, ...], Callable[[Command], tuple[float, ...]]]:
    """The recorded command columns of a robot and a function giving their values for any command it
    accepts: (v, omega) for differential / skid-steer (a track command through the nominal model),
    (v, steer) Ackermann, (v, steer_front, steer_rear) bi-steer, (vx, vy, omega) omni."""
    k = robot.kinematics
    if k.is_unicycle_like:
        nominal = robot.nominal_icr

        def unicycle(c: Command) -> tuple[float, ...]:
            if type(c) is TrackCommand:
                vx, _, w = nominal.body_velocity(c.v_left, c.v_right)
                return (vx, w)
            assert isinstance(c, VelocityCommand), "a unicycle-like robot's command"
            return (c.v, c.omega)

        return ("v", "omega"), unicycle
    if k is Kinematics.OMNI:

        def omni(c: Command) -> tuple[float, ...]:
            if type(c) is VelocityCommand:
                return (c.v, 0.0, c.omega)
            assert isinstance(c, OmniCommand), "an omni robot's command"
            return (c.vx, c.vy, c.omega)

        return ("vx", "vy", "omega"), omni
    fields = ("v", "steer") if k is Kinematics.ACKERMANN else ("v", "steer_front", "steer_rear")
    return fields, attrgetter(*fields)


def run_metadata(scn: Scenario, **extra: Any) -> dict[str, Any]:
    """The log's metadata of a run: scenario, robot, terrain, controller, speed, seed, then ``extra``."""
    return {
        "scenario": scn.name,
        "robot": scn.robot.preset,
        "terrain": scn.terrain.name,
        "controller": scn.controller.name,
        "speed_mps": scn.speed,
        "seed": scn.seed,
        **extra,
    }


def _open_recorder(p: Pipeline, record: str | FsPath, columns: Sequence[str]) -> Any:
    from gerona.io.mcap_log import RunRecorder

    rec = RunRecorder(record, start_time_s=p.scenario.sim.log_start_time_s)
    try:
        rec.begin(
            columns=columns,
            path=p.agent.path,
            footprint=p.robot.footprint,
            obstacles=p.obstacles,
            wheelbase_m=p.robot.wheelbase_m,
            grid=p.grid,
            metadata=p.metadata,
            simulator=p.engine,
        )
    except BaseException:
        rec.close()
        raise
    return rec


def run_loop(
    p: Pipeline, *, progress: ProgressFn | None = None, record: str | FsPath | None = None
) -> RunResult:
    """Run ``p`` to its end (module docstring); ``record``: an MCAP log of the run."""
    engine, agent = p.engine, p.agent
    wall0 = time.perf_counter()
    obs = engine.reset(pose=p.start, seed=p.scenario.seed)
    agent.reset(obs)
    cmd_fields, cmd_values = command_recorder(p.robot)
    keys = (*STATE_COLUMNS, *agent.columns, *TAIL_COLUMNS, *(f"cmd_{f}" for f in cmd_fields))
    rec = _open_recorder(p, record, keys) if record is not None else None
    try:
        run = _Run(p, rec)
        status, reason = run.drive(obs, cmd_values, progress)
        figures, traj = run.figures(keys, status, reason, time.perf_counter() - wall0)
        result = agent.finish(figures, traj, run.events, run.paths)
        if progress is not None:
            progress(1.0)
        if rec is not None:
            rec.finish(metrics=result.log_metrics())
            result.summary["record"] = str(record)
        return result
    finally:
        if rec is not None:
            rec.close()  # idempotent; after an error the log ends where the run stopped


class _Run:
    """One run's bookkeeping in `run_loop`: the trajectory rows, the events (also into the log), the global
    paths, the least clearance, the contacts seen and the distance driven."""

    def __init__(self, p: Pipeline, rec: Any) -> None:
        self.p = p
        self.rec = rec
        self.rows: list[tuple[float, ...]] = []
        self.events: list[dict[str, Any]] = []
        self.paths: list[PathSequence] = [p.agent.path] if p.agent.path is not None else []
        self.min_clear = math.inf
        self.distance = 0.0
        self.contacts = 0

    def event(self, ev: dict[str, Any]) -> None:
        self.events.append(ev)
        if self.rec is not None:
            self.rec.record_event(ev)

    def drive(
        self,
        obs: Observation,
        cmd_values: Callable[[Command], tuple[float, ...]],
        progress: ProgressFn | None,
    ) -> tuple[RunStatus | str, str]:
        """Step the agent and the engine to one of the ends (module docstring, 3.); the run's status and
        reason."""
        p, rec = self.p, self.rec
        scn, engine, agent = p.scenario, p.engine, p.agent
        dt = engine.control_dt
        duration = scn.sim.duration_s
        n_max = math.ceil(duration / dt)
        max_err = scn.sim.max_error_m
        has_world = not engine.world.is_empty
        clearance = p.clearance if p.clearance is not None else engine.clearance
        veh = engine.vehicle
        every = max(1, round(0.1 / dt))
        terrain_now = getattr(engine, "terrain_now", None)
        append = self.rows.append
        nan = math.nan
        hypot = math.hypot
        for k in range(n_max + 1):
            st = agent.step(obs, dt)
            t = engine.t
            if st.events:
                for ev in st.events:
                    self.event(ev)
            if st.global_path is not None:
                self.paths.append(st.global_path)
                if rec is not None:
                    rec.record_global_path(t, st.global_path)
            x, y = veh.x, veh.y
            pose = obs.pose
            w = veh.wheel_speeds()
            row = (
                t, x, y, veh.yaw, veh.vx, veh.vy, veh.omega, hypot(veh.vx, veh.vy), *st.values,
                pose.x, pose.y, pose.yaw, w[0] if w else nan, w[1] if len(w) > 1 else nan,
                *cmd_values(st.command),
            )  # fmt: skip
            append(row)
            if rec is not None:
                seen = obs if st.target is None else obs._replace(target=st.target)
                rec.record_cycle(row, seen, st.local_path)
            if has_world:
                c = clearance()
                if c < self.min_clear:
                    self.min_clear = c
                if engine.collision_count != self.contacts:
                    self.contacts = engine.collision_count
                    self.event({"t": t, "type": RunStatus.COLLISION.value, "x": x, "y": y})
                    if engine.stop_on_collision:
                        return RunStatus.COLLISION, f"collision at ({x:.2f}, {y:.2f}) m, t = {t:.2f} s"
            if st.done:
                return st.status or RunStatus.ABORTED, st.reason
            err = st.error_m
            if abs(err) > max_err:
                self.event({"t": t, "type": "lost_path", "error": err})
                return RunStatus.LOST_PATH, f"lateral error {abs(err):.2f} m > sim.max_error_m"
            if k == n_max:
                break  # duration elapsed: the last state is recorded, no further step
            obs = engine.step(st.command)
            self.distance += hypot(veh.vx, veh.vy) * dt
            if terrain_now is not None and engine.terrain_now != terrain_now:
                terrain_now = engine.terrain_now
                self.event({"t": engine.t, "type": "terrain", "terrain": terrain_now})
            if progress is not None and k % every == 0:
                progress(engine.t / duration)
        return agent.timeout_status, f"duration {duration:g} s elapsed"

    def figures(
        self, keys: tuple[str, ...], status: RunStatus | str, reason: str, wall_s: float
    ) -> tuple[Figures, dict[str, np.ndarray]]:
        """The common figures (ground truth) and the trajectory's columns."""
        engine, rows = self.p.engine, self.rows
        table = np.asarray(rows, dtype=float).reshape(len(rows), len(keys))
        traj = {c: np.ascontiguousarray(table[:, j]) for j, c in enumerate(keys)}
        speed = traj["speed"]
        figures = Figures(
            status=status,
            reason=reason,
            collisions=engine.collision_count,
            min_clearance_m=self.min_clear,
            mean_speed_mps=float(np.mean(np.abs(speed))) if speed.size else 0.0,
            max_speed_mps=float(np.max(np.abs(speed))) if speed.size else 0.0,
            distance_m=self.distance,
            duration_s=float(traj["t"][-1]) if len(rows) else 0.0,
            steps=engine.cycles,
            physics_steps=engine.physics_steps,
            wall_time_s=wall_s,
        )
        return figures, traj
