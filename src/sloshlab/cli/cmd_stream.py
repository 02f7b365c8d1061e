"""``sloshlab stream``: play a joint CSV to the robot at 500 Hz (thesis §3.2.3)."""

from __future__ import annotations

import argparse

from sloshlab.cli._common import (
    add_joint_file_arguments,
    add_robot_argument,
    add_safety_factor_argument,
)
from sloshlab.execution.core import DRIVER_ALARM_TOPIC


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``stream`` subcommand."""
    p = sub.add_parser(
        "stream",
        help="stream a joint CSV to the robot driver or a controller at 500 Hz",
        description=(
            "The thesis' CSV player. Reads a joint CSV (t,q1..q6 or q1..q6 in radians), waits "
            "for the robot's current joint state, refuses the file unless its first sample is "
            "that state and every speed stays below v_max/F (--safety-factor, default 1; a "
            "warning above v_max/2, thesis §3.2.2), then publishes one sample every "
            "2 ms on /comau_smart_six/joint_command (sensor_msgs/JointState). A missed deadline "
            "(overrun), Ctrl-C, a stalled feedback or a lost ROS master brings the arm to rest "
            "along the path. Exit code 0: done and the arm followed (at rest within "
            "--goal-tolerance of the last sample by --goal-time after it: every joint slower "
            "than 0.05 rad/s, control_msgs' stopped-velocity tolerance; no driver alarm); "
            "3: stopped early or the arm did not follow (reason printed)."
        ),
    )
    p.add_argument("csv", help="joint trajectory CSV [rad]")
    p.add_argument(
        "--backend",
        choices=["ros1", "dds", "ros2"],
        default="ros1",
        help="ros1: Debian rospy (default); dds: ROS 2 wire protocol via Cyclone DDS; "
        "ros2: rclpy",
    )
    add_robot_argument(p)
    add_joint_file_arguments(p, dt=False)
    add_safety_factor_argument(p, role="test")
    p.add_argument(
        "--topic-degrees",
        "--degrees",
        dest="topic_degrees",
        action="store_true",
        default=None,
        help="the driver topics carry degrees (the lab's old driver); the CSV stays in "
        "rad (--degrees: deprecated spelling)",
    )
    p.add_argument(
        "--controller",
        metavar="NAME",
        help="instead of the driver topic, send std_msgs/Float64MultiArray to "
        "/NAME/commands and read /joint_states (e.g. comau_smartsix5_position_controller)",
    )
    p.add_argument("--command-topic", help="override the command topic")
    p.add_argument("--state-topic", help="override the joint-state topic")
    p.add_argument(
        "--alarm-topic",
        default=None,
        metavar="TOPIC",
        help="the driver's std_msgs/String alarms (ROS 1 and DDS driver mode; default "
        f"{DRIVER_ALARM_TOPIC}, relative as the driver's): an alarm during the stream "
        "aborts it and fails the run; '' = do not watch",
    )
    p.add_argument(
        "--overrun",
        choices=["stop", "warn"],
        default=None,
        help="on a cycle later than --max-lateness: stop safely (default) or warn and go on",
    )
    p.add_argument(
        "--max-lateness-ms",
        "--max-lateness",
        dest="max_lateness",
        type=float,
        default=None,
        metavar="MS",
        help="overrun threshold [ms] (default 10)",
    )
    p.add_argument(
        "--watchdog-ms",
        "--watchdog",
        dest="watchdog",
        type=float,
        default=None,
        metavar="MS",
        help="abort when the newest joint state is older than this [ms] (default 100; 0 = off)",
    )
    p.add_argument(
        "--start-tolerance-deg",
        "--start-tolerance",
        dest="start_tolerance",
        type=float,
        default=0.1,
        metavar="DEG",
        help="largest allowed difference between the first sample and the robot [deg]",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="how long to wait for the joint state and the driver [s] (default 5)",
    )
    p.add_argument(
        "--goal-tolerance",
        dest="goal_tolerance",
        type=float,
        default=None,
        metavar="RAD",
        help="success needs every joint's final |measured - commanded| within this [rad] "
        "(control_msgs' goal_tolerance, in rad as the action servers take it; default "
        "0.01 rad = 0.57 deg)",
    )
    p.add_argument(
        "--goal-time",
        dest="goal_time",
        type=float,
        default=None,
        metavar="S",
        help="how long after the last sample the arm may take to come to rest within the "
        "goal tolerance [s] (control_msgs' goal_time_tolerance; default 0.6 s, the Comau "
        "driver's)",
    )
    p.add_argument("--log", metavar="MCAP", help="write an MCAP experiment log")
    p.epilog = (
        "ROS parameters (the flags override them; node joint_csv_player under roslaunch): "
        "controller, command_topic, state_topic, alarm_topic, topic_degrees, overrun, "
        "max_lateness_ms, watchdog_ms, goal_tolerance_rad, goal_time_s, log. ROS 1: the "
        "node's ~parameters (rosparam, or _name:=value); dds/ros2: --ros-args "
        "--params-file FILE -p name:=value."
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import math

    from sloshlab._signals import StopRequest, exit_status, stop_signals
    from sloshlab.cli._common import joint_file_options
    from sloshlab.errors import ConfigError
    from sloshlab.execution.params import STREAM_PARAMS, apply_params
    from sloshlab.execution.player import stream_joint_csv
    from sloshlab.execution.streamer import StreamConfig, Streamer
    from sloshlab.robots import get_robot

    apply_params(
        args,
        STREAM_PARAMS,
        node_name="sloshlab_stream",
        backend="ros1" if args.backend == "ros1" else "dds",
        anonymous=True,
    )
    q_offset, unwrap = joint_file_options(args, get_robot(args.robot))
    if not (math.isfinite(args.goal_tolerance) and args.goal_tolerance > 0):
        msg = f"--goal-tolerance must be a finite angle > 0 rad, got {args.goal_tolerance!r}"
        raise ConfigError(msg)
    if args.goal_tolerance > math.pi:
        msg = (
            f"--goal-tolerance {args.goal_tolerance:g} rad is more than half a turn: "
            "the tolerance is in radians, not degrees"
        )
        raise ConfigError(msg)
    if not (math.isfinite(args.goal_time) and args.goal_time >= 0):
        msg = f"--goal-time must be a finite time >= 0 s, got {args.goal_time!r}"
        raise ConfigError(msg)
    cfg = StreamConfig(
        overrun=args.overrun,
        max_lateness=args.max_lateness * 1e-3,
        watchdog_timeout=args.watchdog * 1e-3 if args.watchdog > 0 else None,
    )
    holder: dict[str, Streamer] = {}

    def ready(st: Streamer) -> None:
        traj = st.traj
        for w in traj.warnings[:6]:
            print(f"warning: {w}", flush=True)
        print(
            f"streaming {traj.q.shape[0]} samples ({traj.duration:.3f} s) at "
            f"{1 / traj.dt:.0f} Hz; Ctrl-C / SIGTERM stop safely",
            flush=True,
        )
        holder["streamer"] = st

    def on_stop(req: StopRequest) -> None:
        st = holder.get("streamer")
        if st is None:  # nothing sent yet: stop right here
            raise KeyboardInterrupt
        st.cancel(f"{req.name} received; decelerated along the path to rest")

    with stop_signals(on_stop) as request:
        print(
            f"waiting up to {args.timeout:g} s for the robot's joint state", flush=True
        )
        try:
            out = stream_joint_csv(
                args.csv,
                backend=args.backend,
                robot_name=args.robot,
                command_topic=args.command_topic,
                state_topic=args.state_topic,
                controller=args.controller,
                degrees=args.topic_degrees,
                stream_config=cfg,
                q_offset=q_offset,
                unwrap=unwrap,
                safety_factor=args.safety_factor,
                start_tolerance=math.radians(args.start_tolerance),
                connect_timeout=args.timeout,
                log_path=args.log,
                on_ready=ready,
                alarm_topic=args.alarm_topic or None,
                goal_tolerance=args.goal_tolerance,
                goal_time=args.goal_time,
            )
        except KeyboardInterrupt:
            st = holder.get("streamer")
            if st is None or not st.started:
                print(
                    f"{request.name or 'interrupted'} before streaming started; nothing was sent",
                    flush=True,
                )
            else:  # a second signal cut the safe stop short
                print(
                    f"interrupted again ({request.name}) during the safe stop: {st.n_sent} samples "
                    f"sent, stopped at {st.progress:.3f} s of {st.traj.duration:.3f} s",
                    flush=True,
                )
            return exit_status(request)
    res = out.result
    s = res.stats
    total = float(out.duration)
    print(
        f"{res.status}: {res.n_sent} samples sent, {res.progress:.3f} s of the trajectory"
        + (f" ({res.reason})" if res.reason else "")
    )
    if res.status != "succeeded":
        print(
            "stopped at rest at "
            + ",".join(f"{x:.4f}" for x in res.final_q)
            + f" rad, {res.progress:.3f} s of {total:.3f} s",
            flush=True,
        )
    print(
        f"lateness p50 {s['p50'] * 1e6:.0f} us, p99 {s['p99'] * 1e3:.3f} ms, "
        f"max {s['max'] * 1e3:.3f} ms, {int(s['overruns'])} overruns; "
        f"{out.n_feedback} joint states received"
    )
    if out.follow_error is not None:
        print(out.follow_error)
    if args.log:
        print(f"log written to {args.log}")
    if request.requested:
        return exit_status(request)
    return 0 if (res.ok and out.follow_error is None) else 3
