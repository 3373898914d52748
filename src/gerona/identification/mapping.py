"""The topic mapping of a recorded log: which topics hold the pose and the track speeds.

A mapping is a small YAML file (``gerona identify LOG --topics FILE``) and/or command-line options, which
override the file's values::

    pose: {topic: /mocap/pose}             # type from the topic (odom | pose | tf), or give it:
    # pose: {topic: /tf, type: tf, parent_frame: world, child_frame: base_link}
    joints:                                # track speeds from sensor_msgs/JointState ...
      topic: /joint_states
      left: [front_left_wheel_joint, rear_left_wheel_joint]
      right: [front_right_wheel_joint, rear_right_wheel_joint]
      wheel_radius_m: 0.12
    # wheels: {left: /left_wheel/velocity, right: /right_wheel/velocity, unit: mps}   # ... or two topics
    rate_hz: 50                            # the common clock the streams are resampled onto
    stamps: header                         # header stamps (log time for messages without a header)

Pose types: ``odom`` a ``nav_msgs/Odometry``, ``pose`` a ``geometry_msgs/PoseStamped`` (motion capture),
``tf`` the ``parent_frame → child_frame`` transform of a ``tf2_msgs/TFMessage`` topic. Track speed
(m/s) from joints = the mean of the side's joint velocities (rad/s) × ``wheel_radius_m``; from wheel
topics (``std_msgs/Float64`` or ``Float32``) the value itself (``unit: mps``) or × ``wheel_radius_m``
(``unit: radps``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

from gerona.config_file import deep_merge, format_validation_error, read_yaml_mapping
from gerona.errors import ConfigError

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, strict=True)]
Name = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1)]
POSE_TYPES = ("odom", "pose", "tf")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class PoseSpec(_Strict):
    """Where the pose is: ``topic``, ``type`` (None: from the topic's message type), the tf frames."""

    topic: Name
    type: Literal["odom", "pose", "tf"] | None = None
    parent_frame: Name | None = None
    child_frame: Name | None = None

    @model_validator(mode="after")
    def _frames(self) -> PoseSpec:
        if self.type == "tf" and (self.parent_frame is None or self.child_frame is None):
            raise ValueError("type tf needs parent_frame and child_frame (e.g. world and base_link)")
        return self


class JointTracks(_Strict):
    """Track speeds from ``sensor_msgs/JointState``: the joints of each side and the wheel radius (m)."""

    topic: Name = "/joint_states"
    left: Annotated[list[Name], Field(min_length=1)]
    right: Annotated[list[Name], Field(min_length=1)]
    wheel_radius_m: Positive

    @model_validator(mode="after")
    def _distinct(self) -> JointTracks:
        both = set(self.left) & set(self.right)
        if both:
            raise ValueError(f"joint {sorted(both)[0]!r} is on both sides")
        return self


class WheelTopics(_Strict):
    """Track speeds from two ``std_msgs/Float64`` (or ``Float32``) topics, in m/s or rad/s."""

    left: Name
    right: Name
    unit: Literal["mps", "radps"] = "mps"
    wheel_radius_m: Positive | None = None

    @model_validator(mode="after")
    def _radius(self) -> WheelTopics:
        if self.left == self.right:
            raise ValueError(f"left and right are the same topic {self.left!r}")
        if self.unit == "radps" and self.wheel_radius_m is None:
            raise ValueError("unit radps needs wheel_radius_m")
        return self


class TopicMapping(_Strict):
    """A validated topic mapping (module docstring): the pose, one source of track speeds, the clock."""

    pose: PoseSpec
    joints: JointTracks | None = None
    wheels: WheelTopics | None = None
    rate_hz: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False, strict=True)] = 50.0
    stamps: Literal["header", "log"] = "header"

    @model_validator(mode="after")
    def _one_track_source(self) -> TopicMapping:
        if (self.joints is None) == (self.wheels is None):
            raise ValueError(
                "give the track speeds either as joints (a JointState topic, its left and right joint names "
                "and the wheel radius) or as wheels (two wheel-velocity topics), exactly one of them"
            )
        return self


def parse_mapping(data: dict[str, Any], source: str) -> TopicMapping:
    """Validate a mapping from plain data; ConfigError names ``source``, the field and the value."""
    try:
        return TopicMapping.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, "topic mapping")) from None


def load_mapping(file: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TopicMapping:
    """The mapping of the YAML ``file`` (if any) with ``overrides`` (nested dicts, e.g. from CLI options,
    ``None`` values left out) applied on top of it."""
    data: dict[str, Any] = read_yaml_mapping(file, "topic mapping") if file is not None else {}
    source = str(file) if file is not None else "topic options"
    if overrides:
        data = deep_merge(data, overrides)
        if file is not None:
            source = f"{file} with the topic options"
    if "pose" not in data:
        raise ConfigError(
            f"{source}: no pose topic: give --pose-topic TOPIC or pose: {{topic: ...}} in --topics"
        )
    return parse_mapping(data, source)


def mapping_overrides(
    *,
    pose_topic: str | None = None,
    pose_type: str | None = None,
    pose_frames: str | None = None,
    joint_topic: str | None = None,
    left_joints: str | None = None,
    right_joints: str | None = None,
    wheel_radius_m: float | None = None,
    left_topic: str | None = None,
    right_topic: str | None = None,
    wheel_unit: str | None = None,
    rate_hz: float | None = None,
) -> dict[str, Any]:
    """The nested override dict of the ``gerona identify`` topic options (comma-separated joint names,
    ``pose_frames`` as ``PARENT,CHILD``); options not given are left out."""
    out: dict[str, Any] = {}
    pose: dict[str, Any] = {}
    if pose_topic is not None:
        pose["topic"] = pose_topic
    if pose_type is not None:
        pose["type"] = pose_type
    if pose_frames is not None:
        frames = [f.strip() for f in pose_frames.split(",")]
        if len(frames) != 2 or not all(frames):
            raise ConfigError(
                f"--pose-frames: expected PARENT,CHILD (e.g. world,base_link), got {pose_frames!r}"
            )
        pose["parent_frame"], pose["child_frame"] = frames
    if pose:
        out["pose"] = pose
    wheels_given = left_topic is not None or right_topic is not None
    joints: dict[str, Any] = {}
    if joint_topic is not None:
        joints["topic"] = joint_topic
    if left_joints is not None:
        joints["left"] = [n.strip() for n in left_joints.split(",") if n.strip()]
    if right_joints is not None:
        joints["right"] = [n.strip() for n in right_joints.split(",") if n.strip()]
    if wheel_radius_m is not None and not wheels_given:
        joints["wheel_radius_m"] = wheel_radius_m
    if joints:
        out["joints"] = joints
    if wheels_given or wheel_unit is not None:
        wheels: dict[str, Any] = {}
        for key, val in (("left", left_topic), ("right", right_topic), ("unit", wheel_unit)):
            if val is not None:
                wheels[key] = val
        if wheel_radius_m is not None:
            wheels["wheel_radius_m"] = wheel_radius_m
        out["wheels"] = wheels
    if rate_hz is not None:
        out["rate_hz"] = rate_hz
    return out


__all__ = [
    "POSE_TYPES",
    "JointTracks",
    "PoseSpec",
    "TopicMapping",
    "WheelTopics",
    "load_mapping",
    "mapping_overrides",
    "parse_mapping",
]
