"""ROS 2 actions over Cyclone DDS: wire types against rosbags, names, and a loopback run.

The reference bytes come from rosbags' own CDR serializer, with the action's types
registered here from the vendored ``.action`` text (independently of the module's
parser helper), and the rmw_cyclonedds request header from ``struct.pack``.
"""

from __future__ import annotations

import functools
import json
import os
import re
import struct
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sloshlab.execution import dds_actions as da
from sloshlab.execution._dds_types import REQUEST_HEADER_FIELDS, dds_type_name

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
JOINTS = [f"joint_{i}" for i in range(1, 7)]
GOAL_ID = bytes(range(0x10, 0x20))


def _text(*parts):
    return resources.files("sloshlab.data").joinpath(*parts).read_text(encoding="utf-8")


@functools.cache
def _reference_store(store):
    """rosbags store with the action types registered straight from the .action texts."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(getattr(Stores, store))
    add = {}
    for n in ("JointTolerance", "JointComponentTolerance"):
        add.update(
            get_types_from_msg(
                _text("ros2", "control_msgs", "msg", f"{n}.msg"),
                f"control_msgs/msg/{n}",
            )
        )
    req, rep = _text("ros2", "action_msgs", "srv", "CancelGoal.srv").split("\n---\n")
    add.update(
        get_types_from_msg(
            req.replace("GoalInfo", "action_msgs/GoalInfo"),
            "action_msgs/srv/msg/CancelGoal_Request",
        )
    )
    add.update(
        get_types_from_msg(
            rep.replace("GoalInfo", "action_msgs/GoalInfo"),
            "action_msgs/srv/msg/CancelGoal_Response",
        )
    )
    for act, parts in (
        (
            da.FJT_ACTION_TYPE,
            ("ros2", "control_msgs", "action", "FollowJointTrajectory.action"),
        ),
        (
            da.EE_ACTION_TYPE,
            ("ros", "sloshlab_interfaces", "action", "ExecuteEETrajectory.action"),
        ),
    ):
        text = (
            _text(*parts)
            .replace("\nJointTolerance[]", "\ncontrol_msgs/JointTolerance[]")
            .replace(
                "\nJointComponentTolerance[]",
                "\ncontrol_msgs/JointComponentTolerance[]",
            )
        )
        goal, result, feedback = text.split("\n---\n")
        for suffix, body in (
            ("Goal", goal),
            ("Result", result),
            ("Feedback", feedback),
            (
                "SendGoal_Request",
                f"unique_identifier_msgs/UUID goal_id\n{act}_Goal goal",
            ),
            ("SendGoal_Response", "bool accepted\nbuiltin_interfaces/Time stamp"),
            ("GetResult_Request", "unique_identifier_msgs/UUID goal_id"),
            ("GetResult_Response", f"int8 status\n{act}_Result result"),
            (
                "FeedbackMessage",
                f"unique_identifier_msgs/UUID goal_id\n{act}_Feedback feedback",
            ),
        ):
            add.update(get_types_from_msg(body, f"{act}_{suffix}"))
    ts.register(add)
    return ts


def _ref(ts, typename, **kw):
    """A rosbags message with defaults for the fields not given (recursively)."""
    cls = ts.types[typename]
    _, fields = ts.fielddefs[typename]
    values = {}
    for name, (node, rest) in fields:
        if name in kw:
            values[name] = kw[name]
        elif node == 1:
            base = rest[0]
            values[name] = "" if base == "string" else False if base == "bool" else 0
        elif node == 2:
            values[name] = _ref(ts, rest)
        elif node == 3:
            values[name] = np.zeros(rest[1], dtype=np.uint8)
        else:
            sub = rest[0]
            values[name] = (
                np.zeros(0, dtype=np.float64)
                if sub[0] == 1 and sub[1][0] == "float64"
                else np.zeros(0, dtype=np.int32)
                if sub[0] == 1 and sub[1][0] == "int32"
                else []
            )
    return cls(**values)


def _uuid(ts, b):
    return _ref(
        ts,
        "unique_identifier_msgs/msg/UUID",
        uuid=np.frombuffer(b, dtype=np.uint8).copy(),
    )


def _time(ts, sec, nsec, kind="Time"):
    return ts.types[f"builtin_interfaces/msg/{kind}"](sec=sec, nanosec=nsec)


def _f64(x):
    return np.asarray(x, dtype=np.float64)


def _cases(ts):
    """(ros type, ours (factory instance), reference (rosbags instance), is a service sample)."""
    f = da.factory()
    A, E = da.FJT_ACTION_TYPE, da.EE_ACTION_TYPE
    q = [0.65, -0.5, -2.2, 0.0, -1.7, -0.65]
    # FollowJointTrajectory goal with two points, tolerances and a stamp
    ours_goal = da.fjt_goal(
        [0.5, 1.25],
        np.array([q, [x + 0.1 for x in q]]),
        joint_names=JOINTS,
        velocities=np.zeros((2, 6)),
        goal_time_tolerance=0.6,
    )
    tol = f.make(
        "control_msgs/msg/JointTolerance", name="joint_2", position=0.05, velocity=-1.0
    )
    ours_goal.path_tolerance = [tol]
    ours_goal.component_goal_tolerance = [
        f.make(
            "control_msgs/msg/JointComponentTolerance",
            joint_name="x",
            component=4,
            position=0.1,
        )
    ]
    ours_goal.trajectory.header.stamp.sec, ours_goal.trajectory.header.stamp.nanosec = (
        1797268727,
        599457000,
    )
    pt = "trajectory_msgs/msg/JointTrajectoryPoint"
    ref_traj = _ref(
        ts,
        "trajectory_msgs/msg/JointTrajectory",
        header=_ref(ts, "std_msgs/msg/Header", stamp=_time(ts, 1797268727, 599457000)),
        joint_names=JOINTS,
        points=[
            _ref(
                ts,
                pt,
                positions=_f64(q),
                velocities=np.zeros(6),
                time_from_start=_time(ts, 0, 500000000, "Duration"),
            ),
            _ref(
                ts,
                pt,
                positions=_f64(q) + 0.1,
                velocities=np.zeros(6),
                time_from_start=_time(ts, 1, 250000000, "Duration"),
            ),
        ],
    )
    ref_goal = _ref(
        ts,
        f"{A}_Goal",
        trajectory=ref_traj,
        path_tolerance=[
            ts.types["control_msgs/msg/JointTolerance"](
                name="joint_2", position=0.05, velocity=-1.0, acceleration=0.0
            )
        ],
        component_goal_tolerance=[
            ts.types["control_msgs/msg/JointComponentTolerance"](
                joint_name="x",
                component=4,
                position=0.1,
                velocity=0.0,
                acceleration=0.0,
            )
        ],
        goal_time_tolerance=_time(ts, 0, 600000000, "Duration"),
    )
    cases = [
        (
            f"{A}_SendGoal_Request",
            f.make(
                f"{A}_SendGoal_Request", goal_id=da._uuid_msg(GOAL_ID), goal=ours_goal
            ),
            _ref(
                ts, f"{A}_SendGoal_Request", goal_id=_uuid(ts, GOAL_ID), goal=ref_goal
            ),
            True,
        )
    ]
    for act in (A, E):
        cases += [
            (
                f"{act}_SendGoal_Response",
                f.make(
                    f"{act}_SendGoal_Response", accepted=True, stamp=da._time_msg(12.5)
                ),
                _ref(
                    ts,
                    f"{act}_SendGoal_Response",
                    accepted=True,
                    stamp=_time(ts, 12, 500000000),
                ),
                True,
            ),
            (
                f"{act}_GetResult_Request",
                f.make(f"{act}_GetResult_Request", goal_id=da._uuid_msg(GOAL_ID)),
                _ref(ts, f"{act}_GetResult_Request", goal_id=_uuid(ts, GOAL_ID)),
                True,
            ),
        ]
    cases.append(
        (
            f"{A}_GetResult_Response",
            f.make(
                f"{A}_GetResult_Response",
                status=6,
                result=f.make(
                    f"{A}_Result",
                    error_code=-4,
                    error_string="path tolerance violated: joint_1",
                ),
            ),
            _ref(
                ts,
                f"{A}_GetResult_Response",
                status=6,
                result=ts.types[f"{A}_Result"](
                    error_code=-4, error_string="path tolerance violated: joint_1"
                ),
            ),
            True,
        )
    )
    cases.append(
        (
            f"{E}_GetResult_Response",
            f.make(
                f"{E}_GetResult_Response",
                status=5,
                result=f.make(
                    f"{E}_Result",
                    error_code=-6,
                    error_string="canceled",
                    executed_time=0.734,
                ),
            ),
            _ref(
                ts,
                f"{E}_GetResult_Response",
                status=5,
                result=ts.types[f"{E}_Result"](
                    error_code=-6, error_string="canceled", executed_time=0.734
                ),
            ),
            True,
        )
    )
    # feedback messages
    fb_d, fb_a = _f64(q), _f64(q) - 0.001
    ours_fb = f.make(
        f"{A}_Feedback",
        header=f.make("std_msgs/msg/Header", stamp=da._time_msg(3.002)),
        joint_names=JOINTS,
        desired=f.make(
            pt, positions=list(fb_d), time_from_start=da._duration_msg(0.75)
        ),
        actual=f.make(pt, positions=list(fb_a), time_from_start=da._duration_msg(0.75)),
        error=f.make(
            pt, positions=list(fb_d - fb_a), time_from_start=da._duration_msg(0.75)
        ),
    )
    dur = _time(ts, 0, 750000000, "Duration")
    ref_fb = _ref(
        ts,
        f"{A}_Feedback",
        header=_ref(ts, "std_msgs/msg/Header", stamp=_time(ts, 3, 2000000)),
        joint_names=JOINTS,
        desired=_ref(ts, pt, positions=fb_d, time_from_start=dur),
        actual=_ref(ts, pt, positions=fb_a, time_from_start=dur),
        error=_ref(ts, pt, positions=fb_d - fb_a, time_from_start=dur),
    )
    cases.append(
        (
            f"{A}_FeedbackMessage",
            f.make(
                f"{A}_FeedbackMessage", goal_id=da._uuid_msg(GOAL_ID), feedback=ours_fb
            ),
            _ref(
                ts, f"{A}_FeedbackMessage", goal_id=_uuid(ts, GOAL_ID), feedback=ref_fb
            ),
            False,
        )
    )
    cases.append(
        (
            f"{E}_FeedbackMessage",
            f.make(
                f"{E}_FeedbackMessage",
                goal_id=da._uuid_msg(GOAL_ID),
                feedback=f.make(
                    f"{E}_Feedback",
                    index=17,
                    time_from_start=da._duration_msg(0.034),
                    desired_positions=q,
                    actual_positions=[],
                ),
            ),
            _ref(
                ts,
                f"{E}_FeedbackMessage",
                goal_id=_uuid(ts, GOAL_ID),
                feedback=ts.types[f"{E}_Feedback"](
                    index=17,
                    time_from_start=_time(ts, 0, 34_000_000, "Duration"),
                    desired_positions=_f64(q),
                    actual_positions=np.zeros(0),
                ),
            ),
            False,
        )
    )
    # EE goal (poses)
    poses = np.array(
        [[0, 0, 0, 0, 0, 0, 1], [0.01, -0.02, 0.005, 0, 0, 0.0998334, 0.9950042]]
    )
    ours_ee = f.make(
        f"{E}_SendGoal_Request",
        goal_id=da._uuid_msg(GOAL_ID),
        goal=da.ee_goal([0.0, 0.02], poses, robot="smartsix"),
    )
    P = ts.types
    ref_ee = _ref(
        ts,
        f"{E}_SendGoal_Request",
        goal_id=_uuid(ts, GOAL_ID),
        goal=P[f"{E}_Goal"](
            robot="smartsix",
            # builtin_interfaces/Duration[] (sec int32, nanosec uint32), not float64[]
            time_from_start=[
                _time(ts, 0, 0, "Duration"),
                _time(ts, 0, 20_000_000, "Duration"),
            ],
            poses=[
                P["geometry_msgs/msg/Pose"](
                    position=P["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                    orientation=P["geometry_msgs/msg/Quaternion"](
                        x=p[3], y=p[4], z=p[5], w=p[6]
                    ),
                )
                for p in poses
            ],
        ),
    )
    cases.append((f"{E}_SendGoal_Request", ours_ee, ref_ee, True))
    # cancel service and status topic
    info = f.make(
        "action_msgs/msg/GoalInfo",
        goal_id=da._uuid_msg(GOAL_ID),
        stamp=da._time_msg(1797268727.25),
    )
    ref_info = ts.types["action_msgs/msg/GoalInfo"](
        goal_id=_uuid(ts, GOAL_ID), stamp=_time(ts, 1797268727, 250000000)
    )
    cases.append(
        (
            da.CANCEL_REQUEST_TYPE,
            f.make(da.CANCEL_REQUEST_TYPE, goal_info=info),
            ts.types[da.CANCEL_REQUEST_TYPE](goal_info=ref_info),
            True,
        )
    )
    cases.append(
        (
            da.CANCEL_RESPONSE_TYPE,
            f.make(
                da.CANCEL_RESPONSE_TYPE, return_code=0, goals_canceling=[info, info]
            ),
            ts.types[da.CANCEL_RESPONSE_TYPE](
                return_code=0, goals_canceling=[ref_info, ref_info]
            ),
            True,
        )
    )
    cases.append(
        (
            da.CANCEL_RESPONSE_TYPE,
            f.make(da.CANCEL_RESPONSE_TYPE, return_code=2),
            ts.types[da.CANCEL_RESPONSE_TYPE](return_code=2, goals_canceling=[]),
            True,
        )
    )
    st = "action_msgs/msg/GoalStatus"
    cases.append(
        (
            "action_msgs/msg/GoalStatusArray",
            f.make(
                "action_msgs/msg/GoalStatusArray",
                status_list=[f.make(st, goal_info=info, status=s) for s in (2, 5)],
            ),
            ts.types["action_msgs/msg/GoalStatusArray"](
                status_list=[ts.types[st](goal_info=ref_info, status=s) for s in (2, 5)]
            ),
            False,
        )
    )
    return cases


N_CASES = 14


@pytest.mark.parametrize("store", ["ROS2_HUMBLE", "ROS2_JAZZY"])
def test_every_action_sample_is_byte_identical_to_rosbags(store):
    ts = _reference_store(store)
    cases = _cases(ts)
    assert len(cases) == N_CASES
    f = da.factory()
    seen = set()
    for typename, ours, ref, is_service in cases:
        theirs = bytes(ts.serialize_cdr(ref, typename))
        plain = ours.serialize()
        assert plain == theirs, typename
        assert plain[:4] == b"\x00\x01\x00\x00"  # CDR_LE, as ROS 2 sends
        seen.add(typename)
        if is_service:  # on the wire: rmw_cyclonedds' {uint64 guid; int64 seq} after the encapsulation
            guid, seq = 0x0123456789ABCDEF, 42
            fields = {
                name: getattr(ours, name) for name in type(ours).__dataclass_fields__
            }
            wire = f.make(
                typename,
                request_header=True,
                **{REQUEST_HEADER_FIELDS[0]: guid, REQUEST_HEADER_FIELDS[1]: seq},
                **fields,
            )
            assert (
                wire.serialize()
                == theirs[:4] + struct.pack("<Qq", guid, seq) + theirs[4:]
            ), typename
            back = type(wire).deserialize(
                theirs[:4] + struct.pack("<Qq", guid, seq) + theirs[4:]
            )
            assert getattr(back, REQUEST_HEADER_FIELDS[1]) == seq
        # and rosbags reads our bytes back
        assert (
            bytes(ts.serialize_cdr(ts.deserialize_cdr(plain, typename), typename))
            == plain
        )
    names = da.action_type_names(da.FJT_ACTION_TYPE)
    expected = {
        names[k]
        for k in (
            "send_goal_request",
            "send_goal_response",
            "get_result_request",
            "get_result_response",
            "cancel_goal_request",
            "cancel_goal_response",
            "feedback_message",
            "status",
        )
    }
    assert expected <= seen


_names = st.lists(
    st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=12), max_size=7
)
_point = st.tuples(
    st.lists(st.floats(width=64), max_size=7),
    st.lists(st.floats(width=64), max_size=7),
    st.integers(-(2**31), 2**31 - 1),
    st.integers(0, 999_999_999),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    names=_names,
    points=st.lists(_point, max_size=4),
    goal_id=st.binary(min_size=16, max_size=16),
    guid=st.integers(0, 2**64 - 1),
    seq=st.integers(-(2**63), 2**63 - 1),
    stamp=_point,
)
def test_random_goals_serialize_as_rosbags_does(
    names, points, goal_id, guid, seq, stamp
):
    """For every goal: our wire bytes = encapsulation + {guid, seq} + rosbags' body."""
    ts = _reference_store("ROS2_JAZZY")
    f = da.factory()
    A = da.FJT_ACTION_TYPE
    pt = "trajectory_msgs/msg/JointTrajectoryPoint"
    ours_pts = [
        f.make(
            pt,
            positions=p,
            velocities=v,
            time_from_start=f.make(
                "builtin_interfaces/msg/Duration", sec=sec, nanosec=ns
            ),
        )
        for p, v, sec, ns in points
    ]
    ref_pts = [
        _ref(
            ts,
            pt,
            positions=_f64(p),
            velocities=_f64(v),
            time_from_start=_time(ts, sec, ns, "Duration"),
        )
        for p, v, sec, ns in points
    ]
    hdr = f.make(
        "std_msgs/msg/Header",
        stamp=f.make("builtin_interfaces/msg/Time", sec=stamp[2], nanosec=stamp[3]),
        frame_id="".join(names),
    )
    ref_hdr = _ref(
        ts,
        "std_msgs/msg/Header",
        stamp=_time(ts, stamp[2], stamp[3]),
        frame_id="".join(names),
    )
    ours = f.make(
        f"{A}_SendGoal_Request",
        request_header=True,
        **{REQUEST_HEADER_FIELDS[0]: guid, REQUEST_HEADER_FIELDS[1]: seq},
        goal_id=da._uuid_msg(goal_id),
        goal=f.make(
            f"{A}_Goal",
            trajectory=f.make(
                "trajectory_msgs/msg/JointTrajectory",
                header=hdr,
                joint_names=names,
                points=ours_pts,
            ),
        ),
    )
    ref = _ref(
        ts,
        f"{A}_SendGoal_Request",
        goal_id=_uuid(ts, goal_id),
        goal=_ref(
            ts,
            f"{A}_Goal",
            trajectory=_ref(
                ts,
                "trajectory_msgs/msg/JointTrajectory",
                header=ref_hdr,
                joint_names=names,
                points=ref_pts,
            ),
        ),
    )
    theirs = bytes(ts.serialize_cdr(ref, f"{A}_SendGoal_Request"))
    assert ours.serialize() == theirs[:4] + struct.pack("<Qq", guid, seq) + theirs[4:]


def test_ros2_names_as_rmw_cyclonedds_mangles_them():
    # rmw_cyclonedds_cpp: make_fqtopic("rq"/"rr", service, "Request"/"Reply"); rcl_action
    # service and topic names <action>/_action/{send_goal,get_result,cancel_goal,feedback,status}
    t = da.action_topics("/pos_joint_traj_controller/follow_joint_trajectory")
    base = "pos_joint_traj_controller/follow_joint_trajectory/_action/"
    assert t["send_goal"] == (f"rq/{base}send_goalRequest", f"rr/{base}send_goalReply")
    assert t["get_result"] == (
        f"rq/{base}get_resultRequest",
        f"rr/{base}get_resultReply",
    )
    assert t["cancel_goal"] == (
        f"rq/{base}cancel_goalRequest",
        f"rr/{base}cancel_goalReply",
    )
    assert t["feedback"] == (f"rt/{base}feedback",)
    assert t["status"] == (f"rt/{base}status",)
    f = da.factory()
    names = da.action_type_names(da.FJT_ACTION_TYPE)
    wire = {
        k: f.struct(
            names[k], request_header=k.endswith(("request", "response"))
        ).__idl_typename__
        for k in names
    }
    assert (
        wire["send_goal_request"]
        == "control_msgs::action::dds_::FollowJointTrajectory_SendGoal_Request_"
    )
    assert (
        wire["send_goal_response"]
        == "control_msgs::action::dds_::FollowJointTrajectory_SendGoal_Response_"
    )
    assert (
        wire["get_result_response"]
        == "control_msgs::action::dds_::FollowJointTrajectory_GetResult_Response_"
    )
    assert wire["cancel_goal_request"] == "action_msgs::srv::dds_::CancelGoal_Request_"
    assert (
        wire["cancel_goal_response"] == "action_msgs::srv::dds_::CancelGoal_Response_"
    )
    assert (
        wire["feedback_message"]
        == "control_msgs::action::dds_::FollowJointTrajectory_FeedbackMessage_"
    )
    assert wire["status"] == "action_msgs::msg::dds_::GoalStatusArray_"
    assert (
        f.struct(da.action_type_names(da.EE_ACTION_TYPE)["goal"]).__idl_typename__
        == "sloshlab_interfaces::action::dds_::ExecuteEETrajectory_Goal_"
    )
    assert (
        dds_type_name("trajectory_msgs/msg/JointTrajectoryPoint")
        == "trajectory_msgs::msg::dds_::JointTrajectoryPoint_"
    )
    for bad in ("", "/", "/9abc", "/a b", "/a//b"):
        with pytest.raises(Exception, match="invalid ROS 2 action name"):
            da.action_topics(bad)


def test_request_header_is_16_bytes_and_keeps_alignment():
    # cdds_request_header_t {uint64_t guid; int64_t seq} (rmw_cyclonedds_cpp serdata.hpp)
    f = da.factory()
    w = f.make(
        da.action_type_names(da.FJT_ACTION_TYPE)["get_result_request"],
        request_header=True,
        **{REQUEST_HEADER_FIELDS[0]: 2**64 - 1, REQUEST_HEADER_FIELDS[1]: -3},
        goal_id=da._uuid_msg(GOAL_ID),
    )
    assert (
        w.serialize()
        == b"\x00\x01\x00\x00" + b"\xff" * 8 + struct.pack("<q", -3) + GOAL_ID
    )
    with pytest.raises(TypeError, match="no field"):
        f.make("action_msgs/msg/GoalInfo", goal=1)


def test_client_and_service_ids_in_user_data_as_rmw_cyclonedds():
    """rmw_cyclonedds: a client is matched to a service through "clientid=" / "serviceid="
    user data; the server answers once the client's reply reader (same clientid) is matched."""
    got = []
    name = f"/sloshlab_test/ids_{os.getpid()}"
    srv = da._Entities(
        name, da.FJT_ACTION_TYPE, server=True, on_sample=lambda k, s: got.append((k, s))
    )
    cli = da._Entities(
        name, da.FJT_ACTION_TYPE, server=False, on_sample=lambda k, s: None
    )
    try:
        end = time.monotonic() + 10
        while not all(
            cli.writers[k].get_matched_subscriptions()
            for k in ("send_goal", "get_result", "cancel_goal")
        ):
            assert time.monotonic() < end
            time.sleep(0.01)
        f = da.factory()
        cli.writers["get_result"].write(
            f.make(
                cli.types["get_result_request"],
                request_header=True,
                **{REQUEST_HEADER_FIELDS[0]: 5, REQUEST_HEADER_FIELDS[1]: 1},
            )
        )
        while not got:
            assert time.monotonic() < end
            time.sleep(0.01)
        key, sample = got[0]
        assert key == "get_result"
        peer = srv.peer_id(key, sample)
        assert re.fullmatch(
            r"[0-9a-f]{2}(\.[0-9a-f]{1,2}){15}", peer
        )  # csid_to_string's format
        assert peer == cli.csid["get_result"] != cli.csid["send_goal"]
        assert srv.reader_matched("get_result", peer)
        assert not srv.reader_matched("get_result", "00.1.2.3.4.5.6.7.8.9.a.b.c.d.e.f")
    finally:
        srv.close()
        cli.close()


# --------------------------------------------------------------------------- loopback
# The simulated driver over DDS. Two allowances for a shared 2-core machine, where a
# process was seen to stall for 400 ms at load 9: a 2 s deadline, and jumps tolerated up to 20 v_max
# (a stalled reader's keep-last-10 history drops commands, which the step filter then
# ramps); the driver's own alarms are tested in test_driver.py. The goal tolerances
# still check that the arm followed.
DRIVER = r"""
from sloshlab.execution.driver import DriverConfig
from sloshlab.execution.driver_node import run_driver_node
run_driver_node("smartsix", backend="dds", duration=150.0,
                config=DriverConfig(deadline=2.0, max_command_speed=20.0))
"""

SERVER = r"""
import sys
from sloshlab.execution import dds_actions as da
from sloshlab.execution.streamer import StreamConfig
# generous timing: the test checks the protocol, on a shared 2-core machine
cfg = StreamConfig(max_lateness=1.0, watchdog_timeout=1.0)
with da.FollowJointTrajectoryDdsServer(stream_config=cfg) as fjt, \
        da.EETrajectoryDdsServer(stream_config=cfg) as ee:
    print("ready", flush=True)
    sys.stdin.read()
print("closed", flush=True)
"""

CLIENT = r"""
import json, sys, time
import numpy as np
from sloshlab.execution import dds, dds_actions as da
from sloshlab.robots import get_robot

robot = get_robot("smartsix")
names = list(robot.joint_names)
out = {}
js = dds.JointStateSubscriber("/comau_smart_six/joint_states")
q0 = js.wait_for_state(20.0).ordered(names)
with da.DdsActionClient(da.DEFAULT_FJT_ACTION, da.FJT_ACTION_TYPE) as c:
    c.wait_for_server(20.0)
    fb = []
    # 1. a goal that succeeds (positions only, two points)
    target = q0 + np.array([0.15, 0.0, 0.05, 0.0, 0.0, 0.0])
    g = da.fjt_goal([0.6, 1.2], np.array([(q0 + target) / 2, target]), joint_names=names)
    o = c.execute(g, timeout=30, feedback_cb=fb.append)
    time.sleep(0.2)
    q_end = js.latest().ordered(names)
    out["success"] = dict(state=o.state, code=o.error_code, text=o.error_string, n_fb=o.n_feedback,
                          fb_names=list(fb[-1].joint_names) if fb else [],
                          fb_desired=list(fb[-1].desired.positions) if fb else [],
                          end_err=float(np.abs(q_end - target).max()),
                          status=c.status.get(next(iter(c.n_feedback)), -1))
    # 2. a goal canceled midway: 0.6 rad in 3 s, cancel after 0.8 s
    q1 = q_end
    far = q1 + np.array([-0.6, 0.0, 0.0, 0.0, 0.0, 0.0])
    o = c.execute(da.fjt_goal([1.5, 3.0], np.array([(q1 + far) / 2, far]), joint_names=names),
                  timeout=30, cancel_after=0.8)
    time.sleep(0.5)  # joint states in flight on a loaded machine
    a = js.latest().ordered(names); time.sleep(0.3); b = js.latest().ordered(names)
    out["cancel"] = dict(state=o.state, code=o.error_code, text=o.error_string, n_fb=o.n_feedback,
                         moved=float(q1[0] - b[0]), rest=float(np.abs(b - a).max()),
                         remaining=float(b[0] - far[0]))
    # 2b. preemption: a long goal, then a new one 0.5 s later; the first is aborted at rest
    q2 = b
    dq = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    first, acc1 = c.send_goal(da.fjt_goal([1.5, 3.0], np.array([q2 + dq / 2, q2 + dq]), joint_names=names))
    time.sleep(0.5)
    o = c.execute(da.fjt_goal([1.0], np.array([q2]), joint_names=names), timeout=30)
    s1, r1 = c.get_result(first, timeout=10)
    out["preempt"] = dict(accepted=acc1, status=s1, code=int(r1.error_code), text=str(r1.error_string),
                          second=[o.state, o.error_code, o.error_string])
    # 2c. cancel all goals (zero goal_id, zero stamp)
    gid, acc = c.send_goal(da.fjt_goal([1.5, 3.0], np.array([q2 - dq / 2, q2 - dq]), joint_names=names))
    time.sleep(0.5)
    rc, ids = c.cancel_goal(None)
    s3, r3 = c.get_result(gid, timeout=20)
    out["cancel_all"] = dict(rc=rc, ids=[i.hex() for i in ids], gid=gid.hex(), status=s3)
    time.sleep(0.3)
    b = js.latest().ordered(names)
    # 3. rejected goals: unknown joint names, and one faster than v_max / 2
    o = c.execute(da.fjt_goal([1.0], np.array([b]), joint_names=names[:5] + ["elbow"]), timeout=10)
    out["reject_joints"] = dict(state=o.state, code=o.error_code, text=o.error_string)
    o = c.execute(da.fjt_goal([0.05], np.array([b + 0.5]), joint_names=names), timeout=10)
    out["reject_fast"] = dict(state=o.state, code=o.error_code, text=o.error_string)
    # 4. cancel replies for an unknown and a finished goal
    out["cancel_unknown"] = c.cancel_goal(bytes([7] * 16))[0]
    finished = next(iter(c.n_feedback))
    out["cancel_finished"] = c.cancel_goal(finished)[0]
# 5. a late-joining client sees the terminal states (status is transient-local)
with da.DdsActionClient(da.DEFAULT_FJT_ACTION, da.FJT_ACTION_TYPE) as late:
    late.wait_for_server(20.0)
    end = time.monotonic() + 5
    while len(late.status) < 5 and time.monotonic() < end:
        time.sleep(0.02)
    out["late_status"] = sorted(late.status.values())
# 6. the EE action: a 4 cm move that succeeds, a goal that does not start at the null pose
t = np.arange(0, 1.5 + 1e-9, 0.02)
s = 0.5 * (1 - np.cos(np.pi * t / t[-1]))
poses = np.zeros((t.size, 7)); poses[:, 0] = 0.04 * s; poses[:, 6] = 1.0
q_before = js.latest().ordered(names)
o = da.send_ee_goal(t, poses, timeout=30, server_timeout=20)
time.sleep(0.2)
q_after = js.latest().ordered(names)
T0, T1 = robot.fk(q_before), robot.fk(q_after)
out["ee"] = dict(state=o.state, code=o.error_code, text=o.error_string, n_fb=o.n_feedback,
                 executed=float(o.result.executed_time), dp=list(T1[:3, 3] - T0[:3, 3]))
bad = poses.copy(); bad[:, 1] += 0.01
o = da.send_ee_goal(t, bad, timeout=10, server_timeout=20)
out["ee_reject"] = dict(state=o.state, code=o.error_code, text=o.error_string)
js.close()
json.dump(out, open(sys.argv[1], "w"))
"""


def _popen(args, env, **kw):
    return subprocess.Popen(
        args,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        **kw,
    )


def _stop(p):
    if p.poll() is None:
        try:
            os.killpg(p.pid, 2)
            p.wait(10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(p.pid, 9)
            p.wait(5)


@pytest.mark.slow
def test_two_process_goal_feedback_cancel_reject_over_loopback(tmp_path):
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO / "src"),
        ROS_DOMAIN_ID=str(os.getpid() % 80 + 120),
    )
    env.pop("CYCLONEDDS_URI", None)  # sloshlab's own loopback-only configuration
    driver = _popen([sys.executable, "-c", DRIVER], env)
    server = _popen([sys.executable, "-c", SERVER], env, stdin=subprocess.PIPE)
    out = tmp_path / "client.json"
    try:
        assert server.stdout.readline().strip() == "ready"
        client = subprocess.run(
            [sys.executable, "-c", CLIENT, str(out)],
            env=env,
            timeout=150,
            capture_output=True,
            text=True,
        )
        assert client.returncode == 0, client.stdout + client.stderr
        server.stdin.close()
        server.wait(20)
        assert server.returncode == 0
    finally:
        for p in (server, driver):
            _stop(p)
        srv_out = server.stdout.read() + "\n--- driver:\n" + driver.stdout.read()
        server.stdout.close()
        driver.stdout.close()
    r = json.loads(out.read_text())
    ok = r["success"]
    assert ok["state"] == "SUCCEEDED" and ok["code"] == 0, (ok, srv_out)
    assert ok["status"] == da.STATUS_SUCCEEDED
    # feedback at 50 Hz over a 1.2 s goal (plus the goal-tolerance wait): about 60 messages
    assert 30 <= ok["n_fb"] <= 120
    assert ok["fb_names"] == JOINTS and len(ok["fb_desired"]) == 6
    assert (
        ok["end_err"] < 0.01
    )  # the driver followed to within the goal tolerance (0.1 rad)
    c = r["cancel"]
    assert c["state"] == "CANCELED", c
    assert "canceled" in c["text"]
    assert c["moved"] > 0.01 and c["remaining"] > 0.1, (
        c,
        srv_out,
    )  # stopped partway ...
    assert c["rest"] < 1e-6  # ... and at rest
    pre = r["preempt"]
    assert pre["accepted"] and pre["status"] == da.STATUS_ABORTED, pre
    assert (
        "preempted by a new goal" in pre["text"] and pre["code"] == -4
    )  # FJT_CODES.aborted
    assert pre["second"][:2] == ["SUCCEEDED", 0], pre
    ca = r["cancel_all"]
    assert (
        ca["rc"] == da.CANCEL_ERROR_NONE
        and ca["ids"] == [ca["gid"]]
        and ca["status"] == da.STATUS_CANCELED
    ), ca
    assert (
        r["reject_joints"]["state"] == "REJECTED" and r["reject_joints"]["code"] == -2
    ), r["reject_joints"]
    assert "elbow" in r["reject_joints"]["text"]
    assert r["reject_fast"]["state"] == "REJECTED" and r["reject_fast"]["code"] == -1, (
        r["reject_fast"]
    )
    assert r["cancel_unknown"] == da.CANCEL_ERROR_UNKNOWN_GOAL_ID
    assert r["cancel_finished"] == da.CANCEL_GOAL_TERMINATED
    assert r["late_status"] == sorted(
        [
            da.STATUS_SUCCEEDED,
            da.STATUS_CANCELED,
            da.STATUS_ABORTED,
            da.STATUS_SUCCEEDED,
            da.STATUS_CANCELED,
        ]
    )
    ee = r["ee"]
    assert ee["state"] == "SUCCEEDED" and ee["code"] == 0, ee
    assert ee["n_fb"] >= 30
    assert ee["executed"] == pytest.approx(1.5, abs=0.01)
    # the TCP (no tool: flange) moved 4 cm along base x, measured through FK of the driver's joints
    np.testing.assert_allclose(
        ee["dp"], [0.04, 0.0, 0.0], rtol=0, atol=2e-3, err_msg=srv_out
    )
    assert ee_reject_ok(r["ee_reject"])


def ee_reject_ok(rej):
    assert rej["state"] == "REJECTED" and rej["code"] == -2, rej  # NOT_NULL_START
    assert re.search("null pose", rej["text"])
    return True


def test_bad_arguments_raise_sloshlab_errors():
    from sloshlab.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown action type"):
        da.DdsActionClient("/x", "pkg/action/Nope")
    with pytest.raises(ConfigError, match="feedback_rate"):
        da.FollowJointTrajectoryDdsServer(feedback_rate=0.0)
    with pytest.raises(ConfigError, match="invalid ROS 2 action name"):
        da.EETrajectoryDdsServer("/1bad")
    client = da.DdsActionClient("/x", da.FJT_ACTION_TYPE)
    with pytest.raises(Exception, match="not open"):
        client.get_result(GOAL_ID, timeout=0.1)
    time.sleep(0)


@pytest.mark.slow
def test_action_cli_over_dds(tmp_path, q_start, smooth_move):
    from sloshlab.trajectory.io import write_joint_csv

    env = dict(
        os.environ,
        PYTHONPATH=str(REPO / "src"),
        ROS_DOMAIN_ID=str(os.getpid() % 80 + 40),
    )
    env.pop("CYCLONEDDS_URI", None)
    t, q = smooth_move(q_start, [0.1, 0, -0.05, 0, 0, 0], 0.8)
    good = write_joint_csv(tmp_path / "good.csv", t, q)
    bad = write_joint_csv(
        tmp_path / "bad.csv", t, q + 0.05
    )  # does not start where the arm is
    driver = _popen([sys.executable, "-c", DRIVER], env)
    server = _popen(
        [
            sys.executable,
            "-m",
            "sloshlab",
            "action",
            "fjt-server",
            "--transport",
            "dds",
            "--max-lateness",
            "1000",
            "--watchdog",
            "1000",
        ],
        env,
    )
    try:
        line = server.stdout.readline()
        assert "ready on /pos_joint_traj_controller/follow_joint_trajectory" in line, (
            line
        )
        runs = [
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "sloshlab",
                    "action",
                    "fjt-client",
                    "--transport",
                    "dds",
                    str(p),
                    "--timeout",
                    "30",
                ],
                env=env,
                timeout=90,
                capture_output=True,
                text=True,
            )
            for p in (good, bad)
        ]
        assert runs[0].returncode == 0, runs[0].stdout + runs[0].stderr
        assert runs[0].stdout.startswith("SUCCEEDED: error_code 0"), runs[0].stdout
        assert (
            int(re.search(r"(\d+) feedback messages", runs[0].stdout).group(1)) >= 20
        ), runs[0].stdout
        assert runs[1].returncode == 3, runs[1].stdout + runs[1].stderr
        assert runs[1].stdout.startswith("REJECTED: error_code -1"), runs[1].stdout
        t0 = time.monotonic()
        os.killpg(server.pid, 2)
        server.wait(10)
        stopped_after = time.monotonic() - t0
        srv_out = server.stdout.read()
        assert server.returncode == 0, srv_out
        assert stopped_after < 5.0, srv_out
        assert "2 goals" in srv_out, srv_out
    finally:
        for p in (server, driver):
            _stop(p)
        server.stdout.close()
        driver.stdout.close()
