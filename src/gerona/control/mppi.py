"""MPPI: sampling-based model predictive control (Williams et al. 2016; Nav2's MPPI, Macenski et al. 2023)
as a path follower for every kinematics.

One control cycle:

1. **Warm start**: the control sequence of the last cycle (T steps of ``model_dt_s``), shifted by the time
   that has passed (interpolated: the control period need not equal the model step), the last value held.
2. **Sampling**: N = ``batch_size`` sequences, the warm start plus Gaussian noise (``*_std``) on each
   control, correlated in time (``noise_correlation_s``), half of them with a quarter of it (precise
   tracking; the others explore), brought within the robot's limits; one sequence is the warm start
   itself, one brakes, and a grid of constant controls (speed × turn) explores beyond the noise (from a
   warm start at rest, white noise never found the turn towards a path the robot faced away from). The
   noise comes from a seeded bank of N·T·m·2 samples drawn at construction, of which 1/16 is drawn anew
   every cycle and a random window is used (same seed ⇒ same commands; Nav2 reuses one draw).
3. **Rollouts** of the robot's own motion model (`gerona.control.mppi_models`): for a skid-steered robot the
   terrain's ICR model (eqs. 4.1–4.3: the nominal driver's track speeds, their lag and acceleration limit,
   body velocity with side slip from the ICR set) — an MPPI that knows its slip; ``motion_model:
   differential`` uses the nominal differential set instead; bicycle models for Ackermann and bi-steer
   robots (steering lag and rate limit), a holonomic model for omni robots.
4. **Critics** (`gerona.control.mppi_critics`): path align, path angle, path follow, goal, goal angle,
   obstacles (the cloud, and a static distance map given with :meth:`MPPI.set_costmap`), constraint,
   prefer forward, twirling; plus the control cost γ/σ² Σ (u − ū)·ū of information-theoretic MPC.
5. **Softmax** with temperature λ: weights exp(−(c − c_min)/λ), the new sequence their weighted mean,
   smoothed by a 9-point quadratic Savitzky–Golay filter over the last four applied controls and the
   sequence (Nav2's), and brought within the limits again. The first control is the command.

When the warm start collides (the mean of rollouts that pass an obstacle on either side leads into it),
the best rollout replaces the mean. When every rollout collides the robot is stopped with status OBSTACLE
and the sequence restarts from rest.
MPPI decides its own speed up to the desired speed v_n (the realised forward speed of its model); the
thesis's speed laws are not used. Reverse segments are driven as a forward vehicle with heading θ + π
(the other controllers' rule), with that vehicle's model (mirrored ICR set, negated steering); at a cusp
(the base's segment bookkeeping) the sequence restarts from the measured state. Everything is float32
numpy over (T, N) arrays; nothing sets a thread count (the few matrix–vector products may use BLAS).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import lfilter

from gerona.control import mppi_critics as critics
from gerona.control.base import Controller, ControlOutput
from gerona.control.mppi_models import F32, MotionModel, Rollouts, Workspace, make_models
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import Kinematics

_MODELS = ("auto", "icr", "differential")
#: 9-point quadratic Savitzky–Golay coefficients (symmetric)
_SGF = np.array([-21.0, 14.0, 39.0, 54.0, 59.0, 54.0, 39.0, 14.0, -21.0]) / 231.0
_HIST = 4


@dataclass(frozen=True, slots=True)
class MPPIParams:
    """Parameters of the MPPI controller (Nav2's names and, where they carry over, defaults).

    Sampling: ``batch_size`` N (1000), ``time_steps`` T (40), ``model_dt_s`` (s, 0.05: a 2 s horizon);
    noise std ``v_std_mps`` (0.3), ``w_std_rps`` (yaw rate, 1.2), ``vy_std_mps`` (omni, 0.15),
    ``steer_std_rad`` (Ackermann / bi-steer, 0.12), correlated over ``noise_correlation_s`` (0.3 s);
    ``fine_fraction`` (0.5) of the samples draw ``fine_scale`` (0.25) times that noise (precise tracking
    near the warm start, the others explore); ``temperature`` λ (0.3), ``gamma`` γ (0.015),
    ``smoothing`` (the Savitzky–Golay filter, on); ``seed``.
    Model: ``motion_model`` ``"auto"`` (skid-steer: the ICR model), ``"icr"`` or ``"differential"``
    (a skid-steered robot predicted as an ideal differential drive); ``min_speed_mps`` (≤ 0, 0: no
    backing up on a forward segment).
    Critic weights and thresholds: ``path_align_weight`` (14), ``path_angle_weight`` (2),
    ``path_follow_weight`` (5), ``goal_weight`` (5) within ``goal_dist_m`` (1.4 m) of the segment's end,
    ``goal_angle_weight`` (3) within ``goal_angle_dist_m`` (0.5 m), ``constraint_weight`` (4),
    ``prefer_forward_weight`` (5), ``twirling_weight`` (0.5); obstacles: ``collision_cost`` (10000),
    ``critical_weight`` (20) within ``collision_margin_m`` (0.1 m) — plus the robot's speed times
    ``cloud_age_s`` (0.1 s: a 10 Hz lidar's cloud, seen from a moving robot, lies up to that much nearer
    than it reads) for the cloud's points —, ``repulsion_weight`` (1.5) within
    ``inflation_m`` (0.6 m), off within ``near_goal_m`` (0.5 m) of the end;
    ``max_path_occupancy_ratio`` (0.07); the path critics look at every ``stride``-th step (2) of a
    reference sampled every ``reference_ds_m`` (0.05 m); the clearance grid has cells of at least
    ``grid_resolution_m`` (0.05 m), at most ``grid_max_cells`` (12000).
    """

    batch_size: int = 1000
    time_steps: int = 40
    model_dt_s: float = 0.05
    motion_model: str = "auto"
    v_std_mps: float = 0.3
    w_std_rps: float = 1.2
    vy_std_mps: float = 0.15
    steer_std_rad: float = 0.12
    noise_correlation_s: float = 0.3
    fine_fraction: float = 0.5
    fine_scale: float = 0.25
    temperature: float = 0.3
    gamma: float = 0.015
    smoothing: bool = True
    grid_samples: bool = True
    seed: int = 0
    min_speed_mps: float = 0.0
    path_align_weight: float = 14.0
    path_angle_weight: float = 2.0
    path_angle_lookahead_m: float = 0.5
    path_angle_max_rad: float = 1.0
    path_follow_weight: float = 5.0
    goal_weight: float = 5.0
    goal_dist_m: float = 1.4
    goal_angle_weight: float = 3.0
    goal_angle_dist_m: float = 0.5
    constraint_weight: float = 4.0
    prefer_forward_weight: float = 5.0
    twirling_weight: float = 0.5
    collision_cost: float = 10000.0
    critical_weight: float = 20.0
    collision_margin_m: float = 0.1
    cloud_age_s: float = 0.1
    repulsion_weight: float = 1.5
    inflation_m: float = 0.6
    near_goal_m: float = 0.5
    max_path_occupancy_ratio: float = 0.07
    stride: int = 2
    reference_ds_m: float = 0.05
    grid_resolution_m: float = 0.05
    grid_max_cells: int = 12000

    def __post_init__(self) -> None:
        for name, lo, hi in (("batch_size", 2, 100_000), ("time_steps", 2, 1000), ("stride", 1, 1000)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
        if self.batch_size * self.time_steps > 2_000_000:
            raise ValueError(f"batch_size·time_steps must be <= 2e6, got {self.batch_size * self.time_steps}")
        if self.grid_max_cells < 100 or self.grid_max_cells > 4_000_000:
            raise ValueError(f"grid_max_cells must be in [100, 4e6], got {self.grid_max_cells}")
        for name in ("model_dt_s", "temperature", "reference_ds_m", "grid_resolution_m"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        for name in (
            "v_std_mps",
            "w_std_rps",
            "vy_std_mps",
            "steer_std_rad",
            "gamma",
            "inflation_m",
            "noise_correlation_s",
            "cloud_age_s",
        ):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v}")
        for name in (n for n in self.__slots__ if n.endswith(("_weight", "_dist_m", "_cost"))):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v}")
        if not (self.collision_margin_m >= 0 and self.near_goal_m >= 0):
            raise ValueError("collision_margin_m and near_goal_m must be >= 0")
        for name in ("fine_fraction", "fine_scale"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        if not 0.0 <= self.max_path_occupancy_ratio <= 1.0:
            raise ValueError(
                f"max_path_occupancy_ratio must be in [0, 1], got {self.max_path_occupancy_ratio}"
            )
        if not self.min_speed_mps <= 0.0:
            raise ValueError(f"min_speed_mps must be <= 0 (a backing-up speed), got {self.min_speed_mps}")
        if self.motion_model not in _MODELS:
            raise ValueError(f"motion_model must be one of {_MODELS}, got {self.motion_model!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")


@register
class MPPI(Controller[MPPIParams]):
    """Model predictive path integral control for every kinematics (module notes)."""

    name = "mppi"
    family = "mppi"
    supports = frozenset(Kinematics)
    uses_icr = True
    Params = MPPIParams

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p: MPPIParams = self.params
        if p.motion_model != "auto" and not self.robot.kinematics.is_unicycle_like:
            raise ConfigError(
                f"mppi: motion_model {p.motion_model!r} is for differential and skid-steered robots, "
                f"not {self.robot.kinematics.value}; use 'auto'"
            )
        self._models = make_models(self.robot, p.model_dt_s, p.motion_model)
        m = self._models[0].n_u
        names = self._models[0].names
        std = {"v": p.v_std_mps, "omega": p.w_std_rps, "steer": p.steer_std_rad, "vx": p.v_std_mps}
        std["vy"] = p.vy_std_mps
        self._std = np.array([std[n] for n in names], dtype=float)
        self._discs, self._disc_r = critics.footprint_discs(self.robot.footprint)
        self._static: critics.MapDistance | None = None
        self._m = m
        self._reset_random()
        self._n_grid = 0
        self._ws = Workspace()
        self._ext: np.ndarray | None = None  # (m, 4 + T): the last 4 applied controls, then the sequence
        self._last_u: np.ndarray | None = None

    # -- lifecycle -----------------------------------------------------------------------------------
    def _reset_random(self) -> None:
        p: MPPIParams = self.params
        self._rng = np.random.default_rng(p.seed)
        self._rho = math.exp(-p.model_dt_s / p.noise_correlation_s) if p.noise_correlation_s > 0 else 0.0
        self._bank = self._noise(2 * p.batch_size)
        self._refresh = 0

    def _noise(self, n: int) -> np.ndarray:
        """Unit-variance Gaussian noise (m, T, n), correlated in time: e_t = ρ e_{t−1} + √(1 − ρ²) w_t."""
        p: MPPIParams = self.params
        e = self._rng.standard_normal((self._m, p.time_steps, n), dtype=F32)
        rho = self._rho
        if rho > 0.0:
            g = math.sqrt(1.0 - rho * rho)
            e[:, 0] *= F32(1.0 / g)  # so that e_0 = w_0 has unit variance too
            e = lfilter([g], [1.0, -rho], e, axis=1).astype(F32)
        return e

    def reset(self) -> None:
        self._reset_random()
        self._ext = None
        self._last_u = None
        super().reset()

    def on_segment_start(self, segment: Path) -> None:
        self._ext = None  # restart from the measured state (a cusp: the direction changes)

    def set_costmap(
        self, grid: Any | None, *, threshold: int = 50, unknown_is_occupied: bool = False
    ) -> None:
        """A static occupancy grid (`gerona.planning.grid.OccupancyGrid`, the map frame = the pose frame)
        whose obstacles (cells at or above ``threshold``; unknown ones too if ``unknown_is_occupied``) the
        obstacle critic avoids besides the cloud's; None removes it. The runs give it the scenario's map
        (`gerona.sim.build.give_map`: ``gerona run`` and ``navigate`` on a map, the benches)."""
        if grid is None:
            self._static = None
            return
        from gerona.planning.costmap import distance_field
        from gerona.planning.grid import OccupancyGrid

        if not isinstance(grid, OccupancyGrid):
            raise ConfigError(f"mppi: set_costmap needs an OccupancyGrid, got {type(grid).__name__}")
        o = grid.origin
        dist = distance_field(grid, threshold=threshold, unknown_is_occupied=unknown_is_occupied)
        self._static = critics.MapDistance(np.minimum(dist, 1e6), (o.x, o.y, o.yaw), grid.resolution)

    # -- one cycle -----------------------------------------------------------------------------------
    def _warm_start(self, model: MotionModel, state: np.ndarray, dt: float) -> np.ndarray:
        """The sequence (m, 4 + T) for this cycle: the last one shifted by ``dt``, or the held state."""
        p: MPPIParams = self.params
        n_t = p.time_steps
        ext = self._ext
        if ext is None:
            u0 = model.control_of_state(state)
            ext = np.repeat(u0[:, None], _HIST + n_t, axis=1)
        elif dt > 0.0 and math.isfinite(dt):
            times = (np.arange(-_HIST, n_t, dtype=float)) * p.model_dt_s
            q = times + dt
            ext = np.stack([np.interp(q, times, row) for row in ext])
        model.constrain(ext[:, _HIST:])
        return ext

    def _samples(self, model: MotionModel, mean: np.ndarray) -> np.ndarray:
        """N noisy sequences (m, T, N) about ``mean`` (m, T) within the limits; 0 = the mean, 1 = braking."""
        p: MPPIParams = self.params
        n, m = p.batch_size, self._m
        bank = self._bank
        width = max(1, bank.shape[2] // 16)  # refresh 1/16 of the bank
        c0 = self._refresh
        bank[:, :, c0 : c0 + width] = self._noise(width)
        self._refresh = c0 + width if c0 + 2 * width <= bank.shape[2] else 0
        off = int(self._rng.integers(0, bank.shape[2] - n + 1))
        u = self._ws("u", (m, p.time_steps, n))
        np.multiply(bank[:, :, off : off + n], self._std.astype(F32)[:, None, None], out=u)
        fine = n - round(p.fine_fraction * n)
        if fine < n:  # the fine samples: the same noise, scaled down (precise tracking near the warm start)
            u[:, :, fine:] *= F32(p.fine_scale)
        u += mean.astype(F32)[:, :, None]
        u[:, :, 0] = mean
        u[0, :, 1] = 0.0  # brake (Ackermann / bi-steer keep their steering)
        if m == 3:
            u[1:, :, 1] = 0.0
        elif model.names[1] == "omega":
            u[1, :, 1] = 0.0
        self._n_grid = 0
        if p.grid_samples:
            g = model.grid()
            k = self._n_grid = min(g.shape[1], n - 2)
            u[:, :, 2 : 2 + k] = g[:, None, :k]
        model.constrain(u, self._ws)
        return u

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: MPPIParams = self.params
        fwd = bool(segment.forward)
        model = self._models[0 if fwd else 1]
        v_n = self.desired_speed_mps
        model.set_speed(v_n, p.min_speed_mps)
        pose = obs.pose
        yaw_v = pose.yaw if fwd else pose.yaw + math.pi
        state = model.initial_state(obs, self._last_u)
        ext = self._warm_start(model, state, dt)
        mean = ext[:, _HIST:]
        horizon_s = p.time_steps * p.model_dt_s
        ref = critics.reference(
            segment, proj.s, 1.5 * v_n * horizon_s + 1.0, p.reference_ds_m, (pose.x, pose.y, yaw_v)
        )
        u = self._samples(model, mean)
        ro = model.rollout(u, state, self._ws)
        cost = np.zeros(p.batch_size, dtype=F32)
        # obstacles first: they decide whether the path is blocked
        collided = self._obstacle_costs(cost, obs, fwd, ro, ref, yaw_v)
        if collided is not None and collided.all():
            self._ext = None
            self._last_u = None
            return self.stop("mppi: every rollout collides", ControlStatus.OBSTACLE)
        self._path_costs(cost, ro, ref, v_n * horizon_s)
        critics.constraint(
            cost, ro, v_n, p.min_speed_mps, self.robot.limits.max_yaw_rate_rps, p.constraint_weight, self._ws
        )
        critics.prefer_forward(cost, ro, p.prefer_forward_weight, self._ws)
        if p.twirling_weight > 0.0:
            critics.twirling(cost, ro, p.twirling_weight, self._ws)
        self._control_cost(cost, u, mean)
        c = cost.astype(float)
        c[~np.isfinite(c)] = np.inf
        c_min = float(c.min())
        if not math.isfinite(c_min):
            return self.stop("mppi: no finite rollout cost")
        ext = self._new_mean(u, c, c_min, collided, ext)
        model.constrain(ext[:, _HIST:])
        self._ext = ext
        u0 = ext[:, _HIST].copy()
        self._last_u = u0
        debug = {
            "cost_min": c_min,
            "collided": float(collided.sum()) if collided is not None else 0.0,
            "blocked": float(ref.blocked),
            "u0": float(u0[0]),
            "u1": float(u0[1]),
        }
        return ControlOutput(model.command(u0), debug=debug)

    def _obstacle_costs(
        self,
        cost: np.ndarray,
        obs: Observation,
        fwd: bool,
        ro: Rollouts,
        ref: critics.Reference,
        yaw_v: float,
    ) -> np.ndarray | None:
        """The obstacle critic on the rollouts ``ro`` (the cloud and the static map; the reference is
        marked blocked where they cover it); which rollouts collide (None: nothing to collide with)."""
        p: MPPIParams = self.params
        cloud = obs.obstacles if fwd else -obs.obstacles
        if not (len(cloud) or self._static is not None):
            return None
        pose = obs.pose
        discs = self._discs if fwd else -self._discs
        bbox = (float(ro.x.min()), float(ro.x.max()), float(ro.y.min()), float(ro.y.max()))
        field = critics.ClearanceField(
            np.asarray(cloud, dtype=F32),
            bbox,
            p.inflation_m + self._disc_r + p.collision_margin_m,
            p.grid_resolution_m,
            p.grid_max_cells,
            discs,
            self._disc_r,
            self._static,
            (pose.x, pose.y, yaw_v),
            p.cloud_age_s * abs(obs.twist.speed if math.isfinite(obs.twist.speed) else 0.0),
        )
        if field.empty:
            return None
        critics.mark_blocked(ref, field, p.collision_margin_m, p.max_path_occupancy_ratio)
        collided, _ = critics.obstacles(
            cost,
            ro,
            field,
            self._ws,
            margin_m=p.collision_margin_m,
            inflation_m=p.inflation_m,
            collision_cost=p.collision_cost,
            critical_weight=p.critical_weight,
            repulsion_weight=p.repulsion_weight,
            near_goal=ref.remaining_m < p.near_goal_m,
        )
        return collided

    def _path_costs(self, cost: np.ndarray, ro: Rollouts, ref: critics.Reference, follow_m: float) -> None:
        """The path critics (align and angle unless the path is blocked, follow ``follow_m`` ahead) and,
        near the end of the reference, the goal critics."""
        p: MPPIParams = self.params
        ws = self._ws
        omni = self.robot.kinematics is Kinematics.OMNI
        pair = critics.Pairing(ro, ref, p.stride, ws)
        if not ref.blocked:
            critics.path_align(cost, pair, ro, ref, p.path_align_weight, ws)
            critics.path_angle(
                cost,
                pair,
                ro,
                ref,
                p.path_angle_weight,
                omni,
                max(p.path_angle_lookahead_m, self._disc_r),
                p.path_angle_max_rad,
                ws,
            )
        critics.path_follow(cost, ro, ref, follow_m, p.path_follow_weight)
        if ref.remaining_m < p.goal_dist_m:
            critics.goal(cost, ro, ref, p.goal_weight, p.stride, ws)
        if ref.remaining_m < p.goal_angle_dist_m:
            critics.goal_angle(cost, ro, ref, p.goal_angle_weight, p.stride, ws)

    def _control_cost(self, cost: np.ndarray, u: np.ndarray, mean: np.ndarray) -> None:
        """The control cost of information-theoretic MPC (Nav2's gamma term), of the noisy samples (the warm
        start has none, the braking and grid samples are not drawn)."""
        p: MPPIParams = self.params
        mean32 = mean.astype(F32)
        for i in range(self._m):
            s = self._std[i]
            if s > 0.0 and p.gamma > 0.0:
                t = np.subtract(u[i], mean32[i][:, None], out=self._ws("gamma", u[i].shape))
                t *= mean32[i][:, None]
                ctl = t.sum(axis=0)
                ctl[1 : 2 + self._n_grid] = 0.0
                cost += F32(p.gamma / (s * s)) * ctl

    def _new_mean(
        self, u: np.ndarray, c: np.ndarray, c_min: float, collided: np.ndarray | None, ext: np.ndarray
    ) -> np.ndarray:
        """The next control sequence (with its history ``_HIST``): the softmax mean of the rollouts'
        controls by cost ``c``, Savitzky–Golay smoothed."""
        p: MPPIParams = self.params
        if collided is not None and collided[0]:
            # the warm start (last cycle's mean) collides: the softmax mean of rollouts that pass an
            # obstacle on either side would lead into it; follow the best rollout instead
            new = u[:, :, int(np.argmin(c))].astype(float)
        else:
            w = np.exp(-(c - c_min) / p.temperature)
            w /= w.sum()
            new = np.stack([u[i] @ w for i in range(self._m)])  # (m, T)
        if p.smoothing and p.time_steps >= 9:
            for i in range(self._m):
                padded = np.concatenate((ext[i, :_HIST], new[i], np.full(_HIST, new[i, -1])))
                new[i] = np.convolve(padded, _SGF, mode="valid")
        ext = ext.copy()
        ext[:, _HIST:] = new
        return ext
