"""The catkin package's launch file, brought up with the real roslaunch."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from _exec_support import REPO

pytestmark = pytest.mark.ros


def _pids_with(text: str) -> list[int]:
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (
                    (d / "cmdline")
                    .read_bytes()
                    .replace(b"\0", b" ")
                    .decode(errors="replace")
                )
            except OSError:
                continue
            if text in cmd and "pytest" not in cmd:
                pids.append(int(d.name))
    return pids


@pytest.mark.parametrize(
    "robot_node",
    [
        "driver",
        # the MuJoCo robot of sloshlab.simulation (issue 8) instead of the kinematic driver
        pytest.param("mujoco", marks=pytest.mark.sim),
    ],
)
def test_driver_side_launch_file(roslaunch, ros_node, robot, tmp_path, robot_node):
    tag = f"/rl{os.getpid()}"
    # the nodes' options are ROS parameters: the robot's YAML, edited as a user would
    params = yaml.safe_load(
        (REPO / "ros/sloshlab_ros/config/smartsix.yaml").read_text()
    )
    for node in ("fjt_action_server", "ee_action_server"):
        params[node].update(overrun="warn", watchdog_ms=1000.0)  # 2 loaded cores
    params_file = tmp_path / "cell.yaml"
    params_file.write_text(yaml.safe_dump(params))
    args = [
        "driver_side.launch",
        f"params:={params_file}",
        f"command_topic:={tag}/joint_command",
        f"state_topic:={tag}/joint_states",
        f"ee_action:={tag}/ee",
        f"fjt_action:={tag}/fjt",
    ]
    if robot_node == "mujoco":
        args.append("simulated_robot:=true")
    proc = roslaunch(*args)
    try:
        from sloshlab.execution import ros1
        from sloshlab.execution.ros1_actions import send_fjt_goal

        states = ros1.JointStateSubscriber(f"{tag}/joint_states")
        try:
            st = states.wait_for_state(40)
        except Exception:
            if proc.poll() is not None:
                print(proc.communicate(timeout=30)[0])
            raise
        q0 = st.ordered(robot.joint_names)
        q1 = q0 + np.array([0.05, 0, 0, 0, 0, 0.1])
        end = time.monotonic() + 40
        while True:  # the servers start after the driver
            try:
                out = send_fjt_goal(
                    [0.5],
                    np.array([q1]),
                    joint_names=robot.joint_names,
                    ns=f"{tag}/fjt",
                    timeout=20,
                )
                break
            except Exception:
                if time.monotonic() > end:
                    raise
                time.sleep(0.5)
        assert out.ok, out
        # the YAML reached the nodes' private parameters
        import rospy

        assert rospy.get_param("/fjt_action_server/overrun") == "warn"
        assert rospy.get_param("/comau_smart_six_driver/rate_hz") == 500.0
        # the server checked the goal on its own states; this subscriber may be behind on
        # a loaded machine (once 0.5 s: the arm read 9 % of the way), so give it time
        deadline = time.monotonic() + 10.0
        while True:
            q_now = states.latest().ordered(robot.joint_names)
            if np.max(np.abs(q_now - q1)) < 1e-3 or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        np.testing.assert_allclose(q_now, q1, rtol=0, atol=1e-3)
        states.close()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            log, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            log, _ = proc.communicate()
    assert (
        "comau_smart_six_driver" if robot_node == "driver" else "simulated_robot"
    ) in log, log
    # roslaunch stopped every node it started
    end = time.monotonic() + 10
    while _pids_with(f"{tag}/joint_command") and time.monotonic() < end:
        time.sleep(0.1)
    assert _pids_with(f"{tag}/joint_command") == []


def test_launch_files_take_parameters_not_eval_glue():
    """The options travel as ROS parameters (rosparam / parameters=[...]), no $(eval)."""
    ros1 = (REPO / "ros/sloshlab_ros/launch/driver_side.launch").read_text()
    assert "$(eval" not in ros1
    assert '<rosparam file="$(arg params)" command="load"/>' in ros1
    ros2 = (REPO / "ros/sloshlab_ros2/launch/driver_side.launch.py").read_text()
    assert "OpaqueFunction" not in ros2 and "parameters=[" in ros2
