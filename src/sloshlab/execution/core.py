"""Transport-independent pieces of execution: states, protocols, validation.

The validation follows the thesis §3.2.3 (continuity check, velocity safety factor 2)
and the ROS-Industrial rule "Max velocity exceeded for trajectory pt ...": a
trajectory is refused before any motion when it leaves the joint limits, moves a joint
faster than ``v_max / safety_factor``, jumps, contains NaN, or does not start at the
robot's current configuration.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, ExecutionError, RosError
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots.model import RobotModel

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_START_TOLERANCE",
    "DRIVER_ALARM_TOPIC",
    "DRIVER_COMMAND_TOPIC",
    "DRIVER_STATE_TOPIC",
    "JOINT_STATES_TOPIC",
    "JointCommandSink",
    "JointState",
    "JointStateSource",
    "MemorySink",
    "MemorySource",
    "ValidatedTrajectory",
    "controller_commands_topic",
    "validate_trajectory",
]

#: The C4G driver's command topic (sensor_msgs/JointState, 500 Hz; thesis §3.2.3). Names
#: are relative (resolved in the node's namespace, remappable; see
#: :mod:`sloshlab.execution.names`): ``/comau_smart_six/joint_command`` at the root.
DRIVER_COMMAND_TOPIC = "comau_smart_six/joint_command"
#: The driver's measured joint states.
DRIVER_STATE_TOPIC = "comau_smart_six/joint_states"
#: The driver's alarms (std_msgs/String).
DRIVER_ALARM_TOPIC = "comau_smart_six/alarms"
#: The joint_state_broadcaster / simulation topic (thesis §3.1.4).
JOINT_STATES_TOPIC = "joint_states"
#: Stream period of the lab's driver [s] (500 Hz).
DEFAULT_DT = 0.002
#: Largest allowed |q_first - q_current| per joint [rad] (0.1 deg).
DEFAULT_START_TOLERANCE = float(np.radians(0.1))


def controller_commands_topic(controller: str) -> str:
    """Return ``<controller>/commands`` (a ForwardCommandController's input topic).

    A relative controller name gives a relative topic (``/comau_smartsix5_position_controller/commands``
    at the root namespace); an absolute one stays absolute, as ROS resolves names.

    >>> controller_commands_topic("comau_smartsix5_position_controller")
    'comau_smartsix5_position_controller/commands'
    >>> controller_commands_topic("/cell1/arm_controller/")
    '/cell1/arm_controller/commands'
    """
    name = controller.strip("/")
    if not name:
        msg = "controller name is empty"
        raise ExecutionError(msg)
    lead = "/" if controller.startswith("/") else ""
    return f"{lead}{name}/commands"


@dataclass(frozen=True, slots=True)
class JointState:
    """One joint state as it travels over any transport (SI units).

    Attributes
    ----------
    stamp : float
        Header time [s] (sender's clock).
    name : tuple of str
        Joint names, in the order of ``position``.
    position : ndarray, shape (n_joints,)
        Joint positions [rad].
    velocity, effort : ndarray, shape (n_joints,) or (0,)
        Joint speeds [rad/s] and efforts [N m]; empty when not sent.
    received : float
        ``time.monotonic()`` when the state was received [s] (0 for local states).
    seq : int
        Sequence number (ROS 1 header.seq, or a local counter).
    """

    stamp: float
    name: tuple[str, ...]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    effort: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    received: float = 0.0
    seq: int = 0

    def ordered(self, joint_names: Sequence[str]) -> NDArray[np.float64]:
        """Positions reordered to ``joint_names`` [rad].

        Raises
        ------
        ExecutionError
            When a requested joint is missing from the state.
        """
        if tuple(joint_names) == self.name or not self.name:
            if self.position.shape[0] != len(joint_names):
                msg = (
                    f"joint state has {self.position.shape[0]} positions, "
                    f"expected {len(joint_names)} ({list(joint_names)})"
                )
                raise ExecutionError(msg)
            return self.position
        index = {n: i for i, n in enumerate(self.name)}
        missing = [n for n in joint_names if n not in index]
        if missing:
            msg = f"joint state lacks joints {missing}; it has {list(self.name)}"
            raise ExecutionError(msg)
        return self.position[[index[n] for n in joint_names]]


@runtime_checkable
class JointCommandSink(Protocol):
    """Anything that accepts commanded joint configurations (a driver, a simulator)."""

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Command configuration ``q`` [rad] at stream time ``stamp`` [s]."""

    def close(self) -> None:
        """Release the resource."""


@runtime_checkable
class JointStateSource(Protocol):
    """Anything that reports the measured joint state."""

    def latest(self) -> JointState | None:
        """Return the newest state, or None before the first one."""

    def wait_for_state(self, timeout: float) -> JointState:
        """Block until a state is available (raises RosError after ``timeout`` [s])."""

    def close(self) -> None:
        """Release the resource."""


class LatestJointState:
    """The newest :class:`JointState` of a subscription, with a blocking wait.

    Shared by the ROS 1, ROS 2 and Cyclone DDS subscribers: their middleware threads call
    :meth:`put`, the streamer calls :meth:`latest` / :meth:`wait`.

    Parameters
    ----------
    what : str
        What is awaited, for the timeout message (e.g. ``"sensor_msgs/JointState on
        /joint_states"``).
    hint : str, optional
        Appended to the timeout message (e.g. ``"is the publisher running?"``).
    """

    def __init__(self, what: str, hint: str = "") -> None:
        self.what = what
        self.hint = hint
        self._latest: JointState | None = None
        self._cond = threading.Condition()

    def put(self, state: JointState) -> None:
        """Store ``state`` as the newest and wake the waiters."""
        with self._cond:
            self._latest = state
            self._cond.notify_all()

    def latest(self) -> JointState | None:
        """Return the newest state, or None before the first one."""
        return self._latest

    def wait(self, timeout: float) -> JointState:
        """Block until a state is there; :class:`RosError` after ``timeout`` [s]."""
        with self._cond:
            ok = self._cond.wait_for(lambda: self._latest is not None, timeout)
        if not ok or self._latest is None:
            msg = f"no {self.what} within {timeout:g} s" + (
                f" ({self.hint})" if self.hint else ""
            )
            raise RosError(msg)
        return self._latest


class MemorySink:
    """A :class:`JointCommandSink` that records every command in memory.

    Parameters
    ----------
    callback : callable, optional
        Called as ``callback(q, stamp)`` for each command (e.g. a simulator's setter).
    """

    def __init__(
        self, callback: Callable[[NDArray[np.float64], float], None] | None = None
    ) -> None:
        self._q: list[NDArray[np.float64]] = []
        self._stamps: list[float] = []
        self._wall: list[float] = []
        self._callback = callback
        self.closed = False

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Record ``q`` [rad] at ``stamp`` [s]."""
        arr = np.array(q, dtype=np.float64)
        self._q.append(arr)
        self._stamps.append(float(stamp))
        self._wall.append(time.monotonic())
        if self._callback is not None:
            self._callback(arr, float(stamp))

    def close(self) -> None:
        """Mark the sink closed."""
        self.closed = True

    @property
    def q(self) -> NDArray[np.float64]:
        """Every command so far, shape (n_sent, n_joints) [rad]."""
        return np.array(self._q).reshape(len(self._q), -1)

    @property
    def stamps(self) -> NDArray[np.float64]:
        """Stream times of the commands, shape (n_sent,) [s]."""
        return np.array(self._stamps)

    @property
    def wall(self) -> NDArray[np.float64]:
        """``time.monotonic()`` when each command was sent, shape (n_sent,) [s]."""
        return np.array(self._wall)


class MemorySource:
    """A :class:`JointStateSource` fed in-process with :meth:`push`."""

    def __init__(self, initial: JointState | None = None) -> None:
        self._state = initial
        self._cond = threading.Condition()

    def push(self, state: JointState) -> None:
        """Make ``state`` the latest one (its ``received`` is set to now if it is 0)."""
        if state.received == 0.0:
            state = JointState(
                state.stamp,
                state.name,
                state.position,
                state.velocity,
                state.effort,
                time.monotonic(),
                state.seq,
            )
        with self._cond:
            self._state = state
            self._cond.notify_all()

    def latest(self) -> JointState | None:
        """Return the newest state (or None)."""
        return self._state

    def wait_for_state(self, timeout: float) -> JointState:
        """Wait up to ``timeout`` [s] for a state."""
        with self._cond:
            ok = self._cond.wait_for(lambda: self._state is not None, timeout)
            if not ok or self._state is None:
                msg = f"no joint state within {timeout:g} s"
                raise RosError(msg)
            return self._state

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True, slots=True)
class ValidatedTrajectory:
    """A joint trajectory that passed :func:`validate_trajectory`, on a uniform grid.

    The samples are :attr:`trajectory`, the one
    :class:`~sloshlab.joint_trajectory.JointTrajectory`; this wrapper adds what the
    validation established about them (the stream period, the joint order, the
    warnings). It holds the trajectory rather than deriving from it so that a
    trajectory built from it with other samples is not taken for validated; ``t``,
    ``q`` and ``duration`` read through to it.

    Attributes
    ----------
    trajectory : JointTrajectory
        ``t`` (n_steps,), time from start [s], ``t[k] = k * dt``; ``q`` (n_steps, 6)
        joint positions [rad]; both read-only.
    dt : float
        Sample period [s].
    joint_names : tuple of str
    warnings : tuple of str
        What the check reported without refusing (a test motion above ``v_max / 2``).
    """

    trajectory: JointTrajectory
    dt: float
    joint_names: tuple[str, ...]
    warnings: tuple[str, ...] = ()

    @property
    def t(self) -> NDArray[np.float64]:
        """Time from start [s], shape (n_steps,)."""
        return self.trajectory.t

    @property
    def q(self) -> NDArray[np.float64]:
        """Joint positions [rad], shape (n_steps, 6)."""
        return self.trajectory.q

    @property
    def duration(self) -> float:
        """Length of the trajectory [s]."""
        return float(self.trajectory.t[-1])


def validate_trajectory(
    robot: RobotModel,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    *,
    q_current: npt.ArrayLike | None,
    dt: float = DEFAULT_DT,
    role: str = "move",
    safety_factor: float | None = None,
    start_tolerance: float = DEFAULT_START_TOLERANCE,
    check_acceleration: bool = False,
    source: str = "trajectory",
) -> ValidatedTrajectory:
    """Check a joint trajectory before any motion and put it on the stream grid.

    Parameters
    ----------
    robot : RobotModel
        Gives joint limits, speeds and joint names.
    t : array-like, shape (n_steps,)
        Strictly increasing time [s]; shifted to start at 0. When the samples are not
        ``dt`` apart the trajectory is linearly resampled at ``dt``.
    q : array-like, shape (n_steps, 6)
        Joint positions [rad].
    q_current : array-like, shape (6,) or None
        The robot's measured configuration [rad]. The first sample must equal it within
        ``start_tolerance`` per joint. None skips that check (only for offline use).
    dt : float, optional
        Stream period [s] (default 0.002, 500 Hz).
    role : {"move", "test"}, optional
        The velocity rule of :func:`sloshlab.robots.check_joint_trajectory`: ``"move"``
        (default, a generated joint move) refuses speeds above ``v_max / 2``; ``"test"``
        (a test motion of fixed duration) warns above ``v_max / 2`` (the warnings are in
        ``ValidatedTrajectory.warnings``) and refuses above ``v_max / safety_factor``.
    safety_factor : float, optional
        Joint speeds must stay below ``v_max / safety_factor``; None: the role's default
        (2 for a move, 1 for a test motion).
    start_tolerance : float, optional
        [rad], default 0.1 deg.
    check_acceleration : bool, optional
        Also enforce the robot's acceleration limits.
    source : str, optional
        Name used in messages (e.g. the file name).

    Returns
    -------
    ValidatedTrajectory

    Raises
    ------
    ExecutionError
        Naming the sample, the joint and the rule broken.
    """
    from sloshlab.robots.checks import check_joint_trajectory

    try:
        t_arr = np.asarray(t, dtype=np.float64)
        q_arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as err:
        msg = f"{source}: time and joint arrays must be numeric ({err})"
        raise ExecutionError(msg) from err
    if q_arr.ndim != 2 or q_arr.shape[1] != 6:
        msg = f"{source}: expected joint array with shape (n_steps, 6), got shape {q_arr.shape}"
        raise ExecutionError(msg)
    if t_arr.shape != (q_arr.shape[0],):
        msg = (
            f"{source}: expected {q_arr.shape[0]} time stamps, got shape {t_arr.shape}"
        )
        raise ExecutionError(msg)
    if q_arr.shape[0] < 2:
        msg = f"{source}: a trajectory needs at least 2 samples, got {q_arr.shape[0]}"
        raise ExecutionError(msg)
    if not (np.isfinite(dt) and dt > 0):
        msg = f"dt must be a positive number of seconds, got {dt!r}"
        raise ExecutionError(msg)
    for name, arr in (("time", t_arr), ("joint", q_arr)):
        bad = ~np.isfinite(arr)
        if bad.any():
            idx = np.argwhere(bad)[0]
            where = f"sample {idx[0]}" + (
                f", joint {idx[1] + 1}" if arr.ndim == 2 else ""
            )
            msg = f"{source}: {name} value at {where} is {arr[tuple(idx)]} (NaN or infinite)"
            raise ExecutionError(msg)
    steps = np.diff(t_arr)
    if (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0]) + 1
        msg = (
            f"{source}: time must strictly increase; sample {k} has t = {t_arr[k]!r} s "
            f"after {t_arr[k - 1]!r} s"
        )
        raise ExecutionError(msg)
    t0 = t_arr - t_arr[0]
    if np.abs(steps - dt).max() > 1e-6 * dt:
        n = int(np.floor(t0[-1] / dt + 1e-9)) + 1
        grid = np.arange(n) * dt
        q_arr = np.column_stack([np.interp(grid, t0, q_arr[:, j]) for j in range(6)])
        if grid[-1] < t0[-1] - 1e-12:
            grid = np.append(grid, grid[-1] + dt)
            q_arr = np.vstack([q_arr, q_arr[-1:]])
        t0 = grid
    else:
        t0 = np.arange(q_arr.shape[0]) * dt
    try:
        report = check_joint_trajectory(
            robot,
            t0,
            q_arr,
            role=role,
            safety_factor=safety_factor,
            acceleration="fail" if check_acceleration else "off",
        )
    except ConfigError as err:
        msg = f"{source}: {err}"
        raise ExecutionError(msg) from err
    if not report.ok:
        msg = f"{source}: refused before motion: " + "; ".join(report.failures[:3])
        raise ExecutionError(msg)
    if q_current is not None:
        qc = np.asarray(q_current, dtype=np.float64)
        if qc.shape != (6,) or not np.isfinite(qc).all():
            msg = f"current joint state must be 6 finite angles, got {qc!r}"
            raise ExecutionError(msg)
        diff = np.abs(q_arr[0] - qc)
        if (diff > start_tolerance).any():
            j = int(np.argmax(diff))
            msg = (
                f"{source}: refused: the first sample is not the robot's current state; "
                f"joint {j + 1} differs by {np.degrees(diff[j]):.3f} deg "
                f"(first sample {np.degrees(q_arr[0, j]):.3f} deg, robot at "
                f"{np.degrees(qc[j]):.3f} deg; tolerance {np.degrees(start_tolerance):.3f} deg)"
            )
            raise ExecutionError(msg)
    q_arr = np.ascontiguousarray(q_arr)
    q_arr.setflags(write=False)
    t_out: NDArray[np.float64] = np.asarray(t0, dtype=np.float64)
    t_out.setflags(write=False)
    return ValidatedTrajectory(
        JointTrajectory(t=t_out, q=q_arr),
        dt=float(dt),
        joint_names=tuple(robot.joint_names),
        warnings=tuple(f"{source}: {w}" for w in report.warnings),
    )
