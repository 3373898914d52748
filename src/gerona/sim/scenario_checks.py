"""Checks of the scenario fields whose values are plain mappings for another part of gerona.

`gerona.sim.scenario` calls these from its validators, so that a bad value in ``path.params``,
``controller.speed_law``, ``following``, ``target.tracker``, ``collision_avoider.params``,
``local_planner`` or ``supervisors`` is refused when the scenario is loaded, with its field path
(`ParamError.param` extends the pydantic location) and value. What depends on other fields (a controller's
parameters depend on the robot's kinematics) is checked when the run is built (`gerona.sim.build`).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import typing
from collections.abc import Mapping
from typing import Any

from gerona.errors import GeronaError
from gerona.input_limits import (
    MAX_LOCAL_PLANNER_NODES,
    MAX_LOCAL_PLANNER_SAMPLES,
    MAX_PATH_POINTS,
    MAX_WINDOW_CELLS,
)
from gerona.param_types import ParamError, check_value

#: What a scenario ``name`` may be: a plain file stem (it names output files).
NAME_RE = re.compile(r"[A-Za-z0-9_.-]{1,120}")


def check_name(name: str) -> str:
    """A scenario name: letters, digits, ``_``, ``-`` and ``.``, not ``.``-only, without ``..``."""
    if not NAME_RE.fullmatch(name) or ".." in name or set(name) == {"."}:
        raise ValueError(
            f"must be a plain file name stem (1 to 120 letters, digits, '_', '-', '.'; no '/', no '..'), "
            f"got {name!r}"
        )
    return name


def _params(cls: type, values: Any, field: str | None) -> dict[str, Any]:
    """``values`` checked by `make_params` and as it converted them (``"5e-2"`` → 0.05, 1 → 1.0)."""
    from gerona.core import make_params

    made = make_params(cls, values, field=field)
    return {k: getattr(made, k) for k in values}


def check_generator_params(generator: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """``path.params`` of a generator: known names, values of the right type, and a path of at most
    `MAX_PATH_POINTS` samples (estimated from the lengths, laps and ``ds``, before any is made)."""
    from gerona.path import generators

    fn = getattr(generators, generator)
    hints = typing.get_type_hints(fn)
    sig = inspect.signature(fn).parameters
    names = [n for n in sig if n != "start"]
    unknown = sorted(str(k) for k in params if k not in names)
    if unknown:
        raise ParamError(
            str(unknown[0]),
            f"unknown parameter(s) {', '.join(unknown)} of the {generator} generator; "
            f"valid: {', '.join(names)}",
        )
    checked = {k: check_value(hints[k], v, str(k)) for k, v in params.items()}
    full = {n: checked.get(n, sig[n].default) for n in names}
    ds = full.get("ds")
    laps = full.get("laps", 1)
    if isinstance(ds, float) and ds > 0 and isinstance(laps, int) and laps >= 1:
        # every generator's length is at most 2π × (sum of its lengths) per lap
        lengths = sum(abs(v) for n, v in full.items() if n not in ("ds", "laps") and isinstance(v, float))
        samples = 2.0 * math.pi * lengths * laps / ds
        finite = all(math.isfinite(v) for v in full.values() if isinstance(v, float))  # else: the generator
        if finite and samples > MAX_PATH_POINTS:  # names the value
            raise ParamError(
                "ds" if "ds" in params else "laps" if "laps" in params else names[0],
                f"this {generator} ({', '.join(f'{k}={v:g}' for k, v in checked.items())}) would have "
                f"about {samples:.3g} samples, more than the limit MAX_PATH_POINTS = {MAX_PATH_POINTS}",
            )
    return checked


def segment_samples(segments: list[list[float]]) -> float:
    """Samples of a static-segment path at the static planner's default resolution."""
    from gerona.path.generators import static_segments

    res = inspect.signature(static_segments).parameters["resolution"].default
    return sum(abs(item[0]) / res for item in segments if item)


def check_speed_law(values: Mapping[str, Any]) -> dict[str, Any]:
    from gerona.control.speed import ExpSpeedParams

    return _params(ExpSpeedParams, values, None)


def check_following(values: Mapping[str, Any]) -> dict[str, Any]:
    """``following``: `FollowingParams` fields, and a rolling planning window (a person up to
    ``max_plan_distance_m`` away plus ``window_margin_m`` round both, at ``resolution_m``) of at most
    `MAX_WINDOW_CELLS` cells: it is planned on ten times a second."""
    from gerona.core import make_params
    from gerona.following.system import FollowingParams

    p = make_params(FollowingParams, values)
    side = (p.max_plan_distance_m + 2.0 * p.window_margin_m) / p.resolution_m
    if side * side > MAX_WINDOW_CELLS:
        d = FollowingParams()
        growth = {  # how much each given value enlarges the window over the default's
            "resolution_m": d.resolution_m / p.resolution_m,
            "window_margin_m": p.window_margin_m / max(d.window_margin_m, 1e-9),
            "max_plan_distance_m": p.max_plan_distance_m / d.max_plan_distance_m,
        }
        name = max((n for n in growth if n in values), key=growth.__getitem__, default="resolution_m")
        raise ParamError(
            name,
            f"a rolling window of ({p.max_plan_distance_m:g} + 2 × {p.window_margin_m:g}) m at "
            f"{p.resolution_m:g} m has {side * side:.3g} cells, more than the limit MAX_WINDOW_CELLS = "
            f"{MAX_WINDOW_CELLS}",
        )
    # a nested section (``occlusion``) stays plain data, its values converted
    return {k: _plain(getattr(p, k)) for k in values}


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    return value


def check_tracker(values: Mapping[str, Any]) -> dict[str, Any]:
    from gerona.tracking.kalman import TrackerParams

    return _params(TrackerParams, values, None)


def check_avoider(values: Mapping[str, Any]) -> dict[str, Any]:
    from gerona.safety.collision_box import CollisionBoxParams

    return _params(CollisionBoxParams, values, None)


def check_local_planner(name: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``local_planner.name`` (a variant) and ``local_planner.params`` (returned converted)."""
    from gerona.local.params import LocalPlannerParams
    from gerona.local.variants import get_variant

    try:
        get_variant(name)
    except GeronaError as exc:
        raise ParamError("name", str(exc)) from None
    if "variant" in values:
        raise ParamError("params.variant", "give the variant as local_planner.name")
    try:
        out = _params(LocalPlannerParams, {**values, "variant": name}, None)
    except ParamError as exc:
        raise ParamError(f"params.{exc.param}", exc.detail) from None
    except GeronaError as exc:
        raise ParamError("params", str(exc)) from None
    del out["variant"]
    p = LocalPlannerParams(**{**out, "variant": name})
    nodes = p.max_num_nodes + p.astar_batch * (2 * p.intermediate_angles + 3) + 1  # LocalPlanner's NodeTree
    if nodes > MAX_LOCAL_PLANNER_NODES:
        spread = 2 * p.intermediate_angles + 3
        culprit = "max_num_nodes" if p.max_num_nodes >= p.astar_batch * spread else "astar_batch"
        culprit = "intermediate_angles" if culprit == "astar_batch" and spread > p.astar_batch else culprit
        raise ParamError(
            f"params.{culprit}",
            f"max_num_nodes {p.max_num_nodes} + astar_batch {p.astar_batch} × (2 × intermediate_angles "
            f"{p.intermediate_angles} + 3) is a tree of {nodes} nodes, more than the limit "
            f"MAX_LOCAL_PLANNER_NODES = {MAX_LOCAL_PLANNER_NODES}",
        )
    samples = nodes * (p.curve_segment_subdivisions + 1)
    if samples > MAX_LOCAL_PLANNER_SAMPLES:
        raise ParamError(
            "params.curve_segment_subdivisions",
            f"{p.curve_segment_subdivisions} per edge × {nodes} nodes is {samples} samples per plan, more "
            f"than the limit MAX_LOCAL_PLANNER_SAMPLES = {MAX_LOCAL_PLANNER_SAMPLES}",
        )
    return out


def check_supervisors(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``supervisors``: each item a known ``name`` with that supervisor's parameters."""
    from gerona.safety.supervisors import SUPERVISORS, make_supervisors

    seen: set[str] = set()
    out = []
    for k, item in enumerate(items):
        values = dict(item)
        name = values.pop("name", None)
        if name not in SUPERVISORS:
            raise ParamError(f"{k}.name", f"expected one of {', '.join(SUPERVISORS)}, got {name!r}")
        if name in seen:
            raise ParamError(f"{k}.name", f"the supervisor {name!r} is configured twice")
        seen.add(name)
        try:
            out.append({"name": name, **_params(SUPERVISORS[name].Params, values, None)})
        except ParamError as exc:
            raise ParamError(f"{k}.{exc.param}", exc.detail) from None
        except GeronaError as exc:
            raise ParamError(str(k), str(exc)) from None
    try:
        make_supervisors(out)
    except GeronaError as exc:
        raise ValueError(str(exc)) from None
    return out
