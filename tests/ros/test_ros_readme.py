"""The README's ROS commands ("Use with ROS"), read from the README (`readme_commands`) and run as written
against real ROS 1: a command line is given to the process unchanged except where a test must choose (the
master's port, the Python under test).

(a) "Try it": ``roslaunch gerona_ros demo.launch`` — the launch package the README's install puts in
    ``/usr/share/gerona_ros`` (``scripts/install-ros.sh``, which CI runs too; checked to be this checkout's
    ``ros/gerona_ros``), with ``ROS_MASTER_URI`` on a free port (roslaunch starts its roscore there) and
    the nodes on the Python under test (``$GERONA_PYTHON``, this checkout's ``src`` first); then the
    README's ``rostopic pub -1 /move_base_simple/goal …`` and ``rostopic echo -n 1 /move_base/result``:
    status 3 (SUCCEEDED), the robot standing at the goal, facing it.
(b) the three terminals: ``roscore`` (``-p``: a free port; roscore does not take the port from
    ``ROS_MASTER_URI``), the venv's ``gerona ros-sim`` and ``gerona ros-node`` with ``ROS_MASTER_URI``
    pointing at it; then the same two ``rostopic`` lines.
(c) the stock action client snippet (the README's ```python block with ``SimpleActionClient``) under
    ``/usr/bin/python3`` on (b)'s graph: it prints 3.

``rostopic`` and the snippet run with the system's Python environment (`ros_graph.system_env`). The
commands that install (apt-get, the clone, the venv, ``install-ros.sh``) are checked by
``tests/test_readme.py``; CI runs the installation itself before the tests.
"""

from __future__ import annotations

import math
import shlex
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from readme_commands import README, REPO, blocks, kind, readme_commands
from ros_graph import Graph, free_port, process_env, system_env, wait_for, wait_master, yaml_messages

# (rospy's notifyAll() DeprecationWarning: filtered for the whole suite, pyproject.toml)
pytestmark = pytest.mark.xdist_group("ros_readme")  # the commands run in order, against one master

#: At the goal: the planner's goal tolerance (0.1 m) plus what a skid-steered Summit XL moves while it
#: turns on the spot about its ICRs to the goal's heading (≈ 0.12 m measured on each README goal).
XY_TOL_M = 0.3
#: The heading: the node's navigation.yaw_goal_tolerance_rad (0.1) plus what the braking adds.
YAW_TOL_RAD = 0.12
SUCCEEDED = 3  # actionlib_msgs/GoalStatus
#: Wall seconds a README goal may take (≈ 13 s measured at the demo's real-time factor 1).
GOAL_TIMEOUT_S = 120.0


def _ros_blocks() -> list[list[str]]:
    """The commands of each README block that has ROS commands, in README order."""
    out: dict[int, list[str]] = {}
    for block, line in readme_commands():
        if kind(block, line) == "ros":
            out.setdefault(block, []).append(line)
    return list(out.values())


def _block(first: str) -> list[str]:
    found = [b for b in _ros_blocks() if shlex.split(b[0])[0] == first]
    assert len(found) == 1, f"the README has {len(found)} ROS blocks starting with {first!r}"
    return found[0]


def _client_snippet() -> str:
    found = [b for b in blocks(README.read_text(encoding="utf-8"), "python") if "SimpleActionClient" in b]
    assert len(found) == 1, "the README has no (or more than one) stock action client snippet"
    return found[0]


def _argv(line: str, port: int) -> list[str]:
    """A README command line as the argument vector run: the venv's programs (``.venv/bin/X``) are those
    of the Python under test, and ``roscore`` gets the test's port."""
    words = shlex.split(line)
    if words[0].startswith(".venv/bin/"):
        words[0] = str(Path(sys.executable).parent / Path(words[0]).name)
    if words == ["roscore"]:
        words += ["-p", str(port)]
    return words


def _goal_of(pub_line: str) -> tuple[float, float, float]:
    """x, y, yaw of the PoseStamped the README's ``rostopic pub`` line sends."""
    pose = yaml.safe_load(shlex.split(pub_line)[-1])["pose"]
    p, q = pose["position"], pose["orientation"]
    return p.get("x", 0.0), p.get("y", 0.0), 2.0 * math.atan2(q.get("z", 0.0), q.get("w", 1.0))


def _run(graph: Graph, argv: list[str], timeout_s: float, cwd: Path | None = None) -> str:
    """``argv`` to its end with the system's ROS environment; its stdout. Fails with the graph's logs when
    it does not end in time or fails."""
    try:
        res = subprocess.run(
            argv, env=system_env(graph.env), cwd=cwd, capture_output=True, text=True, timeout=timeout_s
        )
    except subprocess.TimeoutExpired as exc:
        logs = "\n".join(f"--- {n}\n{graph.log(n)}" for n, _ in graph.procs)
        pytest.fail(f"{shlex.join(argv)}: not done after {timeout_s:g} s ({exc.stderr!r})\n{logs}")
    assert res.returncode == 0, (shlex.join(argv), res.stdout[-2000:], res.stderr[-2000:])
    return res.stdout


def _ready(uri: str) -> bool:
    """ros-node takes goals on move_base_simple/goal and ros-sim publishes odometry."""
    import rosgraph

    try:
        pubs, subs, _ = rosgraph.Master("/gerona_readme_probe", master_uri=uri).getSystemState()
    except Exception:
        return False  # the master is not up yet
    return any(t == "/move_base_simple/goal" and n for t, n in subs) and any(t == "/odom" for t, _ in pubs)


def _send_the_readme_goal(graph: Graph, pub_line: str, echo_line: str) -> None:
    """The README's pub line, then its echo line, in that order as a user types them; the result is
    SUCCEEDED and the robot stands at the goal, facing its heading."""
    wait_for(lambda: _ready(graph.uri), 90, "ros-node and ros-sim on the master", graph)
    t0 = time.monotonic()
    _run(graph, _argv(pub_line, 0), 60)
    results = yaml_messages(_run(graph, _argv(echo_line, 0), GOAL_TIMEOUT_S))
    print(f"README goal: SUCCEEDED after {time.monotonic() - t0:.1f} s")
    assert len(results) == 1 and results[0]["status"]["status"] == SUCCEEDED, results
    x, y, yaw = _goal_of(pub_line)
    odom = yaml_messages(_run(graph, ["rostopic", "echo", "-n", "1", "/ground_truth/odom"], 30))[0]
    p, q = odom["pose"]["pose"]["position"], odom["pose"]["pose"]["orientation"]
    assert math.hypot(p["x"] - x, p["y"] - y) < XY_TOL_M, (p, (x, y))
    robot_yaw = 2.0 * math.atan2(q["z"], q["w"])
    assert abs(math.remainder(robot_yaw - yaw, 2 * math.pi)) < YAW_TOL_RAD, (robot_yaw, yaw)


def _same_tree(a: Path, b: Path, ignore: tuple[str, ...]) -> bool:
    def files(d: Path) -> dict[str, bytes]:
        return {str(f.relative_to(d)): f.read_bytes() for f in d.rglob("*") if f.is_file()}

    fa, fb = files(a), files(b)
    for name in ignore:
        fa.pop(name, None)
        fb.pop(name, None)
    return fa == fb


def test_the_ros_tests_run_every_ros_command_of_the_readme() -> None:
    """The ROS commands are the two blocks this module runs, in the forms it runs them; the client snippet
    is there; the pub line's goal faces +y, as the README says the robot ends."""
    try_it, terminals = _ros_blocks()
    assert [shlex.split(c)[:2] for c in try_it] == [["roslaunch", "gerona_ros"], ["rostopic", "pub"],
                                                    ["rostopic", "echo"]], try_it  # fmt: skip
    assert "/move_base_simple/goal" in try_it[1] and "/move_base/result" in try_it[2], try_it
    assert [shlex.split(c) for c in terminals] == [
        ["roscore"],
        [".venv/bin/gerona", "ros-sim"],
        [".venv/bin/gerona", "ros-node"],
    ], terminals
    assert abs(_goal_of(try_it[1])[2] - math.pi / 2) < 1e-3, try_it[1]  # "facing +y"
    assert "print(client.get_state())" in _client_snippet()


@pytest.mark.slow
def test_try_it_roslaunch_of_the_demo_then_the_readme_goal_succeeds(ros: None, tmp_path: Path) -> None:
    launch, pub_line, echo_line = _block("roslaunch")
    port = free_port()
    uri = f"http://127.0.0.1:{port}"
    env = {**process_env(uri, tmp_path), "GERONA_PYTHON": sys.executable}
    graph = Graph(uri, env, tmp_path)
    files = _run(graph, [*_argv(launch, port), "--files"], 60).split()
    installed = Path(files[0]).parents[1]
    assert _same_tree(installed, REPO / "ros" / "gerona_ros", ignore=("python",)), (
        f"`{launch}` runs {installed}, not this checkout's ros/gerona_ros: sudo bash scripts/install-ros.sh"
    )
    t0 = time.monotonic()
    try:
        graph.start("roslaunch", _argv(launch, port))
        wait_for(lambda: wait_master(uri, 1.0), 60, "the roscore roslaunch starts", graph)
        _send_the_readme_goal(graph, pub_line, echo_line)
    finally:
        graph.stop_all()
    print(f"README try-it: {time.monotonic() - t0:.1f} s")


@pytest.fixture(scope="module")
def terminals(ros_session: None, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Graph]:
    """The README's three terminals: roscore, the venv's gerona ros-sim and gerona ros-node on it."""
    logs = tmp_path_factory.mktemp("terminals")
    port = free_port()
    uri = f"http://127.0.0.1:{port}"
    graph = Graph(uri, process_env(uri, logs), logs)
    roscore, *nodes = _block("roscore")
    try:
        graph.start("roscore", _argv(roscore, port))
        wait_for(lambda: wait_master(uri, 1.0), 60, "roscore", graph)
        for line in nodes:
            graph.start(shlex.split(line)[1], _argv(line, port))
        yield graph
    finally:
        graph.stop_all()


@pytest.mark.slow
def test_the_three_terminals_then_the_readme_goal_succeeds(terminals: Graph) -> None:
    _, pub_line, echo_line = _block("roslaunch")
    _send_the_readme_goal(terminals, pub_line, echo_line)


@pytest.mark.slow
def test_the_stock_action_client_snippet_prints_succeeded(terminals: Graph, tmp_path: Path) -> None:
    wait_for(lambda: _ready(terminals.uri), 90, "ros-node and ros-sim on the master", terminals)
    script = tmp_path / "send_goal.py"
    script.write_text(_client_snippet())
    t0 = time.monotonic()
    out = _run(terminals, ["/usr/bin/python3", str(script)], GOAL_TIMEOUT_S, cwd=tmp_path)
    print(f"README action client: {time.monotonic() - t0:.1f} s")
    assert out.split() == [str(SUCCEEDED)], out
