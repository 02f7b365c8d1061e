"""ROS 1 nodes: the simulated driver, the CSV player and the two action servers.

Each ``run_*`` function is what one ``sloshlab`` subcommand (and one node of the catkin
package in ``ros/sloshlab_ros``) runs. The logic lives in the transport-independent
core (:mod:`.streamer`, :mod:`.driver`, :mod:`.jtc`, :mod:`.ee_action`); these
functions only connect it to rospy and actionlib.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ExecutionError, RosError
from sloshlab.execution.core import (
    DRIVER_COMMAND_TOPIC,
    DRIVER_STATE_TOPIC,
    JointState,
    validate_trajectory,
)
from sloshlab.execution.driver import DriverConfig, SimulatedDriver
from sloshlab.execution.streamer import DeadlineScheduler, StreamConfig, Streamer, StreamResult

__all__ = ["PlayResult", "run_driver_node", "stream_joint_csv"]


def run_driver_node(
    robot_name: str = "smartsix",
    *,
    q0: NDArray[np.float64] | None = None,
    command_topic: str = DRIVER_COMMAND_TOPIC,
    state_topic: str = DRIVER_STATE_TOPIC,
    alarm_topic: str = "/comau_smart_six/alarms",
    degrees: bool = False,
    config: DriverConfig | None = None,
    duration: float | None = None,
    stop: threading.Event | None = None,
    node_name: str = "comau_smart_six_driver",
) -> SimulatedDriver:
    """Run the simulated C4G driver node until ``stop`` is set, ``duration`` passes or Ctrl-C.

    Subscribes to ``command_topic`` (sensor_msgs/JointState), publishes the measured
    joint states on ``state_topic`` every cycle and each alarm on ``alarm_topic``
    (std_msgs/String, latched). A std_msgs/Empty on ``~reset`` clears a fault.
    """
    from sloshlab.execution import ros1
    from sloshlab.robots import get_robot

    rospy = ros1.import_rospy()
    from std_msgs.msg import Empty, String

    robot = get_robot(robot_name)
    cfg = config or DriverConfig()
    start = np.asarray(robot.start_configurations.get("matrix2024", robot.home) if q0 is None else q0,
                       dtype=np.float64)
    drv = SimulatedDriver(robot, start, cfg)
    ros1.init_node(node_name, anonymous=False)
    lock = threading.Lock()
    pending: list[NDArray[np.float64] | str] = []

    def on_cmd(st: JointState) -> None:
        try:
            q = st.ordered(robot.joint_names) if st.name else st.position
        except ExecutionError as err:
            item: NDArray[np.float64] | str = f"malformed command: {err}"
        else:
            item = np.array(q, dtype=np.float64)
        with lock:
            pending.append(item)

    resets = threading.Event()
    sub = ros1.JointStateSubscriber(command_topic, callback=on_cmd, degrees=degrees)
    pub = ros1.JointStatePublisher(state_topic, robot.joint_names, degrees=degrees)
    alarm_pub = rospy.Publisher(alarm_topic, String, queue_size=10, latch=True)
    reset_sub = rospy.Subscriber("~reset", Empty, lambda _m: resets.set())
    sched = DeadlineScheduler(cfg.dt)
    sched.start()
    n_alarms = 0
    k = 0
    end = None if duration is None else time.monotonic() + duration
    try:
        while not rospy.is_shutdown() and not (stop is not None and stop.is_set()):
            if end is not None and time.monotonic() > end:
                break
            late = sched.wait(k)
            if late > cfg.dt:
                sched.slip(late)
            k += 1
            with lock:
                items = pending[:]
                pending.clear()
            if resets.is_set():
                resets.clear()
                drv.reset()
            # the newest valid command of this cycle; malformed ones raise an alarm
            for item in items:
                if isinstance(item, str):
                    if not drv.fault:
                        drv._alarm(item)  # noqa: SLF001 - the driver's own alarm path
            arrays = [i for i in items if not isinstance(i, str)]
            if arrays:
                drv.command(arrays[-1])
            q = drv.step()
            pub.publish(JointState(0.0, tuple(robot.joint_names), q, drv.v.copy()))
            while n_alarms < len(drv.alarms):
                text = drv.alarms[n_alarms].text
                alarm_pub.publish(String(data=text))
                rospy.logwarn("driver alarm: %s", text)
                n_alarms += 1
    finally:
        sub.close()
        pub.close()
        alarm_pub.unregister()
        reset_sub.unregister()
    return drv


@dataclass(slots=True)
class PlayResult:
    """What :func:`stream_joint_csv` did: the stream result and the start state."""

    result: StreamResult
    q_start: NDArray[np.float64]
    n_feedback: int


def stream_joint_csv(
    path: str | Path,
    *,
    robot_name: str = "smartsix",
    command_topic: str = DRIVER_COMMAND_TOPIC,
    state_topic: str = DRIVER_STATE_TOPIC,
    degrees: bool = False,
    stream_config: StreamConfig | None = None,
    start_tolerance: float | None = None,
    connect_timeout: float = 5.0,
    log_path: str | Path | None = None,
    q_offset: NDArray[np.float64] | None = None,
    on_ready: Callable[[Streamer], None] | None = None,
) -> PlayResult:
    """The thesis' CSV player: stream a joint CSV to the driver at 500 Hz over ROS 1.

    Reads the current state on ``state_topic``, refuses the file unless it starts there
    (and passes :func:`~sloshlab.execution.core.validate_trajectory`), waits for the
    driver to subscribe, then streams with a master monitor and the feedback watchdog.

    Raises
    ------
    DataFileError, ExecutionError, RosError
    """
    from sloshlab.execution import ros1
    from sloshlab.robots import get_robot
    from sloshlab.trajectory.io import read_joint_csv

    robot = get_robot(robot_name)
    traj_in = read_joint_csv(path, q_offset=q_offset)
    ros1.init_node("sloshlab_stream")
    sub = ros1.JointStateSubscriber(state_topic, degrees=degrees)
    pub = ros1.JointStatePublisher(command_topic, robot.joint_names, degrees=degrees)
    monitor = ros1.MasterMonitor()
    log = None
    try:
        state = sub.wait_for_state(connect_timeout)
        q_now = state.ordered(robot.joint_names)
        kwargs: dict[str, Any] = {}
        if start_tolerance is not None:
            kwargs["start_tolerance"] = start_tolerance
        traj = validate_trajectory(robot, traj_in.t, traj_in.q, q_current=q_now, source=str(path), **kwargs)
        pub.wait_for_subscribers(1, connect_timeout)
        time.sleep(0.05)  # let the new connection settle before the first sample
        on_cycle = None
        if log_path is not None:
            from sloshlab.execution.log import ExperimentLog

            log = ExperimentLog(log_path, joint_names=robot.joint_names)
            log.open()
            on_cycle = log.cycle_recorder(traj.dt)
        st = Streamer(traj, pub, robot, source=sub, config=stream_config, health=monitor.problem,
                      on_cycle=on_cycle)
        if on_ready is not None:
            on_ready(st)
        res = st.run()
        if log is not None:
            log.write_stats(res)
        return PlayResult(result=res, q_start=q_now, n_feedback=sub.count)
    finally:
        if log is not None:
            log.close()
        monitor.close()
        sub.close()
        pub.close()


def _require_actionlib() -> Any:
    from sloshlab.execution.ros1_msgs import import_rospy

    import_rospy()
    try:
        import actionlib
    except ImportError as err:
        msg = "actionlib is missing; apt-get install python3-actionlib python3-actionlib-msgs"
        raise RosError(msg) from err
    return actionlib
