"""HBZ path following for skid-steered and differential robots (thesis ch. 4, eqs. 4.12–4.33).

Registered as the original's ``kinematic_hbz`` (family ``hbz``). The law works on a *virtual* point
P = p(s) that the controller owns (eq. 4.15's ṡ row), not on the orthogonal projection:

- errors at P (eq. 4.12): (x_e, y_e) = R(θ_t)ᵀ(q − p(s)), θ_e = wrap(θ − θ_t);
- transient ψ(y_e) = −θ_a tanh(k_ψ y_e) (equations §3.3, AMB), u = wrap(θ_e − ψ);
- the lateral law (4.15) with K(u) = sgn(sin u)/max(cos u, c_min) (equations §7.2), solved explicitly for
  the yaw rate: ω = N/(1 − D_ω), falling back to the measured yaw rate on the right-hand side when
  |1 − D_ω| < ``loop_min``; ψ̇ is analytic (a·ẏ_e, plus the feed-forward's rate below);
- ṡ = v_x cos θ_e + x_ICR ω sin θ_e + γ x_e, clamped at ṡ ≥ 0; s never passes the segment end and is
  re-initialised on every segment (the original forgets this, original-framework §4.10 quirk);
- speed: HBZ's saturation-aware scheme (4.33) with V_m = v_n (as the original) and the Lyapunov value in
  the original's printed form ½(x_e² + y_e² + |sin u|/σ) for the ε threshold — (4.33) alone, as the thesis
  defines HBZ (§4.5; §5.3 multiplies only the obstacle factor (5.2) on top). The original multiplies the
  exponential factor (3.10) of its common speed law (``exp_speed=True``), but the thesis's runs set that
  law's gains to zero in the original's launch file (k_curv = k_w = k_o = 0, k_g = 0.05, reference spec
  §9.4), so the factor was ≈ 1 there; with the law's default gains it makes HBZ drive 30–40 % slower than
  the thesis (measured: vinyl lemniscate at v_n = 2 m/s 0.88 m/s instead of 1.38 m/s, thesis 1.34–1.45).
  Its goal term (3.8) alone stays (``goal_speed``): the robot brakes in the last metres before the goal
  (the goal beyond a local path, ``set_goal_beyond``), which the launch file's k_g = 0.05 also did.

Choices, where thesis and original differ or are silent:

- The Lyapunov function is the corrected V = ½(x_e² + y_e²) + |sin u|/σ (equations §3.3, FIX), for which
  (4.15) gives V̇ = −γx_e² − (ζ/σ)u² (4.16); only the speed threshold uses the printed form.
- Side-slip feed-forward (equations §3.3, REC; ``slip_feedforward=True`` by default): on a curve with x_ICR ≠
  0 the body must keep sin θ_e = x_ICR c, which the thesis's ψ turns into a lateral offset outside the curve
  (Prop. 1 note: ≈ 7 cm at R = 5 m, ≈ 12 cm at R = 3 m with the grass model). ψ gains the term
  asin(clamp(x_ICR c, ±0.9)) and ψ̇ its rate x_ICR c′ ṡ/√(1 − (x_ICR c)²).
  ``slip_feedforward=False`` is the thesis's / original's law. By default (``slip_preview``) c is the
  preview curvature K of `gerona.path.pivot` (the curvature ahead averaged over the lever x_ICR) and c′
  its rate (K − κ)/x_ICR: the offset that solves sin θ_e = x_ICR(κ + θ_e′) where the curvature changes, so
  the body anticipates a bend instead of turning once it has begun (measured: the RMP 440's centre 0.66 m
  off an S-bend of κ = ±0.5 1/m at 1 m/s on the local κ, 0.04 m on K).
- K(u) uses a positive floor on cos u (the sign-preserving clamp diverges for |u| > π/2, equations §8), and
  while cos u < c_min the speed takes the slow "V ≥ ε" branch of (4.33).
- The law's (v_x, ω) is the body velocity of the controller's ICR model. By default the output is the
  ``VelocityCommand`` whose tread speeds under the base driver's *nominal* differential model equal the
  ICR model's tread speeds (4.2) for (v_x, ω), so that the robot executes (v_x, ω) when the model holds
  (``velocity_from_icr``; False sends the law's (v_x, ω) unchanged, as the original's ``cmd_vel``: with
  the grass model the Summit XL's nominal driver then realises only ≈ 0.48 of the commanded yaw rate, and
  the feedback leaves 7–10 cm on the ideal R = 3 m circle). ``command_tracks=True`` outputs the
  ICR-model tread speeds (4.2) as a ``TrackCommand`` instead, as the thesis's robot was commanded.
  Either way (v_x, ω) are scaled down *together* until the commanded tread speeds lie within the track
  limit (equations §7.6) and the body command within the base's speed and yaw-rate limits; ω is first
  clamped to ``max_angular_velocity``. ṡ is evaluated with the (v_x, ω) finally commanded.
- Reverse driving (the original: θ_e + π, negated speed) treats the robot as a forward vehicle with
  heading θ + π. Its body frame is the real one turned by π, so its ICR model is the mirrored one:
  x_ICR' = −x_ICR, y_ICRl' = −y_ICRr, y_ICRr' = −y_ICRl, α_l' = α_r, α_r' = α_l (its left tread is the
  real right tread, driven backwards). ψ's sgn(v_x) is the driving direction of that virtual vehicle,
  i.e. +1.
- The virtual point starts at the orthogonal projection when a segment begins (the original starts at
  the first sample), so a robot that starts part-way along a segment does not chase its start.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.control.speed import goal_factor, hbz_speed
from gerona.errors import ConfigError, ModelError
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.path.pivot import preview_curvature, preview_rate
from gerona.robots import ICRParams, Kinematics, RobotModel, TrackCommand, VelocityCommand

_ICR_FIELDS = ("x_icr", "y_icr_l", "y_icr_r", "alpha_l", "alpha_r")


@dataclass(frozen=True, slots=True)
class HBZParams:
    """Parameters of the kinematic HBZ law (defaults: the thesis's Summit XL experiments, §4.9.1).

    - ``gamma`` (γ, the original's k1, 1/s): gain of the virtual point, ṡ row of eq. (4.15); thesis 8.
    - ``zeta`` (ζ, k2, 1/(rad·s)): heading gain of eq. (4.15); thesis 40.
    - ``sigma`` (σ, the original's lambda, –): weight of the |sin u| term of eq. (4.13); thesis 1.
    - ``theta_a`` (θ_a, rad, in (0, π/2)): approach angle of ψ; original π/4.
    - ``k_psi`` (k_ψ, 1/m): slope of ψ; original 1.
    - ``eps`` (ε of eq. 4.33, eps_V of equations §3.5, –): Lyapunov threshold of the speed scheme; 0.5.
    - ``x_icr``, ``y_icr_l``, ``y_icr_r`` (m), ``alpha_l``, ``alpha_r`` (–): the controller's ICR model
      (eqs. 4.1–4.3); None takes the robot's (``RobotModel.icr``).
    - ``slip_feedforward``: the side-slip feed-forward in ψ (equations §3.3, REC); False = thesis / original.
    - ``slip_ff_max`` (–): clamp on x_ICR·c inside its asin (equations §3.3: 0.9).
    - ``slip_preview``: the feed-forward holds asin(x_ICR·K) with K the preview curvature of
      `gerona.path.pivot` (the curvature ahead averaged over the lever x_ICR: the exact offset where κ
      changes, not in the thesis); False: the local curvature asin(x_ICR·κ) (equations §3.3, REC).
    - ``cos_min`` (c_min, –): positive floor on cos u in K(u) (equations §7.2: ≈ 0.2).
    - ``turn_hold_rad`` (rad): beyond this |u| the robot points almost backwards and K(u) would flip sign
      at u = ±π every cycle (a slow base then chatters between full left and full right turns and drifts
      off); the turn direction chosen on entering is held until |u| < π/2 (hysteresis, not in the thesis).
    - ``loop_min`` (–): below this |1 − D_ω| the explicit ω falls back to the measured yaw rate (0.2).
    - ``exp_speed``: multiply the speed of (4.33) by the exponential factor (3.10), as the original's code
      (default False: the thesis's HBZ, module doc).
    - ``goal_speed``: without ``exp_speed``, multiply by the goal factor (3.8) of the speed law alone.
    - ``max_angular_velocity`` (rad/s): clamp on ω; None = the robot's yaw-rate limit (original 0.8).
    - ``velocity_from_icr``: the ``VelocityCommand`` realises the ICR model's tread speeds through the
      base's nominal model (module doc); False sends the law's (v_x, ω) unchanged.
    - ``command_tracks``: output a ``TrackCommand`` of the ICR model's tread speeds, eq. (4.2).
    """

    gamma: float = 8.0
    zeta: float = 40.0
    sigma: float = 1.0
    theta_a: float = math.pi / 4.0
    k_psi: float = 1.0
    eps: float = 0.5
    x_icr: float | None = None
    y_icr_l: float | None = None
    y_icr_r: float | None = None
    alpha_l: float | None = None
    alpha_r: float | None = None
    slip_feedforward: bool = True
    slip_ff_max: float = 0.9
    slip_preview: bool = True
    cos_min: float = 0.2
    turn_hold_rad: float = 2.6
    loop_min: float = 0.2
    exp_speed: bool = False
    goal_speed: bool = True
    max_angular_velocity: float | None = None
    velocity_from_icr: bool = True
    command_tracks: bool = False

    def __post_init__(self) -> None:
        for name in ("gamma", "zeta", "sigma", "k_psi", "eps"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0.0 < self.theta_a < math.pi / 2.0:
            raise ValueError(f"theta_a must be in (0, pi/2) rad, got {self.theta_a}")
        for name in ("slip_ff_max", "cos_min", "loop_min"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise ValueError(f"{name} must be in (0, 1), got {v}")
        if self.max_angular_velocity is not None and not self.max_angular_velocity > 0:
            raise ValueError(f"max_angular_velocity must be > 0, got {self.max_angular_velocity}")
        if self.y_icr_l is not None and not self.y_icr_l > 0:
            raise ValueError(f"y_icr_l must be > 0 m (left tread ICR, thesis §1), got {self.y_icr_l}")
        if self.y_icr_r is not None and not self.y_icr_r < 0:
            raise ValueError(f"y_icr_r must be < 0 m (right tread ICR, thesis §1), got {self.y_icr_r}")
        for name in ("alpha_l", "alpha_r"):
            v = getattr(self, name)
            if v is not None and not 0.0 < v <= 1.5:
                raise ValueError(f"{name} must be in (0, 1.5], got {v}")


# -- the law's building blocks (module functions: shared with the dynamic extension and unit-tested) --
def controller_icr(robot: RobotModel, params: Any) -> ICRParams:
    """The controller's ICR model: the robot's, with any of the params' ICR fields overriding it."""
    base = robot.icr if robot.icr is not None else ICRParams.differential(robot.half_track_m)
    vals = [getattr(base, f) if getattr(params, f) is None else getattr(params, f) for f in _ICR_FIELDS]
    try:
        return ICRParams(*vals)
    except ModelError as exc:
        raise ConfigError(f"ICR parameters: {exc}") from None


def mirrored_icr(icr: ICRParams) -> ICRParams:
    """The ICR model of the virtual forward vehicle used when reversing (body frame turned by π)."""
    return ICRParams(-icr.x_icr, -icr.y_icr_r, -icr.y_icr_l, icr.alpha_r, icr.alpha_l)


def k_of_u(u: float, cos_min: float) -> float:
    """K(u) = |sin u|/(sin u cos u) = sgn(sin u)/cos u with a positive floor on cos u (equations §7.2).

    K(0) = 0 (sgn(0) = 0): the quotient is never formed, so u = 0 gives no NaN (the original's bug).
    """
    su = math.sin(u)
    if su == 0.0:
        return 0.0
    return math.copysign(1.0, su) / max(math.cos(u), cos_min)


def transient(p: HBZParams, y_e: float, x_icr: float, c: float, dc: float) -> tuple[float, float, float]:
    """ψ and its partial rates: returns (ψ rad, a = ∂ψ/∂y_e rad/m, b = ∂ψ/∂s rad/m).

    ψ = −θ_a tanh(k_ψ y_e) (equations §3.3) for the forward (virtual) vehicle, plus the side-slip
    feed-forward asin(clamp(x_ICR c)) when enabled (REC); ψ̇ = a ẏ_e + b ṡ.
    """
    th = math.tanh(p.k_psi * y_e)
    psi = -p.theta_a * th
    a = -p.theta_a * p.k_psi * (1.0 - th * th)
    b = 0.0
    if p.slip_feedforward:
        q = x_icr * c
        if abs(q) < p.slip_ff_max:
            psi += math.asin(q)
            b = x_icr * dc / math.sqrt(1.0 - q * q)
        else:  # clamped: constant, no rate
            psi += math.copysign(math.asin(p.slip_ff_max), q)
    return psi, a, b


def hbz_yaw_rate(
    p: HBZParams,
    *,
    v: float,
    x_e: float,
    y_e: float,
    theta_e: float,
    c: float,
    u: float,
    k_u: float,
    a: float,
    b: float,
    x_icr: float,
    omega_m: float,
) -> tuple[float, float, bool]:
    """The yaw rate of eq. (4.15), ω = θ̇_e + c ṡ, solved explicitly (equations §3.3).

    Returns (ω rad/s, ṡ m/s ≥ 0, fallback) where ``fallback`` says that |1 − D_ω| < ``loop_min`` and the
    measured yaw rate ``omega_m`` was used on the right-hand side (as the original does everywhere).
    If ṡ would be negative it is clamped to 0 and ω is solved again without the ṡ terms.
    """
    ct, st = math.cos(theta_e), math.sin(theta_e)
    s0 = v * ct + p.gamma * x_e  # ṡ = S0 + S1 ω
    s1 = x_icr * st
    y0 = v * st - c * x_e * s0  # ẏ_e = Y0 + Y1 ω (eq. 4.12)
    y1 = -x_icr * ct - c * x_e * s1
    t = k_u * (-p.sigma * y_e * v * st - p.zeta * u * u)
    k_w = k_u * p.sigma * y_e * x_icr * ct  # the ω term inside K(u)(…)
    n = a * y0 + b * s0 + t + c * s0
    d = a * y1 + b * s1 + k_w + c * s1
    den = 1.0 - d
    fallback = den < p.loop_min  # also for a loop gain > 1 (den < 0)
    omega = n + d * omega_m if fallback else n / den
    s_dot = s0 + s1 * omega
    if s_dot < 0.0:  # the virtual point never runs backwards: ṡ = 0 drops every ṡ term
        n = a * v * st + t
        d = -a * x_icr * ct + k_w
        den = 1.0 - d
        fallback = den < p.loop_min  # also for a loop gain > 1 (den < 0)
        omega = n + d * omega_m if fallback else n / den
        s_dot = 0.0
    return omega, s_dot, fallback


def lyapunov_printed(x_e: float, y_e: float, u: float, sigma: float) -> float:
    """V as the original evaluates it for the ε threshold of (4.33): ½(x_e² + y_e² + |sin u|/σ)."""
    return 0.5 * (x_e * x_e + y_e * y_e + abs(math.sin(u)) / sigma)


#: One step's errors at the virtual point (eq. 4.12) and law terms, see `_HBZBase._terms`: (x_e, y_e, θ_e,
#: c, c′, ICR model, a, b, u, K(u), V printed) — a plain tuple: it is built on every control cycle.
_Terms = tuple[float, float, float, float, float, ICRParams, float, float, float, float, float]


def _samples(segment: Path, x_icr: float, preview: bool) -> tuple[Any, ...]:
    """The segment's samples as plain lists (s, x, y, unwrapped θ, κ, κ′) for the scalar per-step lookup,
    and the side-slip feed-forward's curvature and its rate: the preview curvature K, K′ of
    `gerona.path.pivot` for the ICR ``x_icr`` if ``preview``, else κ, κ′."""
    if preview:
        k_ff = preview_curvature(segment.s, segment.kappa, x_icr)
        dk_ff = preview_rate(segment.kappa, k_ff, x_icr)
    else:
        k_ff, dk_ff = segment.kappa, segment.dkappa
    return (
        segment,
        segment.s.tolist(),
        segment.x.tolist(),
        segment.y.tolist(),
        segment.theta.tolist(),
        segment.kappa.tolist(),
        segment.dkappa.tolist(),
        k_ff.tolist(),
        dk_ff.tolist(),
    )


class _HBZBase(Controller[HBZParams]):
    """Shared state and helpers of the kinematic and dynamic HBZ controllers."""

    supports = frozenset({Kinematics.SKID_STEER, Kinematics.DIFFERENTIAL})
    uses_icr = True

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        self.icr = controller_icr(robot, self.params)
        self._icr_rev = mirrored_icr(self.icr)
        lim = robot.limits
        w_max = self.params.max_angular_velocity
        self._w_max = lim.max_yaw_rate_rps if w_max is None else min(w_max, lim.max_yaw_rate_rps)
        self._s: float | None = None
        self._samples: tuple[Any, ...] | None = None
        self._turn_hold = 0.0  # ±1 while a turn-around direction is held (see HBZParams.turn_hold_rad)
        self._ff = (0.0, 0.0)  # the feed-forward's curvature and rate at the virtual point (see _samples)

    @property
    def s(self) -> float | None:
        """Arc length (m) of the virtual point on the active segment (None before its first step)."""
        return self._s

    def on_segment_start(self, segment: Path) -> None:
        self._s = None  # re-initialised at the projection on the first step of the segment
        self._turn_hold = 0.0

    def _held_u(self, u: float) -> float:
        """u with the turn-around hysteresis of ``turn_hold_rad``: while held, u keeps its side of ±π."""
        au = abs(u)
        if self._turn_hold == 0.0:
            if au > self.params.turn_hold_rad:
                self._turn_hold = 1.0 if u >= 0.0 else -1.0
            return u
        if au < 0.5 * math.pi:
            self._turn_hold = 0.0
            return u
        if (u >= 0.0) != (self._turn_hold > 0.0):  # crossed ±π: stay on the held side
            return u + 2.0 * math.pi if u < 0.0 else u - 2.0 * math.pi
        return u

    def _k(self, u: float) -> float:
        """K(u) of eq. (4.15) (floored, `k_of_u`), its sign held during a turn-around."""
        if self._turn_hold != 0.0:
            return self._turn_hold / max(math.cos(u), self.params.cos_min)
        return k_of_u(u, self.params.cos_min)

    def _errors(
        self, obs: Observation, proj: Projection, segment: Path
    ) -> tuple[float, float, float, float, float, ICRParams]:
        """(x_e, y_e, θ_e, c, c′) at the virtual point for the (virtual forward) vehicle, and its ICR."""
        if self._s is None:
            self._s = proj.s
        fwd = segment.forward
        icr = self.icr if fwd else self._icr_rev
        if self._samples is None or self._samples[0] is not segment:
            self._samples = _samples(segment, icr.x_icr, self.params.slip_preview)
        _, s_list, xs, ys, ths, ks, dks, kf, dkf = self._samples
        s = self._s
        # one bisection for position, tangent, curvature and its derivative (linear between samples)
        i = bisect.bisect_right(s_list, s) - 1
        i = 0 if i < 0 else (len(s_list) - 2 if i > len(s_list) - 2 else i)
        t = (s - s_list[i]) / (s_list[i + 1] - s_list[i])
        px = xs[i] + t * (xs[i + 1] - xs[i])
        py = ys[i] + t * (ys[i + 1] - ys[i])
        theta_t = ths[i] + t * (ths[i + 1] - ths[i])
        c = ks[i] + t * (ks[i + 1] - ks[i])
        dc = dks[i] + t * (dks[i + 1] - dks[i])
        self._ff = (kf[i] + t * (kf[i + 1] - kf[i]), dkf[i] + t * (dkf[i + 1] - dkf[i]))
        pose = obs.pose
        ct, st = math.cos(theta_t), math.sin(theta_t)
        dx, dy = pose.x - px, pose.y - py
        x_e = ct * dx + st * dy
        y_e = ct * dy - st * dx
        e = pose.yaw - theta_t if fwd else pose.yaw + math.pi - theta_t
        theta_e = math.atan2(math.sin(e), math.cos(e))
        return x_e, y_e, theta_e, c, dc, icr

    def _advance(self, s_dot: float, dt: float, length: float) -> None:
        """s ← min(s + ṡ·dt, L) (ṡ ≥ 0 already)."""
        if dt > 0.0 and math.isfinite(dt):
            assert self._s is not None
            self._s = min(self._s + s_dot * dt, length)

    def _limit(self, v: float, omega: float, fwd: bool, icr: ICRParams) -> tuple[Any, float, float]:
        """The output command for the virtual vehicle's (v ≥ 0, ω), within every limit.

        Returns (command, v, ω) with (v, ω) scaled as the command was (module doc: ω clamp, then a common
        factor that keeps the curvature and brings the commanded tread speeds and the base command
        within the robot's limits, equations §7.6).
        """
        p = self.params
        lim = self.robot.limits
        w_max = self._w_max
        if omega > w_max:
            omega = w_max
        elif omega < -w_max:
            omega = -w_max
        # tread speeds of the ICR model, eq. (4.2), then in the real vehicle's frame
        vl = (v - icr.y_icr_l * omega) / icr.alpha_l
        vr = (v - icr.y_icr_r * omega) / icr.alpha_r
        if not fwd:
            vl, vr = -vr, -vl
        vm = lim.max_track_speed_mps
        if p.command_tracks:
            m = abs(vl) if abs(vl) > abs(vr) else abs(vr)
            f = vm / m if m > vm else 1.0
            return TrackCommand(vl * f, vr * f), v * f, omega * f
        w = self.robot.half_track_m
        if p.velocity_from_icr:
            v_o, w_o = 0.5 * (vl + vr), (vr - vl) / (2.0 * w)
        else:
            v_o, w_o = (v if fwd else -v), omega
        m = abs(v_o) + w * abs(w_o)  # the larger nominal tread speed, v ± w·ω
        f = vm / m if m > vm else 1.0
        v_lim = lim.max_speed_mps if v_o >= 0.0 else lim.reverse_speed_mps
        if abs(v_o) * f > v_lim:
            f = v_lim / abs(v_o)
        if abs(w_o) * f > lim.max_yaw_rate_rps:
            f = lim.max_yaw_rate_rps / abs(w_o)
        return VelocityCommand(v_o * f, w_o * f), v * f, omega * f

    def _terms(self, obs: Observation, proj: Projection, segment: Path) -> _Terms:
        """The errors at the virtual point (eq. 4.12) and the law's terms: ψ's rates (a, b), u (held), K(u)
        and the printed Lyapunov value — the common head of every HBZ variant's step."""
        p = self.params
        x_e, y_e, theta_e, c, dc, icr = self._errors(obs, proj, segment)
        psi, a, b = transient(p, y_e, icr.x_icr, *self._ff)
        u = self._held_u(math.atan2(math.sin(theta_e - psi), math.cos(theta_e - psi)))
        k_u = self._k(u)
        lyap = lyapunov_printed(x_e, y_e, u, p.sigma)
        return x_e, y_e, theta_e, c, dc, icr, a, b, u, k_u, lyap

    def _scheme_speed(
        self,
        obs: Observation,
        proj: Projection,
        segment: Path,
        v_max: float,
        lyap: float,
        c: float,
        icr: ICRParams,
        u: float,
        slow: bool = False,
        cap: float = math.inf,
    ) -> float:
        """HBZ's speed scheme (4.33) with V_m = ``v_max`` for the Lyapunov value ``lyap``, the curvature c
        and the ICR model, at most ``cap``, times the factor (3.10) if ``exp_speed`` (else its goal term (3.8)
        if ``goal_speed``). The slow large-error
        branch is taken while cos u < c_min (pointing away from the path, equations §7.2) or when ``slow``."""
        p = self.params
        if slow or math.cos(u) < p.cos_min:
            lyap = math.inf
        v = hbz_speed(
            v_max=v_max,
            lyapunov=lyap,
            eps=p.eps,
            omega=obs.twist.omega,
            curvature=c,
            x_icr=icr.x_icr,
            y_icr_l=icr.y_icr_l,
            y_icr_r=icr.y_icr_r,
            alpha_l=icr.alpha_l,
            alpha_r=icr.alpha_r,
        )
        if cap < v:
            v = cap
        if p.exp_speed:
            v *= self.speed_factor(obs, proj, segment)
        elif p.goal_speed and not self.target_tracking:  # a person, not a goal, ends HBZ-TT's path
            d_goal = proj.distance_to_end + self._remaining_after + self.goal_beyond_m
            v *= goal_factor(self.speed_law, d_goal)
        return v

    def _steer(
        self, obs: Observation, segment: Path, dt: float, t: _Terms, v: float
    ) -> tuple[Any, dict[str, float]]:
        """The kinematic law's output stage at speed v: ω of (4.15), the limits, ṡ with the velocities
        finally commanded and the virtual point's advance. Returns (command, debug values)."""
        p = self.params
        x_e, y_e, theta_e, c, _, icr, a, b, u, k_u, _ = t
        x_icr = icr.x_icr
        omega, _, fallback = hbz_yaw_rate(
            p,
            v=v,
            x_e=x_e,
            y_e=y_e,
            theta_e=theta_e,
            c=c,
            u=u,
            k_u=k_u,
            a=a,
            b=b,
            x_icr=x_icr,
            omega_m=obs.twist.omega,
        )
        cmd, v, omega = self._limit(v, omega, segment.forward, icr)
        # ṡ with the velocities actually commanded (after the limits)
        s_dot = max(0.0, v * math.cos(theta_e) + x_icr * omega * math.sin(theta_e) + p.gamma * x_e)
        debug = self._debug(t, v, omega)
        debug["fallback"] = float(fallback)
        self._advance(s_dot, dt, segment.length)
        return cmd, debug

    def _debug(self, t: _Terms, v: float, omega: float) -> dict[str, float]:
        """The debug values every HBZ variant reports (s: the virtual point before this step's advance)."""
        s = self._s
        x_e, y_e, theta_e, _, _, _, _, _, u, _, lyap = t
        return {
            "x_e": x_e,
            "y_e": y_e,
            "theta_e": theta_e,
            "u": u,
            "V": lyap,
            "s": s if s is not None else 0.0,
            "v": v,
            "omega": omega,
        }


@register
class KinematicHBZ(_HBZBase):
    """The kinematic HBZ controller: lateral law (4.15) with the speed scheme (4.33)."""

    name = "kinematic_hbz"
    family = "hbz"
    Params = HBZParams

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        t = self._terms(obs, proj, segment)
        _, _, _, c, _, icr, _, _, u, _, lyap = t
        v = self._scheme_speed(obs, proj, segment, self.desired_speed_mps, lyap, c, icr, u)
        cmd, debug = self._steer(obs, segment, dt, t, v)
        return ControlOutput(cmd, debug=debug)
