"""``sloshlab simulate-robot``: run a joint trajectory on the embedded MuJoCo robot."""

from __future__ import annotations

import argparse
from pathlib import Path

from sloshlab.cli._common import (
    add_joint_file_arguments,
    add_robot_argument,
    add_start_argument,
    add_tool_argument,
    parse_configuration,
    read_joint_file,
    tool_from_args,
)

__all__ = ["register"]

_DESCRIPTION = """\
Execute a joint trajectory on the simulated robot (MuJoCo) and report how well it was
followed, as a dry run before the real robot.

  sloshlab simulate-robot --robot smartsix joints.csv -o run.mcap
  sloshlab simulate-robot joints.csv -o run.mcap --video preview.mp4 --html view.html

joints.csv: 6 columns q1..q6 [rad] (500 Hz, the lab's files) or 7 columns t,q1..q6,
',' or ';' separated, header optional. Controller joint convention. --q-offset-deg
subtracts a constant; --lab-2024 reads the lab's 2024 files (q3 stored +90 deg, q6
wrapped: --q-offset-deg 0,0,90,0,0,0 --unwrap).

Modes: actuated (default: position servos with velocity and torque feed-forward,
gravity compensated, 2 ms steps) or kinematic (joints set to the command).

Writes (all optional): an MCAP log (ROS 2 profile, CDR; rosbags/Foxglove read it) with
/sloshlab/commanded and /sloshlab/measured (sensor_msgs/JointState),
/sloshlab/container_pose (geometry_msgs/PoseStamped) and /sloshlab/simulation_stats; a
preview video of the two support cameras side by side; a self-contained HTML viewer.

Exit code 0, or 3 on a collision (the arm with itself, the support, container or a
camera with the arm, anything with the floor) or when the tracking error exceeds
--max-error.

As a ROS node (no CSV): the simulated robot behind the thesis' topics, until Ctrl-C
  sloshlab simulate-robot --serve ros1 --start matrix2024     (needs a roscore)
  sloshlab simulate-robot --serve dds  --q0 0,-0.1,-1.9,0,-1.8,3.14   (ROS 2 wire, no rclpy)
  sloshlab simulate-robot --serve ros2 --start matrix2024   (rclpy, from a ROS 2 install)
listens on /comau_smart_six/joint_command (sensor_msgs/JointState) and
/<controller>/commands (std_msgs/Float64MultiArray; default controller
comau_smartsix5_position_controller or comau_racer5_080_position_controller) and
publishes /joint_states and /comau_smart_six/joint_states at 500 Hz. Then stream with
  sloshlab stream joints.csv --backend ros1
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``simulate-robot`` subcommand."""
    p = subparsers.add_parser(
        "simulate-robot",
        help="run a joint trajectory on the simulated robot (MuJoCo)",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "joints",
        type=Path,
        nargs="?",
        default=None,
        help="joint trajectory CSV [rad] (not with --serve)",
    )
    add_robot_argument(p)
    p.add_argument("-o", "--output", type=Path, default=None, help="MCAP log to write")
    p.add_argument("--mode", choices=("actuated", "kinematic"), default="actuated")
    add_joint_file_arguments(p)
    add_tool_argument(p)
    p.add_argument(
        "--video",
        type=Path,
        default=None,
        help="preview MP4 of the two support cameras side by side",
    )
    p.add_argument(
        "--overview",
        action="store_true",
        help="add the overview camera (the whole arm) to the video",
    )
    p.add_argument(
        "--fps", type=float, default=15.0, help="video frame rate (default 15)"
    )
    p.add_argument(
        "--size", default="640x360", help="video size per view WxH (default 640x360)"
    )
    p.add_argument(
        "--html", type=Path, default=None, help="self-contained HTML viewer to write"
    )
    p.add_argument(
        "--max-error-deg",
        "--max-error",
        dest="max_error",
        type=float,
        default=None,
        help="fail (exit 3) if a joint error exceeds this [deg]",
    )
    g = p.add_argument_group("ROS node (--serve)")
    g.add_argument(
        "--serve",
        choices=("ros1", "dds", "ros2"),
        default=None,
        help="run as the simulated robot's ROS node on this transport",
    )
    add_start_argument(g, "--start")
    add_start_argument(g, "--q0", default_help="the same as --start")
    g.add_argument(
        "--controller",
        default=None,
        help="controller whose /<controller>/commands is served ('' for none)",
    )
    g.add_argument(
        "--stop-after",
        "--duration",
        dest="duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after this many seconds (--duration: deprecated spelling)",
    )
    p.set_defaults(func=_run)


def _serve(args: argparse.Namespace) -> int:
    from sloshlab.robots import get_robot
    from sloshlab.simulation.ros import SimulatedRobotNode

    robot = get_robot(args.robot)
    q0: list[float] | None = None
    if args.start is not None:
        q0 = parse_configuration(
            args.start, robot, name="--start", deg=args.deg
        ).tolist()
    if args.q0 is not None:
        q0 = parse_configuration(args.q0, robot, name="--q0", deg=args.deg).tolist()
    tool = tool_from_args(args, robot)
    node = SimulatedRobotNode(
        robot,
        backend=args.serve,
        q0=q0,
        mode=args.mode,
        controller=args.controller,
        tool=tool,
        record=False,
    )
    from sloshlab._signals import stop_signals

    # SIGINT / SIGTERM / SIGHUP (even inherited ignored) end the node; the simulated arm
    # holds its last command (the servos bring it to rest there)
    with stop_signals(lambda _req: node.request_stop()) as request:
        try:
            node.start()
            topics = "/comau_smart_six/joint_command" + (
                f", /{node.controller}/commands" if node.controller else ""
            )
            print(
                f"simulated {robot.name} serving on {args.serve} ({args.mode} mode): commands on "
                f"{topics}; state on /joint_states, /comau_smart_six/joint_states",
                flush=True,
            )
            node.spin(args.duration)
        except KeyboardInterrupt:
            pass
        finally:
            node.stop()
    print(
        f"stopped ({request.name or 'duration elapsed'}) after {node.cycles} cycles, "
        f"{node.commands_received} commands ({node.rejected} rejected), max cycle lateness "
        f"{node.max_lateness * 1e3:.2f} ms",
        flush=True,
    )
    return 0


def _check_mode_flags(args: argparse.Namespace) -> None:
    """Refuse flags that the chosen mode (file run or ``--serve``) would ignore."""
    from sloshlab.errors import ConfigError

    serve_only = {
        "--start": args.start,
        "--q0": args.q0,
        "--controller": args.controller,
        "--stop-after": args.duration,
    }
    file_only = {
        "joints CSV": args.joints,
        "-o/--output": args.output,
        "--video": args.video,
        "--html": args.html,
        "--max-error": args.max_error,
    }
    if args.serve is None:
        given = [k for k, v in serve_only.items() if v is not None]
        if given:
            msg = (
                f"{', '.join(given)} only apply with --serve (the ROS node); a joint CSV "
                f"starts at its own first sample"
            )
            raise ConfigError(msg)
    else:
        given = [k for k, v in file_only.items() if v is not None]
        if given:
            msg = f"{', '.join(given)} do not apply with --serve {args.serve} (no CSV is run)"
            raise ConfigError(msg)


def _run(args: argparse.Namespace) -> int:
    import math

    from sloshlab.errors import ConfigError
    from sloshlab.simulation.dryrun import dry_run

    _check_mode_flags(args)
    if args.serve is not None:
        return _serve(args)
    if args.joints is None:
        msg = "simulate-robot needs a joint CSV (or --serve ros1|dds to run as a ROS node)"
        raise ConfigError(msg)
    from sloshlab.robots import get_robot

    robot = get_robot(args.robot)
    traj = read_joint_file(args, str(args.joints), robot)
    tool = tool_from_args(args, robot)
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
    except ValueError as err:
        msg = f"--size must be WxH such as 640x360, got {args.size!r}"
        raise ConfigError(msg) from err
    res = dry_run(
        args.robot,
        traj.t,
        traj.q,
        mode=args.mode,
        tool=tool,
        max_error=None if args.max_error is None else math.radians(args.max_error),
        mcap=args.output,
        video=args.video,
        overview=args.overview,
        fps=args.fps,
        width=width,
        height=height,
        html=args.html,
        title=f"sloshlab - {args.joints.name}",
    )
    run, check = res.run, res.check
    print(f"{args.joints}: {run.summary()}")
    for line in check.warnings[:3]:
        print(f"warning: {line}")
    if check.ok:
        print(
            "limit check (positions, speeds <= v_max; a test motion, thesis §3.2.2): ok"
        )
    else:
        print(
            f"limit check (positions, speeds <= v_max, thesis §3.2.3): {len(check.failures)} "
            f"failure(s), worst: {check.failures[0]}"
        )
    if "mcap" in res.written:
        print(
            f"wrote {args.output} ({len(run.t)} samples: commanded, measured, container pose)"
        )
    if "video" in res.written:
        print(f"wrote {args.video} ({res.video_frames} frames at {args.fps:g} fps)")
    if "html" in res.written:
        print(f"wrote {args.html}")
    if res.error_exceeded:
        print(
            f"FAILED: max joint error {math.degrees(run.tracking.max_joint_error):.4f} deg "
            f"> --max-error {args.max_error:g} deg"
        )
    return 3 if res.failed else 0
