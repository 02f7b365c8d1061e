"""ROS 2 actions on the wire, over Cyclone DDS, without rclpy.

A ROS 2 action ``/<name>`` of type ``<pkg>/action/<Act>`` is, as rmw_cyclonedds_cpp puts
it on DDS, three services and two topics (:func:`action_topics`):

==============  =============================================  ===============================================
piece           DDS topics                                     DDS type (``<pkg>::action::dds_::<Act>_...``)
==============  =============================================  ===============================================
send_goal       ``rq/<name>/_action/send_goalRequest`` and     ``<Act>_SendGoal_Request_`` {goal_id, goal} /
                ``rr/<name>/_action/send_goalReply``           ``<Act>_SendGoal_Response_`` {accepted, stamp}
get_result      ``rq/.../get_resultRequest``, ``rr/...Reply``  ``<Act>_GetResult_Request_`` {goal_id} /
                                                               ``<Act>_GetResult_Response_`` {status, result}
cancel_goal     ``rq/.../cancel_goalRequest``, ``rr/...Reply`` ``action_msgs::srv::dds_::CancelGoal_Request_``
                                                               / ``CancelGoal_Response_``
feedback        ``rt/<name>/_action/feedback``                 ``<Act>_FeedbackMessage_`` {goal_id, feedback}
status          ``rt/<name>/_action/status``                   ``action_msgs::msg::dds_::GoalStatusArray_``
==============  =============================================  ===============================================

Every service request and reply starts with rmw_cyclonedds' ``cdds_request_header_t``
``{uint64 guid; int64 seq}`` (16 bytes after the 4-byte CDR encapsulation, so the body
keeps its alignment); a client picks replies by its guid and matches them by seq, and the
server copies the header of the request into its reply. Request writers and readers carry
``clientid=...;`` / ``serviceid=...;`` in their user data, as rmw_cyclonedds does, so that
a ROS 2 client sees the server as available and a server can wait for the client's reply
reader before it answers. QoS (rcl_action defaults): services and feedback reliable,
volatile, keep-last 10; status reliable, transient-local, keep-last 1.

Types: ``control_msgs/action/FollowJointTrajectory`` in its Humble/Jazzy layout and
``sloshlab_interfaces/action/ExecuteEETrajectory``, parsed from the vendored
definitions with rosbags and built as Cyclone IDL structs
(:class:`~sloshlab.execution._dds_types.IdlFactory`); the tests compare every request,
reply, feedback and status sample byte for byte with rosbags' CDR.

The servers (:class:`FollowJointTrajectoryDdsServer`, :class:`EETrajectoryDdsServer`)
execute goals with the same core as the ROS 1 ones (:mod:`.jtc` / :mod:`.ee_action` to
accept or reject, :func:`~sloshlab.execution.goal.execute_goal` to stream over the DDS
joint endpoints and check path, goal and goal-time tolerances): a bad goal is rejected
(``accepted = false``), an accepted one goes ACCEPTED -> EXECUTING -> SUCCEEDED /
CANCELED / ABORTED with the result's control_msgs (or ExecuteEETrajectory) code, feedback
at ``feedback_rate``, a cancel (CANCELING) decelerates the arm along the path to rest,
and a new goal preempts the running one (brought to rest and aborted first). A ROS 2 action server forgets rejected goals; this one also keeps the
rejection's error code and text and answers ``get_result`` for a rejected goal with status
UNKNOWN and that result, which :class:`DdsActionClient` uses to report why.

Not done: the participant publishes no ``ros_discovery_info``, so it does not show in
``ros2 node list`` (its action shows in ``ros2 action list``); interop with
rmw_fastrtps is impossible by design (it frames requests differently).
"""

from __future__ import annotations

import abc
import contextlib
import logging
import math
import os
import queue
import re
import threading
import time
import uuid as uuidlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import ConfigError, RosError
from sloshlab.execution import ee_action, jtc
from sloshlab.execution.core import JointState
from sloshlab.execution.goal import EE_CODES, FJT_CODES, GoalCodes, execute_goal
from sloshlab.execution.streamer import StreamConfig, Streamer

__all__ = [
    "CANCEL_ERROR_NONE",
    "CANCEL_ERROR_REJECTED",
    "CANCEL_ERROR_UNKNOWN_GOAL_ID",
    "CANCEL_GOAL_TERMINATED",
    "DEFAULT_EE_ACTION",
    "DEFAULT_FJT_ACTION",
    "EE_ACTION_TYPE",
    "FJT_ACTION_TYPE",
    "STATUS_NAMES",
    "DdsActionClient",
    "DdsActionOutcome",
    "EETrajectoryDdsServer",
    "FollowJointTrajectoryDdsServer",
    "action_topics",
    "action_type_names",
    "ee_goal",
    "factory",
    "fjt_goal",
    "register_action",
    "ros1_compatible_api",
    "send_ee_goal",
    "send_fjt_goal",
    "typestore",
]

_log = logging.getLogger(__name__)

FJT_ACTION_TYPE = "control_msgs/action/FollowJointTrajectory"
EE_ACTION_TYPE = "sloshlab_interfaces/action/ExecuteEETrajectory"
DEFAULT_FJT_ACTION = "pos_joint_traj_controller/follow_joint_trajectory"
DEFAULT_EE_ACTION = "execute_ee_trajectory"

# action_msgs/msg/GoalStatus
STATUS_UNKNOWN, STATUS_ACCEPTED, STATUS_EXECUTING, STATUS_CANCELING = 0, 1, 2, 3
STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED = 4, 5, 6
STATUS_NAMES = {
    0: "UNKNOWN",
    1: "ACCEPTED",
    2: "EXECUTING",
    3: "CANCELING",
    4: "SUCCEEDED",
    5: "CANCELED",
    6: "ABORTED",
}
_TERMINAL = (STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED)
# action_msgs/srv/CancelGoal response codes
(
    CANCEL_ERROR_NONE,
    CANCEL_ERROR_REJECTED,
    CANCEL_ERROR_UNKNOWN_GOAL_ID,
    CANCEL_GOAL_TERMINATED,
) = 0, 1, 2, 3

_SERVICES = ("send_goal", "get_result", "cancel_goal")
# rosbags files service types under pkg/srv/msg/Name (see _dds_types.dds_type_name)
CANCEL_REQUEST_TYPE = "action_msgs/srv/msg/CancelGoal_Request"
CANCEL_RESPONSE_TYPE = "action_msgs/srv/msg/CancelGoal_Response"


# ------------------------------------------------------------------ names and types
def _validate_action_name(name: str) -> str:
    n = name.strip()
    if not n.startswith("/"):
        n = "/" + n
    if n == "/" or not re.fullmatch(r"(/[A-Za-z_][A-Za-z0-9_]*)+", n):
        msg = (
            f"invalid ROS 2 action name {name!r}: expected /segment[/segment...] of letters, "
            "digits and underscores, each segment not starting with a digit"
        )
        raise ConfigError(msg)
    from sloshlab.execution import names  # relative names: in the namespace, remapped

    return names.resolve(name.strip())


def action_topics(name: str) -> dict[str, tuple[str, ...]]:
    """DDS topic names of the action ``name`` as rmw_cyclonedds names them.

    Returns
    -------
    dict
        ``send_goal``, ``get_result``, ``cancel_goal`` -> ``(request topic, reply topic)``;
        ``feedback``, ``status`` -> ``(topic,)``.

    Examples
    --------
    >>> action_topics("/arm/follow_joint_trajectory")["send_goal"]
    ('rq/arm/follow_joint_trajectory/_action/send_goalRequest', 'rr/arm/follow_joint_trajectory/_action/send_goalReply')
    """
    base = _validate_action_name(name).lstrip("/") + "/_action/"
    out: dict[str, tuple[str, ...]] = {
        s: (f"rq/{base}{s}Request", f"rr/{base}{s}Reply") for s in _SERVICES
    }
    out["feedback"] = (f"rt/{base}feedback",)
    out["status"] = (f"rt/{base}status",)
    return out


def action_type_names(action_type: str) -> dict[str, str]:
    """ROS 2 type of each piece of an action (``send_goal_request``, ..., ``status``).

    >>> action_type_names("control_msgs/action/FollowJointTrajectory")["send_goal_request"]
    'control_msgs/action/FollowJointTrajectory_SendGoal_Request'
    """
    return {
        "goal": f"{action_type}_Goal",
        "result": f"{action_type}_Result",
        "feedback": f"{action_type}_Feedback",
        "send_goal_request": f"{action_type}_SendGoal_Request",
        "send_goal_response": f"{action_type}_SendGoal_Response",
        "get_result_request": f"{action_type}_GetResult_Request",
        "get_result_response": f"{action_type}_GetResult_Response",
        "cancel_goal_request": CANCEL_REQUEST_TYPE,
        "cancel_goal_response": CANCEL_RESPONSE_TYPE,
        "feedback_message": f"{action_type}_FeedbackMessage",
        "status": "action_msgs/msg/GoalStatusArray",
    }


def _definition(*parts: str) -> str:
    return resources.files("sloshlab.data").joinpath(*parts).read_text(encoding="utf-8")


def register_action(ts: Any, action_type: str, text: str) -> None:
    """Register an ``.action`` definition and the messages rosidl derives from it.

    Parameters
    ----------
    ts : rosbags.typesys.store.Typestore
    action_type : str
        ``pkg/action/Name``.
    text : str
        The ``.action`` text (goal, result and feedback separated by ``---`` lines).
    """
    from rosbags.typesys import get_types_from_msg

    sections = re.split(r"^---[ \t]*$", text, flags=re.MULTILINE)
    if len(sections) != 3:
        msg = f"{action_type}: an .action needs 3 sections separated by '---', got {len(sections)}"
        raise ConfigError(msg)
    names = action_type_names(action_type)
    types: dict[str, Any] = {}
    for key, sec in zip(("goal", "result", "feedback"), sections, strict=True):
        types.update(get_types_from_msg(sec, names[key]))
    derived = {
        "send_goal_request": f"unique_identifier_msgs/UUID goal_id\n{names['goal']} goal\n",
        "send_goal_response": "bool accepted\nbuiltin_interfaces/Time stamp\n",
        "get_result_request": "unique_identifier_msgs/UUID goal_id\n",
        "get_result_response": f"int8 status\n{names['result']} result\n",
        "feedback_message": f"unique_identifier_msgs/UUID goal_id\n{names['feedback']} feedback\n",
    }
    for key, msg_text in derived.items():
        types.update(get_types_from_msg(msg_text, names[key]))
    ts.register(types)


@cache
def typestore() -> Any:
    """Rosbags' ROS 2 Humble store plus control_msgs, sloshlab_interfaces and CancelGoal."""
    require("rosbags", extra="ros", purpose="sloshlab.execution.dds_actions")
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    types: dict[str, Any] = {}
    for name in ("JointTolerance", "JointComponentTolerance"):
        types.update(
            get_types_from_msg(
                _definition("ros2", "control_msgs", "msg", f"{name}.msg"),
                f"control_msgs/msg/{name}",
            )
        )
    req, resp = re.split(
        r"^---[ \t]*$",
        _definition("ros2", "action_msgs", "srv", "CancelGoal.srv"),
        flags=re.MULTILINE,
    )
    types.update(
        get_types_from_msg(
            req.replace("GoalInfo ", "action_msgs/GoalInfo "), CANCEL_REQUEST_TYPE
        )
    )
    types.update(
        get_types_from_msg(
            resp.replace("GoalInfo[] ", "action_msgs/GoalInfo[] "), CANCEL_RESPONSE_TYPE
        )
    )
    ts.register(types)
    fjt = _definition("ros2", "control_msgs", "action", "FollowJointTrajectory.action")
    fjt = re.sub(
        r"^(JointTolerance|JointComponentTolerance)\[\]",
        r"control_msgs/\1[]",
        fjt,
        flags=re.MULTILINE,
    )
    register_action(ts, FJT_ACTION_TYPE, fjt)
    register_action(
        ts,
        EE_ACTION_TYPE,
        _definition(
            "ros", "sloshlab_interfaces", "action", "ExecuteEETrajectory.action"
        ),
    )
    return ts


@cache
def factory() -> Any:
    """Return the :class:`~sloshlab.execution._dds_types.IdlFactory` of :func:`typestore`'s types."""
    require("cyclonedds", extra="ros", purpose="sloshlab.execution.dds_actions")
    from sloshlab.execution._dds_types import IdlFactory

    return IdlFactory(typestore().fielddefs)


# ------------------------------------------------------------------ small conversions
def _time_msg(stamp: float) -> Any:
    sec = math.floor(stamp)
    nsec = round((stamp - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return factory().make(
        "builtin_interfaces/msg/Time", sec=int(sec), nanosec=int(nsec)
    )


def _duration_msg(seconds: float) -> Any:
    t = _time_msg(seconds)
    return factory().make(
        "builtin_interfaces/msg/Duration", sec=t.sec, nanosec=t.nanosec
    )


def _seconds(t: Any) -> float:
    return float(t.sec) + 1e-9 * float(t.nanosec)


def _uuid_msg(goal_id: bytes) -> Any:
    return factory().make("unique_identifier_msgs/msg/UUID", uuid=list(goal_id))


def _uuid_bytes(msg: Any) -> bytes:
    return bytes(bytearray(int(x) & 0xFF for x in msg.uuid))


def _csid() -> str:
    """Return a client/service id in rmw_cyclonedds' ``csid_to_string`` format."""
    raw = uuidlib.uuid4().bytes
    return f"{raw[0]:02x}" + "".join(f".{b:x}" for b in raw[1:])


def _user_data_key(qos: Any, key: str) -> str | None:
    from cyclonedds.core import Policy

    try:
        data = qos[Policy.Userdata].data
    except (KeyError, AttributeError, TypeError):
        return None
    text = bytes(data).decode("utf-8", "replace")
    for item in text.split(";"):
        k, _, v = item.partition("=")
        if k.strip() == key:
            return v
    return None


def _qos(kind: str, user_data: str | None = None) -> Any:
    from cyclonedds.core import Policy, Qos
    from cyclonedds.util import duration

    rel = Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
    pol: list[Any] = [rel]
    if kind == "status":
        pol += [Policy.History.KeepLast(1), Policy.Durability.TransientLocal]
    else:
        pol += [Policy.History.KeepLast(10), Policy.Durability.Volatile]
    if user_data:
        pol.append(Policy.Userdata(user_data.encode()))
    return Qos(*pol)


class _Entities:
    """DDS readers and writers of one side of an action (server or client)."""

    def __init__(
        self,
        name: str,
        action_type: str,
        *,
        server: bool,
        on_sample: Callable[[str, Any], None],
    ) -> None:
        from cyclonedds.core import Listener
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        from sloshlab.execution.dds import participant

        self.name = _validate_action_name(name)
        self.topics = action_topics(self.name)
        self.types = action_type_names(action_type)
        f = factory()
        dp = participant()
        # one client/service id per service, in the user data of its writer and reader
        self.csid = {s: _csid() for s in _SERVICES}
        key = "serviceid=" if server else "clientid="
        self.readers: dict[str, Any] = {}
        self.reader_topics: dict[str, str] = {}
        self.writers: dict[str, Any] = {}
        self._listeners: list[Any] = []
        self._on_sample = on_sample
        self._closed = False

        def reader(key: str, topic: str, idl: Any, qos: Any) -> None:
            tp = Topic(dp, topic, idl, qos=qos)
            self.reader_topics[key] = topic
            lst = Listener(on_data_available=lambda r, k=key: self._data(k, r))  # type: ignore[no-untyped-call]
            self._listeners.append(lst)
            self.readers[key] = DataReader(dp, tp, qos=qos, listener=lst)

        def writer(key: str, topic: str, idl: Any, qos: Any) -> None:
            self.writers[key] = DataWriter(dp, Topic(dp, topic, idl, qos=qos), qos=qos)

        for s in _SERVICES:
            req_t, rep_t = self.topics[s]
            req_idl = f.struct(self.types[f"{s}_request"], request_header=True)
            rep_idl = f.struct(self.types[f"{s}_response"], request_header=True)
            ud = f"{key}{self.csid[s]};"
            if server:
                reader(s, req_t, req_idl, _qos("service", ud))
                writer(s, rep_t, rep_idl, _qos("service", ud))
            else:
                writer(s, req_t, req_idl, _qos("service", ud))
                reader(s, rep_t, rep_idl, _qos("service", ud))
        fb_idl = f.struct(self.types["feedback_message"])
        st_idl = f.struct(self.types["status"])
        if server:
            writer("feedback", self.topics["feedback"][0], fb_idl, _qos("feedback"))
            writer("status", self.topics["status"][0], st_idl, _qos("status"))
        else:
            reader("feedback", self.topics["feedback"][0], fb_idl, _qos("feedback"))
            reader("status", self.topics["status"][0], st_idl, _qos("status"))

    def _data(self, key: str, reader: Any) -> None:
        if self._closed:
            return
        try:
            samples = reader.take(N=64)
        except Exception as err:  # noqa: BLE001 - e.g. a peer with another message layout
            _log.warning(
                "dds action %s: dropped undecodable samples on %s (does the peer use the "
                "Humble/Jazzy layout of %s?): %s",
                self.name,
                self.reader_topics.get(key, key),
                self.types.get("goal", key),
                err,
            )
            return
        for sample in samples:
            info = getattr(sample, "sample_info", None)
            if info is None or not info.valid_data:
                continue
            self._on_sample(key, sample)

    def peer_id(self, key: str, sample: Any) -> str | None:
        """Return the ``clientid`` (or ``serviceid``) in the user data of a sample's writer."""
        try:
            ep = self.readers[key].get_matched_publication_data(
                sample.sample_info.publication_handle
            )
        except Exception:  # noqa: BLE001 - the writer may be gone; then there is no id
            return None
        if ep is None:
            return None
        return _user_data_key(ep.qos, "clientid") or _user_data_key(ep.qos, "serviceid")

    def reader_matched(self, writer_key: str, peer: str) -> bool:
        """Return True when ``writer_key``'s writer matched a reader whose user data names ``peer``."""
        w = self.writers[writer_key]
        for h in w.get_matched_subscriptions():
            try:
                ep = w.get_matched_subscription_data(h)
            except Exception:  # noqa: BLE001 - a reader that left meanwhile
                continue
            if ep is not None and peer in (
                _user_data_key(ep.qos, "clientid"),
                _user_data_key(ep.qos, "serviceid"),
            ):
                return True
        return False

    def close(self) -> None:
        """Stop the listeners and drop the entities."""
        self._closed = True
        for r in self.readers.values():
            r.set_listener(None)
        self.readers.clear()
        self.writers.clear()
        self._listeners.clear()


# ------------------------------------------------------------------ server
@dataclass(slots=True)
class _Goal:
    goal_id: bytes
    stamp: float
    status: int = STATUS_ACCEPTED
    result: Any = None
    streamer: Streamer | None = None
    thread: threading.Thread | None = None
    waiters: list[tuple[int, int, str | None]] = field(default_factory=list)
    finished: float = 0.0
    stop: tuple[str, str] | None = (
        None  # ("cancel" | "abort", reason) asked before streaming
    )

    def attach(self, streamer: Streamer) -> None:
        """Keep the streamer; apply a cancel or abort that came before it existed."""
        self.streamer = streamer
        if self.stop is not None:
            (streamer.cancel if self.stop[0] == "cancel" else streamer.abort)(
                self.stop[1]
            )

    def request_stop(self, kind: str, reason: str) -> None:
        """Cancel or abort the goal, now or as soon as it streams."""
        self.stop = self.stop or (kind, reason)
        if self.streamer is not None:
            (self.streamer.cancel if kind == "cancel" else self.streamer.abort)(reason)


class _DdsActionServer(abc.ABC):
    """Goal handling shared by the two DDS action servers (subclasses translate messages)."""

    action_type: str = ""
    #: Result codes per outcome (:data:`.goal.FJT_CODES` or :data:`.goal.EE_CODES`).
    goal_codes: GoalCodes = FJT_CODES
    #: Result code of a goal that cannot be read or has no current state to start from.
    invalid_code: int = jtc.INVALID_GOAL

    def __init__(
        self,
        name: str,
        robot_name: str = "smartsix",
        *,
        controller: str | None = None,
        command_topic: str | None = None,
        state_topic: str | None = None,
        degrees: bool = False,
        stream_config: StreamConfig | None = None,
        feedback_rate: float = 50.0,
        state_timeout: float = 0.5,
        result_timeout: float = 900.0,
    ) -> None:
        from sloshlab.robots import get_robot

        if not feedback_rate > 0 or not math.isfinite(feedback_rate):
            msg = f"feedback_rate must be a finite rate > 0 Hz, got {feedback_rate}"
            raise ConfigError(msg)
        if not result_timeout > 0:
            msg = f"result_timeout must be > 0 s, got {result_timeout}"
            raise ConfigError(msg)
        self.name = _validate_action_name(name)
        self.robot = get_robot(robot_name)
        self.stream_config = stream_config or StreamConfig()
        self.feedback_every = max(1, round(500.0 / feedback_rate))
        self.state_timeout = state_timeout
        self.result_timeout = result_timeout
        self._endpoint_kw = dict(
            command_topic=command_topic,
            state_topic=state_topic,
            controller=controller,
            degrees=degrees,
        )
        self._lock = threading.RLock()
        self._goals: dict[bytes, _Goal] = {}
        self._rejected: dict[bytes, tuple[Any, float]] = {}
        self._active: _Goal | None = None
        #: Goals received (accepted or not).
        self.n_goals = 0
        self._queue: queue.Queue[tuple[str, Any] | None] = queue.Queue()
        self._worker: threading.Thread | None = None
        self._entities: _Entities | None = None
        self._closers: list[Any] = []
        self.sink: Any = None
        self.source: Any = None
        self.health: Any = None

    # -- to be provided by subclasses
    @abc.abstractmethod
    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Validate a goal message; ``(code, text, prepared)`` (code 0 = accept)."""

    @abc.abstractmethod
    def result(self, code: int, text: str, progress: float) -> Any:
        """Return the action's Result message."""

    @abc.abstractmethod
    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """Return the action's Feedback message at stream cycle ``k``."""

    # -- life cycle
    def open(self) -> _DdsActionServer:
        """Create the joint endpoints and the action's DDS entities; start serving."""
        if self._entities is not None:
            return self
        from sloshlab.execution import dds
        from sloshlab.execution.endpoints import open_endpoints

        self.sink, self.source, self.health, self._closers = open_endpoints(
            dds,
            joint_names=tuple(self.robot.joint_names),
            **self._endpoint_kw,  # type: ignore[arg-type]
        )
        try:
            self._entities = _Entities(
                self.name,
                self.action_type,
                server=True,
                on_sample=lambda k, s: self._queue.put((k, s)),
            )
        except Exception as err:
            for c in self._closers:
                c.close()
            msg = f"cannot create the DDS action server {self.name}: {err}"
            raise RosError(msg) from err
        self._worker = threading.Thread(
            target=self._serve, daemon=True, name="sloshlab-dds-action"
        )
        self._worker.start()
        self._publish_status()
        return self

    def __enter__(self) -> _DdsActionServer:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Bring a running goal to rest (aborted), answer waiting clients, release everything."""
        with self._lock:
            active = self._active
        if active is not None:
            active.request_stop("abort", "server shutting down")
            if active.thread is not None:
                active.thread.join(timeout=10.0)
        if self._worker is not None:
            self._queue.put(None)
            self._worker.join(timeout=5.0)
            self._worker = None
        if self._entities is not None:
            self._entities.close()
            self._entities = None
        for c in self._closers:
            c.close()
        self._closers = []

    def wait_idle(self, timeout: float) -> bool:
        """Wait until no goal is executing; True if idle."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if self._active is None:
                    return True
            time.sleep(0.01)
        return False

    # -- request handling (one worker thread; goals execute in threads of their own)
    def _serve(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            key, sample = item
            try:
                if key == "send_goal":
                    self._on_send_goal(sample)
                elif key == "cancel_goal":
                    self._on_cancel(sample)
                elif key == "get_result":
                    self._on_get_result(sample)
            except Exception as err:  # noqa: BLE001 - one bad request must not stop the server
                _log.warning(
                    "dds action %s: %s request failed: %s", self.name, key, err
                )
            self._expire()

    def _reply(self, service: str, sample: Any, **fields: Any) -> None:
        ent = self._entities
        if ent is None:
            return
        from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS as H

        guid = int(getattr(sample, H[0]))
        seq = int(getattr(sample, H[1]))
        peer = ent.peer_id(service, sample)
        if (
            peer is not None
        ):  # rmw_cyclonedds: wait (bounded) until the client's reply reader is matched
            end = time.monotonic() + 1.0
            while not ent.reader_matched(service, peer) and time.monotonic() < end:
                time.sleep(0.005)
        msg = factory().make(
            ent.types[f"{service}_response"],
            request_header=True,
            **{H[0]: guid, H[1]: seq},
            **fields,
        )
        ent.writers[service].write(msg)

    def _current_state(self) -> NDArray[np.float64] | str:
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

    @property
    def ns(self) -> str:
        """The action name (what the ROS 1 servers call their namespace)."""
        return self.name

    def _on_send_goal(self, sample: Any) -> None:
        goal_id = _uuid_bytes(sample.goal_id)
        now = time.time()
        self.n_goals += 1
        with self._lock:
            known = goal_id in self._goals or goal_id in self._rejected
        if known:
            self._reject(
                sample,
                goal_id,
                self.invalid_code,
                "a goal with this goal_id exists already",
            )
            return
        with self._lock:
            active = self._active
        if active is not None:
            active.request_stop("abort", "preempted by a new goal")
            if active.thread is not None:
                active.thread.join(timeout=10.0)
                if active.thread.is_alive():  # never two goals streaming at once
                    self._reject(
                        sample,
                        goal_id,
                        self.invalid_code,
                        "the running goal did not come to rest within 10 s of its preemption",
                    )
                    return
        q_now = self._current_state()
        if isinstance(q_now, str):
            self._reject(sample, goal_id, self.invalid_code, q_now)
            return
        try:
            code, text, prepared = self.prepare(sample.goal, q_now)
        except Exception as err:  # noqa: BLE001 - a malformed goal is a rejected goal
            code, text, prepared = (
                self.invalid_code,
                f"goal could not be read: {err}",
                None,
            )
        if code != 0:
            self._reject(sample, goal_id, code, text)
            return
        g = _Goal(goal_id, now)
        g.thread = threading.Thread(
            target=self._execute,
            args=(g, prepared),
            daemon=True,
            name="sloshlab-dds-action-exec",
        )
        with self._lock:
            self._goals[goal_id] = g
            self._active = g
        self._reply("send_goal", sample, accepted=True, stamp=_time_msg(now))
        self._publish_status()
        with self._lock:
            g.status = STATUS_EXECUTING
        self._publish_status()
        g.thread.start()

    def _reject(self, sample: Any, goal_id: bytes, code: int, text: str) -> None:
        with self._lock:
            self._rejected.setdefault(
                goal_id, (self.result(code, text, 0.0), time.monotonic())
            )
        self._reply("send_goal", sample, accepted=False, stamp=_time_msg(time.time()))

    def _execute(self, g: _Goal, prepared: Any) -> None:
        uuid_msg = _uuid_msg(g.goal_id)
        fb_type = action_type_names(self.action_type)["feedback_message"]

        def feedback(k: int, q: NDArray[np.float64], fb: JointState | None) -> None:
            ent = self._entities
            if ent is not None:
                ent.writers["feedback"].write(
                    factory().make(
                        fb_type,
                        goal_id=uuid_msg,
                        feedback=self.feedback(k, q, fb, prepared),
                    )
                )

        try:
            out = execute_goal(
                prepared,
                self.sink,
                self.source,
                self.robot,
                stream_config=self.stream_config,
                health=self.health,
                codes=self.goal_codes,
                feedback=feedback,
                feedback_every=self.feedback_every,
                on_streamer=g.attach,
            )
        except Exception as err:  # noqa: BLE001 - the goal must end, whatever failed
            text = f"execution failed: {err}"
            self._finish(
                g, STATUS_ABORTED, self.result(self.goal_codes.aborted, text, 0.0)
            )
            return
        status = {"succeeded": STATUS_SUCCEEDED, "canceled": STATUS_CANCELED}.get(
            out.status, STATUS_ABORTED
        )
        text = out.error_string
        if status == STATUS_CANCELED:
            text = f"{text or 'canceled'}; the arm decelerated to rest"
        self._finish(g, status, self.result(out.error_code, text, out.progress))

    def _finish(self, g: _Goal, status: int, result: Any) -> None:
        with self._lock:
            g.status, g.result, g.finished = status, result, time.monotonic()
            waiters, g.waiters = g.waiters, []
            if self._active is g:
                self._active = None
        self._publish_status()
        for w in waiters:
            self._answer_result(g, w)

    def _answer_result(self, g: _Goal, w: tuple[int, int, str | None]) -> None:
        ent = self._entities
        if ent is None:
            return
        from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS as H

        guid, seq, peer = w
        if peer is not None:
            end = time.monotonic() + 1.0
            while not ent.reader_matched("get_result", peer) and time.monotonic() < end:
                time.sleep(0.005)
        ent.writers["get_result"].write(
            factory().make(
                ent.types["get_result_response"],
                request_header=True,
                **{H[0]: guid, H[1]: seq},
                status=g.status,
                result=g.result,
            )
        )

    def _on_get_result(self, sample: Any) -> None:
        from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS as H

        goal_id = _uuid_bytes(sample.goal_id)
        with self._lock:
            g = self._goals.get(goal_id)
            rejected = self._rejected.get(goal_id)
            if g is not None and g.status not in _TERMINAL:
                assert self._entities is not None
                g.waiters.append(
                    (
                        int(getattr(sample, H[0])),
                        int(getattr(sample, H[1])),
                        self._entities.peer_id("get_result", sample),
                    )
                )
                return
        if g is not None:
            self._reply("get_result", sample, status=g.status, result=g.result)
        elif rejected is not None:
            self._reply("get_result", sample, status=STATUS_UNKNOWN, result=rejected[0])
        else:
            self._reply("get_result", sample, status=STATUS_UNKNOWN)

    def _on_cancel(self, sample: Any) -> None:
        info = sample.goal_info
        goal_id = _uuid_bytes(info.goal_id)
        stamp = _seconds(info.stamp)
        any_id = goal_id == bytes(16)
        canceling: list[_Goal] = []
        code = CANCEL_ERROR_NONE
        with self._lock:
            if not any_id and goal_id not in self._goals:
                code = CANCEL_ERROR_UNKNOWN_GOAL_ID
            elif not any_id and self._goals[goal_id].status in _TERMINAL and stamp == 0:
                code = CANCEL_GOAL_TERMINATED
            else:
                for g in self._goals.values():
                    if g.status in _TERMINAL or g.status == STATUS_CANCELING:
                        continue
                    hit = (
                        (any_id and stamp == 0)
                        or g.goal_id == goal_id
                        or (stamp > 0 and g.stamp <= stamp)
                    )
                    if hit:
                        canceling.append(g)
                if not canceling:
                    code = CANCEL_ERROR_REJECTED
            for g in canceling:
                g.status = STATUS_CANCELING
        if canceling:
            self._publish_status()
        for g in canceling:
            g.request_stop("cancel", "canceled by the client")
        self._reply(
            "cancel_goal",
            sample,
            return_code=code,
            goals_canceling=[
                factory().make(
                    "action_msgs/msg/GoalInfo",
                    goal_id=_uuid_msg(g.goal_id),
                    stamp=_time_msg(g.stamp),
                )
                for g in canceling
            ],
        )

    def _publish_status(self) -> None:
        ent = self._entities
        if ent is None:
            return
        f = factory()
        with self._lock:
            items = [
                f.make(
                    "action_msgs/msg/GoalStatus",
                    goal_info=f.make(
                        "action_msgs/msg/GoalInfo",
                        goal_id=_uuid_msg(g.goal_id),
                        stamp=_time_msg(g.stamp),
                    ),
                    status=g.status,
                )
                for g in self._goals.values()
            ]
        ent.writers["status"].write(
            f.make("action_msgs/msg/GoalStatusArray", status_list=items)
        )

    def _expire(self) -> None:
        now = time.monotonic()
        changed = False
        with self._lock:
            for gid in [
                k
                for k, g in self._goals.items()
                if g.status in _TERMINAL and now - g.finished > self.result_timeout
            ]:
                del self._goals[gid]
                changed = True
            for gid in [
                k
                for k, (_, t0) in self._rejected.items()
                if now - t0 > self.result_timeout
            ]:
                del self._rejected[gid]
        if changed:
            self._publish_status()


class FollowJointTrajectoryDdsServer(_DdsActionServer):
    """control_msgs/action/FollowJointTrajectory over DDS with the ros2_control rules (:mod:`.jtc`).

    Parameters
    ----------
    name : str
        Action name, default ``/pos_joint_traj_controller/follow_joint_trajectory``.
    robot_name : str
        ``"smartsix"`` or ``"racer5"``.
    controller, command_topic, state_topic, degrees
        Where the joints are streamed and read (see :func:`~sloshlab.execution.player.stream_joint_csv`).
    stream_config : StreamConfig, optional
    feedback_rate : float
        [Hz] (default 50).
    """

    action_type = FJT_ACTION_TYPE
    goal_codes = FJT_CODES
    invalid_code = jtc.INVALID_GOAL

    def __init__(
        self, name: str = DEFAULT_FJT_ACTION, robot_name: str = "smartsix", **kw: Any
    ) -> None:
        super().__init__(name, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Translate the goal and apply :func:`.jtc.prepare_goal`."""
        tr = goal.trajectory
        if goal.multi_dof_trajectory.joint_names or goal.multi_dof_trajectory.points:
            return (
                jtc.INVALID_JOINTS,
                "multi-DOF trajectories are not supported by this arm",
                None,
            )

        def tol(items: Sequence[Any]) -> dict[str, jtc.JointTolerance]:
            return {
                t.name: jtc.JointTolerance(t.position, t.velocity, t.acceleration)
                for t in items
            }

        g = jtc.TrajectoryGoal(
            joint_names=tuple(tr.joint_names),
            time_from_start=[_seconds(p.time_from_start) for p in tr.points],
            positions=[list(p.positions) for p in tr.points],
            velocities=[list(p.velocities) for p in tr.points],
            accelerations=[list(p.accelerations) for p in tr.points],
            path_tolerance=tol(goal.path_tolerance),
            goal_tolerance=tol(goal.goal_tolerance),
            goal_time_tolerance=_seconds(goal.goal_time_tolerance),
            header_stamp=_seconds(tr.header.stamp),
        )
        p = jtc.prepare_goal(g, self.robot, q_now, now=time.time())
        return p.error_code, p.error_string, p

    def result(self, code: int, text: str, progress: float) -> Any:
        """Return a FollowJointTrajectory_Result."""
        return factory().make(
            f"{FJT_ACTION_TYPE}_Result", error_code=int(code), error_string=text
        )

    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """FollowJointTrajectory_Feedback: desired, actual and error points [rad]."""
        f = factory()
        t = _duration_msg(k * prepared.trajectory.dt)
        point = "trajectory_msgs/msg/JointTrajectoryPoint"
        kw: dict[str, Any] = {
            "desired": f.make(
                point, positions=[float(x) for x in desired], time_from_start=t
            )
        }
        if actual is not None:
            a = actual.ordered(self.robot.joint_names)
            kw["actual"] = f.make(
                point, positions=[float(x) for x in a], time_from_start=t
            )
            kw["error"] = f.make(
                point, positions=[float(x) for x in desired - a], time_from_start=t
            )
        return f.make(
            f"{FJT_ACTION_TYPE}_Feedback",
            header=f.make("std_msgs/msg/Header", stamp=_time_msg(time.time())),
            joint_names=list(self.robot.joint_names),
            **kw,
        )


class EETrajectoryDdsServer(_DdsActionServer):
    """sloshlab_interfaces/action/ExecuteEETrajectory over DDS: the thesis' EE action (§3.2.3).

    Parameters
    ----------
    name : str
        Action name, default ``/execute_ee_trajectory``.
    robot_name : str
    tool : ndarray, shape (4, 4), optional
        ``flange2tcp`` of the tool [m].
    **kw
        As :class:`FollowJointTrajectoryDdsServer`.
    """

    action_type = EE_ACTION_TYPE
    goal_codes = EE_CODES
    invalid_code = ee_action.INVALID_GOAL

    def __init__(
        self,
        name: str = DEFAULT_EE_ACTION,
        robot_name: str = "smartsix",
        *,
        tool: NDArray[np.float64] | None = None,
        **kw: Any,
    ) -> None:
        self.tool = tool
        super().__init__(name, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Null first pose, compose with FK(q_now), IK, validation (:mod:`.ee_action`)."""
        if goal.robot and goal.robot != self.robot.name:
            text = f"the goal is for robot {goal.robot!r}; this server drives {self.robot.name!r}"
            return ee_action.INVALID_GOAL, text, None
        poses = np.array(
            [
                [
                    p.position.x,
                    p.position.y,
                    p.position.z,
                    p.orientation.x,
                    p.orientation.y,
                    p.orientation.z,
                    p.orientation.w,
                ]
                for p in goal.poses
            ],
            dtype=np.float64,
        )
        plan = ee_action.plan_ee_goal(
            self.robot,
            np.array([_seconds(d) for d in goal.time_from_start], dtype=np.float64),
            poses.reshape(-1, 7),
            q_now,
            tool=self.tool,
        )
        return plan.error_code, plan.error_string, plan

    def result(self, code: int, text: str, progress: float) -> Any:
        """Return an ExecuteEETrajectory_Result (``executed_time`` [s])."""
        return factory().make(
            f"{EE_ACTION_TYPE}_Result",
            error_code=int(code),
            error_string=text,
            executed_time=float(progress),
        )

    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """ExecuteEETrajectory_Feedback: sample index, time [s], desired/actual joints [rad]."""
        return factory().make(
            f"{EE_ACTION_TYPE}_Feedback",
            index=k,
            time_from_start=k * prepared.trajectory.dt,
            desired_positions=[float(x) for x in desired],
            actual_positions=[]
            if actual is None
            else [float(x) for x in actual.ordered(self.robot.joint_names)],
        )


# ------------------------------------------------------------------ client
@dataclass(slots=True)
class DdsActionOutcome:
    """End of a goal as the DDS client saw it.

    Attributes
    ----------
    state : str
        ``SUCCEEDED``, ``CANCELED``, ``ABORTED`` or ``REJECTED``.
    error_code : int
        The result's error code (for a rejected goal, the server's reason code).
    error_string : str
    n_feedback : int
        Feedback messages received for this goal.
    result : Any
        The Result message (None if none came).
    """

    state: str
    error_code: int
    error_string: str
    n_feedback: int
    result: Any = None

    @property
    def ok(self) -> bool:
        """True for SUCCEEDED with error code 0."""
        return self.state == "SUCCEEDED" and self.error_code == 0


class DdsActionClient:
    """A ROS 2 action client over Cyclone DDS (rmw_cyclonedds wire protocol).

    Parameters
    ----------
    name : str
        Action name, e.g. ``/pos_joint_traj_controller/follow_joint_trajectory``.
    action_type : str
        :data:`FJT_ACTION_TYPE` or :data:`EE_ACTION_TYPE`.
    """

    def __init__(self, name: str, action_type: str) -> None:
        if action_type not in (FJT_ACTION_TYPE, EE_ACTION_TYPE):
            msg = f"unknown action type {action_type!r}; expected {FJT_ACTION_TYPE} or {EE_ACTION_TYPE}"
            raise ConfigError(msg)
        self.name = _validate_action_name(name)
        self.action_type = action_type
        self.guid = int.from_bytes(os.urandom(8), "little") | 1
        self._seq = 0
        self._lock = threading.Lock()
        self._pending: dict[tuple[str, int], tuple[threading.Event, list[Any]]] = {}
        self._feedback_cb: dict[bytes, Callable[[Any], None]] = {}
        self.n_feedback: dict[bytes, int] = {}
        self.status: dict[bytes, int] = {}
        self._entities: _Entities | None = None

    def open(self) -> DdsActionClient:
        """Create the DDS entities."""
        if self._entities is None:
            self._entities = _Entities(
                self.name, self.action_type, server=False, on_sample=self._on_sample
            )
        return self

    def __enter__(self) -> DdsActionClient:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Delete the DDS entities."""
        if self._entities is not None:
            self._entities.close()
            self._entities = None

    def _ent(self) -> _Entities:
        if self._entities is None:
            msg = f"the action client of {self.name} is not open"
            raise RosError(msg)
        return self._entities

    def _on_sample(self, key: str, sample: Any) -> None:
        from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS as H

        if key in _SERVICES:
            if int(getattr(sample, H[0])) != self.guid:
                return  # a reply to another client
            with self._lock:
                slot = self._pending.get((key, int(getattr(sample, H[1]))))
            if slot is not None:
                slot[1].append(sample)
                slot[0].set()
        elif key == "feedback":
            gid = _uuid_bytes(sample.goal_id)
            cb = self._feedback_cb.get(gid)
            if gid in self.n_feedback:
                self.n_feedback[gid] += 1
            if cb is not None:
                cb(sample.feedback)
        elif key == "status":
            for st in sample.status_list:
                self.status[_uuid_bytes(st.goal_info.goal_id)] = int(st.status)

    def wait_for_server(self, timeout: float = 10.0) -> None:
        """Block until the three services and both topics are matched (RosError on timeout)."""
        ent = self._ent()
        end = time.monotonic() + timeout
        while True:
            ok = all(
                ent.writers[s].get_matched_subscriptions()
                and ent.readers[s].get_matched_publications()
                for s in _SERVICES
            )
            ok = (
                ok
                and bool(ent.readers["feedback"].get_matched_publications())
                and bool(ent.readers["status"].get_matched_publications())
            )
            if ok:
                return
            if time.monotonic() > end:
                msg = (
                    f"no ROS 2 action server at {self.name} within {timeout:g} s (DDS domain "
                    f"{os.environ.get('ROS_DOMAIN_ID', '0')}; is 'sloshlab action ... --transport dds' "
                    "or a ROS 2 controller on rmw_cyclonedds running?)"
                )
                raise RosError(msg)
            time.sleep(0.01)

    def _call(self, service: str, timeout: float, **fields: Any) -> Any:
        from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS as H

        ent = self._ent()
        with self._lock:
            self._seq += 1
            seq = self._seq
            slot: tuple[threading.Event, list[Any]] = (threading.Event(), [])
            self._pending[(service, seq)] = slot
        try:
            ent.writers[service].write(
                factory().make(
                    ent.types[f"{service}_request"],
                    request_header=True,
                    **{H[0]: self.guid, H[1]: seq},
                    **fields,
                )
            )
            if not slot[0].wait(timeout):
                msg = f"no reply to the {service} request on {self.name} within {timeout:g} s"
                raise RosError(msg)
            return slot[1][0]
        finally:
            with self._lock:
                self._pending.pop((service, seq), None)

    def send_goal(
        self,
        goal: Any,
        *,
        feedback_cb: Callable[[Any], None] | None = None,
        timeout: float = 10.0,
    ) -> tuple[bytes, bool]:
        """Send a goal message; ``(goal_id, accepted)``."""
        goal_id = uuidlib.uuid4().bytes
        self.n_feedback[goal_id] = 0
        if feedback_cb is not None:
            self._feedback_cb[goal_id] = feedback_cb
        rep = self._call("send_goal", timeout, goal_id=_uuid_msg(goal_id), goal=goal)
        return goal_id, bool(rep.accepted)

    def cancel_goal(
        self, goal_id: bytes | None = None, *, timeout: float = 10.0
    ) -> tuple[int, list[bytes]]:
        """Cancel one goal (or all, ``None``); ``(return_code, goals_canceling)``."""
        info = factory().make(
            "action_msgs/msg/GoalInfo", goal_id=_uuid_msg(goal_id or bytes(16))
        )
        rep = self._call("cancel_goal", timeout, goal_info=info)
        return int(rep.return_code), [
            _uuid_bytes(g.goal_id) for g in rep.goals_canceling
        ]

    def get_result(self, goal_id: bytes, *, timeout: float = 60.0) -> tuple[int, Any]:
        """Wait for the goal's result; ``(status, result)``."""
        rep = self._call("get_result", timeout, goal_id=_uuid_msg(goal_id))
        return int(rep.status), rep.result

    def execute(
        self,
        goal: Any,
        *,
        timeout: float = 60.0,
        feedback_cb: Callable[[Any], None] | None = None,
        cancel_after: float | None = None,
    ) -> DdsActionOutcome:
        """Send ``goal``, optionally cancel it after ``cancel_after`` [s], wait for the outcome."""
        goal_id, accepted = self.send_goal(
            goal, feedback_cb=feedback_cb, timeout=min(timeout, 10.0)
        )
        if not accepted:
            status, res = self.get_result(goal_id, timeout=5.0)
            return DdsActionOutcome(
                "REJECTED", int(res.error_code), str(res.error_string), 0, res
            )
        result_box: list[tuple[int, Any] | BaseException] = []

        def wait_result() -> None:
            try:
                result_box.append(self.get_result(goal_id, timeout=timeout))
            except BaseException as err:  # noqa: BLE001 - handed to the caller's thread
                result_box.append(err)

        th = threading.Thread(
            target=wait_result, daemon=True, name="sloshlab-dds-result"
        )
        th.start()
        if cancel_after is not None:
            th.join(cancel_after)
            if th.is_alive():
                self.cancel_goal(goal_id)
        th.join(timeout + 1.0)
        if not result_box:
            self.cancel_goal(goal_id)
            msg = f"the goal on {self.name} did not finish within {timeout:g} s; it was canceled"
            raise RosError(msg)
        out = result_box[0]
        if isinstance(out, BaseException):
            with contextlib.suppress(
                RosError
            ):  # a server that is gone has nothing to cancel
                self.cancel_goal(goal_id, timeout=2.0)
            raise out
        status, res = out
        time.sleep(0.05)  # feedback written before the result may still be in flight
        return DdsActionOutcome(
            STATUS_NAMES.get(status, str(status)),
            int(res.error_code),
            str(res.error_string),
            self.n_feedback.get(goal_id, 0),
            res,
        )


def fjt_goal(
    t: Sequence[float] | NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    joint_names: Sequence[str],
    velocities: NDArray[np.float64] | None = None,
    goal_time_tolerance: float = 0.0,
) -> Any:
    """Return a FollowJointTrajectory_Goal: points at ``t`` [s] with positions ``q`` [rad]."""
    f = factory()
    pts = []
    for k, (tk, qk) in enumerate(zip(t, np.asarray(q, dtype=np.float64), strict=True)):
        pts.append(
            f.make(
                "trajectory_msgs/msg/JointTrajectoryPoint",
                positions=[float(x) for x in qk],
                velocities=[]
                if velocities is None
                else [float(x) for x in velocities[k]],
                time_from_start=_duration_msg(float(tk)),
            )
        )
    traj = f.make(
        "trajectory_msgs/msg/JointTrajectory", joint_names=list(joint_names), points=pts
    )
    return f.make(
        f"{FJT_ACTION_TYPE}_Goal",
        trajectory=traj,
        goal_time_tolerance=_duration_msg(goal_time_tolerance),
    )


def ee_goal(
    t: Sequence[float] | NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    robot: str = "",
) -> Any:
    """Return an ExecuteEETrajectory_Goal: relative poses ``(n, 7)`` (x, y, z [m], qx, qy, qz, qw)."""
    f = factory()
    arr = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
    return f.make(
        f"{EE_ACTION_TYPE}_Goal",
        robot=robot,
        time_from_start=[_duration_msg(float(x)) for x in t],
        poses=[
            f.make(
                "geometry_msgs/msg/Pose",
                position=f.make("geometry_msgs/msg/Point", x=p[0], y=p[1], z=p[2]),
                orientation=f.make(
                    "geometry_msgs/msg/Quaternion", x=p[3], y=p[4], z=p[5], w=p[6]
                ),
            )
            for p in arr.tolist()
        ],
    )


def send_fjt_goal(
    t: Sequence[float] | NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    joint_names: Sequence[str],
    action: str = DEFAULT_FJT_ACTION,
    velocities: NDArray[np.float64] | None = None,
    goal_time_tolerance: float = 0.0,
    timeout: float = 60.0,
    server_timeout: float = 10.0,
    feedback_cb: Callable[[Any], None] | None = None,
    cancel_after: float | None = None,
) -> DdsActionOutcome:
    """Send a FollowJointTrajectory goal over DDS and wait for its outcome."""
    with DdsActionClient(action, FJT_ACTION_TYPE) as client:
        client.wait_for_server(server_timeout)
        goal = fjt_goal(
            t,
            q,
            joint_names=joint_names,
            velocities=velocities,
            goal_time_tolerance=goal_time_tolerance,
        )
        return client.execute(
            goal, timeout=timeout, feedback_cb=feedback_cb, cancel_after=cancel_after
        )


def send_ee_goal(
    t: Sequence[float] | NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    action: str = DEFAULT_EE_ACTION,
    robot: str = "",
    timeout: float = 60.0,
    server_timeout: float = 10.0,
    feedback_cb: Callable[[Any], None] | None = None,
    cancel_after: float | None = None,
) -> DdsActionOutcome:
    """Send an EE trajectory goal (relative poses (n, 7)) over DDS and wait for its outcome."""
    with DdsActionClient(action, EE_ACTION_TYPE) as client:
        client.wait_for_server(server_timeout)
        return client.execute(
            ee_goal(t, poses, robot=robot),
            timeout=timeout,
            feedback_cb=feedback_cb,
            cancel_after=cancel_after,
        )


def ros1_compatible_api() -> Any:
    """Return the names of :mod:`.ros1_actions` that ``sloshlab action`` uses, served over DDS.

    ``DEFAULT_EE_NS``, ``DEFAULT_FJT_NS``, ``EETrajectoryServer(ns, robot, **kw)`` and
    ``FollowJointTrajectoryServer(ns, robot, **kw)`` (returned open), ``send_ee_goal(t,
    poses, *, ns, ...)`` and ``send_fjt_goal(t, q, *, joint_names, ns, ...)``, so that the
    command's ``--transport dds`` switches the module and nothing else.
    """
    from types import SimpleNamespace

    def ee_server(
        ns: str, robot_name: str = "smartsix", **kw: Any
    ) -> EETrajectoryDdsServer:
        srv = EETrajectoryDdsServer(ns, robot_name, **kw)
        srv.open()
        return srv

    def fjt_server(
        ns: str, robot_name: str = "smartsix", **kw: Any
    ) -> FollowJointTrajectoryDdsServer:
        srv = FollowJointTrajectoryDdsServer(ns, robot_name, **kw)
        srv.open()
        return srv

    def ee_client(
        t: Any, poses: Any, *, ns: str = DEFAULT_EE_ACTION, **kw: Any
    ) -> DdsActionOutcome:
        return send_ee_goal(t, poses, action=ns, **kw)

    def fjt_client(
        t: Any, q: Any, *, ns: str = DEFAULT_FJT_ACTION, **kw: Any
    ) -> DdsActionOutcome:
        return send_fjt_goal(t, q, action=ns, **kw)

    return SimpleNamespace(
        DEFAULT_EE_NS=DEFAULT_EE_ACTION,
        DEFAULT_FJT_NS=DEFAULT_FJT_ACTION,
        EETrajectoryServer=ee_server,
        FollowJointTrajectoryServer=fjt_server,
        send_ee_goal=ee_client,
        send_fjt_goal=fjt_client,
    )
