"""``sloshlab stream`` takes its options as ROS parameters too (the flags override them).

The thesis' CSV player is launched as a ROS 1 node by ``play_csv.launch``: its options
travel as the node's private parameters (``<param>`` in the launch file, ``_name:=value``
on a command line), not as ``$(eval ...)`` glue that assembles flags.
"""

from __future__ import annotations

import os

import pytest
from _exec_support import REPO, topic_args

from sloshlab.trajectory.io import write_joint_csv

pytestmark = pytest.mark.ros


def test_stream_checks_its_ros_parameters(procs, tmp_path, q_start, smooth_move):
    t, q = smooth_move(q_start, [0.1, 0, 0, 0, 0, 0], 0.5)
    path = write_joint_csv(tmp_path / "j.csv", t, q)
    # a misspelt parameter is named, with what it probably meant
    rc, out = procs.run("stream", str(path), "_goal_tolerence_rad:=0.02", timeout=60)
    assert rc != 0 and "goal_tolerence_rad" in out and "goal_tolerance_rad" in out, out
    # a parameter reaches the same check as its flag: degrees given for radians
    rc, out = procs.run("stream", str(path), "_goal_tolerance_rad:=5.0", timeout=60)
    assert rc != 0 and "radians, not degrees" in out, out
    # and the flag overrides the parameter (no driver runs: it then waits for the state)
    rc, out = procs.run(
        "stream",
        str(path),
        "_goal_tolerance_rad:=5.0",
        "--goal-tolerance",
        "0.02",
        "--timeout",
        "0.5",
        timeout=60,
    )
    assert "radians, not degrees" not in out and "joint state" in out, out


def test_play_csv_launch_file_streams_with_parameters(
    procs, roslaunch, tmp_path, q_start, smooth_move
):
    launch = (REPO / "ros/sloshlab_ros/launch/play_csv.launch").read_text()
    assert "$(eval" not in launch
    tag = f"/pc{os.getpid()}"
    drv = procs.start(
        "driver",
        "--duration",
        "60",
        *topic_args(tag),
    )
    t, q = smooth_move(q_start, [0.1, 0, 0, 0, 0, 0.1], 0.6)
    csv = write_joint_csv(tmp_path / "joints.csv", t, q)
    log = tmp_path / "play.mcap"
    proc = roslaunch(
        "play_csv.launch",
        f"csv:={csv}",
        f"command_topic:={tag}/joint_command",
        f"state_topic:={tag}/joint_states",
        "overrun:=warn",  # a loaded 2-core VM misses 10 ms deadlines ...
        "watchdog_ms:=1000.0",  # ... and delivers joint states in bursts
        f"log:={log}",
    )
    out, _ = proc.communicate(timeout=120)  # the fixture kills it if this times out
    procs.stop(drv)
    # the player (a required node) ended and roslaunch with it; the ~log parameter reached
    # it: the MCAP log exists and says the stream succeeded
    assert "succeeded: " in out, out
    from sloshlab.execution.log import read_log

    assert read_log(log).stats["status"] == "succeeded"
