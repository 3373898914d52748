"""Stanley steering (eq. 6.21, front-axle reference) for Ackermann and bi-steer robots (the conformance
runs are in test_conformance.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gerona.control import make_controller, resolve
from gerona.control.stanley import AckermannStanley, BiSteerStanley, stanley_steering
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence, circle, straight
from gerona.robots import AckermannCommand, BiSteerCommand, Kinematics, get_preset
from gerona.testing import ideal_run, settled_error

K = Kinematics


def test_reference_point_offset_on_the_circle_is_geometric() -> None:
    """The front axle runs on the path; the rear axle R − √(R² − l²) = 1.93 cm inside it (R = 3 m)."""
    r = ideal_run("ackermann_stanley", K.ACKERMANN, "circle")
    expected = 3.0 - math.sqrt(9.0 - 0.34**2)
    assert settled_error(r) == pytest.approx(expected, abs=2e-3)


def test_registration_and_family() -> None:
    assert resolve("stanley", get_preset("ackermann")) is AckermannStanley
    assert resolve("stanley", get_preset("bi_steer")) is BiSteerStanley
    with pytest.raises(ConfigError):
        make_controller("2steer_stanley", get_preset("ackermann"))


# -- the law by hand -------------------------------------------------------------------------------
def _ctrl(name: str, robot: str, path: PathSequence, **params: object) -> AckermannStanley:
    c = make_controller(name, get_preset(robot), params, speed_law={"enabled": False})
    c.set_desired_speed(0.6)
    c.set_path(path)
    return c


def _obs(x: float, y: float, yaw: float, vx: float = 0.5) -> Observation:
    return Observation(0.0, Pose2D(x, y, yaw), Twist2D(vx, 0.0, 0.0))


def test_law_function() -> None:
    assert stanley_steering(0.2, 0.1, 0.0, 7.0, 1.0) == pytest.approx(0.1)
    assert stanley_steering(0.0, 0.0, 0.1, 7.0, 0.7) == pytest.approx(math.pi / 4)
    assert stanley_steering(math.pi - 0.1, -math.pi + 0.1, 0.0, 1.0, 1.0) == pytest.approx(-0.2)  # wrapped


def test_one_step_on_a_line_by_hand() -> None:
    """Rear axle 1 cm left, heading along the path: e = −0.01, φ = atan2(7·(−0.01), 0.5 + 0.1)."""
    c = _ctrl("ackermann_stanley", "ackermann", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.01, 0.0), 0.02)
    assert isinstance(out.command, AckermannCommand)
    assert out.command.steer == pytest.approx(math.atan2(-0.07, 0.6), rel=1e-9)
    assert out.command.v == pytest.approx(0.6)


def test_front_axle_is_the_reference() -> None:
    """Rear axle on the line, heading 0.05 rad: the front axle is l sin 0.05 left of it."""
    c = _ctrl("ackermann_stanley", "ackermann", straight(length_m=10.0), k_forward=1.0)
    out = c.step(_obs(1.0, 0.0, 0.05), 0.02)
    e = -0.34 * math.sin(0.05)
    assert out.command.steer == pytest.approx(-0.05 + math.atan2(e, 0.6), rel=1e-9)


def test_steady_state_steering_on_a_circle() -> None:
    """Front axle on a circle of R = 3 m, tangent: φ = asin(l/R), the Ackermann steady state."""
    seq = circle(radius_m=3.0)
    seg = seq[0]
    i = 100
    cx = seg.x[i] - 3.0 * math.sin(seg.theta[i])  # centre of the CCW circle
    cy = seg.y[i] + 3.0 * math.cos(seg.theta[i])
    l_m = 0.34
    r_rear = math.sqrt(9.0 - l_m**2)
    # rear axle on the inner circle, heading tangent to it, front axle on the path
    ang = math.atan2(seg.y[i] - cy, seg.x[i] - cx) - math.asin(l_m / 3.0)
    xr, yr = cx + r_rear * math.cos(ang), cy + r_rear * math.sin(ang)
    yaw = ang + math.pi / 2
    c = _ctrl("ackermann_stanley", "ackermann", seq)
    out = c.step(_obs(xr, yr, yaw), 0.02)
    assert out.command.steer == pytest.approx(math.asin(l_m / 3.0), abs=2e-3)


def test_reverse_mirrors_the_steering() -> None:
    """Reversing along +x (facing −x) left of the path: φ > 0 turns the virtual heading right."""
    seg = Path(np.column_stack((np.linspace(0, 10, 201), np.zeros(201))), forward=False)
    c = _ctrl("ackermann_stanley", "ackermann", PathSequence.single(seg))
    out = c.step(_obs(2.0, 0.05, math.pi, vx=-0.5), 0.02)
    assert out.command.v < 0
    assert out.command.steer > 0


def test_bi_steer_axles() -> None:
    c = _ctrl("2steer_stanley", "bi_steer", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.01, 0.0), 0.02)
    assert isinstance(out.command, BiSteerCommand)
    # front axle l/2 ahead, also 1 cm left; |v| = 0.5 floored at 0.3: atan2(0.6·(−0.01), 0.5)
    assert out.command.steer_front == pytest.approx(math.atan2(-0.006, 0.5), rel=1e-9)
    assert out.command.steer_rear == pytest.approx(-out.command.steer_front)
    seg = Path(np.column_stack((np.linspace(0, 10, 201), np.zeros(201))), forward=False)
    c = _ctrl("2steer_stanley", "bi_steer", PathSequence.single(seg))
    out = c.step(_obs(2.0, 0.05, math.pi, vx=-0.5), 0.02)
    assert out.command.v < 0
    assert out.command.steer_front > 0
    assert out.command.steer_rear == pytest.approx(-out.command.steer_front)


# -- guards ----------------------------------------------------------------------------------------
def test_zero_speed_is_finite_and_pre_steers() -> None:
    c = _ctrl("ackermann_stanley", "ackermann", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.2, 0.0, vx=0.0), 0.02)
    assert out.command.is_finite()
    assert out.command.steer == pytest.approx(-0.52)  # atan2(−1.4, 0.1) clamped to the robot's limit


def test_commanded_speed_option() -> None:
    c = _ctrl("ackermann_stanley", "ackermann", straight(length_m=10.0), use_commanded_speed=True, v_soft=0.0)
    out = c.step(_obs(1.0, 0.01, 0.0, vx=0.0), 0.02)
    assert out.command.steer == pytest.approx(math.atan2(-0.07, 0.6), rel=1e-9)


@pytest.mark.parametrize("yaw", [math.pi / 2, -math.pi / 2, math.pi])
def test_large_heading_error_is_clamped(yaw: float) -> None:
    c = _ctrl("ackermann_stanley", "ackermann", straight(length_m=10.0))
    out = c.step(_obs(1.0, 0.0, yaw), 0.02)
    assert out.command.is_finite()
    assert abs(out.command.steer) == pytest.approx(0.52)


@settings(max_examples=60, deadline=None)
@given(
    y=st.floats(-2.0, 2.0),
    yaw=st.floats(-math.pi, math.pi),
    vx=st.floats(-1.5, 1.5),
    forward=st.booleans(),
    name=st.sampled_from(["ackermann_stanley", "2steer_stanley"]),
)
def test_always_finite_and_within_limits(y: float, yaw: float, vx: float, forward: bool, name: str) -> None:
    seg = circle(radius_m=2.0)[0]
    seg = seg if forward else seg.with_direction(False)
    robot = "bi_steer" if name == "2steer_stanley" else "ackermann"
    c = _ctrl(name, robot, PathSequence.single(seg))
    cmd = c.step(_obs(float(seg.x[40]), float(seg.y[40]) + y, yaw, vx=vx), 0.02).command
    assert cmd.is_finite()
    phis = (cmd.steer_front, cmd.steer_rear) if robot == "bi_steer" else (cmd.steer,)
    assert all(abs(p) <= 0.52 + 1e-12 for p in phis)


# -- parameters ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "bad",
    [
        {"k_forward": 0.0},
        {"k_backward": -1.0},
        {"v_soft": -0.1},
        {"v_soft": 0.0, "v_floor": 0.0},
        {"max_steering_angle": 0.0},
        {"max_steering_angle": 1.6},
        {"k": 1.0},
    ],
)
def test_parameter_validation(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        make_controller("ackermann_stanley", get_preset("ackermann"), bad)


def test_defaults() -> None:
    a = make_controller("ackermann_stanley", get_preset("ackermann")).params
    b = make_controller("2steer_stanley", get_preset("bi_steer")).params
    assert (a.k_forward, a.k_backward) == (7.0, 7.0)
    assert (b.k_forward, b.k_backward, b.v_floor, b.max_steering_angle) == (0.6, 0.6, 0.3, 0.5236)
