"""SLP / SLPINL (thesis eqs. 4.51–4.54): the law by hand, guards, parameters (the conformance runs are in
test_conformance.py)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller, resolve
from gerona.control.slp import KinematicSLP, SLPParams
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence
from gerona.robots import Kinematics, VelocityCommand, get_preset

K = Kinematics


def test_registration() -> None:
    robot = get_preset("summit_xl")
    assert resolve("slp", robot) is KinematicSLP
    assert resolve("kinematic_SLP", robot) is KinematicSLP
    assert KinematicSLP.supports == frozenset({K.DIFFERENTIAL, K.SKID_STEER})
    assert KinematicSLP.supports_reverse and not KinematicSLP.uses_icr


def assert_cmd(cmd: object, want: object) -> None:
    assert type(cmd) is type(want)
    assert type(cmd) is type(want)
    assert tuple(cmd) == pytest.approx(tuple(want), rel=1e-9, abs=1e-12)


# -- the law by hand -------------------------------------------------------------------------------
def line(forward: bool = True, length: float = 20.0) -> PathSequence:
    xy = np.column_stack([np.linspace(0.0, length, 401), np.zeros(401)])
    return PathSequence([Path(xy, forward=forward)])


def obs_at(x: float, y: float, yaw: float, t: float = 0.0) -> Observation:
    return Observation(t=t, pose=Pose2D(x, y, yaw), twist=Twist2D(0.0, 0.0, 0.0))


def slp(params: dict | None = None, robot: str = "differential", speed: float = 1.0) -> KinematicSLP:
    ctrl = make_controller("kinematic_slp", get_preset(robot), params)
    ctrl.set_desired_speed(speed)
    return ctrl  # type: ignore[return-value]


def expected(x_e: float, y_e: float, theta_e: float, v: float, kappa: float = 0.0) -> tuple[float, float]:
    """ω and ṡ of eq. (4.53) with the default gains, written out independently."""
    ta, k1, k2, gamma = math.pi / 4, 1.0, 1.0, 1.0
    delta = -ta * math.tanh(y_e)
    s_dot = max(0.0, v * math.cos(theta_e) + k1 * x_e)
    y_e_dot = -kappa * s_dot * x_e + v * math.sin(theta_e)
    delta_dot = -ta * (1 - math.tanh(y_e) ** 2) * y_e_dot
    quot = (math.sin(theta_e) - math.sin(delta)) / (theta_e - delta)
    omega = delta_dot - gamma * y_e * v * quot - k2 * (theta_e - delta) + kappa * s_dot
    return omega, s_dot


def test_one_step_by_hand() -> None:
    ctrl = slp()
    ctrl.set_path(line())
    out = ctrl.step(obs_at(2.0, 0.5, 0.2), 0.02)
    # s starts at the orthogonal projection: x_e = 0, y_e = 0.5, θ_e = 0.2; V = 0.283 < ε, κ = 0: v = V_m
    omega, s_dot = expected(0.0, 0.5, 0.2, 1.0)
    assert out.status is ControlStatus.OKAY
    assert_cmd(out.command, VelocityCommand(1.0, omega))
    assert out.debug["V"] == pytest.approx(0.125 + (0.2 + math.pi / 4 * math.tanh(0.5)) ** 2 / 2)
    assert ctrl.virtual_s == pytest.approx(2.0 + 0.02 * s_dot)
    # the virtual point is the controller's: the next step measures x_e from it
    out = ctrl.step(obs_at(2.0, 0.5, 0.2), 0.02)
    omega, _ = expected(-0.02 * s_dot, 0.5, 0.2, 1.0)
    assert out.command.omega == pytest.approx(omega, rel=1e-3)


def test_large_error_halves_the_speed_and_s_dot_is_clamped() -> None:
    ctrl = slp({"start_at_projection": False})
    ctrl.set_path(line())
    # s = 0 while the robot is 5 m behind the start: V > ε, v = V_m/2; ṡ = v cos θ_e + k1 x_e < 0 → 0
    out = ctrl.step(obs_at(-5.0, 1.0, 0.0), 0.02)
    assert out.command.v == pytest.approx(0.5)
    omega, s_dot = expected(-5.0, 1.0, 0.0, 0.5)
    assert s_dot == 0.0
    assert out.command.omega == pytest.approx(omega)
    assert ctrl.virtual_s == 0.0


def test_speed_law_on_a_curve_and_the_floor() -> None:
    r = 4.0
    t = np.linspace(0, math.pi, 400)
    arc = PathSequence([Path(np.column_stack([r * np.sin(t), r * (1 - np.cos(t))]))])
    ctrl = slp()
    ctrl.set_path(arc)
    out = ctrl.step(obs_at(0.0, 0.0, 0.0), 0.02)
    assert out.command.v == pytest.approx(1.0 / (1.0 + 0.2 / r), rel=1e-3)  # eq. (4.54)
    # the original's min_velocity floor, and the exponential factor when asked for
    ctrl = slp({"exp_speed": True, "min_velocity_mps": 0.9})
    ctrl.set_path(arc)
    assert ctrl.step(obs_at(0.0, 0.0, 0.0), 0.02).command.v == pytest.approx(0.9)
    ctrl = slp({"exp_speed": True, "min_velocity_mps": 0.0})
    ctrl.set_path(arc)
    v = ctrl.step(obs_at(0.0, 0.0, 0.0), 0.02).command.v
    assert 0.0 < v < 1.0 / (1.0 + 0.2 / r) - 0.05


def test_reverse_is_the_mirrored_forward_robot() -> None:
    fwd, rev = slp(), slp()
    fwd.set_path(line(True))
    rev.set_path(line(False))
    a = fwd.step(obs_at(2.0, 0.3, 0.1), 0.02).command
    b = rev.step(obs_at(2.0, 0.3, 0.1 + math.pi), 0.02).command
    assert b.v == pytest.approx(-a.v) and b.omega == pytest.approx(a.omega)


def test_virtual_point_reset_per_segment_and_never_past_the_end() -> None:
    xy = np.column_stack([np.linspace(0.0, 2.0, 41), np.zeros(41)])
    seq = PathSequence([Path(xy), Path(xy[::-1].copy(), forward=False)])
    ctrl = slp()
    ctrl.set_path(seq)
    ctrl.step(obs_at(1.0, 0.0, 0.0), 1.0)
    assert ctrl.virtual_s == pytest.approx(2.0)  # ṡ·dt = 2 m would pass the end: clamped
    ctrl.step(obs_at(1.985, 0.0, 0.0), 0.02)  # within the cusp's end tolerance (2 cm): next segment
    assert ctrl.segment_index == 1
    assert ctrl.virtual_s == pytest.approx(0.015 + 0.02 * 1.0, abs=1e-3)  # restarted at the projection


# -- singularities and limits ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("y", "yaw"),
    [
        (0.0, 0.0),  # on the path: θ_e − δ = 0
        (0.5, -math.pi / 4 * math.tanh(0.5)),  # θ_e = δ exactly: the quotient's limit cos δ
        (0.3, math.pi),  # facing backwards
        (0.3, math.pi / 2),
        (-2.0, -math.pi / 2),
    ],
)
def test_guards_give_finite_commands(y: float, yaw: float) -> None:
    ctrl = slp()
    ctrl.set_path(line())
    for dt in (0.02, 0.0):
        out = ctrl.step(obs_at(3.0, y, yaw), dt)
        assert out.command.is_finite() and out.status is ControlStatus.OKAY
    if y == 0.5:
        delta = -math.pi / 4 * math.tanh(0.5)
        v = 1.0
        # ω = δ̇ − γ y_e v cos δ (θ_e − δ = 0)
        delta_dot = -math.pi / 4 * (1 - math.tanh(0.5) ** 2) * v * math.sin(delta)
        out = slp()
        out.set_path(line())
        cmd = out.step(obs_at(3.0, 0.5, delta), 0.02).command
        assert cmd.omega == pytest.approx(delta_dot - 0.5 * v * math.cos(delta))


def test_limits_scale_v_and_omega_together() -> None:
    robot = get_preset("differential")
    ctrl = slp(speed=1.2)
    ctrl.set_path(line())
    cmd = ctrl.step(obs_at(3.0, 1.0, 1.2), 0.02).command  # a hard turn back
    lim = robot.limits
    assert abs(cmd.omega) <= lim.max_yaw_rate_rps + 1e-9
    w = robot.half_track_m
    assert max(abs(cmd.v - w * cmd.omega), abs(cmd.v + w * cmd.omega)) <= lim.max_track_speed_mps + 1e-9
    ctrl = slp({"max_angular_velocity": 0.8})
    ctrl.set_path(line())
    assert abs(ctrl.step(obs_at(3.0, 1.0, 1.2), 0.02).command.omega) <= 0.8 + 1e-12


@pytest.mark.parametrize(
    ("field", "value"),
    [("k1", 0.0), ("k2", -1.0), ("gamma", 0.0), ("theta_a", math.pi / 2), ("epsilon", 0.0), ("b", -0.1)],
)
def test_parameter_validation(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        SLPParams(**{field: value})
    with pytest.raises(ConfigError, match=field):
        make_controller("kinematic_slp", get_preset("differential"), {field: value})


def test_unknown_parameter_and_kinematics_are_refused() -> None:
    with pytest.raises(ConfigError, match="unknown"):
        make_controller("kinematic_slp", get_preset("differential"), {"k3": 1.0})
    with pytest.raises(ConfigError):
        make_controller("kinematic_slp", get_preset("ackermann"))
