"""Fixtures of the execution tests: smooth joint trajectories of the Smart SiX."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.robots import get_robot

DT = 0.002


def _smooth_move(q0, dq, duration, dt=DT):
    """Cosine (rest-to-rest) move from ``q0`` by ``dq`` in ``duration`` [s]."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    s = 0.5 * (1 - np.cos(np.pi * t / t[-1]))
    return t, np.asarray(q0)[None, :] + s[:, None] * np.asarray(dq)[None, :]


@pytest.fixture(scope="session")
def smooth_move():
    """The cosine rest-to-rest move generator ``(q0, dq, duration, dt) -> (t, q)``."""
    return _smooth_move


@pytest.fixture(scope="session")
def robot():
    return get_robot("smartsix")


@pytest.fixture(scope="session")
def q_start(robot):
    return np.array(robot.start_configurations["matrix2024"], dtype=float)


# --------------------------------------------------------------------------- ROS 1
import os  # noqa: E402
import shutil  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))  # for _exec_support
from _exec_support import REPO, Procs, RosCore, _free_port, _master_answers  # noqa: E402


@pytest.fixture(scope="session")
def ros_master(tmp_path_factory):
    """URI of a running ROS master: the one of scripts/services.sh, else a private roscore."""
    if shutil.which("roscore") is None:
        pytest.fail(
            "roscore is not installed: run scripts/setup.sh as root (scripts/apt-packages.txt)"
        )
    uri = os.environ.get("ROS_MASTER_URI")
    core = None
    if not (uri and _master_answers(uri)):
        core = RosCore(_free_port(), tmp_path_factory.mktemp("roshome"))
        uri = core.uri
        os.environ["ROS_MASTER_URI"] = uri
    os.environ.setdefault("ROS_IP", "127.0.0.1")
    os.environ.setdefault("ROS_HOSTNAME", "127.0.0.1")
    os.environ.setdefault("ROS_HOME", str(tmp_path_factory.mktemp("ros_home_client")))
    yield uri
    if core is not None:
        core.stop()


@pytest.fixture
def private_roscore(tmp_path):
    """A roscore of the test's own (for tests that kill the master)."""
    core = RosCore(_free_port(), tmp_path / "roshome")
    yield core
    core.stop()


@pytest.fixture
def procs(ros_master):
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO / "src"),
        ROS_MASTER_URI=ros_master,
        ROS_IP="127.0.0.1",
        ROS_HOSTNAME="127.0.0.1",
    )
    pr = Procs(env)
    yield pr
    pr.close()


@pytest.fixture
def roslaunch(ros_master, tmp_path):
    """Start ``roslaunch sloshlab_ros <args>`` of this repository's catkin package.

    Returns a function ``launch(*args) -> subprocess.Popen`` (stdout and stderr as one
    text pipe, a session of its own so that its process group can be signalled); a
    launch still running at teardown is killed. The node scripts start with
    ``#!/usr/bin/env python3``: a ``python3`` wrapper first on ``PATH`` makes that this
    interpreter (a wrapper, not a symlink: a symlinked venv interpreter loses the venv).
    """
    assert shutil.which("roslaunch"), (
        "roslaunch is missing (apt-get install python3-roslaunch)"
    )
    bindir = tmp_path / "bin"
    bindir.mkdir()
    wrapper = bindir / "python3"
    wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    wrapper.chmod(0o755)
    pkg_path = [str(REPO / "ros")] + [
        p for p in ("/opt/ros/noetic/share", "/usr/share") if Path(p).is_dir()
    ]
    env = dict(
        os.environ,
        ROS_PACKAGE_PATH=":".join(pkg_path),
        PYTHONPATH=str(REPO / "src"),
        PATH=f"{bindir}:{os.environ['PATH']}",
        ROS_MASTER_URI=ros_master,
    )
    started: list[subprocess.Popen[str]] = []

    def launch(*args: str) -> subprocess.Popen[str]:
        proc = subprocess.Popen(
            ["roslaunch", "sloshlab_ros", *args],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        started.append(proc)
        return proc

    yield launch
    for proc in started:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)


@pytest.fixture(scope="session")
def ros_node(ros_master):
    """This test process' rospy node."""
    from sloshlab.execution import ros1

    return ros1.init_node("sloshlab_pytest")
