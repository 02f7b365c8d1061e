"""Joint moves, the return move and the velocity check that stretches them (thesis §3.2.2).

``q(k) = q_start + (q_end - q_start) s(k)`` with a normalised law ``s`` of duration T
(eqs. 3.11-3.12). :func:`plan_joint_move` checks it against the robot with
:func:`sloshlab.robots.check_joint_trajectory` (speeds below ``v_max / 2``, the
thesis' safety factor, and accelerations below the robot's limits) and, if asked,
stretches T until every joint complies: speeds scale with 1/T and accelerations with
1/T^2, so the needed T follows in closed form and is then confirmed on the samples.

:func:`joint_move` returns the one joint type,
:class:`~sloshlab.joint_trajectory.JointTrajectory` (with ``qd`` and ``qdd``);
:func:`plan_joint_move` and :func:`return_move` return it inside a
:class:`PlannedMove`, which adds the requested duration and the check's report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._validation import check_joints
from sloshlab.errors import ConfigError, LimitError
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots.checks import (
    DEFAULT_SAFETY_FACTOR,
    JointCheckReport,
    check_joint_trajectory,
)
from sloshlab.robots.model import RobotModel
from sloshlab.trajectory.io import write_joint_csv
from sloshlab.trajectory.sampling import FIR_LAWS, sample_law

__all__ = ["PlannedMove", "joint_move", "plan_joint_move", "return_move"]


@dataclass(frozen=True, slots=True)
class PlannedMove:
    """A joint move checked against a robot: the trajectory and what the planning added.

    Not a second trajectory type: the samples are :attr:`trajectory` (the one
    :class:`~sloshlab.joint_trajectory.JointTrajectory`, with ``qd`` and ``qdd``); this
    wrapper adds the duration asked for and the check that passed. ``t``, ``q``,
    ``qd``, ``qdd`` and ``duration`` read through to the trajectory.

    Attributes
    ----------
    trajectory : JointTrajectory
        The move, ``t`` from 0 [s], ``q`` [rad], ``qd`` [rad/s], ``qdd`` [rad/s^2],
        shapes (n_steps,) and (n_steps, 6).
    requested_duration : float
        The duration asked for [s].
    report : JointCheckReport or None
        The final check against the robot.
    """

    trajectory: JointTrajectory
    requested_duration: float
    report: JointCheckReport | None = None

    @property
    def t(self) -> NDArray[np.float64]:
        """Time [s], shape (n_steps,)."""
        return self.trajectory.t

    @property
    def q(self) -> NDArray[np.float64]:
        """Joint angles [rad], shape (n_steps, 6)."""
        return self.trajectory.q

    @property
    def qd(self) -> NDArray[np.float64]:
        """Joint speeds [rad/s], shape (n_steps, 6)."""
        return _derivative(self.trajectory.qd)

    @property
    def qdd(self) -> NDArray[np.float64]:
        """Joint accelerations [rad/s^2], shape (n_steps, 6)."""
        return _derivative(self.trajectory.qdd)

    @property
    def duration(self) -> float:
        """Duration [s] (after any stretching)."""
        return self.trajectory.duration

    @property
    def stretched(self) -> bool:
        """True when the duration had to be increased."""
        return self.duration > self.requested_duration + 1e-12

    def write_csv(self, path: str | Path, *, layout: str = "headed") -> Path:
        """Write ``t, q1..q6`` [s, rad]."""
        return write_joint_csv(path, self.t, self.q, layout=layout)


def _derivative(value: NDArray[np.float64] | None) -> NDArray[np.float64]:
    if value is None:  # pragma: no cover - joint_move always fills qd and qdd
        msg = "the planned move lacks its derivatives"
        raise ConfigError(msg)
    return value


def joint_move(
    q_start: npt.ArrayLike,
    q_end: npt.ArrayLike,
    duration: float,
    *,
    law: str = "trapezoidal",
    order: int = 5,
    dt: float = 0.002,
) -> JointTrajectory:
    """Move from ``q_start`` to ``q_end`` in ``duration`` with a law of motion.

    Parameters
    ----------
    q_start, q_end : array-like, shape (6,)
        Configurations [rad].
    duration : float
        T [s].
    law : str, optional
        ``"trapezoidal"``, ``"spline"`` (``order`` filters) or an analytic law.
    dt : float, optional
        Sample period [s].

    Returns
    -------
    JointTrajectory
        ``t`` from 0 [s], ``q``, ``qd`` and ``qdd`` filled; its ``duration`` is the
        law's (T rounded to whole samples, a whole number of 4 dt for the FIR laws).

    Examples
    --------
    >>> mv = joint_move([0] * 6, [1, 0, 0, 0, 0, -1], 2.0)
    >>> mv.q[-1].round(12).tolist(), round(float(mv.qd[:, 0].max()), 9)
    ([1.0, 0.0, 0.0, 0.0, 0.0, -1.0], 1.0)
    """
    qs = check_joints(q_start, name="q_start")
    qe = check_joints(q_end, name="q_end")
    if qs.shape != (6,) or qe.shape != (6,):
        msg = f"Expected q_start and q_end of shape (6,), got {qs.shape} and {qe.shape}"
        raise ConfigError(msg)
    t, S = sample_law(law, duration, dt=dt, order=order)
    dq = qe - qs
    return JointTrajectory(
        t=t,
        q=qs + S[0][:, None] * dq,
        qd=S[1][:, None] * dq,
        qdd=S[2][:, None] * dq,
    )


def plan_joint_move(
    robot: RobotModel,
    q_start: npt.ArrayLike,
    q_end: npt.ArrayLike,
    duration: float,
    *,
    law: str = "trapezoidal",
    order: int = 5,
    dt: float = 0.002,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    stretch: bool = True,
) -> PlannedMove:
    """Return a joint move checked against the robot, stretched until it complies.

    Parameters
    ----------
    robot : RobotModel
    q_start, q_end : array-like, shape (6,)
        Configurations [rad]; both must lie inside the joint limits.
    duration : float
        Requested duration T [s].
    safety_factor : float, optional
        Speeds must stay below ``v_max / safety_factor`` (default 2).
    stretch : bool, optional
        If True (default) lengthen T as needed; if False raise instead.

    Returns
    -------
    PlannedMove
        The move (``trajectory``, final ``duration``), the requested duration and
        ``report`` (the passing check).

    Raises
    ------
    LimitError
        A configuration outside the joint limits, or (``stretch=False``) a duration too
        short for the limits, naming the joint and the minimum duration.
    """
    qs = check_joints(q_start, name="q_start")
    qe = check_joints(q_end, name="q_end")
    for nm, q in (("q_start", qs), ("q_end", qe)):
        ok = robot.within_limits(q)
        if not bool(np.all(ok)):
            lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
            j = int(np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9))[0])
            msg = (
                f"{nm}: joint {j + 1} = {math.degrees(q[j]):.2f} deg is outside its limits "
                f"[{math.degrees(lo[j]):.0f}, {math.degrees(hi[j]):.0f}] deg"
            )
            raise LimitError(msg)
    mv = joint_move(qs, qe, duration, law=law, order=order, dt=dt)
    dq = np.abs(qe - qs)
    vlim = robot.velocity_limits / safety_factor
    alim = robot.acceleration_limits
    T = mv.duration
    qd_peak = np.abs(_derivative(mv.qd)).max(axis=0)
    need = T * float(np.max(qd_peak / vlim))
    worst_j = int(np.argmax(qd_peak / vlim))
    if alim is not None:
        ra = np.abs(_derivative(mv.qdd)).max(axis=0) / alim
        need_a = T * math.sqrt(float(ra.max()))
        if need_a > need:
            need, worst_j = need_a, int(np.argmax(ra))
    for _ in range(60):
        report = check_joint_trajectory(robot, mv.t, mv.q, safety_factor=safety_factor)
        if report.ok:
            return PlannedMove(mv, float(duration), report)
        if not stretch:
            T_min = max(need, T)
            T_min = math.ceil(T_min / (4 * dt) - 1e-9) * 4 * dt
            msg = (
                f"duration {duration:g} s is too short for the limits: {report.failures[0]}; "
                f"joint {worst_j + 1} needs at least {T_min:.3f} s "
                f"(|dq| = {math.degrees(dq[worst_j]):.1f} deg, safety factor {safety_factor:g})"
            )
            raise LimitError(msg)
        new_T = (
            max(need, mv.duration * 1.01)
            if need > mv.duration + dt
            else mv.duration * 1.01
        )
        step = 4 * dt if law in FIR_LAWS else dt
        new_T = math.ceil(new_T / step - 1e-9) * step
        mv = joint_move(qs, qe, new_T, law=law, order=order, dt=dt)
    msg = f"could not stretch the move below the limits (last try {mv.duration:.3f} s)"  # pragma: no cover
    raise LimitError(msg)  # pragma: no cover


def return_move(
    robot: RobotModel,
    trajectory: JointTrajectory,
    duration: float,
    *,
    law: str = "trapezoidal",
    dt: float = 0.002,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    stretch: bool = True,
) -> PlannedMove:
    """Return the move from the last row of a joint trajectory back to its first row.

    See :func:`plan_joint_move` for the parameters and the check.
    """
    q = trajectory.q
    return plan_joint_move(
        robot,
        q[-1],
        q[0],
        duration,
        law=law,
        dt=dt,
        safety_factor=safety_factor,
        stretch=stretch,
    )
