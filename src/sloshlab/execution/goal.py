"""Execute a prepared goal with monitoring: the one core every action transport uses.

:func:`execute_goal` streams an accepted goal (a :class:`~.jtc.PreparedGoal` of
FollowJointTrajectory or an :class:`~.ee_action.EEPlan` of the thesis' EE action) to a
:class:`~.core.JointCommandSink` through :class:`~.streamer.Streamer` and checks what the
action promises, from the *measured* joints of a :class:`~.core.JointStateSource`:

* **path tolerance** every cycle: |desired - measured| of any joint beyond its tolerance
  aborts the goal (``PATH_TOLERANCE_VIOLATED``); the commands decelerate along the path
  to rest;
* **feedback and health**: a stalled joint-state feedback (the driver died), a failed
  health check (a lost ROS master, a driver alarm) or an overrun abort it too -- the arm
  can no longer be shown to follow, so the code is ``PATH_TOLERANCE_VIOLATED`` and the
  text says what happened;
* **goal tolerance and goal time** at the end: within ``goal_time`` after the last
  sample the arm must be within the goal position tolerance of the last point and slower
  than the stopped-velocity tolerance, else ``GOAL_TOLERANCE_VIOLATED``;
* **cancel** ends ``canceled`` (the action status CANCELED / PREEMPTED), never
  ``succeeded``.

The ROS 1 actionlib servers (:mod:`.ros1_actions`), the rclpy servers (:mod:`.ros2`)
and the Cyclone DDS action servers only translate messages around this function.
The ROS 1 and DDS servers also share their goal handling, :class:`GoalServerCore`: a
new goal preempts the running one and is rejected unless that one comes to rest within
``preempt_wait`` (one goal at a time), is checked against the current joint state,
and runs through :func:`execute_goal`; a stop asked before the goal streams is kept
(:class:`GoalRun`).
"""

from __future__ import annotations

import abc
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.execution import jtc
from sloshlab.execution.core import JointCommandSink, JointState, JointStateSource
from sloshlab.execution.streamer import (
    StreamConfig,
    Streamer,
    StreamResult,
    Timebase,
    WallTimebase,
)

__all__ = [
    "ABORTED",
    "CANCELED",
    "EE_CODES",
    "FJT_CODES",
    "SUCCEEDED",
    "GoalCodes",
    "GoalOutcome",
    "GoalRun",
    "GoalServerCore",
    "execute_goal",
    "wait_settled",
]

#: Terminal states of :class:`GoalOutcome` (the action status names, lower case).
SUCCEEDED = "succeeded"
#: After a stop, how much longer than ``goal_time`` to wait for the arm to be at rest [s].
_REST_MARGIN = 1.0
#: A joint state older than this is not used for the path check [s].
_STALE = 0.05
ABORTED = "aborted"
CANCELED = "canceled"
#: Why a running goal ends when a new goal arrives.
PREEMPTED = "preempted by a new goal"


@dataclass(frozen=True, slots=True)
class GoalCodes:
    """Result error codes an action reports for each way a goal ends.

    Attributes
    ----------
    succeeded : int
    canceled : int
        The result's code when canceled (the *status* is CANCELED whatever this is).
    path : int
        Path tolerance violated during execution.
    goal : int
        Goal (or goal-time) tolerance violated at the end.
    aborted : int
        Any other abort during execution (stalled feedback, lost master, driver alarm,
        overrun, preemption, transport failure).
    """

    succeeded: int
    canceled: int
    path: int
    goal: int
    aborted: int


#: control_msgs/FollowJointTrajectory: the result has no "canceled" code, so a canceled
#: goal carries SUCCESSFUL with the CANCELED status (as ros2_control does); an abort
#: whose cause is not a measured deviation still means the path could not be kept.
FJT_CODES = GoalCodes(
    succeeded=jtc.SUCCESSFUL,
    canceled=jtc.SUCCESSFUL,
    path=jtc.PATH_TOLERANCE_VIOLATED,
    goal=jtc.GOAL_TOLERANCE_VIOLATED,
    aborted=jtc.PATH_TOLERANCE_VIOLATED,
)


def _ee_codes() -> GoalCodes:
    from sloshlab.execution import ee_action

    return GoalCodes(
        succeeded=ee_action.SUCCESSFUL,
        canceled=ee_action.CANCELED,
        path=ee_action.ABORTED,
        goal=ee_action.ABORTED,
        aborted=ee_action.ABORTED,
    )


#: sloshlab_msgs/ExecuteEETrajectory (``ee_action``'s codes).
EE_CODES = _ee_codes()


@dataclass(slots=True)
class GoalOutcome:
    """How an executed goal ended.

    Attributes
    ----------
    status : {"succeeded", "aborted", "canceled"}
    error_code : int
        The action result's code (see :class:`GoalCodes`).
    error_string : str
        What happened ("" on success).
    n_sent : int
        Commands sent.
    progress : float
        Trajectory time reached [s].
    final_q : ndarray, shape (6,)
        Last commanded configuration [rad]; the commands were at rest there.
    final_error : ndarray, shape (6,), or None
        |last point - measured| per joint at the end [rad] (None without feedback).
    stream : StreamResult or None
        The streamer's own result (None when streaming raised).
    """

    status: str
    error_code: int
    error_string: str
    n_sent: int
    progress: float
    final_q: NDArray[np.float64]
    final_error: NDArray[np.float64] | None = None
    stream: StreamResult | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """True when the goal succeeded."""
        return self.status == SUCCEEDED


def _tol(prepared: Any, name: str, default: float) -> NDArray[np.float64]:
    v = getattr(prepared, name, None)
    arr = np.full(6, default) if v is None else np.asarray(v, dtype=np.float64)
    return np.broadcast_to(arr, (6,)).astype(np.float64)


def execute_goal(
    prepared: Any,
    sink: JointCommandSink,
    source: JointStateSource,
    robot: Any,
    *,
    stream_config: StreamConfig | None = None,
    health: Callable[[], str | None] | None = None,
    timebase: Timebase | None = None,
    codes: GoalCodes = FJT_CODES,
    feedback: Callable[[int, NDArray[np.float64], JointState | None], None]
    | None = None,
    feedback_every: int = 10,
    on_streamer: Callable[[Streamer], None] | None = None,
    on_cycle: Callable[[int, NDArray[np.float64], JointState | None], None]
    | None = None,
    path_tolerance: Sequence[float] | float | None = None,
    goal_tolerance: Sequence[float] | float | None = None,
    goal_velocity_tolerance: Sequence[float] | float | None = None,
    goal_time: float | None = None,
) -> GoalOutcome:
    """Stream an accepted goal, check its tolerances, return how it ended.

    Parameters
    ----------
    prepared : PreparedGoal or EEPlan
        An accepted goal: ``prepared.trajectory`` is a
        :class:`~.core.ValidatedTrajectory`; tolerances are read from its ``path_tol``,
        ``goal_tol``, ``goal_vel_tol`` [rad, rad/s] and ``goal_time`` [s] when present
        (inf = unchecked), else the Comau ``pos_joint_traj_controller`` defaults (0.2 rad,
        0.1 rad, 0.05 rad/s, 0.6 s).
    sink : JointCommandSink
        Where the commands go (driver topic, controller, simulator).
    source : JointStateSource
        Measured joint states (positions in any joint order, by name).
    robot : RobotModel
    stream_config : StreamConfig, optional
        Overrun policy, watchdog (default 0.1 s), stop deceleration.
    health : callable, optional
        Polled every cycle; a non-empty string aborts (e.g. a master monitor).
    timebase : Timebase, optional
        The clock of the stream and of the goal-time wait (default: the wall clock).
    codes : GoalCodes
        :data:`FJT_CODES` (default) or :data:`EE_CODES`.
    feedback : callable, optional
        ``feedback(k, desired, measured_state)`` every ``feedback_every`` cycles.
    feedback_every : int
        Cycles between feedback calls (10 = 50 Hz at 500 Hz).
    on_streamer : callable, optional
        Called with the :class:`Streamer` before it runs (keep it to cancel/abort).
    on_cycle : callable, optional
        Extra per-cycle hook ``on_cycle(k, desired, measured_state)`` (logging, tests).
    path_tolerance, goal_tolerance, goal_velocity_tolerance, goal_time
        Override the goal's values ([rad], [rad], [rad/s], [s]).

    Returns
    -------
    GoalOutcome
        Never raises for a failure during execution: the outcome says what happened.
    """
    traj = prepared.trajectory
    names = tuple(robot.joint_names)
    path_tol = (
        _tol(prepared, "path_tol", 0.2)
        if path_tolerance is None
        else np.broadcast_to(np.asarray(path_tolerance, dtype=np.float64), (6,)).copy()
    )
    goal_tol = (
        _tol(prepared, "goal_tol", 0.1)
        if goal_tolerance is None
        else np.broadcast_to(np.asarray(goal_tolerance, dtype=np.float64), (6,)).copy()
    )
    vel_tol = (
        _tol(prepared, "goal_vel_tol", jtc.STOPPED_VELOCITY_TOLERANCE)
        if goal_velocity_tolerance is None
        else np.broadcast_to(
            np.asarray(goal_velocity_tolerance, dtype=np.float64), (6,)
        ).copy()
    )
    g_time = (
        float(getattr(prepared, "goal_time", 0.0) or 0.6)
        if goal_time is None
        else float(goal_time)
    )
    tb: Timebase = (
        timebase
        if timebase is not None
        else WallTimebase((stream_config or StreamConfig()).spin)
    )
    path_error: list[str] = []
    every = max(1, int(feedback_every))
    streamer = Streamer(
        traj,
        sink,
        robot,
        source=source,
        config=stream_config,
        health=health,
        timebase=tb,
    )

    def cycle(k: int, q: NDArray[np.float64], fb: JointState | None) -> None:
        # a stale state is no measurement of now (the watchdog judges a silent driver)
        if fb is not None and fb.received and tb.now() - fb.received > _STALE:
            fb = None
        if fb is not None and not path_error:
            try:
                err = np.abs(q - fb.ordered(names))
            except Exception as exc:  # noqa: BLE001 - a malformed state ends the goal
                path_error.append(f"unusable joint state: {exc}")
                streamer.abort(path_error[0])
            else:
                bad = np.flatnonzero(err > path_tol)
                if bad.size:
                    j = int(bad[0])
                    path_error.append(
                        f"path tolerance violated at {k * traj.dt:.3f} s: {names[j]} is "
                        f"{err[j]:.4f} rad from the desired position (tolerance {path_tol[j]:.4f} rad)"
                    )
                    streamer.abort(path_error[0])
        if feedback is not None and k % every == 0:
            feedback(k, q, fb)
        if on_cycle is not None:
            on_cycle(k, q, fb)

    streamer.on_cycle = cycle
    if on_streamer is not None:
        on_streamer(streamer)
    try:
        res = streamer.run()
    except Exception as err:  # noqa: BLE001 - the goal must end, whatever failed
        text = f"execution failed after {streamer.n_sent} commands: {err}"
        q_last = traj.q[max(0, streamer.n_sent - 1)].copy()
        return GoalOutcome(
            ABORTED, codes.aborted, text, streamer.n_sent, streamer.progress, q_last
        )
    if (
        res.status != SUCCEEDED
    ):  # report once the arm itself is at rest, not just the commands
        _wait_rest(source, tb, g_time + _REST_MARGIN)
    if res.status == CANCELED:
        return GoalOutcome(
            CANCELED,
            codes.canceled,
            res.reason or "canceled",
            res.n_sent,
            res.progress,
            res.final_q,
            _final_error(source, names, res.final_q),
            res,
        )
    if res.status == ABORTED:
        code = (
            codes.path if path_error and res.reason == path_error[0] else codes.aborted
        )
        return GoalOutcome(
            ABORTED,
            code,
            res.reason,
            res.n_sent,
            res.progress,
            res.final_q,
            _final_error(source, names, res.final_q),
            res,
        )
    problem, final_err = wait_settled(
        source,
        names,
        traj.q[-1],
        goal_tol,
        vel_tol,
        g_time,
        tb,
        (stream_config or StreamConfig()).watchdog_timeout,
    )
    if problem is not None:
        return GoalOutcome(
            ABORTED,
            codes.goal,
            problem,
            res.n_sent,
            res.progress,
            res.final_q,
            final_err,
            res,
        )
    return GoalOutcome(
        SUCCEEDED,
        codes.succeeded,
        "",
        res.n_sent,
        res.progress,
        res.final_q,
        final_err,
        res,
    )


def _wait_rest(source: JointStateSource, tb: Timebase, timeout: float) -> bool:
    """Wait up to ``timeout`` [s] until the measured joints stop moving; True if they did.

    At rest: the reported velocities are zero (within 1e-9 rad/s) or, without
    velocities, the positions did not change over 10 ms.
    """
    t_end = tb.now() + timeout
    last: JointState | None = None
    t_same = tb.now()
    while tb.now() < t_end:
        st = source.latest()
        if st is not None:
            if st.velocity.size == st.position.size and st.velocity.size:
                if float(np.abs(st.velocity).max()) <= 1e-9:
                    return True
            elif last is not None and np.array_equal(last.position, st.position):
                if tb.now() - t_same >= 0.01:
                    return True
            else:
                t_same = tb.now()
            last = st
        if isinstance(tb, WallTimebase):
            time.sleep(0.002)
        else:
            tb.sleep_until(tb.now() + 0.002)
    return False


def _final_error(
    source: JointStateSource, names: tuple[str, ...], q_goal: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    st = source.latest()
    if st is None:
        return None
    try:
        return np.abs(q_goal - st.ordered(names))
    except Exception:  # noqa: BLE001 - only informative
        return None


def wait_settled(
    source: JointStateSource,
    names: tuple[str, ...],
    q_goal: NDArray[np.float64],
    pos_tol: NDArray[np.float64],
    vel_tol: NDArray[np.float64],
    goal_time: float,
    tb: Timebase,
    max_age: float | None,
) -> tuple[str | None, NDArray[np.float64] | None]:
    """Wait up to ``goal_time`` [s] for the arm to come to rest at ``q_goal``.

    The arm has settled when the newest measured state is within ``pos_tol`` [rad] of
    ``q_goal`` on every joint *and* slower than ``vel_tol`` [rad/s] (where the state
    carries speeds): an arm passing through the goal on its way past it has not
    arrived (control_msgs' goal tolerance with the stopped-velocity tolerance).

    Parameters
    ----------
    source : JointStateSource
    names : tuple of str
        Joint order of ``q_goal``.
    q_goal, pos_tol, vel_tol : ndarray, shape (6,)
        Goal [rad] and its position [rad] and speed [rad/s] tolerances.
    goal_time : float
        How long after the call the arm may take [s].
    tb : Timebase
    max_age : float or None
        A state older than ``max(max_age, 2 goal_time)`` [s] does not count (the
        feedback stopped); None: no age check.

    Returns
    -------
    problem : str or None
        None when settled, else why not (joint, error, tolerance).
    error : ndarray, shape (6,) or None
        The last |q_goal - measured| [rad], None without a state.
    """
    t_end = tb.now() + goal_time
    problem = "no joint state at the end of the goal"
    err: NDArray[np.float64] | None = None
    while True:
        st = source.latest()
        if st is not None:
            age = tb.now() - st.received if st.received else 0.0
            if max_age is not None and age > max(max_age, 2 * goal_time):
                problem = f"no recent joint state at the end of the goal (newest is {age:.2f} s old)"
            else:
                err = np.abs(q_goal - st.ordered(names))
                bad = np.flatnonzero(err > pos_tol)
                vel = st.velocity if st.velocity.size == 6 else None
                if bad.size:
                    j = int(bad[0])
                    problem = (
                        f"goal tolerance violated: {names[j]} ended {err[j]:.4f} rad from the "
                        f"goal {goal_time:g} s after the last point (tolerance {pos_tol[j]:.4f} rad)"
                    )
                elif vel is not None and (np.abs(vel) > vel_tol).any():
                    j = int(np.flatnonzero(np.abs(vel) > vel_tol)[0])
                    problem = (
                        f"goal tolerance violated: {names[j]} still moves at {abs(vel[j]):.4f} "
                        f"rad/s {goal_time:g} s after the last point "
                        f"(tolerance {vel_tol[j]:.4f} rad/s)"
                    )
                else:
                    return None, err
        now = tb.now()
        if now >= t_end:
            return problem, err
        if isinstance(tb, WallTimebase):
            time.sleep(min(0.005, max(0.0, t_end - now)))
        else:
            tb.sleep_until(min(t_end, now + 0.002))
        if not math.isfinite(t_end):  # pragma: no cover - goal_time is finite
            return problem, err


class GoalRun:
    """A goal admitted for execution: its thread and, once streaming, its streamer.

    A cancel or abort asked before the streamer exists is kept and applied when it is
    attached, so no request is lost in the start-up window; a pending abort replaces a
    pending cancel (the stronger stop wins).
    """

    __slots__ = ("_lock", "_pending", "_streamer", "thread")

    def __init__(self) -> None:
        self.thread: threading.Thread | None = None
        self._streamer: Streamer | None = None
        self._pending: tuple[str, str] | None = None
        self._lock = threading.Lock()

    def attach(self, streamer: Streamer) -> None:
        """Keep the streamer; apply a cancel or abort asked before it existed."""
        with self._lock:
            self._streamer = streamer
            pending = self._pending
        if pending is not None:
            self._apply(streamer, *pending)

    def request(self, kind: str, reason: str) -> None:
        """Cancel (``kind="cancel"``) or abort the goal, now or once it streams."""
        with self._lock:
            st = self._streamer
            if st is None:
                if self._pending is None or kind == "abort":
                    self._pending = (kind, reason)
                return
        self._apply(st, kind, reason)

    @staticmethod
    def _apply(st: Streamer, kind: str, reason: str) -> None:
        if kind == "cancel":
            st.cancel(reason)
        else:
            st.abort(reason)


class GoalServerCore(abc.ABC):
    """Goal handling that the ROS 1 and the DDS action servers share.

    A subclass sets :attr:`robot`, :attr:`sink`, :attr:`source`, :attr:`health`,
    :attr:`stream_config`, :attr:`feedback_every` and :attr:`state_timeout` (through
    :meth:`_configure` and its endpoints), keeps the running :class:`GoalRun` in
    ``_active`` under ``_lock``, and translates the action's messages
    (:meth:`prepare`, :meth:`result`, :meth:`feedback`).
    """

    #: Result codes per outcome (:data:`FJT_CODES` or :data:`EE_CODES`).
    goal_codes: GoalCodes = FJT_CODES
    #: Rejection code for a goal that cannot be read or has no current state to start from.
    invalid_code: int = jtc.INVALID_GOAL
    #: How long a new goal waits for the preempted one to come to rest [s]; if it is
    #: still running then, the new goal is rejected: one goal at a time.
    preempt_wait: float = 10.0

    robot: Any
    sink: Any
    source: Any
    health: Any
    stream_config: StreamConfig
    feedback_every: int
    state_timeout: float
    _lock: Any
    _active: Any

    def _configure(
        self,
        robot_name: str,
        stream_config: StreamConfig | None,
        feedback_rate: float,
        state_timeout: float,
    ) -> None:
        """Set the robot, the stream options and the feedback period (500 Hz cycles)."""
        from sloshlab.robots import get_robot

        if not feedback_rate > 0 or not math.isfinite(feedback_rate):
            msg = f"feedback_rate must be a finite rate > 0 Hz, got {feedback_rate}"
            raise ConfigError(msg)
        self.robot = get_robot(robot_name)
        self.stream_config = stream_config or StreamConfig()
        self.feedback_every = max(1, round(500.0 / feedback_rate))
        self.state_timeout = state_timeout

    # -- to be provided by subclasses
    @abc.abstractmethod
    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Check a goal against the robot and the current joints: ``(code, text, prepared)``.

        Code 0 accepts the goal.
        """

    @abc.abstractmethod
    def result(self, code: int, text: str, progress: float) -> Any:
        """Build the action's result message for an outcome code and text."""

    @abc.abstractmethod
    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """Build the action's feedback message at stream cycle ``k``."""

    # -- goal handling
    def _current_state(self) -> NDArray[np.float64] | str:
        """Return the measured joints [rad] in the robot's order, or why there are none."""
        st = self.source.latest()
        if st is None or time.monotonic() - st.received > self.state_timeout:
            return (
                f"no recent joint state on {self.source.topic} (newest is "
                f"{'missing' if st is None else f'{time.monotonic() - st.received:.2f} s old'})"
            )
        try:
            q: NDArray[np.float64] = st.ordered(self.robot.joint_names)
        except Exception as err:  # noqa: BLE001 - reported to the client
            return str(err)
        return q

    def _admit_goal(self, read_goal: Callable[[], Any]) -> tuple[int, str, Any]:
        """Preempt the running goal, then check the new one: ``(code, text, prepared)``.

        ``read_goal()`` returns the goal message; an error reading or preparing it is
        a rejection with :attr:`invalid_code`, as is a preempted goal still running
        after :attr:`preempt_wait` or a missing or stale joint state.
        """
        with self._lock:
            active: GoalRun | None = self._active
        if active is not None:
            active.request("abort", PREEMPTED)
            if active.thread is not None:
                active.thread.join(timeout=self.preempt_wait)
                if active.thread.is_alive():  # never two goals streaming to one driver
                    text = (
                        f"the running goal did not come to rest within "
                        f"{self.preempt_wait:g} s of its preemption; one goal at a time"
                    )
                    return self.invalid_code, text, None
        q_now = self._current_state()
        if isinstance(q_now, str):
            return self.invalid_code, q_now, None
        try:
            return self.prepare(read_goal(), q_now)
        except Exception as err:  # noqa: BLE001 - a goal that cannot be read is rejected
            return self.invalid_code, f"cannot read the goal: {err}", None

    def _run_goal(
        self,
        run: GoalRun,
        prepared: Any,
        feedback: Callable[[int, NDArray[np.float64], JointState | None], None],
    ) -> GoalOutcome | str:
        """Execute an accepted goal; its outcome, or the text of an abort if that raised."""
        try:
            return execute_goal(
                prepared,
                self.sink,
                self.source,
                self.robot,
                stream_config=self.stream_config,
                health=self.health,
                codes=self.goal_codes,
                feedback=feedback,
                feedback_every=self.feedback_every,
                on_streamer=run.attach,
            )
        except Exception as err:  # noqa: BLE001 - the goal must end, whatever failed
            return f"execution failed: {err}"

    def wait_idle(self, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] until no goal is executing; True if idle."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if self._active is None:
                    return True
            time.sleep(0.01)
        return False
