"""Issue 14, the gaps of the first session, over the real transports against ``sloshlab driver``.

* ``stream --goal-tolerance RAD --goal-time S``: success means the arm ended within the
  goal tolerance of the last sample, ``goal_time`` after it;
* the simulated driver's alarms reach ``stream`` over DDS too (transient-local
  std_msgs/String), and the stream fails naming the alarm, as over ROS 1;
* the ROS 1 action servers run one goal at a time: a preempted goal that is not at rest
  within ``preempt_wait`` makes the new goal rejected, never streamed alongside it;
* the DDS stream QoS keeps every command (keep-all reader history), also into a reader
  that is stopped and GIL-starved while a 500 Hz stream goes on.

Every process is started with SIGINT ignored (``Procs.start``).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _exec_support import Procs, topic_args
from numpy.typing import NDArray

from sloshlab.robots.model import RobotModel
from sloshlab.trajectory.io import write_joint_csv

Move = Callable[..., tuple[NDArray[np.float64], NDArray[np.float64]]]

pytestmark = pytest.mark.ros


def _dds_env(procs: Procs, salt: int) -> dict[str, str]:
    return dict(procs.env, ROS_DOMAIN_ID=str((os.getpid() + salt) % 100 + 120))


# ------------------------------------------------------------- --goal-tolerance / time
def test_stream_goal_tolerance_and_goal_time_flags(
    procs: Procs, tmp_path: Path, q_start: NDArray[np.float64], smooth_move: Move
) -> None:
    # a servo lagging 0.4 s: when the last sample goes out, joint 1 is still
    # 0.4 rad * (1 - s(0.2 s / 0.6 s)) = 0.3 rad short (s: the cosine profile), and
    # 0.1 s later still 0.2 rad; it gets there 0.4 s later
    dq = np.array([0.4, 0, 0, 0, 0, 0])
    t, q = smooth_move(q_start, dq, 0.6)
    fwd = write_joint_csv(tmp_path / "fwd.csv", t, q)
    back = write_joint_csv(tmp_path / "back.csv", t, q[::-1])
    ns = "/gaps_goal"
    # (a loaded machine may starve either process: no watchdog or deadline is tested
    # here, so both are long)
    procs.start(
        "driver", "--stop-after", "90", "--inject-lag", "0.4", "--deadline-ms", "1000",
        *topic_args(ns, alarms=True),
    )  # fmt: skip
    common = ["--overrun", "warn", "--watchdog-ms", "1000", "--timeout", "30"]
    common += topic_args(ns, alarms=True)

    rc, out = procs.run("stream", str(fwd), "--goal-time", "0.1", *common)
    assert rc == 3, out
    assert "the arm did not follow: goal tolerance violated: joint_1 ended" in out, out
    assert "0.1 s after the last point (tolerance 0.0100 rad)" in out, out
    time.sleep(0.8)  # the lagging arm arrives

    rc, out = procs.run("stream", str(back), "--goal-time", "2", *common)
    assert rc == 0, out
    time.sleep(0.8)

    # the same goal time as the first run, a tolerance larger than the whole move: the
    # arm is within it but still on its way (mid-move, ~0.5 rad/s), so it has not
    # followed yet (the check once accepted any position within the tolerance)
    rc, out = procs.run(
        "stream", str(fwd), "--goal-time", "0.1", "--goal-tolerance", "1", *common
    )
    assert rc == 3, out
    assert "the arm did not follow: goal tolerance violated: joint_1 still moves" in out
    time.sleep(0.8)

    # that tolerance and time for the arm to stop: followed
    rc, out = procs.run(
        "stream", str(back), "--goal-time", "2", "--goal-tolerance", "1", *common
    )
    assert rc == 0, out


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--goal-tolerance", "5"], "radians, not degrees"),
        (["--goal-tolerance", "0"], "--goal-tolerance must be a finite angle > 0 rad"),
        (["--goal-tolerance", "nan"], "--goal-tolerance must be a finite angle"),
        (["--goal-time", "-1"], "--goal-time must be a finite time >= 0 s"),
    ],
)
def test_stream_rejects_bad_goal_flags(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], words: str
) -> None:
    from sloshlab.cli.main import main

    rc = main(["stream", str(tmp_path / "none.csv"), *flags])
    err = capsys.readouterr().err
    assert rc != 0 and words in err, err


def test_player_rejects_bad_goal_tolerance(tmp_path: Path) -> None:
    from sloshlab.errors import ConfigError
    from sloshlab.execution.player import stream_joint_csv

    with pytest.raises(
        ConfigError, match=r"goal_tolerance must be an angle in \(0, pi\]"
    ):
        stream_joint_csv(tmp_path / "none.csv", goal_tolerance=math.inf)
    with pytest.raises(ConfigError, match="goal_time must be a finite time >= 0 s"):
        stream_joint_csv(tmp_path / "none.csv", goal_time=-0.1)


# ------------------------------------------------------------- driver alarms, both transports
@pytest.mark.parametrize("backend", ["dds", "ros1"])
def test_stream_fails_naming_the_driver_alarm(
    procs: Procs,
    tmp_path: Path,
    q_start: NDArray[np.float64],
    smooth_move: Move,
    backend: str,
) -> None:
    # a driver whose deadline (1 ms) is shorter than its cycle (2 ms) misses it on the
    # first moving cycle: a real alarm of the driver's own, which it latches and brakes
    t, q = smooth_move(q_start, [0.3, 0, 0, 0, 0, 0.3], 1.0)
    path = write_joint_csv(tmp_path / "j.csv", t, q)
    ns = f"/gaps_alarm_{backend}"
    env = _dds_env(procs, 7) if backend == "dds" else procs.env
    be = ["--backend", backend]
    procs.start(
        "driver",
        *be,
        "--stop-after",
        "60",
        "--deadline-ms",
        "1",
        *topic_args(ns, alarms=True),
        env=env,
    )
    rc, out = procs.run(
        "stream", str(path), *be, "--overrun", "warn", "--watchdog-ms", "1000", "--timeout", "30", *topic_args(ns, alarms=True),
        env=env,
    )  # fmt: skip
    assert rc == 3, out
    assert "driver alarm: deadline missed" in out, out
    assert "aborted" in out, out


def test_dds_alarm_topic_is_latched() -> None:
    # an alarm published before the subscriber joined still arrives (transient-local),
    # and the String sample is std_msgs/msg/String on the wire (rosbags' CDR)
    from rosbags.typesys import Stores, get_typestore

    from sloshlab.execution import dds

    ts = get_typestore(Stores.ROS2_HUMBLE)
    String = ts.types["std_msgs/msg/String"]
    msg = String(data="step alarm: joint 1")
    ref = bytes(ts.serialize_cdr(msg, "std_msgs/msg/String"))
    assert dds._string_type()(data="step alarm: joint 1").serialize() == ref  # noqa: SLF001

    pub = dds.StringPublisher("/sloshlab_test/gaps_latched")
    pub.publish("limit alarm: joint 2")
    got: list[str] = []
    sub = dds.StringSubscriber(
        "/sloshlab_test/gaps_latched", callback=lambda text, _rx: got.append(text)
    )
    end = time.monotonic() + 10
    while not got and time.monotonic() < end:
        time.sleep(0.01)
    sub.close()
    pub.close()
    assert got == ["limit alarm: joint 2"]


# ------------------------------------------------------------- one goal at a time (ROS 1)
def test_ros1_server_runs_one_goal_at_a_time(
    procs: Procs, ros_node: object, robot: RobotModel
) -> None:
    from sloshlab.execution import ros1
    from sloshlab.execution.ros1_actions import (
        FollowJointTrajectoryServer,
        send_fjt_goal,
    )
    from sloshlab.execution.streamer import StreamConfig

    ns = "/gaps_one"
    # (deadline 1 s: a loaded machine may stall the stream; not what is tested here)
    drv = procs.start(
        "driver", "--stop-after", "90", "--deadline-ms", "1000", *topic_args(ns)
    )
    commands: list[float] = []
    tap = ros1.JointStateSubscriber(
        f"{ns}/joint_command", callback=lambda s: commands.append(s.received)
    )
    server = FollowJointTrajectoryServer(
        f"{ns}/fjt",
        command_topic=f"{ns}/joint_command",
        state_topic=f"{ns}/joint_states",
        stream_config=StreamConfig(overrun="warn", watchdog_timeout=1.0),
    )
    try:
        states = server.source
        states.wait_for_state(30)
        q0 = states.latest().ordered(robot.joint_names)
        dq = np.array([0.5, 0, 0, 0, 0, 0.5])
        outcomes: dict[str, Any] = {}

        def first(q1: NDArray[np.float64]) -> None:
            outcomes["first"] = send_fjt_goal(
                [3.0], np.array([q1]), joint_names=robot.joint_names, ns=f"{ns}/fjt",
                timeout=30,
            )  # fmt: skip

        # 1. the preempted goal cannot be at rest within 1 ms: the new one is rejected
        server.preempt_wait = 0.001
        th = threading.Thread(target=first, args=(q0 + dq,))
        th.start()
        time.sleep(1.5)  # moving
        second = send_fjt_goal(
            [3.0], np.array([q0]), joint_names=robot.joint_names, ns=f"{ns}/fjt"
        )
        th.join(30)
        assert second.state == "REJECTED", (second, outcomes)
        assert "did not come to rest within 0.001 s" in second.error_string, second
        assert outcomes["first"].state == "ABORTED", outcomes["first"]
        assert "preempted by a new goal" in outcomes["first"].error_string
        # one stream only: the commands came one per cycle, never two streams' worth
        rate = len(commands) / (commands[-1] - commands[0])
        assert rate < 600, rate
        assert server.wait_idle(10)

        # 2. the default wait: the old goal is brought to rest and aborted, then the new
        # one runs from where the arm stopped
        server.preempt_wait = 10.0
        q_stop = states.latest().ordered(robot.joint_names)
        th = threading.Thread(target=first, args=(q_stop + dq,))
        th.start()
        time.sleep(1.5)
        t_sent = time.monotonic()
        second = send_fjt_goal(
            [3.0], np.array([q_stop]), joint_names=robot.joint_names, ns=f"{ns}/fjt",
            timeout=30,
        )  # fmt: skip
        took = time.monotonic() - t_sent
        th.join(30)
        # the preemption (stop at rest, about 0.3 s) did not wait out the 10 s: the
        # 3 s goal ended well within 10 s (actionlib's lock once made it 13 s)
        assert took < 9.0, (took, second)
        assert outcomes["first"].state == "ABORTED", outcomes["first"]
        assert second.ok, (second, procs.stop(drv, signal.SIGTERM))
        np.testing.assert_allclose(
            states.latest().ordered(robot.joint_names), q_stop, rtol=0, atol=2e-3
        )
    finally:
        server.close()
        tap.close()


# ------------------------------------------------------------- DDS QoS keeps every command
def test_stream_qos_reader_keeps_every_untaken_sample() -> None:
    # a reader nobody takes from for 100 samples: ROS 2's keep-last 10 would keep 10
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    from sloshlab.execution import dds
    from sloshlab.execution.core import JointState

    dp = dds.participant()
    T = dds.types()
    topic = Topic(
        dp, "rt/sloshlab_test/gaps_keep_all", T.JointState_, qos=dds.stream_qos("topic")
    )
    reader = DataReader(dp, topic, qos=dds.stream_qos("reader"))
    writer = DataWriter(dp, topic, qos=dds.stream_qos("writer"))
    for k in range(100):
        writer.write(
            dds.joint_state_sample(JointState(1.0, ("a",), np.array([float(k)])))
        )
    end = time.monotonic() + 5
    got: list[float] = []
    while len(got) < 100 and time.monotonic() < end:
        got += [s.position[0] for s in reader.take(N=1000)]
        time.sleep(0.01)
    assert got == [float(k) for k in range(100)]


LOADED_READER = r"""
import json, sys, threading, time
from sloshlab.execution import dds
n, out = int(sys.argv[1]), sys.argv[2]
got = []
sub = dds.JointStateSubscriber("/sloshlab_test/gaps_loaded", callback=lambda s: got.append(s.position[0]))
def hog():  # a busy Python thread: the listener waits for the GIL
    while True:
        sum(range(20000))
threading.Thread(target=hog, daemon=True).start()
print("ready", flush=True)
end = time.monotonic() + 60
while len(got) < n and time.monotonic() < end:
    time.sleep(0.05)
json.dump(got, open(out, "w"))
"""


def test_dds_commands_none_lost_into_a_stopped_and_loaded_reader(
    tmp_path: Path,
) -> None:
    # 1000 commands at 500 Hz into a reader process that competes for its GIL and is
    # frozen (SIGSTOP) for 0.3 s twice mid-stream: every one arrives, in order
    from sloshlab.execution import dds
    from sloshlab.execution.streamer import DeadlineScheduler

    n = 1000
    domain = dds.participant().get_domain_id()  # this process' (created once)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    out = tmp_path / "got.json"
    rx = subprocess.Popen(
        [sys.executable, "-c", LOADED_READER, str(n), str(out)],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert rx.stdout is not None
        assert rx.stdout.readline().strip() == "ready"
        pub = dds.JointStatePublisher("/sloshlab_test/gaps_loaded", ("a",) * 6)
        pub.wait_for_subscribers(1, 20)
        time.sleep(0.2)
        sched = DeadlineScheduler(0.002)
        sched.start()
        for k in range(n):
            sched.wait(k)
            if k in (200, 600):
                os.kill(rx.pid, signal.SIGSTOP)
                threading.Timer(0.3, os.kill, (rx.pid, signal.SIGCONT)).start()
            pub.send(np.full(6, float(k)), 0.0)
        rx.wait(90)
        got = json.loads(out.read_text())
        pub.close()
    finally:
        if rx.poll() is None:
            os.kill(rx.pid, signal.SIGCONT)
            rx.kill()
            rx.wait()
    assert got == [float(k) for k in range(n)]
