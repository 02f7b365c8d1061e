"""ROS 2 wire-compatible publish/subscribe through Cyclone DDS (PyPI ``cyclonedds``).

Without rclpy, sloshlab still speaks to ROS 2 nodes on their wire protocol: a ROS 2 topic
``/joint_states`` is the DDS topic ``rt/joint_states`` with the type name
``sensor_msgs::msg::dds_::JointState_``, and the samples are XCDR1 little-endian (CDR_LE,
encapsulation ``00 01 00 00``), exactly what rmw_cyclonedds_cpp sends. The bytes are
checked against rosbags' serializer in the tests.

QoS (:func:`stream_qos`): reliable and volatile as ROS 2's default profile, but with a
history that cannot drop a command a 500 Hz stream sends: readers keep *all* samples until
the listener takes them (a keep-last-10 reader history overwrites the oldest untaken
sample once ten wait, e.g. while a loaded process' listener waits for the GIL); writers
keep the last :data:`WRITER_DEPTH` (1 s at 500 Hz). History is not a requested-offered
QoS, so ROS 2 peers with their default profile still match.

The participant is created once per process (domain ``ROS_DOMAIN_ID``, default 0). When
``CYCLONEDDS_URI`` is unset, a loopback-only configuration (:func:`loopback_config`:
interface ``lo``, no multicast, unicast peer 127.0.0.1) is used, so nothing leaves the
machine unless the user configures it.
"""

from __future__ import annotations

import abc
import math
import os
import threading
import time
from collections.abc import Callable, Sequence
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import RosError
from sloshlab.execution.core import JointState, LatestJointState

__all__ = [
    "CommandArrayPublisher",
    "CommandArraySubscriber",
    "JointStatePublisher",
    "JointStateSubscriber",
    "StringPublisher",
    "StringSubscriber",
    "dds_topic_name",
    "latched_qos",
    "loopback_config",
    "participant",
    "stream_qos",
    "types",
]

_DEG = math.pi / 180.0


def loopback_config() -> str:
    """Cyclone DDS XML that keeps all traffic on 127.0.0.1 (unicast discovery)."""
    return (
        '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any"><General>'
        '<Interfaces><NetworkInterface name="lo"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General><Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
    )


def dds_topic_name(topic: str) -> str:
    """ROS 2 topic -> DDS topic: ``/a/b`` -> ``rt/a/b``.

    A relative name is resolved in the process' namespace and remapped first
    (:func:`sloshlab.execution.names.resolve`: ``--ros-args -r __ns:=/c1`` makes
    ``joint_states`` the DDS topic ``rt/c1/joint_states``).

    >>> dds_topic_name("/comau_smartsix5_position_controller/commands")
    'rt/comau_smartsix5_position_controller/commands'
    """
    from sloshlab.execution import names

    name = topic.strip()
    if not name or name == "/":
        msg = f"invalid topic name {topic!r}"
        raise RosError(msg)
    return names.dds_topic(name)


@cache
def types() -> SimpleNamespace:
    """Return the IDL types (``Time_``, ``Header_``, ``JointState_``, ``Float64MultiArray_`` ...)."""
    require("cyclonedds", extra="ros", purpose="sloshlab.execution.dds")
    from sloshlab.execution import _dds_types as m

    return SimpleNamespace(**{name: getattr(m, name) for name in m.__all__})


_PARTICIPANT: Any = None
_PLOCK = threading.Lock()


def participant() -> Any:
    """Return this process' DomainParticipant (created on first use)."""
    global _PARTICIPANT
    with _PLOCK:
        if _PARTICIPANT is None:
            require("cyclonedds", extra="ros", purpose="sloshlab.execution.dds")
            from cyclonedds.domain import DomainParticipant

            os.environ.setdefault("CYCLONEDDS_URI", loopback_config())
            try:
                domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
            except ValueError as err:
                msg = f"ROS_DOMAIN_ID must be an integer, got {os.environ['ROS_DOMAIN_ID']!r}"
                raise RosError(msg) from err
            try:
                _PARTICIPANT = DomainParticipant(domain)
            except Exception as err:
                msg = (
                    f"cannot create a Cyclone DDS participant on domain {domain}: {err}"
                )
                raise RosError(msg) from err
        return _PARTICIPANT


#: Writer history of the stream topics: 1 s at 500 Hz, longer than any reader stall a
#: stream survives (watchdog 0.1 s, goal time 0.6 s), and small enough (about 150 kB of
#: JointState samples) to stay below Cyclone's writer-cache high watermark (500 kB), so a
#: write never blocks the stream loop on a slow reader.
WRITER_DEPTH = 500


def stream_qos(role: str = "reader") -> Any:
    """Return the QoS of the joint-state and command topics for a ``role`` endpoint.

    Parameters
    ----------
    role : {"reader", "writer", "topic"}
        Readers keep all samples until taken (none is overwritten while the listener
        waits); writers and topics keep the last :data:`WRITER_DEPTH` samples.

    Returns
    -------
    cyclonedds.core.Qos
        Reliable (writes block at most 100 ms), volatile.
    """
    from cyclonedds.core import Policy, Qos
    from cyclonedds.util import duration

    history = (
        Policy.History.KeepAll
        if role == "reader"
        else Policy.History.KeepLast(WRITER_DEPTH)
    )
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
        history,
        Policy.Durability.Volatile,
    )


def _qos() -> Any:
    return stream_qos("topic")


def _time(stamp: float) -> Any:
    T = types()
    sec = math.floor(stamp)
    nsec = int(round((stamp - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return T.Time_(sec=int(sec), nanosec=nsec)


def joint_state_sample(
    state: JointState, *, scale: float = 1.0, frame_id: str = ""
) -> Any:
    """Return a ``JointState_`` sample from a :class:`~sloshlab.execution.core.JointState`."""
    T = types()
    return T.JointState_(
        header=T.Header_(stamp=_time(state.stamp), frame_id=frame_id),
        name=list(state.name),
        position=[float(x) * scale for x in state.position],
        velocity=[float(x) * scale for x in state.velocity],
        effort=[float(x) for x in state.effort],
    )


class _Writer:
    def __init__(self, topic: str, idl_type: Any) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        self.topic = topic
        dp = participant()
        self._topic: Any = Topic(dp, dds_topic_name(topic), idl_type, qos=_qos())
        self._writer: Any = DataWriter(dp, self._topic, qos=stream_qos("writer"))

    def wait_for_subscribers(self, n: int = 1, timeout: float = 5.0) -> None:
        """Block until ``n`` readers are matched (RosError after ``timeout`` [s])."""
        end = time.monotonic() + timeout
        while len(self._writer.get_matched_subscriptions()) < n:
            if time.monotonic() > end:
                msg = f"no DDS reader matched {dds_topic_name(self.topic)} within {timeout:g} s"
                raise RosError(msg)
            time.sleep(0.01)

    def close(self) -> None:
        """Delete the writer (the participant stays for the process)."""
        self._writer = None
        self._topic = None


class JointStatePublisher(_Writer):
    """Publish ``sensor_msgs/msg/JointState`` on ``rt/<topic>``; a JointCommandSink.

    Parameters
    ----------
    topic : str
        ROS 2 topic, e.g. ``/joint_states``.
    joint_names : sequence of str
    degrees : bool, optional
        Send degrees (the lab's old driver convention).
    """

    def __init__(
        self, topic: str, joint_names: Sequence[str], *, degrees: bool = False
    ) -> None:
        super().__init__(topic, types().JointState_)
        self.joint_names = tuple(joint_names)
        self.scale = 1.0 / _DEG if degrees else 1.0

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish position ``q`` [rad], header stamp = wall clock now."""
        vel = np.zeros(0) if velocity is None else np.asarray(velocity)
        self._writer.write(
            joint_state_sample(
                JointState(time.time(), self.joint_names, q, vel), scale=self.scale
            )
        )

    def publish(self, state: JointState) -> None:
        """Publish a full joint state (``stamp`` 0 means now)."""
        if state.stamp <= 0:
            state = JointState(
                time.time(),
                state.name or self.joint_names,
                state.position,
                state.velocity,
                state.effort,
            )
        self._writer.write(joint_state_sample(state, scale=self.scale))


class CommandArrayPublisher(_Writer):
    """Publish ``std_msgs/msg/Float64MultiArray`` (a ForwardCommandController's input)."""

    def __init__(self, topic: str) -> None:
        super().__init__(topic, types().Float64MultiArray_)
        self._T = types()

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish ``q`` [rad] as the array's data (empty layout, as ros2 topic pub does)."""
        self._writer.write(self._T.Float64MultiArray_(data=[float(x) for x in q]))


class _Reader(abc.ABC):
    def __init__(self, topic: str, idl_type: Any, qos: Any = None) -> None:
        from cyclonedds.core import Listener
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.topic = topic
        self.count = 0
        self._closed = False  # before the reader exists: its listener may fire at once
        dp = participant()
        self._topic: Any = Topic(dp, dds_topic_name(topic), idl_type, qos=qos or _qos())
        listener = Listener(on_data_available=self._on_data)  # type: ignore[no-untyped-call]
        self._reader: Any = DataReader(
            dp, self._topic, qos=qos or stream_qos("reader"), listener=listener
        )

    def _on_data(self, reader: Any) -> None:
        if self._closed:
            return
        reader = reader if reader is not None else getattr(self, "_reader", None)
        if reader is None:  # still being created (historical data): taken after
            return
        from cyclonedds.internal import InvalidSample

        rx = time.monotonic()
        while True:  # until empty: a keep-all history may hold more than one batch
            samples = reader.take(N=256)
            if not samples:
                return
            for sample in samples:
                if isinstance(
                    sample, InvalidSample
                ):  # a writer went away (dispose/unregister)
                    continue
                self.count += 1
                self._handle(sample, rx)

    @abc.abstractmethod
    def _handle(self, sample: Any, rx: float) -> None:
        """Take one received sample (``rx``: ``time.monotonic()`` at reception [s])."""

    def close(self) -> None:
        """Stop delivering samples."""
        self._closed = True
        if self._reader is not None:
            self._reader.set_listener(None)
        self._reader = None
        self._topic = None


class JointStateSubscriber(_Reader):
    """Subscribe to ``sensor_msgs/msg/JointState`` on ``rt/<topic>``; a JointStateSource.

    Parameters
    ----------
    topic : str
    callback : callable, optional
        ``callback(state)`` in Cyclone's listener thread.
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
        self.callback = callback
        self.scale = _DEG if degrees else 1.0
        self._state = LatestJointState(
            f"sensor_msgs/msg/JointState on {dds_topic_name(topic)}",
            f"is the publisher running on ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}?",
        )
        self._seq = 0
        super().__init__(topic, types().JointState_)

    def _handle(self, s: Any, rx: float) -> None:
        self._seq += 1
        st = JointState(
            stamp=s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec,
            name=tuple(s.name),
            position=np.array(s.position, dtype=np.float64) * self.scale,
            velocity=np.array(s.velocity, dtype=np.float64) * self.scale,
            effort=np.array(s.effort, dtype=np.float64),
            received=rx,
            seq=self._seq,
        )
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


class CommandArraySubscriber(_Reader):
    """Subscribe to ``std_msgs/msg/Float64MultiArray`` commands (a simulator's input).

    Parameters
    ----------
    topic : str
    callback : callable, optional
        ``callback(q, received)``.
    """

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[NDArray[np.float64], float], None] | None = None,
    ) -> None:
        self.callback = callback
        self._latest: tuple[NDArray[np.float64], float] | None = None
        super().__init__(topic, types().Float64MultiArray_)

    def _handle(self, s: Any, rx: float) -> None:
        q = np.array(s.data, dtype=np.float64)
        self._latest = (q, rx)
        cb = self.callback
        if cb is not None:
            cb(q, rx)

    def latest_command(self) -> tuple[NDArray[np.float64], float] | None:
        """``(q, received)`` of the newest command, or None."""
        return self._latest


@cache
def _string_type() -> Any:
    """``std_msgs/msg/String`` as rmw_cyclonedds names it (one unbounded string)."""
    require("cyclonedds", extra="ros", purpose="sloshlab.execution.dds")
    from cyclonedds.idl import make_idl_struct

    return make_idl_struct("String_", "std_msgs::msg::dds_::String_", {"data": str})


def latched_qos() -> Any:
    """Return ROS 2's "latched" QoS: reliable, transient-local, keep-last 10.

    A reader that joins later still receives the last ten messages (as a ROS 1 latched
    topic), e.g. a driver's alarms raised before ``stream`` subscribed.
    """
    from cyclonedds.core import Policy, Qos
    from cyclonedds.util import duration

    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
        Policy.History.KeepLast(10),
        Policy.Durability.TransientLocal,
    )


class StringPublisher:
    """Publish ``std_msgs/msg/String`` on ``rt/<topic>`` with :func:`latched_qos`.

    Parameters
    ----------
    topic : str
        ROS 2 topic, e.g. ``/comau_smart_six/alarms``.
    """

    def __init__(self, topic: str) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        self.topic = topic
        dp = participant()
        self._topic: Any = Topic(
            dp, dds_topic_name(topic), _string_type(), qos=latched_qos()
        )
        self._writer: Any = DataWriter(dp, self._topic, qos=latched_qos())

    def publish(self, text: str) -> None:
        """Publish one message."""
        self._writer.write(_string_type()(data=str(text)))

    def close(self) -> None:
        """Delete the writer."""
        self._writer = None
        self._topic = None


class StringSubscriber(_Reader):
    """Subscribe to ``std_msgs/msg/String`` on ``rt/<topic>`` (:func:`latched_qos`).

    Parameters
    ----------
    topic : str
    callback : callable, optional
        ``callback(text, received)`` in Cyclone's listener thread (``received``:
        ``time.monotonic()`` [s]).
    """

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[str, float], None] | None = None,
    ) -> None:
        self.callback = callback
        super().__init__(topic, _string_type(), latched_qos())
        # transient-local samples may arrive while the reader is being created, when
        # the listener cannot take them yet: take what is there now
        self._on_data(self._reader)

    def _handle(self, sample: Any, rx: float) -> None:
        cb = self.callback
        if cb is not None:
            cb(str(sample.data), rx)
