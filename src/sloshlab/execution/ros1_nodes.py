"""ROS 1 nodes: the simulated driver, the CSV player and the two action servers.

Each ``run_*`` function is what one ``sloshlab`` subcommand (and one node of the catkin
package in ``ros/sloshlab_ros``) runs. The logic lives in the transport-independent
core (:mod:`.streamer`, :mod:`.driver`, :mod:`.jtc`, :mod:`.ee_action`); these
functions only connect it to rospy and actionlib.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ExecutionError, RosError
from sloshlab.execution.core import DRIVER_COMMAND_TOPIC, DRIVER_STATE_TOPIC, JointState
from sloshlab.execution.driver import DriverConfig, SimulatedDriver
from sloshlab.execution.streamer import DeadlineScheduler

__all__ = ["run_driver_node"]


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
    except KeyboardInterrupt:  # Ctrl-C / SIGINT from roslaunch: a normal shutdown
        pass
    finally:
        sub.close()
        pub.close()
        alarm_pub.unregister()
        reset_sub.unregister()
    return drv


def _require_actionlib() -> Any:
    from sloshlab.execution.ros1_msgs import import_rospy

    import_rospy()
    try:
        import actionlib
    except ImportError as err:
        msg = "actionlib is missing; apt-get install python3-actionlib python3-actionlib-msgs"
        raise RosError(msg) from err
    return actionlib
