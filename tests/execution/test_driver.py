"""The simulated C4G driver's duties: limit alarms, step filtering, deadline monitoring."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.errors import ConfigError
from sloshlab.execution.driver import DriverConfig, SimulatedDriver

DT = 0.002


def test_tracks_a_streamed_trajectory(robot, q_start, smooth_move):
    t, q = smooth_move(q_start, [0.3, 0.1, -0.1, 0.2, 0.1, 0.4], 1.0)
    d = SimulatedDriver(robot, q_start)
    out = []
    for qk in q:
        assert d.command(qk)
        out.append(d.step())
    np.testing.assert_allclose(np.array(out), q, rtol=0, atol=1e-12)
    for _ in range(50):  # the stream ended at rest: no deadline alarm
        d.step()
    assert not d.alarms and not d.moving


def test_step_filter_bounds_speed_and_acceleration(robot, q_start):
    # a 0.02 rad step of joint 1 is allowed as a command only if it can be reached at v_max:
    # 0.02 rad / 2 ms = 10 rad/s > 2.44 rad/s, so use a slow driver-side config instead
    d = SimulatedDriver(robot, q_start, DriverConfig(max_command_speed=100.0))
    target = q_start.copy()
    target[0] += 0.3
    qs = []
    for _ in range(1000):  # the driver needs a command every cycle while moving
        assert d.command(target)
        qs.append(d.step())
    qs = np.array(qs)
    v = np.diff(np.vstack([q_start, qs]), axis=0) / DT
    a = np.diff(np.vstack([np.zeros(6), v]), axis=0) / DT
    assert np.abs(v[:, 0]).max() <= robot.velocity_limits[0] + 1e-9  # 140 deg/s
    assert np.abs(a[:, 0]).max() <= robot.acceleration_limits[0] + 1e-6  # 6.5 rad/s^2
    np.testing.assert_allclose(qs[-1], target, rtol=0, atol=1e-12)  # reached
    assert (
        qs[:, 0] <= target[0] + 1e-12
    ).all()  # braking distance respected: no overshoot


def test_limit_and_jump_alarms_latch_a_fault(robot, q_start):
    d = SimulatedDriver(robot, q_start)
    bad = q_start.copy()
    bad[2] = np.radians(5.0)  # joint 3 range is [-170, 0] deg
    assert not d.command(bad)
    assert d.fault.startswith(
        "limit alarm: joint 3 command 5.00 deg outside [-170, 0] deg"
    )
    assert not d.command(q_start)  # latched
    d.reset()
    assert d.command(q_start) and not d.fault
    jump = q_start.copy()
    jump[4] += 0.1
    d.step()
    assert not d.command(jump)
    assert d.fault.startswith("step alarm: joint 5")
    assert not d.command(np.array([np.nan] * 6)) and len(d.alarms) == 2


def test_deadline_missed_while_moving_brakes_to_rest(robot, q_start, smooth_move):
    t, q = smooth_move(q_start, [0.5, 0, 0, 0, 0, 0], 1.0)
    d = SimulatedDriver(robot, q_start, DriverConfig(deadline=0.01))
    out = []
    for qk in q[:250]:
        d.command(qk)
        out.append(d.step())
    for _ in range(200):  # the stream stops mid-motion
        out.append(d.step())
    assert d.fault.startswith("deadline missed: no command for 12.0 ms")
    v = np.diff(np.array(out), axis=0) / DT
    a = np.diff(v, axis=0) / DT
    assert np.abs(a[:, 0]).max() <= robot.acceleration_limits[0] + 1e-6
    assert abs(v[-1, 0]) < 1e-12  # at rest
    # an idle gap at rest is not a deadline miss
    d2 = SimulatedDriver(robot, q_start, DriverConfig(deadline=0.01))
    d2.command(q_start)
    for _ in range(100):
        d2.step()
    assert not d2.alarms


@pytest.mark.parametrize("t_gap", [0.2, 0.25, 0.3, 0.33])
@pytest.mark.parametrize("n_gap", [5, 10, 15])
def test_a_lagging_arm_catches_up_without_passing_the_end(
    robot, q_start, smooth_move, t_gap, n_gap
):
    """Issue 14's "9 mrad overshoot": commands held back, then delivered one per cycle.

    A late stream (or a late transport) leaves ``n_gap`` cycles without a command while
    the arm moves; the node then feeds the held commands one per cycle. The arm falls
    behind and must catch up. Before the fix it caught up at feed-forward plus feedback
    speed, faster than it could stop, passed the last command by up to 46 mrad, was
    still moving 50 ms after it, and the deadline alarm braked it there (latched).
    The reference is the stream's own last command.
    """
    t, q = smooth_move(q_start, [0.2, 0, 0, 0, 0, 0], 0.4)  # test_ros_names' motion
    d = SimulatedDriver(robot, q_start)
    k_gap = int(round(t_gap / DT))
    out = []
    for k, qk in enumerate(q):
        if k == k_gap:
            for _ in range(n_gap):  # no command arrives in these cycles
                out.append(d.step())
        assert d.command(qk), d.fault
        out.append(d.step())
    for _ in range(250):  # the stream ended at rest
        out.append(d.step())
    out_q = np.array(out)
    assert not d.alarms, d.alarms[0].text
    assert not d.moving
    # never past the end of the motion (joint 1 moves +0.2 rad), and at the end there
    np.testing.assert_array_less(out_q[:, 0], q[-1, 0] + 1e-12)
    np.testing.assert_allclose(out_q[-1], q[-1], rtol=0, atol=1e-9)
    # and still within the driver's own bounds
    v = np.diff(np.vstack([q_start, out_q]), axis=0) / DT
    assert np.abs(v[:, 0]).max() <= robot.velocity_limits[0] + 1e-9
    a = np.diff(np.vstack([np.zeros(6), v]), axis=0) / DT
    assert np.abs(a[:, 0]).max() <= robot.acceleration_limits[0] + 1e-6


def test_bad_driver_config(robot, q_start):
    with pytest.raises(ConfigError, match="deadline must be > 0"):
        DriverConfig(deadline=0)
    q = q_start.copy()
    q[1] = 3.0
    with pytest.raises(ConfigError, match="outside the joint limits"):
        SimulatedDriver(robot, q)
