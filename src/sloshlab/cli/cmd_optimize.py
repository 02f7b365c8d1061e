"""``sloshlab optimize``: the fastest motion along a path under a sloshing limit."""

from __future__ import annotations

import argparse
import logging
from typing import Any

from sloshlab.cli._common import add_tool_argument

DESCRIPTION = """\
Find the fastest rest-to-rest motion along a fixed path that keeps the predicted
sloshing height of every container at or below its limit eta_lim (minus a declared
margin), within the robot's joint limits.

The path is an EE CSV in the lab's relative format (t, x, y, z, qx, qy, qz, qw relative
to the start TCP pose; solved by IK from --q0), or with --joints a joint CSV whose
forward kinematics gives the path (the lab's 2025 files). The motion is a time law
along that path: a cascade of FIR stages whose ratios are searched (--shape), with the
exponential filter of the first sloshing mode (--exp-filter) as an option.

Or --family NAME key=value ...: a trajectory family with its parameters, the names,
units and defaults of the campaign file's family motions (`sloshlab trajectory NAME
--help`; angles in degrees there, lengths in m, times in s), started from --q0 or the
family's start configuration:
%(families)s

One container at the TCP: --radius-m, --fill-height-m, --tool-offset-m X,Y,Z (as
predict; the tool without --tool-offset-m is the robot's lab tool, 0,0,0.08).
Several: --tray TRAY.yaml (examples/trays/lab_2025.yaml).

Output DIR: ee.csv (lab relative EE format), joints.csv (t, q1..q6 [rad]), eta.csv
(t [s], eta_<container> [m] with --model, over the motion and --settle-s of rest),
summary.json and report.md (duration vs the unshaped thesis law, the kinematic bound,
optional --compare-joints / --bound-joints motions; peak per container and model
against eta_lim).

--tilt off|full|FACTOR tilts the tray to compensate the acceleration (thesis eqs.
2.30-2.31, S7 eqs. 13-15): its axis leans toward a - g of the containers' mode-1
pendulum-mass centroid, which is also the rotation centre (the compensation is exact
only there), the desired yaw kept; FACTOR in [0, 1] is the fraction of the full tilt
angle. The tilted poses are solved by IK, and the joint limits and the models see the
tilted motion. --tilt-smoothing-s and --law-smoothing-s smooth the acceleration the
tilt follows (both cost duration, reported); NL2/L2 ignore tilt, so with --tilt the
default model is multimode.

--orientation free (with --shape ocp) frees the tray's tilt instead: two angles about
its own x and y axes, B-splines of the progress (--orientation-knots per axis, zero at
both ends, about --orientation-pivot), optimised together with the knot law, the joint
limits and the liquid in the constraint; the rigid-body bound with the orientation
free is the same search without the liquid. --ocp-solver ipopt (extra 'design')
solves the minimum-time problem by direct multiple shooting instead: the law and the
tilt are free functions of time, the multimode liquid of every container is inside
the problem, and each solve is checked by sloshlab (IK, joint limits, the models);
where the check fails the internal limits are tightened and it is solved again.

--sweep predicts the optimum over the 27-point omega/zeta/fill grid (--omega-rel,
--zeta-scale, --fill-rel); with --workers N or --scheduler ADDRESS it runs on Dask,
the same flags and cluster as `sloshlab run`, with the same rows as serial.

--verify runs the virtual experiment: DIR/verify/campaign.yaml (written here) through
the campaign's sim backend: the container closest to its limit (or
--verify-container NAME), executed on the simulated arm through the streamer,
filmed by both synthetic cameras over the multimode liquid and measured;
summary.json gets "verification" (measured peak +- eta_u vs eta_lim and vs the
prediction, the arm's tracking error), and the exit status is 3 when the measured
peak is above eta_lim. `sloshlab run DIR/verify/campaign.yaml` repeats it.

Example:
  sloshlab optimize EE.csv --robot smartsix --q0=0.4,0,-1.8,0,-1.8,-0.4 \\
      --eta-lim-mm 10 -o out/
  sloshlab optimize --joints TO_arc.csv --tray examples/trays/lab_2025.yaml \\
      --eta-lim-mm 15 -o arc/
  sloshlab optimize --family tilting duration=1.4 psi=30 --eta-lim-mm 20 \\
      --shape trapezoidal --verify -o tilt/
"""

_LOG = logging.getLogger(__name__)


def _families_help() -> str:
    from sloshlab.campaign.spec import FAMILY_PARAMS

    lines = []
    for fam, table in FAMILY_PARAMS.items():
        keys = []
        for k, (unit, required, default) in table.items():
            u = f" [{unit}]" if unit else ""
            keys.append(f"{k}{u}" + ("" if required else f"={default}"))
        lines.append(f"  {fam}: {', '.join(keys)}")
    return "\n".join(lines)


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Fill in the family table only when the help is shown (no import at start-up)."""

    def _format_text(self, text: str) -> str:
        if "%(families)s" in text:
            text = text.replace("%(families)s", _families_help())
        return super()._format_text(text)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``optimize`` subcommand."""
    p = subparsers.add_parser(
        "optimize",
        help="fastest motion along a path that keeps every container under eta_lim",
        description=DESCRIPTION,
        formatter_class=_Formatter,
    )
    p.add_argument(
        "path",
        nargs="?",
        default=None,
        help="EE CSV (relative, lab format) or, with --joints, a joint CSV (or --family)",
    )
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.add_argument("--joints", action="store_true", help="the path file is a joint CSV")
    from sloshlab.cli._common import (
        add_container_arguments,
        add_robot_argument,
        add_start_argument,
    )

    add_robot_argument(p)
    add_start_argument(
        p, "--q0", default_help="default translrotdec; ignored with --joints"
    )
    add_container_arguments(p, radius=0.049, fill_height=0.08)
    add_tool_argument(p)
    p.add_argument("--tray", default=None, help="tray YAML (several containers)")
    p.add_argument(
        "--eta-lim-mm",
        type=float,
        default=15.0,
        help="sloshing limit for containers without their own [mm] (default 15)",
    )
    p.add_argument(
        "--margin-mm",
        type=float,
        default=0.5,
        help="declared margin below eta_lim [mm]",
    )
    p.add_argument(
        "--model",
        default=None,
        help="model optimised with (default NL2; with --tilt multimode, as NL2 "
        "ignores tilt)",
    )
    p.add_argument(
        "--check-model",
        action="append",
        default=None,
        help="further model whose peaks must also hold (repeatable; default "
        "multimode, none with --tilt; 'none' for no check model)",
    )
    p.add_argument(
        "--tilt",
        default="off",
        metavar="off|full|free|FACTOR",
        help="tilt compensation: the tray axis leans toward a - g of the containers' "
        "pendulum-mass centroid (the rotation centre), yaw kept; FACTOR in [0, 1] is "
        "the fraction of the full tilt angle (full = 1; free: a variable of the "
        "optimisation started at 0.5, with --shape spline; default off)",
    )
    p.add_argument(
        "--tilt-smoothing-s",
        type=float,
        default=0.05,
        help="--tilt: width of each of the two centred moving averages of the "
        "compensation acceleration [s] (0.05); the tilt starts this long before the "
        "translation and ends as long after it, both counted in the duration",
    )
    p.add_argument(
        "--tilt-knots",
        type=int,
        default=0,
        help="--tilt FACTOR with --shape spline: 0 (default) keeps the factor "
        "constant; N >= 2 makes it a function of the progress k(s), a cubic "
        "B-spline with N coefficients in [0, 1], variables of the optimisation "
        "started at FACTOR",
    )
    p.add_argument(
        "--orientation",
        default="path",
        choices=["path", "free"],
        help="path (default): the tray keeps the path's orientation (or --tilt); "
        "free (with --shape ocp, no --tilt): the tray's tilt about its own x and y "
        "axes is two B-splines of the progress (zero at both ends), optimised with "
        "the time law and the liquid in the constraint; default model multimode",
    )
    p.add_argument(
        "--orientation-knots",
        type=int,
        default=4,
        help="--orientation free: free coefficients per tilt axis (4)",
    )
    p.add_argument(
        "--orientation-pivot",
        default="pendulum",
        choices=["pendulum", "tcp", "flange", "wrist"],
        help="--orientation free: rotation centre (default pendulum: the "
        "containers' mode-1 mass centroid; tcp: the tray centre)",
    )
    p.add_argument(
        "--orientation-warm-tilt",
        type=float,
        default=None,
        metavar="FACTOR",
        help="--orientation free: also warm-start from the --shape spline optimum "
        "with --tilt FACTOR (its tilt projected on the orientation splines; costs "
        "that optimisation first)",
    )
    p.add_argument(
        "--law-smoothing-s",
        type=float,
        default=0.0,
        help="width of each of two moving averages (FIR stages) applied to the time "
        "law itself [s] (0: none); makes the path acceleration C1, which a tilt that "
        "follows it needs; the law gets twice this longer",
    )
    p.add_argument(
        "--safety-factor",
        type=float,
        default=1.0,
        metavar="F",
        help="joint speeds must stay below v_max / F (thesis: 2; default 1, the limit "
        "the lab's 2025 optimum used)",
    )
    p.add_argument(
        "--accel-factor",
        type=float,
        default=1.0,
        help="scale of the robot's joint acceleration limits (default 1)",
    )
    p.add_argument(
        "--no-accel-limits", action="store_true", help="do not constrain accelerations"
    )
    p.add_argument(
        "--shape",
        default="optimise",
        choices=["optimise", "trapezoidal", "fixed", "freeform", "ocp", "spline"],
        help="FIR law shape: searched ratios, the thesis' T/2,T/4,T/4, --ratios, or "
        "freeform (searched ratios refined with 6 free speed bins; about 3x the cost); "
        "ocp: optimal control of s_dot^2 on --ocp-knots knots (COBYLA), with the "
        "rigid-body bound of the path; spline: a smooth (quintic B-spline) law, "
        "COBYLA on its coefficients, for --tilt",
    )
    p.add_argument(
        "--ocp-knots", type=int, default=20, help="--shape ocp: path segments (20)"
    )
    p.add_argument(
        "--ocp-iterations",
        type=int,
        default=250,
        help="--shape ocp: model calls of COBYLA (250)",
    )
    p.add_argument(
        "--ocp-solver",
        default="cobyla",
        choices=["cobyla", "slsqp", "ipopt"],
        help="--shape ocp: cobyla (default) or slsqp on the knot law; ipopt: direct "
        "multiple shooting with CasADi/IPOPT (extra 'design'), piecewise-constant "
        "s'' (and tilt accelerations with --orientation free) on --ocp-intervals, "
        "the multimode liquid inside the problem, every solve checked by sloshlab",
    )
    p.add_argument(
        "--ocp-intervals",
        type=int,
        default=60,
        help="--ocp-solver ipopt: intervals of the law (60)",
    )
    p.add_argument(
        "--ipopt-iterations",
        type=int,
        default=400,
        help="--ocp-solver ipopt: IPOPT's iteration limit per solve (400)",
    )
    p.add_argument(
        "--restarts",
        type=int,
        default=1,
        help="--shape ocp/spline: COBYLA restarts from the shortest feasible point, "
        "each with 0.3 times the previous trust radius and its own "
        "--ocp-iterations budget (1; on the lab's arc with --tilt 0.5, 3 restarts "
        "cost ~1.6x the CPU)",
    )
    p.add_argument(
        "--spline-weights",
        type=int,
        default=10,
        help="--shape spline: free coefficient weights of the law (10)",
    )
    p.add_argument(
        "--ocp-warm-fir",
        action="store_true",
        help="--shape ocp: also warm-start from the FIR ratio optimum",
    )
    p.add_argument("--ratios", default="0.5,0.5", help="r2,r3 for --shape fixed")
    p.add_argument("--exp-filter", action="store_true", help="exponential filter on s")
    p.add_argument(
        "--robust",
        action="store_true",
        help="constrain the omega/zeta/fill extremes too (see --omega-rel ...)",
    )
    p.add_argument("--omega-rel", type=float, default=0.05, help="omega spread (0.05)")
    p.add_argument(
        "--zeta-scale", default="0.5,2", help="zeta multipliers low,high (0.5,2)"
    )
    p.add_argument("--fill-rel", type=float, default=0.05, help="fill spread (0.05)")
    p.add_argument(
        "--sweep", action="store_true", help="report the 27-point omega/zeta/fill sweep"
    )
    p.add_argument(
        "--settle-s",
        type=float,
        default=1.5,
        help="rest predicted after the motion [s]",
    )
    p.add_argument(
        "--compare-joints",
        default=None,
        help="a reference joint CSV (e.g. the lab's optimum): its duration and "
        "predicted peaks are reported",
    )
    p.add_argument(
        "--bound-joints",
        default=None,
        help="a rigid-body bound joint CSV: its duration is reported",
    )
    p.add_argument(
        "--family",
        nargs="+",
        default=None,
        metavar="NAME|KEY=VALUE",
        help="the path from a trajectory family NAME and its KEY=VALUE parameters "
        "(listed above), instead of a file",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="run --sweep on a local Dask cluster of N worker processes (as sloshlab run)",
    )
    g.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run --sweep on an existing Dask cluster, e.g. tcp://127.0.0.1:8786",
    )
    p.add_argument(
        "--verify",
        action="store_true",
        help="virtual experiment: execute on the simulated arm, film, measure",
    )
    p.add_argument(
        "--verify-container",
        default=None,
        metavar="NAME",
        help="with --verify: the container to film (default: the one closest to its "
        "limit)",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import json
    import time
    from pathlib import Path

    from sloshlab.cli._common import (
        check_container,
        parse_configuration,
        parse_vector,
        tool_from_args,
    )
    from sloshlab.design import DesignOptions, DesignPath, optimize_motion
    from sloshlab.design.optimize import RobustRanges
    from sloshlab.design.report import (
        moving_part,
        reference_peaks,
        write_outputs,
    )
    from sloshlab.errors import ConfigError
    from sloshlab.robots import get_robot
    from sloshlab.sloshing import Container
    from sloshlab.sloshing.tray import Tray, TrayContainer, load_tray
    from sloshlab.trajectory.io import read_ee_csv, read_joint_csv

    robot = get_robot(args.robot)
    if args.tray:
        tray = load_tray(args.tray)
    else:
        radius, fill = check_container(args.radius_m, args.fill_height_m)
        tool = tool_from_args(args, robot)
        xyz = tool.flange2tcp[:3, 3]
        tray = Tray(
            containers=(
                TrayContainer(
                    "c1", (0.0, 0.0, 0.0), Container(radius=radius, fill_height=fill)
                ),
            ),
            tool_offset=(float(xyz[0]), float(xyz[1]), float(xyz[2])),
        )
    tilt_free = args.tilt.strip().lower() == "free"
    tilt = 0.5 if tilt_free else _tilt_factor(args.tilt)
    turned = tilt is not None or args.orientation == "free"
    model = args.model or ("multimode" if turned else "NL2")
    default_checks = ["none"] if turned else ["multimode"]
    checks = args.check_model if args.check_model is not None else default_checks
    checks = [] if checks == ["none"] else checks
    zs = parse_vector(args.zeta_scale, 2, name="--zeta-scale")
    ranges = RobustRanges(args.omega_rel, (zs[0], zs[1]), args.fill_rel)
    ratios = parse_vector(args.ratios, 2, name="--ratios")
    opts = DesignOptions(
        model=model,
        check_models=tuple(checks),
        eta_lim=args.eta_lim_mm * 1e-3,
        margin=args.margin_mm * 1e-3,
        speed_factor=args.safety_factor,
        accel_limits=not args.no_accel_limits,
        accel_factor=args.accel_factor,
        shape=args.shape,
        ratios=(ratios[0], ratios[1]),
        exp_filter=args.exp_filter,
        robust=ranges if args.robust else None,
        settle=args.settle_s,
        ocp_knots=args.ocp_knots,
        ocp_iterations=args.ocp_iterations,
        ocp_warm_fir=args.ocp_warm_fir,
        ocp_solver=args.ocp_solver,
        ocp_intervals=args.ocp_intervals,
        ipopt_iterations=args.ipopt_iterations,
        tilt=tilt,
        tilt_smoothing=args.tilt_smoothing_s,
        law_smoothing=args.law_smoothing_s,
        tilt_free=tilt_free,
        tilt_knots=args.tilt_knots,
        ocp_restarts=args.restarts,
        spline_weights=args.spline_weights,
        orientation=args.orientation,
        orientation_knots=args.orientation_knots,
        orientation_pivot=args.orientation_pivot,
        orientation_warm_tilt=args.orientation_warm_tilt,
    )
    if (args.path is None) == (args.family is None):
        msg = "give the path file or --family NAME KEY=VALUE ..., one of the two"
        raise ConfigError(msg)
    if (args.workers is not None or args.scheduler) and not args.sweep:
        msg = "--workers/--scheduler run the --sweep on Dask; add --sweep"
        raise ConfigError(msg)
    if args.workers is not None and args.workers < 1:
        msg = f"--workers must be >= 1, got {args.workers}"
        raise ConfigError(msg)
    filmed = _verify_container(args, tray)
    if args.family is not None:
        if args.joints:
            msg = "--joints reads a joint file; a --family path is an EE motion"
            raise ConfigError(msg)
        t_ee, transforms, q0 = _family_path(args, robot)
        path = DesignPath.from_relative_ee(
            robot, transforms, q0, tray.flange2tcp, t=t_ee
        )
    elif args.joints:
        jt = read_joint_csv(args.path)
        path = DesignPath.from_joints(robot, moving_part(jt.q), tray.flange2tcp)
    else:
        ee = read_ee_csv(args.path)
        q0 = parse_configuration(
            args.q0 or "translrotdec", robot, name="--q0", deg=args.deg
        )
        path = DesignPath.from_relative_ee(
            robot, ee.transforms(), q0, tray.flange2tcp, t=ee.t
        )
    result = optimize_motion(path, tray, opts)
    sweep_wall = time.perf_counter()
    sweep = _sweep(args, result, path, tray, ranges) if args.sweep else None
    sweep_wall = time.perf_counter() - sweep_wall
    refs = {}
    if args.compare_joints:
        jt = read_joint_csv(args.compare_joints)
        refs["compare"] = reference_peaks(
            robot, jt, tray, opts, name=args.compare_joints
        )
    if args.bound_joints:
        jt = read_joint_csv(args.bound_joints)
        q = moving_part(jt.q)
        refs["bound"] = {
            "file": args.bound_joints,
            "duration_s": (q.shape[0] - 1) * opts.dt,
        }
    out = Path(args.output)
    summary = write_outputs(out, result, path, tray, sweep=sweep, references=refs)
    if sweep is not None:
        summary["robustness_sweep"]["executor"] = _executor_name(args)
        summary["robustness_sweep"]["wall_s"] = sweep_wall
    if args.verify:
        summary["verification"] = _verify(out, result, tray, args.robot, filmed)
    if sweep is not None or args.verify:
        _rewrite(out, summary)
    print(
        json.dumps(
            {k: summary[k] for k in ("duration_s", "model", "containers")}, indent=1
        )
    )
    print(f"wrote {out}/ee.csv, joints.csv, eta.csv, summary.json, report.md")
    ori = summary.get("orientation")
    if ori is not None:
        rbo = ori["rigid_body_bound_free_orientation_s"]
        what = (
            "free in time (IPOPT)"
            if ori["knots_per_axis"] is None
            else f"{ori['knots_per_axis']} per axis"
        )
        bound = (
            "not computed"
            if rbo is None
            else f"{rbo:.3f} s (no tilt {summary['rigid_body_bound_s']:.3f} s)"
        )
        print(
            f"free orientation ({what}, pivot {ori['pivot']}): max tilt "
            f"{ori['max_tilt_deg']:.2f} deg; rigid-body bound with it {bound}"
        )
    v = summary.get("verification")
    if v is not None:
        verdict = "within" if v["within_limit"] else "ABOVE"
        print(
            f"virtual experiment, container {v['container']}: measured peak "
            f"{v['measured_peak_mm']:.2f} +- {v['eta_u_mm']:.2f} mm, {verdict} eta_lim "
            f"{v['eta_lim_mm']:.2f} mm (predicted {v['predicted_mm'][opts.model]:.2f} "
            f"mm with {opts.model}; the filmed liquid, multimode from the achieved "
            f"joints, is {'within' if v['reference_within_limit'] else 'ABOVE'} it)"
        )
        if v.get("executed_as_planned") is False:
            print(
                "  the simulated arm did not follow the optimum (TCP tracking error "
                f"{v['tracking_max_tcp_mm']:.2f} mm): the film is of another motion"
            )
        if not v["within_limit"]:
            return 3
    return 0


def _tilt_factor(text: str) -> float | None:
    """``--tilt``: None for off, 1 for full, else a factor in [0, 1]."""
    from sloshlab.errors import ConfigError

    word = text.strip().lower()
    if word == "off":
        return None
    if word == "full":
        return 1.0
    try:
        k = float(word)
    except ValueError:
        k = float("nan")
    if not (0.0 <= k <= 1.0):
        msg = f"--tilt must be off, full or a factor in [0, 1], got {text!r}"
        raise ConfigError(msg)
    return k


def _value(text: str) -> float | str:
    """Parse a family parameter: a number (in the family's unit), else a string."""
    try:
        return float(text)
    except ValueError:
        return text


def _family_path(args: argparse.Namespace, robot: Any) -> tuple[Any, Any, Any]:
    """``(t, tcp_start2tcp (n, 4, 4), q0)`` of ``--family NAME KEY=VALUE ...``.

    The family and its parameters go through the campaign file's parser (the same
    names, units, defaults and errors as a campaign's family motion) and its EE
    generator; the start is ``--q0`` or the family's start configuration.
    """
    from sloshlab.campaign.run import items_of
    from sloshlab.campaign.spec import expand_sweep, parse_campaign
    from sloshlab.campaign.stages import ee_motion
    from sloshlab.cli._common import parse_configuration
    from sloshlab.errors import ConfigError
    from sloshlab.trajectory.io import EETrajectory

    name, *pairs = args.family
    params: dict[str, float | str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key or not value:
            msg = f"--family {name}: expected KEY=VALUE, got {pair!r}"
            raise ConfigError(msg)
        if key in params:
            msg = f"--family {name}: {key} given twice"
            raise ConfigError(msg)
        params[key] = _value(value)
    motion: dict[str, Any] = {"name": "family", "family": name, "params": params}
    if args.q0:
        q0 = parse_configuration(args.q0, robot, name="--q0", deg=args.deg)
        motion["start_q_rad"] = [float(v) for v in q0]
    data = {"name": "optimize", "robot": args.robot, "backend": "none"}
    try:
        camp = parse_campaign({**data, "motions": [motion]})
    except ConfigError as err:
        text = str(err).replace("motions[0] (family).", "").replace("params.", "")
        msg = f"--family {name}: {text}"
        raise ConfigError(msg) from err
    item = items_of(expand_sweep(camp), ".")[0]
    t, pose = ee_motion(item)
    return t, EETrajectory(t=t, pose=pose).transforms(), item.start_q


def _executor_name(args: argparse.Namespace) -> str:
    if args.scheduler:
        return f"dask {args.scheduler}"
    if args.workers is not None:
        return f"dask, local cluster of {args.workers} workers"
    return "serial"


def _sweep(
    args: argparse.Namespace, result: Any, path: Any, tray: Any, ranges: Any
) -> list[dict[str, Any]]:
    """Run the robustness sweep, serially or on the campaign's Dask cluster."""
    import math

    from sloshlab._signals import stop_signals
    from sloshlab.design.robustness import robustness_sweep

    if args.workers is None and not args.scheduler:
        return robustness_sweep(result, path, tray, ranges)
    from sloshlab.campaign.run import dask_client

    # the cluster's start/stop chatter (INFO) is not this command's output
    logging.getLogger("distributed").setLevel(logging.WARNING)
    with stop_signals():  # Ctrl-C / SIGTERM: the finally closes the cluster
        client = dask_client(args.workers, args.scheduler)
        try:
            slots = max(1, sum(client.nthreads().values()))

            def dask_map(f: Any, tasks: Any) -> Any:
                return client.gather(client.map(f, tasks, pure=False))

            return robustness_sweep(
                result,
                path,
                tray,
                ranges,
                map_fn=dask_map,
                chunk_size=max(1, math.ceil(26 / (2 * slots))),
            )
        finally:
            client.close()
            cluster = getattr(client, "cluster", None)
            if args.scheduler is None and cluster is not None:
                cluster.close()


def _verify_container(args: argparse.Namespace, tray: Any) -> int | None:
    """``--verify-container NAME``: its index in the tray (None: the default)."""
    from sloshlab.errors import ConfigError

    if args.verify_container is None:
        return None
    if not args.verify:
        msg = "--verify-container picks the container --verify films; add --verify"
        raise ConfigError(msg)
    names = [c.name for c in tray.containers]
    if args.verify_container not in names:
        msg = (
            f"--verify-container: no container {args.verify_container!r} in the tray "
            f"(it has {', '.join(names)})"
        )
        raise ConfigError(msg)
    return names.index(args.verify_container)


def _verify(
    out: Any, result: Any, tray: Any, robot: str, container: int | None = None
) -> dict[str, Any]:
    """Run the virtual experiment (campaign, sim backend, film) and judge it."""
    import time
    from pathlib import Path

    import numpy as np

    from sloshlab.campaign import run_campaign
    from sloshlab.design.verify import (
        VERIFY_MOTION,
        verdict,
        write_verification_campaign,
    )
    from sloshlab.errors import ConfigError
    from sloshlab.vision import measure_experiment

    w0, c0 = time.perf_counter(), time.process_time()
    folder = Path(out) / "verify"
    camp, k = write_verification_campaign(
        folder, result, tray, robot, container=container
    )
    res = run_campaign(camp, folder, progress=False, report=False, log=_LOG.info)
    rows = [r for r in res.rows if r["motion"] == VERIFY_MOTION]
    rec = next((m for m in res.motions if m.get("motion") == VERIFY_MOTION), {})
    film = rec.get("film")
    if res.problems or not film or film.get("status") != "ok":
        why = "; ".join(res.problems) or (film or {}).get("reason", "no film")
        msg = f"--verify: the virtual experiment failed ({camp}): {why}"
        raise ConfigError(msg)
    w1, c1 = time.perf_counter(), time.process_time()
    m = measure_experiment(folder / film["videos"])
    w2, c2 = time.perf_counter(), time.process_time()
    if not np.isfinite(m.eta).any():
        msg = f"--verify: no measured height in {folder / film['videos']}"
        raise ConfigError(msg)
    i = int(np.nanargmax(m.eta))
    v = verdict(
        result,
        tray,
        k,
        measured_peak=float(m.eta[i]),
        measured_u=float(m.eta_u[i]),
        rows=rows,
        film=film,
        execute=rec.get("execute"),
    )
    v["campaign"] = str(camp)
    v["wall_s"] = time.perf_counter() - w0
    v["cpu_s"] = time.process_time() - c0
    # the campaign (plan, stream on the simulated arm, predict, render, measure, compare)
    # and the second measurement of its videos, for eta_u
    v["campaign_wall_s"], v["campaign_cpu_s"] = w1 - w0, c1 - c0
    v["eta_u_measure_wall_s"], v["eta_u_measure_cpu_s"] = w2 - w1, c2 - c1
    return v


def _rewrite(out: Any, summary: dict[str, Any]) -> None:
    """Write summary.json again with the sweep executor and the verification."""
    import json
    from pathlib import Path

    d = Path(out)
    (d / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    v = summary.get("verification")
    if v is None:
        return
    ach = v["achieved"]
    lines = [
        "",
        "## Virtual experiment (simulated arm, filmed, measured)",
        "",
        f"Container {v['container']}: {v['filmed']}. Campaign `{v['campaign']}`.",
        "",
        "| | peak [mm] |",
        "|---|---|",
        f"| measured (± eta_u) | {v['measured_peak_mm']:.2f} ± {v['eta_u_mm']:.2f} |",
        f"| eta_lim | {v['eta_lim_mm']:.2f} |",
    ]
    for model, pk in v["predicted_mm"].items():
        lines.append(f"| predicted, {model} (optimiser) | {pk:.2f} |")
    for model, a in ach.items():
        if a["peak_pred_mm"] is not None:
            lines.append(
                f"| predicted, {model} (achieved joints) | {a['peak_pred_mm']:.2f} |"
            )
    lines += [
        "",
        f"Measured peak within eta_lim: {v['within_limit']}; with 2 eta_u: "
        f"{v['within_limit_with_u']}. The filmed liquid (multimode from the achieved "
        f"joints) within eta_lim: {v['reference_within_limit']}.",
        "",
    ]
    if v.get("tracking_max_tcp_mm") is not None:
        lines += [
            f"Simulated arm: TCP tracking error {v['tracking_max_tcp_mm']:.3f} mm, "
            f"executed as planned: {v['executed_as_planned']}.",
            "",
        ]
    with (d / "report.md").open("a", encoding="utf-8") as f:
        f.write("\n".join(lines))
