"""The conformance check every registered controller must pass (compare gymnasium's ``check_env``).

For every supported (controller, kinematics) pair, in ideal conditions (gerona.testing): starting 0.5 m
off the path and 30° askew, on a straight line, a circle (R = 3 m) and a lemniscate (a = 6 m), the run
completes, the lateral error settles below 5 cm, the robot stops within 0.2 m of the goal and at mid-run
drives forwards; pairs that drive in reverse do the same backwards (and drive backwards at mid-run)
(:func:`gerona.testing.conformance_failures`). New controllers are picked up from the registry
automatically; this is the one place the default-parameter conformance runs happen (the per-controller
files check other parameter sets and tighter, controller-specific properties). Target trackers follow a
person, not a path: their checks are :func:`gerona.testing.target_tracking_failures`, in their own files.
"""

import dataclasses

import pytest

from gerona.control import registered
from gerona.errors import ConfigError
from gerona.robots import Kinematics
from gerona.testing import (
    PATHS,
    conformance_cases,
    conformance_failures,
    conformance_failures_of,
    end_of_path_failures,
    ideal_run,
)

CASES: list[tuple[str, Kinematics, bool, str]] = []
CASE_IDS: list[str] = []
END_CASES: list[tuple[str, Kinematics]] = []
for _name, _cls in registered().items():
    if not _cls.target_tracking:
        _cases, _ids = conformance_cases(_name)
        CASES += [(_name, *c) for c in _cases]
        CASE_IDS += [f"{_name}-{i}" for i in _ids]
        END_CASES += [(_name, k) for k in sorted(_cls.supports)]


def test_every_family_of_the_thesis_is_registered() -> None:
    names = set(registered())
    for n in (
        "ackermann_inputscaling",
        "2steer_inputscaling",
        "unicycle_inputscaling",
        "ackermann_purepursuit",
        "2steer_purepursuit",
        "ackermann_stanley",
        "2steer_stanley",
        "ackermann_pid",
        "ackermann_orthexp",
        "differential_orthexp",
        "omnidrive_orthexp",
        "kinematic_hbz",
        "kinematic_slp",
        "pbr",
        "ekm",
        "dynamic_hbz",
    ):
        assert n in names, n


@pytest.mark.parametrize(("name", "kin", "reverse", "path"), CASES, ids=CASE_IDS)
def test_converges_and_stops_at_goal(name: str, kin: Kinematics, reverse: bool, path: str) -> None:
    assert not conformance_failures(name, kin, path, reverse=reverse)


@pytest.mark.parametrize(("name", "kin"), END_CASES, ids=[f"{n}-{k.value}" for n, k in END_CASES])
def test_at_the_end_the_controller_stops_and_the_follower_decides(name: str, kin: Kinematics) -> None:
    """Projecting onto the end is no success: 1 m beside the end point or 5 m past it the controller stops
    (END_OF_PATH) and the follower ends the task unsuccessfully; 2 cm before it, having driven, success."""
    assert not end_of_path_failures(name, kin)


def test_the_cases_cover_every_kinematics_direction_and_path() -> None:
    """conformance_cases: each supported kinematics × each direction it drives × each path, in order."""
    cases, ids = conformance_cases("ackermann_stanley")  # Ackermann and bi-steer, reverses
    assert len(cases) == len(ids) == 2 * 2 * len(PATHS)
    assert cases[0] == (Kinematics.ACKERMANN, False, "line") and ids[0] == "ackermann-fwd-line"
    assert ids[-1] == "bi_steer-rev-lemniscate"
    # no reverse: the EKM; an omni robot's every direction is forward for it
    assert [r for _, r, _ in conformance_cases("ekm")[0]] == [False] * len(PATHS)
    assert not any(r for k, r, _ in conformance_cases("potential_field")[0] if k is Kinematics.OMNI)
    with pytest.raises(ConfigError, match="unknown controller 'no_such'"):
        conformance_cases("no_such")


def test_the_check_names_what_failed() -> None:
    """conformance_failures_of: one reason per failed check (the passing runs are the cases above)."""
    r = ideal_run("kinematic_hbz", Kinematics.DIFFERENTIAL, "line", duration_s=3.0)  # stopped after 3 s
    fails = conformance_failures_of(r, reverse=True)  # and checked as if the path were reversed
    assert len(fails) == 4, fails
    assert fails[0] == "run timeout: duration 3 s elapsed"
    assert "settled lateral error inf m" in fails[1] and "from the goal" in fails[2]
    assert "on a reversed path" in fails[3]
    empty = dataclasses.replace(r, trajectory={k: v[:0] for k, v in r.trajectory.items()})
    assert conformance_failures_of(empty)[-1] == "the run recorded no trajectory"  # no IndexError


TT_NAMES = sorted(n for n, c in registered().items() if c.target_tracking)


@pytest.mark.parametrize("name", TT_NAMES)
def test_a_target_tracker_declares_its_gap_and_whether_it_follows_local_paths(name: str) -> None:
    """Person following sets the gap parameter the controller names (no guessing among field names) and
    keeps the local planner by the controller's ``uses_local_planner``: each target tracker declares both
    in its own class, and the named gap is a float field of its parameters."""
    cls = registered()[name]
    assert "gap_param" in vars(cls) and "uses_local_planner" in vars(cls), name
    assert isinstance(cls.uses_local_planner, bool)
    assert cls.gap_param is not None
    gap = {f.name: f for f in dataclasses.fields(cls.Params)}.get(cls.gap_param)
    assert gap is not None, f"{name}: {cls.gap_param!r} is no field of {cls.Params.__name__}"
    assert gap.type in (float, "float"), (name, gap.type)


def test_only_hbz_tt_follows_the_local_planners_paths() -> None:
    assert [n for n in TT_NAMES if registered()[n].uses_local_planner] == ["kinematic_hbz_tt"]
    followers = [c for c in registered().values() if not c.target_tracking]
    assert not any(c.gap_param or c.uses_local_planner for c in followers)
