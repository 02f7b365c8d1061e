"""The end-of-motion rule: an arm has arrived when it is at rest within the tolerance.

Both ends of a motion use it: an action goal's (:func:`~sloshlab.execution.goal.
wait_settled`) and a streamed file's follow check (``sloshlab stream``). An arm that
moves *through* the goal on its way past it has not arrived; before this rule the
stream's check reported such a pass as followed (docs/notes/issue-14.md, Session 3).
"""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.execution.core import JointState, MemorySource
from sloshlab.execution.goal import wait_settled
from sloshlab.execution.jtc import STOPPED_VELOCITY_TOLERANCE
from sloshlab.execution.player import _check_followed
from sloshlab.execution.streamer import ManualTimebase

TOL = np.full(6, 0.01)
VTOL = np.full(6, STOPPED_VELOCITY_TOLERANCE)


def _state(robot, q, v, t: float = 1.0) -> JointState:
    return JointState(
        t, tuple(robot.joint_names), np.array(q, float), np.array(v, float), received=t
    )


def _passing_arm(robot, q_goal, speed: float, overshoot: float):
    """Joint 1 crosses ``q_goal`` at ``speed`` [rad/s] and stops ``overshoot`` past it.

    The source's state follows a simulated clock: at t (from 0) joint 1 is at
    ``q_goal - 0.05 + speed t`` until it reaches ``q_goal + overshoot``, then at rest.
    """
    t_stop = (0.05 + overshoot) / speed
    names = tuple(robot.joint_names)

    def state_at(t: float) -> JointState:
        q = np.array(q_goal, float)
        if t < t_stop:
            q[0] += -0.05 + speed * t
            v = np.array([speed, 0, 0, 0, 0, 0], float)
        else:
            q[0] += overshoot
            v = np.zeros(6)
        return JointState(t, names, q, v, received=t)

    source = MemorySource(state_at(0.0))
    tb = ManualTimebase(0.0, on_advance=lambda _a, b: source.push(state_at(b)))
    return source, tb


def test_an_arm_that_passes_through_the_goal_has_not_arrived(robot, q_start):
    # 0.5 rad/s through the goal, at rest 0.03 rad past it (3x the tolerance): it is
    # within 0.01 rad of the goal for 40 ms on the way, but it has not arrived there
    source, tb = _passing_arm(robot, q_start, 0.5, 0.03)
    names = tuple(robot.joint_names)
    problem, err = wait_settled(source, names, q_start, TOL, VTOL, 0.6, tb, None)
    assert problem is not None
    assert problem.startswith("goal tolerance violated: ")
    assert "ended 0.0300 rad from the goal 0.6 s after the last point" in problem
    assert err is not None
    np.testing.assert_allclose(err[0], 0.03, atol=1e-12)


def test_an_arm_that_comes_to_rest_within_the_tolerance_has_arrived(robot, q_start):
    source, tb = _passing_arm(robot, q_start, 0.5, 0.004)
    names = tuple(robot.joint_names)
    problem, err = wait_settled(source, names, q_start, TOL, VTOL, 0.6, tb, None)
    assert problem is None
    assert err is not None
    np.testing.assert_allclose(err[0], 0.004, atol=1e-12)
    # it returned once at rest, not at the first sample within the tolerance
    assert tb.now() >= (0.05 + 0.004) / 0.5


@pytest.mark.parametrize(
    ("v1", "settled"),
    [(0.0, True), (0.9 * STOPPED_VELOCITY_TOLERANCE, True), (0.5, False)],
)
def test_stream_follow_check_needs_the_arm_at_rest(robot, q_start, v1, settled):
    q = q_start.copy()
    q[0] += 0.005  # within the 0.01 rad goal tolerance
    source = MemorySource(_state(robot, q, [v1, 0, 0, 0, 0, 0]))
    problem, err = _check_followed(source, robot, q_start, 0.01, 0.05, None)
    assert err is not None
    if settled:
        assert problem is None
    else:
        assert problem is not None
        assert problem.startswith("the arm did not follow: goal tolerance violated: ")
        assert "still moves at 0.5000 rad/s 0.05 s after the last point" in problem
        assert f"(tolerance {STOPPED_VELOCITY_TOLERANCE:.4f} rad/s)" in problem


def test_stream_follow_check_without_speeds_uses_the_position(robot, q_start):
    # a joint state without velocities (allowed by sensor_msgs/JointState)
    q = q_start.copy()
    q[0] += 0.005
    names = tuple(robot.joint_names)
    source = MemorySource(JointState(1.0, names, q, received=1.0))
    assert _check_followed(source, robot, q_start, 0.01, 0.05, None)[0] is None
    q[0] += 0.02
    source.push(JointState(1.0, names, q, received=1.0))
    problem = _check_followed(source, robot, q_start, 0.01, 0.05, None)[0]
    assert problem is not None
    assert "ended 0.0250 rad from the goal" in problem


def test_stale_feedback_is_not_an_arrival(robot, q_start):
    # the newest state is 10 s old: the driver may have died after sending it
    names = tuple(robot.joint_names)
    source = MemorySource(JointState(1.0, names, q_start.copy(), received=1.0))
    tb = ManualTimebase(11.0)
    problem, _ = wait_settled(source, names, q_start, TOL, VTOL, 0.1, tb, 0.1)
    assert problem is not None
    assert "no recent joint state at the end of the goal" in problem
