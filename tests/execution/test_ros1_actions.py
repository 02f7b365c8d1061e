"""actionlib servers against the simulated driver: FollowJointTrajectory and the EE action."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from _exec_support import REPO, Procs, topic_args

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def servers(ros_master, ros_node):
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO / "src"),
        ROS_MASTER_URI=ros_master,
        ROS_IP="127.0.0.1",
        ROS_HOSTNAME="127.0.0.1",
    )
    pr = Procs(env)
    topics = topic_args("/act")
    pr.start("driver", "--duration", "120", *topics)
    fjt = pr.start(
        "action",
        "fjt-server",
        "--overrun",
        "warn",
        "--duration",
        "120",
        "--ns",
        "/act/follow_joint_trajectory",
        *topics,
    )
    ee = pr.start(
        "action",
        "ee-server",
        "--overrun",
        "warn",
        "--duration",
        "120",
        "--ns",
        "/act/ee",
        "--tool",
        "0,0,0.08",
        *topics,
    )
    for p in (fjt, ee):
        line = p.stdout.readline()
        assert "ready" in line, line
    from sloshlab.execution import ros1

    states = ros1.JointStateSubscriber("/act/joint_states")
    states.wait_for_state(20)
    yield states
    states.close()
    pr.close()


def _current(states, robot):
    time.sleep(0.05)
    return states.latest().ordered(robot.joint_names)


def test_fjt_goal_succeeds_with_feedback(servers, robot):
    from sloshlab.execution.ros1_actions import send_fjt_goal

    q0 = _current(servers, robot)
    q1 = q0 + np.array([0.1, 0.05, -0.05, 0.1, 0.05, 0.1])
    out = send_fjt_goal(
        [0.5, 1.0],
        np.array([0.5 * (q0 + q1), q1]),
        joint_names=robot.joint_names,
        ns="/act/follow_joint_trajectory",
        timeout=30,
    )
    assert out.ok, out
    assert out.n_feedback >= 20  # 50 Hz for 1 s
    np.testing.assert_allclose(_current(servers, robot), q1, rtol=0, atol=1e-3)


def test_fjt_rejections(servers, robot):
    from sloshlab.execution.ros1_actions import send_fjt_goal

    q0 = _current(servers, robot)
    names = ["a", "b", "c", "d", "e", "f"]
    out = send_fjt_goal(
        [1.0], np.array([q0]), joint_names=names, ns="/act/follow_joint_trajectory"
    )
    assert (
        out.state == "REJECTED"
        and out.error_code == -2
        and "do not match" in out.error_string
    )
    out = send_fjt_goal(
        [1.0, 1.0],
        np.array([q0, q0]),
        joint_names=robot.joint_names,
        ns="/act/follow_joint_trajectory",
    )
    assert (
        out.state == "REJECTED"
        and out.error_code == -1
        and "strictly increasing" in out.error_string
    )
    fast = q0 + np.array([1.0, 0, 0, 0, 0, 0])
    out = send_fjt_goal(
        [0.05],
        np.array([fast]),
        joint_names=robot.joint_names,
        ns="/act/follow_joint_trajectory",
    )
    assert out.state == "REJECTED" and "exceeds v_max/2" in out.error_string
    # nothing moved
    np.testing.assert_allclose(_current(servers, robot), q0, rtol=0, atol=1e-9)


def test_fjt_cancel_decelerates_to_rest(servers, robot):
    from sloshlab.execution.ros1_actions import send_fjt_goal

    q0 = _current(servers, robot)
    q1 = q0 + np.array([0.5, 0, 0, 0, 0, 0])
    # 4 s goal canceled 1.5 s after sending (a loaded machine may take a few hundred ms
    # to start it): the arm must stop partway, at rest
    out = send_fjt_goal(
        [4.0],
        np.array([q1]),
        joint_names=robot.joint_names,
        ns="/act/follow_joint_trajectory",
        cancel_after=1.5,
        timeout=30,
    )
    assert out.state == "PREEMPTED", out
    a = _current(servers, robot)
    time.sleep(0.2)
    b = _current(servers, robot)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)  # at rest
    assert q0[0] + 0.01 < b[0] < q1[0] - 0.01, out  # stopped partway


def _ee_move(n=751, dz=0.04):
    t = np.arange(n) * 0.002
    s = 0.5 * (1 - np.cos(np.pi * t / t[-1]))
    poses = np.zeros((n, 7))
    poses[:, 6] = 1.0
    poses[:, 2] = dz * s
    poses[:, 1] = -0.02 * s
    return t, poses


def test_ee_goal_executes_relative_to_current_pose(servers, robot):
    from sloshlab.execution.ros1_actions import send_ee_goal
    from sloshlab.robots import Tool

    tool = Tool.from_offset((0, 0, 0.08))
    q0 = _current(servers, robot)
    t, poses = _ee_move()
    fbs = []
    out = send_ee_goal(t, poses, ns="/act/ee", feedback_cb=fbs.append, timeout=30)
    assert out.ok, out
    assert len(fbs) >= 30 and fbs[-1].index > fbs[0].index
    # time_from_start is a duration (as in the goal): the sample's time at the C4G's
    # 2 ms, to the nanosecond (rospy's Duration.from_sec would be 1 ns short for some)
    for fb in fbs:
        d = fb.time_from_start
        assert (d.secs, d.nsecs) == divmod(fb.index * 2_000_000, 10**9), fb.index
    q1 = _current(servers, robot)
    d = robot.fk(q1, tool=tool)[:3, 3] - robot.fk(q0, tool=tool)[:3, 3]
    np.testing.assert_allclose(d, [0.0, -0.02, 0.04], rtol=0, atol=1e-4)


def test_ee_goal_not_null_start_is_rejected(servers, robot):
    from sloshlab.execution.ros1_actions import send_ee_goal

    t, poses = _ee_move()
    poses[:, 0] += 0.01
    out = send_ee_goal(t, poses, ns="/act/ee")
    assert (
        out.state == "REJECTED"
        and out.error_code == -2
        and "null pose" in out.error_string
    )


def test_ee_goal_cancel(servers, robot):
    from sloshlab.execution.ros1_actions import send_ee_goal

    t, poses = _ee_move(n=1501, dz=0.08)
    out = send_ee_goal(t, poses, ns="/act/ee", cancel_after=1.0, timeout=30)
    assert out.state == "PREEMPTED" and out.error_code == -6


def test_ee_client_cli_sends_a_lab_csv(servers, robot, tmp_path):
    from sloshlab.trajectory.io import write_ee_csv

    t, poses = _ee_move(n=401, dz=-0.02)
    path = write_ee_csv(tmp_path / "ee.csv", t, poses, layout="thesis")
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    pr = Procs(env)
    try:
        rc, out = pr.run(
            "action", "ee-client", str(path), "--ns", "/act/ee", "--timeout", "30"
        )
    finally:
        pr.close()
    assert rc == 0, out
    assert out.startswith("SUCCEEDED: error_code 0")
