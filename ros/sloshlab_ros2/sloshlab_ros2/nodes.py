"""Console entry points of the ROS 2 nodes (``ros2 run sloshlab_ros2 <node>``).

Each parses its arguments (ROS arguments after ``--ros-args`` are left to rclpy) and runs
a class of :mod:`sloshlab.execution.ros2` until Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
import time


def _args(prog: str, extra: callable | None = None) -> argparse.Namespace:  # type: ignore[valid-type]
    argv = sys.argv[1:]
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    p = argparse.ArgumentParser(prog=prog)
    p.add_argument("--robot", default="smartsix", choices=["smartsix", "racer5"])
    p.add_argument("--controller", help="stream Float64MultiArray to /NAME/commands, read /joint_states")
    p.add_argument("--command-topic")
    p.add_argument("--state-topic")
    p.add_argument("--degrees", action="store_true")
    p.add_argument("--overrun", choices=["stop", "warn"], default="stop")
    p.add_argument("--name", help="action name")
    if extra is not None:
        extra(p)
    return p.parse_args(argv)


def _serve(kind: str) -> int:
    from sloshlab.execution import ros2
    from sloshlab.execution.streamer import StreamConfig

    def extra(p: argparse.ArgumentParser) -> None:
        if kind == "ee":
            p.add_argument("--tool", default="0,0,0", help="TCP offset x,y,z [m]")

    a = _args(f"{kind}_action_server", extra)
    kw = dict(controller=a.controller, command_topic=a.command_topic, state_topic=a.state_topic,
              degrees=a.degrees, stream_config=StreamConfig(overrun=a.overrun))
    if kind == "ee":
        from sloshlab.robots import Tool

        offset = [float(x) for x in a.tool.split(",")]
        server = ros2.EETrajectoryServer(a.name or "/execute_ee_trajectory", a.robot,
                                         tool=Tool.from_offset(offset).flange2tcp, **kw)
    else:
        server = ros2.FollowJointTrajectoryServer(
            a.name or "/pos_joint_traj_controller/follow_joint_trajectory", a.robot, **kw)
    try:
        while True:
            time.sleep(0.2)
    except KeyboardInterrupt:
        return 0
    finally:
        server.close()
        ros2.shutdown()


def fjt_action_server() -> int:
    """control_msgs/action/FollowJointTrajectory server."""
    return _serve("fjt")


def ee_action_server() -> int:
    """sloshlab_interfaces/action/ExecuteEETrajectory server."""
    return _serve("ee")


def joint_csv_player() -> int:
    """Stream a joint CSV at 500 Hz (``sloshlab stream --backend ros2``)."""
    from sloshlab.cli.main import main

    argv = sys.argv[1:]
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    return main(["stream", "--backend", "ros2", *argv])
