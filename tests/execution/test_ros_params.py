"""ROS parameters of the nodes: the per-robot YAMLs, the parameter server, the flags.

Where a value comes from, highest first: the flag, ``-p``/``_name:=``, the parameter
server (ROS 1) or ``--params-file`` (DDS), the default.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from _exec_support import REPO

from sloshlab.errors import ConfigError
from sloshlab.execution import names, params

NODES = {
    "comau_smart_six_driver": params.DRIVER_PARAMS,
    "fjt_action_server": params.SERVER_PARAMS,
    "ee_action_server": params.SERVER_PARAMS,
}


@pytest.fixture(autouse=True)
def _no_process_ros_args():
    names.configure(names.RosArgs())
    yield
    names.configure(names.RosArgs())


@pytest.mark.parametrize("robot", ["smartsix", "racer5"])
def test_shipped_yamls_are_valid_and_agree(robot):
    ros1 = REPO / f"ros/sloshlab_ros/config/{robot}.yaml"
    ros2 = REPO / f"ros/sloshlab_ros2/config/{robot}.yaml"
    doc2 = yaml.safe_load(ros2.read_text())
    for node, spec in NODES.items():
        p1 = params.check_params(str(ros1), params.read_params_file(ros1, node), spec)
        p2 = params.check_params(str(ros2), params.read_params_file(ros2, node), spec)
        assert p1 == p2  # the ROS 1 and ROS 2 forms say the same
        assert p1["robot"] == robot
        assert list(doc2[node]) == ["ros__parameters"]  # the ROS 2 form
    assert params.read_params_file(ros1, "comau_smart_six_driver")["rate_hz"] == 500.0


def test_ros2_file_forms(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        "/**:\n  ros__parameters:\n    robot: racer5\n    deadline_ms: 2.0\n"
        "/cell1/comau_smart_six_driver:\n  ros__parameters:\n    deadline_ms: 5.0\n"
        "other_node:\n  ros__parameters:\n    whatever: 1\n"
    )
    # the wildcard for every node, the node's own section over it, other nodes ignored
    assert params.read_params_file(f, "comau_smart_six_driver") == {
        "robot": "racer5",
        "deadline_ms": 5.0,
    }
    assert params.read_params_file(f, "fjt_action_server") == {
        "robot": "racer5",
        "deadline_ms": 2.0,
    }


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            "comau_smart_six_driver:\n  ros__parameters:\n    deadline_msec: 2.0\n",
            "unknown parameter 'deadline_msec'; did you mean 'deadline_ms'?",
        ),
        (
            "comau_smart_six_driver:\n  ros__parameters:\n    rate_hz: fast\n",
            "parameter 'rate_hz' must be a finite number, got 'fast'",
        ),
        (
            "comau_smart_six_driver:\n  ros__parameters:\n    robot: smartsix6\n",
            "parameter 'robot' must be one of ['smartsix', 'racer5']",
        ),
        (
            "comau_smart_six_driver:\n  ros__parameters:\n    topic_degrees: 1\n",
            "parameter 'topic_degrees' must be true or false",
        ),
        (
            "comau_smart_six_driver:\n  ros__parameters:\n"
            "    acceleration_limits: [1, .nan]\n",
            "'acceleration_limits' must be a list of finite numbers",
        ),
        (
            "comau_smart_six_driver:\n  ros__parameters: {}\n  extra: 1\n",
            "unexpected key 'extra' next to ros__parameters",
        ),
        ("- a\n- b\n", "expected a mapping of node names"),
        ("a: [\n", "not valid YAML"),
    ],
)
def test_bad_files_name_the_file_and_the_key(tmp_path, text, match):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    names.configure(names.RosArgs(params_files=(str(f),)))
    ns = argparse.Namespace(**{p.dest: None for p in params.DRIVER_PARAMS})
    with pytest.raises(ConfigError, match=re.escape(match)) as err:
        params.apply_params(
            ns, params.DRIVER_PARAMS, node_name="comau_smart_six_driver", backend="dds"
        )
    assert str(f) in str(err.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml: cannot read the parameter file"):
        params.read_params_file(tmp_path / "nope.yaml", "x")


def test_precedence_flag_then_p_then_file_then_default(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        "comau_smart_six_driver:\n  ros__parameters:\n"
        "    deadline_ms: 5.0\n    rate_hz: 250.0\n    robot: racer5\n"
    )
    args, rest = names.split_ros_args(
        ["--ros-args", "--params-file", str(f), "-p", "rate_hz:=125.0"]
    )
    assert rest == []
    names.configure(args)
    ns = argparse.Namespace(**{p.dest: None for p in params.DRIVER_PARAMS})
    ns.robot = "smartsix"  # the flag was given
    used = params.apply_params(
        ns, params.DRIVER_PARAMS, node_name="comau_smart_six_driver", backend="dds"
    )
    assert ns.robot == "smartsix"  # flag over file
    assert ns.rate_hz == 125.0  # -p over file
    assert ns.deadline == 5.0  # file over default
    assert ns.alarm_topic == "comau_smart_six/alarms"  # default
    assert ns.degrees is False and ns.controller is None
    assert used["robot"] == "racer5"
    # -p values are YAML: a typo in a -p name is caught as well
    names.configure(names.split_ros_args(["--ros-args", "-p", "rate:=1"])[0])
    with pytest.raises(ConfigError, match="did you mean 'rate_hz'"):
        params.apply_params(
            ns, params.DRIVER_PARAMS, node_name="comau_smart_six_driver", backend="dds"
        )


# ------------------------------------------------------------- real processes
def _start(args, env):
    return subprocess.Popen(
        [sys.executable, "-m", "sloshlab", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


@pytest.mark.ros
def test_driver_reads_its_private_parameters(procs, ros_node, robot):
    import rospy

    from sloshlab.execution import ros1

    ns = f"/ptest{os.getpid()}"
    node = f"{ns}/comau_smart_six_driver"
    rospy.set_param(f"{node}/robot", "racer5")
    rospy.set_param(f"{node}/state_topic", f"{ns}/from_param")
    states = ros1.JointStateSubscriber(f"{ns}/from_param")
    drv = procs.start("driver", "--stop-after", "30", f"__ns:={ns}")
    st = states.wait_for_state(30)
    # racer5's start configuration (all zeros), not the Smart SiX one (-0.1, -1.9, ...)
    np.testing.assert_allclose(st.position, np.zeros(6), atol=1e-9)
    procs.stop(drv)
    states.close()
    # a typo on the parameter server stops the node with the key and a suggestion
    rospy.set_param(f"{node}/deadline_msec", 2.0)
    rc, out = procs.run("driver", "--stop-after", "5", f"__ns:={ns}", timeout=60)
    assert rc == 1, out
    assert f"parameter server {node}/: unknown parameter 'deadline_msec'" in out
    assert "did you mean 'deadline_ms'?" in out
    rospy.delete_param(node)


def test_dds_driver_reads_params_file_and_p(procs, tmp_path):
    from sloshlab.execution import dds

    topic = f"/pd{os.getpid()}/js"
    env = dict(procs.env, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "0"))
    states = dds.JointStateSubscriber(topic)
    f = Path(REPO / "ros/sloshlab_ros2/config/racer5.yaml")
    drv = _start(
        [
            "driver",
            "--backend",
            "dds",
            "--stop-after",
            "30",
            "--ros-args",
            "--params-file",
            str(f),
            "-p",
            f"state_topic:={topic}",
        ],
        env,
    )
    try:
        st = states.wait_for_state(30)
        np.testing.assert_allclose(st.position, np.zeros(6), atol=1e-9)  # racer5
    finally:
        drv.terminate()
        drv.communicate(timeout=20)
        states.close()
