"""gerona.testing's person-following checks (:func:`gerona.testing.target_tracking_failures`) for the
target-tracking controllers that run on :func:`gerona.testing.follow_target`: ``"stop"`` on every robot
each supports, the other cases on the differential robot. Slowing and stopping with the person (at rest
1.75–1.84 m behind, measured), an abrupt stop at 1 m/s, a person coming back (a stop at l − margin), a lost
target (a stop, then following resumes). HBZ-TT is checked with its Kalman-tracker harness in
``test_hbz_tt.py``; the controllers' own behaviour in ``test_dwa_tt.py`` / ``test_potential_field_tt.py``.
"""

import pytest

from gerona.control import registered
from gerona.testing import IDEAL_ROBOT, target_tracking_failures

CONTROLLERS = ("dynamic_window_tt", "potential_field_tt")
CASES = [
    (name, "stop", IDEAL_ROBOT[kin]) for name in CONTROLLERS for kin in sorted(registered()[name].supports)
] + [(name, case, "differential") for name in CONTROLLERS for case in ("abrupt_stop", "comes_back", "lost")]


@pytest.mark.parametrize(("name", "case", "robot"), CASES, ids=["-".join(c) for c in CASES])
def test_person_following_checks(name: str, case: str, robot: str) -> None:
    assert not target_tracking_failures(name, case, robot)
