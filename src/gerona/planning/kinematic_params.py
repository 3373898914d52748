"""Settings of the kinematic (Hybrid-A*) planner, :class:`KinematicParams`, and their validation.

The planner itself is :mod:`gerona.planning.kinematic`; the search it runs,
:mod:`gerona.planning.hybrid_astar`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gerona.errors import ConfigError
from gerona.planning.cost_options import CostOptions


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _integer(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


_RULES: tuple[tuple[tuple[str, ...], str, Any], ...] = (
    (("step_m", "cell_m", "nonholonomic_range_m", "shot_distance_m", "collision_step_m", "unicycle_radius_m"),
     "a positive number or null", lambda v: v is None or (_number(v) and v > 0)),
    (("path_step_m", "heuristic_weight", "footprint_clearance_m"), "a positive number",
     lambda v: _number(v) and v > 0),
    (("penalty_steer", "penalty_steer_change", "oversearch_distance_m", "collision_margin_m",
      "penalty_rotate", "penalty_rotate_fixed", "turning_radius_margin", "footprint_cost_weight"),
     "a non-negative number", lambda v: _number(v) and v >= 0),
    (("penalty_backward", "penalty_turn"), "a number ≥ 1", lambda v: _number(v) and v >= 1.0),
    (("heading_bins",), "an integer ≥ 4", lambda v: _integer(v) and v >= 4),
    (("steer_samples",), "an odd integer ≥ 3 (so that 0 is one of them)",
     lambda v: _integer(v) and v >= 3 and v % 2 == 1),
    (("shot_interval",), "an integer ≥ 1", lambda v: _integer(v) and v >= 1),
    (("max_expansions",), "a positive integer or null", lambda v: v is None or (_integer(v) and v > 0)),
    (("nonholonomic_heuristic", "analytic_expansion", "unknown_is_occupied", "pose_heuristic"),
     "true or false", lambda v: isinstance(v, bool)),
    (("smooth",), "true, false or null", lambda v: v is None or isinstance(v, bool)),
    (("motion_model",), "'auto', 'car' or 'unicycle'", lambda v: v in MOTION_MODELS),
)  # fmt: skip
#: Values of ``motion_model``.
MOTION_MODELS: tuple[str, ...] = ("auto", "car", "unicycle")


@dataclass(frozen=True)
class KinematicParams(CostOptions):
    """Settings of the kinematic planner; each may also be given per request in ``request.options``.

    Motion model (`gerona.planning.motion_models`): ``motion_model`` "auto" (``car`` for Ackermann and
    bi-steer robots, ``unicycle`` for differential, skid-steered and omni ones), "car" or "unicycle".
    Car: arcs within the turning radius, searched at r_min·(1 + ``turning_radius_margin`` 0.2) so that the
    smoothed path stays within 1/r_min. Unicycle: straight steps, arcs of ``unicycle_radius_m`` (None: 2 ×
    the step) and 3 × that, straight reverse, and turns on the spot costing ``penalty_rotate`` 0.4 m per
    rad plus ``penalty_rotate_fixed`` 0.25 m each (a half turn 1.5 m: less than a U-turn on arcs); the goal
    heading is then a turn on the spot at the goal (its cost counts, the path ends at the goal position).
    The cost layer and post-processing options are the inherited
    :class:`~gerona.planning.cost_options.CostOptions`: a motion costs its length × (1 + w·cost at its
    end), the 2-D heuristic includes the cost, and the result is post-processed
    (`gerona.planning.smoother`) unless ``smooth`` is False.

    Lattice: ``step_m`` arc length of a motion (m; None: car 0.35·R clipped to [1.5·res, 2 m], R the
    search's turning radius; unicycle the footprint's inscribed radius clipped to [0.2 m, 0.5 m], at least
    1.5·res; ≥ 1.5·cell_m if that is given); ``cell_m`` bin size (m; None: step / 1.5,
    so that every motion leaves its cell — refused otherwise); ``heading_bins`` 72 (the original: 32);
    ``steer_samples`` 5 steering angles per direction (odd).
    Costs (m, the original's model): ``penalty_backward`` 2.5 multiplies reverse motion; ``penalty_turn``
    4.0 multiplies the motion that changes direction (multiplicative, as the original: a switch costs
    (4 − 1)·step extra, 4.6 m for the benchmark car); ``penalty_steer`` 0 adds that fraction of the step
    at full steering; ``penalty_steer_change`` 0.05 that fraction per full-range steering change (costs
    the heuristic does not see make the search wander: measured, 0.05/0.1 cost 2–6× the expansions).
    ``oversearch_distance_m`` 0: after the first goal hit, search on until the popped f exceeds the best
    candidate's cost by this much and return the cheapest (the original returned the closest to the goal).
    Heuristic: ``heuristic_weight`` 1.6 (1 = A* with the admissible heuristic; lattice goals are then
    within w × the optimum, shots within w²); ``nonholonomic_heuristic`` True, within
    ``nonholonomic_range_m`` of the goal (2-D field distance; None: max(3.5·R_min, 10·step), where the
    goal heading matters). Analytic expansion: ``analytic_expansion`` True, ``shot_distance_m`` (None:
    max(10·R_min, 20·step)), ``shot_interval`` 3 expansions (a shot also whenever the search is closer to
    the goal than at any shot before; ×2 back-off per failure, up to ×8).
    Footprint clearance (`gerona.planning.footprint_clearance`): a motion also costs its length ×
    ``footprint_cost_weight`` w_f (0: off; 1.0 in a pivot plan, `gerona.planning.footprint_plan.
    plan_at_pivot`) × max(0, c₀ − clearance) / c₀, c₀ = ``footprint_clearance_m`` 0.12 m,
    the clearance being the footprint's distance to the map at the motion's end pose (the collision margin
    not counted): where the map allows, the plan keeps the box that far from obstacles, and through a gap
    narrower than that it keeps the heading that gives the box the most room (a box turned in a gap swings
    its corners towards the sides, which the cost layer, read at the reference point, does not see); the
    post-processor keeps that clearance (`gerona.planning.smoothing_task.ClearanceFloor`). Turns on the
    spot cost none (measured on tb3_sandbox with the Summit XL: charging their corner travel made the
    searches longer, one first plan in ten ran out of its 20 k expansions). 0 turns it off. The cost is
    ≥ 0: the heuristic stays a bound.
    ``pose_heuristic`` False: True guides the search by the cost to the goal over the footprint's free
    poses (x, y, heading; `gerona.planning.pose_field`) as well — a guide, not a bound; the footprint
    fallback turns it on where the plain search failed.
    Collision: ``collision_margin_m`` 0 grows the footprint; ``collision_step_m`` pose spacing along
    motions (None: max(res/2, 0.1·min(length, width))); ``unknown_is_occupied`` True (the original planned
    through unknown cells). Output: ``path_step_m`` 0.1 m pose spacing of the raw path; ``smooth`` (None:
    on); ``max_expansions`` (None: no limit, else NO_PATH_FOUND).
    """

    step_m: float | None = None
    cell_m: float | None = None
    heading_bins: int = 72
    steer_samples: int = 5
    penalty_backward: float = 2.5
    penalty_turn: float = 4.0
    penalty_steer: float = 0.0
    penalty_steer_change: float = 0.05
    oversearch_distance_m: float = 0.0
    heuristic_weight: float = 1.6
    nonholonomic_heuristic: bool = True
    nonholonomic_range_m: float | None = None
    analytic_expansion: bool = True
    shot_distance_m: float | None = None
    shot_interval: int = 3
    collision_margin_m: float = 0.0
    collision_step_m: float | None = None
    unknown_is_occupied: bool = True
    path_step_m: float = 0.1
    smooth: bool | None = None
    max_expansions: int | None = None
    motion_model: str = "auto"
    penalty_rotate: float = 0.4
    penalty_rotate_fixed: float = 0.25
    turning_radius_margin: float = 0.2
    unicycle_radius_m: float | None = None
    footprint_cost_weight: float = 0.0
    footprint_clearance_m: float = 0.12
    pose_heuristic: bool = False

    def __post_init__(self) -> None:
        for names, what, ok in _RULES:
            for name in names:
                v = getattr(self, name)
                if not ok(v):
                    raise ConfigError(f"kinematic planner: {name} must be {what}, got {v!r}")
        self._check_cost_options("kinematic planner")


__all__ = ["KinematicParams"]
