"""``sloshlab predict``: sloshing height of a container motion with the model zoo."""

from __future__ import annotations

import argparse

from sloshlab.cli._common import (
    add_robot_argument,
    add_start_argument,
    add_tool_argument,
)

DESCRIPTION = """\
Predict the sloshing height eta(t) of the liquid in an upright cylindrical container
moved along an end-effector (EE) trajectory.

The input is an EE CSV (t, x, y, z, qx, qy, qz, qw; ';' or ',' separated; the lab's
layout). The lab's files are relative to the start pose (translation in base axes,
rotation in the start tool frame), so the start pose comes from the forward kinematics
of --q0 on --robot with the tool --tool-offset-m (default: the robot's lab tool);
the robot base frame is the world frame (z up). The TCP is taken as the centre of the
container bottom.

Output: a CSV with a header, column t [s] (the input file's time), eta [m] (or
eta_<MODEL> for --model all) and one column per extra output (direction_rad, the world
azimuth of the highest wall point, and model-specific parts such as eta_parabola).

Models (thesis names): P1, P2, L1, L2, NL1, NL2; for tilting motions Ltilt, NLtilt,
Ptilt (one tilt axis), P6D and multimode (any tilt, e.g. a turning axis); multimode is
the N-mode potential-flow reference; also Lk, NLk, PL, PNL, Ptilt_planar, PYX, PZY.

Example:
  sloshlab predict --model NL1 --radius-m 0.049 --fill-height-m 0.08 traj.csv -o eta.csv
  sloshlab predict --model NL2 --model P2 traj.csv -o eta.csv
  sloshlab predict --model all traj.csv -o eta_all.csv --plot eta.png
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``predict`` subcommand."""
    parser = subparsers.add_parser(
        "predict",
        help="predict the sloshing height of an EE trajectory with a sloshing model",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "trajectory", help="EE trajectory CSV (t, x, y, z, qx, qy, qz, qw)"
    )
    parser.add_argument("-o", "--output", required=True, help="output CSV path")
    parser.add_argument(
        "--model",
        action="append",
        default=None,
        help="model name (repeat, or comma-separated, for several), or 'all' for every "
        "model (default NL2)",
    )
    parser.add_argument(
        "--radius-m",
        "--radius",
        dest="radius",
        type=float,
        default=0.049,
        help="container inner radius [m] (default 0.049, the lab's cup; 5 mm to 1 m)",
    )
    parser.add_argument(
        "--fill-height-m",
        "--fill",
        dest="fill",
        type=float,
        default=0.08,
        help="liquid fill height at rest [m] (default 0.08; 2 mm to 2 m)",
    )
    parser.add_argument(
        "--modes",
        type=int,
        default=3,
        help="number of modes of the multimode model (default 3)",
    )
    parser.add_argument(
        "--omega",
        type=float,
        default=None,
        help="identified mode-1 frequency [rad/s] (default: theory)",
    )
    parser.add_argument(
        "--zeta",
        type=float,
        default=None,
        help="identified damping ratio [-] (default: formula)",
    )
    add_robot_argument(parser)
    parser.add_argument(
        "--deg",
        "--q0-deg",
        dest="deg",
        action="store_true",
        help="the joint angles given on the command line (--q0) are in degrees",
    )
    add_start_argument(parser, "--q0", default_help="default: the robot's 2024 start")
    add_tool_argument(parser)
    parser.add_argument(
        "--absolute",
        action="store_true",
        help="the CSV already holds TCP poses in the world frame",
    )
    parser.add_argument(
        "--extend",
        type=float,
        default=0.0,
        help="seconds of rest appended after the motion (default 0)",
    )
    parser.add_argument(
        "--method",
        default="rk4",
        help="'rk4' (fixed step on the file's sampling, default) or "
        "'adaptive' (scipy solve_ivp RK45)",
    )
    parser.add_argument("--plot", default=None, help="also write a PNG plot of eta(t)")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from sloshlab.cli._common import (
        check_container,
        parse_configuration,
        parse_models,
        tool_from_args,
    )
    from sloshlab.errors import DataFileError, SimulationError
    from sloshlab.robots import get_robot
    from sloshlab.sloshing import (
        MODEL_NAMES,
        Container,
        motion_from_ee,
        motion_from_ee_csv,
    )
    from sloshlab.sloshing.predictions import predict_models, write_predictions

    check_container(args.radius, args.fill)
    container = Container(
        args.radius,
        args.fill,
        n_modes=max(args.modes, 1),
        omega=args.omega,
        zeta=args.zeta,
    )
    if args.absolute:
        from sloshlab.trajectory.io import read_ee_csv

        traj = read_ee_csv(args.trajectory)
        motion = motion_from_ee(traj.t, traj.transforms())
    else:
        robot = get_robot(args.robot)
        q0 = (
            robot.default_start_configuration
            if args.q0 is None
            else parse_configuration(args.q0, robot, name="--q0", deg=args.deg)
        )
        motion = motion_from_ee_csv(
            args.trajectory,
            start_pose=robot.fk(q0) @ tool_from_args(args, robot).flange2tcp,
        )
    names = parse_models(args.model, MODEL_NAMES, default="NL2")
    try:
        preds = predict_models(
            motion,
            container,
            names,
            options={"extend": args.extend, "method": args.method},
            n_modes=args.modes,
        )
    except SimulationError as err:
        if len(names) == 1:
            raise
        msg = f"{args.trajectory}: {err}"
        raise SimulationError(msg) from err
    for line in preds.warnings:
        print(f"warning: {line}", file=sys.stderr)
    # a model outside its validity (e.g. PZY near its gimbal singularity) does not take
    # the others down: its columns are written empty (NaN) and named here
    for name, why in preds.failed.items():
        print(
            f"warning: model {name} failed, its columns are empty (NaN): {why}",
            file=sys.stderr,
        )
    out, n_rows, n_cols = write_predictions(args.output, preds)
    results = preds.results
    for name, res in results.items():
        print(f"{name}: peak eta = {res.peak * 1000:.2f} mm at t = {res.t_peak:.3f} s")
    for name in preds.failed:
        print(f"{name}: no prediction (failed; empty column)")
    if args.plot:
        from sloshlab._figures import new_figure, save_figure

        fig, ax = new_figure(figsize=(8, 4), purpose="sloshlab predict --plot")
        for name, res in results.items():
            ax.plot(res.t, res.eta * 1000, label=name, lw=1)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("sloshing height eta [mm]")
        ax.set_title(Path(args.trajectory).name)
        ax.legend(fontsize="small", ncol=3)
        fig.tight_layout()
        try:
            save_figure(fig, args.plot, dpi=100)
        except OSError as err:
            msg = f"{args.plot}: cannot write plot ({err.strerror})"
            raise DataFileError(msg) from err
        print(f"plot written to {args.plot}")
    print(f"wrote {out} ({n_rows} rows, {n_cols} columns)")
    return 0
