"""The parts of the identification from logs: the topic mapping, wheel-velocity topics, the window
selection, the open-loop prediction, the robot file writer and the window mask of the fit."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gerona.errors import ConfigError, LogError
from gerona.identification.icr_objective import DriveSamples
from gerona.identification.identify import MIN_WINDOWS, identify_icr
from gerona.identification.logs import read_log
from gerona.identification.mapping import load_mapping, mapping_overrides
from gerona.identification.quality import holdout_report, predict_path
from gerona.identification.robot_file import write_icr_terrain
from gerona.identification.windows import select_windows
from gerona.robots import ICRParams

ICR = ICRParams(0.05, 0.4, -0.38, 0.97, 0.99)


def _drive(t: np.ndarray, vl: np.ndarray, vr: np.ndarray, params: ICRParams = ICR) -> tuple[np.ndarray, ...]:
    x, y, yaw = predict_path(params, t, vl, vr, (0.0, 0.0, 0.0))
    return x, y, yaw


# ---------------------------------------------------------------------------------- mapping
def test_mapping_from_a_file_with_options_on_top(tmp_path: Path) -> None:
    f = tmp_path / "topics.yaml"
    f.write_text("pose: {topic: /odom}\njoints: {left: [a], right: [b], wheel_radius_m: 0.1}\nrate_hz: 100\n")
    m = load_mapping(f, mapping_overrides(pose_topic="/mocap", wheel_radius_m=0.2))
    assert m.pose.topic == "/mocap" and m.joints is not None and m.joints.wheel_radius_m == 0.2
    assert m.rate_hz == 100.0 and m.joints.left == ["a"]


P = {"topic": "/p"}
W = {"left": "/l", "right": "/r"}


@pytest.mark.parametrize(
    ("data", "named"),
    [
        ({"pose": P}, "exactly one of them"),
        ({"pose": P, "joints": {"left": ["a"], "right": ["a"], "wheel_radius_m": 0.1}}, "both sides"),
        ({"pose": {**P, "type": "tf"}, "wheels": W}, "parent_frame"),
        ({"pose": P, "wheels": {**W, "unit": "radps"}}, "wheel_radius_m"),
        ({"pose": P, "wheels": W, "speed": 1}, "speed: unknown field"),
        ({"pose": {**P, "type": "gps"}, "wheels": W}, "pose.type"),
        ({"pose": P, "joints": {"left": ["a"], "right": ["b"], "wheel_radius_m": -1}}, "wheel_radius_m"),
        ({"pose": P, "wheels": {"left": "/l", "right": "/l"}}, "the same topic"),
        ({"joints": {"left": ["a"], "right": ["b"], "wheel_radius_m": 0.1}}, "no pose topic"),
    ],
)
def test_bad_mapping_names_the_field(tmp_path: Path, data: dict, named: str) -> None:  # type: ignore[type-arg]
    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=named) as err:
        load_mapping(f)
    assert str(f) in str(err.value)


def test_wheel_velocity_topics_are_read_and_resampled(tmp_path: Path) -> None:
    from rosbags.rosbag1 import Writer

    from gerona.io.bag_file import typestores

    _, ros1 = typestores()
    T = ros1.types
    path = tmp_path / "w.bag"
    t0 = 1_700_000_000.0
    with Writer(path) as w:
        cp = w.add_connection("/pose", "geometry_msgs/msg/PoseStamped", typestore=ros1)
        cl = w.add_connection("/wl", "std_msgs/msg/Float64", typestore=ros1)
        cr = w.add_connection("/wr", "std_msgs/msg/Float64", typestore=ros1)
        for i in range(400):  # pose at 100 Hz, wheels at 40 Hz (rad/s)
            ts = t0 + 0.01 * i
            sec = math.floor(ts)
            stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((ts - sec) * 1e9))
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(0.05 * i), w=math.cos(0.05 * i))
            point = T["geometry_msgs/msg/Point"](x=0.01 * i, y=0.0, z=0.0)
            header = T["std_msgs/msg/Header"](seq=i, stamp=stamp, frame_id="w")
            msg = T["geometry_msgs/msg/PoseStamped"](
                header=header, pose=T["geometry_msgs/msg/Pose"](position=point, orientation=q)
            )
            w.write(cp, round(ts * 1e9), ros1.serialize_ros1(msg, "geometry_msgs/msg/PoseStamped"))
            if i % 25 == 0 or i % 25 == 12:
                for c, v in ((cl, 2.0 + 0.01 * i), (cr, 3.0)):
                    raw = ros1.serialize_ros1(T["std_msgs/msg/Float64"](data=v), "std_msgs/msg/Float64")
                    w.write(c, round(ts * 1e9), raw)
    wheels = {"left": "/wl", "right": "/wr", "unit": "radps", "wheel_radius_m": 0.5}
    m = load_mapping(None, {"pose": {"topic": "/pose"}, "wheels": wheels})
    log = read_log(path, m)
    assert log.t[0] == 0.0 and log.start_time_s == pytest.approx(t0)
    assert np.allclose(np.diff(log.t), 0.02)
    np.testing.assert_allclose(log.v_right, 1.5)
    np.testing.assert_allclose(log.v_left, 0.5 * (2.0 + log.t), rtol=1e-6)  # interpolated in time
    np.testing.assert_allclose(log.yaw, 10.0 * log.t, atol=1e-4)  # unwrapped past pi (stamps to ~0.2 µs)
    assert log.messages == {"/pose": 400, "/wl": 32, "/wr": 32}


# ---------------------------------------------------------------------------------- windows
def _circle_log(omega_sign: float) -> tuple[np.ndarray, ...]:
    t = np.arange(0.0, 30.0, 0.02)
    vl = np.where(t < 15.0, 0.6, 0.9)
    vr = vl + omega_sign * 0.3
    return (t, *_drive(t, vl, vr))


def test_one_way_circles_are_too_little_excitation() -> None:
    t, x, y, yaw = _circle_log(+1.0)
    with pytest.raises(LogError, match=r"0\.0 s of right turns \(need 2 s\)") as err:
        select_windows(t, x, y, yaw, np.ones(t.size, bool), horizon_s=1.0, source="c.bag")
    assert "c.bag: too little excitation" in str(err.value) and "left turns" not in str(err.value)


def test_standstill_and_gaps_are_left_out() -> None:
    t = np.arange(0.0, 40.0, 0.02)
    vl = np.where(t < 5.0, 0.0, np.where(t < 20.0, 0.5, 1.2))
    vr = vl + np.where((t // 3) % 2 == 0, 0.4, -0.4) * (t >= 5.0) * np.where(t < 12, 1.0, 0.5)
    x, y, yaw = _drive(t, vl, vr)
    valid = ~((t > 25.0) & (t < 26.0))
    exc = select_windows(t, x, y, yaw, valid, horizon_s=1.0)
    assert not exc.mask[t < 4.85].any()  # standstill (the pose is differenced over 0.2 s)
    assert not exc.mask[(t > 24.0) & (t < 26.0)].any()  # a window over the gap
    assert exc.mask.any() and exc.left_s > 2.0 and exc.right_s > 2.0
    assert exc.still_s == pytest.approx(5.0, abs=0.2)


def test_window_mask_restricts_the_fit() -> None:
    t = np.arange(0.0, 30.0, 0.02)
    vl = 0.6 + 0.3 * np.sin(0.5 * t)
    vr = 0.6 - 0.3 * np.sin(0.5 * t)
    x, y, yaw = _drive(t, vl, vr)
    full = identify_icr(t, x, y, yaw, vl, vr, method="linear")
    mask = t < 10.0
    part = identify_icr(t, x, y, yaw, vl, vr, method="linear", window_mask=mask)
    assert part.n_windows < full.n_windows and part.n_windows == 100  # starts 0, 0.1, …, 9.9 s
    with pytest.raises(ConfigError, match="window_mask"):
        identify_icr(t, x, y, yaw, vl, vr, method="linear", window_mask=t < 2.0)
    assert MIN_WINDOWS > 20


# ---------------------------------------------------------------------------------- prediction
def test_prediction_of_a_steady_turn_is_the_model_circle() -> None:
    t = np.arange(0.0, 5.0, 0.01)
    vl, vr = np.full(t.size, 0.5), np.full(t.size, 0.9)
    x, y, yaw = predict_path(ICR, t, vl, vr, (1.0, 2.0, 0.3))
    den = ICR.y_icr_r - ICR.y_icr_l
    w = (ICR.alpha_l * 0.5 - ICR.alpha_r * 0.9) / den  # eq. (4.3)
    vx = (ICR.alpha_l * 0.5 * ICR.y_icr_r - ICR.alpha_r * 0.9 * ICR.y_icr_l) / den
    vy = -ICR.x_icr * w
    np.testing.assert_allclose(yaw, 0.3 + w * t, atol=1e-12)
    # a circle about the ICR: radius |(vx, vy)| / w
    r = math.hypot(vx, vy) / w
    cx = 1.0 - (vx * math.sin(0.3) + vy * math.cos(0.3)) / w
    cy = 2.0 + (vx * math.cos(0.3) - vy * math.sin(0.3)) / w
    np.testing.assert_allclose(np.hypot(x - cx, y - cy), r, rtol=1e-4)
    ho = holdout_report(ICR, DriveSamples(t, x, y, yaw, vl, vr))
    assert ho.to_dict()["max_position_m"] < 1e-12
    wrong = holdout_report(ICRParams(0.05, 0.42, -0.38, 0.97, 0.99), DriveSamples(t, x, y, yaw, vl, vr))
    assert wrong.to_dict()["max_position_m"] > 0.05


# ---------------------------------------------------------------------------------- robot file
def test_robot_file_keeps_the_rest_and_is_replaced_atomically(tmp_path: Path) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text("name: r\nkinematics: skid_steer\nterrains:\n  grass: {icr: {x_icr: 0.3}}\n")
    write_icr_terrain(f, "lab", ICR, {"log": "a.bag", "date": "2026-06-01T10:00:00Z"})
    doc = yaml.safe_load(f.read_text())
    assert doc["name"] == "r" and doc["kinematics"] == "skid_steer"
    assert doc["terrains"]["grass"]["icr"] == {"x_icr": 0.3}
    assert doc["terrains"]["lab"] == {
        "icr": {"x_icr": 0.05, "y_icr_l": 0.4, "y_icr_r": -0.38, "alpha_l": 0.97, "alpha_r": 0.99},
        "provenance": {"log": "a.bag", "date": "2026-06-01T10:00:00Z"},
    }
    assert [p.name for p in tmp_path.iterdir()] == ["robot.yaml"]
    f.write_text("terrains: [grass]\n")
    with pytest.raises(ConfigError, match="terrains must be a mapping"):
        write_icr_terrain(f, "lab", ICR, {})
    assert f.read_text() == "terrains: [grass]\n"
