"""``sloshlab driver``: run the simulated Comau C4G driver node (ROS 1)."""

from __future__ import annotations

import argparse

from sloshlab.cli._common import add_start_argument
from sloshlab.errors import ConfigError
from sloshlab.execution.params import DRIVER_PARAMS


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``driver`` subcommand."""
    p = sub.add_parser(
        "driver",
        help="run a simulated Smart SiX driver node on ROS 1 (joint_command -> joint_states)",
        description=(
            "A stand-in for the lab's C4G driver (thesis §3.2.3) for tests and rehearsals: "
            "subscribes to comau_smart_six/joint_command (sensor_msgs/JointState), moves a "
            "kinematic arm there through a step filter bounded by the joint speed and "
            "acceleration limits, publishes comau_smart_six/joint_states at 500 Hz and raises "
            "alarms (std_msgs/String on comau_smart_six/alarms) for commands outside the "
            "limits, jumps and missed deadlines; the arm then brakes to rest. Needs a ROS master "
            "(or --backend dds). Names are relative to the node's namespace and take the ROS "
            "arguments of either syntax: __ns:=/cell1 or from:=to (ROS 1), --ros-args -r "
            "__ns:=/cell1 -r from:=to (ROS 2)."
        ),
    )
    p.add_argument(
        "--robot",
        choices=["smartsix", "racer5"],
        help="default: the parameter 'robot', else smartsix",
    )
    p.add_argument(
        "--backend",
        choices=["ros1", "dds"],
        default="ros1",
        help="ros1 (default) or dds: the ROS 2 wire protocol through Cyclone DDS",
    )
    p.add_argument(
        "--controller",
        metavar="NAME",
        help="act as a ForwardCommandController: read std_msgs/Float64MultiArray on "
        "/NAME/commands and publish /joint_states",
    )
    add_start_argument(
        p, "--q0", default_help="default: the robot's 2024 start configuration"
    )
    p.add_argument(
        "--topic-degrees",
        "--degrees",
        dest="degrees",
        action="store_true",
        default=None,
        help="topics carry degrees (the old driver; --degrees: deprecated spelling)",
    )
    p.add_argument(
        "--deadline-ms",
        "--deadline",
        dest="deadline",
        type=float,
        metavar="MS",
        help="longest gap between commands while moving [ms] (default 50; the RTAI driver: 2)",
    )
    p.add_argument(
        "--rate-hz",
        type=float,
        metavar="HZ",
        help="state publishing and control rate [Hz] (default 500, the C4G's)",
    )
    p.add_argument(
        "--command-topic",
        help="default comau_smart_six/joint_command (or NAME/commands), relative",
    )
    p.add_argument(
        "--state-topic",
        help="default comau_smart_six/joint_states (or joint_states), relative",
    )
    p.add_argument("--alarm-topic", help="default comau_smart_six/alarms, relative")
    p.add_argument(
        "--stop-after",
        "--duration",
        dest="duration",
        type=float,
        metavar="S",
        help="stop after this many seconds (default: run until Ctrl-C; --duration: "
        "deprecated spelling)",
    )
    f = p.add_argument_group("fault injection (tests, rehearsals of failures)")
    f.add_argument(
        "--inject-freeze-after",
        type=float,
        metavar="S",
        help="after S s of commands the arm seizes: it stops and ignores commands, no alarm",
    )
    f.add_argument(
        "--inject-lag",
        type=float,
        default=0.0,
        metavar="S",
        help="the arm follows every command S s late (a sluggish servo)",
    )
    f.add_argument(
        "--inject-die-after",
        type=float,
        metavar="S",
        help="after S s of commands the driver stops publishing joint states",
    )
    p.epilog = (
        "ROS parameters (node comau_smart_six_driver; the flags override them): "
        + ", ".join(x.name for x in DRIVER_PARAMS)
        + ". ROS 1: the node's ~parameters (rosparam load of ros/sloshlab_ros/config/"
        "<robot>.yaml, or _name:=value); dds: --ros-args --params-file FILE -p name:=value."
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:

    from sloshlab.cli._common import parse_configuration
    from sloshlab.execution.driver import DriverConfig
    from sloshlab.execution.driver_node import run_driver_node
    from sloshlab.execution.params import apply_params
    from sloshlab.robots import get_robot

    apply_params(
        args, DRIVER_PARAMS, node_name="comau_smart_six_driver", backend=args.backend
    )
    if not args.rate_hz > 0:
        msg = f"rate_hz must be > 0 Hz, got {args.rate_hz}"
        raise ConfigError(msg)

    q0 = (
        None
        if args.q0 is None
        else parse_configuration(
            args.q0, get_robot(args.robot), name="--q0", deg=args.deg
        )
    )
    drv = run_driver_node(
        args.robot,
        backend=args.backend,
        controller=args.controller,
        q0=q0,
        command_topic=args.command_topic,
        state_topic=args.state_topic,
        alarm_topic=args.alarm_topic,
        degrees=args.degrees,
        config=DriverConfig(
            dt=1.0 / args.rate_hz,
            deadline=args.deadline * 1e-3,
            acceleration=args.acceleration_limits,
            freeze_after=args.inject_freeze_after,
            lag=args.inject_lag,
            die_after=args.inject_die_after,
        ),
        duration=args.duration,
    )
    print(
        f"driver stopped ({drv.stop_reason}): {drv.n_commands} commands, {len(drv.alarms)} alarms"
        + (f", fault: {drv.fault}" if drv.fault else "")
        + f"; arm {'at rest' if drv.at_rest else 'still moving'} at "
        + ",".join(f"{x:.4f}" for x in drv.q)
        + " rad",
        flush=True,
    )
    return 0
