"""Motion models of the kinematic planner: the primitives its Hybrid-A* search expands, and analytic shots.

* ``car`` (Ackermann, bi-steer): exact circular arcs of one step at ``steer_samples`` curvatures in
  [−κ_max, κ_max], forward and (if allowed) reverse; shots are Reeds–Shepp words (Dubins forward only).
  κ_max = tan δ_max / l for Ackermann (rear-axle reference) and 2·tan δ_max / l for bi-steer (both axles
  steer by ±δ, reference point midway; thesis eq. 6.11), searched with a margin (``turning_radius_margin``)
  so that the smoothed path keeps within 1/r_min.
* ``unicycle`` (differential, skid-steer, omni): a straight step and arcs of two radii (gentle and tight),
  forward and (if allowed, penalised) straight reverse, and **turns on the spot** by ±15° (out of a tight
  spot), ±45°, ±90°, ±135° and 180° (measured: ±30° too made the search wander near a goal by a wall),
  costing ``penalty_rotate`` m per rad plus ``penalty_rotate_fixed`` m each (never two in a row);
  shots are "turn, drive straight, turn" to the goal, or Dubins curves of the tight radius where a turn on
  the spot does not fit.

A primitive is a tuple (for the search's inner loop) of: direction (+1, −1; 0 for a turn on the spot), an
index (rows of the steering-change cost table; turns on the spot have their own), κ, the end displacement
(dx, dy, dθ) in the body frame, the box centre at mid-motion (bx, by) and the radius of a disc about it that
holds every footprint of the motion, the collision probe, the cost, the extra cost of a direction switch, its
own index, its length (m), whether it is a turn on the spot, and its output samples (body-frame dx, dy, dθ
arrays at most ``path_step_m`` apart).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.planning.footprint_check import FootprintChecker, arc_displacement

#: Turns on the spot of the unicycle model (rad).
ROTATIONS_RAD = tuple(math.radians(a) for a in (15.0, -15.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0))


@dataclass(frozen=True)
class LineShot:
    """A unicycle shot: turn on the spot by ``turn1``, drive ``length_m`` straight, turn by ``turn2``."""

    turn1: float
    length_m: float
    turn2: float

    def sample(self, start: tuple[float, float, float], step_m: float) -> tuple[np.ndarray, ...]:
        """(x, y, yaw, direction) samples from ``start`` (the turns leave one sample each)."""
        x, y, th = start
        h = th + self.turn1
        n = max(1, math.ceil(self.length_m / step_m - 1e-9))
        t = self.length_m * np.arange(1, n + 1) / n
        xs = np.concatenate(([x, x], x + t * math.cos(h), [x + self.length_m * math.cos(h)]))
        ys = np.concatenate(([y, y], y + t * math.sin(h), [y + self.length_m * math.sin(h)]))
        ths = np.concatenate(([th, h], np.full(n, h), [h + self.turn2]))
        return xs, ys, ths, np.ones(len(xs), dtype=int)


def _output_samples(kappa: float, sigma_m: float, path_step_m: float) -> tuple[np.ndarray, ...]:
    n = max(1, math.ceil(abs(sigma_m) / path_step_m - 1e-9))
    out = [arc_displacement(kappa, sigma_m * k / n) for k in range(1, n + 1)]
    return tuple(np.array(v) for v in zip(*out, strict=True))


def _rotation_probe(checker: FootprintChecker, angle: float, coll_step_m: float) -> tuple:
    """The probe of a turn on the spot: the disc of the footprint's farthest corner about the reference
    point, then poses every ≤ coll_step_m / 2 of corner travel, each grown by half that travel (finer than
    along arcs: a robot wedged between obstacles may only get out by turning a little)."""
    m = max(1, math.ceil(2.0 * abs(angle) * checker.rho_max / coll_step_m - 1e-9))
    samples = np.array([(0.0, 0.0, angle * (k - 0.5) / m) for k in range(1, m + 1)])
    return 0.0, 0.0, checker.rho_max, samples, 0.5 * abs(angle) / m * checker.rho_max


@dataclass(frozen=True)
class MotionSet:
    """Primitives and their steering-change cost table (row: the last primitive's index, column: the next)."""

    prims: list[tuple]
    steer_change: list[list[float]]
    n_steer: int  # indices ≥ this are turns on the spot


def car_primitives(
    p: Any,
    checker: FootprintChecker,
    kappa_max: float,
    max_steer_rad: float,
    step_m: float,
    coll_step_m: float,
    reverse: bool,
) -> MotionSet:
    """Arcs at ``steer_samples`` curvatures in [−κ_max, κ_max] (κ = κ_max·tan δ / tan δ_max, δ evenly
    spaced), forward and (``reverse``) backward, costs as the original (original-framework §10.2)."""
    n = p.steer_samples
    fractions = [2.0 * i / (n - 1) - 1.0 for i in range(n)]
    prims: list[tuple] = []
    for d in (1, -1) if reverse else (1,):
        dir_cost = step_m * (p.penalty_backward if d < 0 else 1.0)
        for si, f in enumerate(fractions):
            kappa = kappa_max * math.tan(f * max_steer_rad) / math.tan(max_steer_rad)
            probe = checker.arc_probe(kappa, d * step_m, coll_step_m)
            cost = dir_cost + p.penalty_steer * step_m * abs(f)
            end = arc_displacement(kappa, d * step_m)
            sw_extra = (p.penalty_turn - 1.0) * dir_cost
            out = _output_samples(kappa, d * step_m, p.path_step_m)
            prims.append(
                (d, si, kappa, *end, *probe[:3], probe, cost, sw_extra, len(prims), step_m, False, out)
            )
    change = [[p.penalty_steer_change * step_m * abs(a - b) / 2.0 for b in fractions] for a in fractions]
    return MotionSet(prims, change, n)


def unicycle_primitives(
    p: Any, checker: FootprintChecker, radius_m: float, step_m: float, coll_step_m: float, reverse: bool
) -> MotionSet:
    """Straight, gentle (3·``radius_m``) and tight (``radius_m``) arcs forward, straight reverse
    (``reverse``), and the turns on the spot of :data:`ROTATIONS_RAD`."""
    kappas = [0.0, 1.0 / (3.0 * radius_m), -1.0 / (3.0 * radius_m), 1.0 / radius_m, -1.0 / radius_m]
    prims: list[tuple] = []
    for si, kappa in enumerate(kappas):
        probe = checker.arc_probe(kappa, step_m, coll_step_m)
        cost = step_m * (1.0 + p.penalty_steer * abs(kappa) * radius_m)
        end = arc_displacement(kappa, step_m)
        out = _output_samples(kappa, step_m, p.path_step_m)
        prims.append((1, si, kappa, *end, *probe[:3], probe, cost, (p.penalty_turn - 1.0) * step_m,
                      len(prims), step_m, False, out))  # fmt: skip
    if reverse:
        probe = checker.arc_probe(0.0, -step_m, coll_step_m)
        dir_cost = step_m * p.penalty_backward
        out = _output_samples(0.0, -step_m, p.path_step_m)
        prims.append((-1, 0, 0.0, -step_m, 0.0, 0.0, *probe[:3], probe, dir_cost,
                      (p.penalty_turn - 1.0) * dir_cost, len(prims), step_m, False, out))  # fmt: skip
    n = len(kappas)
    for k, angle in enumerate(ROTATIONS_RAD):
        probe = _rotation_probe(checker, angle, coll_step_m)
        cost = p.penalty_rotate * abs(angle) + p.penalty_rotate_fixed
        out = (np.zeros(1), np.zeros(1), np.array([angle]))
        prims.append(
            (0, n + k, 0.0, 0.0, 0.0, angle, *probe[:3], probe, cost, 0.0, len(prims), 0.0, True, out)
        )
    size = n + len(ROTATIONS_RAD)
    span = 2.0 / radius_m
    change = [[0.0] * size for _ in range(size)]
    for a in range(n):
        for b in range(n):
            change[a][b] = p.penalty_steer_change * step_m * abs(kappas[a] - kappas[b]) / span
    return MotionSet(prims, change, n)


def rotation_cost(p: Any, angle: float) -> float:
    """The cost (m) of a turn on the spot by ``angle`` (rad); 0 for no turn."""
    a = abs(angle)
    return 0.0 if a < 1e-9 else p.penalty_rotate * a + p.penalty_rotate_fixed
