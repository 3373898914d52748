"""Input scaling for Ackermann and bi-steer robots (eqs. 6.12–6.17): the original gain's conformance, the
law, guards (the default conformance runs are in test_conformance.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gerona.control import make_controller, resolve
from gerona.control.input_scaling_steer import (
    AckermannInputScaling,
    BiSteerInputScaling,
    SteerInputScalingParams,
    chained_form,
)
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence, circle, straight
from gerona.robots import AckermannCommand, BiSteerCommand, Kinematics, get_preset
from gerona.testing import conformance_failures

K = Kinematics
NO_SPEED_LAW = {"enabled": False}


def test_original_gain_also_conforms_in_ideal_conditions() -> None:
    assert not conformance_failures("ackermann_inputscaling", K.ACKERMANN, "circle", params={"k": 7.0})


def test_registration_and_family() -> None:
    assert resolve("input_scaling", get_preset("ackermann")) is AckermannInputScaling
    assert resolve("input_scaling", get_preset("bi_steer")) is BiSteerInputScaling
    assert AckermannInputScaling.family == BiSteerInputScaling.family == "input_scaling"
    with pytest.raises(ConfigError):
        make_controller("2steer_inputscaling", get_preset("ackermann"))


# -- the chained form ------------------------------------------------------------------------------
@pytest.mark.parametrize("m", [1.0, 2.0])
def test_chained_form_is_exact(m: float) -> None:
    """ẋ_4 = x_3 u_1, ẋ_3 = x_2 u_1 and ẋ_2 = α_1 u_1 + φ̇/α_2 along the model (6.13), c(s) quadratic."""
    c0, ca, cb, l_m = 0.3, -0.2, 0.15, 0.34

    def curv(s: float) -> tuple[float, float, float]:
        return c0 + ca * s + 0.5 * cb * s * s, ca + cb * s, cb

    u1, phi_dot = 0.7, 0.9

    def rhs(x: tuple[float, ...]) -> tuple[float, ...]:
        s, d, th, phi = x
        c = curv(s)[0]
        D = 1.0 - d * c
        v = D * u1 / math.cos(th)  # eq. (6.15)
        return (
            v * math.cos(th) / D,
            v * math.sin(th),
            v * (m * math.tan(phi) / l_m - c * math.cos(th) / D),
            phi_dot,
        )

    def coords(x: tuple[float, ...]) -> tuple[float, float, float]:
        s, d, th, phi = x
        cf = chained_form(d, th, phi, *curv(s), l_m=l_m, m=m)
        return cf.x2, cf.x3, cf.x4

    x0 = (0.4, 0.3, 0.5, 0.2)
    f = rhs(x0)
    h = 1e-6
    plus = coords(tuple(a + h * b for a, b in zip(x0, f, strict=True)))
    minus = coords(tuple(a - h * b for a, b in zip(x0, f, strict=True)))
    x2_dot, x3_dot, x4_dot = ((p - q) / (2 * h) for p, q in zip(plus, minus, strict=True))
    cf = chained_form(x0[1], x0[2], x0[3], *curv(x0[0]), l_m=l_m, m=m)
    assert x4_dot == pytest.approx(cf.x3 * u1, rel=1e-7)
    assert x3_dot == pytest.approx(cf.x2 * u1, rel=1e-7)
    assert x2_dot == pytest.approx(cf.alpha1 * u1 + phi_dot / cf.alpha2, rel=1e-7)


def test_bi_steer_alpha2_has_the_half() -> None:
    a = chained_form(0.1, 0.2, 0.1, 0.2, 0.0, 0.0, l_m=0.34, m=1.0)
    b = chained_form(0.1, 0.2, 0.1, 0.2, 0.0, 0.0, l_m=0.34, m=2.0)
    assert b.alpha2 == pytest.approx(0.5 * a.alpha2)


# -- one step of the law ---------------------------------------------------------------------------
def _ctrl(name: str, robot: str, path: PathSequence, **params: object) -> AckermannInputScaling:
    c = make_controller(name, get_preset(robot), params, speed_law=NO_SPEED_LAW)
    c.set_desired_speed(0.6)
    c.set_path(path)
    return c


def _obs(x: float, y: float, yaw: float, steer: tuple[float, ...], vx: float = 0.0) -> Observation:
    return Observation(0.0, Pose2D(x, y, yaw), Twist2D(vx, 0.0, 0.0), steer=steer)


def test_one_step_on_a_line_by_hand() -> None:
    """c = 0, φ = 0, θ_e = 0: x_2 = x_3 = 0, α_1 = 0, α_2 = l, so φ̇ = −l k_1 u_1 d (k_1 = k³)."""
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0))
    dt, d = 0.02, 0.01
    out = c.step(_obs(1.0, d, 0.0, (0.0,)), dt)
    assert isinstance(out.command, AckermannCommand)
    rate = -0.34 * 2.5**3 * 0.6 * d
    assert out.command.steer == pytest.approx(rate * dt, rel=1e-6)
    assert out.command.v == pytest.approx(0.6)


def test_one_step_heading_term_by_hand() -> None:
    """d = 0, θ_e = 0.1, φ = 0 on a line: x_2 = 0, x_3 = tan θ, α_1 = 0, φ̇ = α_2 (−k_2 u_1 tan θ)."""
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0), max_command_lead=0.0)
    th = 0.1
    out = c.step(_obs(1.0, 0.0, th, (0.0,)), 0.02)
    u1 = 0.6 * math.cos(th)
    rate = 0.34 * math.cos(th) ** 3 * (-3 * 2.5**2 * u1 * math.tan(th))
    assert out.command.steer == pytest.approx(max(-1.7, rate) * 0.02, rel=1e-6)


def test_reverse_mirrors_the_steering() -> None:
    """Reversing along +x (facing −x) left of the path: turn the virtual heading right, i.e. φ > 0."""
    seg = Path(np.column_stack((np.linspace(0, 10, 201), np.zeros(201))), forward=False)
    c = _ctrl("ackermann_inputscaling", "ackermann", PathSequence.single(seg))
    out = c.step(_obs(1.0, 0.05, math.pi, (0.0,)), 0.02)
    assert out.command.v < 0
    assert out.command.steer > 0


def test_bi_steer_command_is_symmetric_and_reverse_swaps_axles() -> None:
    c = _ctrl("2steer_inputscaling", "bi_steer", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.05, 0.0, (0.0, 0.0)), 0.02)
    assert isinstance(out.command, BiSteerCommand)
    assert out.command.steer_front < 0
    assert out.command.steer_rear == pytest.approx(-out.command.steer_front)
    seg = Path(np.column_stack((np.linspace(0, 10, 201), np.zeros(201))), forward=False)
    c = _ctrl("2steer_inputscaling", "bi_steer", PathSequence.single(seg))
    out = c.step(_obs(1.0, 0.05, math.pi, (0.0, 0.0)), 0.02)
    assert out.command.v < 0
    assert out.command.steer_front > 0
    assert out.command.steer_rear == pytest.approx(-out.command.steer_front)


def test_rate_and_angle_limits() -> None:
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0), max_command_lead=0.0)
    out = c.step(_obs(1.0, 0.5, 0.3, (0.0,)), 0.02)  # far off: the rate saturates
    assert out.command.steer == pytest.approx(-1.7 * 0.02)
    out = c.step(_obs(1.0, 0.5, 0.3, (-0.52,)), 0.02)  # at the stop already
    assert out.command.steer == pytest.approx(-0.52)


def test_command_integrates_ahead_of_a_lagging_wheel() -> None:
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0))
    first = c.step(_obs(1.0, 0.5, 0.3, (0.0,)), 0.02).command.steer
    second = c.step(_obs(1.0, 0.5, 0.3, (0.0,)), 0.02).command.steer  # the wheel has not moved
    assert second == pytest.approx(2 * first)
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0), max_command_lead=0.0)
    c.step(_obs(1.0, 0.5, 0.3, (0.0,)), 0.02)
    assert c.step(_obs(1.0, 0.5, 0.3, (0.0,)), 0.02).command.steer == pytest.approx(first)


# -- singularity guards ----------------------------------------------------------------------------
def test_zero_u1_gives_a_finite_unchanged_steering() -> None:
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0), use_measured_speed=True)
    out = c.step(_obs(1.0, 0.3, 0.2, (0.1,), vx=0.0), 0.02)
    assert out.command.steer == pytest.approx(0.1)


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2, math.pi - 1e-9])
def test_large_heading_error_turns_towards_the_path(theta: float) -> None:
    c = _ctrl("ackermann_inputscaling", "ackermann", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.0, theta, (0.0,)), 0.02)
    assert out.command.is_finite()
    assert math.copysign(1.0, out.command.steer) == -math.copysign(1.0, theta)
    assert abs(out.command.steer) == pytest.approx(1.7 * 0.02)


def test_robot_at_the_centre_of_curvature_is_finite() -> None:
    """1 − d·c = 0: the robot sits at the centre of a circle of radius 3 m (d = 3 to the left)."""
    seq = circle(radius_m=3.0)
    c = _ctrl("ackermann_inputscaling", "ackermann", seq)
    cx, cy = seq[0].x[0] - 3.0 * math.sin(seq[0].theta[0]), seq[0].y[0] + 3.0 * math.cos(seq[0].theta[0])
    out = c.step(_obs(cx, cy, float(seq[0].theta[0]), (0.0,)), 0.02)
    assert out.command.is_finite()
    assert abs(out.command.steer) <= 0.52


@settings(max_examples=60, deadline=None)
@given(
    y=st.floats(-2.0, 2.0),
    yaw=st.floats(-math.pi, math.pi),
    steer=st.floats(-0.6, 0.6),
    vx=st.floats(-1.5, 1.5),
    forward=st.booleans(),
    bi=st.booleans(),
)
def test_always_finite_and_within_limits(
    y: float, yaw: float, steer: float, vx: float, forward: bool, bi: bool
) -> None:
    seq = circle(radius_m=2.0)
    seg = seq[0] if forward else seq[0].with_direction(False)
    robot = "bi_steer" if bi else "ackermann"
    c = _ctrl("ackermann_inputscaling", robot, PathSequence.single(seg), use_measured_speed=True)
    x0, y0 = float(seg.x[40]), float(seg.y[40])
    out = c.step(_obs(x0, y0 + y, yaw, (steer, -steer) if bi else (steer,), vx=vx), 0.02)
    cmd = out.command
    assert cmd.is_finite()
    phis = (cmd.steer_front, cmd.steer_rear) if bi else (cmd.steer,)
    assert all(abs(p) <= 0.52 + 1e-12 for p in phis)
    assert abs(cmd.v) <= 1.5


# -- parameters ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "bad",
    [
        {"k": 0.0},
        {"k": -1.0},
        {"k_backward": 0.0},
        {"factor_k1": 10.0},  # f2·f3 = 9 < f1: not Hurwitz
        {"factor_k2": 0.0},
        {"max_steering_angle": 2.0},
        {"max_steering_rate": 0.0},
        {"d_min": 0.0},
        {"theta_max": 1.6},
        {"max_command_lead": -0.1},
        {"k": math.nan},
        {"gain": 1.0},
    ],
)
def test_parameter_validation(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        make_controller("ackermann_inputscaling", get_preset("ackermann"), bad)


def test_defaults() -> None:
    p = SteerInputScalingParams()
    assert (p.k, p.factor_k1, p.factor_k2, p.factor_k3) == (2.5, 1.0, 3.0, 3.0)
    with pytest.raises(ValueError, match="k must be > 0"):
        SteerInputScalingParams(k=0.0)
