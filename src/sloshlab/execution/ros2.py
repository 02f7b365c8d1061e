"""ROS 2 layer on rclpy: endpoints, FollowJointTrajectory and EE action servers/clients.

A thin layer: validation, streaming, safe stops, tolerances and the EE composition are
the tested core (:mod:`.core`, :mod:`.streamer`, :mod:`.jtc`, :mod:`.ee_action`). This
module only converts messages and runs an executor thread. rclpy comes with a ROS 2
distribution (``source /opt/ros/<distro>/setup.bash``); it cannot be pip-installed, so
on machines without ROS 2 importing the classes raises
:class:`~sloshlab.errors.MissingDependencyError`, and the DDS backend
(:mod:`sloshlab.execution.dds`) speaks the same wire protocol for topics.

The EE action needs the interface package ``sloshlab_interfaces`` (``ros/sloshlab_interfaces``,
built with colcon); FollowJointTrajectory uses the distribution's ``control_msgs``.

Components: :func:`node_classes` returns ``rclpy.node.Node`` subclasses --
``DriverNode`` (the simulated C4G driver), ``FollowJointTrajectoryNode`` and
``EETrajectoryNode`` -- that take their options as ROS parameters by name (the keys of
:data:`sloshlab.execution.params.DRIVER_PARAMS` / ``SERVER_PARAMS``, from
``--ros-args --params-file`` or a launch file's ``parameters=[...]``; unknown keys are
refused) and can share one executor (:func:`spin_nodes`). The endpoint classes and the
servers take the ``node`` they live on; without one they use :func:`node`, the one node
of a script such as ``sloshlab stream --backend ros2``.

None of this runs on the development machine (no rclpy); the module imports without it.
"""

from __future__ import annotations

import abc
import functools
import threading
import time
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import RosError
from sloshlab.execution import ee_action, jtc
from sloshlab.execution.core import JointState, LatestJointState
from sloshlab.execution.streamer import StreamConfig, Streamer

__all__ = [
    "CommandArrayPublisher",
    "CommandArraySubscriber",
    "EETrajectoryServer",
    "FollowJointTrajectoryServer",
    "JointStatePublisher",
    "JointStateSubscriber",
    "node",
    "node_classes",
    "rclpy_available",
    "send_fjt_goal",
    "shutdown",
    "spin_nodes",
]

_NODE: Any = None
_EXEC_THREAD: threading.Thread | None = None
_LOCK = threading.Lock()
_DEG = np.pi / 180.0


def rclpy_available() -> tuple[bool, str]:
    """Return ``(True, "")`` when rclpy imports, else ``(False, reason)``."""
    try:
        import rclpy  # noqa: F401
    except ImportError as err:
        return False, (
            f"rclpy is not installed ({err}); it comes with a ROS 2 distribution "
            "(source /opt/ros/<distro>/setup.bash) and cannot be pip-installed"
        )
    return True, ""


def node(name: str = "sloshlab") -> Any:
    """Return a script's rclpy node (created once), spun by a background executor thread.

    For command-line scripts (``sloshlab stream --backend ros2``); components are the
    ``Node`` subclasses of :func:`node_classes`, each its own node.
    """
    global _NODE, _EXEC_THREAD
    rclpy = require(
        "rclpy", extra="ros", purpose="sloshlab.execution.ros2 (install ROS 2)"
    )
    with _LOCK:
        if _NODE is None:
            if not rclpy.ok():
                rclpy.init()
            from rclpy.executors import MultiThreadedExecutor

            _NODE = rclpy.create_node(name)
            ex = MultiThreadedExecutor()
            ex.add_node(_NODE)
            _EXEC_THREAD = threading.Thread(
                target=ex.spin, daemon=True, name="sloshlab-rclpy"
            )
            _EXEC_THREAD.start()
        return _NODE


def shutdown() -> None:
    """Destroy the node and shut rclpy down."""
    global _NODE
    import rclpy

    with _LOCK:
        if _NODE is not None:
            _NODE.destroy_node()
            _NODE = None
        if rclpy.ok():
            rclpy.shutdown()


def _script_node() -> Any:
    return node()


class _OnNode:
    """The endpoint classes bound to one node, for :func:`.endpoints.open_endpoints`."""

    def __init__(self, n: Any) -> None:
        self._n = n

    def JointStatePublisher(self, *a: Any, **kw: Any) -> JointStatePublisher:  # noqa: N802
        return JointStatePublisher(*a, node=self._n, **kw)

    def JointStateSubscriber(self, *a: Any, **kw: Any) -> JointStateSubscriber:  # noqa: N802
        return JointStateSubscriber(*a, node=self._n, **kw)

    def CommandArrayPublisher(self, *a: Any, **kw: Any) -> CommandArrayPublisher:  # noqa: N802
        return CommandArrayPublisher(*a, node=self._n, **kw)

    def CommandArraySubscriber(self, *a: Any, **kw: Any) -> CommandArraySubscriber:  # noqa: N802
        return CommandArraySubscriber(*a, node=self._n, **kw)


def _now_stamp(n: Any) -> Any:
    return n.get_clock().now().to_msg()


def _wait_subs(pub: Any, n: int, timeout: float, topic: str) -> None:
    end = time.monotonic() + timeout
    while pub.get_subscription_count() < n:
        if time.monotonic() > end:
            msg = f"no subscriber on {topic} within {timeout:g} s"
            raise RosError(msg)
        time.sleep(0.01)


class JointStatePublisher:
    """sensor_msgs/msg/JointState publisher; a JointCommandSink (see :mod:`.ros1`)."""

    def __init__(
        self,
        topic: str,
        joint_names: Sequence[str],
        *,
        degrees: bool = False,
        node: Any = None,
    ) -> None:
        from sensor_msgs.msg import JointState as Msg

        self.topic = topic
        self._node = node if node is not None else _script_node()
        self.joint_names = list(joint_names)
        self.scale = 1.0 / _DEG if degrees else 1.0
        self._pub = self._node.create_publisher(Msg, topic, 10)
        self._Msg = Msg

    def wait_for_subscribers(self, n: int = 1, timeout: float = 5.0) -> None:
        """Block until ``n`` subscriptions are matched."""
        _wait_subs(self._pub, n, timeout, self.topic)

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish position ``q`` [rad]."""
        m = self._Msg(
            name=self.joint_names, position=[float(x) * self.scale for x in q]
        )
        if velocity is not None:
            m.velocity = [float(x) * self.scale for x in velocity]
        m.header.stamp = _now_stamp(self._node)
        self._pub.publish(m)

    def publish(self, state: JointState) -> None:
        """Publish a full state."""
        m = self._Msg(
            name=list(state.name) or self.joint_names,
            position=[float(x) * self.scale for x in state.position],
            velocity=[float(x) * self.scale for x in state.velocity],
            effort=[float(x) for x in state.effort],
        )
        m.header.stamp = _now_stamp(self._node)
        self._pub.publish(m)

    def close(self) -> None:
        """Destroy the publisher."""
        self._node.destroy_publisher(self._pub)


class JointStateSubscriber:
    """sensor_msgs/msg/JointState subscriber; a JointStateSource."""

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[JointState], None] | None = None,
        degrees: bool = False,
        node: Any = None,
    ) -> None:
        from sensor_msgs.msg import JointState as Msg

        self.topic = topic
        self.callback = callback
        self.scale = _DEG if degrees else 1.0
        self.count = 0
        self._state = LatestJointState(f"sensor_msgs/msg/JointState on {topic}")
        self._node = node if node is not None else _script_node()
        self._sub = self._node.create_subscription(Msg, topic, self._on_msg, 10)

    def _on_msg(self, m: Any) -> None:
        st = JointState(
            m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
            tuple(m.name),
            np.array(m.position, dtype=np.float64) * self.scale,
            np.array(m.velocity, dtype=np.float64) * self.scale,
            np.array(m.effort, dtype=np.float64),
            time.monotonic(),
            self.count + 1,
        )
        self.count += 1
        self._state.put(st)
        if self.callback is not None:
            self.callback(st)

    def latest(self) -> JointState | None:
        """Return the newest state, or None."""
        return self._state.latest()

    def wait_for_state(self, timeout: float) -> JointState:
        """Block until a state arrives (RosError after ``timeout`` [s])."""
        return self._state.wait(timeout)

    def close(self) -> None:
        """Destroy the subscription."""
        self._node.destroy_subscription(self._sub)


class CommandArrayPublisher:
    """std_msgs/msg/Float64MultiArray publisher to ``/<controller>/commands``."""

    def __init__(self, topic: str, *, node: Any = None) -> None:
        from std_msgs.msg import Float64MultiArray

        self.topic = topic
        self._node = node if node is not None else _script_node()
        self._Msg = Float64MultiArray
        self._pub = self._node.create_publisher(Float64MultiArray, topic, 10)

    def wait_for_subscribers(self, n: int = 1, timeout: float = 5.0) -> None:
        """Block until ``n`` subscriptions are matched."""
        _wait_subs(self._pub, n, timeout, self.topic)

    def send(
        self,
        q: NDArray[np.float64],
        stamp: float,
        velocity: NDArray[np.float64] | None = None,
    ) -> None:
        """Publish ``q`` [rad]."""
        self._pub.publish(self._Msg(data=[float(x) for x in q]))

    def close(self) -> None:
        """Destroy the publisher."""
        self._node.destroy_publisher(self._pub)


class CommandArraySubscriber:
    """std_msgs/msg/Float64MultiArray subscriber (a simulated controller's input)."""

    def __init__(
        self,
        topic: str,
        *,
        callback: Callable[[NDArray[np.float64], float], None] | None = None,
        node: Any = None,
    ) -> None:
        from std_msgs.msg import Float64MultiArray

        self.topic = topic
        self.callback = callback
        self.count = 0
        self._latest: tuple[NDArray[np.float64], float] | None = None
        self._node = node if node is not None else _script_node()
        self._sub = self._node.create_subscription(
            Float64MultiArray, topic, self._on_msg, 10
        )

    def _on_msg(self, m: Any) -> None:
        q = np.array(m.data, dtype=np.float64)
        rx = time.monotonic()
        self._latest = (q, rx)
        self.count += 1
        if self.callback is not None:
            self.callback(q, rx)

    def latest_command(self) -> tuple[NDArray[np.float64], float] | None:
        """``(q, received)`` of the newest command."""
        return self._latest

    def close(self) -> None:
        """Destroy the subscription."""
        self._node.destroy_subscription(self._sub)


class _Ros2ExecServer(abc.ABC):
    """rclpy ActionServer around the core; one goal at a time, a new goal preempts."""

    def __init__(
        self,
        action_type: Any,
        name: str,
        robot_name: str,
        *,
        controller: str | None,
        command_topic: str | None,
        state_topic: str | None,
        degrees: bool,
        stream_config: StreamConfig | None,
        feedback_rate: float = 50.0,
        node: Any = None,
    ) -> None:
        from rclpy.action import ActionServer, CancelResponse, GoalResponse

        from sloshlab.execution.endpoints import open_endpoints
        from sloshlab.robots import get_robot

        self.robot = get_robot(robot_name)
        self.cfg = stream_config or StreamConfig()
        self.feedback_every = max(1, round(500.0 / feedback_rate))
        n = node if node is not None else _script_node()
        self.node = n
        self.sink, self.source, _, self._closers = open_endpoints(
            _OnNode(n),
            joint_names=tuple(self.robot.joint_names),
            command_topic=command_topic,
            state_topic=state_topic,
            controller=controller,
            degrees=degrees,
        )
        self._GoalResponse, self._CancelResponse = GoalResponse, CancelResponse
        self._active: Streamer | None = None
        self._prepared: dict[int, Any] = {}
        self.server = ActionServer(
            n,
            action_type,
            name,
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            cancel_callback=self._on_cancel,
        )

    @abc.abstractmethod
    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Check a goal against the robot and the current joints: ``(code, text, prepared)``."""

    @abc.abstractmethod
    def make_result(self, code: int, text: str) -> Any:
        """Build the action's result message for an outcome code and text."""

    @abc.abstractmethod
    def make_feedback(
        self, k: int, q: NDArray[np.float64], fb: JointState | None, prep: Any
    ) -> Any:
        """Build the action's feedback message at stream cycle ``k``."""

    #: Result codes per outcome (:data:`.goal.FJT_CODES` or :data:`.goal.EE_CODES`).
    goal_codes: Any = None

    def _prepare_now(self, goal: Any) -> tuple[int, str, Any]:
        st = self.source.latest()
        if st is None:
            return (
                -1,
                f"no joint state on {getattr(self.source, 'topic', 'the state topic')}",
                None,
            )
        try:
            return self.prepare(goal, st.ordered(self.robot.joint_names))
        except Exception as err:  # noqa: BLE001 - a goal that cannot be read is rejected
            return -1, f"cannot read the goal: {err}", None

    def _on_goal(self, goal: Any) -> Any:
        if self._active is not None:
            self._active.abort("preempted by a new goal")
        code, _, prep = self._prepare_now(goal)
        if code != 0 or prep is None:
            return self._GoalResponse.REJECT
        self._prepared[id(goal)] = prep
        return self._GoalResponse.ACCEPT

    def _on_cancel(self, _gh: Any) -> Any:
        if self._active is not None:
            self._active.cancel("canceled by the client; the arm decelerated to rest")
        return self._CancelResponse.ACCEPT

    def _execute(self, gh: Any) -> Any:
        from sloshlab.execution.goal import FJT_CODES, execute_goal

        prep = self._prepared.pop(id(gh.request), None)
        if (
            prep is None
        ):  # accepted earlier, but the state may have changed: prepare again
            code, text, prep = self._prepare_now(gh.request)
            if code != 0 or prep is None:
                gh.abort()
                return self.make_result(code or -1, text)

        def feedback(k: int, q: NDArray[np.float64], fb: JointState | None) -> None:
            gh.publish_feedback(self.make_feedback(k, q, fb, prep))

        def attach(st: Streamer) -> None:
            self._active = st

        try:
            out = execute_goal(
                prep,
                self.sink,
                self.source,
                self.robot,
                stream_config=self.cfg,
                codes=self.goal_codes or FJT_CODES,
                feedback=feedback,
                feedback_every=self.feedback_every,
                on_streamer=attach,
            )
        finally:
            self._active = None
        if out.status == "canceled":
            gh.canceled()
        elif out.status == "aborted":
            gh.abort()
        else:
            gh.succeed()
        return self.make_result(out.error_code, out.error_string)

    def close(self) -> None:
        """Destroy the action server and endpoints."""
        self.server.destroy()
        for c in self._closers:
            c.close()


class FollowJointTrajectoryServer(_Ros2ExecServer):
    """control_msgs/action/FollowJointTrajectory with the ros2_control rules (:mod:`.jtc`)."""

    def __init__(
        self,
        name: str = "pos_joint_traj_controller/follow_joint_trajectory",
        robot_name: str = "smartsix",
        **kw: Any,
    ) -> None:
        from control_msgs.action import FollowJointTrajectory

        self.Action = FollowJointTrajectory
        super().__init__(FollowJointTrajectory, name, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Translate and apply :func:`.jtc.prepare_goal`."""
        tr = goal.trajectory

        def dur(d: Any) -> float:
            return float(d.sec + 1e-9 * d.nanosec)

        g = jtc.TrajectoryGoal(
            tuple(tr.joint_names),
            [dur(p.time_from_start) for p in tr.points],
            [list(p.positions) for p in tr.points],
            [list(p.velocities) for p in tr.points],
            [list(p.accelerations) for p in tr.points],
            jtc.tolerances_from_msgs(goal.path_tolerance),
            jtc.tolerances_from_msgs(goal.goal_tolerance),
            dur(goal.goal_time_tolerance),
            float(tr.header.stamp.sec + 1e-9 * tr.header.stamp.nanosec),
        )
        p = jtc.prepare_goal(g, self.robot, q_now, now=time.time())
        return p.error_code, p.error_string, p

    def make_result(self, code: int, text: str) -> Any:
        """FollowJointTrajectory.Result."""
        return self.Action.Result(error_code=code, error_string=text)

    def make_feedback(
        self, k: int, q: NDArray[np.float64], fb: JointState | None, prep: Any
    ) -> Any:
        """FollowJointTrajectory.Feedback with desired/actual/error."""
        from trajectory_msgs.msg import JointTrajectoryPoint

        f = self.Action.Feedback(joint_names=list(self.robot.joint_names))
        f.desired = JointTrajectoryPoint(positions=list(q))
        if fb is not None:
            a = fb.ordered(self.robot.joint_names)
            f.actual = JointTrajectoryPoint(positions=list(a))
            f.error = JointTrajectoryPoint(positions=list(q - a))
        return f


class EETrajectoryServer(_Ros2ExecServer):
    """sloshlab_interfaces/action/ExecuteEETrajectory: the thesis' ROS 2 action (§3.2.3)."""

    def __init__(
        self,
        name: str = "execute_ee_trajectory",
        robot_name: str = "smartsix",
        *,
        tool: NDArray[np.float64] | None = None,
        **kw: Any,
    ) -> None:
        from sloshlab_interfaces.action import ExecuteEETrajectory

        from sloshlab.execution.goal import EE_CODES

        self.Action = ExecuteEETrajectory
        self.tool = tool
        self.goal_codes = EE_CODES
        super().__init__(ExecuteEETrajectory, name, robot_name, **kw)

    def prepare(self, goal: Any, q_now: NDArray[np.float64]) -> tuple[int, str, Any]:
        """Null first pose, compose with FK, IK (:func:`.ee_action.plan_ee_goal`)."""
        plan = ee_action.plan_ee_goal(
            self.robot,
            np.array(  # builtin_interfaces/Duration[]
                [float(d.sec + 1e-9 * d.nanosec) for d in goal.time_from_start],
                dtype=np.float64,
            ),
            ee_action.poses_from_msgs(goal.poses),
            q_now,
            tool=self.tool,
        )
        return plan.error_code, plan.error_string, plan

    def make_result(self, code: int, text: str) -> Any:
        """ExecuteEETrajectory.Result."""
        return self.Action.Result(error_code=code, error_string=text)

    def make_feedback(
        self, k: int, q: NDArray[np.float64], fb: JointState | None, prep: Any
    ) -> Any:
        """ExecuteEETrajectory.Feedback."""
        f = self.Action.Feedback(index=k, desired_positions=list(q))
        # [s] -> builtin_interfaces/Duration, rounded to the nanosecond
        sec, nanosec = divmod(round(k * prep.trajectory.dt * 1e9), 1_000_000_000)
        f.time_from_start.sec, f.time_from_start.nanosec = sec, nanosec
        if fb is not None:
            f.actual_positions = list(fb.ordered(self.robot.joint_names))
        return f


def send_fjt_goal(
    t: Sequence[float] | NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    joint_names: Sequence[str],
    name: str = "pos_joint_traj_controller/follow_joint_trajectory",
    timeout: float = 60.0,
) -> tuple[bool, int, str]:
    """Send a FollowJointTrajectory goal with rclpy; return ``(accepted, error_code, error_string)``."""
    from control_msgs.action import FollowJointTrajectory
    from rclpy.action import ActionClient
    from trajectory_msgs.msg import JointTrajectoryPoint

    n = node()
    client = ActionClient(n, FollowJointTrajectory, name)
    if not client.wait_for_server(timeout_sec=min(timeout, 10.0)):
        msg = f"no FollowJointTrajectory server at {name}"
        raise RosError(msg)
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = list(joint_names)
    for tk, qk in zip(t, q, strict=True):
        pt = JointTrajectoryPoint(positions=[float(x) for x in qk])
        pt.time_from_start.sec = int(tk)
        pt.time_from_start.nanosec = int(round((float(tk) - int(tk)) * 1e9))
        goal.trajectory.points.append(pt)
    end = time.monotonic() + timeout

    def wait(fut: Any) -> Any:
        while not fut.done():
            if time.monotonic() > end:
                msg = f"the goal on {name} did not finish within {timeout:g} s"
                raise RosError(msg)
            time.sleep(0.005)
        return fut.result()

    handle = wait(client.send_goal_async(goal))
    if not handle.accepted:
        client.destroy()
        return False, jtc.INVALID_GOAL, "rejected"
    res = wait(handle.get_result_async()).result
    client.destroy()
    return True, int(res.error_code), str(res.error_string)


# ------------------------------------------------------------------ composable nodes
def _node_params(n: Any, spec: Sequence[Any]) -> dict[str, Any]:
    """Read a component's parameters by name; refuse unknown ones (did-you-mean)."""
    from sloshlab.execution.params import check_params

    given = {
        name: p.value
        for name, p in n.get_parameters_by_prefix("").items()
        if name != "use_sim_time"
    }
    where = f"parameters of node {n.get_fully_qualified_name()}"
    values = check_params(where, given, spec)
    return {p.name: values.get(p.name, p.default) for p in spec}


@functools.cache
def node_classes() -> SimpleNamespace:
    """Return the rclpy components: ``DriverNode``, ``FollowJointTrajectoryNode``, ``EETrajectoryNode``.

    Each is an ``rclpy.node.Node`` subclass, constructed as ``Cls(node_name=...,
    namespace=..., **node_kwargs)`` (``parameter_overrides``, ``cli_args``, ... go to
    ``Node``). Their options are ROS parameters (declared from the overrides, checked
    against :data:`sloshlab.execution.params.DRIVER_PARAMS` / ``SERVER_PARAMS`` plus
    ``tool_offset_m`` for the EE server); topic and action names are relative, so the
    node's namespace and the remapping rules apply. Several can share one executor
    (:func:`spin_nodes`); ``destroy_node()`` closes what a node opened.

    Untested here: rclpy cannot be installed on the development machine.

    Raises
    ------
    MissingDependencyError
        Without rclpy.
    """
    require("rclpy", extra="ros", purpose="sloshlab.execution.ros2 (install ROS 2)")
    from rclpy.node import Node

    from sloshlab.execution.params import DRIVER_PARAMS, SERVER_PARAMS, Param

    node_kw = {
        "allow_undeclared_parameters": True,
        "automatically_declare_parameters_from_overrides": True,
    }

    class _ServerNode(Node):  # type: ignore[misc]
        server_cls: Any = None
        default_name = ""
        extra: tuple[Param, ...] = ()

        def __init__(self, node_name: str, **kw: Any) -> None:
            super().__init__(node_name, **{**node_kw, **kw})
            p = _node_params(self, (*SERVER_PARAMS, *self.extra))
            self.params = p
            cfg = StreamConfig(
                overrun=p["overrun"],
                max_lateness=p["max_lateness_ms"] * 1e-3,
                watchdog_timeout=p["watchdog_ms"] * 1e-3
                if p["watchdog_ms"] > 0
                else None,
            )
            self.action_name = str(p["action_name"] or self.default_name)
            self.server = self.make_server(
                self.action_name,
                p["robot"],
                node=self,
                controller=p["controller"],
                command_topic=p["command_topic"],
                state_topic=p["state_topic"],
                degrees=p["topic_degrees"],
                stream_config=cfg,
                feedback_rate=p["feedback_rate_hz"],
            )
            self.get_logger().info(
                f"{type(self).__name__} ready on {self.resolve_topic_name(self.action_name)}"
            )

        def make_server(self, *a: Any, **kw: Any) -> Any:
            return self.server_cls(*a, **kw)

        def destroy_node(self) -> None:
            self.server.close()
            super().destroy_node()

    class FollowJointTrajectoryNode(_ServerNode):
        """control_msgs/action/FollowJointTrajectory server as a component."""

        server_cls = FollowJointTrajectoryServer
        default_name = "pos_joint_traj_controller/follow_joint_trajectory"

        def __init__(self, node_name: str = "fjt_action_server", **kw: Any) -> None:
            super().__init__(node_name, **kw)

    class EETrajectoryNode(_ServerNode):
        """sloshlab_interfaces/action/ExecuteEETrajectory server as a component."""

        server_cls = EETrajectoryServer
        default_name = "execute_ee_trajectory"
        extra = (Param("tool_offset_m", "tool_offset_m", "floats", [0.0, 0.0, 0.0]),)

        def __init__(self, node_name: str = "ee_action_server", **kw: Any) -> None:
            super().__init__(node_name, **kw)

        def make_server(self, *a: Any, **kw: Any) -> Any:
            from sloshlab.robots import Tool

            off = self.params["tool_offset_m"]
            if len(off) != 3:
                msg = f"tool_offset_m must be [x, y, z] in m, got {off}"
                raise RosError(msg)
            return EETrajectoryServer(*a, tool=Tool.from_offset(off).flange2tcp, **kw)

    class DriverNode(Node):  # type: ignore[misc]
        """The simulated C4G driver (:class:`.driver.SimulatedDriver`) as a component.

        Commands on ``comau_smart_six/joint_command`` (or ``NAME/commands`` with the
        ``controller`` parameter), states on ``comau_smart_six/joint_states`` (or
        ``joint_states``) at ``rate_hz``, alarms in the node's log.
        """

        def __init__(
            self, node_name: str = "comau_smart_six_driver", **kw: Any
        ) -> None:
            super().__init__(node_name, **{**node_kw, **kw})
            from sloshlab.execution.core import (
                DRIVER_COMMAND_TOPIC,
                DRIVER_STATE_TOPIC,
                JOINT_STATES_TOPIC,
                controller_commands_topic,
            )
            from sloshlab.execution.driver import DriverConfig, SimulatedDriver
            from sloshlab.robots import get_robot

            p = _node_params(self, DRIVER_PARAMS)
            self.robot = get_robot(p["robot"])
            cfg = DriverConfig(
                dt=1.0 / p["rate_hz"],
                deadline=p["deadline_ms"] * 1e-3,
                acceleration=p["acceleration_limits"],
            )
            q0 = self.robot.start_configurations.get("matrix2024", self.robot.home)
            self.driver = SimulatedDriver(
                self.robot, np.asarray(q0, dtype=np.float64), cfg
            )
            self._lock = threading.Lock()
            self._n_alarms = 0
            ctrl = p["controller"]
            deg = bool(p["topic_degrees"]) and ctrl is None
            self._cmd: Any
            if ctrl is not None:
                self._cmd = CommandArraySubscriber(
                    p["command_topic"] or controller_commands_topic(ctrl),
                    callback=lambda q, _rx: self._command(q),
                    node=self,
                )
            else:
                self._cmd = JointStateSubscriber(
                    p["command_topic"] or DRIVER_COMMAND_TOPIC,
                    callback=lambda st: self._command(
                        st.ordered(self.robot.joint_names) if st.name else st.position
                    ),
                    degrees=deg,
                    node=self,
                )
            self._pub = JointStatePublisher(
                p["state_topic"]
                or (JOINT_STATES_TOPIC if ctrl else DRIVER_STATE_TOPIC),
                self.robot.joint_names,
                degrees=deg,
                node=self,
            )
            self._timer = self.create_timer(cfg.dt, self._cycle)

        def _command(self, q: Any) -> None:
            with self._lock:
                self.driver.command(np.asarray(q, dtype=np.float64))

        def _cycle(self) -> None:
            with self._lock:
                q = self.driver.step()
            if self.driver.dead:
                return
            self._pub.publish(
                JointState(0.0, tuple(self.robot.joint_names), q, self.driver.v.copy())
            )
            while self._n_alarms < len(self.driver.alarms):
                self.get_logger().warning(
                    f"driver alarm: {self.driver.alarms[self._n_alarms].text}"
                )
                self._n_alarms += 1

        def destroy_node(self) -> None:
            self.destroy_timer(self._timer)
            self._cmd.close()
            self._pub.close()
            super().destroy_node()

    return SimpleNamespace(
        DriverNode=DriverNode,
        FollowJointTrajectoryNode=FollowJointTrajectoryNode,
        EETrajectoryNode=EETrajectoryNode,
    )


def spin_nodes(nodes: Sequence[Any]) -> None:
    """Spin components on one multi-threaded executor until Ctrl-C; then destroy them.

    A goal's streaming thread and the state subscription of the same node need more
    than one thread, hence ``MultiThreadedExecutor``.
    """
    require("rclpy", extra="ros", purpose="sloshlab.execution.ros2 (install ROS 2)")
    from rclpy.executors import MultiThreadedExecutor

    ex = MultiThreadedExecutor()
    for n in nodes:
        ex.add_node(n)
    try:
        ex.spin()
    except KeyboardInterrupt:
        pass
    finally:
        for n in nodes:
            n.destroy_node()
        ex.shutdown()
