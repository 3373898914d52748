"""Write ``docs/scenarios.md``, the scenario YAML reference, from the pydantic models of
``gerona.sim.scenario`` (types, constraints, defaults and the sections' own docstrings) and the unit and
meaning of every field below. ``tests/test_scenario_reference.py`` fails when the file and the models
disagree or a field has no meaning here.

    PYTHONPATH=src python scripts/scenario_reference.py          # rewrite docs/scenarios.md
    PYTHONPATH=src python scripts/scenario_reference.py --check  # exit 1 if it is out of date
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

OUT = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"

#: (section model, field) → (unit, meaning). "–": no unit.
FIELDS: dict[tuple[str, str], tuple[str, str]] = {
    ("Scenario", "name"): ("–", "a plain file stem; it names the output files"),
    ("Scenario", "description"): ("–", "free text, shown by `gerona scenarios`"),
    ("Scenario", "robot"): ("–", "the robot: a preset and what to override"),
    ("Scenario", "terrain"): ("–", "the ground: the simulator's true ICR set and its disturbance"),
    ("Scenario", "path"): (
        "–",
        "the path to follow; required by `gerona run`, `gerona navigate` plans its own",
    ),
    ("Scenario", "map"): ("–", "an occupancy map: obstacles for the simulator, the map for the planners"),
    ("Scenario", "start"): ("–", "the start pose (default: the path's start)"),
    ("Scenario", "controller"): ("–", "the path-following controller and its speed law"),
    ("Scenario", "speed"): ("m/s", "the desired speed v_n; at most the robot's `limits.max_speed_mps`"),
    ("Scenario", "obstacles"): ("–", "obstacles in the world, static or moving"),
    ("Scenario", "sensors"): ("–", "the lidar and the pose source"),
    ("Scenario", "actuators"): ("–", "the actuator chain between command and vehicle"),
    ("Scenario", "faults"): ("–", "localisation jumps, actuator faults, sensor dropouts"),
    ("Scenario", "sim"): ("–", "rates, duration, end conditions, engine"),
    ("Scenario", "supervisors"): (
        "–",
        "watchdogs that stop the run: `{name: ..., <parameters>}`, a name one of `path_lookout`, "
        "`distance_to_path`, `waypoint_timeout` with the parameters of `gerona.safety.supervisors`",
    ),
    ("Scenario", "collision_avoider"): ("–", "the growing collision box (none: no last-line filter)"),
    ("Scenario", "local_planner"): ("–", "the high-speed local planner (none: follow the path itself)"),
    ("Scenario", "target"): ("–", "the person to follow (`gerona follow`)"),
    ("Scenario", "following"): (
        "–",
        "the person-following system's parameters (`gerona.following.FollowingParams`)",
    ),
    ("Scenario", "navigator"): ("–", "the navigator's options (`gerona.navigation.NavigatorOptions`): start "
                                "rotation, goal heading, recovery"),
    ("Scenario", "terrain_patches"): ("–", "rectangles of another terrain"),
    ("Scenario", "seed"): ("–", "the random seed: the same seed gives the same run"),
    ("RobotSpec", "preset"): ("–", "a robot preset (`gerona.robots.presets`): `summit_xl`, `rmp440`, …"),
    ("RobotSpec", "limits"): ("–", "limits replacing the preset's, field by field"),
    ("RobotSpec", "footprint"): ("–", "the footprint replacing the preset's"),
    ("RobotSpec", "track_width_m"): ("m", "distance between the tracks or wheels"),
    ("RobotSpec", "wheelbase_m"): ("m", "distance between the axles"),
    ("RobotSpec", "actuator_time_constant_s"): ("s", "first-order lag of the drive"),
    ("RobotSpec", "steer_time_constant_s"): ("s", "first-order lag of the steering"),
    ("RobotSpec", "controller_icr"): (
        "m, m, m, –, –",
        "the ICR set the controller assumes: a terrain name of the preset, `differential`, or "
        "(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r)",
    ),
    ("LimitsSpec", "max_speed_mps"): ("m/s", "top forward speed"),
    ("LimitsSpec", "max_reverse_speed_mps"): ("m/s", "top reverse speed"),
    ("LimitsSpec", "max_yaw_rate_rps"): ("rad/s", "top yaw rate"),
    ("LimitsSpec", "max_accel_mps2"): ("m/s²", "top acceleration"),
    ("LimitsSpec", "max_decel_mps2"): ("m/s²", "top deceleration"),
    ("LimitsSpec", "max_track_speed_mps"): ("m/s", "top track (wheel-side) speed"),
    ("LimitsSpec", "max_steer_rad"): ("rad", "steering-angle limit"),
    ("LimitsSpec", "max_steer_rate_rps"): ("rad/s", "steering-rate limit"),
    ("LimitsSpec", "max_yaw_accel_rps2"): ("rad/s²", "top yaw acceleration"),
    ("FootprintSpec", "type"): ("–", "`rectangle` (length, width), `circle` (radius) or `polygon` (points)"),
    ("FootprintSpec", "length_m"): ("m", "rectangle length along x"),
    ("FootprintSpec", "width_m"): ("m", "rectangle width along y"),
    ("FootprintSpec", "center_x_m"): ("m", "x of the rectangle's centre in the body frame"),
    ("FootprintSpec", "radius_m"): ("m", "circle radius"),
    ("FootprintSpec", "points"): ("m", "polygon vertices [x, y] in the body frame"),
    ("Terrain", "name"): (
        "–",
        "a terrain of the robot (`gerona.robots.terrain`; checked when the run is built)",
    ),
    ("Terrain", "roughness"): ("–", "standard deviation of the seeded per-track slip disturbance"),
    ("Terrain", "correlation_s"): ("s", "correlation time of that disturbance"),
    ("PathSpec", "generator"): ("–", "a built-in path generator (`gerona.path.generators`)"),
    ("PathSpec", "params"): ("–", "the generator's arguments (checked against its signature; lengths in m)"),
    ("PathSpec", "file"): ("–", "a path file (CSV or JSON of x, y[, yaw]), relative to the scenario file"),
    ("PathSpec", "points"): ("m", "the path's points [x, y]"),
    ("PathSpec", "segments"): (
        "m, rad",
        "static-planner items: `[length]` a straight, `[angle, radius]` an arc",
    ),
    ("PathSpec", "start"): ("–", "the pose the generated or segment path starts from"),
    ("PathSpec", "reverse"): ("–", "drive every segment in the opposite direction (backwards)"),
    ("PoseSpec", "x"): ("m", "x, world frame"),
    ("PoseSpec", "y"): ("m", "y, world frame"),
    ("PoseSpec", "yaw"): ("rad", "heading, counter-clockwise from x"),
    ("MapSpec", "file"): ("–", "a map_server YAML (relative to the scenario file) or a built-in map name"),
    ("MapSpec", "unknown_is_occupied"): ("–", "unknown cells count as obstacles (else free)"),
    ("ControllerSpec", "name"): ("–", "a registered or family controller name (`gerona controllers`)"),
    ("ControllerSpec", "params"): (
        "–",
        "its parameters (the controller's `Params` fields; checked at build)",
    ),
    ("ControllerSpec", "speed_law"): (
        "–",
        "the exponential speed law's gains (`gerona.control.speed.ExpSpeedParams`)",
    ),
    ("ObstacleSpec", "type"): ("–", "`circle`, `box`, `polygon` or `planted`"),
    ("ObstacleSpec", "x"): ("m", "centre x (circle, box)"),
    ("ObstacleSpec", "y"): ("m", "centre y (circle, box)"),
    ("ObstacleSpec", "radius"): ("m", "radius (circle, planted)"),
    ("ObstacleSpec", "length"): ("m", "box length along its yaw"),
    ("ObstacleSpec", "width"): ("m", "box width"),
    ("ObstacleSpec", "yaw"): ("rad", "box heading"),
    ("ObstacleSpec", "points"): ("m", "polygon vertices [x, y]"),
    ("ObstacleSpec", "at"): ("m", "planted: `highest_curvature` or an arc length along the path"),
    ("ObstacleSpec", "lateral_m"): ("m", "planted: offset from the path, left positive"),
    ("ObstacleSpec", "motion"): ("–", "how a circle or box moves (below); none: static"),
    ("WaypointsMotionSpec", "type"): ("–", "`waypoints`"),
    ("WaypointsMotionSpec", "points"): ("m", "the points [x, y] to move along"),
    ("WaypointsMotionSpec", "speed_mps"): ("m/s", "speed along them"),
    ("WaypointsMotionSpec", "loop"): ("–", "go round for ever (else stop at the last point)"),
    ("ConstantVelocityMotionSpec", "type"): ("–", "`constant_velocity`"),
    ("ConstantVelocityMotionSpec", "vx_mps"): ("m/s", "velocity along x"),
    ("ConstantVelocityMotionSpec", "vy_mps"): ("m/s", "velocity along y"),
    ("CrossingMotionSpec", "type"): ("–", "`crossing`"),
    ("CrossingMotionSpec", "points"): ("m", "the two ends [x, y] of the walk"),
    ("CrossingMotionSpec", "speed_mps"): ("m/s", "walking speed"),
    ("CrossingMotionSpec", "pause_s"): ("s", "pause at each end"),
    ("CrossingMotionSpec", "start_delay_s"): ("s", "time before the first walk"),
    ("CrossingMotionSpec", "back_and_forth"): ("–", "walk back after each pause (else stay at the end)"),
    ("SensorsSpec", "lidar"): ("–", "a 2-D lidar (none: no obstacle cloud)"),
    ("SensorsSpec", "pose_source"): ("–", "where the controller's pose comes from"),
    ("LidarConfig", "range_max_m"): ("m", "maximum range"),
    ("LidarConfig", "range_min_m"): ("m", "minimum range"),
    ("LidarConfig", "fov_deg"): ("°", "field of view, centred ahead"),
    ("LidarConfig", "resolution_deg"): ("°", "angle between beams"),
    ("LidarConfig", "noise_std_m"): ("m", "range noise standard deviation"),
    ("LidarConfig", "rate_hz"): ("Hz", "scan rate"),
    ("LidarConfig", "mount_x_m"): ("m", "the sensor's x in the robot's body frame"),
    ("LidarConfig", "mount_y_m"): ("m", "the sensor's y in the robot's body frame"),
    ("PoseSourceConfig", "mode"): (
        "–",
        "`ground_truth` or `odometry` (dead reckoning from encoders and gyro)",
    ),
    ("PoseSourceConfig", "noise_xy_m"): ("m", "white position noise"),
    ("PoseSourceConfig", "noise_yaw_rad"): ("rad", "white heading noise"),
    ("PoseSourceConfig", "drift_xy_m_per_sqrt_m"): ("m/√m", "position random walk per distance driven"),
    ("PoseSourceConfig", "drift_yaw_rad_per_sqrt_m"): ("rad/√m", "heading random walk per distance driven"),
    ("PoseSourceConfig", "encoder_noise_mps"): ("m/s", "odometry: wheel-speed noise"),
    ("PoseSourceConfig", "gyro_noise_rps"): ("rad/s", "odometry: gyro noise"),
    ("ActuatorConfig", "time_constant_s"): ("s", "drive lag (none: the robot's)"),
    ("ActuatorConfig", "steer_time_constant_s"): ("s", "steering lag (none: the robot's)"),
    ("ActuatorConfig", "delay_cycles"): ("cycles", "dead time of the command, in control cycles"),
    ("ActuatorConfig", "saturation"): (
        "–",
        "`scale` both tracks together (keeps the curvature) or `clip` each",
    ),
    ("FaultSpec", "type"): ("–", "`localization_jump`, `actuator` or `dropout`"),
    ("FaultSpec", "t_s"): ("s", "localization_jump: when"),
    ("FaultSpec", "dx_m"): ("m", "localization_jump: offset along x"),
    ("FaultSpec", "dy_m"): ("m", "localization_jump: offset along y"),
    ("FaultSpec", "dyaw_rad"): ("rad", "localization_jump: heading offset"),
    ("FaultSpec", "ramp_s"): (
        "s",
        "localization_jump: drift off over this time, then jump back (0: stay off)",
    ),
    ("FaultSpec", "t_start_s"): ("s", "actuator, dropout: start"),
    ("FaultSpec", "t_end_s"): ("s", "actuator, dropout: end"),
    ("FaultSpec", "side"): ("–", "actuator: `left`, `right` or `both` tracks"),
    ("FaultSpec", "factor"): ("–", "actuator: the fraction of the command that reaches the track"),
    ("SimSpec", "control_rate_hz"): ("Hz", "controller rate"),
    ("SimSpec", "sim_rate_hz"): ("Hz", "simulator rate (at least the control rate)"),
    ("SimSpec", "duration_s"): ("s", "simulated time limit"),
    ("SimSpec", "stop_on_collision"): ("–", "end the run at the first contact (else count every contact)"),
    ("SimSpec", "max_error_m"): (
        "m",
        "the lateral error that ends a run as lost; the farthest start from the path",
    ),
    ("SimSpec", "goal_tolerance_m"): ("m", "how near the path's end point the run completes (none: half the "
                                      "robot's width, at least 0.15 m)"),
    ("SimSpec", "engine"): (
        "–",
        "`builtin` (kinematic ICR simulator) or `mujoco` (physics; `gerona[mujoco]`)",
    ),
    ("SimSpec", "log_start_time_s"): ("s", "absolute time (since 1970-01-01 UTC) of t = 0 in the run's log"),
    ("SimSpec", "vehicle_model"): (
        "–", "fidelity (the skid-steer effects at speed, docs/vehicle-model.md) or kinematic (the ICR model)"
    ),
    ("SimSpec", "vehicle_effects"): (
        "–", "the effects of the fidelity model to switch on (none: actuator_chain and speed_roughness)"
    ),
    ("AvoiderSpec", "enabled"): ("–", "filter every command through the box"),
    ("AvoiderSpec", "params"): (
        "–",
        "the box's parameters (`gerona.safety.collision_box.CollisionBoxParams`)",
    ),
    ("AvoiderSpec", "abort"): ("–", "end the run at the first stop"),
    ("LocalPlannerSpec", "name"): ("–", "a variant (`gerona.local.variants`)"),
    ("LocalPlannerSpec", "params"): ("–", "its parameters (`gerona.local.LocalPlannerParams`)"),
    ("LocalPlannerSpec", "k_o"): ("m", "obstacle gain of the speed factor, eq. (5.2)"),
    ("TargetSpec", "route"): ("–", "the person's route (none: the scenario's `path`)"),
    ("TargetSpec", "loop"): ("–", "the route is closed: walk round it"),
    ("TargetSpec", "legs"): ("–", "the pace programme, leg after leg"),
    ("TargetSpec", "repeat"): ("–", "start the programme again after its last leg"),
    ("TargetSpec", "accel_mps2"): ("m/s²", "the person's acceleration between legs"),
    ("TargetSpec", "radius_m"): ("m", "the person's radius (an obstacle for the lidar)"),
    ("TargetSpec", "start_s"): ("m", "where on the route the person starts (arc length)"),
    ("TargetSpec", "start_delay_s"): ("s", "time before the person starts walking"),
    ("TargetSpec", "detector"): ("–", "the simulated person detector"),
    ("TargetSpec", "tracker"): ("–", "the Kalman tracker's parameters (`gerona.tracking.TrackerParams`)"),
    ("PaceLegSpec", "speed_mps"): ("m/s", "walking speed of the leg (0 with a duration: a stop)"),
    ("PaceLegSpec", "duration_s"): ("s", "how long (give this or `distance_m`)"),
    ("PaceLegSpec", "distance_m"): ("m", "how far (give this or `duration_s`)"),
    ("PaceLegSpec", "turn_back"): ("–", "turn round on the route first"),
    ("PaceLegSpec", "accel_mps2"): ("m/s²", "acceleration into this leg (none: the target's)"),
    ("DetectorParams", "noise_std_m"): ("m", "position noise"),
    ("DetectorParams", "range_m"): ("m", "maximum range"),
    ("DetectorParams", "min_range_m"): ("m", "minimum range"),
    ("DetectorParams", "fov_deg"): ("°", "field of view, centred ahead"),
    ("DetectorParams", "miss_probability"): ("–", "probability of a missed detection"),
    ("DetectorParams", "occlusion"): ("–", "obstacles hide the person"),
    ("DetectorParams", "rate_hz"): ("Hz", "detection rate"),
    ("DetectorParams", "sensor_offset_x_m"): ("m", "the sensor's position ahead of the reference point"),
    ("TerrainPatch", "terrain"): ("–", "a terrain of the robot"),
    ("TerrainPatch", "x_min"): ("m", "rectangle's smallest x"),
    ("TerrainPatch", "x_max"): ("m", "rectangle's largest x"),
    ("TerrainPatch", "y_min"): ("m", "rectangle's smallest y"),
    ("TerrainPatch", "y_max"): ("m", "rectangle's largest y"),
}

INTRO = """# Scenario reference

A scenario is a YAML file (or a built-in name, `gerona scenarios`) that says which robot drives which path
on which terrain with which controller, and what the simulator adds: obstacles, sensors, actuators, faults,
a person to follow, a map to navigate. It is validated on load (`gerona.sim.scenario`): unknown fields are
refused, and every error names the file, the field path (`obstacles.2.radius`) and the value. What depends
on the robot (the terrain name, the controller and its parameters, the speed limit) is checked when the run
is built. `examples/scenario.yaml` and `src/gerona/scenarios/` hold complete examples.

Numbers are floats (a numeric string such as `5e-2` is read as a number, a boolean is not); "> 0" and
"≥ 0" exclude infinity and NaN. A section left out takes its defaults; "none" means the field may be left
out (or `null`). This file is generated from the models by `scripts/scenario_reference.py`; a test checks
that it matches them.
"""


def _defs() -> tuple[dict[str, Any], dict[str, Any]]:
    from gerona.sim.scenario import Scenario

    schema = Scenario.model_json_schema()
    return schema, schema.get("$defs", {})


def _ref(node: dict[str, Any]) -> str | None:
    ref = node.get("$ref")
    return ref.rsplit("/", 1)[-1] if ref else None


def _type(node: dict[str, Any]) -> str:
    """A short type of a JSON-schema node: number > 0, one of …, list of …, section …"""
    if "anyOf" in node:
        parts = [p for p in node["anyOf"] if p.get("type") != "null"]
        return " or ".join(_type(p) for p in parts)
    if "oneOf" in node:
        return " or ".join(_type(p) for p in node["oneOf"])
    ref = _ref(node)
    if ref:
        return f"[{ref}](#{ref.lower()})"
    if "enum" in node:
        return "one of " + ", ".join(f"`{v}`" for v in node["enum"])
    if "const" in node:
        return f"`{node['const']}`"
    kind = node.get("type")
    if kind == "array":
        if "prefixItems" in node:
            return "[" + ", ".join(_type(p) for p in node["prefixItems"]) + "]"
        items = node.get("items", {})
        bounds = []
        if "minItems" in node:
            bounds.append(f"≥ {node['minItems']}")
        if "maxItems" in node:
            bounds.append(f"≤ {node['maxItems']}")
        size = f" ({', '.join(bounds)} items)" if bounds else ""
        return f"list of {_type(items)}{size}"
    if kind == "object":
        return "mapping"
    names = {"number": "number", "integer": "integer", "string": "text", "boolean": "bool"}
    text = names.get(kind, str(kind))
    limits = []
    for key, sign in (("gt", ">"), ("exclusiveMinimum", ">"), ("ge", "≥"), ("minimum", "≥"),
                      ("lt", "<"), ("exclusiveMaximum", "<"), ("le", "≤"), ("maximum", "≤")):
        if key in node:
            limits.append(f"{sign} {node[key]:g}" if isinstance(node[key], float) else f"{sign} {node[key]}")
    if kind == "string" and node.get("minLength"):
        limits.append("not empty")
    return text + (" " + ", ".join(limits) if limits else "")


#: The plain-data sections: validated against these dataclasses (`gerona.core.make_params`).
PLAIN = (
    ("controller.speed_law", "gerona.control.speed", "ExpSpeedParams"),
    ("collision_avoider.params", "gerona.safety.collision_box", "CollisionBoxParams"),
    ("local_planner.params", "gerona.local", "LocalPlannerParams"),
    ("following", "gerona.following", "FollowingParams"),
    ("following.occlusion", "gerona.safety.occlusion", "OcclusionParams"),
    ("following.crossing", "gerona.safety.crossing", "CrossingParams"),
    ("following.give_way", "gerona.following.give_way", "GiveWayParams"),
    ("navigator", "gerona.navigation", "NavigatorOptions"),
    ("navigator.recovery", "gerona.navigation", "RecoveryOptions"),
    ("target.tracker", "gerona.tracking", "TrackerParams"),
    ("supervisors[] with name: path_lookout", "gerona.safety.supervisors", "PathLookoutParams"),
    ("supervisors[] with name: waypoint_timeout", "gerona.safety.supervisors", "WaypointTimeoutParams"),
    ("supervisors[] with name: distance_to_path", "gerona.safety.supervisors", "DistanceToPathParams"),
)
#: Units by the suffix of a field name (the project's naming rule for quantities at boundaries).
SUFFIX_UNITS = (
    ("_m_per_sqrt_m", "m/√m"), ("_rad_per_sqrt_m", "rad/√m"), ("_mps2", "m/s²"), ("_rps2", "rad/s²"),
    ("_mps", "m/s"), ("_rps", "rad/s"), ("_rad", "rad"), ("_deg", "°"), ("_hz", "Hz"), ("_s", "s"),
    ("_m", "m"),
)


def _unit(name: str) -> str:
    return next((unit for suffix, unit in SUFFIX_UNITS if name.endswith(suffix)), "–")


def _bullets(doc: str) -> dict[str, str]:
    """``- ``a``, ``b`` (unit): meaning`` bullets of a dataclass docstring → {field: meaning}."""
    import inspect

    text = inspect.cleandoc(doc or "")
    items: list[str] = []
    for line in text.splitlines():
        if line.startswith("- "):
            items.append(line[2:].strip())
        elif items and line.startswith("  ") and line.strip():
            items[-1] += " " + line.strip()
        elif not line.strip() and items:
            items.append("")
    found: dict[str, str] = {}
    for item in filter(None, items):
        head, sep, meaning = item.partition(": ")
        if not sep:
            continue
        for name in re.findall(r"``(\w+)``", head):
            found.setdefault(name, " ".join(meaning.replace("``", "`").replace("|", "\\|").split()))
    return found


def _plain_sections() -> list[str]:
    import dataclasses
    import importlib

    out = [
        "## Plain-data sections\n",
        "These sections are mappings checked field by field against a parameter dataclass (unknown names are "
        "refused, each value against its field's type). `controller.params` takes the fields of the chosen "
        "controller's `Params` (`gerona controllers` lists the controllers; each module documents its "
        "parameters). Meanings are those of the dataclass's docstring; units follow the field names.\n",
    ]
    for where, module, name in PLAIN:
        cls = getattr(importlib.import_module(module), name)
        meanings = _bullets(cls.__doc__ or "")
        out.append(f"### {where}\n")
        out.append(f"`{module}.{name}`.\n")
        out.append("| field | type | unit | default | meaning |")
        out.append("|---|---|---|---|---|")
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING:
                default = _value(f.default)
            elif f.default_factory is not dataclasses.MISSING:
                default = "the class's default"
            else:
                default = "required"
            kind = str(f.type).replace("|", "or")
            meaning = meanings.get(f.name, f"see `{name}`")
            out.append(f"| `{f.name}` | {kind} | {_unit(f.name)} | {default} | {meaning} |")
        out.append("")
    return out


def _value(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return f"`{int(value)}`"
        return f"`{value!r}`"
    if isinstance(value, tuple | list):
        return "`" + repr(list(value)).replace("'", "") + "`"
    if hasattr(value, "value"):  # an Enum
        return f"`{value.value}`"
    return f"`{value}`" if value != "" else '`""`'


def _default(name: str, node: dict[str, Any], required: set[str], model: Any) -> str:
    if name in required:
        return "required"
    field = model.model_fields[name]
    if field.default_factory is not None:
        value = field.default_factory()
        if isinstance(value, list | dict) and not value:
            return "`[]`" if isinstance(value, list) else "`{}`"
        return "the section's defaults"
    return _value(field.default)


def _models() -> dict[str, Any]:
    import gerona.sim.scenario as scenario_module
    import gerona.sim.scenario_types as types_module
    import gerona.sim.scenario_world as world_module

    found = {}
    for module in (scenario_module, world_module, types_module):
        for name, obj in vars(module).items():
            if isinstance(obj, type) and hasattr(obj, "model_fields"):
                found[name] = obj
    return found


def _refs(node: dict[str, Any], path: str) -> list[tuple[str, str]]:
    """The sections a field's schema refers to, with the YAML path of each (``[]`` for list items)."""
    found = []
    ref = _ref(node)
    if ref:
        found.append((ref, path))
    for key in ("anyOf", "oneOf"):
        for part in node.get(key, []):
            found.extend(_refs(part, path))
    if node.get("type") == "array" and "items" in node:
        found.extend(_refs(node["items"], path + "[]"))
    return found


def _sections(schema: dict[str, Any], defs: dict[str, Any]) -> list[tuple[str, list[str]]]:
    """The sections in the order a reader meets them, each with the YAML paths where it appears."""
    order: list[str] = ["Scenario"]
    paths: dict[str, list[str]] = {"Scenario": ["(top level)"]}
    queue = [("Scenario", schema, "")]
    while queue:
        _, node, prefix = queue.pop(0)
        for field, sub in node.get("properties", {}).items():
            refs = _refs(sub, f"{prefix}{field}")
            for ref, path in refs:
                if ref not in paths:
                    paths[ref] = []
                    order.append(ref)
                    queue.append((ref, defs[ref], path + "."))
                if path not in paths[ref]:
                    paths[ref].append(path)
    return [(name, paths[name]) for name in order]


def render() -> str:
    """The whole of ``docs/scenarios.md``; KeyError naming a field that has no entry in `FIELDS`."""
    schema, defs = _defs()
    models = _models()
    out = [INTRO]
    for name, where in _sections(schema, defs):
        node = schema if name == "Scenario" else defs[name]
        model = models[name]
        out.append(f"## {name}\n")
        out.append("Where: " + ", ".join(f"`{w}`" for w in where) + "\n")
        doc = " ".join((model.__doc__ or "").split()).replace("``", "`") if name != "Scenario" else ""
        if doc:
            out.append(doc + "\n")
        out.append("| field | type | unit | default | meaning |")
        out.append("|---|---|---|---|---|")
        required = set(node.get("required", []))
        for field, sub in node.get("properties", {}).items():
            if model.model_fields[field].exclude:
                continue
            if (name, field) not in FIELDS:
                raise KeyError(f"{name}.{field}: no unit and meaning in scripts/scenario_reference.py FIELDS")
            unit, meaning = FIELDS[(name, field)]
            row = [f"`{field}`", _type(sub), unit, _default(field, sub, required, model), meaning]
            if any(re.search(r"(?<!\\)\|", cell) for cell in row):
                raise ValueError(f"{name}.{field}: a '|' would break the table")
            out.append("| " + " | ".join(row) + " |")
        out.append("")
    out.extend(_plain_sections())
    return "\n".join(out).rstrip("\n") + "\n"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/scenario_reference.py",
        description=f"Write the scenario reference {OUT.name} from the scenario's pydantic models.",
    )
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if the committed reference is out of date"
    )
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        current = OUT.read_text(encoding="utf-8") if OUT.exists() else ""
        if current != text:
            print(f"{OUT} is out of date: run scripts/scenario_reference.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

__all__ = ["FIELDS", "render"]
