"""PBR path following for skid-steered and differential robots (Pentzer/Brennan/Reichard; thesis §4.8).

An online EKF (:class:`gerona.estimation.ICREstimator`, eqs. 4.55–4.56 with the sign fix of the Ẏ row)
estimates the ICR coordinates (x_ICR, y_ICRl, y_ICRr) from the measured tread speeds
(``obs.wheel_speeds``, prediction) and the measured pose (``obs.pose``, correction), once per step.
The robot is then driven as a *virtual differential drive* centred at

    M = Q + R(θ) q,   q = (x_ICR, (y_ICRl + y_ICRr)/2)   (eq. 4.58, corrected)

which moves without side-slip at (V_l + V_r)/2 and yaws at (V_r − V_l)/(y_ICRl − y_ICRr). M follows the
translated path P′(s) = p(s) + R(θ_t(s)) q with the unicycle law of Canudas de Wit et al. (eq. 4.57):

    ω = −k_1 v d · sin θ_e/θ_e − k_2 |v| θ_e  (+ ω_ff),   sin θ_e/θ_e := 1 at θ_e = 0

with d the signed (left +) distance of M to P′ and θ_e its heading error to the tangent of P′.

P′ is not built: M is projected onto it analytically, by Newton iterations on the original path's
parameter (warm-started at the last step's result, or at the robot's own projection). With
a = 1 − c q_y, b = c q_x and g = √(a² + b²), dP′/ds = g·(cos θ′, sin θ′) with θ′ = θ_t + atan2(b, a),
and P′'s curvature is c_P′ = (c + c′ q_x/g²)/g. This follows every change of the ICR estimate at no
cost (no path is rebuilt), and costs 1–3 path look-ups per step.

Choices, where the original differs (original-framework §4.13, §12.1):

- q_y = (y_ICRl + y_ICRr)/2 (equations §3.7, FIX of 4.58); ``offset="printed"`` uses the printed
  (y_ICRl − y_ICRr)/2 like the original (M then sits on the left virtual wheel; still a unicycle point).
- Curvature feed-forward (equations §3.7, REC for eq. 4.57): ω_ff = c_P′ v cos θ_e / (1 − d c_P′), the
  denominator floored at ``d_min``. Without it (``curvature_feedforward=False``, the original) the law
  leaves a steady error of ≈ 0.2 m on R = 5 m; with it 1.7 cm (equations §8).
- Speed: the original's own exponential law, v = V_m · exp(−(K_κ|C| + K_ω|ω| + K_o(·) + K_g/d_g)) with
  C the *signed* curvature integral over the look-ahead (evaluated as θ_t(s + l) − θ_t(s), in the
  spacing-independent form of :class:`~gerona.control.speed.ExpSpeedParams`), the gains of the
  controller's ``speed_law``, and the floor |v| ≥ min(``min_velocity_mps``, V_m). Unlike the original, the
  obstacle term uses the real nearest obstacle (the original used a constant 1000 m) and the goal term
  is capped like the shared law (harmless: the floor dominates near the goal). v is the speed of M.
- Command (``output``): by default the tread speeds V_{l,r} = (v_c ∓ ω (y_ICRl − y_ICRr)/2) of the
  virtual drive as a `TrackCommand` (v_c = v of M for the default offset; divided by α_{l,r} with
  ``estimate_alpha``). ``output="velocity"`` sends the `VelocityCommand` *for the base driver* that its
  nominal differential model (track width 2w) turns into exactly these tread speeds,
  ((V_l + V_r)/2, (V_r − V_l)/(2w)) — its ω is not the body's yaw rate. ``output="body"`` sends the body
  velocity (v_x, ω) of the reference point, v_x = v + ω q_y, for a base that realises body velocities with
  its own skid model; through a nominal driver it would turn only ≈ 2w/(y_ICRl − y_ICRr) as fast as
  intended (≈ 0.5 on grass), which is why it is not the default. The original published (v, ω).
- The EKF uses the measured Δt (the original: the time between wheel messages, and Ts = 0.02 s
  elsewhere), predicts at every step (the original only if a tread speed > 1e-3 m/s), reads the
  tread speeds as (left, right) (the original's array-order quirk is not reproduced), and starts its
  ICR part at the robot model's ICR set (``initial_icr="robot"``; "original" uses the original's
  x₀ = (−0.004, 0.45, −0.45)). The estimate persists across segments and paths.
- Two options beyond the thesis (REC, off by default), best used together:

  * ``tilt_compensation``: on a curve a skid-steered robot drives with its heading turned into the
    curve by β = asin(x_ICR c) (the side-slip of eq. 4.1), so with M on P′ and aligned with P′'s
    tangent the reference point is *not* on the path: a steady error ≈ −c x_ICR² remains (2.7 cm on
    R = 3 m with the grass set — the residual equations §3.7 attributes to x_ICR ≠ 0). The option
    translates by R(θ_t + β) q instead, which removes it (0.3 cm in the same run).
  * ``estimate_alpha``: eq. (4.55) has no tread factors, so on a vehicle with α < 1 (every identified
    set, 0.8–0.96) the EKF absorbs the missing speed into shifted, curvature-dependent y_ICR estimates
    and the virtual drive's speed is off by ≈ 1 − α. The option adds α_l, α_r to the EKF state (the
    model of eq. 4.3) and divides the tread commands by them. Alone, the tilt compensation makes the
    α-less estimate's error worse (it removes a partly cancelling term); with both, the grass runs of
    the conformance check settle below 2 cm instead of up to 4.1 cm.
  * ``pivot_path`` (on by default, ignored with ``tilt_compensation``): M follows the *pivot's* path
    (the segment moved by x_ICR along the held heading, ``path.pivot.pivot_segment``) with the rest of
    q, so the body holds the heading a planned footprint was checked at and the reference point stays
    on the path, as with the tilt compensation (< 1 cm on R = 3 m on grass, test_pbr); off, M on P′
    as in the thesis. Forward segments only: reversed, the pivot's path left 8.3 cm of settled lateral
    error on the conformance lemniscate (P′ stays within 5 cm), so reverse driving keeps P′.

- Reverse driving: a forward virtual drive with heading θ + π; in its frame q becomes −q (the same
  physical M), the speed of M flips sign, ω is unchanged.
- Limits: ω is clamped to ``max_angular_velocity`` (original 0.8 rad/s; default: the robot's yaw-rate
  limit); then v and ω are scaled down together until the tracks, the body speed and the emitted command
  respect the robot's limits (equations §7.6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.control.speed import FAR_M, exp_speed_factor, nearest_obstacle
from gerona.estimation import ICREstimator
from gerona.geometry import wrap_angle
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.path.pivot import pivot_segment
from gerona.robots import ICRParams, Kinematics, RobotModel, TrackCommand, VelocityCommand

_OUTPUTS = ("velocity", "track", "body")
_OFFSETS = ("centre", "printed")
_INITIAL = ("robot", "original")
#: The original's initial ICR guess (x_ICR, y_ICRl, y_ICRr) (original-framework §12.1).
ORIGINAL_INITIAL_ICR = ICRParams(-0.004, 0.45, -0.45)
#: Clamp on sin β = x_ICR c of the tilt compensation.
BETA_SIN_MAX = 0.9
#: Newton iterations (at most) and step tolerance (m) of the projection onto the translated path.
NEWTON_ITERATIONS = 5
NEWTON_TOL_M = 1e-4
#: Farther than this (m) from the robot's own projection, the last s′ is no warm start.
WARM_START_MAX_M = 2.0


@dataclass(frozen=True, slots=True)
class PBRParams:
    """Gains and options of eqs. (4.55)–(4.58) (defaults of the original, original-framework §4.13 and §12.1).

    - ``k1`` (1/m²), ``k2`` (1/m): gains of eq. (4.57).
    - ``max_angular_velocity`` (rad/s): clamp on ω (None: the robot's yaw-rate limit; original 0.8).
    - ``offset``: "centre" (q_y = (y_l + y_r)/2, default) or "printed" ((y_l − y_r)/2, the original).
    - ``curvature_feedforward``: add ω_ff (REC; False is the original).
    - ``tilt_compensation``: translate the path by R(θ_t + asin(x_ICR c)) q (REC, module docstring).
    - ``pivot_path``: translate the pivot's path instead of the reference point's (module docstring).
    - ``estimate_alpha``: estimate α_l, α_r too (REC, module docstring); ``q_alpha_ps`` (1/s) and
      ``p0_alpha`` are their process noise std per second and initial std.
    - ``min_velocity_mps``: floor on |v| (original ``~min_velocity`` 0.4), never above the desired speed.
    - ``output``: "track" (default), "velocity" (the base driver's equivalent) or "body" (module docstring).
    - ``initial_icr``: "robot" (the robot model's ICR set) or "original" (x₀ of the original).
    - ``q_xy_mps``, ``q_theta_rps``, ``q_icr_mps``: EKF process noise std per second (0.1, 5°, 0.001).
    - ``r_xy_m``, ``r_theta_rad``: EKF pose noise std (0.01 m, 1°). ``p0_icr``: initial std (m, 1).
    - ``d_min``: floor on 1 − d c_P′ and on 1 − c q_y (equations §7.3).
    - ``min_track_m``: smallest admitted y_ICRl − y_ICRr of the estimate (m).
    """

    k1: float = 1.0
    k2: float = 1.0
    max_angular_velocity: float | None = None
    offset: str = "centre"
    curvature_feedforward: bool = True
    tilt_compensation: bool = False
    pivot_path: bool = True
    estimate_alpha: bool = False
    min_velocity_mps: float = 0.4
    output: str = "track"
    initial_icr: str = "robot"
    q_xy_mps: float = 0.1
    q_theta_rps: float = math.radians(5.0)
    q_icr_mps: float = 0.001
    r_xy_m: float = 0.01
    r_theta_rad: float = math.radians(1.0)
    p0_icr: float = 1.0
    q_alpha_ps: float = 0.001
    p0_alpha: float = 0.1
    d_min: float = 0.1
    min_track_m: float = 0.05

    def __post_init__(self) -> None:
        for name in (
            "k1",
            "k2",
            "q_xy_mps",
            "q_theta_rps",
            "q_icr_mps",
            "r_xy_m",
            "r_theta_rad",
            "p0_icr",
            "q_alpha_ps",
            "p0_alpha",
        ):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0.0 < self.d_min <= 1.0:
            raise ValueError(f"d_min must be in (0, 1], got {self.d_min}")
        if not self.min_track_m > 0:
            raise ValueError(f"min_track_m must be > 0, got {self.min_track_m}")
        if not self.min_velocity_mps >= 0:
            raise ValueError(f"min_velocity_mps must be >= 0, got {self.min_velocity_mps}")
        if self.max_angular_velocity is not None and not self.max_angular_velocity > 0:
            raise ValueError(f"max_angular_velocity must be > 0, got {self.max_angular_velocity}")
        for name, choices in (("offset", _OFFSETS), ("output", _OUTPUTS), ("initial_icr", _INITIAL)):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {getattr(self, name)!r}")


@register
class PBR(Controller[PBRParams]):
    """Pentzer/Brennan/Reichard: EKF-estimated ICR + Canudas de Wit on a virtual differential drive."""

    name = "pbr"
    family = "pbr"
    supports = frozenset({Kinematics.SKID_STEER, Kinematics.DIFFERENTIAL})
    uses_icr = True
    Params = PBRParams

    def __init__(self, robot: RobotModel, params: Any | None = None, **kwargs: Any) -> None:
        super().__init__(robot, params, **kwargs)
        p: PBRParams = self.params
        assert robot.icr is not None  # set for every unicycle-like robot
        initial = robot.icr if p.initial_icr == "robot" else ORIGINAL_INITIAL_ICR
        self._estimator = ICREstimator(
            initial,
            estimate_alpha=p.estimate_alpha,
            q_alpha_ps=p.q_alpha_ps,
            p0_alpha=p.p0_alpha,
            q_xy_mps=p.q_xy_mps,
            q_theta_rps=p.q_theta_rps,
            q_icr_mps=p.q_icr_mps,
            r_xy_m=p.r_xy_m,
            r_theta_rad=p.r_theta_rad,
            p0_icr=p.p0_icr,
            min_track_m=p.min_track_m,
        )
        self._t_last: float | None = None
        self._s_prime: float | None = None
        # the pivot's path M follows and its lever x_ICR (None: the thesis's P′ on the segment itself)
        self._pivot: tuple[Path, float] | None = None

    def on_segment_start(self, segment: Path) -> None:
        self._s_prime = None
        x = self.robot.icr.x_icr if self.robot.icr is not None else 0.0
        use = self.params.pivot_path and x != 0.0 and not self.params.tilt_compensation and segment.forward
        self._pivot = (pivot_segment(segment, x), x) if use else None

    # -- the estimate ------------------------------------------------------------------------------
    @property
    def estimator(self) -> ICREstimator:
        """The online EKF (eqs. 4.55–4.56)."""
        return self._estimator

    @property
    def icr_estimate(self) -> ICRParams:
        """The current ICR estimate (x_ICR, y_ICRl, y_ICRr); α_l = α_r = 1 unless ``estimate_alpha``."""
        return self._estimator.icr

    @property
    def icr_covariance(self) -> np.ndarray:
        """Covariance (3×3, m²) of (x_ICR, y_ICRl, y_ICRr); 5×5 with α_l, α_r under ``estimate_alpha``."""
        return self._estimator.icr_covariance

    def reset_estimate(self) -> None:
        """Forget the ICR estimate: back to the initial guess (the next step re-initialises the pose)."""
        self._estimator.reset()
        self._t_last = None

    def _estimate(self, obs: Observation, dt: float) -> None:
        pose = obs.pose
        est = self._estimator
        if self._t_last is None:
            est.set_pose(pose.x, pose.y, pose.yaw)
        else:
            h = obs.t - self._t_last
            if not 0.0 < h <= 1.0:
                h = dt
            ws = obs.wheel_speeds
            if len(ws) >= 2:
                est.predict(ws[0], ws[1], h)
            est.correct(pose.x, pose.y, pose.yaw)
        self._t_last = obs.t

    # -- the law -----------------------------------------------------------------------------------
    def _project(
        self, segment: Path, mx: float, my: float, s: float, qx: float, qy: float
    ) -> tuple[float, float, float, float, float]:
        """Project M onto the translated path (Newton on the path parameter): (s, d, θ′, c′, θ_t(s)).

        The translated path is p(s) + R(θ_t(s)) q̃(s) with q̃ = R(β) q, β = asin(q_x c) when the tilt
        compensation is on (β = 0: the thesis's P′). With K = c + β′, a = 1 − K q̃_y, b = K q̃_x and
        g = √(a² + b²), its tangent is θ_t + atan2(b, a) and its curvature
        (c + (c′ q̃_x + K β′ (K|q|² − q̃_y))/g²)/g (β″ neglected).
        """
        p: PBRParams = self.params
        d_min = p.d_min
        tilt = p.tilt_compensation
        q2 = qx * qx + qy * qy
        length = segment.length
        point_at = segment.point_at
        tx, ty, db, dk = qx, qy, 0.0, 0.0
        for it in range(NEWTON_ITERATIONS):
            px, py, th, k = point_at(s)
            if tilt:
                dk = segment.curvature_derivative_at(s)
                sb = qx * k
                if abs(sb) < BETA_SIN_MAX:
                    cb = math.sqrt(1.0 - sb * sb)
                    db = qx * dk / cb  # β′
                else:
                    sb = math.copysign(BETA_SIN_MAX, sb)
                    cb = math.sqrt(1.0 - sb * sb)
                    db = 0.0
                tx, ty = cb * qx - sb * qy, sb * qx + cb * qy  # q̃ = R(β) q
            c, sn = math.cos(th), math.sin(th)
            ex = mx - (px + c * tx - sn * ty)
            ey = my - (py + sn * tx + c * ty)
            kk = k + db
            a = 1.0 - kk * ty
            if a < d_min:
                a = d_min
            b = kk * tx
            g2 = a * a + b * b
            g = math.sqrt(g2)
            ux = (c * a - sn * b) / g  # unit tangent of the translated path
            uy = (sn * a + c * b) / g
            along = ex * ux + ey * uy
            d = ux * ey - uy * ex
            step = along / (g * max(1.0 - d * kk / g, d_min))  # Newton step in s
            if abs(step) < NEWTON_TOL_M or it == NEWTON_ITERATIONS - 1:
                break
            s_new = min(max(s + step, 0.0), length)
            if s_new == s:  # at an end: the offset from the end tangent
                break
            s = s_new
        if not tilt:
            dk = segment.curvature_derivative_at(s)
        theta_p = th + math.atan2(b, a)
        c_p = (k + (dk * tx + kk * db * (kk * q2 - ty)) / g2) / g
        return s, d, theta_p, c_p, th

    def _speed(self, obs: Observation, proj: Projection, segment: Path, s: float, theta_s: float) -> float:
        """The original's exponential speed law with the signed curvature integral (module docstring)."""
        v_n = self.desired_speed_mps
        sp = self.speed_law
        v = v_n
        if sp.enabled:
            th_ahead = segment.point_at(s + sp.look_ahead_dist)[2]
            cloud = obs.obstacles
            d_o, a_o = nearest_obstacle(cloud) if len(cloud) else (FAR_M, 0.0)
            v *= exp_speed_factor(
                sp,
                curvature_integral=abs(wrap_angle(th_ahead - theta_s)),
                omega=obs.twist.omega,
                d_obstacle_m=d_o,
                bearing_obstacle_rad=a_o,
                d_goal_m=proj.distance_to_end + self._remaining_after + self.goal_beyond_m,
                reverse=not segment.forward,
            )
        return max(v, min(self.params.min_velocity_mps, v_n))

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: PBRParams = self.params
        self._estimate(obs, dt)
        st = self._estimator.state  # (X, Y, θ, y_r, y_l, x_ICR[, α_l, α_r])
        y_r, y_l, x_icr = float(st[3]), float(st[4]), float(st[5])
        a_l, a_r = (float(st[6]), float(st[7])) if p.estimate_alpha else (1.0, 1.0)
        track = y_l - y_r
        q_yc = 0.5 * (y_l + y_r)
        q_y = q_yc if p.offset == "centre" else 0.5 * track  # eq. (4.58)
        fwd = segment.forward
        sg = 1.0 if fwd else -1.0
        qvx, qvy = sg * x_icr, sg * q_y  # q in the frame of the virtual forward drive
        pose = obs.pose
        yaw_v = pose.yaw if fwd else pose.yaw + math.pi
        cv, sv = math.cos(yaw_v), math.sin(yaw_v)
        mx = pose.x + cv * qvx - sv * qvy  # M = Q + R(θ) q
        my = pose.y + sv * qvx + cv * qvy

        s0 = self._s_prime
        if s0 is None or abs(s0 - proj.s) > WARM_START_MAX_M:
            s0 = proj.s
        if self._pivot is not None:  # the pivot's path, moved by the rest of q
            segment, lever = self._pivot
            s, d, theta_p, c_p, theta_t = self._project(segment, mx, my, s0, qvx - sg * lever, qvy)
        else:
            s, d, theta_p, c_p, theta_t = self._project(segment, mx, my, s0, qvx, qvy)
        self._s_prime = s
        theta_e = wrap_angle(yaw_v - theta_p)
        v = self._speed(obs, proj, segment, s, theta_t)

        sinc = math.sin(theta_e) / theta_e if abs(theta_e) > 1e-9 else 1.0
        omega = -p.k1 * v * d * sinc - p.k2 * abs(v) * theta_e  # eq. (4.57)
        if p.curvature_feedforward:
            omega += c_p * v * math.cos(theta_e) / max(1.0 - d * c_p, p.d_min)
        lim = self.robot.limits
        w_max = p.max_angular_velocity or lim.max_yaw_rate_rps
        omega = max(-w_max, min(w_max, omega))

        # Real body frame: M moves forward at v_m = sg·v; the virtual drive's centre C = (x_ICR, q_yc)
        # at v_c = v_m + ω (q_y − q_yc); its treads at (v_c ∓ ω·track/2)/α (eq. 4.2).
        v_m = sg * v
        v_c = v_m + omega * (q_y - q_yc)
        half = 0.5 * track * omega
        v_l, v_r = (v_c - half) / a_l, (v_c + half) / a_r
        v_x = v_m + omega * q_y
        out = p.output
        if out == "track":
            cmd_a, cmd_b = v_l, v_r
        elif out == "body":
            cmd_a, cmd_b = v_x, omega
        else:  # the base driver's nominal model maps this back to (v_l, v_r)
            cmd_a, cmd_b = 0.5 * (v_l + v_r), (v_r - v_l) / self.robot.track_width_m
        # scale (v_m, ω) — hence every quantity above — down together until all limits hold
        v_max, v_rev = lim.max_speed_mps, lim.reverse_speed_mps
        checks = [(max(abs(v_l), abs(v_r)), lim.max_track_speed_mps), (v_x, v_max if v_x >= 0.0 else v_rev)]
        if out != "track":
            checks += [(cmd_a, v_max if cmd_a >= 0.0 else v_rev), (cmd_b, lim.max_yaw_rate_rps)]
        f = 1.0
        for value, limit in checks:
            if abs(value) * f > limit:
                f = limit / abs(value)
        cmd = TrackCommand(v_l * f, v_r * f) if out == "track" else VelocityCommand(cmd_a * f, cmd_b * f)
        debug = {"d": d, "theta_e": theta_e, "s_prime": s, "x_icr": x_icr, "y_icr_l": y_l, "y_icr_r": y_r}
        return ControlOutput(cmd, debug=debug)
