"""Tilt compensation (``design/tilt.py``): the law, its poses, its joints, its options."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.design import DesignOptions, DesignPath
from sloshlab.design.optimize import Candidate, _realise
from sloshlab.design.tilt import (
    G,
    compensation_point,
    smooth_acceleration,
    tilt_rotations,
    tilted_poses,
)
from sloshlab.errors import ConfigError
from sloshlab.frames import rot_z
from sloshlab.sloshing.tray import lab_tray_2025, tray_motions_batch


@settings(deadline=None)
@given(
    a=st.floats(0.0, 9.0),
    heading=st.floats(-math.pi, math.pi),
    yaw=st.floats(-math.pi, math.pi),
)
def test_a_constant_lateral_acceleration_tilts_the_axis_toward_it(
    a: float, heading: float, yaw: float
) -> None:
    """Thesis eq. 2.30: theta = atan(a / g), the axis leaning toward the acceleration."""
    acc = np.array([a * math.cos(heading), a * math.sin(heading), 0.0])
    R, angle = tilt_rotations(acc)
    assert float(angle) == pytest.approx(math.atan2(a, G), abs=1e-12)
    pose = R @ rot_z(yaw)
    axis = pose[:, 2]
    # the tray axis is along a - g (g pointing down): the apparent gravity is normal
    want = np.array([acc[0], acc[1], G]) / math.hypot(a, G)
    np.testing.assert_allclose(axis, want, atol=1e-12)
    # the tilt is about a horizontal axis (rotation vector without a z part): it adds
    # no twist about the vertical, so the desired yaw is kept (S7 eq. 15)
    assert abs(R[1, 0] - R[0, 1]) < 1e-12
    # half the factor, half the angle
    _, half = tilt_rotations(acc, 0.5)
    assert float(half) == pytest.approx(0.5 * math.atan2(a, G), abs=1e-12)


def test_zero_acceleration_gives_the_yaw_only_pose() -> None:
    R, angle = tilt_rotations(np.zeros((5, 3)))
    np.testing.assert_array_equal(angle, 0.0)
    np.testing.assert_allclose(R, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=0)
    yaw = rot_z(0.7)
    np.testing.assert_allclose(R[0] @ yaw, yaw, atol=0)


def test_vertical_acceleration_enters_the_angle() -> None:
    """theta = atan(|a_h| / (g + a_z)); an apparent gravity pointing up is refused."""
    _, angle = tilt_rotations(np.array([2.0, 0.0, 3.0]))
    assert float(angle) == pytest.approx(math.atan2(2.0, G + 3.0))
    with pytest.raises(ConfigError, match="apparent gravity points up"):
        tilt_rotations(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -G - 1.0]]))
    with pytest.raises(ConfigError, match=r"in \[0, 1\]"):
        tilt_rotations(np.zeros(3), 1.5)


def test_the_smoothing_keeps_the_area_and_is_centred() -> None:
    dt = 0.002
    a = np.zeros((1000, 3))
    a[400:600, 0] = 2.0  # a step up and down: not C1
    s = smooth_acceleration(a, dt, 0.05)
    assert s[:, 0].sum() == pytest.approx(a[:, 0].sum())  # no velocity change
    # centred: the smoothed pulse is symmetric about the original's centre
    np.testing.assert_allclose(s[::-1, 0], s[:, 0], atol=1e-12)
    # C1: the second difference is bounded by ~ the step over the width squared
    d2 = np.abs(np.diff(s[:, 0], 2)).max() / dt**2
    assert d2 <= 2.0 / 0.05**2 * 1.2


def test_compensation_point_is_the_pendulum_mass_centroid() -> None:
    tray = lab_tray_2025()
    p = compensation_point(tray)
    h = tray.containers[0].container.mode(1).mass_height
    np.testing.assert_allclose(p, [0.0, 0.0, h], atol=1e-12)
    assert 0.0 < h < tray.containers[0].container.fill_height


def test_tilted_poses_cancel_the_lateral_apparent_gravity_at_the_point() -> None:
    """A circle at constant speed: the point keeps its path, the tray axis follows a - g."""
    dt = 0.002
    t = np.arange(0, 3.0, dt)
    w, r = 2.0, 0.3
    pc = np.column_stack([r * np.cos(w * t), r * np.sin(w * t), np.zeros_like(t)])
    d = np.array([0.01, -0.02, 0.016])
    T = np.broadcast_to(np.eye(4), (t.size, 4, 4)).copy()
    T[:, :3, :3] = rot_z(0.3 * t)
    T[:, :3, 3] = pc - np.einsum("nij,j->ni", T[:, :3, :3], d)
    Tt, angle, ok = tilted_poses(T, dt, d, 1.0, 0.0)
    assert bool(ok)
    mid = slice(5, -5)
    # the compensation point keeps its nominal path
    pt = Tt[:, :3, 3] + np.einsum("nij,j->ni", Tt[:, :3, :3], d)
    np.testing.assert_allclose(pt, pc, atol=1e-12)
    # centripetal w^2 r: tilt atan(w^2 r / g) toward the centre
    assert np.allclose(angle[mid], math.atan2(w * w * r, G), atol=1e-6)
    axis = Tt[mid, :3, 2]
    inward = -pc[mid, :2] / r
    lean = axis[:, :2] / np.linalg.norm(axis[:, :2], axis=1)[:, None]
    np.testing.assert_allclose(lean, inward, atol=1e-6)


def test_tilted_joints_reproduce_the_tilted_poses_the_models_receive(
    short_path: DesignPath,
) -> None:
    """FK of the IK joints is the tilted pose; each container is that pose + its offset."""
    tray = lab_tray_2025()
    opts = DesignOptions(tilt=1.0, tilt_smoothing=0.04, model="multimode")
    law = Candidate((0.6, 0.2, 0.2))
    mo = _realise(short_path, [law], opts, settle=0.2, tray=tray)
    assert mo.ik_ok == [True] and mo.tilt is not None
    plain = _realise(
        short_path, [law], DesignOptions(model="multimode"), settle=0.2, tray=tray
    )
    lead = mo.q.shape[1] - plain.q.shape[1]
    assert lead > 0
    # the same law, delayed by the lead: the untilted part of the motion
    T0 = short_path.robot.fk(plain.q[0]) @ short_path.flange2tcp
    Tn = np.concatenate([np.repeat(T0[:1], lead, axis=0), T0])
    Tt, angle, ok = tilted_poses(Tn[None], opts.dt, compensation_point(tray), 1.0, 0.04)
    assert ok.tolist() == [True]
    np.testing.assert_allclose(mo.tcp2world[0], Tt[0], atol=1e-9)
    np.testing.assert_allclose(mo.tilt[0], angle[0], atol=1e-12)
    assert 0.05 < float(mo.tilt.max()) < 0.6
    # it starts and ends at rest, upright
    np.testing.assert_allclose(mo.q[0, 0], short_path.q[0], atol=1e-9)
    np.testing.assert_allclose(mo.q[0, -1], short_path.q[-1], atol=1e-9)
    assert abs(mo.tilt[0, 0]) < 1e-12 and abs(mo.tilt[0, -1]) < 1e-12
    # what the models receive: the tilted pose composed with each container offset
    ms = tray_motions_batch(mo.t, mo.tcp2world, tray)[0]
    dt = opts.dt
    for c, m in zip(tray.containers, ms, strict=True):
        T = mo.tcp2world[0]
        pos = T[:, :3, 3] + T[:, :3, :3] @ np.asarray(c.position)
        acc = (pos[2:] - 2 * pos[1:-1] + pos[:-2]) / dt**2
        assert m.orientation is not None
        np.testing.assert_allclose(m.orientation, T[:, :3, :3], atol=1e-9)
        scale = float(np.abs(acc).max())
        assert float(np.abs(m.acc[10:-10] - acc[9:-9]).max()) < 0.02 * scale
        assert float(np.abs(m.tilt).max()) > 0.05


def test_tilt_options_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"tilt \(compensation factor\)"):
        DesignOptions(tilt=1.2)
    with pytest.raises(ConfigError, match="tilt_smoothing"):
        DesignOptions(tilt=1.0, tilt_smoothing=-0.1)


@settings(deadline=None)
@given(
    t1=st.floats(0.05, 0.6),
    r2=st.floats(0.05, 1.0),
    width=st.floats(0.004, 0.12),
)
def test_the_law_smoothing_keeps_a_rest_to_rest_law_on_the_path(
    t1: float, r2: float, width: float
) -> None:
    """Two moving averages of a law: monotone, 0 to 1, rest to rest, C1 s_ddot."""
    from sloshlab.design.optimize import _smoothed_law

    dt = 0.002
    prof = Candidate((t1, r2 * t1)).profile(dt)  # 2 stages: s_ddot jumps
    s, sd, sdd = _smoothed_law(prof, dt, width)
    w = max(round(width / dt), 1)
    assert s.shape[0] == prof[0].shape[0] + 2 * (w - 1)
    assert s[0] == pytest.approx(0.0, abs=1e-12) and s[-1] == 1.0
    assert sd[-1] == 0.0 and sdd[-1] == 0.0
    assert bool((np.diff(s) >= -1e-12).all())
    # the rates are the smoothed rates: s_dot integrates to s
    np.testing.assert_allclose(np.cumsum(sd) * dt, s, atol=3 * dt * sd.max())
    # continuous s_ddot: a moving average of w samples changes by at most
    # 2 max|x| / w per sample, where the unsmoothed law jumps by its full size
    peak = float(np.abs(prof[2]).max())
    assert float(np.abs(np.diff(sdd)).max()) <= 2 * peak / w * (1 + 1e-9) + 1e-9


def test_a_wrist_pivot_keeps_the_wrist_centre_on_its_path() -> None:
    """``pivot``: the rotation centre keeps its nominal path, the point moves off it."""
    dt = 0.002
    t = np.arange(0, 1.0, dt)
    x = 0.2 * (10 * t**3 - 15 * t**4 + 6 * t**5)
    T = np.broadcast_to(np.eye(4), (t.size, 4, 4)).copy()
    T[:, 0, 3] = x
    d = np.array([0.0, 0.0, 0.016])
    pivot = np.array([0.0, 0.0, -0.2])
    Tt, angle, ok = tilted_poses(T, dt, d, 1.0, 0.02, pivot=pivot)
    assert bool(ok) and float(angle.max()) > 0.01
    wc = Tt[:, :3, 3] + np.einsum("nij,j->ni", Tt[:, :3, :3], pivot)
    np.testing.assert_allclose(wc, T[:, :3, 3] + pivot, atol=1e-12)
    pc = Tt[:, :3, 3] + np.einsum("nij,j->ni", Tt[:, :3, :3], d)
    assert float(np.abs(pc - (T[:, :3, 3] + d)).max()) > 1e-3
    with pytest.raises(ConfigError, match="tilt_pivot"):
        DesignOptions(tilt=1.0, tilt_pivot="elbow")
    with pytest.raises(ConfigError, match="tilt_free"):
        DesignOptions(tilt=0.5, tilt_free=True, shape="ocp")
