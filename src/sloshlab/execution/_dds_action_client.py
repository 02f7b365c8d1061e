"""The DDS action client and the goal builders.

Part of :mod:`sloshlab.execution.dds_actions` (which re-exports the public names).
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
import uuid as uuidlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, RosError
from sloshlab.execution._dds_action_protocol import (
    _SERVICES,
    DEFAULT_EE_ACTION,
    DEFAULT_FJT_ACTION,
    EE_ACTION_TYPE,
    FJT_ACTION_TYPE,
    STATUS_NAMES,
    _duration_msg,
    _Entities,
    _uuid_bytes,
    _uuid_msg,
    _validate_action_name,
    factory,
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
