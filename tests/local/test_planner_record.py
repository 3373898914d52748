"""The local planner gives, bit for bit, the plans recorded in ``tests/data/local_plans.npz``: a change
made for structure or speed must not change what it plans.

Recorded before the planning cycle (`LocalPlanner._plan`) and the restructuring (`restructure`) were split
into named steps: a 30 m line and the oval, boxes of cloud points ahead (every other cycle none on one
seed), the default variant (restructured, ranked by value with a global-path target and the consistency
term), the same ranked by score (the original), and the restructured BFS without targets."""

from pathlib import Path

import numpy as np
import pytest

from gerona.geometry import Pose2D, Twist2D
from gerona.local import LocalPlanner
from gerona.observation import Observation
from gerona.path import oval, straight
from gerona.robots import get_preset

DATA = Path(__file__).resolve().parents[1] / "data" / "local_plans.npz"
CASES = {
    "default": {},
    "score": {"restructure_rank": "score"},
    "bfsr": {"variant": "hs_bfsr", "path_targets": 0, "consistency_weight": 0.0},
}
SEEDS = (0, 1, 2)
CYCLES = 12


def plans(case: str, seed: int) -> dict[str, np.ndarray]:
    """The plans of one case and seed: per cycle the status, the reason, the tree size, the search's
    expansions, the chosen score, restructured or not; the waypoints and the path samples (stacked)."""
    robot = get_preset("summit_xl")
    rng = np.random.default_rng(seed)
    lp = LocalPlanner(robot, CASES[case])
    path = oval() if seed == 2 else straight(length_m=30.0)
    lp.set_global_path(path)
    lp.set_velocity(1.5 + seed)
    seg = path[0]
    status, reason, numbers, wps, n_wp, xy, n_xy = [], [], [], [], [], [], []
    for k in range(CYCLES):
        i = int(np.searchsorted(seg.s, min(seg.length - 0.5, 0.6 * k)))
        pose = Pose2D(
            float(seg.x[i]) + rng.normal(0, 0.2),
            float(seg.y[i]) + rng.normal(0, 0.2),
            float(seg.theta[i]) + rng.normal(0, 0.1),
        )
        boxes = [
            np.column_stack((cx + rng.uniform(-0.3, 0.3, 20), cy + rng.uniform(-0.3, 0.3, 20)))
            for cx, cy in zip(rng.uniform(1.0, 6.0, 3), rng.uniform(-1.5, 1.5, 3), strict=True)
        ]
        cloud = np.vstack(boxes) if seed != 1 or k % 2 else np.zeros((0, 2))
        r = lp.plan(Observation(0.1 * k, pose, Twist2D(1.0 + 0.5 * seed, 0.0, 0.0), obstacles=cloud), 0.1 * k)
        status.append(str(r.status))
        reason.append(r.reason)
        numbers.append((r.nodes, r.expansions, r.best_score, float(r.restructured)))
        wps.append(r.waypoints.reshape(-1, 3))
        n_wp.append(len(wps[-1]))
        pts = np.vstack([p.xy for p in r.path]) if r.path is not None else np.zeros((0, 2))
        xy.append(pts)
        n_xy.append(len(pts))
    return {
        "status": np.array(status),
        "reason": np.array(reason),
        "numbers": np.array(numbers, dtype=float),
        "waypoints": np.vstack(wps),
        "n_waypoints": np.array(n_wp),
        "xy": np.vstack(xy),
        "n_xy": np.array(n_xy),
    }


def record() -> None:  # the recording (run once, with the planner as it stood)
    out = {f"{c}_{s}_{k}": v for c in CASES for s in SEEDS for k, v in plans(c, s).items()}
    np.savez_compressed(DATA, **out)  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", list(CASES))
def test_plans_are_bit_for_bit_those_recorded(case: str, seed: int) -> None:
    got = plans(case, seed)
    with np.load(DATA) as d:
        for key, value in got.items():
            want = d[f"{case}_{seed}_{key}"]
            assert want.shape == value.shape, key
            assert np.array_equal(want, value, equal_nan=value.dtype.kind == "f"), key  # exactly


def test_the_recording_covers_restructured_tree_and_global_path_plans() -> None:
    with np.load(DATA) as d:
        restructured = sum(int(d[f"{c}_{s}_numbers"][:, 3].sum()) for c in CASES for s in SEEDS)
        reasons = [str(v) for c in CASES for s in SEEDS for v in d[f"{c}_{s}_reason"]]
    assert restructured >= 20
    assert any(r.endswith(" arcs)") for r in reasons)  # a tree path not replaced by one arc
    assert any(r.startswith("the global path is clear") for r in reasons)
