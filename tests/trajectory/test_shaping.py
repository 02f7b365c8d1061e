"""Anti-sloshing shaping: exponential filter and orientation compensation (thesis §2.2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import cont2discrete

from sloshlab.errors import ConfigError, ShapeError
from sloshlab.frames import matrix_from_quat, transforms_from_pose_vectors
from sloshlab.robots import Tool, get_robot, solve_path
from sloshlab.trajectory import (
    EETrajectory,
    absolute_tcp_poses,
    compensate_orientation,
    exponential_filter,
    exponential_filter_taps,
    fir_trajectory,
    first_mode,
    matrix_motion,
    read_ee_csv,
    shape_ee_trajectory,
    shape_motion,
    tilt_compensation,
    trapezoidal_time_constants,
    write_ee_csv,
)

# MATRIX container, R = 49 mm, h = 80 mm (reference antisloshing.md §1.2: omega_1 = 19.149 rad/s,
# zeta_1 = 0.0051444 from the lab's Parameters.m)
OMEGA, ZETA, DT = 19.149, 0.00514, 0.002


def test_first_mode_of_matrix_container() -> None:
    omega, zeta = first_mode(0.049, 0.08)
    assert omega == pytest.approx(19.149, abs=1e-3)
    # thesis eq. 2.26 as printed; the lab's code adds a "1 +" inside the bracket (0.0051444)
    assert zeta == pytest.approx(0.0051444, rel=0.05)


def test_taps_reference_count_and_unit_gain() -> None:
    w = exponential_filter_taps(OMEGA, ZETA, DT)
    assert w.size == 164  # reference sloshing_models.md §6: N = 164 at 2 ms
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.all(np.diff(w) < 0)  # truncated decaying exponential


def test_filter_zeros_cancel_the_sloshing_pole() -> None:
    # continuous filter F(s) vanishes at the mode's poles s = -zeta w +- j w_d (eq. 2.28)
    w = exponential_filter_taps(OMEGA, ZETA, DT)
    k = np.arange(w.size)
    wd = OMEGA * np.sqrt(1 - ZETA**2)
    pole = -ZETA * OMEGA + 1j * wd
    H_pole = abs(np.sum(w * np.exp(-pole * k * DT)))
    H_dc = abs(np.sum(w))
    assert H_dc == pytest.approx(1.0)
    assert H_pole < 5e-3  # not exactly 0 only because T / dt = 164.07 is rounded


def test_fir_and_recursive_forms_agree(rng: np.random.Generator) -> None:
    x = np.cumsum(rng.normal(scale=0.01, size=(4000, 3)), axis=0)
    a = exponential_filter(x, OMEGA, ZETA, DT, method="fir")
    b = exponential_filter(x, OMEGA, ZETA, DT, method="recursive")
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    # DC gain 1 and the delay T: a step settles at its value after N - 1 samples
    step = exponential_filter(np.r_[np.zeros(10), np.ones(10)], OMEGA, ZETA, DT)
    assert step[-1] == pytest.approx(1.0, abs=1e-12) and step.size == 20 + 163


def _pendulum_residual(acc: np.ndarray) -> float:
    """Free-oscillation amplitude of a linear pendulum theta'' + 2 z w theta' + w^2 theta = -a."""
    A = np.array([[0.0, 1.0], [-(OMEGA**2), -2 * ZETA * OMEGA]])
    B = np.array([[0.0], [-1.0]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), DT, method="zoh")
    x = np.zeros(2)
    for a in acc:
        x = Ad @ x + Bd[:, 0] * a
    wd = OMEGA * np.sqrt(1 - ZETA**2)
    return float(np.hypot(x[0], (x[1] + ZETA * OMEGA * x[0]) / wd))


def test_residual_oscillation_below_1e3_of_unshaped() -> None:
    tr = fir_trajectory(0.3, trapezoidal_time_constants(0.8))
    acc = np.r_[tr.qdd[:, 0], np.zeros(1000)]
    shaped = exponential_filter(acc, OMEGA, ZETA, DT, extend=False)
    r_raw, r_shaped = _pendulum_residual(acc), _pendulum_residual(shaped)
    assert r_raw > 1e-3  # the unshaped move does excite the mode
    assert r_shaped < 1e-3 * r_raw


def test_shape_motion_filters_exact_derivatives() -> None:
    m = matrix_motion("TRD_2D_0.3m_2.2s_270deg")
    s = shape_motion(m, OMEGA, ZETA)
    N = exponential_filter_taps(OMEGA, ZETA, DT).size
    assert s.t.size == m.t.size + N - 1
    np.testing.assert_allclose(s.pose[-1, :3], m.pose[-1, :3], rtol=0, atol=1e-12)
    v_num = np.gradient(s.pose[:, :3], DT, axis=0)
    np.testing.assert_allclose(v_num, s.linear_velocity, rtol=0, atol=2e-3)
    # the file route gives the same shaped pose
    e = shape_ee_trajectory(m.to_ee_trajectory(), OMEGA, ZETA)
    np.testing.assert_allclose(e.pose[:, :3], s.pose[:, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        matrix_from_quat(e.pose[:, 3:]),
        matrix_from_quat(s.pose[:, 3:]),
        rtol=0,
        atol=1e-9,
    )


def test_tilt_compensation_aligns_with_apparent_gravity(
    rng: np.random.Generator,
) -> None:
    g = 9.80665
    acc = rng.uniform(-5, 5, size=(200, 3))
    for yaw in (None, rng.uniform(-4, 4, size=200)):
        R = tilt_compensation(acc, yaw=yaw)
        np.testing.assert_allclose(
            R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
        )
        n = np.column_stack([acc[:, 0], acc[:, 1], g + acc[:, 2]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        np.testing.assert_allclose(R[:, :, 2], n, rtol=0, atol=1e-12)
        if yaw is not None:
            # R = Rz(yaw) @ tilt, the tilt about a horizontal axis: its rotation axis has no z part
            c, s = np.cos(yaw), np.sin(yaw)
            Rz = np.zeros_like(R)
            Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = (
                c,
                -s,
                s,
                c,
                1,
            )
            tilt = np.swapaxes(Rz, -1, -2) @ R
            axis = np.stack(
                [
                    tilt[:, 2, 1] - tilt[:, 1, 2],
                    tilt[:, 0, 2] - tilt[:, 2, 0],
                    tilt[:, 1, 0] - tilt[:, 0, 1],
                ],
                1,
            )
            assert np.abs(axis[:, 2]).max() < 1e-12
        else:
            # thesis form Rz(phi) Ry(-theta) Rz(-phi): no net rotation about the vertical
            tr = np.trace(R, axis1=1, axis2=2)
            np.testing.assert_allclose(
                np.arccos(np.clip((tr - 1) / 2, -1, 1)), np.arccos(n[:, 2]), atol=1e-7
            )
    with pytest.raises(ShapeError, match="sample 0"):
        tilt_compensation([[0.0, 0.0, -10.0]])


def test_compensated_trajectory_is_solvable_by_ik(tmp_path: Path) -> None:
    robot = get_robot("smartsix")
    tool = Tool.from_offset((0.0, 0.0, 0.08))
    q0 = robot.start_configurations["matrix2024"]
    start = robot.fk(q0, tool=tool.flange2tcp)
    shaped = shape_motion(matrix_motion("RD_2D_0.3m_6.3s_720deg"), OMEGA, ZETA)
    m = compensate_orientation(shaped, tcp2base_start=start)
    path = write_ee_csv(tmp_path / "rd_comp.csv", m.t, m.pose, layout="thesis")
    ee = read_ee_csv(path)  # what `sloshlab ik` reads
    tcp = absolute_tcp_poses(transforms_from_pose_vectors(ee.pose), start)
    sol = solve_path(robot, tcp @ tool.tcp2flange, q0, t=ee.t)
    assert np.isfinite(sol.q).all()
    # the container z-axis follows the apparent gravity of the shaped motion
    g = np.column_stack(
        [m.linear_acceleration[:, :2], 9.80665 + m.linear_acceleration[:, 2]]
    )
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    np.testing.assert_allclose(tcp[:, :3, 2], g, atol=1e-9)


def test_bad_shaping_inputs() -> None:
    with pytest.raises(ConfigError, match="Nyquist"):
        exponential_filter_taps(2000.0, 0.01, 0.002)
    with pytest.raises(ConfigError, match="zeta"):
        exponential_filter_taps(19.0, 1.5)
    with pytest.raises(ShapeError, match="non-finite"):
        exponential_filter([0.0, np.nan], OMEGA, ZETA)
    t = np.r_[0.0, 0.002, 0.004, 0.007]
    pose = np.tile([0, 0, 0, 0, 0, 0, 1.0], (4, 1))
    with pytest.raises(ShapeError, match="row 4"):
        shape_ee_trajectory(EETrajectory(t=t, pose=pose), OMEGA, ZETA)
    pose[1, 6] = 2.0
    with pytest.raises(ShapeError, match="norm"):
        shape_ee_trajectory(
            EETrajectory(t=np.arange(4, dtype=np.float64) * 0.002, pose=pose),
            OMEGA,
            ZETA,
        )


def test_shape_accepts_the_lab_files_printed_time_and_refuses_a_skipped_sample() -> (
    None
):
    from sloshlab.trajectory.io import EETrajectory
    from sloshlab.trajectory.shaping import shape_ee_trajectory

    n = 400
    t = np.round(np.arange(n) * 0.002, 6)  # printed to 1 us, as the lab's CSVs
    t[200] += 2.5e-9  # the 2.0000025 ms step seen in y_2D_0m_0.8s
    pose = np.zeros((n, 7))
    pose[:, 6] = 1.0
    pose[:, 0] = 0.1 * np.clip((t - 0.1) / 0.4, 0, 1)
    shaped = shape_ee_trajectory(EETrajectory(t, pose), 19.05, 0.0051)
    assert shaped.pose.shape[1] == 7
    t_bad = np.delete(t, 250)  # one sample missing: a 4 ms step
    with pytest.raises(ShapeError, match="row 251"):
        shape_ee_trajectory(
            EETrajectory(t_bad, np.delete(pose, 250, axis=0)), 19.05, 0.0051
        )


@settings(max_examples=50, deadline=None)
@given(
    st.floats(-7.0, 7.0, allow_nan=False),
    st.floats(-3.0, 3.0, allow_nan=False),
)
def test_quat_from_yaw_tilt_is_yaw_after_tilt(yaw: float, tilt: float) -> None:
    from sloshlab.frames import quat_about_axis, quat_from_yaw_tilt, quat_multiply

    q = quat_from_yaw_tilt(np.array([yaw]), np.array([tilt]))[0]
    # independent: the Hamilton product of the two axis rotations (z after x)
    ref = quat_multiply(
        quat_about_axis([0, 0, 1], yaw), quat_about_axis([1, 0, 0], tilt)
    )
    ref = -ref if ref[3] < 0 else ref
    assert q[3] >= 0
    np.testing.assert_allclose(abs(float(q @ ref)), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        matrix_from_quat(q),
        np.array(
            [
                [np.cos(yaw), -np.sin(yaw) * np.cos(tilt), np.sin(yaw) * np.sin(tilt)],
                [np.sin(yaw), np.cos(yaw) * np.cos(tilt), -np.cos(yaw) * np.sin(tilt)],
                [0.0, np.sin(tilt), np.cos(tilt)],
            ]
        ),
        rtol=0,
        atol=1e-12,
    )
