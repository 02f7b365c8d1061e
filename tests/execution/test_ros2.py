"""The rclpy layer. rclpy cannot be installed on this machine: these tests skip, saying why.

Where ROS 2 is sourced (``source /opt/ros/<distro>/setup.bash``; for the EE action also a
colcon-built ``ros/sloshlab_interfaces``), they run against real rclpy nodes.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from sloshlab.execution.ros2 import rclpy_available

OK, REASON = rclpy_available()
pytestmark = [pytest.mark.ros2, pytest.mark.skipif(not OK, reason=REASON)]


@pytest.fixture(scope="module")
def ros2_node():
    from sloshlab.execution import ros2

    n = ros2.node("sloshlab_pytest")
    yield n
    ros2.shutdown()


def test_joint_state_roundtrip(ros2_node, robot):
    from sloshlab.execution import ros2

    got = []
    ros2.JointStateSubscriber("/sloshlab_test/ros2_js", callback=got.append)
    pub = ros2.JointStatePublisher("/sloshlab_test/ros2_js", robot.joint_names)
    pub.wait_for_subscribers(1, 10)
    for k in range(20):
        pub.send(np.full(6, 0.01 * k), 0.0)
        time.sleep(0.002)
    end = time.monotonic() + 5
    while len(got) < 20 and time.monotonic() < end:
        time.sleep(0.01)
    assert len(got) == 20
    np.testing.assert_allclose(got[-1].position, np.full(6, 0.19), rtol=0, atol=1e-12)


def test_fjt_server_rejects_wrong_joints_and_executes(ros2_node, robot, q_start):
    from control_msgs.action import FollowJointTrajectory
    from rclpy.action import ActionClient
    from trajectory_msgs.msg import JointTrajectoryPoint

    from sloshlab.execution import ros2
    from sloshlab.execution.core import JointState

    # a stand-in robot: echo commands as joint states
    state_pub = ros2.JointStatePublisher("/r2/joint_states", robot.joint_names)
    echo = ros2.JointStateSubscriber(
        "/r2/joint_command",
        callback=lambda s: state_pub.publish(
            JointState(0.0, robot.joint_names, s.position)
        ),
    )
    state_pub.publish(JointState(0.0, robot.joint_names, q_start))
    server = ros2.FollowJointTrajectoryServer(
        "/r2/fjt",
        command_topic="/r2/joint_command",
        state_topic="/r2/joint_states",
        controller=None,
        degrees=False,
        stream_config=None,
    )
    client = ActionClient(ros2_node, FollowJointTrajectory, "/r2/fjt")
    assert client.wait_for_server(10)
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = ["a", "b", "c", "d", "e", "f"]
    pt = JointTrajectoryPoint(positions=list(q_start))
    pt.time_from_start.sec = 1
    goal.trajectory.points = [pt]
    fut = client.send_goal_async(goal)
    end = time.monotonic() + 10
    while not fut.done() and time.monotonic() < end:
        time.sleep(0.01)
    assert not fut.result().accepted
    goal.trajectory.joint_names = list(robot.joint_names)
    pt.positions = list(q_start + 0.05)
    fut = client.send_goal_async(goal)
    while not fut.done() and time.monotonic() < end + 10:
        time.sleep(0.01)
    assert fut.result().accepted
    res = fut.result().get_result_async()
    while not res.done() and time.monotonic() < end + 20:
        time.sleep(0.01)
    assert res.result().result.error_code == 0
    server.close()
    echo.close()
    state_pub.close()


def test_components_take_parameters_by_name_and_refuse_unknown_ones(ros2_node):
    from rclpy.parameter import Parameter

    from sloshlab.errors import ConfigError
    from sloshlab.execution import ros2

    c = ros2.node_classes()
    with pytest.raises(ConfigError, match="did you mean 'overrun'"):
        c.FollowJointTrajectoryNode(
            parameter_overrides=[Parameter("overun", value="warn")]
        )
    n = c.FollowJointTrajectoryNode(
        namespace="/cell9", parameter_overrides=[Parameter("overrun", value="warn")]
    )
    assert n.params["overrun"] == "warn" and n.get_namespace() == "/cell9"
    n.destroy_node()
