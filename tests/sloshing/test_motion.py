"""Input adapter: derivatives of sampled poses, yaw/tilt extraction, lab files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sloshlab.errors import ShapeError
from sloshlab.frames import rot_x, rot_z, transform_from
from sloshlab.sloshing import motion_from_arrays, motion_from_ee, motion_from_ee_csv

DT = 0.002


def _path(t: np.ndarray):
    """An analytic rotating/tilting path with exact derivatives."""
    x = 0.3 * np.sin(1.3 * t)
    y = 0.2 * np.cos(0.7 * t)
    z = 0.1 * np.sin(2.0 * t)
    acc = np.column_stack(
        [
            -0.3 * 1.69 * np.sin(1.3 * t),
            -0.2 * 0.49 * np.cos(0.7 * t),
            -0.4 * np.sin(2.0 * t),
        ]
    )
    return np.column_stack([x, y, z]), acc


def test_accelerations_and_yaw_from_sampled_poses() -> None:
    t = np.arange(0.0, 4.0, DT)
    p, acc = _path(t)
    yaw = 0.8 * np.sin(1.1 * t) + 2.0 * t  # more than a turn: unwrapping matters
    T = transform_from(rot_z(yaw), p)
    m = motion_from_ee(t, T)
    np.testing.assert_allclose(m.acc, acc, rtol=0, atol=1e-6)
    np.testing.assert_allclose(m.yaw, yaw - yaw[0], atol=1e-9)
    np.testing.assert_allclose(m.yaw_rate, 0.88 * np.cos(1.1 * t) + 2.0, atol=1e-6)
    np.testing.assert_allclose(m.yaw_acc, -0.968 * np.sin(1.1 * t), atol=1e-5)
    np.testing.assert_allclose(m.tilt, 0.0, atol=1e-12)


def test_tilt_about_world_x_and_bottom_offset() -> None:
    t = np.arange(0.0, 3.0, DT)
    psi = 0.5 * np.sin(2.0 * t)
    T = transform_from(rot_x(psi), np.zeros((t.size, 3)))
    m = motion_from_ee(t, T, bottom_offset=0.1)
    # tilt axis estimated as +-x; psi recovered up to that sign
    assert abs(m.tilt_axis[0]) == pytest.approx(1.0)
    sign = np.sign(m.tilt_axis[0])  # a rotation about -x by -psi is the same
    np.testing.assert_allclose(sign * m.tilt, psi, atol=1e-9)
    np.testing.assert_allclose(sign * m.tilt_acc, -2.0 * np.sin(2.0 * t), atol=1e-5)
    # the bottom point is 0.1 m along the tilted axis: y = -0.1 sin psi, z = 0.1 cos psi
    y_dd = -0.1 * np.gradient(np.gradient(np.sin(psi), DT), DT)
    np.testing.assert_allclose(m.acc[5:-5, 1], y_dd[5:-5], atol=2e-3)
    # model frame: y_m is the tilt axis, so the y input carries no tilt-plane motion
    u = m.model_inputs()
    np.testing.assert_allclose(u[:, 1], 0.0, atol=1e-9)


def test_lab_file_in_world_frame(matrix_dir: Path) -> None:
    # the file name gives the total yaw (900 deg for LE) and the start pose is upright
    m = motion_from_ee_csv(
        matrix_dir / "motions/validation_2024/ee/LE_2D_0m_5s_900deg.csv"
    )
    assert m.t[0] == 0.0 and m.dt == pytest.approx(0.002)
    assert math.degrees(m.yaw[-1]) == pytest.approx(900.0, abs=1e-6)
    assert np.abs(m.tilt).max() < 1e-3  # flange z up at q0 (FK), 2D motion
    # 1 s of idle; round-off of ~1 m absolute positions differentiated twice at 2 ms
    assert np.abs(m.acc[:450]).max() < 1e-7
    # 2D: no vertical acceleration; peak planar acceleration of the lemniscate
    assert np.abs(m.acc[:, 2]).max() < 1e-6
    mt = motion_from_ee_csv(
        matrix_dir / "motions/validation_2024/ee/TRD_3D_0.3m_2.8s_270deg.csv"
    )
    assert math.degrees(mt.yaw[-1]) == pytest.approx(270.0, abs=1e-6)


def test_bad_inputs_raise() -> None:
    t = np.arange(0.0, 1.0, DT)
    acc = np.zeros((t.size, 3))
    acc_nan = acc.copy()
    acc_nan[10, 1] = np.nan
    with pytest.raises(ShapeError, match="non-finite"):
        motion_from_arrays(t, acc_nan)
    with pytest.raises(ShapeError, match="Expected acceleration"):
        motion_from_arrays(t, acc[:, :2])
    t_bad = t.copy()
    t_bad[100:] += 0.001
    with pytest.raises(ShapeError, match="uniform"):
        motion_from_arrays(t_bad, acc)
    with pytest.raises(ShapeError, match="increase"):
        motion_from_arrays(t[::-1], acc)
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[3, 0, 3] = np.nan
    with pytest.raises(ShapeError):
        motion_from_ee(t, T)
    with pytest.raises(ShapeError, match="tcp2world"):
        motion_from_ee(t, T[:-1])
