"""The DDS action servers: FollowJointTrajectory and ExecuteEETrajectory.

Part of :mod:`sloshlab.execution.dds_actions` (which re-exports the public names).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, RosError
from sloshlab.execution import ee_action, jtc
from sloshlab.execution._dds_action_protocol import (
    _TERMINAL,
    CANCEL_ERROR_NONE,
    CANCEL_ERROR_REJECTED,
    CANCEL_ERROR_UNKNOWN_GOAL_ID,
    CANCEL_GOAL_TERMINATED,
    DEFAULT_EE_ACTION,
    DEFAULT_FJT_ACTION,
    EE_ACTION_TYPE,
    FJT_ACTION_TYPE,
    STATUS_ABORTED,
    STATUS_ACCEPTED,
    STATUS_CANCELED,
    STATUS_CANCELING,
    STATUS_EXECUTING,
    STATUS_SUCCEEDED,
    STATUS_UNKNOWN,
    _duration_msg,
    _Entities,
    _seconds,
    _time_msg,
    _uuid_bytes,
    _uuid_msg,
    _validate_action_name,
    action_type_names,
    factory,
)
from sloshlab.execution.core import JointState
from sloshlab.execution.goal import EE_CODES, FJT_CODES, GoalRun, GoalServerCore
from sloshlab.execution.streamer import StreamConfig

_log = logging.getLogger(__name__)


# ------------------------------------------------------------------ server
@dataclass(eq=False)
class _Goal(GoalRun):
    """A DDS goal: its id, status and result, and the clients waiting for the result."""

    goal_id: bytes
    stamp: float
    status: int = STATUS_ACCEPTED
    result: Any = None
    waiters: list[tuple[int, int, str | None]] = field(default_factory=list)
    finished: float = 0.0

    def __post_init__(self) -> None:
        GoalRun.__init__(self)


class _DdsActionServer(GoalServerCore):
    """DDS transport of :class:`.goal.GoalServerCore` (subclasses translate messages)."""

    action_type: str = ""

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
        self._configure(robot_name, stream_config, feedback_rate, state_timeout)
        if not result_timeout > 0:
            msg = f"result_timeout must be > 0 s, got {result_timeout}"
            raise ConfigError(msg)
        self.name = _validate_action_name(name)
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
            active.request("abort", "server shutting down")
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
        code, text, prepared = self._admit_goal(lambda: sample.goal)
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

        out = self._run_goal(g, prepared, feedback)
        if isinstance(out, str):
            self._finish(
                g, STATUS_ABORTED, self.result(self.goal_codes.aborted, out, 0.0)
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
            g.request("cancel", "canceled by the client")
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

        g = jtc.TrajectoryGoal(
            joint_names=tuple(tr.joint_names),
            time_from_start=[_seconds(p.time_from_start) for p in tr.points],
            positions=[list(p.positions) for p in tr.points],
            velocities=[list(p.velocities) for p in tr.points],
            accelerations=[list(p.accelerations) for p in tr.points],
            path_tolerance=jtc.tolerances_from_msgs(goal.path_tolerance),
            goal_tolerance=jtc.tolerances_from_msgs(goal.goal_tolerance),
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
        plan = ee_action.plan_ee_message(
            self.robot,
            goal,
            [_seconds(d) for d in goal.time_from_start],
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
        """ExecuteEETrajectory_Feedback: sample index, time (a Duration), desired/actual joints [rad]."""
        return factory().make(
            f"{EE_ACTION_TYPE}_Feedback",
            index=k,
            time_from_start=_duration_msg(k * prepared.trajectory.dt),
            desired_positions=[float(x) for x in desired],
            actual_positions=[]
            if actual is None
            else [float(x) for x in actual.ordered(self.robot.joint_names)],
        )
