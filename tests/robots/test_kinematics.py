"""Closed-form kinematics: round trips in the style of opw_kinematics' tests."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from sloshlab.errors import ShapeError
from sloshlab.robots import Tool, fk_dh, get_robot, ik, wrap_angle
from tests._tolerances import ATOL_ANG, ATOL_POS

ROBOTS = ["smartsix", "racer5"]


def _angle_diff(a, b):
    return np.abs(wrap_angle(np.asarray(a) - np.asarray(b)))


@pytest.mark.parametrize("name", ROBOTS)
def test_round_trip_thousands_of_configurations(
    name: str, rng: np.random.Generator
) -> None:
    robot = get_robot(name)
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(5000, 6))
    T = robot.fk(q)
    qb, valid = robot.ik(T)
    assert qb.shape == (5000, 8, 6) and valid.shape == (5000, 8)
    assert np.isnan(qb[~valid]).all() and np.isfinite(qb[valid]).all()
    # FK of every valid branch reproduces the pose.
    T_back = robot.fk(np.where(valid[..., None], qb, 0.0))
    err = np.abs(T_back - T[:, None]).max(axis=(-2, -1))
    assert err[valid].max() < ATOL_POS
    # The original configuration is among the branches (modulo whole turns).
    dist = _angle_diff(qb, q[:, None, :]).max(axis=-1)
    assert (np.nanmin(dist, axis=1) < ATOL_ANG).all()


@pytest.mark.parametrize("name", ROBOTS)
def test_fk_closed_form_equals_dh_chain(name: str, rng: np.random.Generator) -> None:
    robot = get_robot(name)
    q = rng.uniform(-4, 4, size=(1000, 6))
    assert_allclose(robot.fk(q), fk_dh(robot, q), atol=ATOL_POS)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.sampled_from(ROBOTS))
def test_fk_of_ik_is_identity_property(u: list[float], name: str) -> None:
    robot = get_robot(name)
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    q = lo + (np.asarray(u) + 1.0) / 2.0 * (hi - lo)
    T = robot.fk(q)
    qb, valid = ik(robot, T)
    assert valid.any()
    assert_allclose(
        robot.fk(qb[valid]), np.broadcast_to(T, (int(valid.sum()), 4, 4)), atol=ATOL_POS
    )


def test_batch_dimensions_are_kept(rng: np.random.Generator) -> None:
    robot = get_robot("smartsix")
    q = rng.uniform(-1, 1, size=(3, 4, 6))
    T = robot.fk(q)
    assert T.shape == (3, 4, 4, 4)
    qb, valid = robot.ik(T)
    assert qb.shape == (3, 4, 8, 6) and valid.shape == (3, 4, 8)
    assert robot.fk(q[0, 0]).shape == (4, 4)


def test_tool_is_applied_on_the_flange() -> None:
    robot = get_robot("smartsix")
    tool = Tool.from_offset((0, 0, 0.08))
    q0 = robot.start_configurations["lemniscate"]
    flange = robot.fk(q0)
    tcp = robot.fk(q0, tool=tool)
    # Thesis eq. 3.1: p = p_p + p_t * a with a the tool z axis (here vertical).
    assert_allclose(tcp[:3, 3], flange[:3, 3] + 0.08 * flange[:3, 2], atol=ATOL_POS)
    qb, valid = robot.ik(tcp, tool=tool)
    assert (_angle_diff(qb[valid], q0).max(axis=-1) < ATOL_ANG).any()


def test_wrist_singularity_returns_valid_branches() -> None:
    # py-opw-kinematics 1.3.0 drops the true solution here (robotics.md §2.3).
    robot = get_robot("smartsix")
    q = np.radians([25, 30, -70, 0, 0, 45])
    T = robot.fk(q)
    qb, valid = robot.ik(T)
    n = int(valid.sum())
    assert n == 4  # the two back-shoulder branches are out of reach for this pose
    assert_allclose(robot.fk(qb[valid]), np.broadcast_to(T, (n, 4, 4)), atol=ATOL_POS)
    # q4 + q6 is what the pose fixes; the solver reports q4 = 0 and q6 = 45 deg on the
    # original elbow branch.
    same_arm = (_angle_diff(qb[:, :3], q[:3]).max(axis=-1) < 1e-9) & valid
    assert same_arm.any()
    cand = qb[same_arm]
    assert (_angle_diff(cand[:, 3] + cand[:, 5], q[3] + q[5]) < 1e-9).any()


def test_unreachable_pose_has_no_valid_branch() -> None:
    robot = get_robot("racer5")
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]  # 3 m away: far beyond the 0.8 m reach
    qb, valid = robot.ik(T)
    assert not valid.any() and np.isnan(qb).all()


def test_bad_inputs_raise_shape_errors() -> None:
    robot = get_robot("smartsix")
    with pytest.raises(
        ShapeError,
        match=r"Expected joint array with shape \(..., 6\), got shape \(2, 7\)",
    ):
        robot.fk(np.zeros((2, 7)))
    with pytest.raises(ShapeError, match="non-finite value nan at index \\(3,\\)"):
        robot.fk([0, 0, 0, np.nan, 0, 0])
    with pytest.raises(
        ShapeError, match=r"Expected transform with shape \(..., 4, 4\)"
    ):
        robot.ik(np.eye(3))
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(ShapeError, match="not a proper rotation"):
        robot.ik(T)
    with pytest.warns(UserWarning, match="not a proper rotation"):
        ik(robot, T, strict=False)
    T = np.eye(4)
    T[3, 0] = 1.0
    with pytest.raises(ShapeError, match="bottom row"):
        robot.ik(T)


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("q5", [0.0, 1e-12, 1e-10, 1e-9, 3e-9, 1e-7, 1e-5, -1e-8])
def test_near_wrist_singularity_round_trip(name: str, q5: float) -> None:
    robot = get_robot(name)
    q = np.array([0.3, 0.2, -1.2, 0.7, q5, -0.4])
    T = robot.fk(q)
    qb, valid = robot.ik(T)
    n = int(valid.sum())
    assert n >= 4
    assert_allclose(robot.fk(qb[valid]), np.broadcast_to(T, (n, 4, 4)), atol=ATOL_POS)


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_kernel_equals_numpy_reference(
    name: str, rng: np.random.Generator
) -> None:
    from sloshlab.robots.kinematics import _ik_batched, _ik_numpy_batched

    robot = get_robot(name)
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(20000, 6))
    q[:50, 4] = 0.0  # exact wrist singularity
    T = robot.fk(q)
    T[-20:, 0, 3] += 5.0  # unreachable poses
    qa, va = _ik_batched(robot, T)
    qb, vb = _ik_numpy_batched(robot, T)
    assert (va == vb).all() and not va[-20:].any()
    assert np.isnan(qa[~va]).all()
    # acos near +-1 (workspace boundary) amplifies rounding: 1e-8 rad is still 1e-9 m-exact.
    assert np.nanmax(_angle_diff(qa, qb)) < 1e-8
