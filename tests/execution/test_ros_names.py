"""ROS names: relative defaults, namespaces and remapping, on ROS 1 and on DDS.

The rules are those of ROS (wiki "Names", ROS 2 design "Topic and Service name mapping to
DDS", rmw_cyclonedds): a relative name is resolved in the node's namespace, a remapping
rule matches the expanded name, the DDS topic is ``rt/<fully qualified name>`` and a
service is ``rq/<name>Request`` / ``rr/<name>Reply``. The expected values below are
written from those rules, not from the code.
"""

from __future__ import annotations

import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sloshlab.errors import ConfigError
from sloshlab.execution import names
from sloshlab.trajectory.io import write_joint_csv

TOKEN = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,6}", fullmatch=True)
NAME = st.lists(TOKEN, min_size=1, max_size=4).map("/".join)
#: input generation is slow on a loaded machine; the laws need no deadline
LOADED = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(autouse=True)
def _no_process_ros_args():
    """Each test starts from empty process arguments and leaves them so."""
    names.configure(names.RosArgs())
    yield
    names.configure(names.RosArgs())


def test_expansion_follows_the_ros_rules():
    assert names.expand("joint_states") == "/joint_states"
    assert names.expand("joint_states", "/cell1") == "/cell1/joint_states"
    assert names.expand("joint_states", "cell1/") == "/cell1/joint_states"
    assert names.expand("/abs/name", "/cell1") == "/abs/name"
    assert names.expand("~/reset", "/cell1", "driver") == "/cell1/driver/reset"
    assert names.expand("~", "/", "driver") == "/driver"
    for bad in ("", "a//b", "a/", "9a", "a b", "a/~b", "/a/1b"):
        with pytest.raises(ConfigError, match="invalid ROS name"):
            names.expand(bad)
    with pytest.raises(ConfigError, match="needs a node name"):
        names.expand("~/x")


@LOADED
@given(ns=NAME, name=NAME)
def test_relative_names_live_in_the_namespace_absolute_ones_do_not(ns, name):
    assert names.resolve(name, namespace="/" + ns) == f"/{ns}/{name}"
    assert names.resolve("/" + name, namespace="/" + ns) == "/" + name
    assert names.resolve(name, namespace="/") == "/" + name


@LOADED
@given(ns=NAME, name=NAME, target=NAME)
def test_a_remap_matches_the_expanded_name(ns, name, target):
    # the rule written relative or absolute matches the same name; its target is
    # expanded in the same namespace
    for src in (name, f"/{ns}/{name}"):
        rules = [(src, target)]
        assert (
            names.resolve(name, namespace=f"/{ns}", remaps=rules) == f"/{ns}/{target}"
        )
    # a rule for another name does not apply; the first matching rule wins
    rules = [(name + "_x", "/no"), (name, "/first"), (name, "/second")]
    assert names.resolve(name, namespace=f"/{ns}", remaps=rules) == "/first"


def test_split_both_syntaxes_and_keep_the_rest():
    argv = [
        "driver",
        "--robot",
        "racer5",
        "__ns:=/cell1",
        "a:=/b",
        "_rate:=250",
        "__log:=/tmp/x.log",
        "--ros-args",
        "-r",
        "c:=d",
        "--remap",
        "driver:e:=f",
        "-r",
        "__node:=drv",
        "-p",
        "rate_hz:=500",
        "--params-file",
        "p.yaml",
        "--log-level",
        "info",
        "--",
        "--stop-after",
        "3",
    ]
    a, rest = names.split_ros_args(argv)
    assert rest == ["driver", "--robot", "racer5", "--stop-after", "3"]
    assert a.namespace == "/cell1"
    assert a.node_name == "drv"
    assert a.remaps == (("a", "/b"), ("c", "d"), ("e", "f"))
    assert a.params == (("rate", "250"), ("rate_hz", "500"))
    assert a.params_files == ("p.yaml",)
    # rospy gets the ROS 1 tokens verbatim and the ROS 2 ones translated
    ros1 = a.ros1_argv()
    assert ros1[:4] == ["__ns:=/cell1", "a:=/b", "_rate:=250", "__log:=/tmp/x.log"]
    assert {"__name:=drv", "c:=d", "e:=f", "_rate_hz:=500"} <= set(ros1)
    # a plain "--" is passed on with everything after it
    a, rest = names.split_ros_args(["x", "--", "y:=z"])
    assert rest == ["x", "--", "y:=z"] and a.remaps == ()


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--ros-args", "--enclave", "/e"], "unknown argument '--enclave'"),
        (["--ros-args", "-r"], "-r needs a value"),
        (["--ros-args", "-r", "nocolon"], "expected FROM:=TO"),
        (["a:="], "both sides non-empty"),
        (["1a:=b"], "invalid ROS remapping source"),
        (["__ns:=/a//b"], "invalid ROS namespace"),
        (["__node:=a/b"], "invalid node name"),
    ],
)
def test_bad_ros_arguments_are_named(argv, match):
    with pytest.raises(ConfigError, match=re.escape(match)):
        names.split_ros_args(argv)


def test_dds_names_as_rmw_cyclonedds_names_them():
    names.configure(
        names.split_ros_args(["--ros-args", "-r", "__ns:=/c1", "-r", "js:=/other/js"])[
            0
        ]
    )
    assert names.dds_topic("joint_states") == "rt/c1/joint_states"
    assert names.dds_topic("/joint_states") == "rt/joint_states"
    assert names.dds_topic("js") == "rt/other/js"
    assert names.dds_service_names("arm/_action/send_goal") == (
        "rq/c1/arm/_action/send_goalRequest",
        "rr/c1/arm/_action/send_goalReply",
    )
    from sloshlab.execution import dds

    assert dds.dds_topic_name("comau_smart_six/joint_states") == (
        "rt/c1/comau_smart_six/joint_states"
    )


def test_cli_rejects_bad_ros_arguments(capsys):
    from sloshlab.cli.main import main

    assert main(["driver", "--ros-args", "-r", "__ns:=/a b"]) == 2
    assert "invalid ROS namespace" in capsys.readouterr().err


# ------------------------------------------------------------- real processes
def _final_q(driver_out: str) -> np.ndarray:
    m = re.search(r"at rest at ([-0-9.,]+) rad", driver_out)
    assert m, driver_out
    return np.array([float(x) for x in m.group(1).split(",")])


def _n_commands(driver_out: str) -> int:
    m = re.search(r"driver stopped \(\w+\): (\d+) commands", driver_out)
    assert m, driver_out
    return int(m.group(1))


def _sent(out: str) -> int:
    return int(out.split("succeeded: ")[1].split(" samples sent")[0])


def _two_cells(procs, tmp_path, q_start, smooth_move, backend, env):
    """Two drivers in /cell_a and /cell_b, a different motion streamed to each."""
    ta, qa = smooth_move(q_start, [0.2, 0, 0, 0, 0, 0], 0.4)
    tb, qb = smooth_move(q_start, [0, 0, 0, 0, 0, 0.3], 0.4)
    pa = write_joint_csv(tmp_path / "a.csv", ta, qa)
    pb = write_joint_csv(tmp_path / "b.csv", tb, qb)
    common = ("--backend", backend, "--stop-after", "40")
    # cell A in ROS 1 syntax, cell B in ROS 2 syntax with its command topic remapped
    da = procs.start("driver", *common, "__ns:=/cell_a", env=env)
    remap_b = ("-r", "comau_smart_six/joint_command:=/remapped/b_cmd")
    db = procs.start(
        "driver", *common, "--ros-args", "-r", "__ns:=/cell_b", *remap_b, env=env
    )
    # generous watchdog: six sessions share two cores (the names are under test here)
    stream = ("stream", "--backend", backend, "--overrun", "warn", "--timeout", "20")
    stream += ("--watchdog-ms", "1000")
    rc, out_a = procs.run(*stream, str(pa), "__ns:=/cell_a", env=env)
    assert rc == 0 and "succeeded" in out_a, out_a
    rc, out_b = procs.run(
        *stream, str(pb), "--ros-args", "-r", "__ns:=/cell_b", *remap_b, env=env
    )
    assert rc == 0 and "succeeded" in out_b, out_b
    drv_a, drv_b = procs.stop(da), procs.stop(db)
    # each arm ended where its own motion ends: joint 1 moved only in A, joint 6 only in B
    # (within the goal tolerance the stream checked, 0.01 rad: what the stream
    # guarantees; the names are under test here. The 0.0094 rad a loaded driver once
    # ended past the last command was the step filter's catch-up, fixed and tested in
    # test_driver.py; see docs/notes/issue-14.md, session 3)
    np.testing.assert_allclose(_final_q(drv_a), qa[-1], atol=0.01)
    np.testing.assert_allclose(_final_q(drv_b), qb[-1], atol=0.01)
    # and no driver received the other stream's commands
    n_a, n_b = _sent(out_a), _sent(out_b)
    assert n_a <= _n_commands(drv_a) < n_a + n_b
    assert n_b <= _n_commands(drv_b) < n_a + n_b


@pytest.mark.ros
def test_two_namespaces_on_one_master(procs, tmp_path, q_start, smooth_move):
    _two_cells(procs, tmp_path, q_start, smooth_move, "ros1", None)


def test_two_namespaces_on_one_dds_domain(procs, tmp_path, q_start, smooth_move):
    env = dict(procs.env, ROS_DOMAIN_ID=str(os.getpid() % 100 + 120))
    _two_cells(procs, tmp_path, q_start, smooth_move, "dds", env)
