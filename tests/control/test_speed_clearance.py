"""The narrow-passage speed limit: the footprint box's clearance to the sensed points caps the speed."""

import math

import numpy as np
import pytest

from gerona.control.speed_clearance import NarrowSpeedParams, box_clearance, narrow_speed_cap
from gerona.errors import ConfigError

BOX = np.array([[-0.3, -0.3], [0.4, -0.3], [0.4, 0.3], [-0.3, 0.3]])  # body frame, 0.7 m × 0.6 m


def test_box_clearance_is_the_distance_to_the_nearest_point_and_zero_inside() -> None:
    pts = np.array([[0.0, 0.35], [1.0, 0.0], [0.5, 0.4]])
    assert box_clearance(pts, -0.3, 0.4, -0.3, 0.3) == pytest.approx(0.05)
    assert box_clearance(np.array([[0.1, 0.1]]), -0.3, 0.4, -0.3, 0.3) == 0.0
    assert box_clearance(np.array([[0.7, 0.7]]), -0.3, 0.4, -0.3, 0.3) == pytest.approx(math.hypot(0.3, 0.4))
    assert box_clearance(np.zeros((0, 2)), -0.3, 0.4, -0.3, 0.3) == math.inf


def test_posts_a_few_centimetres_beside_the_footprint_cap_the_speed_and_far_ones_do_not() -> None:
    p = NarrowSpeedParams()
    # two posts abeam, 4 cm from either side: the obstacle term of eq. (3.7)/(5.2) (cos α = 0) ignores them
    gap = np.array([[0.0, 0.34], [0.0, -0.34]])
    cap, c = narrow_speed_cap(p, gap, BOX, reverse=False, desired_mps=1.0)
    assert c == pytest.approx(0.04)
    assert cap == pytest.approx(p.slow_speed_mps + (1.0 - p.slow_speed_mps) * 0.04 / p.clearance_full_m)
    assert cap < 0.3
    far = np.array([[0.0, 0.3 + p.clearance_full_m + 0.01]])
    assert narrow_speed_cap(p, far, BOX, reverse=False, desired_mps=1.0)[0] == pytest.approx(1.0)


def test_the_box_is_stretched_in_the_direction_of_travel() -> None:
    p = NarrowSpeedParams(lookahead_m=0.3)
    ahead = np.array([[0.4 + 0.25, 0.0]])  # 0.25 m ahead of the front: within the look-ahead
    assert narrow_speed_cap(p, ahead, BOX, reverse=False, desired_mps=1.0)[1] == 0.0
    assert narrow_speed_cap(p, ahead, BOX, reverse=True, desired_mps=1.0)[1] == pytest.approx(0.25)
    behind = np.array([[-0.3 - 0.25, 0.0]])
    assert narrow_speed_cap(p, behind, BOX, reverse=True, desired_mps=1.0)[1] == 0.0


@pytest.mark.parametrize("field", ["clearance_full_m", "slow_speed_mps", "lookahead_m"])
def test_bad_settings_name_the_field(field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        NarrowSpeedParams(**{field: -1.0})
