"""Console entry points of the ROS 2 nodes (``ros2 run sloshlab_ros2 <node>``).

The servers and the driver are the rclpy components of
:func:`sloshlab.execution.ros2.node_classes`: their options are ROS parameters
(``--ros-args --params-file config/smartsix.yaml -p overrun:=warn``, or a launch file's
``parameters=[...]``), their names relative (``-r __ns:=/cell1``, ``-r from:=to``).
``driver_side`` runs the driver and both servers in one process on one executor.
"""

from __future__ import annotations

import sys


def _run(*kinds: str) -> int:
    import rclpy

    from sloshlab.execution import ros2

    rclpy.init(args=sys.argv)
    classes = ros2.node_classes()
    nodes = [getattr(classes, k)() for k in kinds]
    try:
        ros2.spin_nodes(nodes)
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    return 0


def fjt_action_server() -> int:
    """control_msgs/action/FollowJointTrajectory server."""
    return _run("FollowJointTrajectoryNode")


def ee_action_server() -> int:
    """sloshlab_interfaces/action/ExecuteEETrajectory server."""
    return _run("EETrajectoryNode")


def driver() -> int:
    """The simulated C4G driver."""
    return _run("DriverNode")


def driver_side() -> int:
    """The simulated driver and both action servers in one process (one executor)."""
    return _run("DriverNode", "FollowJointTrajectoryNode", "EETrajectoryNode")


def joint_csv_player() -> int:
    """Stream a joint CSV at 500 Hz (``sloshlab stream --backend ros2``)."""
    from sloshlab.cli.main import main

    argv = sys.argv[1:]
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    return main(["stream", "--backend", "ros2", *argv])
