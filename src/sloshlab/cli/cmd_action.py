"""``sloshlab action``: ROS 1 action servers and clients (EE trajectory, FollowJointTrajectory)."""

from __future__ import annotations

import argparse

from sloshlab.cli._common import add_tool_argument
from sloshlab.execution.params import SERVER_PARAMS


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``action`` subcommand."""
    p = sub.add_parser(
        "action",
        help="run the EE-trajectory or FollowJointTrajectory action server, or send a goal",
        description=(
            "The thesis' action interface (§3.2.3) on ROS 1 actionlib. 'ee-server' accepts an "
            "end-effector trajectory relative to the tool's start pose (first pose must be the "
            "null pose), composes it with the FK of the current joint state, solves the IK and "
            "streams it at 500 Hz to the driver, with feedback and cancel. 'fjt-server' serves "
            "control_msgs/FollowJointTrajectory with the ros2_control rules. 'ee-client' sends a "
            "lab EE CSV (t,x,y,z,qx,qy,qz,qw relative); 'fjt-client' sends a joint CSV. "
            "Exit code of the clients: 0 succeeded, 3 rejected/aborted/canceled."
        ),
    )
    ops = p.add_subparsers(dest="action_command", metavar="ROLE", required=True)
    for name, what in (
        ("ee-server", "end-effector trajectory server"),
        ("fjt-server", "FollowJointTrajectory server"),
    ):
        node = name.replace("-", "_").replace("server", "action_server")
        s = ops.add_parser(
            name,
            help=what,
            description=f"Run the {what} until Ctrl-C.",
            epilog=f"ROS parameters (node {node}; the flags override them): "
            + ", ".join(x.name for x in SERVER_PARAMS)
            + ". ROS 1: the node's ~parameters (rosparam load of ros/sloshlab_ros/config/"
            "<robot>.yaml, or _name:=value); dds: --ros-args --params-file FILE "
            "-p name:=value. Names are relative to the node's namespace (__ns:=/cell1 or "
            "--ros-args -r __ns:=/cell1).",
        )
        s.add_argument(
            "--robot",
            choices=["smartsix", "racer5"],
            help="default: the parameter 'robot', else smartsix",
        )
        s.add_argument(
            "--transport",
            choices=["ros1", "dds"],
            default="ros1",
            help="ros1 actionlib (default) or dds: the ROS 2 action protocol over Cyclone "
            "DDS (rmw_cyclonedds wire format; ROS_DOMAIN_ID), no rclpy needed",
        )
        s.add_argument(
            "--ns",
            help="action name, relative to the node's namespace (default "
            "execute_ee_trajectory or pos_joint_traj_controller/follow_joint_trajectory)",
        )
        s.add_argument(
            "--controller",
            metavar="NAME",
            help="stream std_msgs/Float64MultiArray to NAME/commands and read joint_states "
            "instead of the driver topics",
        )
        s.add_argument("--command-topic")
        s.add_argument("--state-topic")
        s.add_argument(
            "--topic-degrees",
            "--degrees",
            dest="degrees",
            action="store_true",
            default=None,
            help="driver topics carry degrees (--degrees: deprecated spelling)",
        )
        s.add_argument(
            "--overrun", choices=["stop", "warn"], help="default stop (a safe stop)"
        )
        s.add_argument(
            "--max-lateness-ms",
            "--max-lateness",
            dest="max_lateness",
            type=float,
            metavar="MS",
            help="default 10",
        )
        s.add_argument(
            "--watchdog-ms",
            "--watchdog",
            dest="watchdog",
            type=float,
            metavar="MS",
            help="abort a goal when the newest joint state is older than this [ms] "
            "(default 100; 0 = off)",
        )
        s.add_argument(
            "--feedback-rate-hz",
            dest="feedback_rate",
            type=float,
            metavar="HZ",
            help="action feedback rate [Hz] (default 50)",
        )
        s.add_argument(
            "--stop-after",
            "--duration",
            dest="duration",
            type=float,
            metavar="S",
            help="exit after this many seconds (--duration: deprecated spelling)",
        )
        if name == "ee-server":
            add_tool_argument(s, "--tool")
        s.set_defaults(func=_run)
    for name, what in (
        ("ee-client", "EE CSV (t,x,y,z,qx,qy,qz,qw, relative to the start)"),
        ("fjt-client", "joint CSV (t,q1..q6 [rad])"),
    ):
        c = ops.add_parser(
            name,
            help=f"send a {what} as a goal",
            description=f"Send a {what} and wait.",
        )
        c.add_argument("csv")
        c.add_argument(
            "--transport",
            choices=["ros1", "dds"],
            default="ros1",
            help="ros1 actionlib (default) or dds: the ROS 2 action protocol over Cyclone DDS",
        )
        c.add_argument("--ns")
        c.add_argument("--timeout", type=float, default=120.0, metavar="S")
        c.add_argument(
            "--cancel-after",
            type=float,
            metavar="S",
            help="cancel the goal after S seconds",
        )
        c.set_defaults(func=_run)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from sloshlab.execution import ros1_actions as ra

    if args.transport == "dds":  # same roles, ROS 2 action names/types
        from sloshlab.execution import dds_actions as da

        ra = da.ros1_compatible_api()
    role = args.action_command
    if role.endswith("server"):
        from sloshlab.execution.params import apply_params
        from sloshlab.execution.streamer import StreamConfig

        apply_params(
            args,
            SERVER_PARAMS,
            node_name=role.replace("-", "_").replace("server", "action_server"),
            backend=args.transport,
            anonymous=True,
        )
        cfg = StreamConfig(
            overrun=args.overrun,
            max_lateness=args.max_lateness * 1e-3,
            watchdog_timeout=args.watchdog * 1e-3 if args.watchdog > 0 else None,
        )
        kw = dict(
            controller=args.controller,
            command_topic=args.command_topic,
            state_topic=args.state_topic,
            degrees=args.degrees,
            stream_config=cfg,
            feedback_rate=args.feedback_rate,
        )
        if role == "ee-server":
            from sloshlab.cli._common import tool_from_args
            from sloshlab.robots import get_robot

            tool = tool_from_args(args, get_robot(args.robot)).flange2tcp
            server: ra._ExecServer = ra.EETrajectoryServer(
                args.ns or ra.DEFAULT_EE_NS, args.robot, tool=tool, **kw
            )
        else:
            server = ra.FollowJointTrajectoryServer(
                args.ns or ra.DEFAULT_FJT_NS, args.robot, **kw
            )
        import threading

        from sloshlab._signals import stop_signals

        end = None if args.duration is None else time.monotonic() + args.duration
        done = threading.Event()
        # SIGINT / SIGTERM / SIGHUP (even inherited ignored): an active goal decelerates to
        # rest and is aborted, then the server closes
        with stop_signals(lambda _req: done.set()) as request:
            print(f"{role} ready on {server.ns}", flush=True)
            try:
                while not done.is_set() and (end is None or time.monotonic() < end):
                    done.wait(0.05)
            except KeyboardInterrupt:
                pass
            finally:
                server.close()
        print(
            f"{role} stopped ({request.name or 'duration elapsed'}): {server.n_goals} goals, "
            f"arm at rest",
            flush=True,
        )
        return 0
    if role == "ee-client":
        from sloshlab.trajectory.io import read_ee_csv

        ee = read_ee_csv(args.csv)
        out = ra.send_ee_goal(
            ee.t - ee.t[0],
            ee.pose,
            ns=args.ns or ra.DEFAULT_EE_NS,
            timeout=args.timeout,
            cancel_after=args.cancel_after,
        )
    else:
        from sloshlab.robots import get_robot
        from sloshlab.trajectory.io import read_joint_csv

        jt = read_joint_csv(args.csv)
        out = ra.send_fjt_goal(
            jt.t - jt.t[0],
            np.asarray(jt.q),
            joint_names=get_robot("smartsix").joint_names,
            ns=args.ns or ra.DEFAULT_FJT_NS,
            timeout=args.timeout,
            cancel_after=args.cancel_after,
        )
    print(
        f"{out.state}: error_code {out.error_code}"
        + (f" ({out.error_string})" if out.error_string else "")
        + f"; {out.n_feedback} feedback messages"
    )
    return 0 if out.ok else 3
