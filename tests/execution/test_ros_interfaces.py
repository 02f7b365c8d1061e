"""One interfaces package: the ExecuteEETrajectory action, stored once, standard types.

The reference values are ROS's own rules: a ROS 1 MD5 is the MD5 of the definition with
comments and constants' layout normalised and every nested type replaced by its MD5
(geometry_msgs/Pose: e45d45a5a1ce597b249e23fb30fc871f, as published with Noetic).
"""

from __future__ import annotations

import hashlib
from importlib import resources

import pytest

from sloshlab.execution import ros1_msgs

POSE_MD5 = "e45d45a5a1ce597b249e23fb30fc871f"


def _action_text() -> str:
    return (
        resources.files("sloshlab.data")
        .joinpath("ros", "sloshlab_interfaces", "action", "ExecuteEETrajectory.action")
        .read_text(encoding="utf-8")
    )


def test_goal_times_are_durations_in_both_syntaxes():
    goal = _action_text().split("\n---\n")[0].splitlines()
    assert "builtin_interfaces/Duration[] time_from_start" in goal  # ROS 2
    ros1 = ros1_msgs.ros1_action_text(_action_text()).split("\n---\n")[0].splitlines()
    assert "duration[] time_from_start" in ros1  # ROS 1's built-in type
    assert not any("float64[] time_from_start" in ln for ln in goal + ros1)


def test_action_expands_into_actionlibs_seven_messages():
    msgs = ros1_msgs.action_messages("A", "int32 g\n---\nint32 r\n---\nint32 f\n")
    assert sorted(msgs) == sorted(
        f"A{s}"
        for s in (
            "Goal",
            "Result",
            "Feedback",
            "Action",
            "ActionGoal",
            "ActionResult",
            "ActionFeedback",
        )
    )
    body = [ln for ln in msgs["AActionGoal"].splitlines() if not ln.startswith("#")]
    assert body == ["Header header", "actionlib_msgs/GoalID goal_id", "AGoal goal"]
    with pytest.raises(Exception, match="expected goal, result and feedback"):
        ros1_msgs.action_messages("A", "int32 g\n---\nint32 r\n")


@pytest.mark.ros
def test_ros1_goal_md5_follows_the_ros1_rules(tmp_path):
    root = ros1_msgs.ensure_generated(tmp_path / "gen")
    import sys

    sys.path.insert(0, str(root))
    try:
        m = ros1_msgs.sloshlab_interfaces()
    finally:
        sys.path.remove(str(root))
    text = f"string robot\nduration[] time_from_start\n{POSE_MD5} poses"
    assert m.ExecuteEETrajectoryGoal._md5sum == hashlib.md5(text.encode()).hexdigest()
    assert (
        m.ExecuteEETrajectoryGoal._type == "sloshlab_interfaces/ExecuteEETrajectoryGoal"
    )
    assert m.ExecuteEETrajectoryGoal._slot_types[1] == "duration[]"
