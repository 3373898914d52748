"""MPPI commands, to rounding, what it commanded in recorded closed-loop runs
(``tests/data/mppi_commands.npz``): a change made for structure or speed must not change what it commands.

Recorded before `MPPI.compute` was split into named steps (the obstacle, path and control costs, the new
mean): the random field (the cloud's critics, the blocked reference), the Ackermann U-curve (the bicycle
model) and the omni U-curve, 1.2 s each."""

from pathlib import Path

import numpy as np
import pytest

from gerona.sim import simulate
from gerona.sim.runner import resolve_scenario

DATA = Path(__file__).resolve().parents[1] / "data" / "mppi_commands.npz"
CASES = ("summit_random_field", "ackermann_u_curve", "omni_u_curve")


def commands(case: str) -> dict[str, np.ndarray]:
    """The run's command columns and its true poses."""
    scn = resolve_scenario(case).with_overrides(controller="mppi", duration_s=1.2)
    traj = simulate(scn).trajectory
    return {k: v for k, v in traj.items() if k.startswith("cmd_") or k in ("x", "y", "yaw")}


def record() -> None:  # the recording (run once, with MPPI as it stood)
    np.savez_compressed(DATA, **{f"{c}:{k}": v for c in CASES for k, v in commands(c).items()})  # type: ignore[arg-type]


@pytest.mark.parametrize("case", CASES)
def test_commands_are_those_of_the_recorded_runs_to_rounding(case: str) -> None:
    got = commands(case)
    with np.load(DATA) as d:
        want = {k.split(":", 1)[1]: d[k] for k in d.files if k.startswith(f"{case}:")}
    assert sorted(want) == sorted(got) and len(want["x"]) > 50
    for k, v in got.items():
        # to rounding: a newer numpy sums in another order (2.4: ≤ 1e-15 on the cloud cases, ≤ 1e-8 on the
        # Ackermann U-curve after 1.2 s of closed loop); a changed cost or step differs by far more
        assert np.allclose(want[k], v, rtol=0.0, atol=1e-6), (k, float(np.max(np.abs(want[k] - v))))
