"""The thesis' end-effector trajectory action, transport-independent (§3.2.3).

A goal is a tool trajectory ``p(k), k = 0..N`` relative to the tool's start pose. The
server, for an accepted goal:

1. takes the current joint state ``q0`` from the robot (driver or simulation);
2. computes the start pose ``p_B(0) = FK(q0)`` (with the tool, when given);
3. composes every sample with it, ``p_B(k) = p_B(0) (+) p(k)`` (the lab's convention of
   :func:`~sloshlab.trajectory.io.absolute_tcp_poses`: translation in base-aligned
   axes, rotation post-multiplied in the start tool frame);
4. solves the IK along the path from ``q0`` (:func:`~sloshlab.robots.solve_path`);
5. streams the joints at 500 Hz.

A goal whose first sample is not the null pose is refused: the first commanded pose
would differ from the actual one and the arm would have to jump (the thesis' reason).
:func:`plan_ee_goal` does steps 2-4 plus the safety validation and returns an error code
and text instead of raising, as an action server must.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ExecutionError, IKError
from sloshlab.execution.core import DEFAULT_DT, ValidatedTrajectory, validate_trajectory
from sloshlab.robots.model import RobotModel

__all__ = [
    "ABORTED",
    "CANCELED",
    "IK_FAILED",
    "INVALID_GOAL",
    "NOT_FEASIBLE",
    "NOT_NULL_START",
    "NULL_POSE_TOLERANCE",
    "SUCCESSFUL",
    "EEPlan",
    "plan_ee_goal",
    "plan_ee_message",
    "poses_from_msgs",
]

# Result codes of sloshlab_interfaces/ExecuteEETrajectory.
SUCCESSFUL = 0
INVALID_GOAL = -1
NOT_NULL_START = -2
IK_FAILED = -3
NOT_FEASIBLE = -4
ABORTED = -5
CANCELED = -6

#: Largest translation [m] and rotation angle [rad] of a "null" first pose.
NULL_POSE_TOLERANCE = (1e-6, 1e-6)


#: Joint tolerances of the EE action, whose goal message carries none [rad]. The goal
#: tolerance is that of ``sloshlab stream``'s follow check: with the FollowJointTrajectory
#: default (0.1 rad) a 4 cm EE goal "succeeded" while a faulted driver never moved the arm.
EE_PATH_TOLERANCE = 0.1
EE_GOAL_TOLERANCE = 0.01


@dataclass(frozen=True, slots=True)
class EEPlan:
    """Outcome of :func:`plan_ee_goal`.

    Attributes
    ----------
    error_code : int
        ``SUCCESSFUL`` when the goal can be executed.
    error_string : str
    trajectory : ValidatedTrajectory or None
        The joint trajectory to stream [rad].
    tcp2base : ndarray, shape (n_steps, 4, 4) or None
        The absolute tool poses the IK solved [m].
    path_tol, goal_tol : float
        Joint tolerances during and at the end of the execution [rad]
        (:data:`EE_PATH_TOLERANCE`, :data:`EE_GOAL_TOLERANCE`).
    """

    error_code: int
    error_string: str
    trajectory: ValidatedTrajectory | None = None
    tcp2base: NDArray[np.float64] | None = None
    path_tol: float = EE_PATH_TOLERANCE
    goal_tol: float = EE_GOAL_TOLERANCE

    @property
    def accepted(self) -> bool:
        """True when the goal may be executed."""
        return self.error_code == SUCCESSFUL


def poses_from_msgs(poses: Iterable[Any]) -> NDArray[np.float64]:
    """Stack ``geometry_msgs/Pose`` messages as pose rows.

    Parameters
    ----------
    poses : iterable of Pose
        Anything with ``position.{x,y,z}`` [m] and ``orientation.{x,y,z,w}``.

    Returns
    -------
    ndarray, shape (n_poses, 7)
        ``(x, y, z, qx, qy, qz, qw)`` per pose [m].
    """
    rows = [
        [
            p.position.x,
            p.position.y,
            p.position.z,
            p.orientation.x,
            p.orientation.y,
            p.orientation.z,
            p.orientation.w,
        ]
        for p in poses
    ]
    return np.array(rows, dtype=np.float64).reshape(-1, 7)


def plan_ee_message(
    robot: RobotModel,
    goal: Any,
    t: npt.ArrayLike,
    q_current: npt.ArrayLike,
    *,
    tool: npt.ArrayLike | None = None,
) -> EEPlan:
    """Plan an ExecuteEETrajectory goal message (:func:`plan_ee_goal` on its poses).

    Parameters
    ----------
    robot : RobotModel
    goal : ExecuteEETrajectory goal
        ``goal.robot`` (empty = any) and ``goal.poses``, relative poses.
    t : array-like, shape (n_poses,)
        ``goal.time_from_start`` in seconds [s] (the transports' durations differ).
    q_current : array-like, shape (6,)
        The robot's measured configuration [rad].
    tool : array-like, shape (4, 4), optional
        ``flange2tcp`` of the tool [m].

    Returns
    -------
    EEPlan
        ``INVALID_GOAL`` when the goal names another robot.
    """
    if goal.robot and goal.robot != robot.name:
        text = (
            f"the goal is for robot {goal.robot!r}; this server drives {robot.name!r}"
        )
        return EEPlan(INVALID_GOAL, text)
    return plan_ee_goal(
        robot,
        np.asarray(t, dtype=np.float64),
        poses_from_msgs(goal.poses),
        q_current,
        tool=tool,
    )


def plan_ee_goal(
    robot: RobotModel,
    t: npt.ArrayLike,
    poses: npt.ArrayLike,
    q_current: npt.ArrayLike,
    *,
    tool: npt.ArrayLike | None = None,
    dt: float = DEFAULT_DT,
    safety_factor: float = 2.0,
) -> EEPlan:
    """Turn a relative EE trajectory goal into a validated joint trajectory.

    Parameters
    ----------
    robot : RobotModel
    t : array-like, shape (n_steps,)
        Time from start [s], strictly increasing.
    poses : array-like, shape (n_steps, 7)
        Relative poses ``(x, y, z, qx, qy, qz, qw)`` [m]; the first must be the null pose
        ``(0, 0, 0, 0, 0, 0, 1)``.
    q_current : array-like, shape (6,)
        The robot's measured configuration [rad].
    tool : array-like, shape (4, 4), optional
        ``flange2tcp`` of the tool (e.g. ``Tool.from_offset((0, 0, 0.08)).flange2tcp``).
    dt : float
        Stream period [s].
    safety_factor : float
        Joint speeds must stay below ``v_max / safety_factor``.

    Returns
    -------
    EEPlan
    """
    from sloshlab.frames import invert_transforms, matrix_from_quat, transform_from
    from sloshlab.trajectory.io import absolute_tcp_poses

    try:
        t_arr = np.asarray(t, dtype=np.float64)
        p_arr = np.asarray(poses, dtype=np.float64)
        q0 = np.asarray(q_current, dtype=np.float64)
    except (TypeError, ValueError) as err:
        return EEPlan(INVALID_GOAL, f"goal is not numeric: {err}")
    if p_arr.ndim != 2 or p_arr.shape[1] != 7 or p_arr.shape[0] < 2:
        return EEPlan(
            INVALID_GOAL,
            f"expected at least 2 poses of 7 values (x, y, z, qx, qy, qz, qw), "
            f"got shape {p_arr.shape}",
        )
    if t_arr.shape != (p_arr.shape[0],):
        return EEPlan(
            INVALID_GOAL, f"{p_arr.shape[0]} poses but {t_arr.size} time stamps"
        )
    for what, arr in (("time", t_arr), ("pose", p_arr)):
        if not np.isfinite(arr).all():
            k = int(np.argwhere(~np.isfinite(arr))[0][0])
            return EEPlan(INVALID_GOAL, f"sample {k}: {what} contains NaN or infinity")
    if (np.diff(t_arr) <= 0).any():
        k = int(np.flatnonzero(np.diff(t_arr) <= 0)[0]) + 1
        return EEPlan(
            INVALID_GOAL,
            f"time must strictly increase; sample {k} has {t_arr[k]} s "
            f"after {t_arr[k - 1]} s",
        )
    norms = np.linalg.norm(p_arr[:, 3:], axis=1)
    if (np.abs(norms - 1.0) > 1e-6).any():
        k = int(np.flatnonzero(np.abs(norms - 1.0) > 1e-6)[0])
        return EEPlan(
            INVALID_GOAL,
            f"sample {k}: quaternion norm {norms[k]:.6f}; expected a unit quaternion",
        )
    if q0.shape != (6,) or not np.isfinite(q0).all():
        return EEPlan(
            INVALID_GOAL, f"current joint state must be 6 finite angles, got {q0!r}"
        )
    quat = p_arr[:, 3:] / norms[:, None]
    trans0 = float(np.linalg.norm(p_arr[0, :3]))
    angle0 = float(2.0 * np.arccos(min(1.0, abs(quat[0, 3]))))
    if trans0 > NULL_POSE_TOLERANCE[0] or angle0 > NULL_POSE_TOLERANCE[1]:
        return EEPlan(
            NOT_NULL_START,
            (
                f"the first pose of the goal is not the null pose (translation {trans0 * 1e3:.3f} mm, "
                f"rotation {np.degrees(angle0):.4f} deg); an EE goal must start at the robot's current pose"
            ),
        )
    rel = transform_from(matrix_from_quat(quat), p_arr[:, :3])
    tcp0 = robot.fk(q0, tool=tool)
    tcp2base = absolute_tcp_poses(rel, tcp0)
    flange2base = (
        tcp2base
        if tool is None
        else tcp2base @ invert_transforms(np.asarray(tool, dtype=np.float64))
    )
    from sloshlab.robots.path import solve_path

    t0 = t_arr - t_arr[0]
    try:
        path = solve_path(robot, flange2base, q0, t=t0)
    except IKError as err:
        return EEPlan(IK_FAILED, f"inverse kinematics failed: {err}")
    try:
        traj = validate_trajectory(
            robot,
            t0,
            path.q,
            q_current=q0,
            dt=dt,
            safety_factor=safety_factor,
            source="EE goal",
        )
    except ExecutionError as err:
        return EEPlan(NOT_FEASIBLE, str(err))
    return EEPlan(SUCCESSFUL, "", traj, tcp2base)
