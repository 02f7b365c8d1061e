"""Branch choice for single poses and continuous joint paths.

* :func:`select_branch` picks, for each pose, the IK branch inside the joint limits that
  is nearest to a reference configuration, after moving multi-turn joints (those whose
  range exceeds 2 pi, e.g. J6 +-2700 deg) to the turn nearest the reference.
* :func:`solve_path` follows a pose sequence from a start configuration, choosing at each
  sample the in-limit branch nearest to the previous sample; it keeps multi-turn joints
  unwrapped, carries q4 across the exact wrist singularity (J5 = 0) so the wrist does not
  jump, and raises :class:`~sloshlab.errors.IKError` naming the sample index, its time
  and the reason when a sample is unreachable, outside the limits, or would need a jump.

Distance between configurations is the time the slowest joint needs at full speed,
``max_j |dq_j| / v_max_j`` [s]: the physically meaningful metric for "nearest".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._validation import check_finite, check_joints, check_transforms
from sloshlab.errors import IKError, ShapeError
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots.kinematics import _ik_batched
from sloshlab.robots.model import RobotModel

__all__ = [
    "JointPath",
    "select_branch",
    "solve_path",
    "solve_relative_tcp_path",
    "unwrap_toward",
]

#: Margin on joint limits [rad] (absorbs rounding of configurations placed on a limit).
LIMIT_TOL = 1e-9


def unwrap_toward(
    robot: RobotModel, q: NDArray[np.float64], q_ref: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Shift every joint of ``q`` by whole turns to the value nearest ``q_ref``.

    All revolute joints are shifted; joints whose range is below 2 pi then simply fall
    outside their limits when the nearest turn is not reachable.
    """
    return np.asarray(
        q + 2.0 * np.pi * np.round((q_ref - q) / (2.0 * np.pi)), dtype=np.float64
    )


def _distance(
    robot: RobotModel, q: NDArray[np.float64], q_ref: NDArray[np.float64]
) -> NDArray[np.float64]:
    return np.asarray(
        np.max(np.abs(q - q_ref) / robot.velocity_limits, axis=-1), dtype=np.float64
    )


def _fix_singular_wrist(
    robot: RobotModel, cand: NDArray[np.float64], q_ref: NDArray[np.float64]
) -> NDArray[np.float64]:
    """At sin(q5) = 0 keep q4 from the reference and move q6 so the flange is unchanged."""
    s4, s6 = robot.opw_sign[3], robot.opw_sign[5]
    singular = np.abs(np.sin(cand[..., 4])) < 1e-9
    if not singular.any():
        return cand
    out = cand.copy()
    # theta4 + theta6 (wrist up) or theta4 - theta6 (theta5 = pi) is what the pose fixes.
    c5 = np.cos(cand[..., 4] * robot.opw_sign[4])
    k = np.where(c5 > 0, 1.0, -1.0)
    inv = s4 * cand[..., 3] + k * s6 * cand[..., 5]
    q4_new = np.broadcast_to(q_ref[..., 3], cand.shape[:-1])
    q6_new = (inv - s4 * q4_new) * k * s6
    out[..., 3] = np.where(singular, q4_new, cand[..., 3])
    out[..., 5] = np.where(singular, q6_new, cand[..., 5])
    return out


def select_branch(
    robot: RobotModel,
    q_branches: npt.ArrayLike,
    valid: npt.ArrayLike,
    q_ref: npt.ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Choose the in-limit branch nearest to a reference configuration.

    Parameters
    ----------
    robot : RobotModel
    q_branches : array-like, shape (..., 8, 6)
        IK branches as returned by :func:`sloshlab.robots.kinematics.ik` [rad].
    valid : array-like of bool, shape (..., 8)
    q_ref : array-like, shape (..., 6)
        Reference configuration(s) [rad].

    Returns
    -------
    q : ndarray, shape (..., 6)
        The chosen configuration (multi-turn joints on the turn nearest ``q_ref``); NaN
        where no branch lies inside the limits.
    success : ndarray of bool, shape (...)
    """
    qb = np.asarray(q_branches, dtype=np.float64)
    vb = np.asarray(valid, dtype=bool)
    ref = np.asarray(q_ref, dtype=np.float64)[..., None, :]
    cand = _fix_singular_wrist(
        robot, unwrap_toward(robot, np.where(vb[..., None], qb, 0.0), ref), ref
    )
    ok = vb & robot.within_limits(cand, tol=LIMIT_TOL)
    dist = np.where(ok, _distance(robot, cand, ref), np.inf)
    best = np.argmin(dist, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    success = np.take_along_axis(ok, best[..., None], axis=-1)[..., 0]
    q = np.where(success[..., None], q, np.nan)
    return q, success


@dataclass(frozen=True, slots=True)
class JointPath:
    """A joint-space solution of a pose path: the trajectory and the IK branch per sample.

    Composition, not a subclass of :class:`~sloshlab.joint_trajectory.JointTrajectory`:
    the branch indices describe these samples, and a subclass would keep them on a
    trajectory derived with other samples (``dataclasses.replace``). Code that wants the
    joint trajectory takes :attr:`trajectory`; ``t`` and ``q`` read through to it.

    Attributes
    ----------
    trajectory : JointTrajectory
        ``t`` (n_steps,) [s] and ``q`` (n_steps, 6) [rad], continuous (multi-turn joints
        unwrapped); no ``qd`` (IK gives positions only).
    branch : ndarray of int, shape (n_steps,)
        Index of the closed-form branch used at each sample (0-7).
    """

    trajectory: JointTrajectory
    branch: NDArray[np.int64]

    def __post_init__(self) -> None:
        if self.branch.shape != self.trajectory.t.shape:
            msg = (
                f"joint path: expected one branch index per sample, shape "
                f"{self.trajectory.t.shape}, got {self.branch.shape}"
            )
            raise ShapeError(msg)

    @property
    def t(self) -> NDArray[np.float64]:
        """Time [s], shape (n_steps,)."""
        return self.trajectory.t

    @property
    def q(self) -> NDArray[np.float64]:
        """Joint angles [rad], shape (n_steps, 6)."""
        return self.trajectory.q


def _describe_limits(robot: RobotModel, q: NDArray[np.float64]) -> str:
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    bad = np.flatnonzero((q < lo - LIMIT_TOL) | (q > hi + LIMIT_TOL))
    parts = [
        f"joint {j + 1} = {np.degrees(q[j]):.2f} deg not in [{np.degrees(lo[j]):.0f}, {np.degrees(hi[j]):.0f}] deg"
        for j in bad
    ]
    return "; ".join(parts)


def solve_path(
    robot: RobotModel,
    flange2base: npt.ArrayLike,
    q_start: npt.ArrayLike,
    *,
    t: npt.ArrayLike | None = None,
    jump_speed_factor: float = 2.0,
) -> JointPath:
    """Solve a pose path continuously from a start configuration.

    Parameters
    ----------
    robot : RobotModel
    flange2base : array-like, shape (n_steps, 4, 4)
        Flange poses in the base frame [m].
    q_start : array-like, shape (6,)
        Configuration the path starts from [rad]; the first sample's branch is the one
        nearest to it.
    t : array-like, shape (n_steps,), optional
        Time stamps [s] used to judge jumps and named in errors (default: index * 2 ms).
    jump_speed_factor : float, optional
        A step between samples counts as a jump when some joint would have to move
        faster than ``jump_speed_factor * v_max`` (default 2: twice the joint's full
        speed, which no real motion needs; a branch flip needs hundreds of times more).
        Speeds above the limits but below that are not jumps: they are reported by
        :func:`sloshlab.robots.checks.check_joint_trajectory` (safety factor 2).

    Returns
    -------
    JointPath
        The joint trajectory (``.trajectory``) and the branch of each sample.

    Raises
    ------
    IKError
        An empty path; with ``index``, ``time`` and ``reason`` (``"unreachable"``, ``"limits"`` or
        ``"jump"``) of the first sample that cannot be followed.
    ShapeError
        Time stamps that do not strictly increase (naming the sample).
    """
    T = check_transforms(flange2base, name="flange pose")
    if T.ndim != 3:
        msg = (
            f"Expected a path of flange poses with shape (n_steps, 4, 4), got {T.shape}"
        )
        raise IKError(msg)
    n = T.shape[0]
    if n == 0:
        msg = "Expected a path of at least one flange pose, got none"
        raise IKError(msg)
    q_prev = check_joints(q_start, name="start configuration")
    if q_prev.shape != (6,):
        msg = f"Expected one start configuration of shape (6,), got {q_prev.shape}"
        raise IKError(msg)
    t_arr = (
        np.arange(n, dtype=np.float64) * 0.002
        if t is None
        else check_finite(t, name="time")
    )
    if t_arr.shape != (n,):
        msg = f"Expected {n} time stamps, got shape {t_arr.shape}"
        raise IKError(msg)
    back = np.flatnonzero(~(np.diff(t_arr) > 0))
    if back.size:
        k = int(back[0]) + 1
        msg = (
            f"time must strictly increase; sample {k} has t = {t_arr[k]!r} s after "
            f"{t_arr[k - 1]!r} s"
        )
        raise ShapeError(msg)
    qb_all, vb_all = _ik_batched(robot, T)
    return _follow(robot, qb_all, vb_all, q_prev, t_arr, jump_speed_factor)


def _unreachable(k: int, t_arr: NDArray[np.float64]) -> IKError:
    msg = f"sample {k} (t = {t_arr[k]:.3f} s): pose is out of the arm's reach (no IK branch exists)"
    return IKError(msg, index=k, time=float(t_arr[k]), reason="unreachable")


def _out_of_limits(
    robot: RobotModel,
    k: int,
    t_arr: NDArray[np.float64],
    j: int,
    cand_j: NDArray[np.float64],
) -> IKError:
    msg = (
        f"sample {k} (t = {t_arr[k]:.3f} s): every IK branch leaves the joint limits; "
        f"nearest branch {j}: {_describe_limits(robot, cand_j)}"
    )
    return IKError(msg, index=k, time=float(t_arr[k]), reason="limits")


def _jump(
    k: int,
    t_arr: NDArray[np.float64],
    j: int,
    q_new: NDArray[np.float64],
    q_prev: NDArray[np.float64],
    vmax: NDArray[np.float64],
    jump_speed_factor: float,
    b: int,
) -> IKError:
    dt = t_arr[k] - t_arr[k - 1]
    speed = abs(q_new[j] - q_prev[j]) / dt
    msg = (
        f"sample {k} (t = {t_arr[k]:.3f} s): the path would jump: joint {j + 1} "
        f"must move {abs(q_new[j] - q_prev[j]):.4f} rad in {dt * 1e3:.1f} ms "
        f"({speed:.2f} rad/s > {jump_speed_factor:g} x v_max = {vmax[j]:.2f} rad/s); "
        f"nearest in-limit branch is {b}"
    )
    return IKError(msg, index=k, time=float(t_arr[k]), reason="jump")


def _follow(
    robot: RobotModel,
    qb_all: NDArray[np.float64],
    vb_all: NDArray[np.bool_],
    q_start: NDArray[np.float64],
    t_arr: NDArray[np.float64],
    jump_speed_factor: float,
) -> JointPath:
    """Pick the continuous branch with the compiled kernel (same result as the reference)."""
    from sloshlab.robots import _ik_kernel as kern

    n = qb_all.shape[0]
    q_out = np.empty((n, 6))
    branch = np.empty(n, dtype=np.int64)
    vmax = robot.velocity_limits * jump_speed_factor
    code, k, j = kern.follow_branches(
        np.ascontiguousarray(qb_all),
        np.ascontiguousarray(vb_all),
        np.ascontiguousarray(q_start, dtype=np.float64),
        np.ascontiguousarray(t_arr, dtype=np.float64),
        np.ascontiguousarray(robot.velocity_limits, dtype=np.float64),
        np.ascontiguousarray(robot.joint_limits[:, 0] - LIMIT_TOL),
        np.ascontiguousarray(robot.joint_limits[:, 1] + LIMIT_TOL),
        np.ascontiguousarray(vmax, dtype=np.float64),
        np.ascontiguousarray(robot.opw_sign, dtype=np.float64),
        q_out,
        branch,
    )
    if code == kern.FOLLOW_UNREACHABLE:
        raise _unreachable(k, t_arr)
    if code == kern.FOLLOW_LIMITS:
        raise _out_of_limits(robot, k, t_arr, j, q_out[k])
    if code == kern.FOLLOW_JUMP:
        q_prev = q_start if k == 0 else q_out[k - 1]
        raise _jump(
            k, t_arr, j, q_out[k], q_prev, vmax, jump_speed_factor, int(branch[k])
        )
    return JointPath(JointTrajectory(t=t_arr, q=q_out), branch)


def _solve_path_reference(
    robot: RobotModel,
    T: NDArray[np.float64],
    q_start: NDArray[np.float64],
    t_arr: NDArray[np.float64],
    jump_speed_factor: float = 2.0,
) -> JointPath:
    """Solve with the NumPy loop that :func:`_follow`'s kernel reproduces (for the tests).

    ``T`` (n, 4, 4), ``q_start`` (6,) and ``t_arr`` (n,) as validated by
    :func:`solve_path`.
    """
    n = T.shape[0]
    q_prev = q_start
    qb_all, vb_all = _ik_batched(robot, T)
    qb_all = np.where(vb_all[..., None], qb_all, 0.0)
    q_out = np.empty((n, 6))
    branch = np.empty(n, dtype=np.int64)
    vmax = robot.velocity_limits * jump_speed_factor
    lo = robot.joint_limits[:, 0] - LIMIT_TOL
    hi = robot.joint_limits[:, 1] + LIMIT_TOL
    two_pi = 2.0 * np.pi
    for k in range(n):
        vb = vb_all[k]
        if not vb.any():
            raise _unreachable(k, t_arr)
        cand = qb_all[k] + two_pi * np.round((q_prev - qb_all[k]) / two_pi)
        if (np.abs(np.sin(cand[:, 4])) < 1e-9).any():
            cand = _fix_singular_wrist(robot, cand, q_prev)
        in_lim = vb & np.all((cand >= lo) & (cand <= hi), axis=1)
        dist = np.max(np.abs(cand - q_prev) / robot.velocity_limits, axis=1)
        if not in_lim.any():
            j = int(np.argmin(np.where(vb, dist, np.inf)))
            raise _out_of_limits(robot, k, t_arr, j, cand[j])
        dist = np.where(in_lim, dist, np.inf)
        b = int(np.argmin(dist))
        q_new = cand[b]
        if k > 0:
            dt = t_arr[k] - t_arr[k - 1]
            speed = np.abs(q_new - q_prev) / dt
            over = np.flatnonzero(speed > vmax)
            if over.size:
                j = int(over[np.argmax(speed[over] / vmax[over])])
                raise _jump(k, t_arr, j, q_new, q_prev, vmax, jump_speed_factor, b)
        q_out[k] = q_new
        branch[k] = b
        q_prev = q_new
    return JointPath(JointTrajectory(t=t_arr, q=q_out), branch)


def solve_relative_tcp_path(
    robot: RobotModel,
    relative_tcp: npt.ArrayLike,
    q_start: npt.ArrayLike,
    *,
    tool: npt.ArrayLike | None = None,
    t: npt.ArrayLike | None = None,
    jump_speed_factor: float = 2.0,
) -> JointPath:
    """Solve a TCP path given relative to the start pose (the lab's EE-file convention).

    The start TCP pose is ``fk(q_start, tool=tool)``; sample k is placed at
    ``p = p0 + p_rel[k]`` (base-aligned axes) and ``R = R0 @ R_rel[k]`` (start TCP
    frame), converted to flange poses and solved with :func:`solve_path` from
    ``q_start``.

    Parameters
    ----------
    robot : RobotModel
    relative_tcp : array-like, shape (n_steps, 4, 4)
        TCP poses relative to the start; the first one should be the identity.
    q_start : array-like, shape (6,)
        Start configuration [rad].
    tool : array-like, shape (4, 4), optional
        ``flange2tcp`` (default: no tool, the TCP is the flange).
    t, jump_speed_factor
        As in :func:`solve_path`.

    Returns
    -------
    JointPath
    """
    from sloshlab.frames import compose_relative_poses, invert_transforms
    from sloshlab.robots.kinematics import fk

    rel = check_transforms(relative_tcp, name="relative TCP pose")
    q0 = check_joints(q_start, name="start configuration")
    tool_T = np.eye(4) if tool is None else np.asarray(tool, dtype=np.float64)
    tcp = compose_relative_poses(rel, fk(robot, q0, tool=tool_T))
    return solve_path(
        robot,
        tcp @ invert_transforms(tool_T),
        q0,
        t=t,
        jump_speed_factor=jump_speed_factor,
    )
