"""ROS 1 actionlib servers and clients: FollowJointTrajectory and the thesis' EE action.

Servers (``actionlib.ActionServer``, so that bad goals are *rejected* with a reason, as
ros2_control does, rather than accepted and aborted):

* :class:`FollowJointTrajectoryServer` -- ``control_msgs/FollowJointTrajectory`` on
  ``<controller>/follow_joint_trajectory`` with the rules of :mod:`.jtc`;
* :class:`EETrajectoryServer` -- ``sloshlab_interfaces/ExecuteEETrajectory`` (thesis §3.2.3)
  with the rules of :mod:`.ee_action`.

Both stream through :class:`~sloshlab.execution.streamer.Streamer` (500 Hz, safe stops,
watchdog, master monitor), publish feedback at ``feedback_rate``, honour cancel by
decelerating to rest, and preempt an active goal when a new one arrives (the old one is
brought to rest and aborted with "preempted by a new goal"; the new one is then
validated against the state the arm stopped in). One goal at a time: if the preempted
goal is not at rest within :attr:`_ExecServer.preempt_wait` (10 s), the new goal is
rejected, never streamed alongside it.

Clients (:func:`send_fjt_goal`, :func:`send_ee_goal`) guard against actionlib's
start-up race (wait for the server, for the goal subscriber and for a status message).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import RosError
from sloshlab.execution import ee_action, jtc
from sloshlab.execution.core import JointState
from sloshlab.execution.goal import (
    EE_CODES,
    FJT_CODES,
    GoalOutcome,
    GoalRun,
    GoalServerCore,
)
from sloshlab.execution.streamer import StreamConfig

__all__ = [
    "ActionOutcome",
    "EETrajectoryServer",
    "FollowJointTrajectoryServer",
    "send_ee_goal",
    "send_fjt_goal",
]

DEFAULT_FJT_NS = "pos_joint_traj_controller/follow_joint_trajectory"
DEFAULT_EE_NS = "execute_ee_trajectory"


def _actionlib() -> Any:
    from sloshlab.execution.ros1_msgs import import_rospy

    import_rospy()
    try:
        import actionlib
    except ImportError as err:
        msg = "actionlib is missing; apt-get install python3-actionlib python3-actionlib-msgs"
        raise RosError(msg) from err
    return actionlib


def _duration(rospy: Any, seconds: float) -> Any:
    """Return a ``rospy.Duration`` of ``seconds`` [s], rounded to the nanosecond.

    ``Duration.from_sec`` truncates: sample 577 at 2 ms, ``from_sec(577 * 0.002)``, is
    1 s 153 999 999 ns; so are about a quarter of the samples past the first second.
    """
    secs, nsecs = divmod(round(seconds * 1e9), 1_000_000_000)
    return rospy.Duration(secs, nsecs)


class _ActiveGoal(GoalRun):
    """The goal being executed: its actionlib goal handle, thread and streamer."""

    def __init__(self, gh: Any) -> None:
        super().__init__()
        self.gh = gh


def _sec(d: Any) -> float:
    """Seconds of a ROS 1 duration (or of a plain number)."""
    return float(d.to_sec()) if hasattr(d, "to_sec") else float(d)


class _ExecServer(GoalServerCore):
    """actionlib transport of :class:`.goal.GoalServerCore` (subclasses translate messages)."""

    action_cls: Any = None

    def __init__(
        self,
        ns: str,
        robot_name: str = "smartsix",
        *,
        controller: str | None = None,
        command_topic: str | None = None,
        state_topic: str | None = None,
        degrees: bool = False,
        stream_config: StreamConfig | None = None,
        feedback_rate: float = 50.0,
        state_timeout: float = 0.5,
    ) -> None:
        from sloshlab.execution import ros1
        from sloshlab.execution.endpoints import open_endpoints

        actionlib = _actionlib()
        import scipy.interpolate  # noqa: F401 - loaded now, not while the first goal waits

        self._configure(robot_name, stream_config, feedback_rate, state_timeout)
        ros1.init_node("sloshlab_action_server")
        self.ns = ros1.resolve_name(ns)  # relative: in the node's namespace, remapped
        self.sink, self.source, self.health, self._closers = open_endpoints(
            ros1,
            joint_names=tuple(self.robot.joint_names),
            command_topic=command_topic,
            state_topic=state_topic,
            controller=controller,
            degrees=degrees,
        )
        self._lock = threading.Lock()
        self._admit_lock = threading.Lock()  # one goal admitted at a time
        self._active: _ActiveGoal | None = None
        self.last_outcome: GoalOutcome | None = None
        self.n_goals = 0
        self.server = actionlib.ActionServer(
            ns, self.action_cls, self._goal_cb, self._cancel_cb, auto_start=False
        )
        self.server.start()

    # -- goal handling
    def _goal_cb(self, gh: Any) -> None:
        # actionlib calls this with its server lock held, and the running goal needs that
        # lock to report its end (set_aborted): waiting here for the preempted goal would
        # always last the whole preempt_wait. The goal stays PENDING while a thread of
        # ours waits; goals are admitted one at a time.
        threading.Thread(
            target=self._admit, args=(gh,), daemon=True, name="sloshlab-action-admit"
        ).start()

    def _admit(self, gh: Any) -> None:
        with self._admit_lock:
            self._admit_one(gh)

    def _admit_one(self, gh: Any) -> None:
        self.n_goals += 1
        code, text, prepared = self._admit_goal(gh.get_goal)
        if code != 0:
            gh.set_rejected(self.result(code, text, 0.0), text)
            return
        gh.set_accepted("accepted")
        run = _ActiveGoal(gh)
        run.thread = threading.Thread(
            target=self._execute,
            args=(run, prepared),
            daemon=True,
            name="sloshlab-action-exec",
        )
        with self._lock:
            self._active = run
        run.thread.start()

    def _execute(self, run: _ActiveGoal, prepared: Any) -> None:
        gh = run.gh

        def feedback(k: int, q: NDArray[np.float64], fb: JointState | None) -> None:
            gh.publish_feedback(self.feedback(k, q, fb, prepared))

        out = self._run_goal(run, prepared, feedback)
        if isinstance(out, str):
            gh.set_aborted(self.result(self.goal_codes.aborted, out, 0.0), out)
            self._clear(run)
            return
        self.last_outcome = out
        res = self.result(out.error_code, out.error_string, out.progress)
        if out.status == "canceled":
            gh.set_canceled(
                res, out.error_string or "canceled; the arm decelerated to rest"
            )
        elif out.status == "aborted":
            gh.set_aborted(res, out.error_string)
        else:
            gh.set_succeeded(res, "succeeded")
        self._clear(run)

    def _clear(self, run: _ActiveGoal) -> None:
        with self._lock:
            if self._active is run:
                self._active = None

    def _cancel_cb(self, gh: Any) -> None:
        with self._lock:
            active = self._active
        if active is not None and active.gh.get_goal_id().id == gh.get_goal_id().id:
            active.request(
                "cancel", "canceled by the client; the arm decelerated to rest"
            )

    def close(self) -> None:
        """Stop any goal (decelerating to rest) and release the endpoints."""
        with self._lock:
            active = self._active
        if active is not None:
            active.request("abort", "server shutting down")
            if active.thread is not None:
                active.thread.join(timeout=10.0)
        for c in self._closers:
            c.close()


class FollowJointTrajectoryServer(_ExecServer):
    """control_msgs/FollowJointTrajectory with the ros2_control rules (see :mod:`.jtc`)."""

    goal_codes = FJT_CODES
    invalid_code = jtc.INVALID_GOAL

    def __init__(
        self, ns: str = DEFAULT_FJT_NS, robot_name: str = "smartsix", **kw: Any
    ) -> None:
        from sloshlab.execution.ros1_msgs import control_msgs

        self.cm = control_msgs()
        self.action_cls = self.cm.FollowJointTrajectoryAction
        super().__init__(ns, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Translate the ROS goal and apply :func:`.jtc.prepare_goal`."""
        from sloshlab.execution.ros1_msgs import import_rospy

        rospy = import_rospy()
        tr = goal.trajectory

        g = jtc.TrajectoryGoal(
            joint_names=tuple(tr.joint_names),
            time_from_start=[p.time_from_start.to_sec() for p in tr.points],
            positions=[list(p.positions) for p in tr.points],
            velocities=[list(p.velocities) for p in tr.points],
            accelerations=[list(p.accelerations) for p in tr.points],
            path_tolerance=jtc.tolerances_from_msgs(goal.path_tolerance),
            goal_tolerance=jtc.tolerances_from_msgs(goal.goal_tolerance),
            goal_time_tolerance=goal.goal_time_tolerance.to_sec(),
            header_stamp=tr.header.stamp.to_sec(),
        )
        p = jtc.prepare_goal(g, self.robot, q_now, now=rospy.Time.now().to_sec())
        return p.error_code, p.error_string, p

    def result(self, code: int, text: str, progress: float) -> Any:
        """Return a FollowJointTrajectoryResult."""
        return self.cm.FollowJointTrajectoryResult(error_code=code, error_string=text)

    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """FollowJointTrajectoryFeedback: desired, actual and error points."""
        from sloshlab.execution.ros1_msgs import import_rospy

        rospy = import_rospy()
        from trajectory_msgs.msg import JointTrajectoryPoint

        fb = self.cm.FollowJointTrajectoryFeedback()
        fb.header.stamp = rospy.Time.now()
        fb.joint_names = list(self.robot.joint_names)
        t = _duration(rospy, k * prepared.trajectory.dt)
        fb.desired = JointTrajectoryPoint(positions=list(desired), time_from_start=t)
        if actual is not None:
            a = actual.ordered(self.robot.joint_names)
            fb.actual = JointTrajectoryPoint(positions=list(a), time_from_start=t)
            fb.error = JointTrajectoryPoint(
                positions=list(desired - a), time_from_start=t
            )
        return fb


class EETrajectoryServer(_ExecServer):
    """sloshlab_interfaces/ExecuteEETrajectory: the thesis' end-effector action (§3.2.3)."""

    goal_codes = EE_CODES
    invalid_code = ee_action.INVALID_GOAL

    def __init__(
        self,
        ns: str = DEFAULT_EE_NS,
        robot_name: str = "smartsix",
        *,
        tool: NDArray[np.float64] | None = None,
        **kw: Any,
    ) -> None:
        from sloshlab.execution.ros1_msgs import sloshlab_interfaces

        self.sm = sloshlab_interfaces()
        self.action_cls = self.sm.ExecuteEETrajectoryAction
        self.tool = tool
        super().__init__(ns, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Null first pose, compose with FK(q_now), IK, validation (:mod:`.ee_action`)."""
        plan = ee_action.plan_ee_message(
            self.robot,
            goal,
            # duration[] (sloshlab_interfaces); plain seconds from an old client too
            [_sec(d) for d in goal.time_from_start],
            q_now,
            tool=self.tool,
        )
        return plan.error_code, plan.error_string, plan

    def result(self, code: int, text: str, progress: float) -> Any:
        """Return an ExecuteEETrajectoryResult."""
        return self.sm.ExecuteEETrajectoryResult(
            error_code=code, error_string=text, executed_time=progress
        )

    def feedback(
        self,
        k: int,
        desired: NDArray[np.float64],
        actual: JointState | None,
        prepared: Any,
    ) -> Any:
        """ExecuteEETrajectoryFeedback (``time_from_start`` a ``duration``)."""
        from sloshlab.execution.ros1_msgs import import_rospy

        fb = self.sm.ExecuteEETrajectoryFeedback(
            index=k,
            time_from_start=_duration(import_rospy(), k * prepared.trajectory.dt),
            desired_positions=list(desired),
        )
        if actual is not None:
            fb.actual_positions = list(actual.ordered(self.robot.joint_names))
        return fb


# ------------------------------------------------------------------ clients
@dataclass(slots=True)
class ActionOutcome:
    """End of an action goal, as the client saw it.

    Attributes
    ----------
    state : str
        actionlib terminal state: ``SUCCEEDED``, ``ABORTED``, ``REJECTED``, ``PREEMPTED``, ...
    error_code : int
    error_string : str
    n_feedback : int
    """

    state: str
    error_code: int
    error_string: str
    n_feedback: int

    @property
    def ok(self) -> bool:
        """True for SUCCEEDED with error code 0."""
        return self.state == "SUCCEEDED" and self.error_code == 0


_STATES = {
    0: "PENDING",
    1: "ACTIVE",
    2: "PREEMPTED",
    3: "SUCCEEDED",
    4: "ABORTED",
    5: "REJECTED",
    6: "PREEMPTING",
    7: "RECALLING",
    8: "RECALLED",
    9: "LOST",
}


def _run_client(
    ns: str,
    action_cls: Any,
    goal: Any,
    *,
    timeout: float,
    feedback_cb: Callable[[Any], None] | None,
    cancel_after: float | None,
) -> ActionOutcome:
    from sloshlab.execution import ros1
    from sloshlab.execution.ros1_msgs import import_rospy

    actionlib = _actionlib()
    ros1.init_node("sloshlab_action_client")
    client = actionlib.SimpleActionClient(ns, action_cls)
    if not client.wait_for_server(import_rospy().Duration(min(timeout, 10.0))):
        msg = f"no action server at {ns} (is 'sloshlab action ...-server' running?)"
        raise RosError(msg)
    # actionlib's start-up race: make sure the server hears our goal and we hear its status
    ac = client.action_client
    end = time.monotonic() + 5.0
    while ac.pub_goal.get_num_connections() == 0 and time.monotonic() < end:
        time.sleep(0.01)
    time.sleep(0.3)
    n_fb = [0]

    def on_fb(fb: Any) -> None:
        n_fb[0] += 1
        if feedback_cb is not None:
            feedback_cb(fb)

    client.send_goal(goal, feedback_cb=on_fb)
    rospy = import_rospy()
    try:
        if cancel_after is not None:
            time.sleep(cancel_after)
            client.cancel_goal()
        finished = client.wait_for_result(rospy.Duration(timeout))
    except KeyboardInterrupt:
        # the client was stopped (Ctrl-C, SIGTERM, SIGHUP): cancel the goal so the arm
        # decelerates to rest, and report how it ended
        client.cancel_goal()
        finished = client.wait_for_result(rospy.Duration(5.0))
    if not finished:
        client.cancel_goal()
        msg = f"the goal on {ns} did not finish within {timeout:g} s; it was canceled"
        raise RosError(msg)
    res = client.get_result()
    state = _STATES.get(client.get_state(), str(client.get_state()))
    text = client.get_goal_status_text()
    code = int(getattr(res, "error_code", 0)) if res is not None else 0
    err = str(getattr(res, "error_string", "") or "") if res is not None else ""
    return ActionOutcome(
        state, code, err or (text if state != "SUCCEEDED" else ""), n_fb[0]
    )


def send_fjt_goal(
    t: Sequence[float] | NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    joint_names: Sequence[str],
    ns: str = DEFAULT_FJT_NS,
    velocities: NDArray[np.float64] | None = None,
    goal_time_tolerance: float = 0.0,
    timeout: float = 60.0,
    feedback_cb: Callable[[Any], None] | None = None,
    cancel_after: float | None = None,
) -> ActionOutcome:
    """Send a FollowJointTrajectory goal (points at ``t`` [s], positions ``q`` [rad]) and wait."""
    from sloshlab.execution.ros1_msgs import control_msgs, import_rospy

    rospy = import_rospy()
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    cm = control_msgs()
    traj = JointTrajectory(joint_names=list(joint_names))
    for k, (tk, qk) in enumerate(zip(t, q, strict=True)):
        pt = JointTrajectoryPoint(
            positions=[float(x) for x in qk],
            time_from_start=_duration(rospy, float(tk)),
        )
        if velocities is not None:
            pt.velocities = [float(x) for x in velocities[k]]
        traj.points.append(pt)
    goal = cm.FollowJointTrajectoryGoal(
        trajectory=traj,
        goal_time_tolerance=rospy.Duration.from_sec(goal_time_tolerance),
    )
    return _run_client(
        ns,
        cm.FollowJointTrajectoryAction,
        goal,
        timeout=timeout,
        feedback_cb=feedback_cb,
        cancel_after=cancel_after,
    )


def send_ee_goal(
    t: Sequence[float] | NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    ns: str = DEFAULT_EE_NS,
    robot: str = "",
    timeout: float = 60.0,
    feedback_cb: Callable[[Any], None] | None = None,
    cancel_after: float | None = None,
) -> ActionOutcome:
    """Send an EE trajectory goal (relative poses (n, 7) [m, xyzw]) and wait for the result."""
    from sloshlab.execution.ros1_msgs import import_rospy, sloshlab_interfaces

    rospy = import_rospy()
    from geometry_msgs.msg import Point, Pose, Quaternion

    sm = sloshlab_interfaces()
    arr = np.asarray(poses, dtype=np.float64)
    goal = sm.ExecuteEETrajectoryGoal(
        robot=robot,
        time_from_start=[_duration(rospy, float(x)) for x in t],
        poses=[
            Pose(
                position=Point(*map(float, p[:3])),
                orientation=Quaternion(*map(float, p[3:])),
            )
            for p in arr
        ],
    )
    return _run_client(
        ns,
        sm.ExecuteEETrajectoryAction,
        goal,
        timeout=timeout,
        feedback_cb=feedback_cb,
        cancel_after=cancel_after,
    )
