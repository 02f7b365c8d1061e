"""Every long-running command stops safely on SIGINT, SIGTERM and SIGHUP, even inherited ignored.

The commands are started as a background job of a non-interactive shell starts them
(SIGINT ignored, see ``Procs.start``), over a real roscore. Each must exit within 2 s of
the signal, print its summary, leave the arm at rest and its log readable. Then the
action server's monitoring against drivers with injected faults (seized arm, lagging
servo, crashed driver): each goal ends aborted with the right control_msgs code and the
arm at rest.
"""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest
from _exec_support import topic_args

from sloshlab.trajectory.io import write_joint_csv

pytestmark = pytest.mark.ros

STOP_WITHIN = 2.0  # [s] issue 14: "exit within 2 s"


def _stop_and_time(p, sig):
    t0 = time.monotonic()
    os.killpg(p.pid, sig)
    out, _ = p.communicate(timeout=15)
    return out, time.monotonic() - t0


def _wait_line(p, prefix, timeout=30.0):
    end = time.monotonic() + timeout
    lines = []
    while time.monotonic() < end:
        line = p.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith(prefix) or prefix in line:
            return "".join(lines)
    pytest.fail(f"no line with {prefix!r} from the process; got {''.join(lines)!r}")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_driver_stops_on_each_signal(procs, sig):
    ns = f"/stop_drv_{sig.name.lower()}"
    p = procs.start(
        "driver",
        *topic_args(ns, alarms=True),
    )
    from sloshlab.execution import ros1

    ros1.init_node("sloshlab_pytest")
    states = ros1.JointStateSubscriber(f"{ns}/joint_states")
    states.wait_for_state(30)  # it runs
    out, took = _stop_and_time(p, sig)
    states.close()
    assert p.returncode == 0, out
    assert f"driver stopped ({sig.name})" in out and "arm at rest" in out, out
    assert took < STOP_WITHIN, f"{took:.2f} s"
    # the quick exit (cli.main ends a rospy process with os._exit) still unregisters
    # the node: the master lists no publisher of its state topic any more
    import rospy

    published = {name for name, _ in rospy.get_published_topics()}
    assert f"{ns}/joint_states" not in published, sorted(published)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_stream_stops_along_the_path_and_reports(
    procs, tmp_path, q_start, smooth_move, sig
):
    from sloshlab.execution.log import read_log

    ns = f"/stop_st_{sig.name.lower()}"
    topics = topic_args(ns)
    t, q = smooth_move(q_start, [0.4, 0, 0, 0, 0, 0.4], 4.0)
    path = write_joint_csv(tmp_path / "long.csv", t, q)
    procs.start(
        "driver", "--stop-after", "60", "--alarm-topic", f"{ns}/alarms", *topics
    )
    log = tmp_path / "stopped.mcap"
    st = procs.start(
        "stream",
        str(path),
        "--overrun",
        "warn",
        # the signal is what is tested: a loaded machine must not trip the watchdog first
        "--watchdog-ms",
        "1000",
        "--timeout",
        "30",
        "--log",
        str(log),
        *topics,
    )
    first = _wait_line(st, "streaming 2001 samples")
    time.sleep(1.5)  # mid-motion: joints 1 and 6 near their peak speed
    out, took = _stop_and_time(st, sig)
    out = first + out
    assert st.returncode == 128 + sig, out
    assert took < STOP_WITHIN, f"{took:.2f} s"
    assert "canceled: " in out and f"{sig.name} received" in out, out
    assert "before streaming started" not in out
    n_sent = int(out.split("canceled: ")[1].split(" samples sent")[0])
    assert 100 < n_sent < q.shape[0]  # mid-motion (a loaded machine starts it late)
    d = read_log(log)  # complete and readable
    assert d.commanded_q.shape[0] == n_sent
    assert d.stats["status"] == "canceled"
    v = np.diff(d.commanded_q, axis=0) / 0.002
    # decelerated to rest along the path (joint 1 and 6 of the cosine move), no jump
    assert np.abs(v[-1]).max() < 0.5 * 6.5 * 0.002 + 1e-9
    assert np.abs(np.diff(v, axis=0)).max() / 0.002 <= 6.5
    # never faster than twice the planned peak (a catch-up after a late cycle), no jump
    assert np.abs(v).max() < 2 * 0.4 * np.pi / 2 / 4.0 * 1.001


def test_stream_interrupted_before_start_says_nothing_was_sent(
    procs, tmp_path, q_start, smooth_move
):
    t, q = smooth_move(q_start, [0.1, 0, 0, 0, 0, 0], 1.0)
    path = write_joint_csv(tmp_path / "j.csv", t, q)
    # no driver on these topics: stream waits for a joint state
    st = procs.start(
        "stream",
        str(path),
        "--timeout",
        "30",
        "--command-topic",
        "/nobody/cmd",
        "--state-topic",
        "/nobody/js",
    )
    _wait_line(st, "waiting up to 30 s for the robot's joint state")
    time.sleep(0.5)
    out, took = _stop_and_time(st, signal.SIGHUP)
    assert st.returncode == 128 + signal.SIGHUP, out
    assert "SIGHUP before streaming started; nothing was sent" in out
    assert took < STOP_WITHIN


def test_action_server_stops_on_sighup(procs):
    p = procs.start(
        "action",
        "fjt-server",
        "--ns",
        "/stop_srv/fjt",
        *topic_args("/stop_srv"),
    )
    _wait_line(p, "ready")
    out, took = _stop_and_time(p, signal.SIGHUP)
    assert p.returncode == 0, out
    assert "fjt-server stopped (SIGHUP)" in out
    assert took < STOP_WITHIN


@pytest.mark.parametrize(
    ("fault", "code", "text"),
    [
        (("--inject-freeze-after", "0.6"), -4, "path tolerance violated"),
        (("--inject-lag", "0.35"), -4, "path tolerance violated"),
        (("--inject-die-after", "0.6"), -4, "feedback stalled"),
    ],
)
def test_fjt_goal_aborts_on_driver_fault(
    procs, ros_node, robot, q_start, smooth_move, fault, code, text
):
    from sloshlab.execution import ros1
    from sloshlab.execution.ros1_actions import send_fjt_goal

    ns = "/fault_" + fault[0].split("-")[-2]
    topics = topic_args(ns)
    procs.start(
        "driver", "--stop-after", "60", "--alarm-topic", f"{ns}/alarms", *fault, *topics
    )
    srv = procs.start(
        "action", "fjt-server", "--overrun", "warn", "--ns", f"{ns}/fjt", *topics
    )
    _wait_line(srv, "ready")
    cmds = ros1.JointStateSubscriber(f"{ns}/joint_command", callback=None)
    states = ros1.JointStateSubscriber(f"{ns}/joint_states")
    s0 = states.wait_for_state(30).ordered(robot.joint_names)
    # 1 rad of joint 1 in 1.5 s: peak 1.05 rad/s (< v_max/2); 0.35 s late is ~0.3 rad behind
    t, q = smooth_move(s0, [1.0, 0, 0, 0, 0, 0], 1.5)
    seen = []
    cmds.callback = lambda st: seen.append(st.position.copy())
    out = send_fjt_goal(
        t[1:], q[1:], joint_names=robot.joint_names, ns=f"{ns}/fjt", timeout=30
    )
    assert out.state == "ABORTED", out
    assert out.error_code == code, out
    assert text in out.error_string, out
    time.sleep(0.1)
    c = np.array(seen)
    assert 10 < c.shape[0] < q.shape[0]
    v = np.diff(c, axis=0) / 0.002
    assert np.abs(v[-1]).max() < 0.5 * 6.5 * 0.002 + 1e-9  # the commands ended at rest
    if "die" not in fault[0]:  # the arm reports it is at rest
        assert np.abs(states.latest().velocity).max() == 0.0
    cmds.close()
    states.close()


def test_simulated_robot_node_stops_on_sigterm(procs):
    p = procs.start("simulate-robot", "--serve", "ros1", "--start", "matrix2024")
    _wait_line(p, "serving on ros1", timeout=60)
    time.sleep(0.3)
    out, took = _stop_and_time(p, signal.SIGTERM)
    assert p.returncode == 0, out
    assert "stopped (SIGTERM) after" in out, out
    assert took < STOP_WITHIN, f"{took:.2f} s"
