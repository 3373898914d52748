"""PBR (thesis eqs. 4.55–4.58): the online ICR estimate, the law by hand, guards (the default conformance
runs are in test_conformance.py)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller, resolve
from gerona.control.pbr import PBR, PBRParams
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence, generators
from gerona.robots import (
    SUMMIT_XL_ICR,
    ICRParams,
    Kinematics,
    RobotModel,
    TrackCommand,
    VelocityCommand,
    get_preset,
)
from gerona.sim.components import Terrain
from gerona.sim.metrics import ErrorTracker
from gerona.sim.simulator import Simulator
from gerona.testing import conformance_failures

K = Kinematics
GRASS = SUMMIT_XL_ICR["grass"]
#: The grass set with α = 1: a vehicle that PBR's α-free model (eq. 4.55) describes exactly.
GRASS_A1 = ICRParams(GRASS.x_icr, GRASS.y_icr_l, GRASS.y_icr_r, 1.0, 1.0)


def test_registration() -> None:
    robot = get_preset("summit_xl")
    assert resolve("pbr", robot) is PBR and resolve("PBR", get_preset("differential")) is PBR
    assert PBR.supports == frozenset({K.DIFFERENTIAL, K.SKID_STEER})
    assert PBR.supports_reverse and PBR.uses_icr


# -- closed loops on a vehicle built here ------------------------------------------------------------
def alpha1_summit() -> RobotModel:
    """A Summit XL whose controller model is the differential guess and whose true ICR is GRASS_A1."""
    base = get_preset("summit_xl")
    return base.with_overrides(icr=ICRParams.differential(base.half_track_m), icr_by_terrain={"a1": GRASS_A1})


def run(robot: RobotModel, terrain: str, path: PathSequence, params: dict, speed: float = 1.0):  # type: ignore[no-untyped-def]
    """Closed loop with the simulator: (controller, max |lateral error| after 8 m, final status)."""
    ctrl = make_controller("pbr", robot, params)
    ctrl.set_desired_speed(speed)
    ctrl.set_path(path)
    sim = Simulator(robot, terrain=Terrain(terrain))
    obs = sim.reset(pose=path.start_pose())
    tracker = ErrorTracker(path)
    worst = 0.0
    for _ in range(20000):
        out = ctrl.step(obs, sim.control_dt)
        if out.status is not ControlStatus.OKAY:
            break
        obs = sim.step(out.command)
        err = tracker.update(sim.vehicle.x, sim.vehicle.y, sim.vehicle.yaw)
        if tracker.s_total > 8.0:
            worst = max(worst, abs(err))
    return ctrl, worst, out.status


def test_ekf_converges_to_the_true_icr_from_the_differential_guess() -> None:
    robot = alpha1_summit()
    ctrl, worst, status = run(robot, "a1", generators.lemniscate(a=6.0), {})
    assert status is ControlStatus.END_OF_PATH
    e = ctrl.icr_estimate
    assert (e.alpha_l, e.alpha_r) == (1.0, 1.0)
    assert e.x_icr == pytest.approx(GRASS_A1.x_icr, rel=0.10)
    assert e.y_icr_l == pytest.approx(GRASS_A1.y_icr_l, rel=0.10)
    assert e.y_icr_r == pytest.approx(GRASS_A1.y_icr_r, rel=0.10)
    cov = ctrl.icr_covariance
    assert cov.shape == (3, 3) and np.allclose(cov, cov.T) and np.all(np.diag(cov) < 1e-2)
    assert worst < 0.05


def test_tilt_compensation_removes_the_side_slip_offset() -> None:
    robot = get_preset("summit_xl").with_overrides(icr=GRASS_A1, icr_by_terrain={"a1": GRASS_A1})
    circle = generators.circle(radius_m=3.0)
    _, plain, _ = run(robot, "a1", circle, {"pivot_path": False})
    _, tilted, _ = run(robot, "a1", circle, {"tilt_compensation": True})
    _, pivot, _ = run(robot, "a1", circle, {})
    # the thesis's P′ leaves ≈ c x_ICR² = 2.6 cm on R = 3 m; the tilt compensation removes it, and so does
    # the default, M on the pivot's path at the held heading
    assert 0.015 < plain < 0.04
    assert tilted < 0.01 and pivot < 0.01


def test_estimating_alpha_on_grass() -> None:
    params = {"estimate_alpha": True, "tilt_compensation": True}
    assert not conformance_failures("pbr", K.SKID_STEER, "lemniscate", params=params, max_error_m=0.025)


def assert_cmd(cmd: object, want: object) -> None:
    assert type(cmd) is type(want)
    assert type(cmd) is type(want)
    assert tuple(cmd) == pytest.approx(tuple(want), rel=1e-9, abs=1e-12)


# -- the law by hand -------------------------------------------------------------------------------
def line(forward: bool = True) -> PathSequence:
    xy = np.column_stack([np.linspace(0.0, 20.0, 401), np.zeros(401)])
    return PathSequence([Path(xy, forward=forward)])


def obs_at(x: float, y: float, yaw: float, t: float = 0.0, wheels: tuple = (0.0, 0.0)) -> Observation:
    return Observation(t=t, pose=Pose2D(x, y, yaw), twist=Twist2D(0.0, 0.0, 0.0), wheel_speeds=wheels)


def pbr(robot: str = "differential", params: dict | None = None, speed: float = 1.0) -> PBR:
    ctrl = make_controller("pbr", get_preset(robot), params, speed_law={"enabled": False})
    ctrl.set_desired_speed(speed)
    return ctrl  # type: ignore[return-value]


def canudas(v: float, d: float, theta_e: float, k1: float = 1.0, k2: float = 1.0) -> float:
    return -k1 * v * d * math.sin(theta_e) / theta_e - k2 * abs(v) * theta_e  # eq. (4.57)


def test_one_step_differential_by_hand() -> None:
    ctrl = pbr()
    ctrl.set_path(line())
    out = ctrl.step(obs_at(2.0, 0.3, 0.1), 0.02)
    # ideal differential ICR: q = 0, M = Q, P′ = p; a line has no feed-forward
    omega = canudas(1.0, 0.3, 0.1)
    w = get_preset("differential").half_track_m
    assert_cmd(out.command, TrackCommand(1.0 - w * omega, 1.0 + w * omega))
    assert out.debug["d"] == pytest.approx(0.3) and out.debug["theta_e"] == pytest.approx(0.1)


@pytest.mark.parametrize("offset", ["centre", "printed"])
def test_one_step_skid_by_hand(offset: str) -> None:
    robot = get_preset("summit_xl")  # controller model: grass
    ctrl = pbr("summit_xl", {"offset": offset, "output": "track"})
    ctrl.set_path(line())
    x, y, yaw = 2.0, 0.3, 0.1
    out = ctrl.step(obs_at(x, y, yaw), 0.02)
    q_x = GRASS.x_icr
    q_yc = 0.5 * (GRASS.y_icr_l + GRASS.y_icr_r)
    q_y = q_yc if offset == "centre" else 0.5 * (GRASS.y_icr_l - GRASS.y_icr_r)
    m_y = y + math.sin(yaw) * q_x + math.cos(yaw) * q_y  # M = Q + R(θ) q
    d = m_y - q_y  # P′ = p + R(0) q is the line y = q_y
    omega = canudas(1.0, d, yaw)
    track = GRASS.y_icr_l - GRASS.y_icr_r
    v_c = 1.0 + omega * (q_y - q_yc)  # the virtual drive's centre
    assert out.debug["d"] == pytest.approx(d)
    assert_cmd(out.command, TrackCommand(v_c - omega * track / 2, v_c + omega * track / 2))
    # the same motion as a driver command (nominal model, track width w) and as the body velocity
    for output, want in (
        ("velocity", VelocityCommand(v_c, omega * track / robot.track_width_m)),
        ("body", VelocityCommand(1.0 + omega * q_y, omega)),
    ):
        c = pbr("summit_xl", {"offset": offset, "output": output})
        c.set_path(line())
        assert_cmd(c.step(obs_at(x, y, yaw), 0.02).command, want)


def test_curvature_feedforward_on_a_circle() -> None:
    r = 3.0
    circle = generators.circle(radius_m=r)
    start = circle.start_pose()
    ctrl = pbr(params={"output": "velocity"})  # = the body's (v, ω) for the ideal differential drive
    ctrl.set_path(circle)
    out = ctrl.step(obs_at(start.x, start.y, start.yaw), 0.02)
    assert out.command.omega == pytest.approx(1.0 / r, rel=2e-3)  # d = θ_e = 0: ω = c v
    ctrl = pbr(params={"curvature_feedforward": False, "output": "velocity"})
    ctrl.set_path(circle)
    assert ctrl.step(obs_at(start.x, start.y, start.yaw), 0.02).command.omega == pytest.approx(0.0, abs=1e-3)


def test_reverse_is_the_mirrored_forward_drive() -> None:
    fwd, rev = pbr("summit_xl", {"output": "body"}), pbr("summit_xl", {"output": "body"})
    fwd.set_path(line(True))
    rev.set_path(line(False))
    a = fwd.step(obs_at(2.0, 0.3, 0.1), 0.02)
    # Reversing, the virtual forward drive (heading θ + π) has the offset −q: M = Q − R(θ) q follows
    # P′ = p − q. The same errors (d, θ_e) as the forward robot's need Q_b = Q_a + 2 (R(θ) − I) q.
    q = (GRASS.x_icr, 0.5 * (GRASS.y_icr_l + GRASS.y_icr_r))
    c, s = math.cos(0.1), math.sin(0.1)
    bx = 2.0 + 2 * (c * q[0] - s * q[1] - q[0])
    by = 0.3 + 2 * (s * q[0] + c * q[1] - q[1])
    b = rev.step(obs_at(bx, by, 0.1 + math.pi), 0.02)
    assert b.debug["d"] == pytest.approx(a.debug["d"]) and b.debug["theta_e"] == pytest.approx(
        a.debug["theta_e"]
    )
    # M's speed flips, ω does not: v_x = v + ω q_y with q_y of the real frame in both cases
    q_y = q[1]
    assert b.command.v - b.command.omega * q_y == pytest.approx(-(a.command.v - a.command.omega * q_y))
    assert b.command.omega == pytest.approx(a.command.omega)


def test_speed_law_and_floor() -> None:
    r = 3.0
    circle = generators.circle(radius_m=r)
    start = circle.start_pose()
    ctrl = make_controller("pbr", get_preset("differential"), {"output": "velocity"})
    ctrl.set_desired_speed(1.0)
    ctrl.set_path(circle)
    v = ctrl.step(obs_at(start.x, start.y, start.yaw), 0.02).command.v
    # exp(−(K_κ |∫κ ds|/Δs_ref + K_g/d_g)): look-ahead 0.5 m, K_κ = 0.05, Δs_ref = 0.05 m, K_g = 0.4 m
    assert v == pytest.approx(math.exp(-(0.05 * (0.5 / r) / 0.05 + 0.4 / (2 * math.pi * r))), rel=0.005)
    ctrl = make_controller(
        "pbr", get_preset("differential"), {"min_velocity_mps": 0.95, "output": "velocity"}
    )
    ctrl.set_desired_speed(1.0)
    ctrl.set_path(circle)
    assert ctrl.step(obs_at(start.x, start.y, start.yaw), 0.02).command.v == pytest.approx(0.95)


# -- singularities, limits, the estimate -----------------------------------------------------------
@pytest.mark.parametrize(
    ("x", "y", "yaw"),
    [
        (0.0, 3.0, 0.0),  # the circle's centre: d·c = 1
        (3.0, 0.0, math.pi / 2),  # on the path, θ_e = 0
        (1.0, 1.0, -2.5),
        (0.0, 0.0, math.pi),
    ],
)
def test_guards_give_finite_commands(x: float, y: float, yaw: float) -> None:
    circle = generators.circle(radius_m=3.0, start=Pose2D(0.0, 0.0, 0.0))
    for robot in ("differential", "summit_xl"):
        for params in ({}, {"tilt_compensation": True, "estimate_alpha": True}):
            ctrl = pbr(robot, params)
            ctrl.set_path(circle)
            for k, wheels in enumerate(((0.0, 0.0), (), (1.0, -1.0), (math.nan, 0.0))):
                out = ctrl.step(obs_at(x, y, yaw, t=0.0, wheels=wheels), 0.0 if k == 1 else 0.02)
                assert out.command.is_finite() and out.status is ControlStatus.OKAY


def test_commands_respect_the_limits() -> None:
    for output in ("velocity", "track", "body"):
        ctrl = pbr("summit_xl", {"output": output}, speed=10.0)
        ctrl.set_path(line())
        robot = ctrl.robot
        lim = robot.limits
        cmd = ctrl.step(obs_at(2.0, 1.5, 1.0), 0.02).command
        if output == "track":
            assert max(abs(cmd.v_left), abs(cmd.v_right)) <= lim.max_track_speed_mps + 1e-9
        else:
            assert abs(cmd.v) <= lim.max_speed_mps + 1e-9 and abs(cmd.omega) <= lim.max_yaw_rate_rps + 1e-9


def test_estimate_persists_across_paths_and_can_be_reset() -> None:
    ctrl = pbr("summit_xl")
    ctrl.set_path(line())
    x = 0.0
    for k in range(50):  # the pose moves as if the model were a plain differential drive
        ctrl.step(obs_at(x, 0.0, 0.0, t=0.02 * k, wheels=(1.0, 1.2)), 0.02)
        x += 0.02
    moved = ctrl.icr_estimate
    assert moved != ICRParams(GRASS.x_icr, GRASS.y_icr_l, GRASS.y_icr_r)
    ctrl.set_path(line())
    assert ctrl.icr_estimate == moved
    ctrl.reset_estimate()
    assert ctrl.icr_estimate == ICRParams(GRASS.x_icr, GRASS.y_icr_l, GRASS.y_icr_r)
    orig = pbr("summit_xl", {"initial_icr": "original"})
    assert orig.icr_estimate == ICRParams(-0.004, 0.45, -0.45)


@pytest.mark.parametrize(
    ("field", "value"),
    [("k1", 0.0), ("k2", -1.0), ("d_min", 0.0), ("offset", "left"), ("output", "twist"), ("r_xy_m", 0.0)],
)
def test_parameter_validation(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        PBRParams(**{field: value})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=field):
        make_controller("pbr", get_preset("summit_xl"), {field: value})
