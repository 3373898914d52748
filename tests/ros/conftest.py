"""Shared by the ROS tests: the ``ros`` fixture (skip without ROS, fail when CI requires it)."""

from __future__ import annotations

import os

import pytest

from gerona.ros import ROS_NOT_FOUND, ros_available

HAVE_ROS = ros_available()
REQUIRE_ROS = bool(os.environ.get("GERONA_REQUIRE_ROS"))


@pytest.fixture
def ros() -> None:
    """Skip without ROS, unless GERONA_REQUIRE_ROS is set (then fail)."""
    if HAVE_ROS:
        return
    if REQUIRE_ROS:
        pytest.fail(f"GERONA_REQUIRE_ROS is set but rospy does not import: {ROS_NOT_FOUND}")
    pytest.skip("ROS 1 (rospy) is not installed: bash scripts/install-ros.sh")
