"""The ROS 2 action protocol over Cyclone DDS: names, types, CDR conversions, QoS, entities.

Part of :mod:`sloshlab.execution.dds_actions` (which re-exports the public names).
"""

from __future__ import annotations

import logging
import math
import re
import uuid as uuidlib
from collections.abc import Callable
from functools import cache
from importlib import resources
from typing import Any

from sloshlab._optional import require
from sloshlab.errors import ConfigError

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
