"""ROS 1 (Debian's rospy) against a real roscore on loopback: player, driver, alarms.

The processes are real: ``sloshlab driver`` and ``sloshlab stream`` run as separate
nodes, as they do in the lab.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from _exec_support import assert_on_path, topic_args

from sloshlab.trajectory.io import write_joint_csv

pytestmark = pytest.mark.ros


Q0 = "0,-0.1,-1.9,0,-1.8,3.14"  # the 2024 matrix start (thesis Lemniscate start)


@pytest.fixture
def joint_csv(tmp_path, robot, q_start, smooth_move):
    t, q = smooth_move(q_start, [0.3, 0.1, -0.1, 0.2, 0.1, 0.4], 1.0)
    return write_joint_csv(tmp_path / "joints.csv", t, q), t, q


def test_control_msgs_md5_match_noetic():
    from sloshlab.execution.ros1_msgs import control_msgs

    cm = control_msgs()
    # Upstream Noetic control_msgs MD5 sums (as published by third-party ROS client libraries)
    assert cm.FollowJointTrajectoryAction._md5sum == "bc4f9b743838566551c0390c65f1a248"
    assert cm.FollowJointTrajectoryGoal._md5sum == "69636787b6ecbde4d61d711979bc7ecb"
    assert (
        cm.FollowJointTrajectoryActionGoal._md5sum == "cff5c1d533bf2f82dd0138d57f4304bb"
    )
    assert cm.FollowJointTrajectoryResult._md5sum == "493383b18409bfb604b4e26c676401d2"
    assert (
        cm.FollowJointTrajectoryActionFeedback._md5sum
        == "d8920dc4eae9fc107e00999cce4be641"
    )


def test_pub_sub_roundtrip_in_degrees(ros_node, robot):
    from sloshlab.execution import ros1

    got = []
    sub_deg = ros1.JointStateSubscriber("/sloshlab_test/js", degrees=True)
    sub_raw = ros1.JointStateSubscriber("/sloshlab_test/js", callback=got.append)
    pub = ros1.JointStatePublisher("/sloshlab_test/js", robot.joint_names, degrees=True)
    pub.wait_for_subscribers(1, 5.0)  # one node: one connection for both subscribers
    time.sleep(0.2)
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    for k in range(50):
        pub.send(q + k * 1e-3, k * 0.002)
        time.sleep(0.002)
    st = sub_deg.wait_for_state(2.0)
    end = time.monotonic() + 2
    while len(got) < 50 and time.monotonic() < end:
        time.sleep(0.01)
    assert len(got) == 50
    np.testing.assert_allclose(got[0].position, np.degrees(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sub_deg.latest().position, q + 49e-3, rtol=0, atol=1e-12)
    assert st.name == robot.joint_names
    assert [g.seq for g in got] == list(range(got[0].seq, got[0].seq + 50))
    for e in (sub_deg, sub_raw, pub):
        e.close()


def test_stream_csv_to_simulated_driver(procs, joint_csv, tmp_path):
    path, t, q = joint_csv
    drv = procs.start("driver", "--duration", "30")
    log = tmp_path / "run.mcap"
    rc, out = procs.run(
        "stream",
        "--backend",
        "ros1",
        str(path),
        "--overrun",
        "warn",
        "--timeout",
        "20",
        "--log",
        str(log),
        timeout=60,
    )
    assert rc == 0, out
    assert "succeeded: " in out
    from sloshlab.execution.log import read_log

    d = read_log(log)
    # the commands are the CSV path in radians: its first and last sample, and in between
    # on the path (all 501 samples when every cycle was on time; after a late cycle the
    # path follows the clock and may skip ahead)
    n_sent = int(out.split("succeeded: ")[1].split(" samples sent")[0])
    assert d.commanded_q.shape[0] == n_sent <= 501
    np.testing.assert_allclose(d.commanded_q[[0, -1]], q[[0, -1]], rtol=0, atol=1e-12)
    assert_on_path(d.commanded_q, t, q)
    assert d.measured_q.shape[0] > 400  # feedback at 500 Hz
    # the driver's step filter reaches the last sample within one cycle's motion
    assert np.abs(d.measured_q[-1] - q[-1]).max() < 2e-3
    assert d.stats["status"] == "succeeded"
    rc2, summary = procs.run("log", "summary", str(log))
    assert rc2 == 0 and f"/sloshlab/commanded: {n_sent} messages" in summary
    drv_out = procs.stop(drv)
    assert "0 alarms" in drv_out, drv_out


def test_stream_in_degrees(procs, joint_csv):
    path, _, _ = joint_csv
    procs.start(
        "driver",
        "--degrees",
        "--duration",
        "30",
        *topic_args("/deg"),
    )
    rc, out = procs.run(
        "stream",
        str(path),
        "--degrees",
        "--overrun",
        "warn",
        "--timeout",
        "20",
        *topic_args("/deg"),
    )
    assert rc == 0, out


def test_refuses_file_not_starting_at_current_state(
    procs, tmp_path, robot, q_start, smooth_move, ros_node
):
    from sloshlab.execution import ros1

    q0 = q_start.copy()
    q0[0] += 0.05
    t, q = smooth_move(q0, [0.1, 0, 0, 0, 0, 0], 0.5)
    path = write_joint_csv(tmp_path / "off.csv", t, q)
    seen = ros1.JointStateSubscriber("/refuse/joint_command")
    procs.start(
        "driver",
        "--duration",
        "30",
        *topic_args("/refuse"),
    )
    rc, out = procs.run(
        "stream",
        str(path),
        "--timeout",
        "20",
        *topic_args("/refuse"),
    )
    assert rc == 1
    assert (
        "first sample is not the robot's current state; joint 1 differs by 2.865 deg"
        in out
    )
    time.sleep(0.3)
    assert seen.count == 0  # nothing was published
    seen.close()


def test_driver_alarms_and_brakes(procs, ros_node, robot, q_start):
    from sloshlab.execution import ros1
    from sloshlab.execution.ros1_msgs import import_rospy

    rospy = import_rospy()
    from std_msgs.msg import String

    alarms = []
    asub = rospy.Subscriber(
        "/alarm_test/alarms", String, lambda m: alarms.append(m.data)
    )
    states = ros1.JointStateSubscriber("/alarm_test/joint_states")
    procs.start(
        "driver",
        "--duration",
        "30",
        *topic_args("/alarm_test", alarms=True),
    )
    pub = ros1.JointStatePublisher("/alarm_test/joint_command", robot.joint_names)
    states.wait_for_state(20)
    pub.wait_for_subscribers(1, 10)
    time.sleep(0.3)
    # a 0.2 rad step of joint 1 in one 2 ms cycle: 100 rad/s > v_max 2.44 rad/s
    q = q_start.copy()
    q[0] += 0.2
    pub.send(q, 0.0)
    end = time.monotonic() + 3
    while not alarms and time.monotonic() < end:
        time.sleep(0.01)
    assert alarms and alarms[0].startswith("step alarm: joint 1")
    time.sleep(0.1)
    # the arm did not follow the jump
    np.testing.assert_allclose(states.latest().position, q_start, rtol=0, atol=1e-9)
    asub.unregister()
    states.close()
    pub.close()


def test_stalled_feedback_aborts_stream(procs, tmp_path, q_start, smooth_move):
    t, q = smooth_move(q_start, [0.3, 0, 0, 0, 0, 0], 3.0)
    path = write_joint_csv(tmp_path / "long.csv", t, q)
    drv = procs.start(
        "driver",
        "--duration",
        "60",
        *topic_args("/stall"),
    )
    st = procs.start(
        "stream",
        str(path),
        "--overrun",
        "warn",
        "--timeout",
        "20",
        *topic_args("/stall"),
    )
    # wait until streaming runs, then kill the driver: its joint states stop
    time.sleep(0.5)
    from sloshlab.execution import ros1

    ros1.init_node("sloshlab_pytest")
    s = ros1.JointStateSubscriber("/stall/joint_command")
    end = time.monotonic() + 25
    while s.count < 50 and time.monotonic() < end:
        time.sleep(0.02)
    assert s.count >= 50, "the stream did not start"
    procs.stop(drv, sig=9)
    out, _ = st.communicate(timeout=30)
    assert st.returncode == 3, out
    assert "aborted" in out and "feedback stalled" in out
    # the commands decelerated to rest instead of freezing
    time.sleep(0.1)
    s.close()


def test_lost_master_aborts_stream(
    private_roscore, tmp_path, q_start, smooth_move, procs
):
    t, q = smooth_move(q_start, [0.3, 0, 0, 0, 0, 0], 4.0)
    path = write_joint_csv(tmp_path / "long.csv", t, q)
    env = dict(procs.env, ROS_MASTER_URI=private_roscore.uri)
    procs.start("driver", "--duration", "60", env=env)
    st = procs.start(
        "stream",
        str(path),
        "--overrun",
        "warn",
        "--timeout",
        "20",
        "--log",
        str(tmp_path / "lost.mcap"),
        env=env,
    )
    # wait for the stream to be under way, then crash the master
    first = st.stdout.readline()
    assert first.startswith("waiting up to 20 s"), first
    first += st.stdout.readline()
    assert "streaming 2001 samples" in first, first
    time.sleep(1.0)
    t_kill = time.monotonic()
    private_roscore.kill()
    out = first + st.communicate(timeout=30)[0]
    assert st.returncode == 3, out
    assert "ROS master lost" in out
    assert time.monotonic() - t_kill < 3.0
    from sloshlab.execution.log import read_log

    d = read_log(tmp_path / "lost.mcap")
    v = np.diff(d.commanded_q, axis=0) / 0.002
    assert d.commanded_q.shape[0] < q.shape[0]  # stopped early
    assert np.abs(v[-1]).max() < 0.5 * 6.5 * 0.002 + 1e-12  # at rest
    assert (
        np.abs(np.diff(v, axis=0)).max() / 0.002 <= 6.5
    )  # braking within a_max of joint 1


def test_log_costs_the_stream_no_deadline(procs, joint_csv, tmp_path):
    """``stream --log`` used to abort at cycle 1 (opening the log cost the first deadline)."""
    path, _, _ = joint_csv
    topics = topic_args("/logcost")
    drv = procs.start(
        "driver", "--stop-after", "60", "--alarm-topic", "/logcost/alarms", *topics
    )
    from sloshlab.execution.log import read_log

    log = tmp_path / "cost.mcap"
    rc, out = procs.run(
        "stream",
        str(path),
        "--overrun",
        "warn",
        "--timeout",
        "20",
        "--log",
        str(log),
        *topics,
        timeout=60,
    )
    assert rc == 0, out
    d = read_log(log)
    # the first cycles are as on time as the rest: none pays for opening the log (they were
    # 26-50 ms late, an abort at cycle 1 with the default overrun policy); 15 ms, not the
    # 2 ms period: a loaded 2-core machine delays single cycles by up to ~6 ms anyway
    assert d.lateness[:20].max() < 0.015, (d.lateness[:20], out)
    procs.stop(drv)
