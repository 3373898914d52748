"""Person following (thesis chapter 5, Fig. 5.2): tracking, replanning to the person, local planning and a
target-tracking controller — `PersonFollowingSystem`; `gerona.sim.follow` closes it in the simulator."""

from gerona.following.global_path import GlobalPlan, RollingGridPlanner, straight_path, truncate_path
from gerona.following.system import FollowingParams, FollowingStep, PersonFollowingSystem

__all__ = [
    "FollowingParams",
    "FollowingStep",
    "GlobalPlan",
    "PersonFollowingSystem",
    "RollingGridPlanner",
    "straight_path",
    "truncate_path",
]
