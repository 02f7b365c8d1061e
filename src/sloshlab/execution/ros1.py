"""ROS 1 transport (Debian's rospy): driver-topic endpoints and a master monitor.

Every endpoint wraps a real rospy publisher or subscriber. Radians are used on the
wire unless ``degrees=True`` (the lab's old driver took degrees); the conversion
happens here, at the edge. Subscribers use ``tcp_nodelay``; publishers reuse one
message object and keep a queue of 100, as measured in
``docs/notes/issue-7.md`` (500 Hz, no message lost).

Call :func:`init_node` once per process before creating endpoints.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import RosError
from sloshlab.execution.core import JointState, LatestJointState
from sloshlab.execution.ros1_msgs import import_rospy

__all__ = [
    "CommandArrayPublisher",
    "CommandArraySubscriber",
    "JointStatePublisher",
    "JointStateSubscriber",
    "MasterMonitor",
    "check_master",
    "init_node",
    "private_params",
    "resolve_name",
    "shutdown_node",
    "master_uri",
]

_DEG = math.pi / 180.0


def master_uri() -> str:
    """Return the ROS master URI this process uses (``ROS_MASTER_URI``)."""
    import os

    return os.environ.get("ROS_MASTER_URI", "http://localhost:11311")


def check_master(timeout: float = 1.0) -> None:
    """Raise :class:`RosError` unless the ROS master answers within ``timeout`` [s]."""
    import socket
    import xmlrpc.client

    uri = master_uri()
    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        reply: Any = xmlrpc.client.ServerProxy(uri).getPid("/sloshlab_probe")
        code = reply[0]
    except (OSError, xmlrpc.client.Error) as err:
        msg = (
            f"no ROS master at {uri} ({err}); start one with 'roscore' "
            f"(tests: scripts/services.sh) or set ROS_MASTER_URI"
        )
        raise RosError(msg) from err
    finally:
        socket.setdefaulttimeout(old)
    if code != 1:
        msg = f"the ROS master at {uri} answered getPid with code {code}"
        raise RosError(msg)


def init_node(
    name: str = "sloshlab", *, anonymous: bool = True, timeout: float = 2.0
) -> str:
    """Start this process' rospy node (once); return its full name.

    rospy resolves every relative topic name in the node's namespace and applies the
    remapping rules. It reads them from ``sys.argv`` (``from:=to``, ``__ns:=/c1``,
    ``__name:=n``: what roslaunch passes) and from the process' ROS arguments of
    :func:`sloshlab.execution.names.configure`, ROS 2 syntax included (``--ros-args -r
    __ns:=/c1``, which the ``sloshlab`` command line splits off).

    Raises
    ------
    RosError
        When no master answers at ``ROS_MASTER_URI`` within ``timeout`` [s].
    """
    rospy = import_rospy()
    if rospy.core.is_initialized():
        return str(rospy.get_name())
    check_master(timeout)
    from sloshlab.execution import names

    extra = names.current().ros1_argv()
    argv = [*sys.argv, *(t for t in extra if t not in sys.argv)]
    if any(t.startswith("__name:=") for t in argv):
        anonymous = False  # a name given on the command line is kept as given
    rospy.init_node(name, argv=argv, anonymous=anonymous, disable_signals=True)
    return str(rospy.get_name())


def resolve_name(name: str) -> str:
    """Resolve a ROS name as this process' node does (namespace, ``~``, remapping).

    Call after :func:`init_node`. E.g. ``joint_states`` of a node started with
    ``__ns:=/cell1`` is ``/cell1/joint_states``.
    """
    return str(import_rospy().resolve_name(name))


def private_params() -> dict[str, Any]:
    """Return this node's private parameters (``~name``) from the parameter server.

    Call after :func:`init_node`. Nested namespaces come back as nested dicts.
    """
    rospy = import_rospy()
    name = str(rospy.get_name())
    if not rospy.has_param(name):
        return {}
    value = rospy.get_param(name)
    if not isinstance(value, dict):
        msg = f"parameter {name} is a {type(value).__name__}, not the node's namespace"
        raise RosError(msg)
    return dict(value)


def shutdown_node(reason: str = "sloshlab exit", timeout: float = 1.0) -> bool:
    """Shut this process' rospy node down without waiting on rospy's idle threads.

    ``rospy.signal_shutdown`` first runs the pre-shutdown hooks (the node unregisters its
    topics and services from the master), then raises the shutdown flag, then joins its
    registration thread. That thread polls a condition every 0.5 s and the hooks notify
    it before the flag is up, so the join waits out one full poll; a 0.1 s sleep follows
    ("a hack for now" in rospy). Measured: 0.6 s idle, and that is also what rospy's own
    ``atexit`` handler costs every process that leaves its node running.

    This runs ``rospy.signal_shutdown`` in a daemon thread and returns as soon as the
    shutdown flag is up (the master has been told; nothing is left to do but that wait).
    The caller then exits: :func:`sloshlab.cli.main.main` ends the process right after.

    Parameters
    ----------
    reason : str
        Shutdown reason, for rospy's log.
    timeout : float
        How long to wait for the unregistration [s] (the master may be gone).

    Returns
    -------
    bool
        True when no node runs any more (none was started, or its shutdown is through
        the hooks), False when the timeout passed first.
    """
    rospy = sys.modules.get("rospy")
    if rospy is None or not rospy.core.is_initialized():
        return True
    if rospy.core.is_shutdown():
        return True
    threading.Thread(
        target=rospy.signal_shutdown,
        args=(reason,),
        name="sloshlab-rospy-shutdown",
        daemon=True,
    ).start()
    end = time.monotonic() + timeout
    while not rospy.core.is_shutdown():
        if time.monotonic() > end:
            return False
        time.sleep(0.002)
    return True


def open_master_monitor(node_name: str = "sloshlab_stream") -> MasterMonitor:
    """Start this process' node (once) and a master monitor for a streamer's health check.

    Used by :func:`sloshlab.execution.endpoints.open_endpoints`: on ROS 1 a lost master
    must stop the stream.
    """
    init_node(node_name)
    return MasterMonitor()


class MasterMonitor:
    """Background thread that polls the ROS master; :meth:`problem` is a health check.

    Pass ``monitor.problem`` as ``health`` to :class:`~sloshlab.execution.streamer.Streamer`:
    a lost master aborts the stream (which brings the robot to rest).
    """

    def __init__(self, period: float = 0.2, timeout: float = 0.5) -> None:
        self._problem: str | None = None
        self._stop = threading.Event()
        self._period = period
        self._timeout = timeout
        self._thread = threading.Thread(
            target=self._loop, name="sloshlab-master-monitor", daemon=True
        )
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(self._period):
            try:
                check_master(self._timeout)
            except RosError as err:
                self._problem = f"ROS master lost: {err}"

    def problem(self) -> str | None:
        """None while the master answers, else the reason."""
        return self._problem

    def close(self) -> None:
        """Stop the thread."""
        self._stop.set()
        self._thread.join(timeout=2.0)


def _wait_connections(pub: Any, n: int, timeout: float, topic: str) -> None:
    end = time.monotonic() + timeout
    while pub.get_num_connections() < n:
        if time.monotonic() > end:
            msg = f"no subscriber connected to {topic} within {timeout:g} s (is the driver running?)"
            raise RosError(msg)
        time.sleep(0.01)


class JointStatePublisher:
    """Publish sensor_msgs/JointState; a :class:`~sloshlab.execution.core.JointCommandSink`.

    Parameters
    ----------
    topic : str
        E.g. ``/comau_smart_six/joint_command``.
    joint_names : sequence of str
    degrees : bool, optional
        Send degrees instead of radians (the lab's old driver).
    queue_size : int, optional
    latch : bool, optional
    """

    def __init__(
        self,
        topic: str,
        joint_names: Sequence[str],
        *,
        degrees: bool = False,
        queue_size: int = 100,
        latch: bool = False,
    ) -> None:
        rospy = import_rospy()
        from sensor_msgs.msg import JointState as RosJointState

        self._rospy = rospy
        self.topic = str(rospy.resolve_name(topic))  # in the namespace, remapped
        self.joint_names = list(joint_names)
        self.scale = 1.0 / _DEG if degrees else 1.0
        self._pub = rospy.Publisher(
            topic, RosJointState, queue_size=queue_size, latch=latch
        )
        self._msg = RosJointState()
        self._msg.name = self.joint_names

    def wait_for_subscribers(self, n: int = 1, timeout: float = 5.0) -> None:
        """Block until ``n`` subscribers are connected (raise RosError after ``timeout``)."""
        _wait_connections(self._pub, n, timeout, self.topic)

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish position ``q`` [rad] (header stamp: now)."""
        m = self._msg
        m.header.stamp = self._rospy.Time.now()
        m.position = [float(x) * self.scale for x in q]
        m.velocity = (
            [] if velocity is None else [float(x) * self.scale for x in velocity]
        )
        m.effort = []
        self._pub.publish(m)

    def publish(self, state: JointState) -> None:
        """Publish a full joint state (simulators: ``/joint_states``)."""
        m = self._msg
        m.header.stamp = (
            self._rospy.Time.from_sec(state.stamp)
            if state.stamp > 0
            else self._rospy.Time.now()
        )
        m.name = list(state.name) or self.joint_names
        m.position = [float(x) * self.scale for x in state.position]
        m.velocity = [float(x) * self.scale for x in state.velocity]
        m.effort = [float(x) for x in state.effort]
        self._pub.publish(m)
        m.name = self.joint_names

    def close(self) -> None:
        """Unregister the publisher."""
        self._pub.unregister()


class JointStateSubscriber:
    """Subscribe to sensor_msgs/JointState; a :class:`~sloshlab.execution.core.JointStateSource`.

    Parameters
    ----------
    topic : str
    callback : callable, optional
        ``callback(state: JointState)`` in rospy's thread for every message.
    degrees : bool, optional
        The topic carries degrees (converted to radians here).
    """

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[JointState], None] | None = None,
        degrees: bool = False,
    ) -> None:
        rospy = import_rospy()
        from sensor_msgs.msg import JointState as RosJointState

        self.topic = str(rospy.resolve_name(topic))  # in the namespace, remapped
        self.scale = _DEG if degrees else 1.0
        #: called as ``callback(state)`` for every message (may be set after creation)
        self.callback = callback
        self._state = LatestJointState(
            f"sensor_msgs/JointState on {self.topic}", "is the publisher running?"
        )
        self.count = 0
        self._sub = rospy.Subscriber(
            topic, RosJointState, self._on_msg, tcp_nodelay=True, queue_size=100
        )

    def _on_msg(self, m: Any) -> None:
        st = JointState(
            stamp=m.header.stamp.to_sec(),
            name=tuple(m.name),
            position=np.array(m.position, dtype=np.float64) * self.scale,
            velocity=np.array(m.velocity, dtype=np.float64) * self.scale,
            effort=np.array(m.effort, dtype=np.float64),
            received=time.monotonic(),
            seq=int(m.header.seq),
        )
        self.count += 1
        self._state.put(st)
        cb = self.callback
        if cb is not None:
            cb(st)

    def latest(self) -> JointState | None:
        """Return the newest state, or None."""
        return self._state.latest()

    def wait_for_state(self, timeout: float) -> JointState:
        """Block until a state arrives (RosError after ``timeout`` [s])."""
        return self._state.wait(timeout)

    def close(self) -> None:
        """Unregister the subscriber."""
        self._sub.unregister()


class CommandArrayPublisher:
    """Publish std_msgs/Float64MultiArray to ``<controller>/commands``; a JointCommandSink."""

    def __init__(self, topic: str, *, queue_size: int = 100) -> None:
        rospy = import_rospy()
        from std_msgs.msg import Float64MultiArray

        self.topic = str(rospy.resolve_name(topic))  # in the namespace, remapped
        self._pub = rospy.Publisher(topic, Float64MultiArray, queue_size=queue_size)
        self._msg = Float64MultiArray()

    def wait_for_subscribers(self, n: int = 1, timeout: float = 5.0) -> None:
        """Block until ``n`` subscribers are connected."""
        _wait_connections(self._pub, n, timeout, self.topic)

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish ``q`` [rad] as the array's data."""
        self._msg.data = [float(x) for x in q]
        self._pub.publish(self._msg)

    def close(self) -> None:
        """Unregister the publisher."""
        self._pub.unregister()


class CommandArraySubscriber:
    """Subscribe to std_msgs/Float64MultiArray commands (a simulator's controller input).

    Parameters
    ----------
    topic : str
    callback : callable, optional
        ``callback(q, received)`` with ``q`` ndarray [rad] and ``time.monotonic()``.
    """

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[NDArray[np.float64], float], None] | None = None,
    ) -> None:
        rospy = import_rospy()
        from std_msgs.msg import Float64MultiArray

        self.topic = str(rospy.resolve_name(topic))  # in the namespace, remapped
        self._callback = callback
        self._latest: tuple[NDArray[np.float64], float] | None = None
        self.count = 0
        self._sub = rospy.Subscriber(
            topic, Float64MultiArray, self._on_msg, tcp_nodelay=True, queue_size=100
        )

    def _on_msg(self, m: Any) -> None:
        q = np.array(m.data, dtype=np.float64)
        rx = time.monotonic()
        self._latest = (q, rx)
        self.count += 1
        if self._callback is not None:
            self._callback(q, rx)

    def latest_command(self) -> tuple[NDArray[np.float64], float] | None:
        """``(q, received)`` of the newest command, or None."""
        return self._latest

    def close(self) -> None:
        """Unregister the subscriber."""
        self._sub.unregister()
