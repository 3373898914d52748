"""Every command of the README runs as written (the slow ones with their quick option), in README order,
in one scratch folder, so that a file one command writes (``run.mcap``, ``run.csv``) is there for the
next; and the README's scenario example is the file it names and completes.

How each command is run (`readme_commands` reads them and gives each its kind):
- ``.venv/bin/gerona …``: in-process through the CLI (`typer`'s runner) with the same arguments; a command
  that simulates for a long time gets its quick option (`QUICK`), which the test says it added;
- ``.venv/bin/python benchmarks/X.py …``: the script in a subprocess with its quick arguments;
- the two set-up commands (the first block): the demo part of the first runs; the second is this suite;
- commands that install the system (``apt-get install``, ``git clone``, the venv and ``pip install`` of
  an extra, ``bash scripts/install-ros.sh``) are not executed: they need root, the network and a clean
  machine, and CI does exactly that before the tests (``.ci/run`` runs ``scripts/install.sh`` and
  ``scripts/install-ros.sh``). What can be checked without installing is (`check_install`): the extras
  named exist in ``pyproject.toml``, the scripts named exist and are the ones ``.ci/run`` calls, the
  ``apt-get`` packages exist in Debian (``apt-cache show``), the clone is the folder the block goes on in;
- ROS commands (``roscore``, ``roslaunch``, ``rostopic``, ``ros-sim``, ``ros-node``): run as written by
  ``tests/ros/test_ros_readme.py`` against a real master (the ROS part of CI); not here.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from gerona.cli.main import app
from readme_commands import README, REPO, blocks, commands, kind, parts, readme_commands

#: The commands share one scratch folder and run in README order: one worker of a parallel run takes them all.
pytestmark = pytest.mark.xdist_group("readme")

#: Quick versions of the commands that simulate for long: (first words of the command, extra arguments,
#: arguments dropped with their value). Applied to the first matching entry only.
QUICK: list[tuple[tuple[str, ...], list[str], tuple[str, ...]]] = [
    (("bench",), ["--quick"], ("--seeds", "--long-seeds")),
    (("run",), ["--duration", "10"], ("--duration",)),
    (("follow",), ["--duration", "10"], ("--duration",)),
    (("identify", "--simulate", "drive.bag"), [], ()),  # a fixed MuJoCo drive (≈ 70 s simulated, ≈ 10 s)
    (("identify", "--simulate"), ["--duration", "20"], ("--duration",)),
    (("report",), ["--quick"], ()),
]


def quick(args: list[str]) -> tuple[list[str], bool]:
    """``args`` with their quick option (and the dropped options' values removed); True if changed."""
    for (command, *flags), extra, dropped in QUICK:
        if args[:1] != [command] or not all(f in args for f in flags):
            continue
        kept: list[str] = []
        it = iter(args)
        for a in it:
            if a in dropped:
                next(it, None)  # its value
            else:
                kept.append(a)
        if "--quick" in extra and "--quick" in kept:
            return kept, kept != args
        return [*kept, *extra], True
    return args, False


ALL = readme_commands()
#: What this module runs: every command but the ROS ones (tests/ros/test_ros_readme.py runs those).
RUN_HERE = [(block, line) for block, line in ALL if kind(block, line) != "ros"]


def check_install(line: str, repo: Path = REPO) -> list[str]:
    """What is wrong with an install command of the README of ``repo`` that can be seen without running it
    (see the module docstring)."""
    problems = []
    steps = parts(line)
    for i, words in enumerate(steps):
        if words[:2] in (["apt-get", "install"], ["apt", "install"]):
            for pkg in (w for w in words[2:] if not w.startswith("-")):
                res = subprocess.run(["apt-cache", "show", pkg], capture_output=True, text=True)
                if res.returncode != 0 or f"Package: {pkg}" not in res.stdout:
                    problems.append(f"apt package {pkg!r} is not in Debian: {res.stderr.strip()}")
        elif words[:2] == ["git", "clone"]:
            nxt = steps[i + 1] if i + 1 < len(steps) else []
            if nxt != ["cd", words[-1]]:
                problems.append(f"the clone {words[-1]!r} is not the folder the block goes on in: {nxt}")
        elif words[:1] == ["cd"]:
            continue  # checked with its clone
        elif words[1:3] == ["-m", "venv"]:
            if words[3:] != [".venv"]:
                problems.append(f"the venv is not .venv, the one every other command uses: {words}")
        elif words[0].endswith("/pip") or words[1:3] == ["-m", "pip"]:
            problems += _check_extras(words, repo)
        elif words[:1] == ["bash"]:
            script = words[1]
            if not (repo / script).is_file():
                problems.append(f"{script}: no such file")
            if script not in (repo / ".ci" / "run").read_text():
                problems.append(f"{script} is not one of the scripts .ci/run runs")
        else:
            problems.append(f"a step the test does not know: {words}")
    return problems


def _check_extras(words: list[str], repo: Path) -> list[str]:
    target = next((w for w in words if w.startswith(".[") or w == "."), None)
    if target is None:
        return [f"not an install of this project (. or .[extras]): {words}"]
    named = re.fullmatch(r"\.(?:\[([\w,-]+)\])?", target)
    if named is None:
        return [f"cannot read the extras of {target!r}"]
    extras = tomllib.loads((repo / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    wanted = named.group(1).split(",") if named.group(1) else []
    return [f"no extra {e!r} in pyproject.toml" for e in wanted if e not in extras]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One folder for all commands, with the repository's example and data folders where the README's
    relative paths expect them."""
    d = tmp_path_factory.mktemp("readme")
    for name in ("examples", "benchmarks"):
        (d / name).symlink_to(REPO / name)
    return d


def test_the_readme_has_exactly_two_setup_commands_and_they_are_the_ones_ci_runs() -> None:
    setup = [line for block, line in ALL if block == 0]
    assert len(setup) == 2, setup
    assert setup[0].endswith(".venv/bin/gerona demo") and "pip install -e '.[dev]'" in setup[0]
    assert setup[1] == "bash scripts/test.sh"
    assert "scripts/test.sh" in (REPO / ".ci" / "run").read_text()


def test_every_command_is_of_a_known_kind() -> None:
    unknown = [line for block, line in ALL if kind(block, line) == "other"]
    assert not unknown, f"README commands this test does not know how to run: {unknown}"


def test_a_command_continued_with_a_backslash_is_one_command_and_comments_are_dropped() -> None:
    text = (
        "```bash\nrostopic pub -1 /goal geometry_msgs/PoseStamped \\\n  '{header: {frame_id: map}}'"
        "   # the goal\n# a comment line\n\n.venv/bin/gerona scenarios  # one line each\n```\n"
    )
    assert commands(text) == [
        (0, "rostopic pub -1 /goal geometry_msgs/PoseStamped '{header: {frame_id: map}}'"),
        (0, ".venv/bin/gerona scenarios"),
    ]
    with pytest.raises(ValueError, match="backslash"):
        commands("```bash\nroscore \\\n```\n")


def test_the_kinds_of_install_ros_and_other_commands() -> None:
    assert kind(3, "sudo apt-get install -y git python3-venv") == "install"
    assert kind(3, "git clone <this repository> gerona && cd gerona") == "install"
    assert kind(3, "python3 -m venv .venv && .venv/bin/pip install -e '.[ros,live]'") == "install"
    assert kind(3, "sudo bash scripts/install-ros.sh") == "install"
    assert kind(3, "rostopic echo -n 1 /move_base/result") == "ros"
    assert kind(3, ".venv/bin/gerona ros-node") == "ros"
    assert kind(3, ".venv/bin/gerona run x") == "gerona"
    assert kind(3, "make world") == "other"


def test_check_install_names_what_the_install_commands_get_wrong(tmp_path: Path) -> None:
    assert check_install("python3 -m venv .venv && .venv/bin/pip install -e '.[ros,live]'") == []
    assert check_install("sudo bash scripts/install-ros.sh") == []
    assert check_install("git clone <this repository> gerona && cd gerona") == []
    bad_extra = check_install(".venv/bin/pip install -e '.[ros,nosuch]'")
    assert bad_extra == ["no extra 'nosuch' in pyproject.toml"], bad_extra
    (tmp_path / ".ci").mkdir()
    (tmp_path / ".ci" / "run").write_text("bash scripts/install.sh\n")
    (tmp_path / "scripts").mkdir()
    (tmp_path / "scripts" / "install-ros.sh").write_text("exit 0\n")
    assert check_install("sudo bash scripts/install-ros.sh", tmp_path) == [
        "scripts/install-ros.sh is not one of the scripts .ci/run runs"
    ]
    assert "no such file" in check_install("sudo bash scripts/install-nothing.sh")[0]
    assert "not the folder" in check_install("git clone <this repository> gerona && cd src")[0]
    assert "does not know" in check_install("sudo make install")[0]
    if shutil.which("apt-cache") is not None:
        assert check_install("sudo apt-get install -y git") == []
        bad = check_install("sudo apt-get install -y git gerona-no-such-package")
        assert len(bad) == 1 and "'gerona-no-such-package'" in bad[0], bad


@pytest.mark.slow
@pytest.mark.parametrize(("block", "line"), RUN_HERE, ids=[f"{i:02d}" for i in range(len(RUN_HERE))])
def test_readme_command(block: int, line: str, scratch: Path) -> None:
    what = kind(block, line)
    if what == "install":
        if "apt-get" in line and shutil.which("apt-cache") is None:
            pytest.skip("no apt-cache: the README installs ROS on Debian; this machine is not one")
        problems = check_install(line)
        assert not problems, (line, problems)
        return
    if what == "setup":
        if "scripts/test.sh" in line:
            return  # the command that is running this test
        line = line.split("&&")[-1].strip()  # the venv is there: the demo part
    words = shlex.split(line)
    if what == "benchmark":
        args = [sys.executable, *words[1:], *([] if "--quick" in words else ["--quick"])]
        res = subprocess.run(args, cwd=scratch, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, (line, res.stdout[-2000:], res.stderr[-2000:])
        return
    args, changed = quick(words[1:])
    cwd = os.getcwd()
    os.chdir(scratch)
    try:
        res = CliRunner().invoke(app, args)
    finally:
        os.chdir(cwd)
    assert res.exit_code == 0, (line, "run as" if changed else "", args, res.output[-3000:])


def test_the_scenario_example_is_a_shipped_file_that_completes() -> None:
    """The README's YAML example is ``examples/scenario.yaml`` (the same text) and it completes."""
    import gerona

    examples = blocks(README.read_text(encoding="utf-8"), "yaml")
    assert examples, "the README has no scenario example"
    shipped = REPO / "examples" / "scenario.yaml"
    assert yaml.safe_load(examples[0]) == yaml.safe_load(shipped.read_text()), "README example != file"
    result = gerona.simulate(str(shipped))
    assert result.metrics.completed and result.metrics.collisions == 0, result.metrics
