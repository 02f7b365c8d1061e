"""The thesis' CSV player: stream a joint CSV to a driver or controller at 500 Hz.

:func:`stream_joint_csv` reads the file, waits for the current joint state, refuses the
file unless it starts there and passes
:func:`~sloshlab.execution.core.validate_trajectory`, waits for the receiver to
connect, and streams it with :class:`~sloshlab.execution.streamer.Streamer` (feedback
watchdog; on ROS 1 also a master monitor). Backends:

* ``"ros1"``: sensor_msgs/JointState on ``/comau_smart_six/joint_command``, feedback on
  ``/comau_smart_six/joint_states`` (Debian's rospy);
* ``"dds"``: the same topics as ROS 2 sees them (``rt/...``) through Cyclone DDS, or
  with ``controller=...`` std_msgs/Float64MultiArray on ``/<controller>/commands`` and
  feedback on ``/joint_states`` (the thesis' Gazebo set-up, §3.1.4);
* ``"ros2"``: the same through rclpy, where it is installed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.execution.core import validate_trajectory
from sloshlab.execution.endpoints import BACKENDS, open_endpoints, transport_module
from sloshlab.execution.streamer import (
    StreamConfig,
    Streamer,
    StreamResult,
    WallTimebase,
)

__all__ = ["BACKENDS", "PlayResult", "stream_joint_csv"]


@dataclass(slots=True)
class PlayResult:
    """What :func:`stream_joint_csv` did.

    Attributes
    ----------
    result : StreamResult
    q_start : ndarray, shape (6,)
        The measured configuration the stream started from [rad].
    n_feedback : int
        Joint states received.
    duration : float
        Duration of the file's trajectory [s].
    follow_error : str or None
        Why the arm did not follow although every sample was sent (``goal_time``
        after the last sample it was not at rest within ``goal_tolerance`` of it, or
        the driver raised an alarm); None when it followed or the stream stopped early.
    final_error : ndarray, shape (6,), or None
        Final |measured - commanded| per joint [rad].
    alarms : tuple of str
        Driver alarms received while streaming (driver mode, ROS 1 and DDS).
    """

    result: StreamResult
    q_start: NDArray[np.float64]
    n_feedback: int
    duration: float = 0.0
    follow_error: str | None = None
    final_error: NDArray[np.float64] | None = None
    alarms: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the whole file was streamed and the arm followed it (no alarm)."""
        return self.result.ok and self.follow_error is None


def stream_joint_csv(
    path: str | Path,
    *,
    backend: str = "ros1",
    robot_name: str = "smartsix",
    command_topic: str | None = None,
    state_topic: str | None = None,
    controller: str | None = None,
    degrees: bool = False,
    stream_config: StreamConfig | None = None,
    start_tolerance: float | None = None,
    connect_timeout: float = 5.0,
    log_path: str | Path | None = None,
    q_offset: NDArray[np.float64] | None = None,
    unwrap: bool = False,
    role: str = "test",
    safety_factor: float | None = None,
    on_ready: Callable[[Streamer], None] | None = None,
    goal_tolerance: float = 0.01,
    goal_time: float = 0.6,
    alarm_topic: str | None = "comau_smart_six/alarms",
) -> PlayResult:
    """Stream a joint CSV (``t,q1..q6`` or ``q1..q6`` [rad]) to the robot.

    Parameters
    ----------
    path : str or Path
    backend : {"ros1", "dds", "ros2"}
    robot_name : str
    command_topic, state_topic : str, optional
        Override the topics (defaults in the module docstring).
    controller : str, optional
        Stream std_msgs/Float64MultiArray to ``/<controller>/commands`` instead.
    degrees : bool
        The driver topics carry degrees (the lab's old driver).
    stream_config : StreamConfig, optional
        Overrun policy (default: stop safely), watchdog, ...
    start_tolerance : float, optional
        [rad]; default 0.1 deg.
    connect_timeout : float
        How long to wait for the joint state and for the receiver [s].
    log_path : str or Path, optional
        Write an MCAP experiment log (:mod:`sloshlab.execution.log`).
    q_offset : array-like, shape (6,), optional
        Passed to :func:`~sloshlab.trajectory.io.read_joint_csv`.
    unwrap : bool
        Passed to :func:`~sloshlab.trajectory.io.read_joint_csv` (the lab's 2024 files).
    role, safety_factor
        The velocity rule (:func:`sloshlab.robots.check_joint_trajectory`): a played
        file is a test motion by default (warning above v_max/2, refused above
        ``v_max / safety_factor``, default 1).
    on_ready : callable, optional
        Called with the :class:`Streamer` just before it runs (e.g. to cancel it).
    goal_tolerance : float
        Largest final |measured - commanded| of any joint for success [rad] (default
        0.01 rad = 0.57 deg).
    goal_time : float
        How long after the last sample the arm may take to get there [s] (0.6 s, the
        Comau driver's goal_time).
    alarm_topic : str or None
        Driver mode (ROS 1, and DDS where the simulated driver publishes them
        transient-local): std_msgs/String alarms of the driver; any alarm during the
        stream aborts it (the driver is braking) and fails the run.

    Raises
    ------
    DataFileError, ExecutionError, RosError, ConfigError
    """
    from sloshlab.robots import get_robot
    from sloshlab.trajectory.io import read_joint_csv

    if not (math.isfinite(goal_tolerance) and 0 < goal_tolerance <= math.pi):
        msg = f"goal_tolerance must be an angle in (0, pi] rad, got {goal_tolerance!r}"
        raise ConfigError(msg)
    if not (math.isfinite(goal_time) and goal_time >= 0):
        msg = f"goal_time must be a finite time >= 0 s, got {goal_time!r}"
        raise ConfigError(msg)
    robot = get_robot(robot_name)
    traj_in = read_joint_csv(path, q_offset=q_offset, unwrap=unwrap, robot=robot)
    sink, source, health, closers = open_endpoints(
        transport_module(backend),
        joint_names=tuple(robot.joint_names),
        command_topic=command_topic,
        state_topic=state_topic,
        controller=controller,
        degrees=degrees,
    )
    log = None
    alarms: list[tuple[float, str]] = []
    if backend == "ros1" and controller is None and alarm_topic:
        from sloshlab.execution.ros1_msgs import import_rospy

        rospy = import_rospy()
        from std_msgs.msg import String

        alarm_sub = rospy.Subscriber(
            alarm_topic,
            String,
            lambda m: alarms.append((time.monotonic(), str(m.data))),
        )

        class _Unsub:
            def close(self) -> None:
                alarm_sub.unregister()

        closers.append(_Unsub())
    elif backend == "dds" and controller is None and alarm_topic:
        from sloshlab.execution import dds

        closers.append(
            dds.StringSubscriber(
                alarm_topic, callback=lambda text, rx: alarms.append((rx, text))
            )
        )
    try:
        state = source.wait_for_state(connect_timeout)
        q_now = state.ordered(robot.joint_names)
        kwargs: dict[str, Any] = {}
        if start_tolerance is not None:
            kwargs["start_tolerance"] = start_tolerance
        traj = validate_trajectory(
            robot,
            traj_in.t,
            traj_in.q,
            q_current=q_now,
            source=str(path),
            role=role,
            safety_factor=safety_factor,
            **kwargs,
        )
        on_cycle = None
        if log_path is not None:
            # open the log (file, schemas, compressor) before the receiver wait, so the
            # first deadline does not pay for it
            from sloshlab.execution.log import ExperimentLog

            log = ExperimentLog(log_path, joint_names=robot.joint_names).open()
            on_cycle = log.cycle_recorder(traj.dt)
            log.warm_up(q_now)
            source.callback = log.write_state
        sink.wait_for_subscribers(1, connect_timeout)
        time.sleep(0.05)  # let a fresh connection settle before the first sample
        t_start = time.monotonic()

        def alarm_health() -> str | None:
            new = [a for t_a, a in alarms if t_a >= t_start]
            return f"driver alarm: {new[0]}" if new else None

        def combined_health() -> str | None:
            return (health() if health is not None else None) or alarm_health()

        st = Streamer(
            traj,
            sink,
            robot,
            source=source,
            config=stream_config,
            health=combined_health,
            on_cycle=on_cycle,
        )
        if on_ready is not None:
            on_ready(st)
        res = st.run()
        follow_error, final_error = None, None
        if res.ok:
            follow_error, final_error = _check_followed(
                source,
                robot,
                res.final_q,
                goal_tolerance,
                goal_time,
                (stream_config or StreamConfig()).watchdog_timeout,
            )
        seen = tuple(a for t_a, a in alarms if t_a >= t_start)
        if seen and follow_error is None and res.ok:
            follow_error = f"the driver raised an alarm: {seen[0]}"
        if log is not None:
            log.write_stats(res, st.stats.values, traj.dt)
        return PlayResult(
            result=res,
            q_start=q_now,
            n_feedback=int(getattr(source, "count", 0)),
            duration=float(traj.duration),
            follow_error=follow_error,
            final_error=final_error,
            alarms=seen,
        )
    finally:
        if log is not None:
            source.callback = None
            log.close()
        for c in closers:
            c.close()


def _check_followed(
    source: Any,
    robot: Any,
    q_final: NDArray[np.float64],
    tolerance: float,
    goal_time: float,
    max_age: float | None,
) -> tuple[str | None, NDArray[np.float64] | None]:
    """Wait up to ``goal_time`` [s] for the measured arm to come to rest at ``q_final``.

    The same rule as an action goal's end (:func:`~sloshlab.execution.goal.wait_settled`):
    within ``tolerance`` [rad] on every joint and slower than the stopped-velocity
    tolerance, so an arm still moving through the last command is not reported there.
    """
    from sloshlab.execution.goal import wait_settled
    from sloshlab.execution.jtc import STOPPED_VELOCITY_TOLERANCE

    names = tuple(robot.joint_names)
    problem, err = wait_settled(
        source,
        names,
        np.asarray(q_final, dtype=np.float64),
        np.full(len(names), float(tolerance)),
        np.full(len(names), STOPPED_VELOCITY_TOLERANCE),
        goal_time,
        WallTimebase(),
        max_age,
    )
    if problem is None:
        return None, err
    return f"the arm did not follow: {problem}", err
