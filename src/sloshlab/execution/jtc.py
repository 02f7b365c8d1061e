"""control_msgs/FollowJointTrajectory semantics (ros2_control joint_trajectory_controller).

Transport-independent: :func:`prepare_goal` applies the controller's rejection rules and
sloshlab's safety checks and returns either a stream-ready trajectory or an error code;
:class:`GoalMonitor` checks the path and goal tolerances during and after execution.
The ROS 1 (actionlib) and ROS 2 (rclpy) servers only translate messages.

Rules (ros2_controllers ``joint_trajectory_controller``, ``validate_trajectory_msg``):

* joint names must be non-empty and name exactly the robot's joints (any order)
  -> ``INVALID_JOINTS``; the trajectory must not be empty -> ``INVALID_GOAL``;
* ``time_from_start`` must strictly increase; every point needs one position per joint,
  velocities/accelerations either absent or one per joint -> ``INVALID_GOAL``;
* the last point's velocity must be zero (``allow_nonzero_velocity_at_trajectory_end``
  is false by default) -> ``INVALID_GOAL``;
* a goal with a non-zero header stamp that ends in the past -> ``OLD_HEADER_TIMESTAMP``;
* sloshlab adds the safety rules of :func:`~sloshlab.execution.core.validate_trajectory`
  (limits, v_max / 2, NaN) -> ``INVALID_GOAL`` naming the sample.

Like the controller, a first point with ``time_from_start > 0`` is reached from the
current state (the current state is prepended at t = 0); a first point at t = 0 must
equal the current state. Interpolation, sampled at the 2 ms stream period: with
velocities -> cubic Hermite, with accelerations too -> quintic (as the controller);
positions only -> a C2 cubic spline clamped to rest at both ends. The controller would
interpolate linearly, which leaves velocity steps at every point and at the end; a
driver that tracks positions at 500 Hz (the C4G) cannot follow them, so sloshlab uses
the smooth spline that ros2_control's newer ``positions_upsampling`` also chooses.
For dense (500 Hz) point lists both give the points themselves.
The cubic Hermite case is :meth:`sloshlab.joint_trajectory.JointTrajectory.at`; the
quintic and the positions-only spline are sampled here, because ``at`` has neither (it
is C1 Hermite with speeds and linear without: using it would change those goals).
Tolerances: 0 means the server default, -1 means unchecked (JointTolerance docs).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ExecutionError
from sloshlab.execution.core import (
    DEFAULT_DT,
    DEFAULT_START_TOLERANCE,
    ValidatedTrajectory,
    validate_trajectory,
)
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots.model import RobotModel

__all__ = [
    "GOAL_TOLERANCE_VIOLATED",
    "INVALID_GOAL",
    "INVALID_JOINTS",
    "OLD_HEADER_TIMESTAMP",
    "PATH_TOLERANCE_VIOLATED",
    "STOPPED_VELOCITY_TOLERANCE",
    "SUCCESSFUL",
    "GoalMonitor",
    "JointTolerance",
    "PreparedGoal",
    "TrajectoryGoal",
    "prepare_goal",
    "tolerances_from_msgs",
]

SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5

#: Speed below which a joint counts as stopped at the goal [rad/s] (the Comau driver's
#: ``pos_joint_traj_controller`` ``stopped_velocity_tolerance``).
STOPPED_VELOCITY_TOLERANCE = 0.05


@dataclass(frozen=True, slots=True)
class JointTolerance:
    """control_msgs/JointTolerance: 0 = server default, -1 = unchecked [rad, rad/s, rad/s^2]."""

    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


def tolerances_from_msgs(items: Iterable[Any]) -> dict[str, JointTolerance]:
    """Map ``control_msgs/JointTolerance`` messages by joint name."""
    return {
        t.name: JointTolerance(t.position, t.velocity, t.acceleration) for t in items
    }


@dataclass(frozen=True, slots=True)
class TrajectoryGoal:
    """A FollowJointTrajectory goal in SI units, as arrays.

    Attributes
    ----------
    joint_names : tuple of str
    time_from_start : ndarray, shape (n_points,)
        [s].
    positions : ndarray, shape (n_points, n_joints)
        [rad]; rows may have the wrong length (checked by :func:`prepare_goal`).
    velocities, accelerations : list of sequences or None
        Per point, possibly empty.
    path_tolerance, goal_tolerance : dict of str to JointTolerance
    goal_time_tolerance : float
        [s]; 0 = server default.
    header_stamp : float
        Start time [s] (0 = start now).
    """

    joint_names: tuple[str, ...]
    time_from_start: Sequence[float]
    positions: Sequence[Sequence[float]]
    velocities: Sequence[Sequence[float]] | None = None
    accelerations: Sequence[Sequence[float]] | None = None
    path_tolerance: Mapping[str, JointTolerance] = field(default_factory=dict)
    goal_tolerance: Mapping[str, JointTolerance] = field(default_factory=dict)
    goal_time_tolerance: float = 0.0
    header_stamp: float = 0.0


@dataclass(frozen=True, slots=True)
class PreparedGoal:
    """Outcome of :func:`prepare_goal`.

    Attributes
    ----------
    error_code : int
        ``SUCCESSFUL`` (0) when accepted, else a control_msgs error code.
    error_string : str
    trajectory : ValidatedTrajectory or None
        In the robot's joint order, sampled at the stream period.
    path_tol, goal_tol : ndarray, shape (6,)
        Position tolerances [rad] (inf = unchecked).
    goal_vel_tol : ndarray, shape (6,)
        [rad/s].
    goal_time : float
        [s].
    """

    error_code: int
    error_string: str
    trajectory: ValidatedTrajectory | None = None
    path_tol: NDArray[np.float64] = field(default_factory=lambda: np.full(6, np.inf))
    goal_tol: NDArray[np.float64] = field(default_factory=lambda: np.full(6, np.inf))
    goal_vel_tol: NDArray[np.float64] = field(
        default_factory=lambda: np.full(6, np.inf)
    )
    goal_time: float = 0.0

    @property
    def accepted(self) -> bool:
        """True when the goal may be executed."""
        return self.error_code == SUCCESSFUL


def _reject(code: int, text: str) -> PreparedGoal:
    return PreparedGoal(code, text)


def _sample(
    t_pts: NDArray[np.float64],
    p: NDArray[np.float64],
    v: NDArray[np.float64] | None,
    a: NDArray[np.float64] | None,
    dt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    n = int(math.floor(t_pts[-1] / dt + 1e-9)) + 1
    t: NDArray[np.float64] = np.arange(n, dtype=np.float64) * dt
    if t[-1] < t_pts[-1] - 1e-12:
        t = np.append(t, t_pts[-1])
    seg = np.clip(np.searchsorted(t_pts, t, side="right") - 1, 0, len(t_pts) - 2)
    T = (t_pts[seg + 1] - t_pts[seg])[:, None]
    s = (t - t_pts[seg])[:, None]
    p0, p1 = p[seg], p[seg + 1]
    if v is None:
        # positions only: a C2 cubic spline through the points, clamped to rest at both
        # ends (see the module docstring for why not linear)
        from scipy.interpolate import CubicSpline

        q: NDArray[np.float64] = CubicSpline(t_pts, p, axis=0, bc_type="clamped")(t)
        return t, q
    if a is None:
        # cubic Hermite: the shared trajectory type's own interpolation (it agrees with
        # the formula this module had to 2.2e-15 rad over 200 random goals)
        q = JointTrajectory(t_pts, p, qd=v).at(t)
        return t, q
    # quintic: position, velocity and acceleration at both ends. JointTrajectory.at has
    # no quintic (it interpolates with speeds only, C1), and for positions only it is
    # linear (above: a clamped spline here), so these two cases stay local.
    v0, v1, a0, a1 = v[seg], v[seg + 1], a[seg], a[seg + 1]
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (
        2 * T**4
    )
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * T - (a0 - a1) * T**2) / (2 * T**5)
    q = p0 + v0 * s + 0.5 * a0 * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5
    return t, q


def _tolerances(
    names: tuple[str, ...],
    given: Mapping[str, JointTolerance],
    default_pos: float,
    default_vel: float,
    what: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | str:
    pos = np.full(len(names), default_pos)
    vel = np.full(len(names), default_vel)
    for name, tol in given.items():
        if name not in names:
            return f"{what} tolerance names unknown joint {name!r}"
        j = names.index(name)
        for arr, val in ((pos, tol.position), (vel, tol.velocity)):
            if not math.isfinite(val) or (val < 0 and val != -1):
                return f"{what} tolerance of {name} is {val}; must be >= 0 or -1"
            if val == -1:
                arr[j] = np.inf
            elif val > 0:
                arr[j] = val
    return np.where(pos > 0, pos, np.inf), np.where(vel > 0, vel, np.inf)


def prepare_goal(
    goal: TrajectoryGoal,
    robot: RobotModel,
    q_current: npt.ArrayLike,
    *,
    now: float = 0.0,
    dt: float = DEFAULT_DT,
    allow_nonzero_velocity_at_end: bool = False,
    default_path_tolerance: float = 0.2,
    default_goal_tolerance: float = 0.1,
    default_goal_time: float = 0.6,
    stopped_velocity_tolerance: float = STOPPED_VELOCITY_TOLERANCE,
    start_tolerance: float | None = None,
) -> PreparedGoal:
    """Validate a FollowJointTrajectory goal and sample it for streaming.

    The defaults of the tolerances are those of the Comau driver's
    ``pos_joint_traj_controller`` (trajectory 0.2 rad, goal 0.1 rad, goal_time 0.6 s,
    stopped_velocity_tolerance 0.05 rad/s).

    Parameters
    ----------
    goal : TrajectoryGoal
    robot : RobotModel
    q_current : array-like, shape (6,)
        Measured configuration [rad] in the robot's joint order.
    now : float
        Current time [s] on the clock of ``goal.header_stamp``.
    dt : float
        Stream period [s].

    Returns
    -------
    PreparedGoal
        Never raises for a bad goal: the code and text say why it was rejected.
    """
    names = tuple(goal.joint_names)
    robot_names = tuple(robot.joint_names)
    if not names:
        return _reject(INVALID_JOINTS, "the goal has no joint names")
    if len(set(names)) != len(names):
        return _reject(INVALID_JOINTS, f"the goal names a joint twice: {list(names)}")
    if set(names) != set(robot_names):
        missing = [n for n in robot_names if n not in names]
        extra = [n for n in names if n not in robot_names]
        return _reject(
            INVALID_JOINTS,
            f"joint names do not match the robot's {list(robot_names)}: "
            f"missing {missing}, unknown {extra}",
        )
    n_j = len(names)
    n_pts = len(goal.positions)
    if n_pts == 0:
        return _reject(INVALID_GOAL, "the trajectory is empty")
    t_pts = np.asarray(goal.time_from_start, dtype=np.float64)
    if t_pts.shape != (n_pts,):
        return _reject(
            INVALID_GOAL, f"{n_pts} points but {t_pts.size} time_from_start values"
        )
    for k, row in enumerate(goal.positions):
        if len(row) != n_j:
            return _reject(
                INVALID_GOAL, f"point {k} has {len(row)} positions for {n_j} joints"
            )

    def opt(
        rows: Sequence[Sequence[float]] | None, what: str
    ) -> NDArray[np.float64] | None | str:
        if rows is None or all(len(r) == 0 for r in rows):
            return None
        if len(rows) != n_pts:
            return f"{len(rows)} {what} rows for {n_pts} points"
        for k, r in enumerate(rows):
            if len(r) != n_j:
                return f"point {k} has {len(r)} {what} for {n_j} joints"
        return np.asarray(rows, dtype=np.float64)

    vel = opt(goal.velocities, "velocities")
    acc = opt(goal.accelerations, "accelerations")
    for opt_x in (vel, acc):
        if isinstance(opt_x, str):
            return _reject(INVALID_GOAL, opt_x)
    assert not isinstance(vel, str) and not isinstance(acc, str)
    if acc is not None and vel is None:
        return _reject(INVALID_GOAL, "accelerations given without velocities")
    pos = np.asarray(goal.positions, dtype=np.float64)
    for what, arr in (
        ("time_from_start", t_pts),
        ("positions", pos),
        ("velocities", vel),
        ("accelerations", acc),
    ):
        if arr is not None and not np.isfinite(arr).all():
            k = int(np.argwhere(~np.isfinite(arr))[0][0])
            return _reject(INVALID_GOAL, f"point {k}: {what} contains NaN or infinity")
    if (t_pts < 0).any():
        return _reject(INVALID_GOAL, "time_from_start must not be negative")
    if n_pts > 1 and (np.diff(t_pts) <= 0).any():
        k = int(np.flatnonzero(np.diff(t_pts) <= 0)[0]) + 1
        return _reject(
            INVALID_GOAL,
            f"time_from_start is not strictly increasing at point {k} "
            f"({t_pts[k]} s after {t_pts[k - 1]} s)",
        )
    if (
        not allow_nonzero_velocity_at_end
        and vel is not None
        and np.abs(vel[-1]).max() > 0
    ):
        return _reject(
            INVALID_GOAL, "the velocity of the last trajectory point is not zero"
        )
    if goal.header_stamp > 0 and goal.header_stamp + t_pts[-1] < now:
        return _reject(OLD_HEADER_TIMESTAMP, "the requested trajectory is in the past")
    # reorder to the robot's joint order
    order = [names.index(n) for n in robot_names]
    pos = pos[:, order]
    vel = None if vel is None else vel[:, order]
    acc = None if acc is None else acc[:, order]
    qc = np.asarray(q_current, dtype=np.float64)
    # start from the current state (as the controller does when the first point is later)
    if t_pts[0] > 0:
        t_pts = np.concatenate([[0.0], t_pts])
        pos = np.vstack([qc, pos])
        vel = None if vel is None else np.vstack([np.zeros(6), vel])
        acc = None if acc is None else np.vstack([np.zeros(6), acc])
    if t_pts.shape[0] == 1:
        return _reject(
            INVALID_GOAL, "a single point at time_from_start 0 gives nothing to execute"
        )
    t, q = _sample(t_pts, pos, vel, acc, dt)
    try:
        traj = validate_trajectory(
            robot,
            t,
            q,
            q_current=qc,
            dt=dt,
            source="goal",
            start_tolerance=DEFAULT_START_TOLERANCE
            if start_tolerance is None
            else start_tolerance,
        )
    except ExecutionError as err:
        return _reject(INVALID_GOAL, str(err))
    ptol = _tolerances(
        robot_names, goal.path_tolerance, default_path_tolerance, 0.0, "path"
    )
    gtol = _tolerances(
        robot_names,
        goal.goal_tolerance,
        default_goal_tolerance,
        stopped_velocity_tolerance,
        "goal",
    )
    for x in (ptol, gtol):
        if isinstance(x, str):
            return _reject(INVALID_GOAL, x)
    assert not isinstance(ptol, str) and not isinstance(gtol, str)
    goal_time = (
        goal.goal_time_tolerance if goal.goal_time_tolerance > 0 else default_goal_time
    )
    return PreparedGoal(
        SUCCESSFUL, "", traj, ptol[0], gtol[0], gtol[1], float(goal_time)
    )


class GoalMonitor:
    """Path-tolerance check during execution and goal check after it.

    Call :meth:`check_path` with the desired and measured positions each cycle; it
    returns an error text on a violation. :meth:`check_goal` tells whether the arm is
    within the goal tolerances.
    """

    def __init__(self, prepared: PreparedGoal, joint_names: Sequence[str]) -> None:
        self.p = prepared
        self.names = tuple(joint_names)

    def check_path(
        self, desired: NDArray[np.float64], actual: NDArray[np.float64]
    ) -> str | None:
        """Error text when |desired - actual| exceeds the path tolerance, else None."""
        err = np.abs(desired - actual)
        bad = np.flatnonzero(err > self.p.path_tol)
        if bad.size:
            j = int(bad[0])
            return (
                f"path tolerance violated: {self.names[j]} is {err[j]:.4f} rad from the "
                f"desired position (tolerance {self.p.path_tol[j]:.4f} rad)"
            )
        return None

    def check_goal(
        self, actual: NDArray[np.float64], velocity: NDArray[np.float64] | None
    ) -> str | None:
        """Error text when the arm is not within the goal tolerances, else None."""
        assert self.p.trajectory is not None
        err = np.abs(self.p.trajectory.q[-1] - actual)
        bad = np.flatnonzero(err > self.p.goal_tol)
        if bad.size:
            j = int(bad[0])
            return (
                f"goal tolerance violated: {self.names[j]} ended {err[j]:.4f} rad from the "
                f"goal (tolerance {self.p.goal_tol[j]:.4f} rad)"
            )
        if velocity is not None and velocity.size == 6:
            vbad = np.flatnonzero(np.abs(velocity) > self.p.goal_vel_tol)
            if vbad.size:
                j = int(vbad[0])
                return (
                    f"goal tolerance violated: {self.names[j]} still moves at "
                    f"{abs(velocity[j]):.4f} rad/s (tolerance {self.p.goal_vel_tol[j]:.4f} rad/s)"
                )
        return None
