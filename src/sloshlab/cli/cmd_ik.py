"""``sloshlab ik``: the thesis' joint-trajectory continuity check (§3.2.3)."""

from __future__ import annotations

import argparse
import math

from sloshlab.cli._common import add_robot_argument, parse_vector

EXIT_CHECK_FAILED = 3


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``ik`` subcommand."""
    p = sub.add_parser(
        "ik",
        help="solve an end-effector trajectory on the arm and check it",
        description=(
            "Solve an end-effector (EE) trajectory on the arm from a start configuration, "
            "check continuity, joint limits and joint speeds (with the thesis' safety "
            "factor 2), write the joint trajectory t,q1..q6 [s, rad] and print a pass/fail "
            "report with the worst offenders.\n\n"
            "The EE file holds t,x,y,z,qx,qy,qz,qw (';' or ',' separated, with or without "
            "header). By default it is RELATIVE to the start pose, as the lab's files are: "
            "translation [m] in base-aligned axes, rotation in the start TCP frame. "
            "Exit status: 0 all checks pass, 3 the trajectory was solved but a check "
            "failed, 1 it could not be solved (the message names the sample)."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("ee_csv", help="end-effector trajectory CSV")
    add_robot_argument(p)
    p.add_argument(
        "--q0",
        required=True,
        help="start configuration, 6 comma-separated joint angles [rad] "
        '(e.g. "0.65,-0.5,-2.2,0,-1.7,-0.65")',
    )
    p.add_argument("--deg", action="store_true", help="--q0 is in degrees")
    p.add_argument(
        "--tool",
        default="0,0,0",
        help='TCP offset in the flange frame, x,y,z [m] (lab container: "0,0,0.08")',
    )
    p.add_argument(
        "--absolute",
        action="store_true",
        help="the EE file holds absolute TCP poses in the base frame",
    )
    p.add_argument(
        "--safety-factor",
        type=float,
        default=2.0,
        help="joint speeds must stay below v_max / this (default 2, thesis)",
    )
    p.add_argument(
        "-o", "--output", required=True, help="joint CSV to write (t,q1..q6)"
    )
    p.add_argument(
        "--plot", metavar="PNG", help="also write a plot of the joint motion"
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from sloshlab.robots import Tool, check_joint_trajectory, get_robot
    from sloshlab.robots.path import solve_path, solve_relative_tcp_path
    from sloshlab.trajectory.io import read_ee_csv, write_joint_csv

    robot = get_robot(args.robot)
    q0 = np.array(
        parse_vector(args.q0, 6, name="--q0", scale=math.pi / 180 if args.deg else 1.0)
    )
    tool = Tool.from_offset(parse_vector(args.tool, 3, name="--tool"))
    ee = read_ee_csv(args.ee_csv)
    if args.absolute:
        path = solve_path(robot, ee.transforms() @ tool.tcp2flange, q0, t=ee.t)
    else:
        path = solve_relative_tcp_path(
            robot, ee.transforms(), q0, tool=tool.flange2tcp, t=ee.t
        )
    out = write_joint_csv(args.output, path.t, path.q)
    report = check_joint_trajectory(
        robot, path.t, path.q, safety_factor=args.safety_factor
    )
    start_err = float(np.max(np.abs(path.q[0] - q0)))
    print(
        f"robot {robot.name}, {len(path.t)} samples over {path.t[-1] - path.t[0]:.3f} s, "
        f"IK branch(es) {sorted(set(path.branch.tolist()))}, first sample differs from q0 "
        f"by {start_err:.2e} rad"
    )
    print(report.format_table())
    if args.plot:
        from sloshlab.robots.plotting import plot_joint_trajectory

        print(
            f"plot written to {plot_joint_trajectory(robot, path.t, path.q, args.plot)}"
        )
    print(f"joint trajectory written to {out}")
    for line in report.warnings[:5]:
        print(f"warning: {line}")
    if report.ok:
        print(
            "PASS: continuous, within joint limits and within v_max/"
            f"{args.safety_factor:g}"
        )
        return 0
    print("FAIL:")
    for line in report.failures[:10]:
        print(f"  - {line}")
    return EXIT_CHECK_FAILED
