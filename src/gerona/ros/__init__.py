"""The ROS 1 bridge: ``gerona ros-node`` (the Navigator on ROS topics and actions) and ``gerona ros-sim``
(the built-in simulator on the same topics).

Importing this package needs no ROS: rospy and the message packages (Debian's ``python3-rospy`` & co.,
installed by ``scripts/install-ros.sh``) are imported inside the functions that use them.

- :mod:`gerona.ros.convert` — message ↔ gerona conversions, and the runtime-generated messages
  (ackermann_msgs, the original's path_msgs actions).
- :mod:`gerona.ros.node` — the navigation node (`RosNavigationNode`, `run_node`; re-exports the parts):
  :mod:`gerona.ros.config` (`NodeConfig`, `load_node_config`), :mod:`gerona.ros.bridge` (the ROS-free
  `Bridge`), :mod:`gerona.ros.actions` (the action servers), :mod:`gerona.ros.recording` (``--record``:
  the MCAP log, written by :mod:`gerona.io.mcap_bridge`).
- :mod:`gerona.ros.sim_node` — the simulator node (`build_sim`, `run_sim`).
"""

from __future__ import annotations

from gerona.errors import GeronaError

#: The one-line message for a machine without ROS 1.
ROS_NOT_FOUND = "ROS 1 not found: run scripts/install-ros.sh"


class RosNotFoundError(GeronaError, ImportError):
    """rospy or a ROS message package cannot be imported."""


def ros_available() -> bool:
    """True if rospy and the message packages the bridge needs import."""
    try:
        require_ros()
    except RosNotFoundError:
        return False
    return True


def require_ros() -> None:
    """Import rospy, actionlib and the message packages; `RosNotFoundError` (`ROS_NOT_FOUND`) if one is
    missing."""
    try:
        import actionlib  # noqa: F401
        import geometry_msgs.msg  # noqa: F401
        import nav_msgs.msg  # noqa: F401
        import rospy  # noqa: F401
        import sensor_msgs.msg  # noqa: F401
        import std_msgs.msg  # noqa: F401
    except ImportError as exc:
        raise RosNotFoundError(f"{ROS_NOT_FOUND} ({exc})") from None


__all__ = ["ROS_NOT_FOUND", "RosNotFoundError", "require_ros", "ros_available"]
