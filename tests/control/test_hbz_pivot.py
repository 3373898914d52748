"""HBZ on a robot whose ICR lies well ahead of its centre (the RMP 440, x_ICR = 0.6 m, thesis eq. 4.62):
an S-bend of a planned path (curvature steps ±0.5 1/m at 1 m/s). The side-slip feed-forward on the local
curvature turns the body only once the curvature has changed; the turn moves the centre outwards by ≈
x_ICR·Δθ_e (measured: 0.66 m on this bend, the bench's collisions beside pillars). On the preview curvature
(`gerona.path.pivot`) the body anticipates the bend and the centre stays on the path."""

import math

import numpy as np
import pytest

import gerona
from gerona.core import RunStatus
from gerona.sim.scenario import parse_scenario


def s_bend(ds: float = 0.05) -> list[list[float]]:
    """2 m straight, 90° left at R = 2 m, 90° right at R = 2 m, 2 m straight (curvature steps)."""
    pts, x, y, th = [[0.0, 0.0]], 0.0, 0.0, 0.0
    for k, n in ((0.0, 40), (0.5, 63), (-0.5, 63), (0.0, 40)):
        for _ in range(n):
            x, y, th = x + ds * math.cos(th), y + ds * math.sin(th), th + k * ds
            pts.append([round(x, 4), round(y, 4)])
    return pts


def worst_error(robot: str, **params: object) -> float:
    data = {
        "name": "s_bend",
        "robot": {"preset": robot},
        "terrain": {"name": "flat", "roughness": 0.0},
        "path": {"points": s_bend()},
        "controller": {"name": "kinematic_hbz", "params": params},
        "speed": 1.0,
        "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
        "sensors": {"pose_source": {"mode": "ground_truth", "encoder_noise_mps": 0.0, "gyro_noise_rps": 0.0}},
        "sim": {"duration_s": 60.0, "max_error_m": 3.0},
    }
    r = gerona.simulate(parse_scenario(data, source="s-bend test"))
    assert r.status is RunStatus.COMPLETED, r.metrics.reason
    return float(np.max(np.abs(r.trajectory["error"])))


@pytest.mark.parametrize(("robot", "bound_m"), [("rmp440", 0.08), ("summit_xl", 0.04)])
def test_an_off_centre_icr_holds_the_path_through_an_s_bend(robot: str, bound_m: float) -> None:
    assert worst_error(robot) < bound_m


def test_the_local_feed_forward_swings_the_rmp_off_the_bend() -> None:
    """The previous law (``slip_preview=False``): the error this module's fix removes."""
    assert worst_error("rmp440", slip_preview=False) > 0.3
