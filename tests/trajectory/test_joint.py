"""Joint moves, the return move and the velocity-stretching check (thesis §3.2.2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sloshlab.errors import ConfigError, LimitError
from sloshlab.robots import check_joint_trajectory, get_robot
from sloshlab.trajectory import joint_move, plan_joint_move, read_joint_csv, return_move


@pytest.mark.parametrize(
    "law", ["trapezoidal", "spline", "rounded_trapezoid", "quintic", "cosine_trapezoid"]
)
def test_joint_move_endpoints_and_derivatives(
    law: str, rng: np.random.Generator
) -> None:
    qs, qe = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    mv = joint_move(qs, qe, 2.0, law=law)
    np.testing.assert_allclose(mv.q[0], qs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mv.q[-1], qe, rtol=0, atol=1e-12)
    assert mv.qd is not None
    assert np.abs(mv.qd[0]).max() == 0 and np.abs(mv.qd[-1]).max() < 1e-9
    assert mv.duration == pytest.approx(2.0, abs=0.002 * 5)
    # q(k) = q_start + s(k) (q_end - q_start): every joint follows the same normalised law
    s = (mv.q - qs) / (qe - qs)
    np.testing.assert_allclose(s, np.repeat(s[:, :1], 6, axis=1), rtol=0, atol=1e-9)


def test_plan_stretches_until_half_speed() -> None:
    robot = get_robot("smartsix")
    qs, qe = robot.start_configurations["rotdec"], robot.start_configurations["tilting"]
    fast = joint_move(qs, qe, 0.3)
    assert not check_joint_trajectory(robot, fast.t, fast.q).ok
    mv = plan_joint_move(robot, qs, qe, 0.3)
    assert mv.stretched and mv.report is not None and mv.report.ok
    assert np.all(
        np.abs(np.diff(mv.q, axis=0)).max(axis=0) / 0.002
        <= robot.velocity_limits / 2 + 1e-12
    )
    # not much longer than needed: 5 % shorter fails the check
    shorter = joint_move(qs, qe, mv.duration * 0.95)
    assert not check_joint_trajectory(robot, shorter.t, shorter.q).ok
    # a long enough move is left alone
    slow = plan_joint_move(robot, qs, qe, 5.0)
    assert not slow.stretched and slow.duration == pytest.approx(5.0)


def test_no_stretch_raises_with_minimum_duration() -> None:
    robot = get_robot("smartsix")
    with pytest.raises(LimitError, match=r"too short .* joint \d needs at least"):
        plan_joint_move(
            robot,
            robot.start_configurations["rotdec"],
            robot.start_configurations["tilting"],
            0.3,
            stretch=False,
        )


def test_start_outside_limits_is_refused() -> None:
    robot = get_robot("smartsix")
    q = robot.start_configurations["rotdec"].copy()
    q[2] = 0.5  # q3 must be <= 0
    with pytest.raises(LimitError, match="q_start: joint 3"):
        plan_joint_move(robot, q, robot.start_configurations["rotdec"], 2.0)


def test_return_move_of_lab_joint_file(matrix_dir: Path) -> None:
    robot = get_robot("smartsix")
    f = (
        matrix_dir
        / "motions"
        / "thesis_families"
        / "joint"
        / "joints_TILTING_tempo_1.4[s]_angolo_0.5236[rad].csv"
    )
    jt = read_joint_csv(f)
    mv = return_move(robot, jt, 1.0)
    np.testing.assert_allclose(mv.q[0], jt.q[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(mv.q[-1], jt.q[0], rtol=0, atol=1e-12)
    assert mv.report is not None and mv.report.ok


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="law"):
        joint_move(np.zeros(6), np.ones(6), 1.0, law="bang-bang")
    with pytest.raises(ConfigError, match="duration"):
        joint_move(np.zeros(6), np.ones(6), 0.0)
    with pytest.raises(Exception, match="shape"):
        joint_move(np.zeros(5), np.ones(6), 1.0)
