"""Reading and writing trajectory CSV files (end-effector and joint).

End-effector (EE) files hold ``t, x, y, z, qx, qy, qz, qw``: time [s], position [m] and a
unit quaternion ``(x, y, z, w)``. Two layouts are read and written:

* the *thesis* layout of the lab's files: no header, ``;``-separated (``,`` is accepted
  too);
* a *headed* layout: one header line naming the columns, ``,``-separated.

The lab's EE files are **relative to the start pose** of the tool centre point (TCP):
the position is a displacement in base-aligned axes and the rotation is post-multiplied
in the start TCP frame, i.e. ``p(k) = p0 + p_csv(k)`` and ``R(k) = R0 @ R_csv(k)``; see
:func:`sloshlab.trajectory.io.absolute_tcp_poses`.

Joint files hold ``q1..q6`` [rad] with or without a leading time column, with or without
a header; :func:`read_joint_csv` returns the one joint type,
:class:`sloshlab.joint_trajectory.JointTrajectory`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import DataFileError
from sloshlab.frames import matrix_from_quat, transform_from
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.tables import read_table

if TYPE_CHECKING:
    from sloshlab.robots.model import RobotModel

__all__ = [
    "EETrajectory",
    "absolute_tcp_poses",
    "read_ee_csv",
    "read_joint_csv",
    "write_ee_csv",
    "write_joint_csv",
]

EE_COLUMNS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
JOINT_COLUMNS = ("t", "q1", "q2", "q3", "q4", "q5", "q6")
#: Tolerance on quaternion norms read from files (the lab writes 15 digits).
QUAT_NORM_TOL = 1e-6
#: Default sample period of files without a time column [s] (the lab's 500 Hz).
DEFAULT_DT = 0.002
#: Largest plausible |time| [s] (11.6 days): beyond it a number is corrupt or not seconds.
MAX_TIME = 1e6
#: Largest plausible |position| of a TCP [m]: beyond it the file is not in metres.
MAX_POSITION = 100.0
#: Largest plausible |joint angle| [rad] (the Comau J6 turns +-2700 deg = 47 rad).
MAX_ANGLE = 100.0


@dataclass(frozen=True, slots=True)
class EETrajectory:
    """An end-effector trajectory sampled in time: what a pose file holds.

    The Cartesian samples only. A generated test motion
    (:class:`sloshlab.trajectory.families.Motion`) is a different object: it carries
    these samples *and* the exact analytic velocities, accelerations and yaw/tilt
    series, which no file holds; ``Motion.to_ee_trajectory()`` drops them.

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Strictly increasing time stamps [s].
    pose : ndarray, shape (n_steps, 7)
        ``(x, y, z, qx, qy, qz, qw)``: position [m] and unit quaternion.
    """

    t: NDArray[np.float64]
    pose: NDArray[np.float64]

    def transforms(self) -> NDArray[np.float64]:
        """Return the poses as homogeneous transforms, shape ``(n_steps, 4, 4)``."""
        return transform_from(matrix_from_quat(self.pose[:, 3:]), self.pose[:, :3])

    @property
    def duration(self) -> float:
        """Time span of the trajectory [s]."""
        return float(self.t[-1] - self.t[0])


def _read_table(
    path: Path, n_expected: tuple[int, ...]
) -> tuple[NDArray[np.float64], list[str] | None, NDArray[np.int64], int]:
    """Read a numeric CSV table (:func:`sloshlab.tables.read_table`).

    Returns the values, the header (lower case, or None), the file line number
    (1-based) of each data row and that of the first line, so that every message names
    the line a user sees in an editor.
    """
    table = read_table(path, n_columns=n_expected)
    header = None if table.header is None else [h.lower() for h in table.header]
    # cells are named by column number (1-based) in the messages, header or not
    values = replace(table, header=None).numbers()
    return values, header, table.lines, table.first_line


def _check_bound(
    path: Path,
    values: NDArray[np.float64],
    lines: NDArray[np.int64],
    bound: float,
    what: str,
    unit: str,
    columns: str,
) -> None:
    """Refuse values beyond ``bound`` (a unit slip or a corrupt number), naming the row."""
    over = np.abs(values) > bound
    if over.any():
        r, c = np.argwhere(over)[0]
        msg = (
            f"{path}: row {int(lines[r])}: {what} {values[r, c]:.6g} {unit} in column "
            f"{columns.split(',')[c]} is beyond {bound:g} {unit}; not plausible "
            f"(is the file in {unit}?)"
        )
        raise DataFileError(msg)


def _check_time(path: Path, t: NDArray[np.float64], lines: NDArray[np.int64]) -> None:
    _check_bound(path, t[:, None], lines, MAX_TIME, "time", "s", "t")
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0))
    if bad.size:
        k = int(bad[0]) + 1
        word = "duplicated" if dt[bad[0]] == 0 else "decreasing"
        msg = (
            f"{path}: row {int(lines[k])}: time {float(t[k])!r} s is {word} "
            f"(previous row has {float(t[k - 1])!r} s); time stamps must strictly increase"
        )
        raise DataFileError(msg)


def _columns_by_header(
    path: Path, header: list[str], names: tuple[str, ...], line: int
) -> list[int]:
    aliases = {"time": "t", "t_s": "t", "time_s": "t"}
    canon = [aliases.get(h, h) for h in header]
    missing = [n for n in names if n not in canon]
    if missing:
        msg = (
            f"{path}: row {line}: header {header} lacks column(s) {missing}; expected "
            f"{list(names)}"
        )
        raise DataFileError(msg)
    return [canon.index(n) for n in names]


def read_ee_csv(path: str | Path) -> EETrajectory:
    """Read an end-effector trajectory CSV (thesis or headed layout).

    Parameters
    ----------
    path : str or Path
        File with columns ``t, x, y, z, qx, qy, qz, qw`` [s, m, -]; ``;`` or ``,``
        separated; optional header line.

    Returns
    -------
    EETrajectory
        Time and pose vectors; quaternions are renormalised (after the norm check).

    Raises
    ------
    DataFileError
        Unreadable file, wrong column count, a non-number, NaN, time stamps that do not
        strictly increase, a quaternion whose norm is off 1 by more than 1e-6, or a value
        beyond what the unit allows (|t| > 1e6 s, |position| > 100 m). The message names
        the file and the row (its line number in the file).
    """
    p = Path(path)
    values, header, lines, head_line = _read_table(p, (8,))
    if header is not None:
        values = values[:, _columns_by_header(p, header, EE_COLUMNS, head_line)]
    t = values[:, 0].copy()
    _check_time(p, t, lines)
    _check_bound(p, values[:, 1:4], lines, MAX_POSITION, "position", "m", "x,y,z")
    quat = values[:, 4:8]
    with np.errstate(
        over="ignore"
    ):  # 1e300 components: an infinite norm, refused below
        norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > QUAT_NORM_TOL)
    if bad.size:
        k = int(bad[0])
        msg = (
            f"{p}: row {int(lines[k])}: quaternion (qx, qy, qz, qw) = {quat[k].tolist()} "
            f"has norm {norm[k]:.9f}; expected a unit quaternion"
        )
        raise DataFileError(msg)
    pose = values[:, 1:8].copy()
    pose[:, 3:] /= norm[:, None]
    return EETrajectory(t=t, pose=pose)


def write_ee_csv(
    path: str | Path,
    t: npt.ArrayLike,
    pose: npt.ArrayLike,
    *,
    layout: str = "headed",
) -> Path:
    """Write an end-effector trajectory CSV.

    Parameters
    ----------
    path : str or Path
        Output file.
    t : array-like, shape (n_steps,)
        Time [s].
    pose : array-like, shape (n_steps, 7)
        ``(x, y, z, qx, qy, qz, qw)`` [m, -].
    layout : {"headed", "thesis"}
        ``"headed"``: header line and ``,``; ``"thesis"``: no header and ``;`` as the
        lab's files.

    Returns
    -------
    Path
        The file written.
    """
    t_arr = np.asarray(t, dtype=np.float64)
    pose_arr = np.asarray(pose, dtype=np.float64)
    if (
        pose_arr.ndim != 2
        or pose_arr.shape[1] != 7
        or pose_arr.shape[0] != t_arr.shape[0]
    ):
        msg = f"Expected t (n,) and pose (n, 7), got {t_arr.shape} and {pose_arr.shape}"
        raise DataFileError(msg)
    return _write(Path(path), np.column_stack([t_arr, pose_arr]), EE_COLUMNS, layout)


def _write(
    path: Path, table: NDArray[np.float64], names: tuple[str, ...], layout: str
) -> Path:
    if layout not in ("headed", "thesis"):
        msg = f"layout must be 'headed' or 'thesis', got {layout!r}"
        raise DataFileError(msg)
    if not np.isfinite(table).all():
        r, c = np.argwhere(~np.isfinite(table))[0]
        msg = f"refusing to write {path}: row {r + 1}, column {names[c] if c < len(names) else c} is not finite"
        raise DataFileError(msg)
    path.parent.mkdir(parents=True, exist_ok=True)
    if layout == "headed":
        np.savetxt(
            path, table, delimiter=",", header=",".join(names), comments="", fmt="%.15g"
        )
    else:
        np.savetxt(path, table, delimiter=";", fmt="%.15g")
    return path


def read_joint_csv(
    path: str | Path,
    *,
    dt: float = DEFAULT_DT,
    q_offset: npt.ArrayLike | None = None,
    unwrap: bool = False,
    robot: RobotModel | None = None,
) -> JointTrajectory:
    """Read a joint trajectory CSV.

    Accepts 6 columns ``q1..q6`` (no time: samples are ``dt`` apart from t = 0),
    7 columns ``t, q1..q6``, with or without a header, ``,`` or ``;`` separated.

    Parameters
    ----------
    path : str or Path
        The file; angles in [rad].
    dt : float, optional
        Sample period [s] for files without a time column (default 0.002 s).
    q_offset : array-like, shape (6,), optional
        Subtracted from every row, e.g. ``[0, 0, pi/2, 0, 0, 0]`` for the lab's 2024
        joint files, whose q3 is offset by +pi/2 (``RobotModel.joint_file_offset``).
    unwrap : bool, optional
        Remove 2 pi jumps between rows of the multi-turn joints (``robot.multi_turn``;
        joint 6 when no robot is given): the lab's 2024 files store q6 wrapped.
    robot : RobotModel, optional
        Which joints are multi-turn, for ``unwrap``.

    Raises
    ------
    DataFileError
        As :func:`read_ee_csv` (|angle| > 100 rad: not radians), naming the file and row.
    """
    p = Path(path)
    values, header, lines, head_line = _read_table(p, (6, 7))
    if header is not None:
        names = JOINT_COLUMNS if values.shape[1] == 7 else JOINT_COLUMNS[1:]
        values = values[:, _columns_by_header(p, header, names, head_line)]
    if values.shape[1] == 7:
        t = values[:, 0].copy()
        q = values[:, 1:].copy()
    else:
        if not (math.isfinite(dt) and dt > 0):
            msg = f"dt must be a positive number of seconds, got {dt!r}"
            raise DataFileError(msg)
        t = np.arange(values.shape[0], dtype=np.float64) * float(dt)
        q = values.copy()
    _check_time(p, t, lines)
    _check_bound(p, q, lines, MAX_ANGLE, "joint angle", "rad", "q1,q2,q3,q4,q5,q6")
    if q_offset is not None:
        off = np.asarray(q_offset, dtype=np.float64)
        if off.shape != (6,) or not np.isfinite(off).all():
            msg = f"q_offset must be 6 finite angles [rad], got {q_offset!r}"
            raise DataFileError(msg)
        q = np.asarray(q - off, dtype=np.float64)
    if unwrap:
        mask = (
            np.asarray(robot.multi_turn, dtype=bool)
            if robot is not None
            else np.array([False] * 5 + [True])
        )
        q[:, mask] = np.unwrap(q[:, mask], axis=0)
    return JointTrajectory(t=t, q=q)


def write_joint_csv(
    path: str | Path, t: npt.ArrayLike, q: npt.ArrayLike, *, layout: str = "headed"
) -> Path:
    """Write ``t, q1..q6`` [s, rad]; ``layout`` as in :func:`write_ee_csv`."""
    t_arr = np.asarray(t, dtype=np.float64)
    q_arr = np.asarray(q, dtype=np.float64)
    if q_arr.ndim != 2 or q_arr.shape[1] != 6 or q_arr.shape[0] != t_arr.shape[0]:
        msg = f"Expected t (n,) and q (n, 6), got {t_arr.shape} and {q_arr.shape}"
        raise DataFileError(msg)
    return _write(Path(path), np.column_stack([t_arr, q_arr]), JOINT_COLUMNS, layout)


def absolute_tcp_poses(
    relative: npt.ArrayLike, tcp2base_start: npt.ArrayLike
) -> NDArray[np.float64]:
    """Compose relative EE poses with the start TCP pose (the lab's convention).

    Parameters
    ----------
    relative : array-like, shape (n_steps, 4, 4)
        Poses relative to the start: translation in base-aligned axes, rotation in the
        start TCP frame.
    tcp2base_start : array-like, shape (4, 4)
        Start pose of the TCP in the base frame.

    Returns
    -------
    ndarray, shape (n_steps, 4, 4)
        TCP poses in the base frame: ``p = p0 + p_rel`` and ``R = R0 @ R_rel``.
    """
    from sloshlab.frames import compose_relative_poses

    return compose_relative_poses(relative, tcp2base_start)
