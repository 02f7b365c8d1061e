"""``sloshlab view-robot``: watch a joint trajectory in a browser (no ROS, no GPU)."""

from __future__ import annotations

import argparse
from pathlib import Path

from sloshlab.cli._common import add_robot_argument, parse_vector

__all__ = ["register"]

_DESCRIPTION = """\
Write a self-contained HTML page that plays a joint trajectory on the robot with its
container support -- the headless alternative to Rviz: open it in any browser (no
server, no WebGL, no ROS). Drag to orbit, wheel to zoom, shift-drag to pan.

  sloshlab view-robot --robot smartsix joints.csv -o view.html
  sloshlab view-robot joints.csv -o frames.mp4 --render   (MuJoCo overview camera)

joints.csv: 6 columns q1..q6 [rad] (500 Hz) or 7 columns t,q1..q6. With --render the
output is an MP4 rendered offscreen by MuJoCo from the overview camera and the two
support cameras instead of the HTML page.
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``view-robot`` subcommand."""
    p = subparsers.add_parser(
        "view-robot", help="HTML viewer (or rendered MP4) of a joint trajectory",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("joints", type=Path, help="joint trajectory CSV [rad]")
    add_robot_argument(p)
    p.add_argument("-o", "--output", type=Path, required=True, help="output .html (or .mp4 with --render)")
    p.add_argument("--dt", type=float, default=2.0, help="sample period without a time column [ms]")
    p.add_argument("--q-offset", default=None, metavar="Q1,...,Q6", help="subtracted from every row [deg]")
    p.add_argument("--tool-offset", default="0,0,80", metavar="X,Y,Z", help="TCP in the flange frame [mm]")
    p.add_argument("--unwrap", action="store_true",
                   help="remove 2 pi jumps of the multi-turn joints (joint 6: the lab's 2024 files "
                        "store it wrapped to (-pi, pi])")
    p.add_argument("--render", action="store_true", help="write an MP4 rendered with MuJoCo instead")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate (default 30)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import math

    from sloshlab.robots import Tool
    from sloshlab.simulation import build_description, simulate_joint_trajectory
    from sloshlab.trajectory.io import read_joint_csv

    offset = None
    if args.q_offset is not None:
        offset = parse_vector(args.q_offset, 6, name="--q-offset", scale=math.pi / 180.0)
    traj = read_joint_csv(args.joints, dt=args.dt * 1e-3, q_offset=offset)
    if args.unwrap:
        import numpy as np

        from sloshlab.robots import get_robot
        from sloshlab.trajectory.io import JointTrajectory

        mt = get_robot(args.robot).multi_turn
        q_unwrapped = traj.q.copy()
        q_unwrapped[:, mt] = np.unwrap(traj.q[:, mt], axis=0)
        traj = JointTrajectory(traj.t, q_unwrapped)
    tool = Tool.from_offset(parse_vector(args.tool_offset, 3, name="--tool-offset", scale=1e-3))
    if args.render:
        from sloshlab.simulation.video import PreviewVideo

        with PreviewVideo(args.output, fps=args.fps) as video:
            simulate_joint_trajectory(args.robot, traj.t, traj.q, mode="kinematic", tool=tool,
                                      fps=args.fps, width=640, height=360, check_contacts=False,
                                      cameras=("overview", "camera_left", "camera_right"),
                                      on_frame=lambda _t, views: video.add(views))
        print(f"wrote {args.output} ({video.n_frames} frames)")
        return 0
    from sloshlab.simulation.viewer import write_html_viewer

    write_html_viewer(build_description(args.robot, tool=tool), traj.t, traj.q, args.output,
                      fps=args.fps, title=f"sloshlab - {args.joints.name}")
    print(f"wrote {args.output}")
    return 0
