"""The simulated driver as a node, over ROS 1 or Cyclone DDS (ROS 2 wire protocol).

``run_driver_node`` connects :class:`~sloshlab.execution.driver.SimulatedDriver` to a
transport and runs it at 500 Hz on an absolute-deadline schedule:

* driver mode (default): commands are sensor_msgs/JointState on
  ``/comau_smart_six/joint_command``; states go to ``/comau_smart_six/joint_states``;
* controller mode (``controller=NAME``): commands are std_msgs/Float64MultiArray on
  ``/NAME/commands`` and states go to ``/joint_states`` -- the ForwardCommandController
  and joint_state_broadcaster pair of the thesis' Gazebo set-up (§3.1.4).

Alarms go to ``alarm_topic`` (std_msgs/String, latched: on DDS transient-local) and to
the log.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, ExecutionError
from sloshlab.execution.core import (
    DRIVER_COMMAND_TOPIC,
    DRIVER_STATE_TOPIC,
    JOINT_STATES_TOPIC,
    JointState,
    controller_commands_topic,
)
from sloshlab.execution.driver import DriverConfig, SimulatedDriver
from sloshlab.execution.streamer import DeadlineScheduler

__all__ = ["run_driver_node"]


def run_driver_node(
    robot_name: str = "smartsix",
    *,
    backend: str = "ros1",
    q0: NDArray[np.float64] | None = None,
    controller: str | None = None,
    command_topic: str | None = None,
    state_topic: str | None = None,
    alarm_topic: str = "comau_smart_six/alarms",
    degrees: bool = False,
    config: DriverConfig | None = None,
    duration: float | None = None,
    stop: threading.Event | None = None,
    node_name: str = "comau_smart_six_driver",
) -> SimulatedDriver:
    """Run the simulated driver until ``stop`` is set, ``duration`` [s] passes or Ctrl-C.

    Returns the driver (its ``alarms``, ``fault`` and ``n_commands`` tell what happened).
    """
    from sloshlab.robots import get_robot

    if backend not in ("ros1", "dds"):
        msg = f"driver backend must be 'ros1' or 'dds', got {backend!r}"
        raise ConfigError(msg)
    robot = get_robot(robot_name)
    cfg = config or DriverConfig()
    start = np.asarray(
        robot.start_configurations.get("matrix2024", robot.home) if q0 is None else q0,
        dtype=np.float64,
    )
    drv = SimulatedDriver(robot, start, cfg)
    if controller is not None:
        cmd_topic = command_topic or controller_commands_topic(controller)
        st_topic = state_topic or JOINT_STATES_TOPIC
    else:
        cmd_topic = command_topic or DRIVER_COMMAND_TOPIC
        st_topic = state_topic or DRIVER_STATE_TOPIC
    lock = threading.Lock()
    pending: list[NDArray[np.float64] | str] = []

    def push(item: NDArray[np.float64] | str) -> None:
        with lock:
            pending.append(item)

    def on_state_cmd(st: JointState) -> None:
        try:
            q = st.ordered(robot.joint_names) if st.name else st.position
        except ExecutionError as err:
            push(f"malformed command: {err}")
        else:
            push(np.array(q, dtype=np.float64))

    def on_array_cmd(q: NDArray[np.float64], _rx: float) -> None:
        if q.shape != (6,):
            push(f"malformed command: {q.shape[0]} values on {cmd_topic}, expected 6")
        else:
            push(q)

    resets = threading.Event()
    closers: list[object] = []
    alarm_pub = None
    if backend == "ros1":
        from sloshlab.execution import ros1 as tr
        from sloshlab.execution.ros1_msgs import import_rospy

        rospy = import_rospy()
        from std_msgs.msg import Empty, String

        tr.init_node(node_name, anonymous=False)
        alarm_pub = rospy.Publisher(alarm_topic, String, queue_size=10, latch=True)
        closers.append(rospy.Subscriber("~reset", Empty, lambda _m: resets.set()))

        def publish_alarm(text: str) -> None:
            assert alarm_pub is not None
            alarm_pub.publish(String(data=text))
            rospy.logwarn("driver alarm: %s", text)
    else:
        from sloshlab.execution import dds as tr  # type: ignore[no-redef]
        from sloshlab.execution.dds import StringPublisher

        dds_alarm_pub = StringPublisher(alarm_topic)
        closers.append(dds_alarm_pub)

        def publish_alarm(text: str) -> None:
            dds_alarm_pub.publish(text)
            print(f"driver alarm: {text}", file=sys.stderr, flush=True)

    sub: Any
    if controller is not None:
        sub = tr.CommandArraySubscriber(cmd_topic, callback=on_array_cmd)
    else:
        sub = tr.JointStateSubscriber(cmd_topic, callback=on_state_cmd, degrees=degrees)
    pub = tr.JointStatePublisher(
        st_topic, robot.joint_names, degrees=degrees and controller is None
    )
    from sloshlab._signals import stop_signals

    stop_evt = stop if stop is not None else threading.Event()
    sched = DeadlineScheduler(cfg.dt)
    n_alarms = 0
    k = 0
    end = None if duration is None else time.monotonic() + duration

    def cycle(q: NDArray[np.float64]) -> None:
        nonlocal n_alarms
        if drv.dead:  # injected crash: silence, as from a dead process
            return
        pub.publish(JointState(0.0, tuple(robot.joint_names), q, drv.v.copy()))
        while n_alarms < len(drv.alarms):
            publish_alarm(drv.alarms[n_alarms].text)
            n_alarms += 1

    # SIGINT / SIGTERM / SIGHUP (also when inherited ignored) end the loop; the arm then
    # brakes to rest at a_max while the states are still published
    with stop_signals(lambda _req: stop_evt.set()) as request:
        sched.start()
        try:
            while not stop_evt.is_set():
                if end is not None and time.monotonic() > end:
                    break
                if backend == "ros1" and rospy.is_shutdown():
                    break
                late = sched.wait(k)
                # this process was late (a loaded machine): simulate the cycles it missed,
                # feeding the commands that arrived meanwhile one per cycle, in order, as
                # a real-time driver would have received them (up to 0.1 s; a longer
                # stall of this simulator is given up)
                n_cycles = 1 + min(int(late / cfg.dt), 50)
                if late > cfg.dt:
                    sched.slip(late)
                k += 1
                with lock:
                    items = pending[:]
                    pending.clear()
                if resets.is_set():
                    resets.clear()
                    drv.reset()
                for item in items:
                    if isinstance(item, str) and not drv.fault:
                        drv._alarm(item)  # noqa: SLF001 - the driver's own alarm path
                arrays = [i for i in items if not isinstance(i, str)]
                # more commands than cycles (the transport delivered a batch): each still
                # gets its cycle, as in a real-time driver that read them as they came
                n_cycles = max(n_cycles, min(len(arrays), 50))
                arrays = arrays[len(arrays) - min(len(arrays), n_cycles) :]
                q = drv.q
                for i in range(n_cycles):
                    if i < len(arrays):
                        drv.command(arrays[i])
                    q = drv.step()
                cycle(q)
            # shutting down: brake to rest (bounded by the slowest joint's v / a_max)
            n_brake = 0
            while not drv.at_rest and n_brake < int(5.0 / cfg.dt):
                sched.wait(k)
                k += 1
                n_brake += 1
                cycle(drv.brake())
        except KeyboardInterrupt:  # a second stop signal: the user insists
            pass
        finally:
            drv.stop_reason = request.name or (
                "duration elapsed" if end is not None else "stopped"
            )
            sub.close()
            pub.close()
            if alarm_pub is not None:
                alarm_pub.unregister()
            for c in closers:  # rospy subscribers unregister, DDS writers close
                end_it = getattr(c, "unregister", None) or getattr(c, "close")  # noqa: B009
                end_it()
    return drv
