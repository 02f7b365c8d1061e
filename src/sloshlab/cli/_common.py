"""Flags and parsers shared by the CLI commands (units are converted here, at the edge).

One meaning per flag name, in every command:

==========================  =================================================================
``--robot``                 ``smartsix`` or ``racer5``
``--tool-offset-m X,Y,Z``   TCP in the flange frame [m]; default: the robot data's lab tool
                            (``RobotModel.tool_offset``, 0,0,0.08)
``--q0`` / ``--start``      a start configuration: a name of the robot data (``rotdec``,
                            ``matrix2024``, ...) or 6 joint angles [rad, or deg with ``--deg``];
                            a negative first value works as written (``--q0 -0.5,0.2,...``,
                            see :func:`sloshlab.cli.main.join_negative_values`)
``--deg``                   the joint values *I give* are degrees
``--dt``                    a sample period [s]
``--safety-factor F``       joint speeds must stay below ``v_max / F``
``--q-offset-deg``          subtracted from every row of a joint file [deg]
``--unwrap``                remove the 2 pi jumps of multi-turn joints in a joint file
``--lab-2024``              the lab's 2024 joint files: the robot data's file offset + unwrap
``--stop-after``            end a long-running command after this many seconds
``--radius-m``              container radius [m]
``--fill-height-m``         liquid height at rest [m]
==========================  =================================================================
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from sloshlab._plausible import CONTAINER_LIMITS
from sloshlab.errors import ConfigError, LimitError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from sloshlab.joint_trajectory import JointTrajectory
    from sloshlab.robots.model import RobotModel
    from sloshlab.robots.tool import Tool

__all__ = [
    "CONTAINER_RULES",
    "add_container_arguments",
    "add_joint_file_arguments",
    "add_robot_argument",
    "add_safety_factor_argument",
    "add_start_argument",
    "add_tool_argument",
    "check_container",
    "check_dt",
    "joint_file_options",
    "parse_configuration",
    "parse_models",
    "parse_vector",
    "read_joint_file",
    "tool_from_args",
]

#: Plausible container sizes [m] (inclusive): radius 5 mm to 1 m, fill 2 mm to 2 m.
CONTAINER_RULES = CONTAINER_LIMITS

#: Longest plausible sample period of a joint or EE file [s].
MAX_DT = 1.0


def parse_vector(text: str, n: int, *, name: str, scale: float = 1.0) -> list[float]:
    """Parse ``"a,b,c"`` (commas or spaces) into ``n`` finite floats times ``scale``."""
    parts = [p for p in text.replace(",", " ").split() if p]
    if len(parts) != n:
        msg = f"{name} needs {n} comma-separated numbers, got {len(parts)}: {text!r}"
        raise ConfigError(msg)
    try:
        values = [float(p) * scale for p in parts]
    except ValueError as err:
        msg = f"{name}: {text!r} is not a list of numbers"
        raise ConfigError(msg) from err
    if not all(math.isfinite(v) for v in values):
        msg = f"{name}: {text!r} contains a non-finite number"
        raise ConfigError(msg)
    return values


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--robot {smartsix,racer5}``."""
    parser.add_argument(
        "--robot",
        default="smartsix",
        choices=["smartsix", "racer5"],
        help="robot model (default: smartsix)",
    )


def add_tool_argument(parser: argparse.ArgumentParser, *aliases: str) -> None:
    """Add ``--tool-offset-m X,Y,Z`` (default: the robot data's lab tool).

    ``aliases`` are deprecated spellings with the same meaning and unit (``--tool``).
    """
    parser.add_argument(
        "--tool-offset-m",
        *aliases,
        dest="tool_offset_m",
        default=None,
        metavar="X,Y,Z",
        help="TCP position in the flange frame [m] (default: the robot's lab tool, "
        "0,0,0.08 = the container 80 mm along the flange z axis; 0,0,0 = the flange)",
    )


def tool_from_args(args: argparse.Namespace, robot: RobotModel) -> Tool:
    """Return the tool of ``--tool-offset-m`` or, without it, ``robot.default_tool``.

    Raises
    ------
    ConfigError
        Not 3 numbers, or an offset longer than 2 m (a value in mm?).
    """
    from sloshlab.robots.tool import Tool

    text = getattr(args, "tool_offset_m", None)
    if text is None:
        return robot.default_tool
    xyz = parse_vector(text, 3, name="--tool-offset-m")
    length = math.sqrt(sum(v * v for v in xyz))
    if length > 2.0:
        msg = (
            f"--tool-offset-m {text!r} is {length:g} m from the flange; a tool must be "
            f"within 2 m (the value is in metres, not mm)"
        )
        raise ConfigError(msg)
    return Tool.from_offset(xyz)


def parse_configuration(
    text: str, robot: RobotModel, *, name: str, deg: bool = False
) -> NDArray[np.float64]:
    """Return a configuration given by name or as 6 joint angles, checked against the limits.

    Parameters
    ----------
    text : str
        A key of ``robot.start_configurations`` (``"rotdec"``) or 6 numbers.
    robot : RobotModel
    name : str
        The flag, for messages (``"--q0"``).
    deg : bool
        The numbers are degrees (``--deg``).

    Returns
    -------
    ndarray, shape (6,)
        Joint angles [rad].

    Raises
    ------
    ConfigError
        An unknown name or not 6 numbers.
    LimitError
        A joint outside its limits (the message suggests ``--deg`` when the values read
        as radians look like degrees).
    """
    import numpy as np

    key = text.strip()
    if key in robot.start_configurations:
        return np.array(robot.start_configurations[key], dtype=np.float64)
    if key and (key[0].isalpha() or key[0] == "_"):
        msg = (
            f"{name}: unknown start configuration {key!r} of the {robot.name}; give 6 "
            f"joint angles or one of {sorted(robot.start_configurations)}"
        )
        raise ConfigError(msg)
    q = np.array(
        parse_vector(text, 6, name=name, scale=math.pi / 180.0 if deg else 1.0)
    )
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    bad = np.flatnonzero((q < lo) | (q > hi))
    if bad.size:
        j = int(bad[0])
        unit = "deg" if deg else "rad"
        given = math.degrees(q[j]) if deg else q[j]
        msg = (
            f"{name}: joint {j + 1} = {given:g} {unit} is outside its limits "
            f"[{math.degrees(lo[j]):.0f}, {math.degrees(hi[j]):.0f}] deg of the {robot.name}"
        )
        if not deg and (np.abs(q) > 2 * math.pi).any():
            msg += "; the values look like degrees: add --deg"
        raise LimitError(msg)
    return q


def add_start_argument(
    parser: argparse.ArgumentParser,
    flag: str = "--q0",
    *,
    required: bool = False,
    default_help: str = "",
) -> None:
    """Add a start configuration flag (a name or 6 angles) and ``--deg``."""
    parser.add_argument(
        flag,
        required=required,
        default=None,
        metavar="NAME|Q1,...,Q6",
        help="start configuration: a name of the robot data (e.g. rotdec, matrix2024) or 6 "
        'comma-separated joint angles [rad; deg with --deg], e.g. "-0.5,0.2,-1.6,0,-1.4,0.3"'
        + (f" ({default_help})" if default_help else ""),
    )
    if not any("--deg" in a.option_strings for a in parser._actions):
        parser.add_argument(
            "--deg",
            action="store_true",
            help="the joint angles given on the command line are in degrees",
        )


def add_safety_factor_argument(parser: argparse.ArgumentParser, *, role: str) -> None:
    """Add ``--safety-factor F`` with the role's default (see :mod:`sloshlab.robots.checks`)."""
    default = (
        "2 for a generated joint move"
        if role == "move"
        else ("1 for a test motion, with a warning above v_max/2")
    )
    parser.add_argument(
        "--safety-factor",
        type=float,
        default=None,
        metavar="F",
        help=f"joint speeds must stay below v_max / F (default: {default}; the speed "
        "limits' source is unverified, docs/robots.md)",
    )


def check_dt(dt: float, *, name: str = "--dt") -> float:
    """Return a sample period [s]: positive, finite and at most 1 s (catches a value in ms)."""
    if not (math.isfinite(dt) and 0.0 < dt <= MAX_DT):
        msg = (
            f"{name} is a sample period in seconds, in (0, {MAX_DT:g}] s; got {dt!r} "
            f"(the lab's files: 0.002 s)"
        )
        raise ConfigError(msg)
    return dt


def add_joint_file_arguments(
    parser: argparse.ArgumentParser, *, dt: bool = True
) -> None:
    """Add ``--dt``, ``--q-offset-deg``, ``--unwrap`` and ``--lab-2024`` for a joint CSV."""
    if dt:
        parser.add_argument(
            "--dt",
            type=float,
            default=0.002,
            metavar="S",
            help="sample period of joint files without a time column [s] (default 0.002)",
        )
    parser.add_argument(
        "--q-offset-deg",
        default=None,
        metavar="Q1,...,Q6",
        help="subtracted from every row of the joint file [deg] (the lab's 2024 files: "
        "0,0,90,0,0,0)",
    )
    parser.add_argument(
        "--unwrap",
        action="store_true",
        help="remove 2 pi jumps of the multi-turn joints (joint 6 of the lab's 2024 files "
        "is wrapped to (-pi, pi])",
    )
    parser.add_argument(
        "--lab-2024",
        action="store_true",
        help="the lab's 2024 joint files: --q-offset-deg 0,0,90,0,0,0 --unwrap (from the "
        "robot data)",
    )


def joint_file_options(
    args: argparse.Namespace, robot: RobotModel
) -> tuple[NDArray[np.float64] | None, bool]:
    """``(q_offset [rad] or None, unwrap)`` from the joint-file flags."""
    import numpy as np

    offset = None
    if getattr(args, "q_offset_deg", None) is not None:
        offset = np.array(
            parse_vector(
                args.q_offset_deg, 6, name="--q-offset-deg", scale=math.pi / 180.0
            )
        )
    unwrap = bool(getattr(args, "unwrap", False))
    if getattr(args, "lab_2024", False):
        if offset is not None:
            msg = "--lab-2024 sets the joint offset; do not also give --q-offset-deg"
            raise ConfigError(msg)
        offset = np.array(robot.joint_file_offset, dtype=np.float64)
        unwrap = True
    return offset, unwrap


def read_joint_file(
    args: argparse.Namespace, path: str, robot: RobotModel
) -> JointTrajectory:
    """Read a joint CSV with the joint-file flags (``--dt``, offset, unwrap)."""
    from sloshlab.trajectory.io import read_joint_csv

    offset, unwrap = joint_file_options(args, robot)
    dt = check_dt(float(getattr(args, "dt", 0.002)))
    return read_joint_csv(path, dt=dt, q_offset=offset, unwrap=unwrap, robot=robot)


def add_container_arguments(
    parser: argparse.ArgumentParser, *, radius: float | None, fill_height: float | None
) -> None:
    """Add ``--radius-m`` and ``--fill-height-m`` (the campaign keys' names)."""
    parser.add_argument(
        "--radius-m",
        type=float,
        default=radius,
        metavar="R",
        help="container radius [m]"
        + (f" (default {radius:g})" if radius is not None else ""),
    )
    parser.add_argument(
        "--fill-height-m",
        type=float,
        default=fill_height,
        metavar="H",
        help="liquid height at rest [m]"
        + (f" (default {fill_height:g})" if fill_height is not None else ""),
    )


def add_dataset_container_arguments(
    parser: argparse.ArgumentParser, *, radius: float, fill_height: float
) -> None:
    """Add ``--radius-m``/``--radius`` and ``--fill-height-m``/``--fill-height``.

    The container of a validation data set (``validate``, ``identify``); stored as
    ``args.radius`` and ``args.fill_height`` [m].
    """
    parser.add_argument(
        "--radius-m",
        "--radius",
        dest="radius",
        type=float,
        default=radius,
        metavar="M",
        help=f"container radius [m] (default {radius:g})",
    )
    parser.add_argument(
        "--fill-height-m",
        "--fill-height",
        dest="fill_height",
        type=float,
        default=fill_height,
        metavar="M",
        help=f"static fill height [m] (default {fill_height:g})",
    )


def parse_models(
    values: list[str] | None, known: tuple[str, ...] | list[str], *, default: str
) -> list[str]:
    """Model names of a repeatable ``--model`` (each may be comma-separated, or ``all``).

    Raises
    ------
    ConfigError
        An unknown name (the message lists the known ones).
    """
    names: list[str] = []
    for value in values or [default]:
        for name in (v.strip() for v in value.split(",")):
            if not name:
                continue
            if name == "all":
                names.extend(known)
                continue
            if name not in known:
                msg = f"--model: unknown model {name!r}; choose 'all' or one of: {', '.join(known)}"
                raise ConfigError(msg)
            names.append(name)
    return list(dict.fromkeys(names))


def check_container(radius: float, fill_height: float) -> tuple[float, float]:
    """Check a container's size [m] against :data:`CONTAINER_RULES`.

    Raises
    ------
    ConfigError
        Naming the flag, the value and the rule (a value in mm is the usual cause).
    """
    from sloshlab._plausible import check_container as check

    check(radius, fill_height, names=("--radius-m", "--fill-height-m"))
    return radius, fill_height
